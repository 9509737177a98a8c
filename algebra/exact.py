"""Exact certification: input format, exact T1-T4, H, and the lifting step.

Input (JSON, see ``examples/*.json`` and :func:`read_exact`)
----------------------------------------------------------
``{"format": "qmm-exact", "kind": "coordinates", "vertices": [[x, y, z], ...],
"faces": [[a, b, c, d], ...], "grid_shape": [rows, cols]}`` with rationals as
integers or strings ``"p/q"``; needed cosines and sines must be rational
(Pythagorean data: edge lengths, corner cross products and the tetrahedra's
twists), else :class:`AlgebraInputError` says which square root is irrational.

``{"format": "qmm-exact", "kind": "sector_angles", "grid_shape": [rows, cols],
"corner_tan_half": [[t0, t1, t2, t3], ...]}``: a planar-faced grid mesh given
by the angles of its faces' corners (face ``f`` of ``numeric``'s grid order,
corner ``k`` at its ``k``-th vertex) as rational ``tan(angle/2)``; ``null`` for
corners at boundary vertices.  For planar faces flexibility depends only on
these angles (section 4.3.2).  A face with all four corners given must close:
its half angles must sum to pi modulo pi (checked exactly).

Verdicts (DESIGN.md 5.5)
------------------------
- ``flexible`` / ``exact``: H == 0 exactly for every 3x3 submesh and a real
  one-parameter branch of solutions of T1..T4 is certified for each: a real
  simple root ``w*`` of ``K(., v*) = gcd(F, G)(., v*)`` at a real ``v*``
  (the given configuration's ``v`` for coordinate input, which must then lie
  on the branch; rational sample values for angle input), with ``z*`` and
  ``u*`` the unique shared roots of ``T1(., w*), T2(v*, .)`` and
  ``T3(., v*), T4(w*, .)`` (Prop. A.3's lifting step, with the discriminant
  argument replaced by the simple-root conditions, checked in arb).  The
  genericity conditions (29), (32) are reported; when they fail the verdict
  rests on the certified branch, not on Prop. A.3.
- ``rigid`` / ``exact``: H != 0 for some submesh and no relation degenerates
  (``T2(v0, .) == 0``, ``T3(., v0) == 0``, ``T4(., u0) == 0`` for no real
  value): a flexion with ``v`` moving would make H vanish on an interval, and
  one with ``v`` fixed fixes every fold angle.
- ``inconclusive`` otherwise (e.g. Miura-ori: F and G vanish identically, so
  H == 0 proves nothing), with the reason.
"""
from __future__ import annotations

import json
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from .bricard import (CENTRAL, CORNER, LOCAL_FACES, SIDE, relations_from_sector_tangents,
                      submesh_fold_tangents, submesh_relations)
from .creases import exact_straight_lines
from .domains import QQ, arb_domain
from .errors import AlgebraInputError
from .genericity import mesh_conditions, tri_name
from .records import Certificate, SubmeshCertificate
from .resultants import resultants_FGH
from .submeshes import check_faces, find_submeshes

__all__ = ["ExactMesh", "read_exact", "parse_exact", "certify_exact", "exact_submesh_system"]


class ExactMesh:
    """Parsed exact input: ``kind`` ('coordinates' | 'sector_angles'),
    ``faces`` (nF, 4), ``grid_shape``, ``vertices`` (list of fmpq triples) or
    ``corners`` (nF x 4 of fmpq or None)."""

    def __init__(self, kind, faces, grid_shape, vertices=None, corners=None, source=""):
        self.kind, self.faces, self.grid_shape = kind, faces, grid_shape
        self.vertices, self.corners, self.source = vertices, corners, source


def _short(text, n=60):
    """``text`` cut to ``n`` characters (error messages stay one short line)."""
    return text if len(text) <= n else text[:n - 3] + "..."


