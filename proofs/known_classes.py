"""Item 7: known flexible classes, symbolically: isogonal (Voss) and
anti-isogonal (flat-foldable, Miura-ori) vertices, and T-nets (discrete
surfaces of revolution).  For each class: what T1..T4 reduce to, the exact
condition on the angles under which H == 0 (more than the vertex conditions),
checked on exact instances and on controls violating it.

Sector angles are given by their tan-halves t (exact rationals); the slots
are those of ``algebra.bricard`` (a1 central, a2 across y's edge, a3 corner,
a4 across x's edge); pi - a has tan-half 1/t.

Results (all computed below):

* isogonal vertex (a3 = a1, a4 = a2): T = A22 (xy)^2 + 2 xy + A00 (A20 = A02 = 0), so
  xy = p with p in {(1 - t1 t2)/(1 + t1 t2), -(t1 + t2)/(t1 - t2)} =
  {cos((a1+a2)/2)/cos((a1-a2)/2), -sin((a1+a2)/2)/sin((a1-a2)/2)}.  For four isogonal
  vertices H = c v^16 and c == 0 exactly when p1 p3 = p2 p4 for some choice of the
  roots (c equals the resultant of the polynomials whose roots are the products
  p1 p3 and p2 p4, symbolically).
* anti-isogonal vertex (a3 = pi - a1, a4 = pi - a2; flat-foldable): T = A20 x^2 + 2xy + A02 y^2,
  x/y = k with k in {(t1 - t2)/(t1 + t2), -(1 + t1 t2)/(1 - t1 t2)}; H = c v^16, c == 0 iff
  k1 k2 k3 k4 = 1 for some choice (T1: z/w, T2: v/z, T3: u/v, T4: w/u).
* Miura-ori vertex (anti-isogonal and deltoid): one root k is 0 or infinity, T1 = w (2z + A02 w),
  T2 = v (2z + B20 v), T3 = v (2u + C02 v), T4 = w (2u + D20 w); (30), (33) fail identically
  and the formal F, G, H vanish identically (they prove nothing); on the non-flat branch the
  exact condition is A02 C02 = B20 D20.
* T-net / surface of revolution (deltoid vertices paired across the meridian edges w, v):
  T1 = A20 z^2 + 2zw + A00 (linear in w), ...; F and G have true degree 2 in w, C4 == D4 == 0,
  so the formal H == 0 always (proves nothing); the true resultant Res_w(F, G) vanishes iff F
  and G have a common component: here F = c (B02 w - A20 v)^2 when A20 B00 = A00 B02 (a double
  line; for a surface of revolution w = v), and the condition is that both are the same
  double line (or F proportional to G).
"""
from __future__ import annotations

import math

import flint
import numpy as np
import sympy as sp

from algebra.bricard import relations_from_sector_tangents, submesh_fold_tangents, submesh_relations, \
    vertex_relation
from algebra.domains import FLOAT, QQ
from algebra.resultants import resultants_FGH

from .flexes import flex_points
from .meshbuild import planar_3x3
from .record import ESTABLISHED, REFUTED, ProofRecord, StepTimer
from .symbolic import ring

__all__ = ["prove", "reduce_vertex", "class_H_condition", "voss_angles", "flat_foldable_angles", "miura_angles",
           "revolution_angles", "STATEMENT"]

KEY = "classes"
STATEMENT = ("Special cases of flexible meshes such as Voss nets and T-nets have already been discussed by Sauer "
             "[1970] (par. 2.1); [...] the well-known cases of T-nets and V-nets (types 1 and 2) (par. 3.4.1); "
             "DESIGN.md par. 6: symbolic flexibility of known classes (e.g. Voss vertex conditions imply H == 0).")
CONVENTIONS = ("algebra.bricard slots a1 (central), a2 (across y's edge), a3 (corner), a4 (across x's edge); "
               "T1(z, w), T2(v, z), T3(u, v), T4(w, u); angles as rational tan-halves t = tan(a/2); formal "
               "resultants of algebra.resultants; 'true' resultants with actual degrees (flint).")
Q = flint.fmpq


def _cs(t):
    d = 1 + t * t
    return ((1 - t * t) / d, 2 * t / d)


