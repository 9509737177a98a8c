"""Item 6: Appendix B, the linear conjugate type, anti-deltoid subtype
(Izmestiev 2017), reconstructed, solved by the regularised Newton method of
4.3.1, and shown flexible (H == 0).

Labelling (reconstructed; Fig. 15 is not in the text).  Vertex i of the
central face is c_{i-1} of ``algebra.bricard`` (T_i lives there).  At every
vertex d_i is the central-face angle (so d1 + d2 + d3 + d4 = 2 pi is the
planarity of the central face) and b_i the corner-face angle (opposite to
d_i); a_i is the angle of the side face shared with the neighbouring vertex
across the edge z (vertices 1, 2) or u (vertices 3, 4), c_i the other side
face.  In ``algebra.bricard``'s slots (a1 central, a2 across y's edge, a3
corner, a4 across x's edge): vertices 1, 3 = (d, c, b, a), vertices 2, 4 =
(d, a, b, c).  delta_i = d_i (Izmestiev's base angle).

Reconstructed constraints (11 equations in 16 unknowns, as 4.3.1 says):
d1 + d2 + d3 + d4 = 2 pi; a1 + d1 = b1 + c1 = a3 + b3 = c3 + d3 = a2 + c2 = b2 + d2 = a4 + c4 =
b4 + d4 = pi; kappa4 (mu1 - 1)/cos d1 = kappa2 (lambda3 - 1)/cos d3; kappa4^2 mu1 = lambda3.
So vertices 1, 3 are anti-deltoids (adjacent angles supplementary) and 2, 4 anti-isograms
(opposite angles supplementary): kappa (an (anti)isogram quantity) is used at 2 and 4 and
lambda, mu ((anti)deltoid quantities) at 3 and 1.  Derivation in our conventions: at an
anti-deltoid vertex with a1 + a4 = pi the relation is ``x [x (m22 y^2 + m20) + m11 y] = 0``, i.e.
``1/x = -(sin(d - c)/(2 sin c)) (y + mu/y)``; at an anti-isogram it is homogeneous,
``y/x = kappa``; closing the loop w -> z -> v -> u -> w gives exactly the two nonlinear
constraints.
"""
from __future__ import annotations

import math

import flint
import mpmath
import numpy as np

from algebra.bricard import LOCAL_FACES, relations_from_sector_tangents, submesh_fold_tangents, \
    submesh_relations
from algebra.domains import FLOAT, QQ, arb_domain
from algebra.isometry import face_pair_lengths
from algebra.resultants import resultants_FGH

from .flexes import flex_points
from .meshbuild import planar_3x3
from .record import ERRATUM, REFUTED, Erratum, ProofRecord, StepTimer

__all__ = ["prove", "constraints", "regularised_newton", "slot_tangents", "exact_instance",
           "LETTERS", "SLOTS", "VARIANTS", "STATEMENT"]

KEY = "B"
STATEMENT = ("With the notation lambda_i := (tan d_i + tan a_i)/(tan d_i - tan a_i), mu_i := (tan d_i + tan c_i)/"
             "(tan d_i - tan c_i), kappa_i in { sin 1/2(a_i - b_i) / sin 1/2(a_i + b_i), cos 1/2(a_i - b_i) / "
             "cos 1/2(a_i + b_i) } [...] the variables a_i, ..., d_i obey d_1 + d_2 + d_3 + d_4 = 2 pi (expressing "
             "planarity of the central face), further the linear constraints a_1 + d_1 = b_1 + c_1 = a_3 + b_3 = "
             "c_3 + d_3 = a_2 + c_2 = b_2 + c_2 = a_4 + c_4 = b_4 + c_4 = pi, and the nonlinear constraints "
             "kappa_4 (mu_1 - 1)/cos delta_1 = kappa_2 (lambda_3 - 1)/cos delta_3, kappa_4^2 mu_1 = lambda_3. The "
             "linear constraints express the fact that opposite vertices No. 2 and 4 are of the anti-deltoid type "
             "and vertices No. 1 and 3 are of the anti-isogram type [Izmestiev 2017, par. 3.6].  (4.3.1: Such a "
             "system, written as F(X) = 0, is solved by a regularized Newton method [...] 11 linear equations "
             "in 16 variables. We regularize by solving for ||h|| -> min [...] Moore-Penrose pseudoinverse.)")
