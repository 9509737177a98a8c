"""cont7's certify speed-ups change no verdict and no number (issue 12 item 1).

The current certificate against the one of commit f15ca04 (tests/certify_reference7.py: the float
continuation of algebra/continuation.py verbatim, installed in its place), on the inputs of
tests/test_certify_identity6.py (flexible, rigid, perturbed, multi-configuration, skew, degenerate,
at the tolerances where the algebraic veto and the arb escalation decide): the whole certificate
(verdict, proof, reasons, every bound, every chain point count, every submesh record) must be
identical -- equal as dicts.  The followed chains themselves are compared bit for bit (int64 views),
on small and large batches (both sides of ``STACKED_MAX_ITEMS``), and the LAPACK gufunc calls
against numpy.linalg's, singular and non-finite systems included.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.certificate as certificate
import algebra.continuation as continuation
import algebra.defect as defect
import numeric.catalog as cat
from algebra.certificate import certify_sequence
from algebra.genericity import UNDECIDED

sys.path.insert(0, str(Path(__file__).resolve().parent))
import certify_reference7 as ref  # noqa: E402
import test_certify_identity as kern4  # noqa: E402
import test_certify_identity6 as cert6  # noqa: E402

_CONTINUATION = ("chain_jacobian", "_gather_kept", "_kept_jacobian", "batched_solve", "null_vector", "follow_chain")
_DEFECT = ("chain_jacobian", "batched_solve", "follow_chain")


def _as_before(monkeypatch):
    """f15ca04's float continuation in place of the current one (in algebra.continuation and where
    algebra.defect imported it), and its genericity stage (the arb escalation from the first precision
    for every submesh)."""
    monkeypatch.setattr(certificate, "_genericity", ref._genericity)
    for name in _CONTINUATION:
        monkeypatch.setattr(continuation, name, getattr(ref, name))
    for name in _DEFECT:
        monkeypatch.setattr(defect, name, getattr(ref, name))


@pytest.mark.parametrize("key", cert6.CASES)
def test_certificate_identical_to_f15ca04(key, monkeypatch):
    cert6.assert_identical_to_old(key, monkeypatch, _as_before)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (else the comparison above would compare the new code with itself)."""
    calls = []

    def counted(*a, **k):
        calls.append(1)
        return ref.follow_chain(*a, **k)

    escalations = []
    old_escalate = ref._escalate

    def counted_escalation(*a, **k):
        escalations.append(1)
        return old_escalate(*a, **k)

    q = cat.get("voss_net", rows=4, cols=4, seed=3, n_positions=2)
    with monkeypatch.context() as m:
        _as_before(m)
        m.setattr(defect, "follow_chain", counted)
        m.setattr(ref, "_escalate", counted_escalation)
        certify_sequence(q.positions, q.faces, q.grid_shape)
    assert calls == [1] and len(escalations) > 0
    assert defect.follow_chain is continuation.follow_chain is not ref.follow_chain
    assert certificate._genericity is not ref._genericity


def _bits(a):
    """dtype, shape and the bits of every number (signed zeros, infinities), NaNs as one canonical NaN: the
    sign of a NaN is not even reproducible between numpy's loops for one operation (x86 passes on the
    first operand's NaN, and a compiled loop may commute a sum; seen for the old code's relation sums at
    5 items), and no NaN reaches a record (the continuation drops non-finite points and zeroes
    non-finite matrix entries before a solve)."""
    a = np.asarray(a)
    if a.dtype != np.float64:
        return a.dtype, a.shape, a.tobytes()
    return a.dtype, a.shape, np.where(np.isnan(a), np.nan, a).view(np.int64).tobytes()


def _same_chains(a, b):
    for f in ("psi", "tangent", "item", "arclength", "reach", "stop"):
        assert _bits(getattr(a, f)) == _bits(getattr(b, f)), f