def reduce_vertex(kind):
    """Symbolic normalised relation of one vertex of the class (sympy, in the
    tan-halves t1 = tan(a1/2), t2 = tan(a2/2)); returns (matrix, zero pattern)."""
    t1, t2 = sp.symbols("t1 t2", positive=True)
    inv = lambda t: 1 / t                                               # noqa: E731
    a = {"isogonal": (t1, t2, t1, t2), "anti-isogonal": (t1, t2, inv(t1), inv(t2)),
         "deltoid (T-net, paired across y)": (t1, t1, t2, t2), "Miura (paired across x)": (t1, inv(t1), inv(t1), t1)}[kind]
    cs = [tuple(sp.cancel(c) for c in _cs(sp.sympify(t))) for t in a]
    M = vertex_relation(cs[0], cs[1], cs[2], cs[3])
    M = [[sp.factor(sp.cancel(2 * M[i][j] / M[1][1])) for j in range(3)] for i in range(3)]
    zero = tuple(f"{i}{j}" for i in range(3) for j in range(3) if M[i][j] == 0 and (i, j) != (1, 1)
                 and (i + j) % 2 == 0)
    return M, zero, (t1, t2)


def class_H_condition(kind):
    """For four isogonal ('iso') or anti-isogonal ('anti') relations with
    symbolic coefficients: the nonzero coefficients of the formal H, and
    whether the only one, c, has the same irreducible factors as the resultant
    R whose vanishing means p1 p3 = p2 p4 (iso) resp. k1 k2 k3 k4 = 1 (anti)."""
    names = [L + i for L in "ABCD" for i in ("a", "b")] + ["w", "v", "s", "t"]
    R = ring(names)
    z, two = R.zero, R.const(2)
    T = []
    for L in "ABCD":
        a, b = R[L + "a"], R[L + "b"]
        T.append([[b, z, z], [z, two, z], [z, z, a]] if kind == "iso" else [[z, z, b], [z, two, z], [a, z, z]])
    H = resultants_FGH(T).H
    nz = [k for k, c in enumerate(H) if not c.is_zero()]
    s, t = R["s"], R["t"]
    si = R.names.index("s")

    def prod_poly(L1, L2):     # roots: products r1 r2 of roots of a r^2 + 2 r + b
        f = R[L1 + "a"] * t ** 2 + 2 * t + R[L1 + "b"]
        g = R[L2 + "a"] * s ** 2 + 2 * s * t + R[L2 + "b"] * t ** 2
        return f.resultant(g, "t")
    P13, P24 = prod_poly("A", "C"), prod_poly("B", "D")
    if kind == "anti":         # k1 k3 * k2 k4 = 1: reverse P24 (roots 1/(k2 k4))
        d = P24.degrees()[si]
        terms = {}
        for e, c in P24.to_dict().items():
            e2 = list(e)
            e2[si] = d - e[si]
            terms[tuple(e2)] = c
        P24 = R.ctx.from_dict(terms)
    Rr = P13.resultant(P24, "s")
    c = H[nz[0]] if nz else R.zero
    fc, fr = c.factor(), Rr.factor()
    same = sorted((str(f), e) for f, e in fc[1]) == sorted((str(f), e) for f, e in fr[1])
    return nz, same, len(str(c))


# --------------------------------------------------------------------------- instances (exact angles)
def _central(t1, t2, t3):
    """Fourth central tan-half so that the four central angles sum to 2 pi."""
    return -(t1 + t2 + t3 - t1 * t2 * t3) / (1 - t1 * t2 - t2 * t3 - t3 * t1)


def voss_angles(tc, ts, close=True, perturb=Q(0)):
    """Isogonal 3x3: central tan-halves tc[0..2] (the 4th from the sum), side
    tan-halves ts[0..2]; the 4th side angle solves p1 p3 = p2 p4 on the
    cos-branch p = (1 - t1 t2)/(1 + t1 t2) (``close``), plus ``perturb``."""
    c = list(tc) + [_central(*tc)]
    p = [(1 - c[k] * ts[k]) / (1 + c[k] * ts[k]) for k in range(3)]
    p4 = p[0] * p[2] / p[1]
    s4 = (1 - p4) / (c[3] * (1 + p4)) + perturb
    s = list(ts) + [s4]
    return [[c[k], s[k], c[k], s[k]] for k in range(4)]