def _q(x, where):
    if x is None:
        return None
    if isinstance(x, bool):
        raise AlgebraInputError(f"{where}: expected a rational number, got {_short(repr(x))}")
    if isinstance(x, int):
        return QQ(x)
    if isinstance(x, float):
        raise AlgebraInputError(f"{where}: floats are not exact input; write the rational as a string, e.g. \"3/5\"")
    if isinstance(x, str):
        try:
            return QQ(Fraction(x.strip()))
        except (ValueError, ZeroDivisionError):
            raise AlgebraInputError(f"{where}: not a rational number (or too many digits): "
                                    f"{_short(repr(x))}") from None
    raise AlgebraInputError(f"{where}: expected a rational number, got {type(x).__name__}")


def parse_exact(data: dict, source: str = "input") -> ExactMesh:
    """Validate and parse the exact JSON format (see the module docstring)."""
    if not isinstance(data, dict) or data.get("format") != "qmm-exact":
        raise AlgebraInputError(f"{source}: not qmm exact input (needs \"format\": \"qmm-exact\")")
    kind = data.get("kind")
    gs = data.get("grid_shape")
    if gs is not None:
        if not (isinstance(gs, list) and len(gs) == 2 and all(isinstance(x, int) and x >= 2 for x in gs)):
            raise AlgebraInputError(f"{source}: grid_shape must be [rows, cols] of integers >= 2")
        gs = (gs[0], gs[1])
    if kind == "coordinates":
        verts = data.get("vertices")
        if not isinstance(verts, list) or not verts:
            raise AlgebraInputError(f"{source}: 'vertices' must be a non-empty list of [x, y, z]")
        V = []
        for i, v in enumerate(verts):
            if not isinstance(v, list) or len(v) != 3:
                raise AlgebraInputError(f"{source}: vertex {i} must be [x, y, z]")
            V.append(tuple(_q(c, f"{source}: vertex {i}") for c in v))
        faces = data.get("faces")
        if faces is None and gs is not None:
            faces = _grid_faces(*gs).tolist()
        if not isinstance(faces, list):
            raise AlgebraInputError(f"{source}: 'faces' must be a list of quads")
        if any(not isinstance(f, list) or any(not isinstance(i, int) for i in f) for f in faces):
            raise AlgebraInputError(f"{source}: faces must be lists of integer vertex indices")
        F = check_faces(np.array(faces, dtype=object) if any(len(f) != 4 for f in faces) else np.array(faces), len(V))
        return ExactMesh("coordinates", F, gs, vertices=V, source=source)
    if kind == "sector_angles":
        if gs is None:
            raise AlgebraInputError(f"{source}: sector_angles input needs grid_shape")
        F = _grid_faces(*gs)
        C = data.get("corner_tan_half")
        if not isinstance(C, list) or len(C) != F.shape[0]:
            raise AlgebraInputError(f"{source}: corner_tan_half must list {F.shape[0]} faces of 4 corners")
        corners = []
        for f, row in enumerate(C):
            if not isinstance(row, list) or len(row) != 4:
                raise AlgebraInputError(f"{source}: face {f}: corner_tan_half needs 4 entries (null for unused)")
            corners.append([_q(t, f"{source}: face {f} corner {k}") for k, t in enumerate(row)])
        for f, row in enumerate(corners):
            if all(t is not None for t in row):
                _check_closes(row, f, source)
            for k, t in enumerate(row):
                if t is not None and t == 0:
                    raise AlgebraInputError(f"{source}: face {f} corner {k}: angle 0 (tan-half 0) is degenerate")
        return ExactMesh("sector_angles", F, gs, corners=corners, source=source)
    raise AlgebraInputError(f"{source}: 'kind' must be \"coordinates\" or \"sector_angles\", got {_short(repr(kind))}")


