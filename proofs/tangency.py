"""Item 5: Prop. A.4's multiplicity argument on an exact example.

Construction (exact over QQ, ``algebra.bricard.vertex_relation``): a planar
3x3 mesh is fixed by its 16 sector angles (4.3.2).  Choose the central angles
(rational tan-halves, summing to 2 pi), the side-face angles a2, a4 at
vertices 1-3 and a rational configuration (w0, z0, v0, u0).  The relation at
one vertex is affine in cos a3, ``T = K(x, y) - cos(a3) (1 + x^2)(1 + y^2)``,
so cos a3 (the corner angle) is solved exactly from ``T(x0, y0) = 0``: every
vertex star is realised at the configuration.  At vertex 4 the direction of
the side angle a2 is left free: with cos a3 eliminated the raw relation is
linear homogeneous in (cos a2, sin a2), so det J, J the Jacobian of T1..T4 in
(w, z, v, u), is a linear form in that direction; its kernel gives the angle
(its normalised relation is exact rational).  At this configuration the mesh
is infinitesimally flexible (det J = 0) but rigid (H != 0).

Checked: T_i(x0) = 0, det J = 0 with a one-dimensional kernel (w', z', v', u'),
H != 0, F(w0, v0) = G(w0, v0) = 0 with parallel nonzero gradients orthogonal to
(w', v') (the tangency of Prop. A.4), the leading coefficients (30), (33),
(34) nonzero at the sample, the factor (v - v0) of H has multiplicity exactly
2 (and so has (v + v0), H being even), gcd(F(w, v0), G(w, v0)) = w - w0.
Control: the same construction with a generic a2 at vertex 4 gives det J != 0
and a simple root v0 of H.
"""
from __future__ import annotations

import random

import flint

from algebra.bricard import evaluate_relation, normalize, vertex_relation
from algebra.polys import p2eval, peval
from algebra.resultants import resultants_FGH

from .flexes import X_OF, Y_OF, relations_jacobian
from .record import ESTABLISHED, REFUTED, ProofRecord, StepTimer

__all__ = ["prove", "build_example", "cs_from_tan_half", "solve_corner_cos", "STATEMENT"]

KEY = "A.4"
STATEMENT = ("PROOF. Infinitesimal flexibility means that not only does (w, z, v, u) fulfill T_i = 0 for "
             "i = 1, ..., 4, but there is also a nonzero derivative vector (w', z', v', u') such that "
             "<grad T_i, (w', z', v', u')^T> = 0. [...] Some elementary manipulations now show "
             "<grad F, (w', v')^T> = F_w w' + F_v v' = 0. Similarly, <grad G, (w', v')^T> = 0. Geometrically, "
             "this means that curves F(w, v) = 0 and G(w, v) = 0 have the same tangent and therefore "
             "intersection multiplicity >= 2. Their resultant H(v) then has a double zero [...]")
CONVENTIONS = ("Vertex k = c_{k-1} of the central face; T1(z, w), T2(v, z), T3(u, v), T4(w, u) with x the "
               "edge leaving and y the edge arriving at the vertex; sector angles a1 (central), a2 (across "
               "y's edge), a3 (corner), a4 (across x's edge) as in algebra.bricard; exact rationals.")


def cs_from_tan_half(t):
    """``(cos a, sin a)`` from ``t = tan(a/2)`` (exact for rationals)."""
    d = 1 + t * t
    return ((1 - t * t) / d, 2 * t / d)


def solve_corner_cos(cs1, cs2, cs4, x, y):
    """cos a3 such that the vertex relation vanishes at ``(x, y)``: the relation
    is ``K(x, y) - cos(a3) (1 + x^2)(1 + y^2)`` with K the relation at cos a3 = 0."""
    K = vertex_relation(cs1, cs2, (cs1[0] * 0, None), cs4)
    return evaluate_relation(K, x, y) / ((1 + x * x) * (1 + y * y))


def _jacobian(Ms, X):
    return flint.fmpq_mat(relations_jacobian(Ms, [flint.fmpq(x) for x in X]))


def _central_half_tangents(rng):
    while True:
        a, b, c = (flint.fmpq(rng.randint(3, 30), rng.randint(3, 30)) for _ in range(3))
        den = 1 - a * b - b * c - c * a
        if den == 0:
            continue
        d = -(a + b + c - a * b * c) / den
        if d > 0:
            return [a, b, c, d]