def flat_foldable_angles(tc, ts, branches="SSCC", perturb=Q(0)):
    """Anti-isogonal 3x3; the 4th side angle closes k1 k2 k3 k4 = 1, with the
    branch ``branches[i]`` at vertex i: 'S' k = (t1 - t2)/(t1 + t2), 'C'
    k = -(1 + t1 t2)/(1 - t1 t2) (t1 central, t2 the side angle across y)."""
    c = list(tc) + [_central(*tc)]
    kf = {"S": lambda a, b: (a - b) / (a + b), "C": lambda a, b: -(1 + a * b) / (1 - a * b)}
    k = [kf[branches[i]](c[i], ts[i]) for i in range(3)]
    k4 = 1 / (k[0] * k[1] * k[2])
    s4 = c[3] * (1 - k4) / (1 + k4) if branches[3] == "S" else -(1 + k4) / (c[3] * (1 - k4))
    s = list(ts) + [s4 + perturb]
    return [[c[i], s[i], 1 / c[i], 1 / s[i]] for i in range(4)]


def miura_angles(g, g1=None, g2=None):
    """3x3 with a Miura-ori vertex (anti-isogram and deltoid, equal angles
    split by the straight crease z at c0, c1 and u at c2, c3) at every inner
    vertex; central tan-halves g (c0), g1 (c1), g2 (c2), the 4th from the sum.
    Miura-ori: g1 = 1/g, g2 = g (parallelogram faces); other values: controls."""
    g1 = 1 / g if g1 is None else g1
    g2 = g if g2 is None else g2
    g3 = _central(g, g1, g2)
    return [[g, 1 / g, 1 / g, g], [g1, g1, 1 / g1, 1 / g1], [g2, 1 / g2, 1 / g2, g2], [g3, g3, 1 / g3, 1 / g3]]


def revolution_angles(th, ph, ps, ph1=None):
    """Discrete surface of revolution: central isosceles trapezoid (theta at the
    top vertices c0, c1), face above with base angle phi, face below with ps;
    ``ph1`` breaks the mirror symmetry at c1 (control)."""
    ph1 = ph if ph1 is None else ph1
    it = 1 / th
    return [[th, th, ph, ph], [th, ph1, ph1, th], [it, it, ps, ps], [it, ps, ps, it]]


def _H(t):
    return resultants_FGH(relations_from_sector_tangents(QQ, t).T)


def _true_resultant(T):
    """Res_w(F, G) with actual degrees (flint), F, G from algebra.res_F/res_G."""
    R = ring(["w", "v"])
    res = resultants_FGH(T)
    F = sum((R.const(res.F[i][j]) * R["w"] ** i * R["v"] ** j for i in range(5) for j in range(5)
             if res.F[i][j] != 0), R.zero)
    G = sum((R.const(res.G[i][j]) * R["w"] ** i * R["v"] ** j for i in range(5) for j in range(5)
             if res.G[i][j] != 0), R.zero)
    return R, F, G, F.resultant(G, "w")


def _float_flex(T):
    """Sweep z; w from T1 and v from T2 (both linear in them for T-net vertices),
    u the root of T3(., v) with the smaller |T4(w, u)| (either branch may close);
    returns (count, max over the sweep of that residual)."""
    Tf = [[[float(c) for c in row] for row in M] for M in T]
    worst, n = 0.0, 0
    for z in np.linspace(0.3, 1.2, 25):
        w = -(Tf[0][2][0] * z * z + Tf[0][0][0]) / (2 * z)
        v = -(Tf[1][0][2] * z * z + Tf[1][0][0]) / (2 * z)
        a = Tf[2][2][0] + Tf[2][2][2] * v * v
        b = 2 * v
        c = Tf[2][0][0] + Tf[2][0][2] * v * v
        disc = b * b - 4 * a * c
        if disc < 0:
            continue
        us = [(-b + sg * math.sqrt(disc)) / (2 * a) for sg in (1, -1)]
        res = [abs(sum(Tf[3][i][j] * w ** i * uu ** j for i in range(3) for j in range(3))) for uu in us]
        worst = max(worst, min(res))
        n += 1
    return n, worst


def _coords_check(t, points):
    sec = [[(float(c), float(s)) for c, s in (_cs(x) for x in row)] for row in t]
    Tq = relations_from_sector_tangents(QQ, t).T
    err_f, err_T = 0.0, 0.0
    for X in points:
        P = planar_3x3(sec, [float(x) for x in X])
        Qp = [tuple(p) for p in P]
        ft = submesh_fold_tangents(FLOAT, Qp)
        err_f = max(err_f, max(abs(float(a) - float(b)) for a, b in zip(ft, X)))
        S = submesh_relations(FLOAT, Qp)
        err_T = max(err_T, max(abs(float(S.T[k][i][j]) - float(Tq[k][i][j])) for k in range(4) for i in range(3)
                               for j in range(3)))
    return err_f, err_T


