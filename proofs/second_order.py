"""Issue 9 item 8: Prop. A.4's 2nd-order claim on an exact example (a triple root of H).

The certificate's bound for 2nd-order samples, ``3(N - 8) >= 17`` (Prop. A.4,
:mod:`proofs.sample_counts`), rests on the claim that a configuration at which
the mesh is infinitesimally flexible of order 2 is a root of H of
multiplicity >= 3.  :mod:`proofs.tangency` checks the order-1 claim (double
root); this module checks the order-2 one on an exact rational example.

Construction (exact over QQ, ``algebra.bricard``)
------------------------------------------------
- Vertices 1..3: as :func:`proofs.tangency.build_example`: rational central
  angles (tan-halves summing to 2 pi), side angles, a rational configuration
  ``X0 = (w0, z0, v0, u0)``, and each corner angle solved exactly so that
  ``T1(z0, w0) = T2(v0, z0) = T3(u0, v0) = 0``.
- The chain ``w -> z -> v -> u`` (``T1(z, w) = 0``, ``T2(v, z) = 0``,
  ``T3(u, v) = 0``) through X0 is expanded exactly to second order in
  ``h = w - w0``: ``u(h) = u0 + u1 h + u2 h^2`` (implicit differentiation).
- Vertex 4: its normalised relation ``T4(w, u) = A22 w^2 u^2 + A20 w^2 + A02 u^2
  + 2 w u + A00`` must osculate that curve: ``T4(w0 + h, u(h)) = O(h^3)`` (three
  linear equations in the A's: the chain closes to 2nd order).  For a fixed
  central angle ``a1`` the normalised relations of real vertex stars satisfy
  the linear identity ``A22 + A00 - A20 - A02 = -2 cos a1`` (from (28):
  ``M22 + M00 - M20 - M02 = -cos a1 M11``).  Four linear equations: one
  rational solution.  The star is real: ``cot a2 = (cos a1 + A22 - A02) / sin a1``,
  ``cot a4 = (cos a1 + A22 - A20) / sin a1``, ``cos a3 = cos(a1 - a2 - a4) -
  2 sin a2 sin a4 A22``, and ``cos^2 a3 < 1`` is checked as an exact rational
  inequality; the relation recomputed from these angles (in arb) contains the
  rational one.

Checked: T_i(X0) = 0; det J = 0 with rank 3 and kernel ``X'``; the second-order
condition ``J X'' = -Q(X', X')`` (``Q_i = X'^T Hess T_i X'``) is solvable (rank
of ``[J | Q]`` is 3); H != 0 (rigid); ``(v - v0)`` divides H exactly 3 times (and
so does ``(v + v0)``, H being even); the leading coefficients (30), (33), (34)
are nonzero at the sample.  Control: the same data with ``T4`` osculating only
to first order (the ``h^2`` equation dropped, one coefficient kept from a
generic vertex star) gives multiplicity 2.
"""
from __future__ import annotations

import random

import flint

from algebra.bricard import evaluate_relation, normalize, vertex_relation
from algebra.polys import peval
from algebra.resultants import resultants_FGH

from .flexes import X_OF, Y_OF, relations_jacobian
from .record import ESTABLISHED, REFUTED, ProofRecord, StepTimer
from .tangency import _central_half_tangents, _poly_mult, cs_from_tan_half, solve_corner_cos

__all__ = ["prove", "build_second_order_example", "chain_expansion", "STATEMENT"]

KEY = "A.4-2"
STATEMENT = ("Prop. A.4 (2nd order): if the samples are infinitesimally flexible of order 2, each is a root of H "
             "of multiplicity >= 3, so 3(N - 8) >= 17 samples force H = 0 [Appendix A, Prop. A.4 and the "
             "sample counts after it].")
CONVENTIONS = ("T1(z, w), T2(v, z), T3(u, v), T4(w, u) of algebra.bricard (first variable the edge leaving c_k); "
               "normalised relations (mixed coefficient 2); exact rationals (python-flint fmpq).")


def _derivs(M, x, y):
    """Value and partial derivatives up to order 2 of sum M[i][j] x^i y^j at (x, y)."""
    def d(a, b):
        tot = flint.fmpq(0)
        for i in range(3):
            for j in range(3):
                if i < a or j < b or M[i][j] == 0:
                    continue
                ci = flint.fmpq(1)
                for t in range(a):
                    ci *= i - t
                for t in range(b):
                    ci *= j - t
                tot += ci * M[i][j] * x ** (i - a) * y ** (j - b)
        return tot
    return {k: d(*k) for k in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))}


