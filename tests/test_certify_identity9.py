"""cert9's certify speed-ups change no verdict and no number (issue 12 item 1).

The current certificate against the one of main fd58708 (tests/certify_reference9.py: the functions
cert9 changed, verbatim, installed in their place; the arb escalation's logic on its int8 arrays): the bisections of the certified tubes
(``algebra.defect._links``) run one level at a time as one batch, with the batches the recursion
made kept as groups for the fallbacks that act on a whole batch (a singular item's pseudo-inverse,
a non-finite Newton solve's least squares), the kept relations' coefficient balls of the tubes
and point tests stored contiguously, the arb
escalation's three-valued logic on Python ints, the faces' canonical rotations in one gather and the
submesh records from lists.  On the inputs of tests/test_certify_identity6.py and
tests/test_certify_identity8.py (flexible, rigid planar / skew, perturbed, multi-configuration
rigid meshes where the veto fires, the soundness union, Voss / T-net / translational nets of the
class rows' sizes) and on more catalogue classes the whole certificate must be identical -- equal
as dicts.  The grouped fallbacks are checked against the per-group computation on batches with
singular and non-finite items, and ``_links`` against the recursion bit for bit on the tubes of
real certificates, with items made singular.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.certificate as certificate
import algebra.defect as defect
import algebra.genericity as genericity
import algebra.submeshes as submeshes
import numeric.catalog as cat
from algebra.ball64 import Ball
from algebra.certificate import certify_sequence
from algebra.continuation import batched_pinv, batched_solve

sys.path.insert(0, str(Path(__file__).resolve().parent))
import certify_reference9 as ref  # noqa: E402
import test_certify_identity6 as cert6  # noqa: E402
import test_certify_identity8 as cert8  # noqa: E402

_DEFECT = ("_Kept", "_float_inverse", "_krawczyk_core", "_krawczyk", "_tube", "_chain_point", "_links")


def _as_before(monkeypatch):
    """fd58708's functions in place of the current ones."""
    for name in _DEFECT:
        monkeypatch.setattr(defect, name, getattr(ref, name))
    monkeypatch.setattr(certificate, "_submesh_records", ref._submesh_records)
    monkeypatch.setattr(submeshes, "_grid_submeshes", ref._grid_submeshes)
    monkeypatch.setattr(genericity, "_scalar", lambda dom: False)


def _net(name, rows, cols, n, seed, eps=None, **kw):
    q = cat.get(name, rows=rows, cols=cols, n_positions=n, seed=seed, **kw)
    if eps is not None:
        q = cat.perturb(q, eps, vertex=rows + 2, seed=seed)
    return (q.positions, q.faces, q.grid_shape, q.velocities)


#: more inputs: other classes, seeds and sizes than the earlier oracles' (the class rows' 13x13 nets, a
#: perturbed Voss net whose tubes fail and bisect, a skew rigid mesh, a flat-foldable and a Miura one)
MORE = {
    "voss 12x12 N=4 seed 8": lambda: (_net("voss_net", 12, 12, 4, 8), 1e-8),
    "t_net 12x12 N=4 seed 3": lambda: (_net("t_net", 12, 12, 4, 3), 1e-8),
    "voss 6x6 N=3 +1e-6 at 1e-8": lambda: (_net("voss_net", 6, 6, 3, 7, eps=1e-6), 1e-8),
    "translational 8x8 N=6 seed 2": lambda: (_net("translational_net", 8, 8, 6, 2), 1e-8),
    "rigid skew 6x6 single": lambda: (_net("rigid_skew", 6, 6, 1, 4, mode="single"), 1e-8),
    "miura 5x5 N=3": lambda: (_miura(5, 5, 3), 1e-8),
}


def _miura(rows, cols, n):
    q = cat.get("miura_ori", rows=rows, cols=cols, n_positions=n)
    return (q.positions, q.faces, q.grid_shape, q.velocities)


def _assert_identical(case, monkeypatch):
    return cert6.assert_case_identical(case, monkeypatch, _as_before)


@pytest.mark.parametrize("key", cert6.CASES)
def test_certificate_identical_to_fd58708(key, monkeypatch):
    cert6.assert_identical_to_old(key, monkeypatch, _as_before)


