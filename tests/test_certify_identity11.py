"""cert11's speed-ups of the defect change no bit and no record (issue 12 item 1).

Against main bbcd02e's functions (tests/certify_reference11.py, verbatim, installed in their place):

- the Jacobian stacks filled through one flat index per column pair (``continuation.put_pairs``) instead
  of three-array fancy indexing (``continuation._kept_jacobian``, ``_corrector``; ``defect._system_float``,
  ``_Kept.jacobian``);
- the kept relations' coefficient balls gathered coefficient-major from a per-``_rows_of`` copy of ``T``
  (``defect._Rows.kept_coefficients``; ``_Kept``, ``_gather_float``);
- the node test's minor signs computed only for the test used, and the negative one only where the positive
  one failed (``defect._minor_signs``, ``_sigma_decided``);
- the data's stretch without a loop over submeshes (``defect._target_range``);
- the gap bounds' float evaluations on contiguous coefficient copies (``defect._gap_bounds``);

the whole certificate is identical (equal as dicts) on the inputs of tests/test_certify_identity6.py,
test_certify_identity8.py and (slow) test_certify_identity9.py, and each function's output is the old one
bit for bit on real and adversarial inputs (signed zeros, NaN, infinities, ties).
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.continuation as continuation
import algebra.defect as defect
from algebra.ball64 import Ball
from algebra.certificate import certify_sequence
from algebra.continuation import ChainSamples

sys.path.insert(0, str(Path(__file__).resolve().parent))
import certify_reference11 as ref  # noqa: E402
import test_certify_identity6 as cert6  # noqa: E402
import test_certify_identity8 as cert8  # noqa: E402
import test_certify_identity9 as cert9  # noqa: E402
import test_certify_identity10 as cert10  # noqa: E402

_CONTINUATION = ("_kept_jacobian", "_corrector")
_DEFECT = ("_gather_float", "_system_float", "_Kept", "_target_range", "_minor_signs", "_sigma_decided", "_gap_bounds")


def _as_before(monkeypatch):
    """bbcd02e's functions in place of the current ones."""
    for name in _CONTINUATION:
        monkeypatch.setattr(continuation, name, getattr(ref, name))
    for name in _DEFECT:
        monkeypatch.setattr(defect, name, getattr(ref, name))


def _bits(a):
    a = np.asarray(a, np.float64)
    return a.shape, a.view(np.int64).tobytes()


@pytest.mark.parametrize("key", cert6.CASES)
def test_certificate_identical_to_bbcd02e(key, monkeypatch):
    cert6.assert_identical_to_old(key, monkeypatch, _as_before)


@pytest.mark.parametrize("key", list(cert8.EXTRA))
def test_class_like_certificate_identical_to_bbcd02e(key, monkeypatch):
    cert6.assert_case_identical(cert8.EXTRA[key](), monkeypatch, _as_before)