def build_example(seed: int = 7, flexible_infinitesimally: bool = True):
    """Returns ``(T, X, info)``: the four normalised relations (exact), the
    configuration ``X = (w0, z0, v0, u0)`` and the angle data."""
    rng = random.Random(seed)
    for _ in range(1000):
        tc = _central_half_tangents(rng)
        X = [flint.fmpq(rng.randint(1, 12), rng.randint(5, 15)) * rng.choice((1, -1)) for _ in range(4)]
        side = [(flint.fmpq(rng.randint(3, 30), rng.randint(3, 30)), flint.fmpq(rng.randint(3, 30), rng.randint(3, 30)))
                for _ in range(4)]
        raws, corner_cos, good = [], [], True
        for k in range(4):
            x, y = X[X_OF[k]], X[Y_OF[k]]
            cs1, cs2, cs4 = cs_from_tan_half(tc[k]), cs_from_tan_half(side[k][0]), cs_from_tan_half(side[k][1])
            if k == 3 and flexible_infinitesimally:
                raws.append((cs1, cs4, x, y))
                continue
            c3 = solve_corner_cos(cs1, cs2, cs4, x, y)
            if not -1 < c3 < 1:
                good = False
                break
            corner_cos.append(c3)
            raws.append(vertex_relation(cs1, cs2, (c3, None), cs4))
        if not good:
            continue
        if flexible_infinitesimally:
            cs1, cs4, x, y = raws[3]
            dets = []
            for basis in ((flint.fmpq(1), flint.fmpq(0)), (flint.fmpq(0), flint.fmpq(1))):
                c3 = solve_corner_cos(cs1, basis, cs4, x, y)
                M4 = vertex_relation(cs1, basis, (c3, None), cs4)
                dets.append(_jacobian(raws[:3] + [M4], X).det())
            c2, s2 = dets[1], -dets[0]          # det J = c2 * dets[0] + s2 * dets[1] = 0
            if s2 < 0:
                c2, s2 = -c2, -s2
            if s2 == 0:
                continue
            c3 = solve_corner_cos(cs1, (c2, s2), cs4, x, y)   # in the scale of (c2, s2)
            r2 = c2 * c2 + s2 * s2
            if not c3 * c3 < r2:                               # |cos a3| < 1 for the true angle
                continue
            raws[3] = vertex_relation(cs1, (c2, s2), (c3, None), cs4)
            corner_cos.append(("scaled", c3, r2))
            a2_dir = (c2, s2)
        else:
            a2_dir = None
        T = tuple(normalize(M) for M in raws)
        return T, X, dict(central=tc, side=side, corner_cos=corner_cos, a2_direction_vertex4=a2_dir)
    raise RuntimeError("no example found")  # pragma: no cover


def _poly_mult(H, v0):
    p = flint.fmpq_poly([c for c in H])
    lin = flint.fmpq_poly([-v0, 1])
    m = 0
    while not p.is_zero():
        q, r = divmod(p, lin)
        if not r.is_zero():
            break
        p, m = q, m + 1
    return m


def _analyse(T, X):
    w0, z0, v0, u0 = X
    res = resultants_FGH(T)
    F, G, H = res.F, res.G, res.H
    on = [evaluate_relation(T[k], X[X_OF[k]], X[Y_OF[k]]) == 0 for k in range(4)]
    J = _jacobian(T, X)
    detJ = J.det()
    rank = J.rank()
    # kernel vector (exact): solve with one coordinate fixed
    kern = None
    if detJ == 0:
        for fix in range(4):
            idx = [i for i in range(4) if i != fix]
            A = flint.fmpq_mat(4, 3, [J[r, c] for r in range(4) for c in idx])
            b = flint.fmpq_mat(4, 1, [-J[r, fix] for r in range(4)])
            sub = flint.fmpq_mat(3, 3, [A[r, c] for r in range(3) for c in range(3)])
            if sub.det() != 0:
                sol = sub.solve(flint.fmpq_mat(3, 1, [b[r, 0] for r in range(3)]))
                vec = [flint.fmpq(0)] * 4
                vec[fix] = flint.fmpq(1)
                for i, c in enumerate(idx):
                    vec[c] = sol[i, 0]
                if all(sum(J[r, c] * vec[c] for c in range(4)) == 0 for r in range(4)):
                    kern = vec
                    break
    Fw = p2eval([[i * F[i][j] for j in range(5)] for i in range(1, 5)], w0, v0)
    Fv = p2eval([[j * F[i][j] for j in range(1, 5)] for i in range(5)], w0, v0)
    Gw = p2eval([[i * G[i][j] for j in range(5)] for i in range(1, 5)], w0, v0)
    Gv = p2eval([[j * G[i][j] for j in range(1, 5)] for i in range(5)], w0, v0)
    lead = dict(A=T[0][2][2] * w0 ** 2 + T[0][2][0], B=T[1][2][2] * v0 ** 2 + T[1][0][2],
                C=T[2][2][2] * v0 ** 2 + T[2][2][0], D=T[3][2][2] * w0 ** 2 + T[3][0][2],
                C4=peval(res.C4, v0), D4=peval(res.D4, v0))
    Fw0 = flint.fmpq_poly([peval(F[i], v0) for i in range(5)])
    Gw0 = flint.fmpq_poly([peval(G[i], v0) for i in range(5)])
    g = Fw0.gcd(Gw0)
    return dict(on=on, detJ=detJ, rank=rank, kernel=kern, H_zero=all(c == 0 for c in H),
                F0=p2eval(F, w0, v0), G0=p2eval(G, w0, v0), gradF=(Fw, Fv), gradG=(Gw, Gv),
                cross=Fw * Gv - Fv * Gw,
                tangentF=(Fw * kern[0] + Fv * kern[2]) if kern else None,
                tangentG=(Gw * kern[0] + Gv * kern[2]) if kern else None,
                mult=_poly_mult(H, v0), mult_neg=_poly_mult(H, -v0), lead=lead, gcd=g,
                degH=max(k for k, c in enumerate(H) if c != 0) if any(c != 0 for c in H) else -1)