def prove(reduced: bool = False) -> ProofRecord:
    tm = StepTimer()
    ws = [Q(k, 5) for k in (1, 2, 3, 4, 6, 7, 8)]
    parts = [_vertex_reductions(tm), _class_resultants(tm), _instances(tm, ws)]
    miura, zero_pattern = _miura(tm, ws)
    parts += [miura, _tnet(tm)]
    ev = [x for p in parts for x in p[0]]
    facts = [x for p in parts for x in p[1]]
    computed = [x for p in parts for x in p[2]] + CLASS_FORMULAS
    ok = all(p[3] for p in parts)
    ev.append("Conclusion: the vertex conditions alone do not give H == 0; each class needs one more relation "
              "between the four vertices (products of the branch constants around the central face), and for "
              "Miura-ori and T-nets the formal resultant of Appendix A vanishes identically whatever the angles "
              "((30) resp. (34) fail identically), so only the true-degree computation or the branch condition decides.")
    return ProofRecord(KEY, "Known classes: Voss, flat-foldable/Miura-ori, T-nets", STATEMENT,
                       "par. 2.1, 3.4.1; DESIGN.md par. 6", CONVENTIONS, tuple(computed),
                       ESTABLISHED if ok else REFUTED, tuple(ev), (), tuple(facts), tm.steps, tm.total,
                       notes=("Miura zero pattern per relation (row-major 3x3, True = coefficient 0): "
                              + str(zero_pattern),))


def _vertex_reductions(tm):
    """The vertex types' relations reduced symbolically (sympy): which coefficients vanish, the branch constants."""
    ev, facts, computed, ok = [], [], [], True
    with tm.step("vertex reductions (sympy, algebra.vertex_relation on tan-halves)"):
        red = {}
        for kind in ("isogonal", "anti-isogonal", "deltoid (T-net, paired across y)", "Miura (paired across x)"):
            M, zero, (t1, t2) = reduce_vertex(kind)
            red[kind] = (M, zero)
            computed.append((f"{kind} vertex: normalised T", sp.latex(sp.Matrix(M))))
        Mi = red["isogonal"][0]
        roots_iso = [(1 - t1 * t2) / (1 + t1 * t2), -(t1 + t2) / (t1 - t2)]
        iso_ok = all(sp.cancel(Mi[2][2] * p ** 2 + 2 * p + Mi[0][0]) == 0 for p in roots_iso)
        Ma = red["anti-isogonal"][0]
        roots_anti = [(t1 - t2) / (t1 + t2), -(1 + t1 * t2) / (1 - t1 * t2)]
        anti_ok = all(sp.cancel(Ma[2][0] * k ** 2 + 2 * k + Ma[0][2]) == 0 for k in roots_anti)
    ev.append("vertex reductions, coefficients vanishing identically: " + "; ".join(
        f"{k}: {', '.join('A' + z for z in red[k][1])}" for k in red) + f". Isogonal: xy = p with p in "
        f"{{(1 - t1 t2)/(1 + t1 t2), -(t1 + t2)/(t1 - t2)}} (checked: {iso_ok}); anti-isogonal: x/y = k in "
        f"{{(t1 - t2)/(t1 + t2), -(1 + t1 t2)/(1 - t1 t2)}} (checked: {anti_ok}).")
    ok &= iso_ok and anti_ok and set(red["isogonal"][1]) == {"02", "20"} and set(red["anti-isogonal"][1]) == {"00", "22"}
    ok &= set(red["deltoid (T-net, paired across y)"][1]) == {"02", "22"}
    ok &= set(red["Miura (paired across x)"][1]) == {"00", "20", "22"}
    return ev, facts, computed, ok