def _solve_first(M, x0, y_series):
    """x(h) = x0 + x1 h + x2 h^2 with T(x(h), y(h)) = O(h^3), y(h) = y0 + y1 h + y2 h^2."""
    y0, y1, y2 = y_series
    D = _derivs(M, x0, y0)
    if D[(1, 0)] == 0:
        raise ArithmeticError("T_x vanishes: the chain does not define x(h)")
    x1 = -D[(0, 1)] * y1 / D[(1, 0)]
    x2 = -(D[(0, 1)] * y2 + D[(2, 0)] * x1 * x1 / 2 + D[(1, 1)] * x1 * y1 + D[(0, 2)] * y1 * y1 / 2) / D[(1, 0)]
    return (x0, x1, x2)


def chain_expansion(T123, X):
    """u(h) to 2nd order along T1, T2, T3 from w = w0 + h: returns (u0, u1, u2)."""
    w0, z0, v0, u0 = X
    z = _solve_first(T123[0], z0, (w0, flint.fmpq(1), flint.fmpq(0)))
    v = _solve_first(T123[1], v0, z)
    return _solve_first(T123[2], u0, v)


def _osculating_T4(cs1, w0, us, order):
    """Normalised T4(w, u) through (w0, u0) with T4(w0 + h, u(h)) = O(h^(order+1)) and
    A22 + A00 - A20 - A02 = -2 cos a1; for order 1 the missing equation is A22 = A22 of a generic
    star.  Returns the coefficient matrix or None (singular system)."""
    u0, u1, u2 = us
    c1 = cs1[0]
    rows, rhs = [], []
    # unknowns (A00, A02, A20, A22); T4 = A00 + A02 u^2 + A20 w^2 + A22 w^2 u^2 + 2 w u
    basis = [[[1, 0, 0], [0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0], [0, 0, 0]],
             [[0, 0, 0], [0, 0, 0], [1, 0, 0]], [[0, 0, 0], [0, 0, 0], [0, 0, 1]]]
    mixed = [[0, 0, 0], [0, 2, 0], [0, 0, 0]]

    def conds(M):
        D = _derivs([[flint.fmpq(c) for c in r] for r in M], w0, u0)
        return [D[(0, 0)], D[(1, 0)] + D[(0, 1)] * u1,
                D[(0, 1)] * u2 + D[(2, 0)] / 2 + D[(1, 1)] * u1 + D[(0, 2)] * u1 * u1 / 2]
    cb = [conds(B) for B in basis]
    cm = conds(mixed)
    for e in range(order + 1):
        rows.append([cb[k][e] for k in range(4)])
        rhs.append(-cm[e])
    rows.append([flint.fmpq(1), flint.fmpq(-1), flint.fmpq(-1), flint.fmpq(1)])
    rhs.append(-2 * c1)
    if order == 1:
        rows.append([flint.fmpq(0), flint.fmpq(0), flint.fmpq(0), flint.fmpq(1)])
        rhs.append(flint.fmpq(3, 7))
    A = flint.fmpq_mat(4, 4, [c for r in rows for c in r])
    if A.det() == 0:
        return None
    sol = A.solve(flint.fmpq_mat(4, 1, rhs))
    a00, a02, a20, a22 = (sol[k, 0] for k in range(4))
    z = flint.fmpq(0)
    return [[a00, z, a02], [z, flint.fmpq(2), z], [a20, z, a22]]


def _real_star(M, cs1):
    """Whether the normalised relation M comes from a real vertex star with central angle a1:
    exact test cos^2 a3 < 1 (module docstring); returns (ok, cot a2, cot a4, cos^2 a3)."""
    c1, s1 = cs1
    A00, A02, A20, A22 = M[0][0], M[0][2], M[2][0], M[2][2]
    k2 = (c1 + A22 - A02) / s1
    k4 = (c1 + A22 - A20) / s1
    R = c1 * (k2 * k4 - 1) + s1 * (k2 + k4) - 2 * A22
    cos3_sq = R * R / ((1 + k2 * k2) * (1 + k4 * k4))
    consistent = A22 + A00 - A20 - A02 == -2 * c1
    return consistent and cos3_sq < 1, k2, k4, cos3_sq