LETTERS = "abcd"
# bricard slots (a1 central, a2 across y, a3 corner, a4 across x) -> letter, per vertex 1..4
SLOTS = ("dcba", "dabc", "dcba", "dabc")
LINEAR = {
    "reconstructed": (("a", 1, "d", 1), ("b", 1, "c", 1), ("a", 3, "b", 3), ("c", 3, "d", 3),
                      ("a", 2, "c", 2), ("b", 2, "d", 2), ("a", 4, "c", 4), ("b", 4, "d", 4)),
    "printed": (("a", 1, "d", 1), ("b", 1, "c", 1), ("a", 3, "b", 3), ("c", 3, "d", 3),
                ("a", 2, "c", 2), ("b", 2, "c", 2), ("a", 4, "c", 4), ("b", 4, "c", 4)),
    # vertex types as the sentence names them (anti-isogram at 1, 3; anti-deltoid at 2, 4)
    "sentence": (("a", 1, "c", 1), ("b", 1, "d", 1), ("a", 3, "c", 3), ("b", 3, "d", 3),
                 ("a", 2, "d", 2), ("b", 2, "c", 2), ("a", 4, "d", 4), ("b", 4, "c", 4)),
}
VARIANTS = tuple(LINEAR)


def _i(letter, vertex):
    return 4 * (vertex - 1) + LETTERS.index(letter)


class _NP:
    sin, cos, tan, pi = staticmethod(np.sin), staticmethod(np.cos), staticmethod(np.tan), np.pi


class _MP:
    sin, cos, tan = staticmethod(mpmath.sin), staticmethod(mpmath.cos), staticmethod(mpmath.tan)

    @property
    def pi(self):
        return mpmath.pi


def _kappa(a, b, kind, m):
    if kind == "S":
        return m.sin((a - b) / 2) / m.sin((a + b) / 2)
    return m.cos((a - b) / 2) / m.cos((a + b) / 2)


def constraints(x, kappa=("S", "S"), variant="reconstructed", linear_only=False, m=_NP):
    """The 11 (or, ``linear_only``, 9) residuals of Appendix B at the 16 angles
    ``x`` (order a1 b1 c1 d1 a2 ... d4, radians).  ``kappa = (kind2, kind4)``,
    'S' for the sine form, 'C' for the cosine form."""
    g = lambda L, i: x[_i(L, i)]                                   # noqa: E731
    out = [g("d", 1) + g("d", 2) + g("d", 3) + g("d", 4) - 2 * m.pi]
    out += [g(p, i) + g(q, j) - m.pi for p, i, q, j in LINEAR[variant]]
    if not linear_only:
        lam3 = (m.tan(g("d", 3)) + m.tan(g("a", 3))) / (m.tan(g("d", 3)) - m.tan(g("a", 3)))
        mu1 = (m.tan(g("d", 1)) + m.tan(g("c", 1))) / (m.tan(g("d", 1)) - m.tan(g("c", 1)))
        k2 = _kappa(g("a", 2), g("b", 2), kappa[0], m)
        k4 = _kappa(g("a", 4), g("b", 4), kappa[1], m)
        out += [k4 * (mu1 - 1) / m.cos(g("d", 1)) - k2 * (lam3 - 1) / m.cos(g("d", 3)), k4 ** 2 * mu1 - lam3]
    return out


