"""Certificates: what was checked, next to the verdict (DESIGN.md section 5.5).

:func:`certify_sequence` certifies floating-point input (N positions of one
mesh); ``algebra.exact`` certifies exact input.  Both return a
:class:`Certificate`, a plain record (``to_dict()`` for JSON, rendering in
``algebra.report``).

Verdicts for float input
------------------------
- ``flexible`` / ``numerical``: every 3x3 submesh has a flexibility defect
  (``algebra.defect``, radians) certifiably below ``tol``.  The premises of
  Theorem 3.2 are checked and reported separately
  (``theorem_3_2.premises_hold``, with reasons): N mutually isometric
  positions (``E_max <= iso_tol``), property (A) and the genericity
  conditions certified in ball arithmetic, N at least the bound.  Where a
  premise fails the verdict rests on the defect alone and the report says so.
- ``rigid`` / ``interval``: some submesh has a defect certifiably above
  ``tol``: the mesh as given is farther than ``tol`` from flexing (to first
  order).
- ``inconclusive``: anything else, with the reason.
"False" never means "the opposite is proved": an undecided condition is
reported as undecided.  Conditions undecided in binary64 balls are retried in
arb at 128 and 256 bits before being reported undecided.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Optional

import numpy as np

from .ball64 import Ball
from .creases import straight_lines
from .bricard import evaluate_relation, stack_matrices, submesh_fold_tangents, submesh_relations
from .defect import flexibility_defect
from .domains import BALL64, FLOAT, arb_domain
from .errors import AlgebraInputError
from .fold_angles import gather_points
from .genericity import FALSE, TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri_all, tri_name
from .isometry import isometry_errors
from .resultants import res_F, res_G, resultants_FGH
from .submeshes import check_faces, check_positions, find_submeshes
from .theorem32 import effective_premise, samples_required

__all__ = ["Certificate", "SubmeshCertificate", "certify_sequence", "face_planarity",
           "DEFAULT_TOL", "DEFAULT_ISO_TOL", "DEFAULT_PLANAR_TOL"]

DEFAULT_TOL = 1e-8          # radians: the flexibility defect a user accepts
DEFAULT_ISO_TOL = 1e-6      # E_max for "mutually isometric" (premise of Theorem 3.2)
DEFAULT_PLANAR_TOL = 1e-10  # face planarity (diagonal distance / mean diagonal) for "planar faces"
DEGENERATE_SIN = 1e-6       # |sin| of a sector angle below which a vertex star is degenerate
                            # (or 100 x E_max: within the data's precision the angle is then 0 or pi)
RELATION_NAMES = ("T1", "T2", "T3", "T4")


@dataclass(frozen=True)
class SubmeshCertificate:
    """One 3x3 submesh.  ``defect`` is the certified upper bound (radians;
    ``inf`` when not certified), ``defect_lower`` the certified lower bound."""

    origin: tuple
    central_face: int
    vertices: tuple
    defect: float
    defect_lower: float
    defect_estimate: float
    defect_status: str
    dropped_relation: str
    chain: dict
    bricard_residual: float
    self_check: float
    property_A: str
    genericity: dict
    n_good_samples: int
    H: dict
    note: str = ""


@dataclass(frozen=True)
class Certificate:
    verdict: str
    proof: Optional[str]
    reasons: tuple
    mode: str
    faces: str
    planarity: float
    n_positions: int
    n_vertices: int
    n_faces: int
    grid_shape: Optional[tuple]
    tol: float
    isometry: dict
    flexibility_defect: float
    flexibility_defect_lower: float
    theorem_3_2: dict
    submeshes: tuple
    arithmetic: str
    timings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        return _jsonable(d)

    @property
    def is_flexible(self) -> bool:
        """True only for a ``flexible`` verdict (False does not mean rigid)."""
        return self.verdict == "flexible"

    def _repr_html_(self) -> str:
        """Jupyter: the summary, Theorem 3.2 and submesh tables (``algebra.report_html``)."""
        from .report_html import certificate_html
        return certificate_html(self)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        v = float(x)
        if np.isnan(v):
            return None
        if np.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


def face_planarity(V, faces) -> np.ndarray:
    """Planarity of each face (Table 2): distance between the two diagonal
    lines over the mean diagonal length (0 for planar faces)."""
    Q = V[faces]
    d1 = Q[:, 2] - Q[:, 0]
    d2 = Q[:, 3] - Q[:, 1]
    n = np.cross(d1, d2)
    nn = np.linalg.norm(n, axis=1)
    dist = np.abs(np.einsum("ij,ij->i", n, Q[:, 1] - Q[:, 0])) / np.where(nn > 0, nn, 1.0)
    mean = 0.5 * (np.linalg.norm(d1, axis=1) + np.linalg.norm(d2, axis=1))
    return dist / mean


def _infinitesimal_order(P, faces, velocities, accelerations, tol):
    """Order (0, 1, 2) of infinitesimal flexibility that the supplied
    derivatives satisfy at every position, by the residuals of (15) relative
    to their natural scale, and a note.  A float check (the order only
    selects which count of Theorem 3.2 is compared)."""
    if velocities is None:
        return 0, "no velocities given: samples counted as order 0"
    pairs = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)])
    Vd = np.asarray(velocities, float)
    Q = P[:, faces]
    dQ = Vd[:, faces]
    dv = Q[:, :, pairs[:, 0]] - Q[:, :, pairs[:, 1]]
    dd = dQ[:, :, pairs[:, 0]] - dQ[:, :, pairs[:, 1]]
    c1 = np.einsum("...i,...i->...", dv, dd)
    scale1 = np.linalg.norm(dv, axis=-1) * np.linalg.norm(dd, axis=-1).max()
    if not np.isfinite(c1).all() or np.linalg.norm(dd) == 0:
        return 0, "velocities are zero or not finite"
    r1 = float(np.abs(c1).max() / max(scale1.max(), 1e-300))
    # a rigid motion is not an infinitesimal flexion: fit c x v + cbar per position
    nontriv = 0.0
    for k in range(P.shape[0]):
        X = P[k]
        A = np.zeros((3 * X.shape[0], 6))
        A[0::3, 1], A[0::3, 2] = X[:, 2], -X[:, 1]
        A[1::3, 0], A[1::3, 2] = -X[:, 2], X[:, 0]
        A[2::3, 0], A[2::3, 1] = X[:, 1], -X[:, 0]
        A[0::3, 3] = A[1::3, 4] = A[2::3, 5] = 1.0
        b = Vd[k].ravel()
        res = b - A @ np.linalg.lstsq(A, b, rcond=None)[0]
        nontriv = max(nontriv, float(np.linalg.norm(res) / max(np.linalg.norm(b), 1e-300)))
    if r1 > tol or nontriv < 1e-6:
        why = f"(13) residual {r1:.1e}" if r1 > tol else "velocities are a rigid motion"
        return 0, f"velocities not a non-trivial infinitesimal flexion ({why}): order 0"
    if accelerations is None:
        return 1, f"velocities satisfy (13) to {r1:.1e}: order 1"
    Ad = np.asarray(accelerations, float)
    da = Ad[:, faces][:, :, pairs[:, 0]] - Ad[:, faces][:, :, pairs[:, 1]]
    c2 = np.einsum("...i,...i->...", dv, da) + np.einsum("...i,...i->...", dd, dd)
    scale2 = np.linalg.norm(dv, axis=-1) * np.linalg.norm(da, axis=-1).max() + (np.linalg.norm(dd, axis=-1) ** 2).max()
    r2 = float(np.abs(c2).max() / max(scale2.max(), 1e-300))
    if r2 > tol:
        return 1, f"accelerations violate (15) (residual {r2:.1e}): order 1"
    return 2, f"derivatives satisfy (15) to {max(r1, r2):.1e}: order 2"


def _ball_points(P, index):
    return [tuple(Ball(c) for c in q) for q in gather_points(P, index)]


def _h_report(res, faces_kind):
    H = res.H
    mags = np.stack([h.mag() for h in H])        # (33, nS)
    migs = np.stack([h.mig() for h in H])
    nz = migs > 0
    degree = np.where(nz.any(0), 32 - np.argmax(nz[::-1], axis=0), -1)
    hnorm_up = np.sqrt((mags ** 2).sum(0))
    fn = np.sqrt(sum((c.mig() ** 2) for row in res.F for c in row))
    gn = np.sqrt(sum((c.mig() ** 2) for row in res.G for c in row))
    with np.errstate(all="ignore"):
        norm_size = np.nextafter(hnorm_up / (fn ** 4 * gn ** 4), np.inf)
        odd = np.stack([H[k].mag() for k in range(1, 33, 2)]).max(0)
        odd_rel = odd / np.maximum(mags.max(0), 1e-300)
    return degree, norm_size, odd_rel


_NAMED = {"A22": (0, 2, 2), "B22": (1, 2, 2), "C22": (2, 2, 2), "D22": (3, 2, 2), "A02": (0, 0, 2),
          "B20": (1, 2, 0), "B00": (1, 0, 0), "D20": (3, 2, 0), "C02": (2, 0, 2), "C00": (2, 0, 0),
          "A20": (0, 2, 0), "A00": (0, 0, 0)}


def _escalate(P0, Psamples, index, delta):
    """Recompute the conditions of one submesh in arb at rising precision
    (coordinates as balls of radius ``delta``)."""
    out = {}
    for prec in (128, 256):
        dom = arb_domain(prec)
        with dom.context():
            import flint
            ball = lambda x: flint.arb(float(x), float(delta))
            Q = [tuple(ball(x) for x in P0[index[q]]) for q in range(16)]
            sysa = submesh_relations(dom, Q)
            res = resultants_FGH(sysa.T, dom)
            mc = mesh_conditions(dom, sysa.T, res.F, res.G)
            samples = []
            for X in Psamples:
                Qk = [tuple(ball(x) for x in X[index[q]]) for q in range(16)]
                samples.append(submesh_fold_tangents(dom, Qk))
            sc = [sample_conditions(dom, sysa.T, res.F, res.G, s) for s in samples]
            pa = property_A(dom, samples)
        out = {"mesh": {k: int(v[0]) for k, v in mc.items()},
               "samples": [{k: int(v[0]) for k, v in s.items()} for s in sc],
               "property_A": int(pa[0]), "prec": prec}
        undecided = [v for v in out["mesh"].values() if v == UNDECIDED]
        undecided += [v for s in out["samples"] for v in s.values() if v == UNDECIDED]
        if out["property_A"] != UNDECIDED and not undecided:
            break
    return out


def certify_sequence(positions, faces, grid_shape=None, **kw) -> Certificate:
    """Certify N floating-point positions of a quad mesh (see :func:`_certify_sequence`
    for the parameters).  Floating-point exceptions (overflow, 0 * inf) only
    widen balls to infinity, which every decision treats as unknown, so numpy's
    warnings about them are silenced here."""
    with np.errstate(all="ignore"):
        return _certify_sequence(positions, faces, grid_shape, **kw)


def _certify_sequence(positions, faces, grid_shape=None, *, tol: float = DEFAULT_TOL,
                     iso_tol: float = DEFAULT_ISO_TOL, planar_tol: float = DEFAULT_PLANAR_TOL,
                     data_tol: float | None = None, velocities=None, accelerations=None, length=None,
                     progress=None) -> Certificate:
    """Certify N floating-point positions of a quad mesh.

    Parameters
    ----------
    positions : (N, nV, 3) float (or (nV, 3) for one position)
    faces : (nF, 4) int, consistently oriented quads
    grid_shape : (rows, cols), optional (vertex grid of a regular mesh)
    tol : the flexibility defect (radians) accepted as flexible
    iso_tol : E_max below which positions count as mutually isometric
    planar_tol : face planarity below which faces count as planar
    data_tol : relative precision of the data for the genericity conditions
        and property (A): coordinates are taken as balls of radius
        ``data_tol`` x (mean edge length); default ``max(1e-12, E_max)``, so a
        coefficient that vanishes to the data's precision (Miura-ori's A22,
        a surface of revolution's A22) is not "certified nonzero" by rounding
        noise.  The flexibility defect always uses the data as given.
    velocities, accelerations : (N, nV, 3), optional derivatives (15)
    length : arclength (radians) of the chain measured in each direction;
        default from the data: the stretch the positions occupy along the
        chain, padded, at least 0.6 in total (``algebra.defect``)
    progress : optional callable ``progress(step, total, note)``
    """
    t_start = time.perf_counter()
    timings = {}

    def tick(name, t0):
        timings[name] = round(time.perf_counter() - t0, 6)
        return time.perf_counter()

    def prog(k, n, note):
        if progress is not None:
            progress(k, n, note)

    P = np.asarray(positions, dtype=np.float64) if not isinstance(positions, np.ndarray) else positions.astype(np.float64)
    if P.ndim == 2:
        P = P[None]
    if P.ndim != 3:
        raise AlgebraInputError(f"positions must have shape (N, nV, 3), got {P.shape}")
    F = check_faces(faces, P.shape[1])
    P = check_positions(P, F)
    N, nV = P.shape[0], P.shape[1]
    for name, D in (("velocities", velocities), ("accelerations", accelerations)):
        if D is not None and np.shape(D) != P.shape:
            raise AlgebraInputError(f"{name} have shape {np.shape(D)}, positions have {P.shape}")
    t0 = time.perf_counter()
    sub = find_submeshes(F, nV, grid_shape)
    iso = isometry_errors(P, F)
    plan = np.max([face_planarity(X, F) for X in P], axis=0)
    faces_kind = "planar" if plan.max() <= planar_tol else "skew"
    order, order_note = _infinitesimal_order(P, F, velocities, accelerations, iso_tol)
    t0 = tick("setup", t0)
    if len(sub) == 0:
        if sub.n_interior == 0:
            raise AlgebraInputError("mesh has no interior vertex: it is too small to contain a 3x3 submesh "
                                    "(nothing to certify)")
        from .strips import certify_strip
        return certify_strip(P, F, grid_shape, sub, iso, faces_kind, float(plan.max()), tol, iso_tol,
                             order, order_note, timings, t_start)
    prog(0, 5, f"{len(sub)} submeshes, {N} positions")
    # ---- fold angles (all positions) and coefficients (the anchor position), binary64 balls
    nS = len(sub)
    QbN = _ball_points(P, sub.index)                 # each scalar (N, nS)
    tanb = submesh_fold_tangents(BALL64, QbN)        # 4 Balls (N, nS)
    psi = 2 * np.arctan(np.stack([t.mid for t in tanb], -1))   # (N, nS, 4)
    # the anchor: the position closest to all others in fold angles (the middle of a flexion), so that the
    # chain is followed over the shortest stretch in each direction; its face shapes define "the mesh"
    spread = np.linalg.norm(psi[:, None] - psi[None, :], axis=3).max(axis=(1, 2)) if N > 1 else np.zeros(1)
    anchor = int(np.argmin(spread))
    Qb0 = [tuple(Ball(c.mid[anchor], c.rad[anchor]) for c in q) for q in QbN]
    sysb = submesh_relations(BALL64, Qb0)
    Tb = stack_matrices(sysb.T)                      # Ball (nS, 4, 3, 3)
    # degenerate vertex stars: a sector angle of (nearly) 0 or pi makes two edges collinear, a face can then
    # turn about a straight hinge without changing any central fold, and the vertex relations miss it
    sins = np.stack([np.abs(sysb.sectors[k][m][1].mid) for k in range(4) for m in range(4)])   # (16, nS)
    deg_thr = max(DEGENERATE_SIN, 100.0 * min(iso.E_max, iso_tol))
    degenerate = sins.min(0) < deg_thr
    t0 = tick("coefficients", t0)
    # ---- self-check (own coefficients) and Bricard residual (the anchor's coefficients), float
    Qf = gather_points(P, sub.index)
    sysf = submesh_relations(FLOAT, Qf)
    wf, zf, vf, uf = [t.mid for t in tanb]
    pairs = ((zf, wf), (vf, zf), (uf, vf), (wf, uf))
    self_res = np.max(np.stack([np.abs(evaluate_relation(sysf.T[k], *pairs[k])) for k in range(4)]), axis=(0, 1))
    T0 = Tb.mid
    bres = np.zeros(nS)
    for k in range(4):
        M = [[T0[:, k, i, j][None] for j in range(3)] for i in range(3)]
        bres = np.maximum(bres, np.abs(evaluate_relation(M, *pairs[k])).max(0))
    t0 = tick("bricard", t0)
    prog(1, 5, "resultants F, G, H")
    # ---- resultants in balls (data as given)
    res = resultants_FGH(sysb.T, BALL64)
    hdeg, hsize, hodd = _h_report(res, faces_kind)
    t0 = tick("resultants", t0)
    prog(2, 5, "genericity and property (A)")
    # ---- genericity and property (A): data as balls of its precision
    elen = np.linalg.norm(P[anchor][F] - P[anchor][np.roll(F, -1, axis=1)], axis=2).mean()
    dtol = max(1e-12, iso.E_max) if data_tol is None else float(data_tol)
    delta = dtol * elen
    Pn = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(P, sub.index)]
    Pn0 = [tuple(Ball(c.mid[anchor], c.rad[anchor]) for c in q) for q in Pn]
    sysn = submesh_relations(BALL64, Pn0)
    Fn = res_F(sysn.T[0], sysn.T[1])
    Gn = res_G(sysn.T[2], sysn.T[3])
    tann = submesh_fold_tangents(BALL64, Pn)
    mc = mesh_conditions(BALL64, sysn.T, Fn, Gn)
    samples = [tuple(Ball(t.mid[k], t.rad[k]) for t in tann) for k in range(N)]
    sc = [sample_conditions(BALL64, sysn.T, Fn, Gn, s) for s in samples]
    pa = property_A(BALL64, samples)
    mesh_cond = {k: v.copy() for k, v in mc.items()}
    samp_good = np.stack([tri_all(*s.values()) for s in sc])          # (N, nS)
    escalated = 0
    undecided_sub = np.flatnonzero((pa == UNDECIDED) | (np.stack(list(mc.values())) == UNDECIDED).any(0)
                                   | (samp_good == UNDECIDED).any(0))
    for b in undecided_sub[:64]:          # arb is per submesh: bounded effort
        e = _escalate(P[anchor], P, sub.index[b], delta)
        escalated += 1
        for k, v in e["mesh"].items():
            mesh_cond[k][b] = v
        samp_good[:, b] = [tri_all(*[np.array([x], np.int8) for x in s.values()])[0] for s in e["samples"]]
        pa[b] = e["property_A"]
    coef_sizes = {name: np.abs(sysn.T[k][i][j].mid) for name, (k, i, j) in _NAMED.items()}
    n_good = (samp_good == TRUE).sum(0)
    t0 = tick("genericity", t0)
    prog(3, 5, "flexibility defect (chain continuation and certification)")
    # ---- flexibility defect
    dres = flexibility_defect(Tb, psi[anchor], length=length, targets=psi if N > 1 else None)
    t0 = tick("defect", t0)
    prog(4, 5, "verdict")
    # ---- per-submesh records
    subs = []
    status = np.where(dres.upper < tol, "below_tol", np.where(dres.lower > tol, "above_tol", "undecided"))
    status = np.where(degenerate, "degenerate", status)
    for b in range(nS):
        gen = {k: tri_name(v[b]) for k, v in mesh_cond.items()}
        gen["samples (30) (33) (34)"] = f"{int(n_good[b])} of {N} certified"
        small = [nm for nm, v in coef_sizes.items() if v[b] <= 1e3 * delta + 1e-14]
        if small:
            gen["vanishing to data precision"] = ", ".join(small)
        subs.append(SubmeshCertificate(
            origin=tuple(int(x) for x in sub.origin[b]), central_face=int(sub.central_face[b]),
            vertices=tuple(int(x) for x in sub.index[b]),
            defect=float(dres.upper[b]), defect_lower=float(dres.lower[b]),
            defect_estimate=float(dres.estimate[b]), defect_status=str(status[b]),
            dropped_relation=RELATION_NAMES[int(dres.dropped[b])],
            chain={"range": [float(x) for x in dres.length[b]], "reach": [float(x) for x in dres.reach[b]],
                   "stop": list(dres.stop_reasons(b)), "points": int(dres.n_points[b]),
                   "certified": int(dres.n_certified[b])},
            bricard_residual=float(bres[b]), self_check=float(self_res[b]),
            property_A=tri_name(pa[b]), genericity=gen, n_good_samples=int(n_good[b]),
            H={"degree_bound": 32, "degree": int(hdeg[b]), "normalized_size": float(hsize[b]),
               "odd_part_relative": float(hodd[b])},
            note=(f"degenerate vertex star (|sin| of a sector angle {sins[:, b].min():.1e} < {deg_thr:.0e}): a face "
                  f"can turn about a straight hinge, which the vertex relations do not describe"
                  if degenerate[b] else dres.note[b])))
    # ---- Theorem 3.2 premises
    bound = samples_required(faces_kind, order, generic=False)
    bound_g = samples_required(faces_kind, order, generic=True)
    prem_reasons = []
    if N < 2:
        prem_reasons.append("only one position")
    if iso.E_max > iso_tol:
        prem_reasons.append(f"positions not mutually isometric: E_max = {iso.E_max:.2e} > {iso_tol:.0e}")
    if iso.orientation_flips:
        prem_reasons.append(f"{iso.orientation_flips} faces change orientation (11)")
    pa_all = TRUE if (pa == TRUE).all() else (FALSE if (pa == FALSE).any() else UNDECIDED)
    if pa_all != TRUE:
        nbad = int((pa != TRUE).sum())
        prem_reasons.append(f"property (A) {tri_name(pa_all)} ({nbad} of {nS} submeshes not certified)")
    gen_all = {}
    for k in ("(29) A22,B22,C22,D22 != 0", "(32) B20,B00,A02 != 0", "(32') D20,C02,C00 != 0"):
        v = mesh_cond[k]
        g = TRUE if (v == TRUE).all() else (FALSE if (v == FALSE).any() else UNDECIDED)
        gen_all[k] = tri_name(g)
        if g != TRUE:
            prem_reasons.append(f"genericity {k} {tri_name(g)} for {int((v != TRUE).sum())} of {nS} submeshes")
    for k in ("C4 not identically 0", "D4 not identically 0"):
        v = mesh_cond[k]
        gen_all[k] = tri_name(TRUE if (v == TRUE).all() else (FALSE if (v == FALSE).any() else UNDECIDED))
    counts_ok = np.array([effective_premise(faces_kind, order, int(n_good[b]), N) for b in range(nS)])
    if not counts_ok.all():
        prem_reasons.append(f"N = {N} positions: below the bound ({bound.N}, or {bound_g.N} for generic samples) "
                            f"for {int((~counts_ok).sum())} of {nS} submeshes (min {int(n_good.min())} samples "
                            f"certified generic)")
    premises = not prem_reasons
    theorem = {"N_required": bound.N, "N_required_generic": bound_g.N, "N_given": N,
               "N_good_min": int(n_good.min()), "order": order, "order_note": order_note,
               "bound": bound.statement, "property_A": tri_name(pa_all), "genericity": gen_all,
               "premises_hold": premises, "reasons": prem_reasons}
    # ---- verdict
    dmax = float(np.max(dres.upper))
    dlo = float(np.max(dres.lower))
    reasons = []
    if degenerate.any():
        verdict, proof = "inconclusive", None
        reasons.append(f"{int(degenerate.sum())} of {nS} submeshes have a degenerate vertex star (|sin| of a sector "
                       f"angle below {deg_thr:.0e}: within the data's precision a corner of 0 or 180 degrees, e.g. "
                       f"submesh {subs[int(np.argmax(degenerate))].origin}): a face turns about a straight hinge, "
                       f"the vertex relations do not apply")
    elif (dres.upper < tol).all():
        verdict, proof = "flexible", "numerical"
        reasons.append(f"every 3x3 submesh ({nS}) has flexibility defect < {tol:.1e} rad "
                       f"(max certified bound {dmax:.2e})")
        if not premises:
            reasons.append("Theorem 3.2 premises do not hold (" + "; ".join(prem_reasons)
                           + "): the verdict rests on the defect alone")
        if any(gen_all[k] != "certified" for k in gen_all):
            reasons.append("genericity not certified: H == 0 would prove nothing for those submeshes "
                           "(e.g. Miura-ori's A22 = A20 = 0); the defect does not rely on it")
    elif (dres.lower > tol).any():
        verdict, proof = "rigid", "interval"
        worst = int(np.argmax(dres.lower))
        reasons.append(f"{int((dres.lower > tol).sum())} of {nS} submeshes have defect certifiably > {tol:.1e} rad "
                       f"(largest lower bound {dlo:.2e} at submesh {subs[worst].origin})")
        if N > 1 and iso.E_max <= iso_tol and np.isfinite(dmax):
            reasons.append(f"the {N} positions are mutually isometric to E_max = {iso.E_max:.1e}: an optimised "
                           f"flexion is only that close to a flexing mesh, which shows in the defect amplified by the "
                           f"mesh's angles (or the positions are isolated configurations, not a flexion)")
    else:
        verdict, proof = "inconclusive", None
        und = [s for s in subs if s.defect_status == "undecided"]
        why = sorted({s.note for s in und if s.note}) or ["defect bounds straddle the tolerance"]
        reasons.append(f"{len(und)} of {nS} submeshes undecided: " + "; ".join(why[:3]))
    # ---- straight hinge lines: the mesh folds about them whatever its submeshes do (algebra.creases)
    lines = straight_lines(P[anchor], F)
    dev = lines[0].deviation if lines else float("inf")
    if lines and dev <= tol and verdict != "flexible":
        ln = lines[0]
        stiff = [s.origin for s in subs if s.defect_status != "below_tol"]
        reasons = [f"the mesh folds about a straight line of hinges through vertices {ln.vertices[0]} .. "
                   f"{ln.vertices[-1]} ({len(ln.vertices)} vertices, collinear to {ln.deviation:.1e} rad <= tol): "
                   f"its two sides turn as rigid bodies, a non-trivial flexion"]
        if stiff:
            reasons.append(f"{len(stiff)} submeshes (e.g. {stiff[0]}) are not flexible on their own: in this flexion "
                           f"they move rigidly (Prop. 2.2's 'only if' does not cover such flexions)")
        verdict, proof = "flexible", "numerical"
    elif lines and verdict == "rigid" and dev < dlo:
        ln = lines[0]
        reasons.append(f"but the edge line through vertices {ln.vertices[0]} .. {ln.vertices[-1]} is straight to "
                       f"{dev:.1e} rad: the mesh is within about that of folding about a straight line of hinges")
    if verdict == "rigid":
        accept = min(dmax, dev)
        if np.isfinite(accept):
            reasons.append(f"with --tol above {accept:.1e} rad it would be accepted as flexible")
    theorem["straightest_hinge_lines"] = [{"vertices": list(l.vertices), "deviation": l.deviation} for l in lines[:3]]
    timings["total"] = round(time.perf_counter() - t_start, 6)
    prog(5, 5, verdict)
    theorem["data_tol"] = dtol
    theorem["anchor_position"] = anchor
    arith = (f"binary64 balls (coefficients, resultants, genericity, defect certification); "
             f"arb at 128/256 bits for {escalated} submeshes with undecided conditions; "
             f"float continuation for the chain points")
    return Certificate(
        verdict=verdict, proof=proof, reasons=tuple(reasons), mode="float", faces=faces_kind,
        planarity=float(plan.max()), n_positions=N, n_vertices=nV, n_faces=int(F.shape[0]),
        grid_shape=tuple(sub.grid_shape) if sub.grid_shape else None, tol=float(tol),
        isometry={"E_2": iso.E_2, "E_max": iso.E_max, "orientation_flips": iso.orientation_flips,
                  "iso_tol": iso_tol},
        flexibility_defect=dmax, flexibility_defect_lower=dlo, theorem_3_2=theorem,
        submeshes=tuple(subs), arithmetic=arith, timings=timings)