def _arb_star_contains(M, cs1, k2, k4, prec=256):
    """Recompute the normalised relation from the real angles a2 = acot(k2), a4 = acot(k4),
    cos a3 (sign of R) in arb and check that every ball contains the rational coefficient."""
    old = flint.ctx.prec
    flint.ctx.prec = prec
    try:
        one = flint.arb(1)
        a2, a4 = flint.arb.atan2(one, flint.arb(k2)), flint.arb.atan2(one, flint.arb(k4))
        c1, s1 = flint.arb(cs1[0]), flint.arb(cs1[1])
        c13 = (c1 * (a2 + a4).cos() + s1 * (a2 + a4).sin()) - 2 * a2.sin() * a4.sin() * flint.arb(M[2][2])
        B = normalize(vertex_relation((c1, s1), (a2.cos(), a2.sin()), (c13, None), (a4.cos(), a4.sin())))
        return all(B[i][j].contains(flint.arb(M[i][j])) for i in range(3) for j in range(3))
    finally:
        flint.ctx.prec = old


def _approx(q):
    return f"{float(int(q.p)) / float(int(q.q)):.6g}" if hasattr(q, "p") else str(q)


def build_second_order_example(seed: int = 3, order: int = 2):
    """``(T, X, info)``: exact normalised T1..T4 and configuration X0 at which the
    chain closes to ``order`` (2: infinitesimally flexible of order 2; 1: order 1)."""
    rng = random.Random(seed)
    for _ in range(2000):
        tc = _central_half_tangents(rng)
        X = [flint.fmpq(rng.randint(1, 12), rng.randint(5, 15)) * rng.choice((1, -1)) for _ in range(4)]
        T123, ok = [], True
        for k in range(3):
            x, y = X[X_OF[k]], X[Y_OF[k]]
            cs2 = cs_from_tan_half(flint.fmpq(rng.randint(3, 30), rng.randint(3, 30)))
            cs4 = cs_from_tan_half(flint.fmpq(rng.randint(3, 30), rng.randint(3, 30)))
            cs1 = cs_from_tan_half(tc[k])
            c3 = solve_corner_cos(cs1, cs2, cs4, x, y)
            if not -1 < c3 < 1:
                ok = False
                break
            T123.append(normalize(vertex_relation(cs1, cs2, (c3, None), cs4)))
        if not ok:
            continue
        try:
            us = chain_expansion(T123, X)
        except ArithmeticError:
            continue
        cs1 = cs_from_tan_half(tc[3])
        T4 = _osculating_T4(cs1, X[0], us, order)
        if T4 is None:
            continue
        real, k2, k4, c3sq = _real_star(T4, cs1)
        if not real:
            continue
        return tuple(T123) + (T4,), X, dict(central=tc, cot_a2=k2, cot_a4=k4, cos2_a3=c3sq, chain=us,
                                            arb_star=_arb_star_contains(T4, cs1, k2, k4))
    raise RuntimeError("no example found")  # pragma: no cover


def _hessian_form(M, x, y, dx, dy):
    D = _derivs(M, x, y)
    return D[(2, 0)] * dx * dx + 2 * D[(1, 1)] * dx * dy + D[(0, 2)] * dy * dy


def _analyse(T, X):
    w0, z0, v0, u0 = X
    on = [evaluate_relation(T[k], X[X_OF[k]], X[Y_OF[k]]) == 0 for k in range(4)]
    J = flint.fmpq_mat(relations_jacobian(T, list(X)))
    rank = J.rank()
    kern = None
    if rank == 3:      # kernel with w' = 1 (the chain is driven by w)
        A = flint.fmpq_mat(4, 3, [J[r, c] for r in range(4) for c in (1, 2, 3)])
        sub = flint.fmpq_mat(3, 3, [A[r, c] for r in range(3) for c in range(3)])
        if sub.det() != 0:
            sol = sub.solve(flint.fmpq_mat(3, 1, [-J[r, 0] for r in range(3)]))
            kern = [flint.fmpq(1)] + [sol[i, 0] for i in range(3)]
    second = None
    if kern is not None:
        Q = [_hessian_form(T[k], X[X_OF[k]], X[Y_OF[k]], kern[X_OF[k]], kern[Y_OF[k]]) for k in range(4)]
        aug = flint.fmpq_mat(4, 5, [x for r in range(4) for x in ([J[r, c] for c in range(4)] + [-Q[r]])])
        second = aug.rank() == rank
    res = resultants_FGH(T)
    H = res.H
    lead = dict(A=T[0][2][2] * w0 ** 2 + T[0][2][0], B=T[1][2][2] * v0 ** 2 + T[1][0][2],
                C=T[2][2][2] * v0 ** 2 + T[2][2][0], D=T[3][2][2] * w0 ** 2 + T[3][0][2],
                C4=peval(res.C4, v0), D4=peval(res.D4, v0))
    return dict(on=on, detJ=J.det(), rank=rank, kernel=kern, second=second,
                H_zero=all(c == 0 for c in H), mult=_poly_mult(H, v0), mult_neg=_poly_mult(H, -v0),
                lead_ok=all(x != 0 for x in lead.values()),
                degH=max((k for k, c in enumerate(H) if c != 0), default=-1))