def _check_closes(ts, f, source):
    # prod (1 + i t_k) is real  <=>  sum of half angles = 0 mod pi  (a planar quad: sum = pi)
    re, im = QQ(1), QQ(0)
    for t in ts:
        re, im = re - im * t, im + re * t
    if im != 0:
        raise AlgebraInputError(f"{source}: face {f}: its four corner angles do not sum to 2 pi (not a planar quad)")


def _grid_faces(rows, cols):
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(cols - 1), indexing="ij")
    v = (i * cols + j).ravel()
    return np.stack([v, v + 1, v + cols + 1, v + cols], 1).astype(np.int64)


def read_exact(path) -> ExactMesh:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise AlgebraInputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AlgebraInputError(f"{path}: not valid JSON ({exc})") from None
    except RecursionError:
        raise AlgebraInputError(f"{path}: not qmm exact input (JSON nested too deeply)") from None
    except ValueError as exc:       # e.g. an integer literal beyond Python's digit limit
        raise AlgebraInputError(f"{path}: not usable JSON ({_short(str(exc), 120)})") from None
    return parse_exact(data, str(path))


# ------------------------------------------------------------------ systems
def exact_submesh_system(mesh: ExactMesh, sub, b, dom=QQ):
    """T1..T4 (over ``dom``) of submesh ``b`` of ``sub`` (``algebra.submeshes``)."""
    idx = sub.index[b]
    if mesh.kind == "coordinates":
        Q = [tuple(dom(c) for c in mesh.vertices[idx[q]]) for q in range(16)]
        try:
            return submesh_relations(dom, Q)
        except AlgebraInputError as exc:
            raise AlgebraInputError(f"{mesh.source}: 3x3 submesh with central face {int(sub.central_face[b])} "
                                    f"(vertices {int(idx[5])}, {int(idx[6])}, {int(idx[10])}, {int(idx[9])}): {exc}") from None
    # sector angles: find each local face's global face and the corner at c_k
    F = mesh.faces
    key = {tuple(sorted(f)): n for n, f in enumerate(F.tolist())}
    t = []
    for k in range(4):
        ck = idx[CENTRAL[k]]
        row = []
        for lf in (LOCAL_FACES[(1, 1)], LOCAL_FACES[SIDE[(k - 1) % 4]], LOCAL_FACES[CORNER[k]], LOCAL_FACES[SIDE[k]]):
            gface = key[tuple(sorted(int(idx[q]) for q in lf))]
            corner = F[gface].tolist().index(int(ck))
            val = mesh.corners[gface][corner]
            if val is None:
                raise AlgebraInputError(f"face {gface}: corner at vertex {ck} is null but a 3x3 submesh needs it")
            row.append(val)
        t.append(row)
    return relations_from_sector_tangents(dom, t)


def _as_mpoly(P, ctx):
    """Bivariate nested list ``P[i][j]`` (w^i v^j) to an fmpq_mpoly."""
    terms = {(i, j): c for i, row in enumerate(P) for j, c in enumerate(row) if c != 0}
    return ctx.from_dict(terms) if terms else ctx.from_dict({})


def _nondegenerate(T):
    """True if none of T2(v0, .), T3(., v0), T4(., u0) vanishes identically for
    a real v0 / u0 (exact gcd of the coefficient polynomials has no real root)."""
    import flint
    T1, T2, T3, T4 = T
    checks = [
        [[T2[i][j] for i in range(3)] for j in range(3)],   # T2(v, z): coeff of z^j as poly in v
        [[T3[i][j] for j in range(3)] for i in range(3)],   # T3(u, v): coeff of u^i as poly in v
        [[T4[i][j] for j in range(3)] for i in range(3)],   # T4(w, u): coeff of w^i as poly in u
    ]
    for polys in checks:
        g = None
        for c in polys:
            p = flint.fmpq_poly([c[0], c[1], c[2]])
            g = p if g is None else g.gcd(p)
        if g == 0:
            return False
        if g.degree() >= 1:
            if any(r.imag == 0 for r, _ in g.complex_roots()):
                return False
    return True