def regularised_newton(fun, x0, tol=1e-14, maxit=60, precision=None):
    """Regularised Newton of 4.3.1: ``X <- X - pinv(dF/dX) F(X)`` (the minimum-norm
    solution of the linearised system).  Float64 (numpy pinv, central
    differences) or, with ``precision`` digits, mpmath (``J^T (J J^T)^-1``).
    Returns ``(x, iterations, residual_norm)``."""
    if precision is None:
        x = np.asarray(x0, dtype=float)
        for it in range(maxit):
            r = np.asarray(fun(x, _NP), dtype=float)
            if np.linalg.norm(r) < tol:
                return x, it, float(np.linalg.norm(r))
            h = 1e-7
            J = np.stack([(np.asarray(fun(x + h * e, _NP)) - np.asarray(fun(x - h * e, _NP))) / (2 * h)
                          for e in np.eye(len(x))], axis=1)
            x = x - np.linalg.pinv(J) @ r
        return x, maxit, float(np.linalg.norm(np.asarray(fun(x, _NP), dtype=float)))
    with mpmath.workdps(precision):
        m = _MP()
        x = mpmath.matrix([mpmath.mpf(float(v)) for v in x0])
        n = len(x0)
        for it in range(maxit):
            r = mpmath.matrix(fun(x, m))
            if mpmath.norm(r) < tol:
                return x, it, mpmath.norm(r)
            h = mpmath.mpf(10) ** (-(precision // 2))
            J = mpmath.matrix(len(r), n)
            for c in range(n):
                e = mpmath.matrix(n, 1)
                e[c] = h
                col = (mpmath.matrix(fun(x + e, m)) - mpmath.matrix(fun(x - e, m))) / (2 * h)
                for k in range(len(r)):
                    J[k, c] = col[k]
            x = x - J.T * mpmath.inverse(J * J.T) * r
        return x, maxit, mpmath.norm(mpmath.matrix(fun(x, m)))


def slot_tangents(values):
    """``t[k][m]`` for ``relations_from_sector_tangents`` from a mapping
    ``(letter, vertex) -> tan(angle/2)``."""
    return [[values[(L, k + 1)] for L in SLOTS[k]] for k in range(4)]


def _tan_half_dict(x, tan):
    return {(L, i): tan(x[_i(L, i)] / 2) for i in range(1, 5) for L in LETTERS}


# ----------------------------------------------------------------------------- exact instance
def _sc(t):
    d = 1 + t * t
    return (2 * t / d, (1 - t * t) / d)          # (sin, cos)


def _sin_pm(x, y, sign):
    return x[0] * y[1] + sign * x[1] * y[0]


def _square_root(q):
    if q <= 0:
        return None
    a, b = q.p.isqrt(), q.q.isqrt()
    return flint.fmpq(a, b) if a * a == q.p and b * b == q.q else None


def _squarefree_class(q):
    out = 1
    for n in (int(q.p), int(q.q)):
        for p, e in flint.fmpz(abs(n)).factor():
            if e % 2:
                out *= int(p)
    return (1 if q > 0 else -1, out)


def exact_instance(kappa_kind="S", max_height=8, min_angle_deg=8.0):
    """A rational solution (all 16 tan-halves rational) of the reconstructed
    constraints: d1, c1, d3, a3 are searched among small rational tan-halves so
    that kappa4^2 = lambda3/mu1 is a rational square; then b2 is chosen, b4 =
    d1 + d3 - b2, kappa4 -> a4, kappa2 = kappa4 A3/A1 -> a2 (A = sin(d - c)/(2 sin c))
    and the linear constraints give the rest.  Returns ``(values, kappas)``."""
    vals = sorted({flint.fmpq(p, q) for p in range(1, max_height + 1) for q in range(1, max_height + 1)})
    ratio = {}
    for td in vals:
        for ta in vals:
            d, a = _sc(td), _sc(ta)
            den = _sin_pm(d, a, -1)
            if den != 0 and _sin_pm(d, a, 1) != 0:
                ratio[(td, ta)] = _sin_pm(d, a, 1) / den          # sin(d + a)/sin(d - a)
    by_class = {}
    for k, r in ratio.items():
        by_class.setdefault(_squarefree_class(r), []).append(k)
    lo = math.radians(min_angle_deg)
    best = None
    for (td1, tc1), r1 in sorted(ratio.items()):
        for (td3, ta3) in by_class.get(_squarefree_class(1 / r1), []):
            k4 = _square_root(ratio[(td3, ta3)] / r1)                 # kappa4^2 = lambda3 / mu1
            if k4 is None:
                continue
            d1, c1, d3, a3 = _sc(td1), _sc(tc1), _sc(td3), _sc(ta3)
            A1 = _sin_pm(d1, c1, -1) / (2 * c1[0])
            A3 = _sin_pm(d3, a3, -1) / (2 * a3[0])
            if 1 - td1 * td3 == 0:
                continue
            tS = (td1 + td3) / (1 - td1 * td3)                       # tan((d1 + d3)/2)
            for tb2 in (flint.fmpq(1), flint.fmpq(1, 2), flint.fmpq(2), flint.fmpq(2, 3), flint.fmpq(3, 2)):
                if 1 + tS * tb2 == 0:
                    continue
                tb4 = (tS - tb2) / (1 + tS * tb2)                     # b4 = d1 + d3 - b2
                if tb4 <= 0:
                    continue
                ang = lambda t: 2 * math.atan(float(t))               # noqa: E731
                if abs(ang(td1) + ang(td3) - ang(tb2) - ang(tb4)) > 1e-9:
                    continue
                for s in (1, -1):
                    K4 = s * k4
                    K2 = K4 * A3 / A1
                    if kappa_kind == "S":
                        if K4 == 1 or K2 == 1:
                            continue
                        ta4, ta2 = tb4 * (1 + K4) / (1 - K4), tb2 * (1 + K2) / (1 - K2)
                    else:
                        if K4 == -1 or K2 == -1:
                            continue
                        ta4, ta2 = (K4 - 1) / (tb4 * (K4 + 1)), (K2 - 1) / (tb2 * (K2 + 1))
                    if ta4 <= 0 or ta2 <= 0:
                        continue
                    v = {("a", 1): 1 / td1, ("b", 1): 1 / tc1, ("c", 1): tc1, ("d", 1): td1,
                         ("a", 2): ta2, ("b", 2): tb2, ("c", 2): 1 / ta2, ("d", 2): 1 / tb2,
                         ("a", 3): ta3, ("b", 3): 1 / ta3, ("c", 3): 1 / td3, ("d", 3): td3,
                         ("a", 4): ta4, ("b", 4): tb4, ("c", 4): 1 / ta4, ("d", 4): 1 / tb4}
                    angles = [ang(t) for t in v.values()]
                    if min(angles) < lo or max(angles) > math.pi - lo:
                        continue
                    height = max(max(abs(int(t.p)), int(t.q)) for t in v.values())
                    if best is None or height < best[0]:
                        best = (height, v, (K2, K4))
    if best is None:
        raise RuntimeError("no rational instance in the search range")  # pragma: no cover
    return best[1], best[2]


def _exact_constraint_check(v, kappas, kind):
    """The reconstructed constraints, exactly, from rational tan-halves."""
    t = lambda L, i: v[(L, i)]                                        # noqa: E731
    lin = all(t(p, i) * t(q, j) == 1 for p, i, q, j in LINEAR["reconstructed"])   # x + y = pi
    # d-sum: tan of half the sum is 0 and the float sum is 2 pi
    a, b, c, d = (t("d", i) for i in range(1, 5))
    e1 = a + b + c + d - a * b * c - a * b * d - a * c * d - b * c * d
    dsum = e1 == 0 and abs(sum(2 * math.atan(float(t("d", i))) for i in range(1, 5)) - 2 * math.pi) < 1e-9
    tanf = lambda q: 2 * q / (1 - q * q)                               # noqa: E731
    cosf = lambda q: (1 - q * q) / (1 + q * q)                         # noqa: E731
    lam3 = (tanf(t("d", 3)) + tanf(t("a", 3))) / (tanf(t("d", 3)) - tanf(t("a", 3)))
    mu1 = (tanf(t("d", 1)) + tanf(t("c", 1))) / (tanf(t("d", 1)) - tanf(t("c", 1)))
    if kind == "S":
        k = lambda i: (t("a", i) - t("b", i)) / (t("a", i) + t("b", i))   # noqa: E731
    else:
        k = lambda i: (1 + t("a", i) * t("b", i)) / (1 - t("a", i) * t("b", i))   # noqa: E731
    k2, k4 = k(2), k(4)
    n1 = k4 * (mu1 - 1) / cosf(t("d", 1)) - k2 * (lam3 - 1) / cosf(t("d", 3))
    n2 = k4 ** 2 * mu1 - lam3
    return lin, dsum, n1 == 0 and n2 == 0 and (k2, k4) == kappas


def _sector_cs_float(v):
    out = []
    for k in range(4):
        row = []
        for L in SLOTS[k]:
            t = float(v[(L, k + 1)])
            row.append(((1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)))
        out.append(row)
    return out


def _face_distances(P):
    """The six vertex-pair distances of each of the nine faces of a 3x3 submesh (flattened)."""
    faces = np.array(list(LOCAL_FACES.values()))
    return face_pair_lengths(np.asarray(P, float)[None], faces)[0].ravel()


def _H_size(T, dom=None):
    H = resultants_FGH(T, dom).H
    return H


def prove(reduced: bool = False) -> ProofRecord:
    tmr = StepTimer()
    rng = np.random.default_rng(2024)
    ev1, facts1, ok1 = _newton_solutions(rng, reduced, tmr)
    ev2, facts2, ok2 = _controls(rng, tmr)
    ev3, facts3, ok3 = _exact_instance_flex(tmr)
    ok = ok1 & ok2 & ok3
    return ProofRecord(KEY, "Appendix B: linear conjugate, anti-deltoid type is flexible", STATEMENT,
                       "Appendix B; 4.3.1", "See the module docstring (labelling, slots, delta_i = d_i).", COMPUTED,
                       ERRATUM if ok else REFUTED, tuple(ev1 + ev2 + ev3), ERRATA, tuple(facts1 + facts2 + facts3),
                       tmr.steps, tmr.total)


def _newton_solutions(rng, reduced, tmr):
    """Step 1: regularised Newton (float64, as in 4.3.1) from random starts, H at the solutions, and a
    60-digit polish with H in arb: ``(evidence, facts, ok)``."""
    ev, facts, ok = [], [], True
    with tmr.step("regularised Newton (float64, pinv) from random starts"):
        newton_runs = []
        for kappa in (("S", "S"), ("S", "C"), ("C", "S"), ("C", "C")):
            for trial in range(40):
                x0 = rng.uniform(0.3, 2.8, 16)
                x, it, res = regularised_newton(lambda y, m: constraints(y, kappa, m=m), x0)
                if res < 1e-12 and np.all((x > 0.05) & (x < np.pi - 0.05)):
                    newton_runs.append((kappa, x0, x, it, res))
                    break
            if reduced:
                break
    with tmr.step("H at the float solutions (arb, 256 bits, from the rounded angles)"):
        sizes = []
        d256 = arb_domain(256)
        for kappa, x0, x, it, res in newton_runs:
            with d256.context():
                t = slot_tangents({k: flint.arb(float(val)) for k, val in _tan_half_dict(x, np.tan).items()})
                H = _H_size(relations_from_sector_tangents(d256, t).T, d256)
                sizes.append((kappa, it, res, max(abs(float(h.mid())) + float(h.rad()) for h in H)))
    with tmr.step("60-digit polish (same Newton step) and H in arb (300 bits)"):
        kappa, x0, x, it, res = newton_runs[0]
        xm, itm, resm = regularised_newton(lambda y, m: constraints(y, kappa, m=m), x, tol=mpmath.mpf(10) ** -55,
                                           precision=60)
        dom = arb_domain(300)
        with dom.context():
            with mpmath.workdps(60):
                tv = {k: flint.arb(mpmath.nstr(val, 70)) for k, val in _tan_half_dict(xm, mpmath.tan).items()}
            Hp = _H_size(relations_from_sector_tangents(dom, slot_tangents(tv)).T, dom)
            Hp_max = max(abs(float(h.mid())) + float(h.rad()) for h in Hp)
    for (kappa, it, res, hmax) in sizes:
        ev.append(f"regularised Newton, kappa2/kappa4 = {kappa[0]}/{kappa[1]} form: {it} iterations, constraint "
                  f"residual {res:.1e}; max |H_k| at the rounded angles = {hmax:.1e}.")
    ev.append(f"60-digit polish: {itm} iterations, residual {mpmath.nstr(resm, 3)}; max |H_k| (arb, 300 bits) "
              f"<= {Hp_max:.1e}: H vanishes as the constraint residual does.")
    facts += [("newton_converged", len(newton_runs)), ("newton_residuals", tuple(s[2] for s in sizes)),
              ("newton_H_max", tuple(s[3] for s in sizes)), ("polished_H_max", Hp_max)]
    ok &= all(s[2] < 1e-12 for s in sizes) and all(s[3] < 1e-9 for s in sizes) and Hp_max < 1e-40
    return ev, facts, ok


def _controls(rng, tmr):
    """Step 2: controls (a random point, linear constraints only, the printed constraints, the vertex types
    as the sentence names them): H is certainly nonzero for each: ``(evidence, facts, ok)``."""
    ev, facts, ok = [], [], True
    dom = arb_domain(300)
    with tmr.step("controls (random point, linear only, printed, sentence)"):
        xr = rng.uniform(0.3, 2.8, 16)
        tr = slot_tangents({k: flint.fmpq(*float(val).as_integer_ratio()) for k, val in _tan_half_dict(xr, np.tan).items()})
        H_rand = _H_size(relations_from_sector_tangents(QQ, tr).T)
        rand_nonzero = any(h != 0 for h in H_rand)
        ctrl = {}
        for name, kw in (("linear constraints only", dict(linear_only=True)), ("printed constraints", dict(variant="printed")),
                         ("vertex types as the sentence names them", dict(variant="sentence"))):
            for trial in range(40):
                x0 = rng.uniform(0.3, 2.8, 16)
                x, it, res = regularised_newton(lambda y, m: constraints(y, ("S", "S"), m=m, **kw), x0)
                if res < 1e-12 and np.all((x > 0.05) & (x < np.pi - 0.05)):
                    break
            xm2, _, res2 = regularised_newton(lambda y, m: constraints(y, ("S", "S"), m=m, **kw), x,
                                              tol=mpmath.mpf(10) ** -50, precision=60, maxit=25)
            with dom.context():
                with mpmath.workdps(60):
                    tv = {k: flint.arb(mpmath.nstr(val, 70)) for k, val in _tan_half_dict(xm2, mpmath.tan).items()}
                Hc = _H_size(relations_from_sector_tangents(dom, slot_tangents(tv)).T, dom)
                hc = max(abs(float(h.mid())) for h in Hc)
                certain = any(dom.nonzero(h) is True for h in Hc)
            ctrl[name] = (float(res), float(mpmath.nstr(res2, 5)), hc, certain)
    ev.append(f"control, a random point of the angle space: H != 0 exactly: {rand_nonzero}.")
    for name, (r1, r2, hc, certain) in ctrl.items():
        ev.append(f"control, {name}: Newton residual {r1:.1e} (polished {r2:.1e}), max |H_k| = {hc:.2e}, "
                  f"a coefficient certainly nonzero (arb): {certain} -> not flexible.")
    facts += [("random_H_nonzero", rand_nonzero)] + [(f"control_{n.split()[0]}_H_nonzero", c[3]) for n, c in ctrl.items()]
    ok &= rand_nonzero and all(c[3] for c in ctrl.values())
    return ev, facts, ok


def _exact_instance_flex(tmr):
    """Step 3: the exact rational instance: constraints exact, H == 0 over QQ, exact flex points and their 3D
    coordinates: ``(evidence, facts, ok)``."""
    ev, facts, ok = [], [], True
    with tmr.step("exact rational instance: constraints, H == 0 over QQ"):
        vals, kappas = exact_instance("S")
        lin, dsum, nonlin = _exact_constraint_check(vals, kappas, "S")
        Tq = relations_from_sector_tangents(QQ, slot_tangents(vals)).T
        resq = resultants_FGH(Tq)
        H_exact_zero = all(h == 0 for h in resq.H)
        F_zero = all(c == 0 for row in resq.F for c in row)
        G_zero = all(c == 0 for row in resq.G for c in row)
        C4_nonzero = any(c != 0 for c in resq.C4)
        D4_nonzero = any(c != 0 for c in resq.D4)
    with tmr.step("exact flex points and 3D coordinates"):
        ws = [flint.fmpq(k, 4) for k in (1, 2, 3, 5, 7, 9, 11)]
        branch = flex_points(Tq, ws)
        v_values = sorted({s[2] for s in branch})
        sec = _sector_cs_float(vals)
        dists, ft_err, T_err = [], 0.0, 0.0
        for s in branch:
            X = [float(c) for c in s]
            P = planar_3x3(sec, X)
            Q = [tuple(p) for p in P]
            ft = submesh_fold_tangents(FLOAT, Q)
            ft_err = max(ft_err, max(abs(float(a) - b) for a, b in zip(ft, X)))
            S = submesh_relations(FLOAT, Q)
            T_err = max(T_err, max(abs(float(S.T[k][i][j]) - float(Tq[k][i][j]))
                                   for k in range(4) for i in range(3) for j in range(3)))
            dists.append(_face_distances(P))
        iso = max(float(np.max(np.abs(d - dists[0]) / dists[0])) for d in dists) if dists else float("inf")
    ev.append(f"exact instance (rational tan-halves {', '.join(f'{L}{i}={vals[(L, i)]}' for i in range(1, 5) for L in LETTERS)}; "
              f"kappa2 = {kappas[0]}, kappa4 = {kappas[1]}): linear constraints exact: {lin}, d-sum exact: {dsum}, "
              f"nonlinear constraints exact: {nonlin}; H == 0 exactly over QQ: {H_exact_zero}; F == 0: {F_zero}, "
              f"G == 0: {G_zero}; C4 != 0: {C4_nonzero}, D4 != 0: {D4_nonzero} (the vanishing of H is not a "
              f"formal-degree artefact).")
    ev.append(f"exact flex: rational configurations with T1..T4 == 0 and z, v, u != 0 at {len(branch)} values of w, "
              f"with {len(v_values)} distinct values of v (v moves): "
              + "; ".join(f"(w, z, v, u) = ({', '.join(str(c) for c in s)})" for s in branch[:3]) + " ...")
    ev.append(f"3D coordinates built for each of these positions (proofs.meshbuild): fold tangents measured by "
              f"algebra.submesh_fold_tangents differ from the configuration by <= {ft_err:.1e}; the relations "
              f"from coordinates (algebra.submesh_relations) differ from the angle-based ones by <= {T_err:.1e}; "
              f"all positions are isometric (face vertex distances, max relative deviation {iso:.1e}).")
    facts += [("exact_H_zero", H_exact_zero), ("exact_constraints", lin and dsum and nonlin), ("exact_F_zero", F_zero),
              ("exact_C4_nonzero", C4_nonzero), ("exact_flex_positions", len(branch)), ("exact_flex_v_values", len(v_values)),
              ("coords_fold_err", ft_err), ("coords_relation_err", T_err), ("coords_isometry", iso)]
    ok &= H_exact_zero and lin and dsum and nonlin and not F_zero and C4_nonzero and D4_nonzero
    ok &= len(v_values) >= 5 and ft_err < 1e-9 and T_err < 1e-9 and iso < 1e-9
    return ev, facts, ok


ERRATA = (
    Erratum("Appendix B, linear constraints, vertex 2", "a_2 + c_2 = b_2 + c_2 = pi", "a_2 + c_2 = b_2 + d_2 = pi",
            "anti-isogram at vertex 2 (opposite angles supplementary); with the printed version Newton "
            "solutions give H certainly != 0 (control 'printed constraints'), with the corrected one H == 0 "
            "(exactly on a rational instance)."),
    Erratum("Appendix B, linear constraints, vertex 4", "a_4 + c_4 = b_4 + c_4 = pi", "a_4 + c_4 = b_4 + d_4 = pi",
            "as for vertex 2 (11 equations in 16 unknowns, as 4.3.1 states)."),
    Erratum("Appendix B, last sentence", "opposite vertices No. 2 and 4 are of the anti-deltoid type and vertices "
            "No. 1 and 3 are of the anti-isogram type",
            "vertices No. 1 and 3 are of the anti-deltoid type (a1 + d1 = b1 + c1 = pi, a3 + b3 = c3 + d3 = pi: "
            "adjacent angles supplementary) and vertices No. 2 and 4 of the anti-isogram type",
            "kappa_i (the (anti)isogram factor) is used at 2 and 4, lambda_3, mu_1 ((anti)deltoid factors) at 3 "
            "and 1; the loop closure in algebra's vertex relations reproduces the two nonlinear constraints "
            "exactly with this assignment; with the types as the sentence names them Newton solutions are "
            "rigid (control 'vertex types as the sentence names them')."),
    Erratum("Appendix B, labels a_i, b_i, c_i, d_i 'according to Fig. 15' (figure not in the text)",
            "letters attached by position in Fig. 15",
            "d_i central-face angle (delta_i = d_i), b_i corner face, a_i the side face shared by vertices 1-2 "
            "(resp. 3-4), c_i the other side face; in algebra.bricard's slots (a1, a2, a3, a4): vertices 1, 3 = "
            "(d, c, b, a), vertices 2, 4 = (d, a, b, c)",
            "with this labelling every Newton solution (all four kappa choices) and the exact rational instance "
            "give H == 0."),
)

COMPUTED = (
    ("constraints (reconstructed)", r"d_1+d_2+d_3+d_4=2\pi;\ a_1+d_1=b_1+c_1=a_3+b_3=c_3+d_3=a_2+c_2=b_2+d_2="
                                    r"a_4+c_4=b_4+d_4=\pi;\ \kappa_4\frac{\mu_1-1}{\cos d_1}=\kappa_2\frac{\lambda_3-1}"
                                    r"{\cos d_3},\ \kappa_4^2\mu_1=\lambda_3"),
    ("anti-deltoid vertex (a1 + a4 = pi)", r"1/x = -\frac{\sin(d-c)}{2\sin c}\,(y + \mu/y),\quad "
                                           r"\frac{\mu-1}{\cos d} = \frac{2\sin c}{\sin(d-c)}"),
    ("anti-isogram vertex", r"y/x = \kappa"),
    ("Newton step (4.3.1)", r"X \leftarrow X - (\partial F/\partial X)^{+} F(X)"),
)