@pytest.mark.parametrize("key", list(cert8.EXTRA))
def test_class_like_certificate_identical_to_fd58708(key, monkeypatch):
    _assert_identical(cert8.EXTRA[key](), monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("key", list(MORE))
def test_more_certificates_identical_to_fd58708(key, monkeypatch):
    _assert_identical(MORE[key](), monkeypatch)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (else the comparisons would compare the new code with itself)."""
    calls = []

    def counted(*a, **k):
        calls.append(len(a))
        return ref._links(*a, **k)

    records = []

    def counted_records(*a, **k):
        records.append(1)
        return ref._submesh_records(*a, **k)

    (P, F, gs, V), tol = cert8.EXTRA["voss 5x5 N=3 +1e-7 at 1e-8"]()
    with monkeypatch.context() as m:
        _as_before(m)
        m.setattr(defect, "_links", counted)
        m.setattr(certificate, "_submesh_records", counted_records)
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    assert calls and records == [1]
    assert defect._links is not ref._links and defect._Kept is not ref._Kept
    assert certificate._submesh_records is not ref._submesh_records and genericity._scalar(genericity._ARB())


def _bits(a):
    a = np.asarray(a, np.float64)
    return a.shape, np.where(np.isnan(a), np.nan, a).view(np.int64).tobytes()


def _old_inverse(J0):
    """fd58708's inverse of one batch (``_float_inverse``'s and ``_tube``'s)."""
    with np.errstate(all="ignore"):
        try:
            return np.linalg.inv(J0)
        except np.linalg.LinAlgError:
            return batched_pinv(J0)


def _stack_with_bad_items(seed, n, singular=(), infinite=()):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, 4, 4))
    for i in singular:
        A[i, 3] = A[i, 0] * 2.0
    for i in infinite:
        A[i, 1, 2] = np.inf
    return A, rng.standard_normal((n, 4))


@pytest.mark.parametrize("singular,infinite", [((), ()), ((3,), ()), ((0, 9), ()), ((), (5,)), ((2,), (7,))])
def test_grouped_inverse_and_solve_are_the_per_group_ones(singular, infinite):
    """One call on the whole stack gives each group the bits of its own old call, where a group has a
    singular item (its pseudo-inverse / least squares for the whole group) and where none has."""
    A, b = _stack_with_bad_items(1, 12, singular, infinite)
    bounds = np.array([0, 3, 3, 8, 12])                         # an empty group too
    Af = np.where(np.isfinite(A), A, 0.0)
    Y = defect._grouped_inverse(Af, bounds)
    x = defect._grouped_solve(A, b, bounds)
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        if hi > lo:
            assert _bits(Y[lo:hi]) == _bits(_old_inverse(Af[lo:hi]))
            assert _bits(x[lo:hi]) == _bits(batched_solve(A[lo:hi], b[lo:hi]))
    assert _bits(defect._grouped_solve(A, b)) == _bits(batched_solve(A, b))
    assert _bits(defect._grouped_inverse(Af)) == _bits(_old_inverse(Af))


def _captured_links(case):
    """The arguments of every ``_links`` call of the certificate of ``case``."""
    seen = []
    orig = defect._links

    def capture(*a, **k):
        # (cert10: the coefficient balls come as ``defect._Rows``, the items of the submeshes' balls by index;
        # materialised here as the copy the certificate passed before, for the tests that edit them)
        Mb = a[0].T[a[0].rows] if isinstance(a[0], defect._Rows) else a[0]
        seen.append((Mb,) + tuple(a[1:]))
        return orig(*a, **k)

    (P, F, gs, V), tol = case
    defect._links = capture
    try:
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    finally:
        defect._links = orig
    return seen


def _with_items_singular(args, items):
    """``_links`` arguments with the kept relations of ``items`` zero (their Jacobians singular)."""
    Mb, kept = args[0], args[1]
    mid, rad = Mb.mid.copy(), Mb.rad.copy()
    mid[items] = 0.0
    rad[items] = 0.0
    return (Ball(mid, rad), kept) + tuple(args[2:])


_BISECTING = dict(cert8.EXTRA, **MORE)


@pytest.mark.parametrize("key", ["voss 12x12 N=4 velocities", "t_net 7x7 N=4 seed 5", "rigid skew 6x6 single",
                                 "miura 5x5 N=3"])
