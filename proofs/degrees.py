"""Item 3: degree of H, evenness (planar), odd powers (skew), and the symmetry
(u, v, z, w) -> (-u, -v, -z, -w) (Appendix A, after (34); Prop. A.5).

Proof structure (every step computed):

1. F = Res_z(T1, T2) and G = Res_u(T3, T4) are computed symbolically with
   ``algebra.resultants`` for generic coefficients (16 planar, 32 skew
   symbols): formal degree 4 in w, coefficients of degree <= 4 in v.
2. For generic quartics f, g in w (10 symbols) the resultant is bihomogeneous
   of bidegree (4, 4) in the coefficients of f and g (every term checked), so
   ``deg_v H <= 4*4 + 4*4 = 32``; random exact instances attain 32.
3. Planar: every T_i is invariant under (x, y) -> (-x, -y) (symbolic), F and G
   contain only monomials w^i v^j with i + j even (symbolic), so
   F(w, -v) = F(-w, v); and Res_w(f(-w), g(-w)) = Res_w(f, g) for generic
   quartics (symbolic identity).  Hence H(-v) = Res_w(F(-w, v), G(-w, v)) =
   H(v): H is even.  Random exact instances confirm (odd coefficients == 0).
4. Skew: T~ is not invariant; generic F has monomials with i + j odd, and an
   exact random skew instance, and a skew 3x3 mesh from coordinates in ball
   arithmetic, have H with a certainly nonzero odd coefficient.
"""
from __future__ import annotations

import random

import flint

from algebra.bricard import relations_from_sector_tangents, submesh_relations
from algebra.domains import QQ, arb_domain
from algebra.resultants import res_F, res_G, resultants_FGH

from .record import ESTABLISHED, REFUTED, ProofRecord, StepTimer
from .symbolic import bivariate, coefficient_names, planar_relation, ring, skew_relation

__all__ = ["prove", "random_planar_system", "random_skew_system", "random_angle_tangents",
           "skew_mesh_points", "STATEMENT"]

KEY = "H-degree"
STATEMENT = ("Elimination of w leads to the resultant H(v) which is a polynomial of degree at most 32 "
             "involving only even orders. Actually already the original system T_1 = T_2 = T_3 = T_4 = 0 "
             "is obviously symmetric w.r.t. to the substitution (u, v, z, w) -> (-u, -v, -z, -w). [...] "
             "(skew case) The counting arguments we used in the planar faces case still work, leading to a "
             "resultant H of degree 32. However, equations are not symmetric [...]")
CONVENTIONS = ("T1(z, w), T2(v, z), T3(u, v), T4(w, u) as 3x3 coefficient matrices, mixed coefficient 2 "
               "(algebra.bricard); F = Res_z(T1, T2), G = Res_u(T3, T4), H = Res_w(F, G) with formal "
               "degrees 2, 2, 4 (algebra.resultants, Sylvester sign convention). Skew: T~ = T + P21 x^2 y + "
               "P12 x y^2 + P10 x + P01 y.")


def _rand_q(rng, lo=-9, hi=9, den=7):
    while True:
        q = flint.fmpq(rng.randint(lo * den, hi * den), rng.randint(1, den))
        if q != 0:
            return q


def random_planar_system(rng):
    """Four planar relations with random nonzero rational coefficients."""
    two, z = flint.fmpq(2), flint.fmpq(0)
    return tuple([[_rand_q(rng), z, _rand_q(rng)], [z, two, z], [_rand_q(rng), z, _rand_q(rng)]]
                 for _ in range(4))


def random_skew_system(rng):
    two = flint.fmpq(2)
    out = []
    for _ in range(4):
        M = [[_rand_q(rng) for _ in range(3)] for _ in range(3)]
        M[1][1] = two
        out.append(M)
    return tuple(out)


def random_angle_tangents(rng):
    """Rational tan-halves t[k][m] of the 16 sector angles of a planar 3x3
    (k = vertex c_k, m = a1..a4, a1 central), the central angles summing to
    2 pi (the fourth central half-angle is pi minus the other three)."""
    while True:
        t = [[flint.fmpq(rng.randint(2, 40), rng.randint(2, 40)) for _ in range(4)] for _ in range(4)]
        a, b, c = t[0][0], t[1][0], t[2][0]
        s = (a + b + c - a * b * c) / (1 - a * b - b * c - c * a)   # tan(h1 + h2 + h3)
        t4 = -s
        if t4 > 0:
            t[3][0] = t4
            return t
    # unreachable


def skew_mesh_points(rng, dom):
    """A 3x3 submesh (16 points, local index 4a + b) with skew faces: a grid
    with rational random heights, as points of ``dom``."""
    Q = []
    for a in range(4):
        for b in range(4):
            h = flint.fmpq(rng.randint(-30, 30), 40)
            Q.append((dom(b + flint.fmpq(rng.randint(-3, 3), 20)), dom(a + flint.fmpq(rng.randint(-3, 3), 20)),
                      dom(h)))
    return Q


