"""cert10's node-limit speed-up changes no comparison and no record (issue 12 item 1).

The chain's conditioning test of the node limits (``algebra.defect._node_limits``: LAPACK's smallest
singular value of every chain point's normalised 3x4 Jacobian against ``NODE_FRACTION`` x its value at
the anchor) is decided by a-priori bounds on the 3x3 Gram matrix where they decide
(``_sigma_decided``), with the SVD only at the anchors and near the threshold
(``_conditioning_low``).  Against main a340f28's ``_chain_conditioning`` / ``_node_limits``
(tests/certify_reference10.py, verbatim, installed in their place): the whole certificate is identical
(equal as dicts) on the inputs of tests/test_certify_identity6.py, test_certify_identity8.py and
test_certify_identity9.py; the node limits are bit for bit the old ones on real chains and on chains
built with singular values at the threshold to within 1e-15; every decision of ``_sigma_decided``
agrees with LAPACK's SVD on random and adversarial Jacobians; an SVD failure disables the test as
before.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.certificate as certificate
import algebra.defect as defect
from algebra.ball64 import Ball
from algebra.certificate import certify_sequence
from algebra.continuation import ChainSamples
from algebra.tolerances import NODE_FRACTION

sys.path.insert(0, str(Path(__file__).resolve().parent))
import certify_reference10 as ref  # noqa: E402
import test_certify_identity6 as cert6  # noqa: E402
import test_certify_identity8 as cert8  # noqa: E402
import test_certify_identity9 as cert9  # noqa: E402


def _as_before(monkeypatch):
    """a340f28's node limits, certified branch (``T[item]`` copied), float-gap test and
    ``flexibility_defect`` in place of the current ones."""
    for name in ("_node_limits", "_certified_branch", "_float_gaps_below", "flexibility_defect"):
        monkeypatch.setattr(defect, name, getattr(ref, name))
    monkeypatch.setattr(certificate, "flexibility_defect", ref.flexibility_defect)


@pytest.mark.parametrize("key", cert6.CASES)
def test_certificate_identical_to_a340f28(key, monkeypatch):
    cert6.assert_identical_to_old(key, monkeypatch, _as_before)


@pytest.mark.parametrize("key", list(cert8.EXTRA))
def test_class_like_certificate_identical_to_a340f28(key, monkeypatch):
    cert6.assert_case_identical(cert8.EXTRA[key](), monkeypatch, _as_before)


@pytest.mark.slow
@pytest.mark.parametrize("key", list(cert9.MORE))
def test_more_certificates_identical_to_a340f28(key, monkeypatch):
    cert6.assert_case_identical(cert9.MORE[key](), monkeypatch, _as_before)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (the old node limits and the old certified branch, which
    copies ``T[item]``), and the new path takes the SVD only for a few items."""
    calls, svd_items, branches = [], [], []
    old_node_limits = ref._node_limits

    def counted(*a):
        calls.append(1)
        return old_node_limits(*a)

    def counted_branch(*a):
        branches.append(1)
        return ref._certified_branch(*a)

    real_svd = np.linalg.svd

    def spy(a, *args, **kw):
        svd_items.append(a.shape[0])
        return real_svd(a, *args, **kw)

    (P, F, gs, V), tol = cert8.EXTRA["voss 12x12 N=4 velocities"]()
    with monkeypatch.context() as m:
        _as_before(m)
        m.setattr(ref, "_node_limits", counted)
        m.setattr(defect, "_certified_branch", counted_branch)
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    assert calls == [1] and branches == [1] and defect._node_limits is not ref._node_limits
    assert certificate.flexibility_defect is not ref.flexibility_defect
    captured = _captured_node_limits(cert8.EXTRA["voss 12x12 N=4 velocities"]())[0]
    with monkeypatch.context() as m:
        m.setattr(np.linalg, "svd", spy)
        defect._node_limits(*captured)
    n_points = captured[1].item.size
    assert sum(svd_items) < n_points // 2          # the anchors and the few near the threshold


def _captured_node_limits(case):
    """The arguments of every ``_node_limits`` call of the certificate of ``case``."""
    seen = []
    orig = defect._node_limits

    def capture(*a):
        seen.append(a)
        return orig(*a)

    (P, F, gs, V), tol = case
    defect._node_limits = capture
    try:
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    finally:
        defect._node_limits = orig
    return seen


def _bits(a):
    a = np.asarray(a, np.float64)
    return a.shape, a.view(np.int64).tobytes()


def _old_low(Tf, cs, kept, B):
    """The conditioning half of a340f28's ``low``: ``g < NODE_FRACTION * g0`` with ``g`` LAPACK's SVD of every point."""
    at0 = np.abs(cs.arclength) == 0
    g = ref._chain_conditioning(Tf, cs, kept)
    g0 = np.zeros(B)
    np.maximum.at(g0, cs.item[at0], g[at0])
    return g < NODE_FRACTION * g0[cs.item]