def test_links_are_the_recursion_s_bit_for_bit(key):
    """``_links`` level by level against fd58708's recursion on the tubes of a real certificate (where
    tubes fail and bisect), also with items whose Jacobians are singular (the whole-batch fallbacks)."""
    seen = [a for a in _captured_links(_BISECTING[key]()) if len(a) == 6]      # the certificate's own calls
    assert seen
    bisected = 0
    for args in seen:
        new, old = defect._links(*args), ref._links(*args)
        assert np.array_equal(new, old)
        Mb, kept, xa, boxa, xb, boxb = args[:6]
        first = ref._tube(Mb, kept, boxa, boxb, xa)
        bisected += int((~first & np.isfinite(boxa.rad).all(1) & np.isfinite(boxb.rad).all(1)).sum())
        n = args[2].shape[0]
        for items in ([0], [n // 2, n - 1]):
            bad = _with_items_singular(args, items)
            assert np.array_equal(defect._links(*bad), ref._links(*bad))
    assert bisected > 0                     # the bisections ran


def test_kept_relations_are_the_strided_ones_bit_for_bit():
    """``_Kept``'s contiguous coefficient balls give the values and Jacobians of fd58708's strided views,
    bit for bit (non-finite and NaN coefficients included)."""
    rng = np.random.default_rng(3)
    P = 40
    mid = rng.standard_normal((P, 4, 3, 3))
    rad = np.abs(rng.standard_normal((P, 4, 3, 3))) * 1e-15
    mid[3, 1, 2, 0] = np.inf
    rad[7, 0, 1, 1] = np.nan
    Mb = Ball(mid, rad)
    kept = np.array([[k for k in range(4) if k != d] for d in rng.integers(0, 4, P)])
    X = Ball(rng.standard_normal((P, 4)), np.full((P, 4), 1e-9))
    new, old = defect._Kept(Mb, kept), ref._Kept(Mb, kept)
    for a, b in ((new, old), (new.take(np.arange(0, P, 3)), old.take(np.arange(0, P, 3)))):
        va, vb = a.values(X[:a.n]), b.values(X[:b.n])
        assert _bits(va.mid) == _bits(vb.mid) and _bits(va.rad) == _bits(vb.rad)
        (ja, jra), (jb, jrb) = a.jacobian(X[:a.n]), b.jacobian(X[:b.n])
        assert _bits(ja) == _bits(jb) and _bits(jra) == _bits(jrb)


def _take_args(args, sel):
    Mb, kept, xa, boxa, xb, boxb = args
    return (Mb[sel], kept[sel], xa[sel], boxa[sel], xb[sel], boxb[sel])


@pytest.mark.parametrize("singular", [(), (5,), (1, 40)])
def test_tubes_and_points_in_groups_are_each_group_s_own(singular, monkeypatch):
    """``_tube`` and ``_chain_point`` on several groups at once (``bounds``) against fd58708's functions on
    each group alone, bit for bit, with items whose Jacobians are singular in some groups (their group's
    pseudo-inverse / least-squares fallback) and not in others."""
    args = [a for a in _captured_links(cert8.EXTRA["voss 12x12 N=4 velocities"]()) if len(a) == 6][0]
    args = _take_args(args, np.arange(60))
    if singular:
        args = _with_items_singular(args, list(singular))
    Mb, kept, xa, boxa, xb, boxb = args
    bounds = np.array([0, 4, 4, 30, 60])
    pinv_calls = []

    def spy(J):
        pinv_calls.append(J.shape[0])
        return batched_pinv(J)
    monkeypatch.setattr(defect, "batched_pinv", spy)
    ok = defect._tube(Mb, kept, boxa, boxb, xa, bounds)
    chord = boxb.mid - boxa.mid
    sd = chord / np.linalg.norm(chord, axis=1, keepdims=True)
    x0 = 0.5 * (xa + xb)
    x, okp, box = defect._chain_point(Mb, kept, x0, sd, bounds)
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        if hi == lo:
            continue
        g = slice(lo, hi)
        assert np.array_equal(ok[g], ref._tube(Mb[g], kept[g], boxa[g], boxb[g], xa[g]))
        xr, okr, boxr = ref._chain_point(Mb[g], kept[g], x0[g], sd[g])
        assert _bits(x[g]) == _bits(xr) and np.array_equal(okp[g], okr)
        assert _bits(box.mid[g]) == _bits(boxr.mid) and _bits(box.rad[g]) == _bits(boxr.rad)
    if singular:          # the singular items' groups (or their untested rest) took the fallback, never the whole batch
        assert not okp[list(singular)].any()
        assert pinv_calls and max(pinv_calls) <= 30 and set(pinv_calls) & {4, 26, 30}
    else:
        assert not pinv_calls


def test_scalar_conditions_are_the_array_ones(monkeypatch):
    """The arb escalation's three-valued logic on Python ints (``algebra.genericity._scalar``) against the
    int8 arrays of one item (fd58708's path, unchanged below it): mesh conditions, sample conditions and
    property (A) equal on 400 random arb inputs (exact zeros, balls containing 0, repeated samples)."""
    import flint

    import algebra.genericity as genericity
    from algebra.domains import arb_domain

    dom = arb_domain(128)
    pool = [flint.arb(0), flint.arb(1.5), flint.arb(-2.0, 0.1), flint.arb(0.0, 1e-3), flint.arb(1e-20, 1e-19),
            flint.arb(3.0, 4.0), flint.arb(-0.25), flint.arb(0.5, 1e-30)]
    rng = np.random.default_rng(9)
    pick = lambda: pool[int(rng.integers(len(pool)))]      # noqa: E731
    fast = lambda d: isinstance(d, genericity._ARB)        # noqa: E731
    for _ in range(400):
        T = [[[pick() for _ in range(3)] for _ in range(3)] for _ in range(4)]
        F = [[pick() for _ in range(5)] for _ in range(5)]
        G = [[pick() for _ in range(5)] for _ in range(5)]
        for P in (F, G):
            if rng.random() < 0.15:          # C4 / D4 identically 0
                P[4] = [flint.arb(0)] * 5
        samples = [tuple(pick() for _ in range(4)) for _ in range(int(rng.integers(0, 4)))]
        out = {}
        for name, scalar in (("new", fast), ("old", lambda d: False)):
            monkeypatch.setattr(genericity, "_scalar", scalar)
            mc = genericity.mesh_conditions(dom, T, F, G)
            sc = [genericity.sample_conditions(dom, T, F, G, s) for s in samples]
            pa = genericity.property_A(dom, samples)
            out[name] = ({k: v.tolist() for k, v in mc.items()}, [{k: v.tolist() for k, v in s.items()} for s in sc],
                         pa.tolist(), pa.dtype)
        assert out["new"] == out["old"]


@pytest.mark.parametrize("rows,cols,mirror", [(4, 4, False), (13, 13, False), (7, 11, True), (21, 21, True), (5, 9, False)])
def test_grid_submeshes_are_fd58708_s(rows, cols, mirror):
    """``_grid_submeshes`` (the faces' canonical rotations in one gather) against fd58708's (``np.roll`` per
    face): the same submesh indices, central faces and origins, both orientations of the faces; the same
    outcome where a face does not match the grid."""
    from algebra import submeshes
    from algebra.errors import AlgebraInputError

    G = np.arange(rows * cols).reshape(rows, cols)
    F = np.stack([G[:-1, :-1], G[:-1, 1:], G[1:, 1:], G[1:, :-1]], -1).reshape(-1, 4)
    if mirror:
        F = F[:, ::-1]
    F = np.roll(F, 1, axis=1)[np.random.default_rng(rows).permutation(F.shape[0])]
    for a, b in zip(submeshes._grid_submeshes(F, G), ref._grid_submeshes(F, G)):
        assert np.array_equal(a, b) and a.dtype == b.dtype
    bad = F.copy()
    bad[0] = bad[0][[0, 2, 1, 3]]                     # a face whose corners do not go round
    for f in (submeshes._grid_submeshes, ref._grid_submeshes):
        try:
            out = f(bad, G)
        except (AlgebraInputError, KeyError) as exc:      # (fd58708 lets a KeyError out of the first branch)
            out = f"{type(exc).__name__}: {exc}"
        if f is submeshes._grid_submeshes:
            first = out
    assert type(first) is type(out)
    assert (first == out) if isinstance(out, str) else all(np.array_equal(a, b) for a, b in zip(first, out))