def prove(reduced: bool = False) -> ProofRecord:
    t = StepTimer()
    with t.step("construct the 2nd-order infinitesimally flexible example (exact)"):
        T, X, info = build_second_order_example(3, 2)
    with t.step("analyse: Jacobian, 2nd-order condition, H, multiplicities"):
        a = _analyse(T, X)
    with t.step("control: T4 osculating to 1st order only"):
        Tc, Xc, _ = build_second_order_example(3, 1)
        c = _analyse(Tc, Xc)
    w0, z0, v0, u0 = X
    ok = (info["arb_star"] and all(a["on"]) and a["detJ"] == 0 and a["rank"] == 3 and a["kernel"] is not None and a["second"]
          and not a["H_zero"] and a["mult"] >= 3 and a["lead_ok"] and all(c["on"]) and c["detJ"] == 0
          and c["second"] is False and c["mult"] == 2)
    ev = (
        f"Configuration (w0, z0, v0, u0) = ({w0}, {z0}, {v0}, {u0}); T_i(config) == 0 exactly: {a['on']}.",
        f"Vertex 4 built to osculate the chain w -> z -> v -> u to 2nd order (u(h) ~ {_approx(info['chain'][0])} + "
        f"{_approx(info['chain'][1])} h + {_approx(info['chain'][2])} h^2, exact rationals); its star is real: "
        f"cot a2 ~ {_approx(info['cot_a2'])}, cot a4 ~ {_approx(info['cot_a4'])}, cos^2 a3 ~ "
        f"{_approx(info['cos2_a3'])} < 1 (exact rational comparison); the relation recomputed from these "
        f"angles in arb (256 bits) contains the rational one: {info['arb_star']}.",
        f"det J = {a['detJ']}, rank J = {a['rank']}; kernel X' ~ ({', '.join(map(_approx, a['kernel'] or []))}); "
        f"J X'' = -Q(X', X') solvable (2nd-order infinitesimal flexion): {a['second']}.",
        f"H != 0 (rigid): {not a['H_zero']}, deg H = {a['degH']}; leading coefficients (30), (33), (34) "
        f"nonzero at the sample: {a['lead_ok']}.",
        f"multiplicity of v0 in H: {a['mult']} (>= 3 as Prop. A.4 claims for order 2); of -v0: {a['mult_neg']}.",
        f"control (1st order only): det J = {c['detJ']}, 2nd-order condition solvable: {c['second']}, "
        f"multiplicity of v0: {c['mult']}.",
    )
    computed = (("2nd-order osculation", "T4(w0 + h, u(h)) = O(h^3), A22 + A00 - A20 - A02 = -2 cos a1"),
                ("multiplicity", f"(v - {v0})^{a['mult']} || H, H != 0"))
    facts = (("detJ_zero", a["detJ"] == 0), ("rank_J", a["rank"]), ("second_order", bool(a["second"])),
             ("H_nonzero", not a["H_zero"]), ("mult_v0", a["mult"]), ("mult_minus_v0", a["mult_neg"]),
             ("leading_nonzero", a["lead_ok"]), ("control_second_order", c["second"]),
             ("control_mult_v0", c["mult"]), ("star_real", info["cos2_a3"] < 1), ("star_arb", info["arb_star"]))
    return ProofRecord(KEY, "Prop. A.4 (order 2): triple root of H", STATEMENT, "Appendix A, Prop. A.4",
                       CONVENTIONS, computed, ESTABLISHED if ok else REFUTED, ev, (), facts, t.steps, t.total)