def _chain_inputs(name, rows, n, seed, monkeypatch):
    """The (T, psi0) the certificate follows its chains from (captured from a certify call)."""
    seen = []

    def capture(T, psi0, *a, **k):
        seen.append((T, psi0))
        return continuation.follow_chain(T, psi0, *a, **k)

    q = cat.get(name, rows=rows, cols=rows, seed=seed, n_positions=n)
    with monkeypatch.context() as m:
        m.setattr(defect, "follow_chain", capture)
        certify_sequence(q.positions, q.faces, q.grid_shape)
    return seen[0]


@pytest.mark.parametrize("name,rows,seed", [("translational_net", 3, 3), ("voss_net", 6, 5), ("t_net", 5, 2),
                                            ("translational_net", 14, 7)])
def test_follow_chain_bit_for_bit(name, rows, seed, monkeypatch):
    """Chains of 1, 16, 9 and 169 submeshes (2 to 338 items: both sides of STACKED_MAX_ITEMS), every
    dropped relation, long and short ranges, a coarse and a fine step."""
    T, psi0 = _chain_inputs(name, rows, 2, seed, monkeypatch)
    B = T.shape[0]
    for drop in range(4):
        kept = np.tile(np.array([k for k in range(4) if k != drop]), (B, 1))
        for length, step in ((0.3, None), (2.5, 0.05), (np.linspace(0.1, 1.0, B), None)):
            new = continuation.follow_chain(T, psi0, kept, length, max_step=step)
            old = ref.follow_chain(T, psi0, kept, length, max_step=step)
            _same_chains(new, old)
    assert B * 2 > continuation.STACKED_MAX_ITEMS or rows < 14


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_kept_jacobian_and_null_vector_bit_for_bit_special_values():
    """The stacked relation evaluation and the minors on NaN, infinite, signed-zero and huge angles
    (NaN positions compared, not NaN signs: :func:`_bits`)."""
    rng = np.random.default_rng(7)
    for m in (1, 2, 5, 40, 97, 130, 300):
        T = rng.normal(size=(m, 4, 3, 3)) * 10.0 ** rng.integers(-3, 4, size=(m, 4, 1, 1))
        psi = rng.uniform(-3.2, 3.2, size=(m, 4))
        psi.ravel()[rng.integers(0, psi.size, size=min(3, psi.size))] = [np.nan, np.inf, -0.0][:min(3, psi.size)]
        kept = np.array([rng.permutation(4)[:3] for _ in range(m)])
        Rn, Jn = continuation.chain_jacobian(T, psi, kept)
        Ro, Jo = ref.chain_jacobian(T, psi, kept)
        assert _bits(Rn) == _bits(Ro) and _bits(Jn) == _bits(Jo)
        with np.errstate(all="ignore"):
            for a, b in zip(continuation.null_vector(Jn), ref.null_vector(Jo)):
                assert _bits(a) == _bits(b)