@pytest.mark.parametrize("key", ["voss 12x12 N=4 velocities", "t_net 7x7 N=4 seed 5", "translational 5x5 N=7 seed 21",
                                 "rigid skew 5x5 rigid motions N=3", "voss 5x5 N=3 +1e-7 at 1e-8"])
def test_node_limits_are_a340f28_s_bit_for_bit(key):
    """On the chains of real certificates: the same comparisons, the same limits, bit for bit."""
    calls = _captured_node_limits(cert8.EXTRA[key]())
    assert calls
    for Tf, cs, dropped, kept, B in calls:
        at0 = np.abs(cs.arclength) == 0
        assert np.array_equal(defect._conditioning_low(Tf, cs, kept, B, at0), _old_low(Tf, cs, kept, B))
        for a, b in zip(defect._node_limits(Tf, cs, dropped, kept, B), ref._node_limits(Tf, cs, dropped, kept, B)):
            assert _bits(a) == _bits(b)
        # the normalised Jacobians (coefficient sizes per submesh, then gathered) are the old ones bit for bit
        k = kept[cs.item]
        old_scale = np.linalg.norm(Tf[cs.item[:, None], k], axis=(2, 3))
        Jn_old = cs.jacobian / np.maximum(old_scale[:, :, None], 1e-300)
        assert _bits(defect._normalised_chain_jacobians(Tf, cs, kept)) == _bits(np.where(np.isfinite(Jn_old), Jn_old, 0.0))


def _with_singular_values(rng, s, scale=1.0):
    """A 3x4 matrix with singular values ``s`` (3,) in random orthogonal frames, times ``scale``."""
    U, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    V, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    S = np.zeros((3, 4))
    S[[0, 1, 2], [0, 1, 2]] = s
    return scale * (U @ S @ V.T)


def _adversarial(seed, n=3000):
    """Jacobians and thresholds: random, rank-deficient, zero, tiny and huge scales, thresholds at the
    smallest singular value to within 1e-3 .. 0 relative (both sides), at 0, negative, non-finite."""
    rng = np.random.default_rng(seed)
    J, thr = [], []
    for i in range(n):
        kind = i % 6
        s = np.sort(np.abs(rng.standard_normal(3)))[::-1] + [0.5, 0.2, 0.0]
        if kind == 1:
            s[2] = 0.0
        if kind == 2:
            s[1:] = s[2] * (1 + 1e-9 * rng.standard_normal(2).clip(-1, 1)) + [1e-14, 0]
        scale = 10.0 ** rng.uniform(-150, 150) if kind == 3 else 10.0 ** rng.uniform(-3, 3)
        M = np.zeros((3, 4)) if kind == 4 else _with_singular_values(rng, s, scale)
        sv = np.linalg.svd(M, compute_uv=False)[-1]
        rel = rng.choice([0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3, 0.5, -0.5, 3.0])
        t = sv * (1 + rel)
        if kind == 5:
            t = rng.choice([0.0, -1.0, np.inf, np.nan, 1e-300, sv])
        J.append(M)
        thr.append(t)
    return np.array(J), np.array(thr)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sigma_decisions_agree_with_lapack(seed):
    """``_sigma_decided``'s decisions are LAPACK's: ``above`` only where the SVD's value is >= thr,
    ``below`` only where it is < thr, never both; the far items are decided, those within 1e-12 not."""
    Jn, thr = _adversarial(seed)
    above, below = defect._sigma_decided(Jn, thr)
    s = np.linalg.svd(Jn, compute_uv=False)[:, -1]
    assert not (above & below).any()
    assert (s[above] >= thr[above]).all()
    assert (s[below] < thr[below]).all()
    fro = np.linalg.norm(Jn, axis=(1, 2))
    # (beyond |J| ~ 1e+-50 the Gram matrix's minors over- or underflow: undecided, the SVD decides them)
    far = np.isfinite(thr) & (np.abs(s - thr) > 1e-6 * fro) & (thr > 0) & (fro > 1e-50) & (fro < 1e50)
    assert far.sum() > 300 and (above | below)[far].all()
    near = np.abs(s - thr) <= 1e-12 * np.maximum(s, 1e-300)
    assert near.sum() > 50 and not (above | below)[near & (s > 0)].any()


def _synthetic_chain(seed, rel):
    """A ChainSamples of 4 submeshes, 60 points each, whose normalised Jacobians have smallest singular
    values at ``NODE_FRACTION`` x the anchor's times (1 + ``rel``) (and random ones), and random
    coefficients ``Tf``."""
    rng = np.random.default_rng(seed)
    B, n = 4, 60
    Tf = rng.standard_normal((B, 4, 3, 3))
    kept = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
    item = np.repeat(np.arange(B), n)
    arclength = np.tile(np.concatenate([[0.0], np.linspace(-1, 1, n - 1)]), B)
    psi = rng.uniform(-2, 2, (B * n, 4))
    scale = np.linalg.norm(Tf, axis=(2, 3))[item[:, None], kept[item]]
    J = np.empty((B * n, 3, 4))
    for p in range(B * n):
        b = item[p]
        if arclength[p] == 0:
            s = [2.0, 1.5, 0.8 + 0.1 * b]
        else:
            s0 = NODE_FRACTION * (0.8 + 0.1 * b) * (1 + rng.choice(rel))
            s = [2.0, 1.0, s0] if p % 3 else [2.0, 1.0, rng.uniform(0, 1)]
        J[p] = _with_singular_values(rng, s) * scale[p][:, None]
    cs = ChainSamples(psi, np.zeros_like(psi), item, arclength, np.ones((B, 2)), np.zeros((B, 2), int), J)
    return Tf, cs, rng.integers(0, 4, B), kept, B