def _lift(T, F, G, v_candidates, config=None, prec=256):
    """Certify a real one-parameter branch of solutions of T1..T4.

    ``K`` is the squarefree part of ``gcd(F, G)`` (factors involving ``w``).
    At a real ``v*`` (rational samples, or the configuration's ``v`` for
    coordinate input, then ``config`` = (w, z, v, u) arb balls) look for a real
    simple root ``w*`` of ``K(., v*)``: by the implicit function theorem it
    continues to a real branch ``w(v)`` with ``F = G = 0``.  The shared root
    ``z`` of ``T1(., w)`` and ``T2(v, .)`` is unique and continuous where
    ``E1 = a e - b d != 0`` (``z = -E0 / E1``, ``E0 = a f - c d``); where the
    two quadratics are proportional all along ``K = 0`` (``E1 = E0 = 0`` mod
    ``K``), it is either simple real root of ``T1``.  Likewise ``u`` with T3,
    T4.  Returns ``(True | None, message)``."""
    import flint
    from flint import arb, fmpq_mpoly_ctx
    ctx = fmpq_mpoly_ctx.get(("w", "v"), "lex")
    Fm = _as_mpoly(F, ctx)
    Gm = _as_mpoly(G, ctx)
    if Fm == 0 and Gm == 0:
        return None, "F and G vanish identically (degenerate vertices): no curve to lift along"
    K = _common_curve(Fm, Gm)
    if K is None:
        return None, "gcd(F, G) does not involve w: no common curve"
    Kd = K.to_dict()
    dw = max(i for i, _ in Kd)
    zdata, udata = _shared_roots(T, K, ctx)
    F1 = _cofactor(Fm, K)
    G1 = _cofactor(Gm, K)
    with flint.ctx.workprec(prec):
        for vq in v_candidates:
            v = vq if isinstance(vq, arb) else arb(vq)
            kc = [sum((arb(c) * v ** j for (ii, j), c in Kd.items() if ii == i), arb(0)) for i in range(dw + 1)]
            if config is not None:
                w0 = config[0]
                # F(w0, v0) = G(w0, v0) = 0 exactly (a realisation); K(w0, v0) = 0 if a cofactor is nonzero there
                if not ((F1 is not None and 0 not in _evalm(F1, w0, v)) or
                        (G1 is not None and 0 not in _evalm(G1, w0, v))):
                    return None, "cannot show that the configuration lies on the common curve gcd(F, G) = 0"
                cand = [w0]
            else:
                kp = flint.fmpq_poly([sum((c * vq ** j for (ii, j), c in Kd.items() if ii == i), QQ(0))
                                      for i in range(dw + 1)])
                cand = [r.real for r, m in kp.complex_roots() if r.imag == 0 and m == 1] if kp.degree() > 0 else []
            for w in cand:
                dK = sum((kc[i] * i * w ** (i - 1) for i in range(1, dw + 1)), arb(0))
                if 0 in dK:
                    continue
                zs = _roots_of(zdata, w, v)
                us = _roots_of(udata, w, v)
                if config is not None:
                    zs = [z for z in zs if z.overlaps(config[1])]
                    us = [u for u in us if u.overlaps(config[3])]
                if zs and us:
                    return True, _branch_message(w, zs[0], v, us[0], zdata, udata)
    return None, "no real regular point of gcd(F, G) = 0 found at the sampled v"


def _common_curve(Fm, Gm):
    """Squarefree part of ``gcd(F, G)`` from its factors involving ``w`` (None if none does)."""
    _, facs = Fm.gcd(Gm).factor_squarefree()
    K = None
    for fac, _e in facs:
        if fac.degrees()[0] >= 1:
            K = fac if K is None else K * fac
    return K


def _cofactor(P, K):
    """``P`` with every power of ``K`` divided out (None for ``P == 0``)."""
    if P == 0:
        return None
    while True:
        q, r = divmod(P, K)
        if r != 0:
            return P
        P = q