def test_batched_solve_equals_numpy_linalg_solve():
    """The gufunc call against numpy.linalg.solve: regular, singular (the per-item fallback) and non-finite."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 4, 4))
    b = rng.normal(size=(6, 4))
    assert _bits(continuation.batched_solve(A, b)) == _bits(ref.batched_solve(A, b))
    assert _bits(continuation.batched_solve(A, b)) == _bits(np.linalg.solve(A, b[..., None])[..., 0])
    S = A.copy()
    S[2, 3] = S[2, 0]                      # singular item: numpy raises, the gufunc gives NaN; both fall back
    N = A.copy()
    N[4, 1, 1] = np.inf
    H = A * 1e300                          # overflow in the solution
    for X in (S, N, H):
        with np.errstate(all="ignore"):
            assert _bits(continuation.batched_solve(X, b)) == _bits(ref.batched_solve(X, b))
    D = rng.normal(size=(5, 4, 3, 3))
    assert _bits(continuation._det(D)) == _bits(np.linalg.det(D))


# ----------------------------------------------------------------------------- the arb escalation's start
def _submesh_boxes():
    """(label, P0, Psamples, index rows) of Voss, T-net, Miura, translational, flat-foldable, rigid and perturbed
    meshes (planar and skew faces)."""
    from algebra.submeshes import find_submeshes
    meshes = [("voss 6x6", cat.get("voss_net", rows=6, cols=6, seed=3, n_positions=3)),
              ("voss 5x5 seed 9", cat.get("voss_net", rows=5, cols=5, seed=9, n_positions=2)),
              ("t_net 5x5", cat.get("t_net", rows=5, cols=5, seed=1, n_positions=3)),
              ("miura 3x5", cat.get("miura_ori", rows=3, cols=5, n_positions=2)),
              ("translational 4x4", cat.get("translational_net", rows=4, cols=4, seed=2, n_positions=2)),
              ("flat_foldable", cat.get("flat_foldable_3x3", seed=4, n_positions=2)),
              ("rigid skew 4x4", cat.get("rigid_skew", rows=4, cols=4, seed=8, mode="single"))]
    for name, eps, s in (("voss_net", 1e-6, 3), ("t_net", 1e-9, 6), ("miura_ori", 1e-11, 4)):
        P, F, gs, _ = kern4._perturbed(name, eps, s)
        meshes.append((f"{name}+{eps:g}", type("Q", (), {"positions": P, "faces": F, "grid_shape": gs})))
    for label, q in meshes:
        sub = find_submeshes(q.faces, q.positions.shape[1], q.grid_shape)
        yield label, q.positions[0], q.positions, sub.index


@pytest.mark.parametrize("delta", [1e-12, 1e-9, 1e-6, 0.0])
def test_proven_undecided_submeshes_escalate_to_the_same_answer(delta):
    """Where algebra.zero_crossing proves (32) or (32') undecided at every precision: the first precision
    alone indeed leaves one of them undecided (the theorem, checked in arb), and the escalation from the last
    precision returns what f15ca04's full escalation returns.  Where it proves nothing, nothing changes."""
    from algebra.zero_crossing import undecided_at_every_precision
    proven_total = 0
    for label, P0, PS, index in _submesh_boxes():
        proven = undecided_at_every_precision(P0, index, delta)
        assert proven.shape == (len(index),) and proven.dtype == bool
        proven_total += int(proven.sum())
        for b in range(min(len(index), 6)):
            old = ref._escalate(P0, PS, index[b], delta)
            new = certificate._escalate(P0, PS, index[b], delta, last_only=bool(proven[b]))
            assert new == old, (label, b)
            if proven[b]:
                first = _first_precision_only(P0, PS, index[b], delta)
                assert UNDECIDED in (first["(32) B20,B00,A02 != 0"], first["(32') D20,C02,C00 != 0"]), (label, b)
    if delta == 0.0:
        assert proven_total == 0           # a point box has no sign change: nothing is proven
    elif delta <= 1e-9:
        assert proven_total > 0            # the Voss nets' (32) vanish to the data's precision


def _first_precision_only(P0, PS, index, delta):
    from algebra.genericity import mesh_conditions
    from algebra.domains import arb_domain
    from algebra.bricard import submesh_relations
    from algebra.resultants import res_F, res_G
    import flint
    dom = arb_domain(certificate.ESCALATION_PRECISIONS[0])
    Q = [tuple(flint.arb(x, float(delta)) for x in q) for q in np.asarray(P0)[np.asarray(index)].tolist()]
    with dom.context():
        sysa = submesh_relations(dom, Q)
        mc = mesh_conditions(dom, sysa.T, res_F(sysa.T[0], sysa.T[1]), res_G(sysa.T[2], sysa.T[3]))
    return {k: int(v[0]) for k, v in mc.items()}


def test_zero_crossing_needs_both_signs_and_a_guard():
    """No proof without a sign change: a rigid skew submesh (no coefficient of (32) near 0) and
    a box of radius 0 prove nothing; a NaN coordinate proves nothing."""
    from algebra.submeshes import find_submeshes
    from algebra.zero_crossing import undecided_at_every_precision
    q = cat.get("rigid_skew", rows=3, cols=3, seed=8, mode="single")
    sub = find_submeshes(q.faces, q.positions.shape[1], q.grid_shape)
    assert not undecided_at_every_precision(q.positions[0], sub.index, 1e-12).any()
    v = cat.get("voss_net", rows=4, cols=4, seed=3, n_positions=2)
    sv = find_submeshes(v.faces, v.positions.shape[1], v.grid_shape)
    assert undecided_at_every_precision(v.positions[0], sv.index, 1e-12).all()
    assert not undecided_at_every_precision(v.positions[0], sv.index, 0.0).any()
    P = v.positions[0].copy()
    P[sv.index[0, 5], 0] = np.nan
    with np.errstate(all="ignore"):
        assert not undecided_at_every_precision(P, sv.index[:1], 1e-12).any()
    assert undecided_at_every_precision(P, sv.index[:0], 1e-12).shape == (0,)


def test_zero_crossing_conditions_are_the_genericity_stage_s():
    """The names and coefficients of (32), (32') in algebra.zero_crossing are those of
    algebra.genericity.mesh_conditions and of the certificate's coefficient table."""
    from algebra.certificate import _NAMED
    from algebra.zero_crossing import CONDITIONS_32
    assert set(CONDITIONS_32) == {"(32) B20,B00,A02 != 0", "(32') D20,C02,C00 != 0"}
    names = {"(32) B20,B00,A02 != 0": ("B20", "B00", "A02"), "(32') D20,C02,C00 != 0": ("D20", "C02", "C00")}
    for k, coefs in CONDITIONS_32.items():
        assert tuple(_NAMED[n] for n in names[k]) == coefs
    # functionally: mesh_conditions' (32), (32') are the conjunctions of these coefficients' "!= 0"
    from algebra.ball64 import Ball
    from algebra.bricard import submesh_relations
    from algebra.domains import BALL64
    from algebra.genericity import mesh_conditions, tri, tri_all
    from algebra.resultants import res_F, res_G
    from algebra.submeshes import find_submeshes
    q = cat.get("voss_net", rows=4, cols=4, seed=3, n_positions=2)
    sub = find_submeshes(q.faces, q.positions.shape[1], q.grid_shape)
    X = q.positions[0][sub.index]
    for r in (0.0, 1e-12):
        T = submesh_relations(BALL64, [tuple(Ball(X[:, p, e], np.full(len(sub), r)) for e in range(3))
                                       for p in range(16)]).T
        mc = mesh_conditions(BALL64, T, res_F(T[0], T[1]), res_G(T[2], T[3]))
        for k, coefs in CONDITIONS_32.items():
            assert np.array_equal(mc[k], tri_all(*[tri(BALL64, T[a][i][j]) for a, i, j in coefs]))


def test_voss_escalations_start_at_the_last_precision(monkeypatch):
    """The shortcut is taken where it should be: on a Voss net every escalated submesh has (32) vanishing to
    the data's precision, and every one starts at the last precision."""
    flags = []
    real = certificate._escalate

    def spy(*a, last_only=False, **k):
        flags.append(last_only)
        return real(*a, last_only=last_only, **k)

    monkeypatch.setattr(certificate, "_escalate", spy)
    q = cat.get("voss_net", rows=5, cols=5, seed=4, n_positions=3)
    c = certify_sequence(q.positions, q.faces, q.grid_shape)
    assert c.theorem_3_2["arb_escalation"]["retried_in_arb"] == len(flags) == 9 and all(flags)


def test_public_path_gives_the_same_chains(monkeypatch):
    """Without numpy's private gufuncs (another numpy layout: continuation._private_gufuncs gives None)
    the public numpy.linalg functions give the same chains bit for bit."""
    assert continuation._umath_linalg is not None       # this numpy: the probe accepted the private module
    T, psi0 = _chain_inputs("voss_net", 6, 2, 5, monkeypatch)
    kept = np.tile(np.array([0, 1, 2]), (T.shape[0], 1))
    fast = continuation.follow_chain(T, psi0, kept, 0.3)
    monkeypatch.setattr(continuation, "_umath_linalg", None)
    _same_chains(continuation.follow_chain(T, psi0, kept, 0.3), fast)
