"""benchmarks/soundness.py --quick: the soundness campaign in small (issue 10, item 1)."""
import importlib.util
import os
import sys

import numpy as np
import pytest


_PATH = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "soundness.py")


def _campaign():
    sys.path.insert(0, os.path.dirname(_PATH))          # the script imports benchmarks/_common.py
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


@pytest.mark.slow          # 6.8 s CPU; fast: the campaign at 1e-8 above, test_defect's multiconfig meshes at 1e-3
def test_quick_campaign_multiconfig_loose_tols(capsys):
    """The multi-configuration rigid meshes (numeric.multiconfig) at tol 1e-6, 1e-4 and 1e-3: no false `flexible`
    (the defect's stretch does not shrink with the data, algebra.defect; the algebraic veto, algebra.certificate)."""
    rc = _campaign().main(["--quick", "--tols", "1e-6,1e-4,1e-3", "--kinds", "multiconfig_planar,multiconfig_skew"])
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
    whole branch (BRANCH_LENGTH) a certified lower bound beyond the data exceeds tol: not flexible at 1e-4.
    The defect leaves it open there; the algebraic veto decides it rigid (every mesh within the data's
    precision, E_max ~1e-15, has its four H certifiably nonzero; was `inconclusive` before user4's change)."""
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 4)
    for P in (c.positions, c.positions[::-1]):
        cert = certify_sequence(np.ascontiguousarray(P), c.faces, c.grid_shape, tol=1e-4)
        assert (cert.verdict, cert.proof) == ("rigid", "algebraic") and cert.algebraic["defect_decides"] is False
        assert any("beyond" in r for r in cert.reasons)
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


def _sylvester_h(T, v0):
    """H(v0) = Res_w(F(w, v0), G(w, v0)) with F = Res_z(T1, T2), G = Res_u(T3, T4), computed here from the four
    coefficient matrices with numpy polynomials and an 8x8 Sylvester determinant (not algebra.resultants' Bezout
    form), relative to the sizes of F and G: |H(v0)| / (|F|^4 |G|^4) (coefficient 2-norms)."""
    P = np.polynomial.polynomial

    def res2(a, b):       # resultant of a2 x^2 + a1 x + a0 and b2 x^2 + b1 x + b0, coefficients polynomials in w
        m = P.polymul
        d02, d12, d01 = (P.polysub(m(a[0], b[2]), m(a[2], b[0])), P.polysub(m(a[1], b[2]), m(a[2], b[1])),
                         P.polysub(m(a[0], b[1]), m(a[1], b[0])))
        return P.polysub(m(d02, d02), m(d12, d01))
    T1, T2, T3, T4 = T                                   # T(x, y) = sum M[i][j] x^i y^j
    vp = v0 ** np.arange(3)
    t1 = [T1[i, :] for i in range(3)]                    # T1(z, w) in z: coefficients polynomials in w
    t2 = [np.array([T2[:, j] @ vp]) for j in range(3)]   # T2(v0, z) in z
    t3 = [np.array([T3[i, :] @ vp]) for i in range(3)]   # T3(u, v0) in u
    t4 = [T4[:, j] for j in range(3)]                    # T4(w, u) in u: coefficients polynomials in w
    f, g = (np.pad(x, (0, 5 - len(x))) for x in (res2(t1, t2), res2(t3, t4)))
    S = np.zeros((8, 8))
    for r in range(4):
        S[r, r:r + 5] = f[::-1]
        S[4 + r, r:r + 5] = g[::-1]
    return abs(np.linalg.det(S)) / (np.linalg.norm(f) ** 4 * np.linalg.norm(g) ** 4)