def _evalm(Pm, w, v):
    """An fmpq_mpoly in (w, v) at arb balls."""
    from flint import arb
    return sum((arb(c) * w ** i * v ** j for (i, j), c in Pm.to_dict().items()), arb(0))


def _shared_roots(T, K, ctx):
    """For ``z`` (T1, T2) and ``u`` (T3, T4): the coefficients of the
    relation solved for the shared variable, ``E1``, ``E0`` (the shared root
    is ``-E0 / E1``) and whether the two quadratics are proportional on ``K = 0``."""
    W, Vv = ctx.gens()
    T1, T2, T3, T4 = T

    def wpoly(cs):
        return cs[0] + cs[1] * W + cs[2] * W * W

    def vpoly(cs):
        return cs[0] + cs[1] * Vv + cs[2] * Vv * Vv

    def pair(pcoef, qcoef):
        (c, b_, a), (f, e, d) = pcoef, qcoef
        E1 = a * e - b_ * d
        E0 = a * f - c * d
        prop = divmod(E1, K)[1] == 0 and divmod(E0, K)[1] == 0
        return pcoef, E1, E0, prop

    zdata = pair([wpoly(T1[i]) for i in range(3)], [vpoly([T2[0][j], T2[1][j], T2[2][j]]) for j in range(3)])
    udata = pair([vpoly(T3[i]) for i in range(3)], [wpoly([T4[0][j], T4[1][j], T4[2][j]]) for j in range(3)])
    return zdata, udata


def _roots_of(data, w, v):
    """Candidates (arb) for the shared variable at ``(w, v)`` (see :func:`_shared_roots`)."""
    pcoef, E1, E0, prop = data
    if not prop:
        e1 = _evalm(E1, w, v)
        return [] if 0 in e1 else [-_evalm(E0, w, v) / e1]
    a, b_, c = (_evalm(pcoef[2], w, v), _evalm(pcoef[1], w, v), _evalm(pcoef[0], w, v))
    if 0 in a:
        return []
    disc = b_ * b_ - 4 * a * c
    if not disc > 0:
        return []
    r = disc.sqrt()
    return [(-b_ - r) / (2 * a), (-b_ + r) / (2 * a)]


def _branch_message(w, z, v, u, zdata, udata):
    how = ["z: " + ("a simple root of T1 (T1, T2 proportional on the branch)" if zdata[3]
                    else "the unique shared root of T1, T2"),
           "u: " + ("a simple root of T3 (T3, T4 proportional on the branch)" if udata[3]
                    else "the unique shared root of T3, T4")]
    return (f"real branch through (w, z, v, u) = ({float(w.mid()):.6g}, {float(z.mid()):.6g}, "
            f"{float(v.mid()):.6g}, {float(u.mid()):.6g}): w a simple root of gcd(F, G)(., v); " + "; ".join(how))


V_SAMPLES = ["1/3", "1/2", "1/5", "2/3", "1", "3/2", "-1/3", "-1/2", "1/7", "3"]


def _angle_straight_lines(mesh):
    """Grid rows / columns of an angle-given mesh along which, at every interior
    vertex, the two sector angles on each side add up to pi (tan-halves with
    product 1): some realisation has that line straight and folds about it."""
    rows, cols = mesh.grid_shape
    C = mesh.corners
    fidx = lambda i, j: i * (cols - 1) + j

    def pi_pair(a, b):
        return a is not None and b is not None and a * b == 1
    found = []
    for i in range(1, rows - 1):           # row lines through (i, 1 .. cols-2)
        if all(pi_pair(C[fidx(i - 1, j - 1)][2], C[fidx(i - 1, j)][3]) and pi_pair(C[fidx(i, j - 1)][1], C[fidx(i, j)][0])
               for j in range(1, cols - 1)):
            found.append(("row", i))
    for j in range(1, cols - 1):
        if all(pi_pair(C[fidx(i - 1, j - 1)][2], C[fidx(i, j - 1)][1]) and pi_pair(C[fidx(i - 1, j)][3], C[fidx(i, j)][0])
               for i in range(1, rows - 1)):
            found.append(("column", j))
    return found


