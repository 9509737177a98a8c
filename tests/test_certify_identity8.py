"""cert8's certify speed-ups change no verdict and no number (issue 12 item 1).

The current certificate against the one of main 2b3395c (tests/certify_reference8.py: the functions
cert8 changed, verbatim, installed in their place): the chain conditioning of algebra.defect taking
the Jacobians that algebra.continuation.follow_chain evaluated at its points, the Krawczyk point test
taking its own float Jacobian for the preconditioner (and the chain point's gathered coefficients), and the algebraic veto taking the genericity
stage's relations and F, G where its box is the genericity stage's (the four rotations' resultants
in one batch), the ball products of the tubes and point tests skipping the products with an exact
operand's zero radius (algebra.ball64.ball_dot_rows_exact), and the arb escalation building each
vertex's balls once for all its submeshes.  On the inputs of tests/test_certify_identity6.py (flexible, rigid, perturbed,
multi-configuration, skew, degenerate; the veto and the arb escalation deciding) and on class-row-like
nets (Voss, T-net, translational, perturbed flexible ones, a rigid skew one) the whole certificate
must be identical -- equal as dicts.  The reused arrays are compared with the recomputed ones bit
for bit (int64 views).
"""
import sys
import types
from pathlib import Path

import numpy as np
import pytest

import algebra.certificate as certificate
import algebra.continuation as continuation
import algebra.defect as defect
import numeric.catalog as cat
from algebra.ball64 import Ball
from algebra.certificate import certify_sequence

sys.path.insert(0, str(Path(__file__).resolve().parent))
import certify_reference8 as ref  # noqa: E402
import certify_reference9 as ref9  # noqa: E402
import test_certify_identity6 as cert6  # noqa: E402

_DEFECT = ("follow_chain", "_chain_conditioning", "_float_inverse", "_krawczyk_core", "_krawczyk", "_chain_point",
           "_krawczyk_balls", "_frame_coordinates", "_frame_bound", "_tube_balls")
_CERTIFICATE = ("_coefficients", "_genericity", "_h_certified_nonzero", "_escalate")


def _as_before(monkeypatch):
    """2b3395c's functions in place of the current ones (follow_chain also where algebra.defect imported it).
    ``_links`` and ``_tube`` too (cert9's take group bounds that 2b3395c's ``_chain_point`` does not): their
    2b3395c code (unchanged until fd58708, tests/certify_reference9.py) bound to algebra.defect's names, so
    that they call the 2b3395c functions installed here."""
    monkeypatch.setattr(continuation, "follow_chain", ref.follow_chain)
    for name in _DEFECT:
        monkeypatch.setattr(defect, name, getattr(ref, name))
    for name in ("_links", "_tube"):
        f = getattr(ref9, name)
        monkeypatch.setattr(defect, name, types.FunctionType(f.__code__, defect.__dict__, name, f.__defaults__))
    for name in _CERTIFICATE:
        monkeypatch.setattr(certificate, name, getattr(ref, name))


def _net(name, rows, cols, n, seed, velocities=False, eps=None, **kw):
    q = cat.get(name, rows=rows, cols=cols, n_positions=n, seed=seed, **kw)
    if eps is not None:
        q = cat.perturb(q, eps, vertex=rows + 2, seed=seed)
    return (q.positions, q.faces, q.grid_shape, q.velocities if velocities else None)


#: class-row-like inputs, not in Table 1 (sizes of 17c / 18b / 16d; perturbed flexible and rigid ones)
EXTRA = {
    "voss 12x12 N=4 velocities": lambda: (_net("voss_net", 12, 12, 4, 5, velocities=True), 1e-8),
    "voss 8x8 N=3 seed 11": lambda: (_net("voss_net", 8, 8, 3, 11), 1e-8),
    "t_net 7x7 N=4 seed 5": lambda: (_net("t_net", 7, 7, 4, 5), 1e-8),
    "translational 5x5 N=7 seed 21": lambda: (_net("translational_net", 5, 5, 7, 21), 1e-8),
    "voss 5x5 N=3 +1e-7 at 1e-8": lambda: (_net("voss_net", 5, 5, 3, 4, eps=1e-7), 1e-8),
    "t_net 5x5 N=3 +1e-5 at 1e-4": lambda: (_net("t_net", 5, 5, 3, 2, eps=1e-5), 1e-4),
    "rigid skew 5x5 rigid motions N=3": lambda: (_net("rigid_skew", 5, 5, 3, 12, mode="rigid_motions"), 1e-8),
}


def _assert_identical(case, monkeypatch):
    return cert6.assert_case_identical(case, monkeypatch, _as_before)