def _class_resultants(tm):
    """Isogonal and anti-isogonal classes with symbolic coefficients: H = c v^16 and c against the condition."""
    ev, facts, computed, ok = [], [], [], True
    with tm.step("class resultants: H = c v^16, c vs the product resultant (flint)"):
        cls = {k: class_H_condition(k) for k in ("iso", "anti")}
    for k, (nz, same, n) in cls.items():
        ev.append(f"{'isogonal' if k == 'iso' else 'anti-isogonal'} class, symbolic coefficients: formal H has "
                  f"nonzero coefficients only at v^{nz}; c and the resultant expressing "
                  f"{'p1 p3 = p2 p4' if k == 'iso' else 'k1 k2 k3 k4 = 1'} have the same irreducible factors: {same}.")
        ok &= nz == [16] and same
    facts += [("iso_H_support", tuple(cls["iso"][0])), ("iso_condition_matches", cls["iso"][1]),
              ("anti_H_support", tuple(cls["anti"][0])), ("anti_condition_matches", cls["anti"][1])]
    return ev, facts, computed, ok


def _instances(tm, ws):
    """Exact Voss and flat-foldable instances: H == 0, controls, exact flex points, 3D coordinates."""
    ev, facts, computed, ok = [], [], [], True
    with tm.step("Voss (isogonal) and flat-foldable instances, controls, flex points, coordinates"):
        inst = {}
        for name, fn, tc, ts in (
                ("Voss net (isogonal, non-Miura)", voss_angles, (Q(2, 3), Q(3, 4), Q(4, 5)), (Q(3, 5), Q(5, 7), Q(2, 3))),
                ("flat-foldable (anti-isogonal, non-Miura)", flat_foldable_angles, (Q(2, 3), Q(2, 3), Q(2, 3)),
                 (Q(1, 3), Q(1, 2), Q(2, 5)))):
            t = fn(tc, ts)
            tbad = fn(tc, ts, perturb=Q(1, 9))
            H, Hb = _H(t).H, _H(tbad).H
            T = relations_from_sector_tangents(QQ, t).T
            pts = flex_points(T, ws)
            ef, eT = _coords_check(t, pts[:3])
            valid = all(x > 0 for row in t for x in row)
            inst[name] = (all(h == 0 for h in H), [k for k, h in enumerate(Hb) if h != 0], len({p[2] for p in pts}),
                          ef, eT, valid)
    for name, (hz, hb, nv, ef, eT, valid) in inst.items():
        ev.append(f"{name}, exact angles satisfying the condition (all tan-halves > 0: {valid}): H == 0 exactly: "
                  f"{hz}; exact flex points with {nv} distinct v; 3D coordinates: fold error {ef:.1e}, relation "
                  f"error {eT:.1e}. Control (one side angle moved, vertex conditions kept): H has nonzero "
                  f"coefficients at v^{hb}.")
        ok &= hz and hb == [16] and nv >= 5 and ef < 1e-9 and eT < 1e-9 and valid
        facts += [(f"{name.split()[0]}_H_zero", hz), (f"{name.split()[0]}_control_support", tuple(hb))]
    return ev, facts, computed, ok


def _miura(tm, ws):
    """Miura-ori: formal F, G vanish identically; the non-flat branch condition A02 C02 = B20 D20."""
    ev, facts, computed, ok = [], [], [], True
    with tm.step("Miura-ori: vacuous formal resultants, non-flat branch condition"):
        g = Q(1, 2)
        out = {}
        for label, t in (("Miura-ori", miura_angles(g)), ("control (angle at c1 moved)", miura_angles(g, Q(9, 5)))):
            T = relations_from_sector_tangents(QQ, t).T
            res = resultants_FGH(T)
            Fz = all(c == 0 for row in res.F for c in row)
            Gz = all(c == 0 for row in res.G for c in row)
            cond = T[0][0][2] * T[2][0][2] - T[1][2][0] * T[3][2][0]       # A02 C02 - B20 D20
            pts = flex_points(T, ws)
            out[label] = (Fz, Gz, cond, len({p[2] for p in pts}))
        zero_pattern = [[T[k][i][j] == 0 for i in range(3) for j in range(3)] for k in range(4)]
    for label, (Fz, Gz, cond, nv) in out.items():
        ev.append(f"{label}: formal F == 0: {Fz}, G == 0: {Gz} (so H == 0 proves nothing); A02 C02 - B20 D20 = "
                  f"{cond}; exact non-flat flex points with {nv} distinct v.")
    ok &= out["Miura-ori"][0] and out["Miura-ori"][1] and out["Miura-ori"][2] == 0 and out["Miura-ori"][3] >= 5
    ctrl = out["control (angle at c1 moved)"]
    ok &= ctrl[2] != 0 and ctrl[3] == 0
    facts += [("miura_formal_F_zero", out["Miura-ori"][0]), ("miura_condition", str(out["Miura-ori"][2])),
              ("miura_control_condition_zero", ctrl[2] == 0), ("miura_flex_v_values", out["Miura-ori"][3]),
              ("miura_control_flex_v_values", ctrl[3])]
    return (ev, facts, computed, ok), zero_pattern