def test_campaign_seed_228_planar_rigid_algebraic_at_tol_1e3():
    """Rigid planar 3x3 in 5 exactly isometric configurations (E_max 1.2e-15): its closure gap stays below 4.1e-4
    rad along the chain's whole closed branch, so the defect alone said `flexible` at tol 1e-3 (a strict xfail
    before the algebraic veto).  Now `rigid` (proof algebraic: H certifiably nonzero for every mesh within the
    data's precision), in either order, with the within-tol defect reported beside it.
    Independently: H(v0) from a Sylvester determinant of numpy polynomials (not algebra.resultants) is ~1e-7
    relative at the mesh and at 20 random meshes within 1e-12 x edge length of it, ~1e-15 or less for a
    flexible Voss net; and a plain float tracker shows the gap along the branch the certifier followed (3.5 rad
    one way, to a fold angle of +-pi the other) below tol yet far above rounding: the mesh as given does not
    close."""
    from algebra.certificate import certify_sequence
    from algebra.report import summary_line
    import numeric.catalog as cat
    from multiconfig_local import relations
    c = _campaign().multi_case("multiconfig_planar", 228)
    for P in (c.positions, c.positions[::-1]):
        P = np.ascontiguousarray(P)
        cert = certify_sequence(P, c.faces, c.grid_shape, tol=1e-3)
        assert (cert.verdict, cert.proof, cert.basis) == ("rigid", "algebraic", "resultant"), cert.reasons
        a = cert.algebraic
        assert a["precision"] == 1e-12 and a["rigid_submeshes"] == 1
        assert a["defect_branch_upper"] < 1e-3                     # the report reads straight: within tol ...
        assert "below tol" in cert.reasons[1] and "H != 0" in summary_line(cert)   # ... and not flexible
        S, gap = _tracked_gap(cert, P)
        lo, hi = cert.submeshes[0].chain["range"]           # the branch the certifier followed (to a fold of +-pi)
        assert 1e-5 < gap[(S >= lo) & (S <= hi)].max() < 1e-3
    X = c.positions[cert.theorem_3_2["anchor_position"]]
    L = np.linalg.norm(X[c.faces] - X[np.roll(c.faces, -1, axis=1)], axis=2).mean()
    rng = np.random.default_rng(0)
    v0s = (-0.7, 0.3, 1.9)
    sizes = [_sylvester_h(relations(X + rng.uniform(-1e-12, 1e-12, X.shape) * L * (k > 0)), v0)
             for k in range(21) for v0 in v0s]
    assert min(sizes) > 1e-10, min(sizes)
    q = cat.get("voss_net", rows=3, cols=3, n_positions=2, seed=0)
    assert max(_sylvester_h(relations(q.positions[0]), v0) for v0 in v0s) < 1e-13


def test_seed_228_other_tols_unchanged_by_the_veto():
    """A `rigid` from the defect stands: at tol 1e-8 seed 228 stays `rigid` (proof interval).  At 1e-4 the defect
    leaves it open (`inconclusive` before user4's change); the veto decides it `rigid` (algebraic), as the
    independent Sylvester check of the test above says it is."""
    from algebra.certificate import certify_sequence
    c = _campaign().multi_case("multiconfig_planar", 228)
    a = certify_sequence(c.positions, c.faces, c.grid_shape, tol=1e-8)
    b = certify_sequence(c.positions, c.faces, c.grid_shape, tol=1e-4)
    assert (a.verdict, a.proof, a.algebraic) == ("rigid", "interval", None)
    assert (b.verdict, b.proof, b.algebraic["defect_decides"]) == ("rigid", "algebraic", False)


@pytest.mark.parametrize("name", ["voss_net", "translational_net", "t_net", "miura_ori", "flat_foldable_3x3"])
def test_veto_never_fires_on_flexible_catalogue_meshes(name):
    """A truly flexible mesh lies in its own box, where every H vanishes: one position (box 10 x tol) and three
    positions (box E_max, at least 1e-12), at tol 1e-8 and 1e-3: `flexible`, no veto."""
    from algebra.certificate import certify_sequence
    import numeric.catalog as cat
    kw = {} if name == "flat_foldable_3x3" else dict(rows=3, cols=3)
    q = cat.get(name, n_positions=3, **kw) if name in ("miura_ori", "flat_foldable_3x3") else \
        cat.get(name, n_positions=3, seed=1, **kw)
    for P in (q.positions[:1], q.positions):
        for tol in (1e-8, 1e-3):
            cert = certify_sequence(P, q.faces, q.grid_shape, tol=tol)
            assert cert.verdict == "flexible" and cert.algebraic is None, (len(P), tol, cert.reasons)


def test_veto_precision_rule():
    """The data's precision of the veto: E_max (at least 1e-12) for N >= 2 positions, a stated data_tol widening
    it; for one position the stated data_tol, else 10 x tol."""
    from algebra import certificate as C
    from algebra.tolerances import DATA_TOL_FLOOR, VETO_TOL_FACTOR

    class Iso:
        E_max = 3e-9

    class Inp:
        def __init__(self, n):
            self.n_positions, self.iso = n, Iso()
    opts = C.CertifyOptions(tol=1e-4, iso_tol=1e-6, planar_tol=1e-6, data_tol=None, length=None)
    assert C._veto_precision(Inp(3), opts) == 3e-9
    assert C._veto_precision(Inp(1), opts) == VETO_TOL_FACTOR * 1e-4
    wide = C.CertifyOptions(tol=1e-4, iso_tol=1e-6, planar_tol=1e-6, data_tol=1e-7, length=None)
    assert C._veto_precision(Inp(3), wide) == 1e-7 and C._veto_precision(Inp(1), wide) == 1e-7
    Iso.E_max = 1e-16
    assert C._veto_precision(Inp(2), opts) == DATA_TOL_FLOOR