def _H_degree(H):
    d = max((k for k, c in enumerate(H) if c != 0), default=-1)
    return d


def _generic_resultant_check():
    """Generic quartics: Res(f(-w), g(-w)) == Res(f, g); bidegree (4, 4)."""
    names = [f"f{i}" for i in range(5)] + [f"g{i}" for i in range(5)] + ["w"]
    R = ring(names)
    w = R["w"]
    f = sum((R[f"f{i}"] * w ** i for i in range(5)), R.zero)
    g = sum((R[f"g{i}"] * w ** i for i in range(5)), R.zero)
    fm = sum((R[f"f{i}"] * (-w) ** i for i in range(5)), R.zero)
    gm = sum((R[f"g{i}"] * (-w) ** i for i in range(5)), R.zero)
    r = f.resultant(g, "w")
    rm = fm.resultant(gm, "w")
    bideg = set()
    for exps in r.to_dict():
        bideg.add((sum(exps[0:5]), sum(exps[5:10])))
    # the same resultant from algebra's Bezout code (coefficients as constant polys in v)
    from algebra.resultants import resultant_bezout
    rb = resultant_bezout([[R[f"f{i}"]] for i in range(5)], [[R[f"g{i}"]] for i in range(5)])[0]
    return (rm - r).is_zero(), bideg, (rb - r).is_zero(), len(r.to_dict())


def _symbolic_FG(skew):
    letters = ("A", "B", "C", "D")
    R = ring(coefficient_names(skew=skew, letters=letters) + ["w", "v"])
    mk = skew_relation if skew else planar_relation
    T = [mk(R, L) for L in letters]
    F = res_F(T[0], T[1])
    G = res_G(T[2], T[3])
    return R, T, F, G


def _monomials(P):
    return sorted({(i, j) for i, row in enumerate(P) for j, c in enumerate(row) if not c.is_zero()})


def _relation_parity(R, T):
    """T(-x, -y) - T(x, y) as a polynomial (zero for planar relations)."""
    x, y = R["w"], R["v"]   # any two generators serve as x, y here
    p = bivariate(T, R, "w", "v")
    pm = p.compose(*[(-x if n == "w" else (-y if n == "v" else R[n])) for n in R.names])
    return pm - p


def prove(reduced: bool = False) -> ProofRecord:
    t = StepTimer()
    rng = random.Random(20240531)
    n_inst = 2 if reduced else 6
    ev, facts, computed = [], [], []
    with t.step("generic quartic resultant: bidegree, Res(f(-w), g(-w)) = Res(f, g)"):
        sym_even, bideg, bezout_same, nterms = _generic_resultant_check()
    ev.append(f"Generic quartics (10 symbols): Res_w(f(-w), g(-w)) - Res_w(f, g) == 0: {sym_even}; every "
              f"one of the {nterms} terms has bidegree {sorted(bideg)} in (f, g); algebra's Bezout "
              f"resultant equals flint's: {bezout_same}. With deg_v of F's and G's coefficients <= 4 this "
              f"gives deg_v H <= 4*4 + 4*4 = 32.")
    ok = sym_even and bideg == {(4, 4)} and bezout_same
    with t.step("symbolic F, G (planar, 16 symbols; skew, 32 symbols)"):
        out = {}
        for skew in (False, True):
            R, T, F, G = _symbolic_FG(skew)
            mF, mG = _monomials(F), _monomials(G)
            degw = max(i for i, _ in mF + mG)
            degv = max(j for _, j in mF + mG)
            oddF = [m for m in mF if sum(m) % 2]
            oddG = [m for m in mG if sum(m) % 2]
            par = [_relation_parity(R, Ti).is_zero() for Ti in T]
            out[skew] = (degw, degv, oddF, oddG, par)
    for skew, (degw, degv, oddF, oddG, par) in out.items():
        tag = "skew" if skew else "planar"
        ev.append(f"{tag}: generic F and G have formal degree {degw} in w and coefficients of degree <= {degv} "
                  f"in v; monomials w^i v^j with i+j odd: F {len(oddF)}, G {len(oddG)}"
                  + (f" (e.g. {oddF[:4]})" if oddF else "") + f"; T_i(-x,-y) == T_i(x,y) for i=1..4: {par}.")
        facts += [(f"{tag}_deg_w_FG", degw), (f"{tag}_deg_v_coeffs", degv), (f"{tag}_odd_monomials_F", len(oddF)),
                  (f"{tag}_relations_symmetric", all(par))]
    ok &= out[False][0] == 4 and out[False][1] == 4 and not out[False][2] and not out[False][3]
    ok &= all(out[False][4]) and not any(out[True][4]) and bool(out[True][2])
    ev_i, ok_i, (degs_p, odd_p, degs_g, odd_g, degs_s, odd_s), example = _random_instances(t, rng, n_inst)
    ev_s, ok_s, odd_certain = _skew_mesh(t, rng)
    ev += ev_i + ev_s
    ok &= ok_i
    ok &= ok_s
    facts += [("planar_deg_H_instances", tuple(degs_p + degs_g)), ("planar_odd_coeffs_instances", tuple(odd_p + odd_g)),
              ("skew_deg_H_instances", tuple(degs_s)), ("skew_odd_coeffs_instances", tuple(odd_s)),
              ("skew_mesh_odd_certain", tuple(odd_certain)), ("generic_res_even", sym_even),
              ("generic_res_bidegree", tuple(sorted(bideg)))]
    computed = (("deg_v H", "<= deg_w(G) max deg_v F_i + deg_w(F) max deg_v G_i = 4*4 + 4*4 = 32 (attained)"),
                ("planar parity", "F(-w,-v) = F(w,v), G(-w,-v) = G(w,v) ; Res_w(f(-w), g(-w)) = Res_w(f, g) "
                                  "=> H(-v) = H(v)"),
                ("skew T~(-x,-y) - T~(x,y)", "-2 (P21 x^2 y + P12 x y^2 + P10 x + P01 y)"),
                ("skew odd coefficient example", f"[v^{example[0]}] H = {example[1]}"))
    return ProofRecord(KEY, "Degree of H, evenness, skew odd powers, symmetry", STATEMENT,
                       "Appendix A, after (34), (35); Prop. A.5", CONVENTIONS, computed,
                       ESTABLISHED if ok else REFUTED, tuple(ev), (), tuple(facts), t.steps, t.total)