@pytest.mark.parametrize("seed", [3, 4])
def test_node_limits_at_the_threshold_are_a340f28_s(seed):
    """Chains whose points sit at the conditioning threshold to within 1e-15 .. 1e-3 (the SVD decides
    them), and an SVD that fails (``LinAlgError``: the test is off, as before): the old limits bit for bit."""
    Tf, cs, dropped, kept, B = _synthetic_chain(seed, [0.0, 1e-15, -1e-15, 1e-11, -1e-11, 1e-3, -1e-3])
    at0 = np.abs(cs.arclength) == 0
    low = defect._conditioning_low(Tf, cs, kept, B, at0)
    assert np.array_equal(low, _old_low(Tf, cs, kept, B)) and 0 < low.sum() < low.size
    for a, b in zip(defect._node_limits(Tf, cs, dropped, kept, B), ref._node_limits(Tf, cs, dropped, kept, B)):
        assert _bits(a) == _bits(b)


@pytest.mark.parametrize("fail_on", ["anchors", "near", "every"])
def test_an_svd_failure_turns_the_test_off_as_before(fail_on, monkeypatch):
    """Where LAPACK's SVD fails for a batch the old code returned g = 0 everywhere (no point below
    0.25 x 0): the new code's SVD of the anchors or of the near items fails only if the old one of every
    point did, and then answers the same."""
    Tf, cs, dropped, kept, B = _synthetic_chain(5, [0.0, 1e-15, -1e-15])
    at0 = np.abs(cs.arclength) == 0
    real_svd = np.linalg.svd
    n_anchor = int(at0.sum())

    def failing(a, *args, **kw):
        if fail_on == "every" or (fail_on == "anchors" and a.shape[0] == n_anchor) or \
                (fail_on == "near" and a.shape[0] != n_anchor):
            raise np.linalg.LinAlgError("SVD did not converge")
        return real_svd(a, *args, **kw)

    monkeypatch.setattr(np.linalg, "svd", failing)
    new = defect._conditioning_low(Tf, cs, kept, B, at0)
    assert not new.any()
    if fail_on == "every":
        assert not _old_low(Tf, cs, kept, B).any()


def test_the_svd_of_an_item_does_not_depend_on_its_batch():
    """What ``_conditioning_low`` relies on: LAPACK's SVD of a subset gives each item the bits of the SVD
    of the whole batch (one LAPACK call per item)."""
    Jn, _ = _adversarial(7, 600)
    s = np.linalg.svd(Jn, compute_uv=False)
    idx = np.random.default_rng(1).permutation(Jn.shape[0])[:137]
    assert _bits(np.linalg.svd(Jn[idx], compute_uv=False)) == _bits(s[idx])
    assert _bits(np.linalg.svd(Jn[idx[:1]], compute_uv=False)) == _bits(s[idx[:1]])


def test_rows_gather_the_copies_balls():
    """``_Rows`` (the items of ``T`` by index) gives the balls of the copy ``T[rows]`` for every access
    the certification makes: items of items, slices, the (item, relation) gathers of balls and
    midpoints; ``_rows_of`` maps non-finite midpoints and NaN radii as ``Ball`` does."""
    rng = np.random.default_rng(11)
    mid = rng.standard_normal((9, 4, 3, 3))
    rad = np.abs(rng.standard_normal((9, 4, 3, 3))) * 1e-15
    mid[2, 1, 0, 2], mid[5, 3, 2, 2], rad[7, 0, 1, 1] = np.inf, np.nan, np.nan
    T = Ball._new(mid, rad)
    rows = rng.integers(0, 9, 40)
    R, C = defect._rows_of(T, rows), Ball(mid, rad)[rows]
    kept = rng.integers(0, 4, (40, 3))
    for idx in (np.arange(40), rng.permutation(40)[:17], slice(3, 29), np.flatnonzero(rng.random(40) < 0.5)):
        r, c = R[idx], C[idx]
        n = len(np.arange(40)[idx])
        a = np.arange(n)
        for key in ((a[None, :], kept[idx].T), (a, kept[idx][:, 0])):
            g, h = r[key], c[key]
            assert _bits(g.mid) == _bits(h.mid) and _bits(g.rad) == _bits(h.rad)
            assert _bits(r.mid[key]) == _bits(c.mid[key])
        rr = r[np.arange(n)[::-1]]
        assert _bits(rr[(np.arange(n), kept[idx][::-1, 1])].mid) == _bits(c[np.arange(n)[::-1]][(np.arange(n), kept[idx][::-1, 1])].mid)