def _tnet(tm):
    """T-nets (surfaces of revolution): the true resultant vanishes (F and G share a component)."""
    ev, facts, computed, ok = [], [], [], True
    with tm.step("T-net (surface of revolution): true resultant, double line"):
        outT = {}
        for label, t in (("surface of revolution", revolution_angles(Q(3, 2), Q(3, 5), Q(3, 4))),
                         ("control (mirror symmetry broken at c1)", revolution_angles(Q(3, 2), Q(3, 5), Q(3, 4), Q(4, 5)))):
            T = relations_from_sector_tangents(QQ, t).T
            res = resultants_FGH(T)
            formal_H_zero = all(h == 0 for h in res.H)
            C4z = all(c == 0 for c in res.C4)
            R, F, G, Ht = _true_resultant(T)
            fF, fG = F.factor(), G.factor()
            A20, A00, B02, B00 = T[0][2][0], T[0][0][0], T[1][0][2], T[1][0][0]
            outT[label] = (formal_H_zero, C4z, Ht.is_zero(), [(str(f), e) for f, e in fF[1]],
                           [(str(f), e) for f, e in fG[1]], A20 * B00 - A00 * B02, _float_flex(T))
    for label, (fh, c4z, htz, fF, fG, dl, fl) in outT.items():
        ev.append(f"T-net, {label}: formal H == 0: {fh} (C4 == 0: {c4z}, so (34) fails and the formal H proves "
                  f"nothing); true Res_w(F, G) == 0: {htz}; factors of F: {fF}; of G: {fG}; A20 B00 - A00 B02 = {dl}; "
                  f"sweep of z over {fl[0]} values (w, v from T1, T2, u from T3): max |T4| = {fl[1]:.1e}.")
    rev, ctl = outT["surface of revolution"], outT["control (mirror symmetry broken at c1)"]
    ok &= rev[0] and rev[1] and rev[2] and rev[5] == 0 and rev[6][1] < 1e-12 and ctl[0] and not ctl[2] and ctl[6][1] > 1e-6
    facts += [("tnet_formal_H_zero", rev[0]), ("tnet_true_H_zero", rev[2]), ("tnet_F_factors", tuple(x[0] for x in rev[3])),
              ("tnet_control_true_H_zero", ctl[2]), ("tnet_control_formal_H_zero", ctl[0]),
              ("tnet_flex_residual", rev[6][1]), ("tnet_control_flex_residual", ctl[6][1])]
    return ev, facts, computed, ok


CLASS_FORMULAS = [
    ("isogonal condition", r"H = c\,v^{16},\ c=0 \iff p_1p_3=p_2p_4,\ p\in\Big\{\frac{\cos\frac{a_1+a_2}{2}}"
                           r"{\cos\frac{a_1-a_2}{2}},\ -\frac{\sin\frac{a_1+a_2}{2}}{\sin\frac{a_1-a_2}{2}}\Big\}"),
    ("anti-isogonal condition", r"H = c\,v^{16},\ c=0 \iff k_1k_2k_3k_4=1,\ k\in\Big\{\frac{\sin\frac{a_1-a_2}{2}}"
                                r"{\sin\frac{a_1+a_2}{2}},\ -\frac{\cos\frac{a_1-a_2}{2}}{\cos\frac{a_1+a_2}{2}}\Big\}"),
    ("Miura-ori", r"T_1=w(2z+A_{02}w),\ T_2=v(2z+B_{20}v),\ T_3=v(2u+C_{02}v),\ T_4=w(2u+D_{20}w);"
                  r"\ F\equiv G\equiv 0;\ \text{flex} \iff A_{02}C_{02}=B_{20}D_{20}"),
    ("T-net", r"F = 4B_{02}B_{00}w^2-4(A_{20}B_{00}+A_{00}B_{02})vw+4A_{20}A_{00}v^2+(A_{20}B_{00}-A_{00}B_{02})^2;"
              r"\ \mathrm{Res}_w(F,G)\equiv0 \iff F, G \text{ share a component}"),
]