def prove(reduced: bool = False) -> ProofRecord:
    t = StepTimer()
    with t.step("construct the infinitesimally flexible example (exact)"):
        T, X, info = build_example(7, True)
    with t.step("analyse: Jacobian, F, G, H, multiplicities"):
        a = _analyse(T, X)
    with t.step("control: generic angle at vertex 4"):
        Tc, Xc, _ = build_example(7, False)
        c = _analyse(Tc, Xc)
    w0, z0, v0, u0 = X
    lead_ok = all(val != 0 for val in a["lead"].values())
    ok = (all(a["on"]) and a["detJ"] == 0 and a["rank"] == 3 and a["kernel"] is not None and not a["H_zero"]
          and a["F0"] == 0 and a["G0"] == 0 and a["cross"] == 0 and a["gradF"] != (0, 0) and a["gradG"] != (0, 0)
          and a["tangentF"] == 0 and a["tangentG"] == 0 and a["mult"] == 2 and a["mult_neg"] == 2 and lead_ok
          and a["gcd"].degree() == 1 and all(c["on"]) and c["detJ"] != 0 and c["mult"] == 1)
    ev = (
        f"Configuration (w0, z0, v0, u0) = ({w0}, {z0}, {v0}, {u0}); T_i(config) == 0 exactly: {a['on']}; "
        f"every corner angle solved exactly with |cos a3| < 1 (vertex stars realised).",
        f"det J = {a['detJ']}, rank J = {a['rank']}; kernel (w', z', v', u') = ({', '.join(map(str, a['kernel']))}) "
        f"(nonzero w' and v': {a['kernel'][0] != 0 and a['kernel'][2] != 0}).",
        f"H != 0 (rigid): {not a['H_zero']}, deg H = {a['degH']}; F(w0, v0) = {a['F0']}, G(w0, v0) = {a['G0']}; "
        f"grad F = ({a['gradF'][0]}, {a['gradF'][1]}), grad G = ({a['gradG'][0]}, {a['gradG'][1]}); "
        f"F_w G_v - F_v G_w = {a['cross']}; <grad F, (w', v')> = {a['tangentF']}, <grad G, (w', v')> = "
        f"{a['tangentG']}: the curves F = 0, G = 0 are tangent at (w0, v0).",
        f"leading coefficients at the sample (30), (33), (34) nonzero: {lead_ok}; gcd(F(w, v0), G(w, v0)) "
        f"has degree {a['gcd'].degree()} (only w = w0 is common): the root v0 of H comes from this one point.",
        f"multiplicity of v0 in H: {a['mult']} (exactly double); of -v0: {a['mult_neg']} (H even).",
        f"control (generic a2 at vertex 4): det J = {c['detJ']} != 0, multiplicity of v0 in H: {c['mult']}.",
    )
    computed = (("det J", "T1z T2v T3u T4w - T1w T2z T3v T4u = 0 (cyclic Jacobian)"),
                ("multiplicity", f"(v - {v0})^{a['mult']} || H, H != 0"),
                ("vertex-4 side angle direction (cos a2, sin a2) ~", f"({info['a2_direction_vertex4'][0]}, "
                                                                     f"{info['a2_direction_vertex4'][1]})"))
    facts = (("detJ_zero", a["detJ"] == 0), ("rank_J", a["rank"]), ("H_nonzero", not a["H_zero"]),
             ("mult_v0", a["mult"]), ("mult_minus_v0", a["mult_neg"]), ("tangent", a["cross"] == 0),
             ("leading_nonzero", lead_ok), ("control_mult_v0", c["mult"]), ("control_detJ_zero", c["detJ"] == 0))
    return ProofRecord(KEY, "Prop. A.4: tangency and double root of H", STATEMENT, "Appendix A, Prop. A.4 (proof)",
                       CONVENTIONS, computed, ESTABLISHED if ok else REFUTED, ev, (), facts, t.steps, t.total,
                       notes=("The 2nd-order claim (multiplicity >= 3, 3(N - 8) >= 17) is checked by A.4-2 "
                              "(proofs.second_order).",))