@pytest.mark.slow
@pytest.mark.parametrize("key", list(cert9.MORE))
def test_more_certificates_identical_to_bbcd02e(key, monkeypatch):
    cert6.assert_case_identical(cert9.MORE[key](), monkeypatch, _as_before)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (else the comparisons above compare the new code with itself)."""
    seen = set()

    def spying(name, f):
        def w(*a, **k):
            seen.add(name)
            return f(*a, **k)
        return w

    (P, F, gs, V), tol = cert8.EXTRA["voss 12x12 N=4 velocities"]()
    with monkeypatch.context() as m:
        _as_before(m)
        for name in ("_kept_jacobian", "_corrector"):
            m.setattr(continuation, name, spying(name, getattr(ref, name)))
        for name in ("_gather_float", "_system_float", "_target_range", "_sigma_decided", "_gap_bounds"):
            m.setattr(defect, name, spying(name, getattr(ref, name)))
        m.setattr(ref, "_minor_signs", spying("_minor_signs", ref._minor_signs))
        m.setattr(ref._Kept, "jacobian", spying("_Kept", ref._Kept.jacobian))
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    assert seen == {"_kept_jacobian", "_corrector", "_gather_float", "_system_float", "_target_range",
                    "_sigma_decided", "_minor_signs", "_Kept", "_gap_bounds"}
    assert defect._Kept is not ref._Kept and continuation._corrector is not ref._corrector


def _special(rng, shape):
    """Random floats with signed zeros, NaN and infinities among them."""
    x = rng.standard_normal(shape) * 10.0 ** rng.integers(-5, 5, shape)
    u = rng.random(shape)
    x[u < 0.08] = -0.0
    x[(u >= 0.08) & (u < 0.14)] = 0.0
    x[(u >= 0.14) & (u < 0.16)] = np.nan
    x[(u >= 0.16) & (u < 0.18)] = np.inf
    x[(u >= 0.18) & (u < 0.2)] = -np.inf
    return x


@pytest.mark.parametrize("seed", [0, 1])
def test_put_pairs_is_the_fancy_index_assignment(seed):
    """Both layouts the callers use ((m, 3) values with (m, 1) x (1, 3) rows, and (3, P) with (1, P) x
    (3, 1)), onto zeros (``+ 0.0``, as the old ``=``/``+=``) and onto a filled stack: the same bits."""
    rng = np.random.default_rng(seed)
    X, Y = np.asarray(ref._XV), np.asarray(ref._YV)
    for m in (1, 7, 300):
        kept = rng.integers(0, 4, (m, 3))
        gx, gy = _special(rng, (m, 3)), _special(rng, (m, 3))
        rows, r3 = np.arange(m)[:, None], np.arange(3)[None, :]
        for shape, fill in (((m, 3, 4), None), ((m, 4, 4), _special(rng, (m, 4)))):
            old, new = np.zeros(shape), np.zeros(shape)
            if fill is not None:
                old[:, 3] = new[:, 3] = fill
            old[rows, r3, X[kept]] = gx + 0.0
            old[rows, r3, Y[kept]] = gy + 0.0
            continuation.put_pairs(new, continuation.pair_positions(shape, rows, r3, X[kept], Y[kept]), gx, gy)
            assert _bits(new) == _bits(old)
        # the relation-major layout of algebra.defect (a += onto zeros)
        a, r3t = np.arange(m)[None, :], np.arange(3)[:, None]
        dx, dy = _special(rng, (3, m)), _special(rng, (3, m))
        old, new = np.zeros((m, 4, 4)), np.zeros((m, 4, 4))
        old[a, r3t, X[kept.T]] += dx
        old[a, r3t, Y[kept.T]] += dy
        continuation.put_pairs(new, continuation.pair_positions(new.shape, a, r3t, X[kept.T], Y[kept.T]), dx, dy)
        assert _bits(new) == _bits(old)
    with pytest.raises(ValueError):
        continuation.put_pairs(np.zeros((4, 8, 4))[:, ::2], (np.array([0]), np.array([1])), np.ones(1), np.ones(1))


def _coefficients(rng, B):
    mid = _special(rng, (B, 4, 3, 3))
    rad = np.abs(_special(rng, (B, 4, 3, 3))) * 1e-12
    return Ball(mid, rad)


@pytest.mark.parametrize("seed", [2, 3])
def test_kept_relations_gathered_coefficient_major_are_the_copies(seed):
    """``_Kept`` and ``_gather_float`` on ``_Rows`` (gathered from the coefficient-major copy) against the
    reference on the copy ``T[rows]``, with non-finite coefficients, repeated rows, derived ``R[idx]``: the
    same balls, values and Jacobians at random boxes, bit for bit."""
    rng = np.random.default_rng(seed)
    B, P = 9, 400
    T = _coefficients(rng, B)
    rows = rng.integers(0, B, P)
    kept = np.sort(np.argsort(rng.random((P, 4)), axis=1)[:, :3], axis=1)
    R = defect._rows_of(T, rows)
    C = Ball(T.mid, T.rad)[rows]
    for Rs, Cs, ks in ((R, C, kept), (R[np.arange(0, P, 3)], C[np.arange(0, P, 3)], kept[::3])):
        new, old = defect._Kept(Rs, ks), ref._Kept(Cs, ks)
        for i in range(3):
            for j in range(3):
                assert _bits(new.M[i][j].mid) == _bits(old.M[i][j].mid)
                assert _bits(new.M[i][j].rad) == _bits(old.M[i][j].rad)
        n = ks.shape[0]
        X = Ball(rng.standard_normal((n, 4)), np.abs(rng.standard_normal((n, 4))) * 1e-6)
        for a, b in zip(new.jacobian(X), old.jacobian(X)):
            assert _bits(a) == _bits(b)
        assert _bits(new.values(X).mid) == _bits(old.values(X).mid)
        gn, go = defect._gather_float(Rs.mid, ks), ref._gather_float(Cs.mid, ks)
        for i in range(3):
            for j in range(3):
                assert _bits(gn[0][i][j]) == _bits(go[0][i][j])
        assert np.array_equal(gn[1], go[1]) and np.array_equal(gn[2], go[2])
        x, sd = _special(rng, (n, 4)), rng.standard_normal((n, 4))
        for a, b in zip(defect._system_float(Rs.mid, ks, x, sd, x), ref._system_float(Cs.mid, ks, x, sd, x)):
            assert _bits(a) == _bits(b)


@pytest.mark.parametrize("seed", [4, 5])
def test_continuation_kernels_are_bbcd02e_s(seed):
    """``_kept_jacobian`` and the corrector (stacked and unstacked trigonometric forms) bit for bit."""
    rng = np.random.default_rng(seed)
    for m in (3, 40, continuation.STACKED_MAX_ITEMS + 5):
        T = rng.standard_normal((m, 4, 3, 3))
        kept = np.sort(np.argsort(rng.random((m, 4)), axis=1)[:, :3], axis=1)
        g = continuation._gather_kept(T, kept)
        psi = rng.uniform(-3, 3, (m, 4))
        psi[0, 0] = np.nan
        for a, b in zip(continuation._kept_jacobian(g, psi), ref._kept_jacobian(g, psi)):
            assert _bits(a) == _bits(b)
        t0 = rng.standard_normal((m, 4))
        assert _bits(continuation._corrector(g, psi, t0)) == _bits(ref._corrector(g, psi, t0))


def _chain(rng, B, n, ties=False):
    item = np.concatenate([np.arange(B), rng.integers(0, B, B * n)])
    psi = rng.uniform(-2, 2, (item.size, 4))
    if ties:
        psi = np.round(psi, 1)                          # many equal distances: the first one counts
    s = np.concatenate([np.zeros(B), rng.uniform(-3, 3, B * n)])
    s[B:B + 5] = -0.0
    return ChainSamples(psi, np.zeros_like(psi), item, s, np.ones((B, 2)), np.zeros((B, 2), int), None)


@pytest.mark.parametrize("seed", [6, 7, 8])
def test_target_range_is_bbcd02e_s(seed):
    """Random chains (unsorted items, signed zeros), ties of distances, a target at a chain point, and a
    NaN distance (the per-submesh loop): the same ranges, bit for bit."""
    rng = np.random.default_rng(seed)
    B = 12
    for ties in (False, True):
        cs = _chain(rng, B, 20, ties)
        targets = rng.uniform(-2, 2, (5, B, 4))
        if ties:
            targets = np.round(targets, 1)
        targets[0, 3] = cs.psi[np.flatnonzero(cs.item == 3)[-1]]
        psi0 = cs.psi[:B]
        for tg in (targets, targets[:1]):
            for a, b in zip(defect._target_range(cs, B, psi0, tg, 0.1, 0.05), ref._target_range(cs, B, psi0, tg, 0.1, 0.05)):
                assert _bits(a) == _bits(b)
        bad = targets.copy()
        bad[2, 5, 1] = np.nan
        for a, b in zip(defect._target_range(cs, B, psi0, bad, 0.1, 0.05), ref._target_range(cs, B, psi0, bad, 0.1, 0.05)):
            assert _bits(a) == _bits(b)
    assert _bits(defect._target_range(cs, B, psi0, None, 0.1, 0.05)[0]) == _bits(ref._target_range(cs, B, psi0, None, 0.1, 0.05)[0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sigma_decided_is_bbcd02e_s(seed):
    """On cert10's adversarial Jacobians (rank-deficient, zero, scales 1e+-150, thresholds at the singular
    value, 0, negative, inf, NaN): the same decisions as computing both minor tests everywhere."""
    Jn, thr = cert10._adversarial(seed)
    for a, b in zip(defect._sigma_decided(Jn, thr), ref._sigma_decided(Jn, thr)):
        assert np.array_equal(a, b)
    G = [[None] * 3 for _ in range(3)]
    rng = np.random.default_rng(seed)
    for i in range(3):
        for j in range(i, 3):
            G[i][j] = G[j][i] = _special(rng, 500)
    t = _special(rng, 500)
    pos, neg = ref._minor_signs(G, t)
    assert np.array_equal(defect._minor_signs(G, t, True), pos)
    assert np.array_equal(defect._minor_signs(G, t, False), neg)


@pytest.mark.parametrize("seed", [9, 10])
def test_gap_bounds_are_bbcd02e_s(seed):
    """Random relations and boxes (some certified, some not, wide and exact boxes, a few non-finite
    coefficients), on ``_Rows`` and on a plain Ball: the same lower / upper bounds and estimates, bit for
    bit; and on the boxes of a real certificate's chain points."""
    rng = np.random.default_rng(seed)
    B, P = 7, 600
    T = _coefficients(rng, B)
    T.mid[np.isnan(T.mid)] = 1.0
    rows = rng.integers(0, B, P)
    d = rng.integers(0, 4, P)
    box = Ball(rng.uniform(-1.5, 1.5, (P, 4)), np.abs(rng.standard_normal((P, 4))) * 10.0 ** rng.integers(-16, -4, (P, 1)))
    box.rad[:20] = 0.0
    ok = rng.random(P) < 0.8
    for Mb in (defect._rows_of(T, rows), Ball(T.mid, T.rad)[rows]):
        for a, b in zip(defect._gap_bounds(Mb, d, box, ok), ref._gap_bounds(Mb, d, box, ok)):
            assert _bits(a) == _bits(b)
    seen = []
    orig = defect._gap_bounds

    def capture(*a):
        seen.append(a)
        return orig(*a)

    (P_, F, gs, V), tol = cert8.EXTRA["voss 12x12 N=4 velocities"]()
    defect._gap_bounds = capture
    try:
        certify_sequence(P_, F, gs, tol=tol, velocities=V)
    finally:
        defect._gap_bounds = orig
    assert seen
    for args in seen:
        for a, b in zip(defect._gap_bounds(*args), ref._gap_bounds(*args)):
            assert _bits(a) == _bits(b)
