"""benchmarks/soundness.py --quick: the soundness campaign in small (issue 10, item 1)."""
import importlib.util
import os
import sys

import numpy as np
import pytest


_PATH = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "soundness.py")


def _campaign():
    spec = importlib.util.spec_from_file_location("soundness_campaign", _PATH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod          # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_quick_campaign_no_false_flexible_at_default_tol(capsys):
    """Every kind (random rigid, perturbed flexible, multi-configuration rigid in
    both orders) at the default tol 1e-8: no false `flexible`."""
    rc = _campaign().main(["--quick", "--tols", "1e-8"])
    out = capsys.readouterr().out
    assert "false flexible claims: 0" in out
    assert rc == 0


def test_quick_campaign_multiconfig_loose_tols(capsys):
    """The multi-configuration rigid meshes (numeric.multiconfig) at tol 1e-6 and 1e-4: no false `flexible`
    (the defect's stretch does not shrink with the data, algebra.defect)."""
    rc = _campaign().main(["--quick", "--tols", "1e-6,1e-4", "--kinds", "multiconfig_planar,multiconfig_skew"])
    out = capsys.readouterr().out
    assert "false flexible claims: 0" in out
    assert rc == 0


def test_case_ground_truth():
    """What counts as a false `flexible`: always for rigid meshes far from flexible
    ones; for an eps-perturbed flexible mesh only where tol <= eps / 100."""
    m = _campaign()
    rigid = m.single_case("rigid_skew", 0)
    near = m.single_case("voss_net+1e-06", 0)
    assert rigid.false_flexible(1e-4) and near.false_flexible(1e-8)
    assert not near.false_flexible(1e-6) and not near.false_flexible(1e-4)
    assert near.false_flexible(1e-8, 1e-6) and not near.false_flexible(1e-8, 1e-20)   # |H| ~ 0: still flexible


def test_short_length_gives_no_flexible():
    """A rigid random 3x3: measuring the chain over 1e-6 rad must not earn `flexible`."""
    import numeric.catalog as cat
    from algebra.certificate import certify_sequence
    q = cat.get("rigid_skew", rows=3, cols=3, seed=1, mode="single")
    assert certify_sequence(q.positions, q.faces, q.grid_shape, length=1e-6).verdict != "flexible"


def test_multiconfig_skew_seed52_not_flexible_at_default_tol():
    """A rigid skew 3x3 (normalised |H| 3e-5) in 4 exactly isometric configurations."""
    from algebra.certificate import certify_sequence
    from numeric.multiconfig import sample_multiconfig
    q = sample_multiconfig(4, planar=False, seed=52)
    c = certify_sequence(q.positions, q.faces, q.grid_shape)
    assert c.submeshes[0].H["normalized_size"] > 1e-8
    assert c.verdict != "flexible"


TOLS_ALL = (1e-8, 1e-6, 1e-5, 1e-4, 1e-3)


def _tracked_gap(cert, P):
    """An independent float tracker (tests/multiconfig_local.track_chain: small SVD steps, its own evaluation of the
    relations) of the chain the certificate measured (its anchor, its dropped relation), BRANCH_LENGTH each way:
    (arclength, first-order closure gap |R_d| / |grad R_d|)."""
    from algebra.defect import BRANCH_LENGTH
    from multiconfig_local import fold_angles, relations, track_chain
    X = P[cert.theorem_3_2["anchor_position"]]
    drop = ("T1", "T2", "T3", "T4").index(cert.submeshes[0].dropped_relation)
    S, _, gap = track_chain(relations(X), fold_angles(X), drop=drop, length=BRANCH_LENGTH, h=0.01)
    return S, gap


def test_campaign_seed_112_planar_not_flexible_at_any_tol():
    """Rigid planar 3x3 in 4 exactly isometric configurations (normalised |H| 6.3e-7) whose closure gap
    stays below 7.8e-5 rad over +-1 rad of its chain (the previous fixed stretch: `flexible` at 1e-4 then).
    Along the chain's branch (BRANCH_LENGTH each way) it leaves every tol: never `flexible`, either order.
    Independently, a plain float tracker shows the gap above 1e-2 on the branch, below 1e-6 at the anchor."""
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 112)
    for P in (c.positions, c.positions[::-1]):
        P = np.ascontiguousarray(P)
        for tol in TOLS_ALL:
            cert = certify_sequence(P, c.faces, c.grid_shape, tol=tol)
            assert cert.verdict != "flexible", (tol, cert.reasons)
        S, gap = _tracked_gap(cert, P)
        assert gap[S == 0].max() < 1e-6
        # one side stays below 1e-4 for 0.9 rad (why +-1 rad was not enough at tol 1e-4), yet leaves 1e-2 later
        slow = [side for side in (-1, 1) if gap[(np.sign(S) == side) & (np.abs(S) <= 0.9)].max() < 1e-4]
        assert slow and all(gap[np.sign(S) == side].max() > 1e-2 for side in slow)
    assert cert.submeshes[0].H["normalized_size"] > 1e-8


def test_campaign_seed_4_planar_float_chain_beyond_the_cut():
    """Rigid planar 3x3 in 6 exactly isometric configurations (|H| 1.1e-4): certified stretch 0.96 rad with
    defect 2.1e-5 over +-1 rad, but the float chain past a failed tube showed a gap of 2.9e-4 > tol; along the
    whole branch (BRANCH_LENGTH) a certified lower bound beyond the data exceeds tol: not flexible at 1e-4."""
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 4)
    for P in (c.positions, c.positions[::-1]):
        cert = certify_sequence(np.ascontiguousarray(P), c.faces, c.grid_shape, tol=1e-4)
        assert cert.verdict == "inconclusive" and "beyond" in cert.reasons[0]
        assert certify_sequence(np.ascontiguousarray(P), c.faces, c.grid_shape).verdict == "rigid"


def test_campaign_seed_228_planar_not_flexible_up_to_tol_1e4():
    """Rigid planar 3x3 in 5 exactly isometric configurations (normalised |H| 4.2e-7, certified nonzero):
    never `flexible` at tol 1e-8 .. 1e-4, either order (the quiet campaign of RESULTS, second part)."""
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 228)
    for P in (c.positions, c.positions[::-1]):
        for tol in (1e-8, 1e-6, 1e-4):
            cert = certify_sequence(np.ascontiguousarray(P), c.faces, c.grid_shape, tol=tol)
            assert cert.verdict != "flexible", (tol, cert.reasons)
    assert cert.submeshes[0].H["normalized_size"] > 1e-8


@pytest.mark.xfail(strict=True, reason="known open case of issue 10 item 1: the closure gap of seed 228 stays "
                   "below 4.1e-4 rad along its chain's whole closed branch, so at tol 1e-3 the whole-branch rule "
                   "says flexible (within tol) although the mesh is exactly rigid")
def test_campaign_seed_228_planar_not_flexible_at_tol_1e3():
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 228)
    cert = certify_sequence(c.positions, c.faces, c.grid_shape, tol=1e-3)
    assert cert.verdict != "flexible", cert.reasons