def certify_exact(mesh: ExactMesh, progress=None):
    """Certify exact input (see the module docstring); returns a
    :class:`algebra.records.Certificate` with ``mode = 'exact'``."""
    t_start = time.perf_counter()
    nV = len(mesh.vertices) if mesh.kind == "coordinates" else mesh.grid_shape[0] * mesh.grid_shape[1]
    sub = find_submeshes(mesh.faces, nV, mesh.grid_shape)
    if len(sub) == 0:
        raise AlgebraInputError("exact input has no 3x3 submesh (exact certification needs one)")
    faces_kind = "planar"
    if mesh.kind == "coordinates":
        faces_kind = _exact_face_kind(mesh)
    subs = []
    flags = []
    for b in range(len(sub)):
        if progress:
            progress(b, len(sub), "exact submesh")
        record, status = _exact_submesh(mesh, sub, b)
        subs.append(record)
        flags.append(status)
    verdict, proof, reasons = _exact_verdict(mesh, sub, subs, flags)
    timings = {"total": round(time.perf_counter() - t_start, 6)}
    theorem = {"N_required": None, "N_required_generic": None, "N_given": None, "N_good_min": None,
               "order": None, "bound": "not used: exact H", "property_A": "not applicable",
               "genericity": {k: ("certified" if all(s.genericity.get(k) == "certified" for s in subs) else "not certified")
                              for k in subs[0].genericity}, "premises_hold": verdict == "flexible", "reasons": []}
    return Certificate(
        verdict=verdict, proof=proof, reasons=tuple(reasons), mode="exact", faces=faces_kind, planarity=0.0,
        n_positions=1 if mesh.kind == "coordinates" else 0, n_vertices=nV, n_faces=int(mesh.faces.shape[0]),
        grid_shape=tuple(mesh.grid_shape) if mesh.grid_shape else None, tol=0.0,
        isometry={"E_2": 0.0, "E_max": 0.0, "orientation_flips": 0}, flexibility_defect=0.0 if verdict == "flexible" else float("nan"),
        flexibility_defect_lower=0.0, theorem_3_2=theorem, submeshes=tuple(subs),
        arithmetic="exact rationals (python-flint fmpq, fmpq_mpoly gcd); arb 256 bits for the lifting step",
        timings=timings, basis="exact" if verdict in ("flexible", "rigid") else "")


def _exact_submesh(mesh, sub, b):
    """Exact T1..T4, H and the genericity conditions of submesh ``b``, and
    the lifting step where H == 0: ``(SubmeshCertificate, status)`` with
    status 'flexible' | 'rigid' | 'undecided'."""
    t0 = time.perf_counter()
    sysq = exact_submesh_system(mesh, sub, b, QQ)
    res = resultants_FGH(sysq.T, QQ)
    H = res.H
    h_zero = all(c == 0 for c in H)
    deg = max((k for k, c in enumerate(H) if c != 0), default=-1)
    mc = mesh_conditions(QQ, sysq.T, res.F, res.G)
    gen = {k: tri_name(v[0]) for k, v in mc.items()}
    config = None
    if mesh.kind == "coordinates":
        dom = arb_domain(256)
        with dom.context():
            idx = sub.index[b]
            Q = [tuple(dom(c) for c in mesh.vertices[idx[q]]) for q in range(16)]
            config = submesh_fold_tangents(dom, Q)
    if h_zero:
        ok, msg = _lift(sysq.T, res.F, res.G, [config[2]] if config is not None else [QQ(Fraction(s)) for s in V_SAMPLES],
                        config=config)
        status = "flexible" if ok else "undecided"
    else:
        nd = _nondegenerate(sysq.T)
        status = "rigid" if nd else "undecided"
        msg = (f"H != 0 (degree {deg})" if nd else
               f"H != 0 (degree {deg}) but a relation degenerates for some real value: rigidity not proved")
    odd = any(H[k] != 0 for k in range(1, 33, 2))
    record = SubmeshCertificate(
        origin=tuple(int(x) for x in sub.origin[b]), central_face=int(sub.central_face[b]),
        vertices=tuple(int(x) for x in sub.index[b]),
        defect=0.0 if status == "flexible" else float("nan"), defect_lower=0.0, defect_estimate=float("nan"),
        defect_status="exact", dropped_relation="", chain={},
        bricard_residual=0.0, self_check=0.0, property_A="not applicable", genericity=gen,
        n_good_samples=0,
        H={"degree_bound": 32, "degree": int(deg), "is_zero": bool(h_zero), "has_odd_powers": bool(odd),
           "seconds": round(time.perf_counter() - t0, 6)},
        note=msg)
    return record, status