@pytest.mark.parametrize("key", cert6.CASES)
def test_certificate_identical_to_2b3395c(key, monkeypatch):
    cert6.assert_identical_to_old(key, monkeypatch, _as_before)


@pytest.mark.parametrize("key", sorted(EXTRA))
def test_class_like_certificate_identical_to_2b3395c(key, monkeypatch):
    _assert_identical(EXTRA[key](), monkeypatch)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (else the comparisons above would compare the new code with itself)."""
    calls = []

    def counted(*a, **k):
        calls.append(1)
        return ref._h_certified_nonzero(*a, **k)

    (P, F, gs, V), tol = cert6._case("multiconfig planar seed 228 N=5 at 1e-3")
    with monkeypatch.context() as m:
        _as_before(m)
        m.setattr(certificate, "_h_certified_nonzero", counted)
        cs = defect.follow_chain(np.zeros((1, 4, 3, 3)), np.zeros((1, 4)), np.array([[0, 1, 2]]), 0.1)
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    assert cs.jacobian is None and calls == [1]
    assert defect._krawczyk is not ref._krawczyk and certificate._genericity is not ref._genericity


def _bits(a):
    a = np.asarray(a, np.float64)
    return a.shape, np.where(np.isnan(a), np.nan, a).view(np.int64).tobytes()


def _captured_chains(case):
    """The (T, psi0, kept) of every follow_chain call of the certificate of ``case``, and its samples."""
    seen = []
    orig = defect.follow_chain

    def capture(T, psi0, kept, *a, **k):
        cs = orig(T, psi0, kept, *a, **k)
        seen.append((T, psi0, kept, cs))
        return cs

    (P, F, gs, V), tol = case
    defect.follow_chain = capture
    try:
        certify_sequence(P, F, gs, tol=tol, velocities=V)
    finally:
        defect.follow_chain = orig
    return seen


@pytest.mark.parametrize("key", ["voss 8x8 N=3 seed 11", "t_net 7x7 N=4 seed 5", "translational 5x5 N=7 seed 21"])
def test_follow_chain_jacobians_are_the_recomputed_ones(key):
    """``ChainSamples.jacobian`` is ``chain_jacobian`` at the recorded points, bit for bit (batches above and
    below ``STACKED_MAX_ITEMS``: 128 / 72 / 32 items followed, and one item)."""
    seen = _captured_chains(EXTRA[key]())
    assert seen
    for T, psi0, kept, cs in seen:
        J = continuation.chain_jacobian(T[cs.item], cs.psi, kept[cs.item])[1]
        assert _bits(J) == _bits(cs.jacobian)
        one = continuation.follow_chain(T[:1], psi0[:1], kept[:1], 1.0)
        assert _bits(one.jacobian) == _bits(continuation.chain_jacobian(T[one.item], one.psi, kept[one.item])[1])


def test_follow_chain_jacobians_above_the_stacked_size():
    """Above ``STACKED_MAX_ITEMS`` items the continuation evaluates the relations one coefficient array at a
    time; the Jacobians kept are still the recomputed ones (a 21 x 21 Voss net: 648 items)."""
    q = cat.get("voss_net", rows=21, cols=21, n_positions=2, seed=3)
    seen = []
    orig = defect.follow_chain

    def capture(T, psi0, kept, *a, **k):
        cs = orig(T, psi0, kept, *a, **k)
        seen.append((T, kept, cs))
        return cs

    defect.follow_chain = capture
    try:
        certify_sequence(q.positions, q.faces, q.grid_shape)
    finally:
        defect.follow_chain = orig
    (T, kept, cs), = seen
    assert 2 * T.shape[0] > continuation.STACKED_MAX_ITEMS
    assert _bits(continuation.chain_jacobian(T[cs.item], cs.psi, kept[cs.item])[1]) == _bits(cs.jacobian)


def _ball_bits(b):
    return _bits(b.mid), _bits(b.rad)


def test_veto_box_is_the_genericity_stage_s():
    """Where the veto's radius is the genericity stage's, its relations and the first rotation's F, G taken
    from that stage are the ones computed on the candidates alone, bit for bit; and the shortcut is taken
    on a multi-configuration input where the veto decides."""
    (P, F, gs, V), tol = cert6._case("multiconfig planar seed 228 N=5 at 1e-3")
    taken = []
    orig = certificate._box_of_genericity

    def spy(co, delta, cand):
        out = orig(co, delta, cand)
        taken.append(out is not None)
        if out is not None:
            inp = spy.inp
            X = inp.P[co.anchor]
            Pb = [tuple(Ball(c, np.full(c.shape, delta)) for c in q)
                  for q in certificate.gather_points(X[None], inp.sub.index[cand])]
            Pb0 = [tuple(Ball(c.mid[0], c.rad[0]) for c in q) for q in Pb]
            T = list(certificate.submesh_relations(certificate.BALL64, Pb0).T)
            for Mk, Nk in zip(T, out[0]):
                assert [[_ball_bits(x) for x in row] for row in Mk] == [[_ball_bits(x) for x in row] for row in Nk]
            F0, G0 = certificate.res_F(T[0], T[1]), certificate.res_G(T[2], T[3])
            for A, B in ((F0, out[1][0]), (G0, out[1][1])):
                assert [[_ball_bits(x) for x in row] for row in A] == [[_ball_bits(x) for x in row] for row in B]
        return out

    orig_setup = certificate._setup

    def setup(*a, **k):
        spy.inp = orig_setup(*a, **k)
        return spy.inp

    certificate._box_of_genericity, certificate._setup = spy, setup
    try:
        c = certify_sequence(P, F, gs, tol=tol, velocities=V)
    finally:
        certificate._box_of_genericity, certificate._setup = orig, orig_setup
    assert taken == [True]
    assert c.algebraic is not None and c.algebraic["rigid_submeshes"] > 0


def test_ball_dot_rows_exact_is_ball_dot_rows_bit_for_bit():
    """Random stacks (4x4, 4x1, 1x4; magnitudes 1e-300 .. 1e300, so products overflow), signed zeros,
    infinite radii and midpoints, NaN, an operand that is not exact after all: the same bits."""
    from algebra.ball64 import ball_dot_rows, ball_dot_rows_exact
    rng = np.random.default_rng(8)
    n = 0
    with np.errstate(all="ignore"):
        for trial in range(300):
            P = int(rng.integers(1, 40))
            sa, sb = [((4, 4), (4, 4)), ((4, 4), (4, 1)), ((1, 4), (4, 4))][trial % 3]
            A = rng.standard_normal((P,) + sa) * 10.0 ** rng.integers(-300, 300, (P, 1, 1))
            B = rng.standard_normal((P,) + sb) * 10.0 ** rng.integers(-300, 300, (P, 1, 1))
            Ar = np.abs(rng.standard_normal(A.shape)) * 1e-15 * np.abs(A)
            Br = np.abs(rng.standard_normal(B.shape)) * 1e-15 * np.abs(B)
            if trial % 7 == 0:
                A.flat[0], B.flat[-1] = 0.0, -0.0
            if trial % 11 == 0:
                Br.flat[0] = np.inf
            if trial % 13 == 0:
                B.flat[0] = np.inf
            if trial % 17 == 0:
                A.flat[-1] = np.nan
            for ea, eb in ((True, False), (False, True), (True, True)):
                a = Ball(A) if ea else Ball(A, Ar)
                b = Ball(B) if eb else Ball(B, Br)
                assert _ball_bits(ball_dot_rows(a, b)) == _ball_bits(ball_dot_rows_exact(a, b, ea, eb))
                # a wrong hint (a radius that is not zero) is noticed, not trusted
                assert _ball_bits(ball_dot_rows(Ball(A, Ar), b)) == _ball_bits(
                    ball_dot_rows_exact(Ball(A, Ar), b, exact_a=True, exact_b=eb))
                n += 1
    assert n == 900


@pytest.mark.parametrize("key", ["voss 8x8 N=3 seed 11", "t_net 5x5 N=3 +1e-5 at 1e-4", "rigid skew 5x5 rigid motions N=3"])
def test_coefficients_stage_resultants_are_the_separate_ones(key):
    """F and G of the anchor's exact relations and of its relations at the data's radius, computed on their
    stack in one call, are ``res_F`` / ``res_G`` of each half, bit for bit (and H from them is
    ``resultants_FGH``'s)."""
    (P, F, gs, V), tol = EXTRA[key]()
    inp = certificate._setup(P, F, gs, V, None, certificate.CertifyOptions(tol=tol))
    co = certificate._coefficients(inp, certificate.CertifyOptions(tol=tol))

    def nested_bits(x):
        return [[_ball_bits(c) for c in row] for row in x]

    for T, FG in ((co.relations, co.resultants_point), (co.relations_data, co.resultants_data)):
        assert nested_bits(certificate.res_F(T[0], T[1])) == nested_bits(FG[0])
        assert nested_bits(certificate.res_G(T[2], T[3])) == nested_bits(FG[1])
    H_old = certificate.resultants_FGH(co.relations, certificate.BALL64).H
    assert [_ball_bits(h) for h in H_old] == [_ball_bits(h) for h in certificate._point_resultants(co).H]