def _random_instances(t, rng, n_inst):
    """Random exact instances (QQ): degree and parity of H for planar systems, planar meshes from sector
    angles, and skew systems: ``(evidence, ok, degrees/odd counts, example)``."""
    with t.step("random exact instances (QQ): degree and parity of H"):
        degs_p, odd_p, degs_g, odd_g, degs_s, odd_s = [], [], [], [], [], []
        example = None
        for _ in range(n_inst):
            H = resultants_FGH(random_planar_system(rng)).H
            degs_p.append(_H_degree(H))
            odd_p.append(sum(1 for k in range(1, 33, 2) if H[k] != 0))
            Tg = relations_from_sector_tangents(QQ, random_angle_tangents(rng)).T
            H = resultants_FGH(Tg).H
            degs_g.append(_H_degree(H))
            odd_g.append(sum(1 for k in range(1, 33, 2) if H[k] != 0))
            H = resultants_FGH(random_skew_system(rng)).H
            degs_s.append(_H_degree(H))
            odds = [k for k in range(1, 33, 2) if H[k] != 0]
            odd_s.append(len(odds))
            if example is None and odds:
                example = (odds[0], H[odds[0]])
    ev = [f"{n_inst} random rational planar systems: deg H = {degs_p}, nonzero odd coefficients "
          f"{odd_p}; {n_inst} planar 3x3 meshes from random rational sector angles "
          f"(relations_from_sector_tangents): deg H = {degs_g}, nonzero odd coefficients {odd_g}."]
    ev.append(f"{n_inst} random rational skew systems: deg H = {degs_s}, nonzero odd coefficients {odd_s}; "
              f"e.g. the coefficient of v^{example[0]} is {example[1]}.")
    ok = all(d == 32 for d in degs_p + degs_g + degs_s) and not any(odd_p) and not any(odd_g)
    ok &= all(o > 0 for o in odd_s)
    return ev, ok, (degs_p, odd_p, degs_g, odd_g, degs_s, odd_s), example


def _skew_mesh(t, rng):
    """A skew 3x3 mesh from coordinates in arb (128 bits): odd coefficients of H certainly nonzero."""
    with t.step("skew 3x3 mesh from coordinates (arb balls, 128 bits)"):
        dom = arb_domain(128)
        with dom.context():
            Q = skew_mesh_points(rng, dom)
            sysm = submesh_relations(dom, Q)
            H = resultants_FGH(sysm.T, dom).H
            odd_certain = [k for k in range(1, 33, 2) if dom.nonzero(H[k]) is True]
            twist_nonzero = [dom.nonzero(s) for s, _ in sysm.twist]
            deg_certain = max((k for k in range(33) if dom.nonzero(H[k]) is True), default=-1)
            ex_k = odd_certain[0] if odd_certain else None
            ex_val = H[ex_k].str(5, radius=True) if ex_k is not None else ""
    ev = [f"skew 3x3 mesh from coordinates (twists certainly nonzero: {twist_nonzero}): odd k with the "
          f"coefficient of v^k certainly nonzero (ball excludes 0): {odd_certain}; e.g. v^{ex_k}: {ex_val}; "
          f"highest certainly nonzero coefficient v^{deg_certain}."]
    return ev, bool(odd_certain), odd_certain