def _exact_verdict(mesh, sub, subs, flags):
    """Verdict of exact input from its submeshes and straight lines: ``(verdict, proof, reasons)``."""
    reasons = []
    if mesh.kind == "coordinates":
        creases = [f"vertices {l.vertices[0]} .. {l.vertices[-1]}" for l in exact_straight_lines(mesh.vertices, mesh.faces)]
    else:
        creases = [f"grid {k} {n}" for k, n in _angle_straight_lines(mesh)]
    generic_fails = lambda s: any(v != "certified" for k, v in s.genericity.items() if k.startswith("("))
    if creases and mesh.kind == "coordinates":
        verdict, proof = "flexible", "exact"
        reasons.append(f"the mesh folds about a straight line of hinges ({creases[0]}, exactly collinear): its two "
                       f"sides turn as rigid bodies, a non-trivial flexion")
    elif all(s == "flexible" for s in flags):
        verdict, proof = "flexible", "exact"
        reasons.append(f"H == 0 exactly for all {len(sub)} submeshes and a real branch is certified for each "
                       f"(Prop. 2.2, lifting step of Prop. A.3)")
        if any(generic_fails(s) for s in subs):
            reasons.append("genericity (29)/(32) fails for some submesh: Prop. A.3 does not apply there, "
                           "the verdict rests on the certified branch")
    elif creases:
        verdict, proof = "inconclusive", None
        reasons.append(f"along {creases[0]} the sector angles on each side add up to pi: a realisation folds about "
                       f"that straight line, so H != 0 elsewhere does not make every realisation rigid")
    elif any(s == "rigid" for s in flags):
        verdict, proof = "rigid", "exact"
        k = flags.index("rigid")
        reasons.append(f"H != 0 exactly for submesh {subs[k].origin} (and no relation degenerates): "
                       f"no continuous flexion (Prop. 2.2)")
    else:
        verdict, proof = "inconclusive", None
        notes = sorted({s.note for s, f in zip(subs, flags) if f == "undecided"})
        reasons.append("; ".join(notes[:3]) or "undecided")
        if any(s.H["is_zero"] and generic_fails(s) for s in subs):
            reasons.append("genericity fails (e.g. Miura-ori: A22 = A20 = 0, F and G vanish identically): "
                           "H == 0 proves nothing; certify float positions for the flexibility defect")
    return verdict, proof, reasons


def _exact_face_kind(mesh):
    for f in mesh.faces.tolist():
        p = [mesh.vertices[i] for i in f]
        a = [p[1][k] - p[0][k] for k in range(3)]
        b = [p[2][k] - p[0][k] for k in range(3)]
        c = [p[3][k] - p[0][k] for k in range(3)]
        det = (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
               + a[2] * (b[0] * c[1] - b[1] * c[0]))
        if det != 0:
            return "skew"
    return "planar"
