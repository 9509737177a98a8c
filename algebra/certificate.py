"""Certificates: what was checked, next to the verdict (DESIGN.md section 5.5).

:func:`certify_sequence` certifies floating-point input (N positions of one
mesh); ``algebra.exact`` certifies exact input.  Both return a
:class:`Certificate`, a plain record (``to_dict()`` for JSON, rendering in
``algebra.report``).

Verdicts for float input
------------------------
- ``flexible`` / ``numerical``: every 3x3 submesh has a flexibility defect
  (``algebra.defect``, radians) certifiably below ``tol`` over a certified
  stretch of its chain that does not shrink with the data (at least
  ``MIN_STRETCH``; a submesh with a shorter one counts only where Theorem
  3.2's premises hold, ``basis = "theorem_3_2"``), with no gap above ``tol``
  anywhere along the chain's whole branch (``BRANCH_LENGTH`` each way or to
  its own end: ``algebra.defect``, "The branch"), and N > 1 positions are
  mutually isometric (``E_max <= iso_tol``): positions that disagree never
  give ``flexible``, whatever ``tol`` (straight hinge lines included).  The
  premises of Theorem 3.2 are checked and reported separately
  (``theorem_3_2.premises_hold``, with reasons): N mutually isometric
  positions, property (A) and the genericity conditions certified in ball
  arithmetic, N at least the bound.  Where a premise fails the verdict rests
  on the defect alone and the report says so.
- ``rigid`` / ``interval``: some submesh has a defect certifiably above
  ``tol`` on the data's own stretch (the whole stretch for one position):
  the mesh as given is farther than ``tol`` from flexing (to first order).
- ``rigid`` / ``algebraic`` (``basis = "resultant"``): the defect alone would
  say ``flexible``, or leaves the verdict open, but some submesh is certifiably
  rigid for every mesh within the data's precision (the algebraic veto, below);
  the defect is reported beside it (``Certificate.algebraic``, whose
  ``defect_decides`` is False in the second case).
- ``inconclusive``: anything else, with the reason (e.g. a defect above
  ``tol`` only beyond the data: an approximate flexion of limited range, or
  isolated configurations close together).

The algebraic veto
------------------
The defect's ``flexible`` means "within ``tol`` of closing all along the
chain's branch" (``algebra.defect``, "The branch"); a rigid mesh whose gap
stays below ``tol`` along its whole branch passes that test (campaign seed
228: 5 exactly isometric configurations, E_max 1.2e-15, gap <= 4.1e-4 rad
along its whole branch -- 3.5 rad one way, to a fold angle of +-pi the other --
``flexible`` at tol 1e-3).  Where the data are more
precise than ``tol`` says, that claim is refuted algebraically:

- *A flexible 3x3 has H identically zero.*  Let a submesh flex, its central
  folds ``(w, z, v, u)`` moving along a path on which T1..T4 vanish.  At each
  point, T1 and T2 share the root ``z`` (so the formal resultant ``F(w, v)``
  vanishes there), T3 and T4 share ``u`` (``G(w, v) = 0``), and ``F(., v)``,
  ``G(., v)`` share ``w`` (``H(v) = 0``): the paper's (35) argument, valid
  for formal resultants (``algebra.resultants``) whatever the leading
  coefficients.  If ``v`` takes infinitely many values, ``H`` has infinitely
  many roots: ``H == 0``.  A flexion that keeps ``v`` fixed moves another
  central fold, and the same argument for the relations taken round the
  face from T2, T3 or T4 (so that the resultant ends in ``u``, ``w`` or
  ``z``) makes that resultant vanish; a continuous flexion moves some central
  fold (with all four fixed, each corner face is placed by its two side
  faces, up to a turn about two collinear edges -- a straight hinge, which
  ``_hinge_lines`` decides after the veto whatever H says).  Degenerate
  vertex stars never reach the veto (``inconclusive`` first).
- *The box.*  The four resultants are computed in binary64 ball arithmetic
  from the anchor's coordinates taken as balls of radius ``precision`` x
  (mean edge length): each coefficient's ball encloses that coefficient for
  every mesh in the box.  If, for a submesh, each of the four has a
  coefficient whose ball excludes 0, no mesh in the box has that submesh
  flexible (moving a central fold), so none flexes the way the defect
  claims: ``flexible`` is not earned and the answer is ``rigid`` (proof
  ``algebraic``; ``inconclusive`` where the data move every such submesh
  rigidly while others move, the case Prop. 2.2's 'only if' does not cover,
  as for ``rigid`` from the defect).
- *The data's precision* (:func:`_veto_precision`).  N >= 2 mutually
  isometric positions measure it: ``max(DATA_TOL_FLOOR, E_max)`` (the
  positions agree to E_max, so the faces they show are known no better; the
  floor, 1e-12, as for the genericity conditions, keeps binary64 rounding of
  a truly flexible mesh inside the box).  A stated ``data_tol`` can only
  widen it.  One position measures nothing; its stated precision is
  ``data_tol`` if given, else the call's own ``tol`` -- the user accepts
  meshes about ``tol`` from flexing -- widened by ``VETO_TOL_FACTOR`` (10):
  the calibration (defect = c x eps, c 0.72 .. 3.94) puts every mesh the
  defect accepts within ``tol / 0.72`` of a flexible one, inside the box.
  (Rounding, 1e-12, would veto every 1e-6-perturbed catalogue mesh at tol
  1e-4, i.e. ignore the tolerance the caller stated.)
- *It cannot veto a truly flexible input*: a flexible mesh given to the
  data's precision lies in its own box, where all four H vanish
  identically, so every ball contains 0.  It can veto an approximate
  flexion whose positions agree (E_max) far better than its mesh is
  flexible (defect); that is the same mesh as a rigid one in close
  configurations, and ``rigid`` at the data's precision is what is known.
  Measured: every catalogue, third-party, calibration and pipeline test
  passes unchanged (notes/sound3.md).
- It withholds ``flexible``, and it decides an ``inconclusive`` the same way
  (``rigid`` / ``algebraic``, the reason the defect left open beside it): the
  argument above never used the defect.  Such cases (user4's fixtures,
  tests/test_user4_veto.py): a rigid 3x3 in exactly isometric configurations
  whose anchor has a fold of 179.9 degrees (the chain cannot leave it), a rigid
  3x3 1e-6 from an isogonal one whose defect 7.7e-9 .. 2.9e-7 straddles tol
  1e-8, a flat grid with non-straight lines (a singular configuration).  A
  ``rigid`` from the defect stands.  Cost: four resultants over the box, only
  when the defect says ``flexible`` or leaves it open, and only for submeshes
  whose H at the data's rounding (the resultants stage) already has a
  coefficient excluding 0 (the box contains those point balls; a flexible
  mesh skips it all).

``Certificate.basis`` says what a verdict rests on ("defect",
"theorem_3_2", "straight_hinge_line", "vertex_stars", "exact", "resultant";
"" when inconclusive); ``algebra.report`` prints it instead of an unbounded defect.
"False" never means "the opposite is proved": an undecided condition is
reported as undecided.  Conditions undecided in binary64 balls are retried in
arb at 128 and 256 bits before being reported undecided, for at most
``MAX_ESCALATED_SUBMESHES`` (64) submeshes (at 256 bits directly where
``algebra.zero_crossing`` proves that 128 bits leave (32) or (32') undecided: the
same answer); ``theorem_3_2["arb_escalation"]``
says how many were undecided, retried, and left undecided by that cap.

Stages (``_certify_sequence``): setup (input checks, submeshes, isometry,
planarity, infinitesimal order), coefficients (fold angles, T1..T4, the
Bricard self-check, F, G, H), genericity (conditions and property (A) at the
data's precision), defect (``algebra.defect``), verdict (submesh records,
Theorem 3.2 premises, verdict, straight hinge lines).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .ball64 import Ball
from .bricard import evaluate_relation, stack_matrices, submesh_fold_tangents, submesh_relations
from .collisions import CollisionOptions, check_collisions
from .creases import straight_lines
from .continuation import STOP_NAMES
from .defect import MIN_STRETCH, flexibility_defect
from .derivatives import infinitesimal_order
from .domains import BALL64, FLOAT, arb_domain
from .errors import AlgebraInputError
from .fold_angles import gather_points
from .heap import retained_heap
from .genericity import (TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri_all, tri_every,
                         tri_name)
from .isometry import face_planarity, isometry_errors
from .records import Certificate, CertifyOptions, FloatInput, SubmeshCertificate
from .resultants import Resultants, res_F, res_G, res_H, resultants_FGH
from .strips import certify_strip
from .submeshes import as_real_array, check_mesh_sequence, find_submeshes
from .zero_crossing import CONDITIONS_32, undecided_at_every_precision
from .theorem32 import effective_premise, precision_relation, samples_required
from .tolerances import (DATA_TOL_FLOOR, DEFAULT_ISO_TOL, DEFAULT_PLANAR_TOL, DEFAULT_TOL, DEGENERATE_ISO_FACTOR,
                         DEGENERATE_SIN, ESCALATION_PRECISIONS, MAX_ESCALATED_SUBMESHES, MAX_SUBMESHES,
                         STILL_SUBMESH_REL, VANISHING_ABS, VETO_TOL_FACTOR,
                         VANISHING_REL)

__all__ = ["Certificate", "SubmeshCertificate", "CertifyOptions", "certify_sequence", "face_planarity",
           "DEFAULT_TOL", "DEFAULT_ISO_TOL", "DEFAULT_PLANAR_TOL"]

RELATION_NAMES = ("T1", "T2", "T3", "T4")


def _ball_points(P, index):
    return [tuple(Ball(c) for c in q) for q in gather_points(P, index)]


def _h_report(res):
    """Per submesh: the certified degree of H (highest coefficient whose ball
    excludes 0, -1 if none), its size |H| / (|F|^4 |G|^4) and the relative
    size of its odd part (0 for planar faces, up to rounding)."""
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


class _ArbPoints:
    """The coordinates of the anchor ``P0`` (nV, 3) and of every position ``Psamples`` (N, nV, 3) as arb
    balls of radius ``delta``, built once per vertex for all the submeshes escalated (a vertex lies in up
    to nine of them): ``arb(float, float)`` is exact in its midpoint and its radius's upper bound whatever
    the context's precision, so these are the balls each submesh built for itself before."""

    def __init__(self, P0, Psamples, delta):
        import flint
        self._arb, self._d = flint.arb, float(delta)
        self._P0, self._PS = np.asarray(P0), np.asarray(Psamples)
        self._anchor, self._samples = {}, {}

    def _point(self, cache, key, xyz):
        q = cache.get(key)
        if q is None:
            arb, d = self._arb, self._d
            q = cache[key] = tuple(arb(x, d) for x in xyz)
        return q

    def submesh(self, index):
        """``(Q, QN)``: the submesh's 16 anchor points and its 16 points at each position (tuples of 3 arbs)."""
        idx = [int(v) for v in np.asarray(index)]
        A, S = self._P0[idx].tolist(), self._PS[:, idx].tolist()
        Q = [self._point(self._anchor, v, A[i]) for i, v in enumerate(idx)]
        QN = [[self._point(self._samples, (k, v), X[i]) for i, v in enumerate(idx)] for k, X in enumerate(S)]
        return Q, QN


def _escalate(P0, Psamples, index, delta, last_only=False, points=None):
    """Recompute the conditions of one submesh in arb at rising precision
    (coordinates as balls of radius ``delta``).  ``last_only``: at the last precision only, for a
    submesh whose earlier precisions are proven to leave a condition undecided
    (``algebra.zero_crossing``), so that they would run on to the last one: the same answer.
    ``points``: an :class:`_ArbPoints` of ``(P0, Psamples, delta)`` shared by the submeshes escalated."""
    out = {}
    # the coordinates as arb balls once for both precisions (and, through ``points``, for every submesh)
    Q, QN = (_ArbPoints(P0, Psamples, delta) if points is None else points).submesh(index)      # 16 x 3, N x 16 x 3
    for prec in (ESCALATION_PRECISIONS[-1:] if last_only else ESCALATION_PRECISIONS):
        dom = arb_domain(prec)
        with dom.context():
            sysa = submesh_relations(dom, Q)
            Fa, Ga = res_F(sysa.T[0], sysa.T[1]), res_G(sysa.T[2], sysa.T[3])    # the conditions use F and G, not H
            mc = mesh_conditions(dom, sysa.T, Fa, Ga)
            samples = [submesh_fold_tangents(dom, Qk) for Qk in QN]
            sc = [sample_conditions(dom, sysa.T, Fa, Ga, s) for s in samples]
            pa = property_A(dom, samples)
        out = {"mesh": {k: int(v[0]) for k, v in mc.items()},
               "samples": [{k: int(v[0]) for k, v in s.items()} for s in sc],
               "property_A": int(pa[0]), "prec": prec}
        undecided = [v for v in out["mesh"].values() if v == UNDECIDED]
        undecided += [v for s in out["samples"] for v in s.values() if v == UNDECIDED]
        if out["property_A"] != UNDECIDED and not undecided:
            break
    return out


def _check_options(tol, iso_tol, planar_tol, data_tol, length):
    """Input checks of the numeric options (one-line AlgebraInputError): a NaN, infinite,
    zero or negative tolerance or length would make every comparison meaningless (NaN
    length measured the defect over nothing: `flexible` with defect 0)."""
    for name, x, none_ok, zero_ok in (("tol", tol, False, False), ("iso_tol", iso_tol, False, False),
                                      ("planar_tol", planar_tol, False, False),
                                      ("data_tol", data_tol, True, True), ("length", length, True, False)):
        if x is None and none_ok:
            continue
        try:
            v = float(x)
        except (TypeError, ValueError):
            raise AlgebraInputError(f"{name} must be a number, got {x!r}") from None
        if not np.isfinite(v) or v < 0 or (v == 0 and not zero_ok):
            raise AlgebraInputError(f"{name} must be a finite number {'>= 0' if zero_ok else '> 0'}, got {x!r}")


def certify_sequence(positions, faces, grid_shape=None, *, tol: float = DEFAULT_TOL,
                     iso_tol: float = DEFAULT_ISO_TOL, planar_tol: float = DEFAULT_PLANAR_TOL,
                     data_tol: float | None = None, velocities=None, accelerations=None, length=None,
                     progress=None, collisions=False, max_submeshes: int = MAX_SUBMESHES) -> Certificate:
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
        default: the chain's whole branch (``BRANCH_LENGTH`` = 3.5 rad each
        way, or to its end), the data's stretch (at least 1 rad each way)
        for the lower bound behind ``rigid``; a ``length`` that cuts the
        branch below ``BRANCH_LENGTH`` supports no ``flexible`` by the defect
        alone (``algebra.defect``)
    progress : optional callable ``progress(step, total, note)``
    max_submeshes : the size budget (``algebra.tolerances.MAX_SUBMESHES``):
        a mesh with more 3x3 submeshes is certified on this many, spread
        evenly over it (``Certificate.budget``); `rigid` if one of them is
        certifiably rigid, `flexible` only from a straight line of hinges,
        otherwise `inconclusive` with the reason
    collisions : True (or an ``algebra.collisions.CollisionOptions``) adds the
        face-face collision check along the positions in the given order
        (``Certificate.collisions``); it does not change the verdict, which is
        about flexibility

    Floating-point exceptions (overflow, 0 * inf) only widen balls to
    infinity, which every decision treats as unknown, so numpy's warnings
    about them are silenced here.  The tolerances are
    ``algebra.tolerances``' defaults (:class:`CertifyOptions`).
    """
    _check_options(tol, iso_tol, planar_tol, data_tol, length)
    if isinstance(max_submeshes, bool) or not isinstance(max_submeshes, (int, np.integer)) or max_submeshes < 1:
        raise AlgebraInputError(f"max_submeshes must be a positive integer, got {max_submeshes!r}")
    opts = CertifyOptions(tol=tol, iso_tol=iso_tol, planar_tol=planar_tol, data_tol=data_tol, length=length,
                          max_submeshes=int(max_submeshes))
    with retained_heap():       # algebra.heap: the batches' temporaries reuse memory (speed only)
        with np.errstate(all="ignore"):
            cert = _certify_sequence(positions, faces, grid_shape, velocities, accelerations, opts, progress)
        if collisions is not False and collisions is not None:
            copts = collisions if isinstance(collisions, CollisionOptions) else None
            cert = replace(cert, collisions=check_collisions(positions, faces, copts).to_dict())
    return cert


class _Clock:
    """Stage timings (seconds) for the certificate's ``timings``."""

    def __init__(self):
        self.start = self.t0 = time.perf_counter()
        self.timings = {}

    def tick(self, name):
        self.timings[name] = round(time.perf_counter() - self.t0, 6)
        self.t0 = time.perf_counter()

    def total(self):
        self.timings["total"] = round(time.perf_counter() - self.start, 6)
        return self.timings


def _certify_sequence(positions, faces, grid_shape, velocities, accelerations, opts: CertifyOptions,
                      progress) -> Certificate:
    """The stages in order: setup, coefficients (with the Bricard self-check
    and the resultants), genericity, defect, verdict."""
    prog = progress if progress is not None else (lambda k, n, note: None)
    clock = _Clock()
    inp = _setup(positions, faces, grid_shape, velocities, accelerations, opts)
    clock.tick("setup")
    if len(inp.sub) == 0:
        if inp.sub.n_interior == 0:
            raise AlgebraInputError("mesh has no interior vertex: it is too small to contain a 3x3 submesh "
                                    "(nothing to certify)")
        return certify_strip(inp, opts, clock.timings, clock.start)
    inp, budget = _within_budget(inp, opts)
    prog(0, 5, f"{len(inp.sub)} submeshes, {inp.n_positions} positions"
               + (f" (of {budget['n_submeshes']}: the size budget)" if budget else ""))
    co = _coefficients(inp, opts)
    clock.tick("coefficients")
    checks = _bricard_check(inp, co)
    clock.tick("bricard")
    prog(1, 5, "resultants F, G, H")
    h_report = _h_report(_point_resultants(co))
    clock.tick("resultants")
    prog(2, 5, "genericity and property (A)")
    gen = _genericity(inp, co, opts)
    clock.tick("genericity")
    prog(3, 5, "flexibility defect (chain continuation and certification)")
    dres = flexibility_defect(co.T, co.psi[co.anchor], length=opts.length,
                              targets=co.psi if inp.n_positions > 1 else None, certify_below=opts.tol)
    clock.tick("defect")
    prog(4, 5, "verdict")
    subs = _submesh_records(inp, co, checks, h_report, gen, dres, opts)
    theorem, prem_reasons, gen_all = _theorem_premises(inp, gen, opts)
    verdict, proof, reasons, basis, algebraic = _verdict(inp, co, dres, subs, prem_reasons, gen_all, opts)
    verdict, proof, reasons, basis, lines = _hinge_lines(inp, co, dres, subs, verdict, proof, reasons, basis, opts)
    verdict, proof, reasons, basis = _budget_verdict(budget, verdict, proof, reasons, basis, opts)
    theorem["straightest_hinge_lines"] = [{"vertices": list(l.vertices), "deviation": l.deviation} for l in lines[:3]]
    timings = clock.total()
    prog(5, 5, verdict)
    theorem["data_tol"] = gen.data_tol
    theorem["precision_relation"] = precision_relation(verdict, theorem["premises_hold"], gen.data_tol, opts.tol,
                                                       proof=proof,
                                                       defect_decides=(algebraic or {}).get("defect_decides", True))
    theorem["anchor_position"] = co.anchor
    left = gen.n_undecided - gen.escalated
    capped = f" ({left} more left undecided: at most {MAX_ESCALATED_SUBMESHES} are retried)" if left else ""
    arith = (f"binary64 balls (coefficients, resultants, genericity, defect certification); "
             f"arb at {'/'.join(str(p) for p in ESCALATION_PRECISIONS)} bits for {gen.escalated} submeshes with "
             f"undecided conditions{capped}; chain points proposed by float continuation, each point and each "
             f"tube between consecutive points certified by a Krawczyk test in binary64 balls")
    return Certificate(
        verdict=verdict, proof=proof, reasons=tuple(reasons), mode="float", faces=inp.faces_kind,
        planarity=float(inp.planarity.max()), n_positions=inp.n_positions, n_vertices=inp.n_vertices,
        n_faces=int(inp.F.shape[0]), grid_shape=tuple(inp.sub.grid_shape) if inp.sub.grid_shape else None,
        tol=float(opts.tol), isometry=inp.isometry_dict(opts.iso_tol), flexibility_defect=float(np.max(dres.upper)),
        flexibility_defect_lower=float(np.max(dres.lower)), theorem_3_2=theorem, submeshes=tuple(subs),
        arithmetic=arith, timings=timings, basis=basis, budget=budget, algebraic=algebraic)


# --------------------------------------------------------------------------- size budget
def _within_budget(inp: FloatInput, opts):
    """At most ``opts.max_submeshes`` submeshes, spread evenly over the mesh
    (every k-th in the order of ``find_submeshes``): ``(inp, budget)``,
    ``budget`` None when all are kept."""
    n = len(inp.sub)
    if n <= opts.max_submeshes:
        return inp, None
    keep = np.unique(np.linspace(0, n - 1, opts.max_submeshes).round().astype(int))
    sub = replace(inp.sub, index=inp.sub.index[keep], central_face=inp.sub.central_face[keep],
                  origin=inp.sub.origin[keep])
    return replace(inp, sub=sub), {"n_submeshes": n, "certified": int(keep.size), "max_submeshes": opts.max_submeshes}


def _budget_verdict(budget, verdict, proof, reasons, basis, opts):
    """A verdict from part of the submeshes: `rigid` stands (one rigid
    submesh makes the mesh rigid), `flexible` only from a straight line of
    hinges (which needs no submesh); a `flexible` from the defect needs every
    submesh and becomes `inconclusive`."""
    if budget is None:
        return verdict, proof, reasons, basis
    part = (f"{budget['certified']} of the mesh's {budget['n_submeshes']} 3x3 submeshes, spread evenly over it, were "
            f"certified (the size budget max_submeshes = {budget['max_submeshes']})")
    if verdict == "flexible" and basis != "straight_hinge_line":
        return "inconclusive", None, [part + f": all of them are flexible within {opts.tol:.1e} rad, but "
                                      "'flexible' needs every submesh (Prop. 2.2); raise max_submeshes "
                                      "(qmm certify --max-submeshes) to certify them all"] + list(reasons), ""
    reasons = [r for r in reasons if not r.startswith("with --tol above")]     # the others were not measured
    if verdict == "rigid":
        return verdict, proof, reasons + [part + ": one certifiably rigid submesh makes the mesh rigid"], basis
    return verdict, proof, reasons + [part], basis


# --------------------------------------------------------------------------- stage 1: setup
def _setup(positions, faces, grid_shape, velocities, accelerations, opts) -> FloatInput:
    """Check the input (one-line :class:`AlgebraInputError`), find the 3x3
    submeshes (Prop. 2.2), the isometry errors (Table 1), the planarity
    (Table 2) and the infinitesimal order of the samples (15)."""
    P, F = check_mesh_sequence(positions, faces)
    for name, D in (("velocities", velocities), ("accelerations", accelerations)):
        if D is not None and np.shape(D) != P.shape:
            raise AlgebraInputError(f"{name} have shape {np.shape(D)}, positions have {P.shape}")
        if D is not None and not np.isfinite(as_real_array(D, name)).all():
            raise AlgebraInputError(f"{name} contain NaN or inf")
    sub = find_submeshes(F, P.shape[1], grid_shape)
    iso = isometry_errors(P, F)
    plan = np.max([face_planarity(X, F) for X in P], axis=0)
    faces_kind = "planar" if plan.max() <= opts.planar_tol else "skew"
    order, order_note = infinitesimal_order(P, F, velocities, accelerations, opts.iso_tol)
    return FloatInput(P, F, grid_shape, sub, iso, plan, faces_kind, order, order_note)



def certificate_setup(positions, faces, grid_shape=None, *, iso_tol: float = DEFAULT_ISO_TOL,
                      planar_tol: float = DEFAULT_PLANAR_TOL, velocities=None, accelerations=None) -> FloatInput:
    """The certificate's setup stage alone (coll9): the checked input, its 3x3 submeshes (Prop. 2.2),
    isometry errors (Table 1), face planarity and kind (Table 2) and the certified infinitesimal order
    of the samples (15) -- exactly what :func:`certify_sequence` computes first with the same
    ``iso_tol`` / ``planar_tol`` (the same function, :func:`_setup`).  For callers that need the face
    kind and the order before certifying (qmm.pipelines.certified's count first: Theorem 3.2's count
    ``samples_required(faces_kind, order)``) without re-deriving them.  Bad input: one-line
    :class:`AlgebraInputError`, as :func:`certify_sequence`."""
    _check_options(DEFAULT_TOL, iso_tol, planar_tol, None, None)
    opts = CertifyOptions(iso_tol=iso_tol, planar_tol=planar_tol)
    with np.errstate(all="ignore"):
        return _setup(positions, faces, grid_shape, velocities, accelerations, opts)

# --------------------------------------------------------------------------- stage 2: coefficients
@dataclass(frozen=True)
class _Coefficients:
    """Fold angles of all positions and T1..T4 of the anchor position, in
    binary64 balls.  ``psi`` (N, nS, 4); ``tangents`` the four Balls (N, nS)
    of ``w, z, v, u``; ``relations`` the four 3x3 Ball matrices; ``T`` the
    same stacked (nS, 4, 3, 3); ``sins`` (16, nS) |sin| of the sector angles;
    ``degenerate`` (nS,) bool below ``deg_thr``.  ``data_tol``, ``delta`` and
    ``relations_data``: the genericity stage's precision (:func:`_genericity`)
    and T1..T4 of the anchor with its coordinates as balls of radius ``delta``
    (computed in one call with ``relations``: every ball operation is
    elementwise, so a stack of the two radii gives each the balls of its own
    call, bit for bit).  ``resultants_data``: ``(F, G)`` of ``relations_data`` (``res_F(T1, T2)``,
    ``res_G(T3, T4)``), for the genericity stage and the algebraic veto's box where its radius is
    ``delta`` (:func:`_h_certified_nonzero`); ``resultants_point``: ``(F, G)`` of ``relations`` (the
    resultants stage's), computed in the same call."""

    anchor: int
    psi: np.ndarray
    tangents: tuple
    relations: tuple
    T: Any
    sins: np.ndarray
    deg_thr: float
    degenerate: np.ndarray
    data_tol: float
    delta: float
    relations_data: tuple
    resultants_data: tuple = None
    resultants_point: tuple = None


def _split_system(sys2):
    """The two halves (leading axis 0 and 1) of a BricardSystem computed on stacked balls."""
    def part(x, i):
        if isinstance(x, Ball):
            return Ball._new(x.mid[i], x.rad[i])      # the stacked call's results, as the separate call's
        return tuple(part(y, i) for y in x)
    return [part(sys2.T, i) for i in range(2)], [part(sys2.sectors, i) for i in range(2)]


def _split_stacked(x):
    """The two halves (leading axis 0 and 1) of a nested 5x5 list of Balls computed on the stack of
    :func:`_coefficients` (F or G of both radii at once)."""
    return [[[Ball._new(c.mid[i], c.rad[i]) for c in row] for row in x] for i in range(2)]


def _data_precision(inp: FloatInput, anchor: int, opts):
    """``(data_tol, delta)`` of the genericity stage: the relative precision (``max(1e-12, E_max)``
    or the stated ``data_tol``) and the radius it gives the anchor's coordinates (x mean edge length)."""
    P, F = inp.P, inp.F
    elen = np.linalg.norm(P[anchor][F] - P[anchor][np.roll(F, -1, axis=1)], axis=2).mean()
    dtol = max(DATA_TOL_FLOOR, inp.iso.E_max) if opts.data_tol is None else float(opts.data_tol)
    return dtol, dtol * elen


def _coefficients(inp: FloatInput, opts) -> _Coefficients:
    P, sub, N = inp.P, inp.sub, inp.n_positions
    QbN = _ball_points(P, sub.index)                 # each scalar (N, nS)
    tanb = submesh_fold_tangents(BALL64, QbN)        # 4 Balls (N, nS)
    psi = 2 * np.arctan(np.stack([t.mid for t in tanb], -1))   # (N, nS, 4)
    # the anchor: the position closest to all others in fold angles (the middle of a flexion), so that the
    # chain is followed over the shortest stretch in each direction; its face shapes define "the mesh"
    spread = np.linalg.norm(psi[:, None] - psi[None, :], axis=3).max(axis=(1, 2)) if N > 1 else np.zeros(1)
    anchor = int(np.argmin(spread))
    dtol, delta = _data_precision(inp, anchor, opts)
    # the anchor's coordinates as exact balls and as balls of radius delta (genericity), stacked: (2, nS)
    Q2 = [tuple(Ball(np.stack([c.mid[anchor]] * 2), np.stack([c.rad[anchor], np.full(c.mid[anchor].shape, delta)]))
                for c in q) for q in QbN]
    sys2 = submesh_relations(BALL64, Q2)
    (T0, Tn), (sec0, _) = _split_system(sys2)
    # F and G of both halves in one call (elementwise over the stack: each half's own bits)
    (F0, Fn), (G0, Gn) = _split_stacked(res_F(sys2.T[0], sys2.T[1])), _split_stacked(res_G(sys2.T[2], sys2.T[3]))
    Tb = stack_matrices(T0)                          # Ball (nS, 4, 3, 3)
    # degenerate vertex stars: a sector angle of (nearly) 0 or pi makes two edges collinear, a face can then
    # turn about a straight hinge without changing any central fold, and the vertex relations miss it
    sins = np.stack([np.abs(sec0[k][m][1].mid) for k in range(4) for m in range(4)])   # (16, nS)
    deg_thr = max(DEGENERATE_SIN, DEGENERATE_ISO_FACTOR * min(inp.iso.E_max, opts.iso_tol))
    return _Coefficients(anchor, psi, tanb, T0, Tb, sins, deg_thr, sins.min(0) < deg_thr, dtol, delta, Tn,
                         (Fn, Gn), (F0, G0))


def _point_resultants(co):
    """F, G, H of the anchor's relations (``resultants_FGH(co.relations)``), F and G taken from
    ``co.resultants_point`` where the coefficients stage computed them."""
    FG = getattr(co, "resultants_point", None)
    if FG is None:
        return resultants_FGH(co.relations, BALL64)
    return Resultants(FG[0], FG[1], res_H(*FG))


def _bricard_check(inp: FloatInput, co: _Coefficients):
    """Self-check (each position's own coefficients; never fails on valid
    input, DESIGN.md 5) and Bricard residual (the anchor's coefficients at
    every position's fold angles), float: ``(self_check, residual)`` (nS,)."""
    sysf = submesh_relations(FLOAT, gather_points(inp.P, inp.sub.index))
    wf, zf, vf, uf = [t.mid for t in co.tangents]
    pairs = ((zf, wf), (vf, zf), (uf, vf), (wf, uf))
    self_res = np.max(np.stack([np.abs(evaluate_relation(sysf.T[k], *pairs[k])) for k in range(4)]), axis=(0, 1))
    T0 = co.T.mid
    bres = np.zeros(len(inp.sub))
    for k in range(4):
        M = [[T0[:, k, i, j][None] for j in range(3)] for i in range(3)]
        bres = np.maximum(bres, np.abs(evaluate_relation(M, *pairs[k])).max(0))
    return self_res, bres


# --------------------------------------------------------------------------- stage 3: genericity
@dataclass(frozen=True)
class _Genericity:
    """Genericity conditions and property (A) at the data's precision, three-
    valued (``algebra.genericity``): ``mesh_cond`` name -> (nS,),
    ``samples_good`` (N, nS), ``property_A`` (nS,); ``n_good`` (nS,)
    samples certified generic; ``coef_sizes`` name -> (nS,) |A_ij| of the
    anchor; ``n_undecided``: submeshes undecided in binary64, of which
    ``escalated`` were retried in arb."""

    data_tol: float
    delta: float
    mesh_cond: dict
    samples_good: np.ndarray
    property_A: np.ndarray
    n_good: np.ndarray
    coef_sizes: dict
    n_undecided: int
    escalated: int


def _genericity(inp: FloatInput, co: _Coefficients, opts) -> _Genericity:
    """(29), (30), (32)-(34) and property (A) with the coordinates as balls of
    radius ``data_tol`` x (mean edge length) (``co.relations_data``, ``co.delta``);
    undecided submeshes retried in arb (:func:`_escalate`)."""
    P, sub, N, anchor = inp.P, inp.sub, inp.n_positions, co.anchor
    dtol, delta, Tn = co.data_tol, co.delta, co.relations_data
    Pn = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(P, sub.index)]
    Fn, Gn = co.resultants_data
    tann = submesh_fold_tangents(BALL64, Pn)
    mc = mesh_conditions(BALL64, Tn, Fn, Gn)
    samples = [tuple(Ball(t.mid[k], t.rad[k]) for t in tann) for k in range(N)]
    # (30), (33), (34) of all N samples in one call: the samples stacked (N, nS) against the relations' (nS,)
    # coefficients (elementwise ball operations: each sample's own bits)
    sc = sample_conditions(BALL64, Tn, Fn, Gn, tuple(Ball(t.mid, t.rad) for t in tann))
    pa = property_A(BALL64, samples)
    mesh_cond = {k: v.copy() for k, v in mc.items()}
    samp_good = tri_all(*sc.values()).reshape(N, len(sub))          # (N, nS)
    undecided_sub = np.flatnonzero((pa == UNDECIDED) | (np.stack(list(mc.values())) == UNDECIDED).any(0)
                                   | (samp_good == UNDECIDED).any(0))
    escalated = 0
    retried = undecided_sub[:MAX_ESCALATED_SUBMESHES]           # arb is per submesh: bounded effort
    # the submeshes whose (32) or (32') binary64 left undecided (only those can be proven undecided at every
    # precision; a condition decided over the box has no sign change in it)
    cand = np.zeros(retried.size, bool)
    for k in CONDITIONS_32:
        cand |= mc[k][retried] == UNDECIDED
    last_only = np.zeros(retried.size, bool)
    if cand.any():
        last_only[cand] = undecided_at_every_precision(P[anchor], sub.index[retried[cand]], delta)
    points = _ArbPoints(P[anchor], P, delta) if retried.size else None
    for b, lo in zip(retried, last_only):
        e = _escalate(P[anchor], P, sub.index[b], delta, last_only=bool(lo), points=points)
        escalated += 1
        for k, v in e["mesh"].items():
            mesh_cond[k][b] = v
        samp_good[:, b] = [tri_all(*[np.array([x], np.int8) for x in s.values()])[0] for s in e["samples"]]
        pa[b] = e["property_A"]
    coef_sizes = {name: np.abs(Tn[k][i][j].mid) for name, (k, i, j) in _NAMED.items()}
    return _Genericity(dtol, delta, mesh_cond, samp_good, pa, (samp_good == TRUE).sum(0), coef_sizes,
                       int(undecided_sub.size), escalated)


# --------------------------------------------------------------------------- stage 5: verdict
def _submesh_records(inp, co, checks, h_report, gen, dres, opts) -> list:
    """One :class:`SubmeshCertificate` per 3x3 submesh."""
    sub, N, tol = inp.sub, inp.n_positions, opts.tol
    self_res, bres = checks
    hdeg, hsize, hodd = h_report
    below = (dres.upper_branch < tol) & (dres.estimate_range < tol)
    status = np.where(below & ~dres.short, "below_tol", np.where(dres.lower > tol, "above_tol",
                                                                  np.where(below, "short", "undecided")))
    status = np.where(co.degenerate, "degenerate", status)
    subs = []
    # the arrays as Python lists once (the same floats and ints as indexing them item by item)
    L = lambda a: np.asarray(a).tolist()      # noqa: E731
    mesh_cond = {k: L(v) for k, v in gen.mesh_cond.items()}
    n_good, pa = L(gen.n_good), L(gen.property_A)
    coef = {nm: L(v) for nm, v in gen.coef_sizes.items()}
    small_thr = VANISHING_REL * gen.delta + VANISHING_ABS
    origin, central, index = L(sub.origin), L(sub.central_face), L(sub.index)
    upper, lower, estimate, status_l, dropped = L(dres.upper), L(dres.lower), L(dres.estimate), L(status), L(dres.dropped)
    length, reach, stops, n_points, n_cert, stretch = (L(dres.length), L(dres.reach), L(dres.stop), L(dres.n_points),
                                                       L(dres.n_certified), L(dres.stretch))
    bres_l, self_l, hdeg_l, hsize_l, hodd_l, degenerate = L(bres), L(self_res), L(hdeg), L(hsize), L(hodd), L(co.degenerate)
    for b in range(len(sub)):
        g = {k: tri_name(v[b]) for k, v in mesh_cond.items()}
        g["samples (30) (33) (34)"] = f"{int(n_good[b])} of {N} certified"
        small = [nm for nm, v in coef.items() if v[b] <= small_thr]
        if small:
            g["vanishing to data precision"] = ", ".join(small)
        subs.append(SubmeshCertificate(
            origin=tuple(int(x) for x in origin[b]), central_face=int(central[b]),
            vertices=tuple(int(x) for x in index[b]),
            defect=float(upper[b]), defect_lower=float(lower[b]),
            defect_estimate=float(estimate[b]), defect_status=str(status_l[b]),
            dropped_relation=RELATION_NAMES[int(dropped[b])],
            chain={"range": [float(x) for x in length[b]], "reach": [float(x) for x in reach[b]],
                   "stop": [STOP_NAMES[int(x)] for x in stops[b]], "points": int(n_points[b]),
                   "certified": int(n_cert[b]),
                   "certified_stretch": [float(x) for x in stretch[b]]},
            bricard_residual=float(bres_l[b]), self_check=float(self_l[b]),
            property_A=tri_name(pa[b]), genericity=g, n_good_samples=int(n_good[b]),
            H={"degree_bound": 32, "degree": int(hdeg_l[b]), "normalized_size": float(hsize_l[b]),
               "odd_part_relative": float(hodd_l[b])},
            note=(f"degenerate vertex star (|sin| of a sector angle {co.sins[:, b].min():.1e} < {co.deg_thr:.0e}): "
                  f"a face can turn about a straight hinge, which the vertex relations do not describe"
                  if degenerate[b] else dres.note[b])))
    return subs


_PREMISE_CONDITIONS = ("(29) A22,B22,C22,D22 != 0", "(32) B20,B00,A02 != 0", "(32') D20,C02,C00 != 0")
_REPORTED_CONDITIONS = ("C4 not identically 0", "D4 not identically 0")


def _theorem_premises(inp, gen, opts):
    """The premises of Theorem 3.2 (N mutually isometric positions with
    property (A), genericity (29), (32), enough samples certified generic
    for the bound of ``algebra.theorem32``): ``(theorem, reasons, genericity)``,
    ``reasons`` empty when they hold."""
    N, nS, iso, kind, order = inp.n_positions, len(inp.sub), inp.iso, inp.faces_kind, inp.order
    bound = samples_required(kind, order, generic=False)
    bound_g = samples_required(kind, order, generic=True)
    prem_reasons = []
    if N < 2:
        prem_reasons.append("only one position")
    if iso.E_max > opts.iso_tol:
        prem_reasons.append(f"positions not mutually isometric: E_max = {iso.E_max:.2e} > {opts.iso_tol:.0e}")
    if iso.orientation_flips:
        prem_reasons.append(f"{iso.orientation_flips} faces change orientation (11)")
    pa = gen.property_A
    pa_all = tri_every(pa)
    if pa_all != TRUE:
        prem_reasons.append(f"property (A) {tri_name(pa_all)} ({int((pa != TRUE).sum())} of {nS} submeshes "
                            f"not certified)")
    gen_all = {}
    for k in _PREMISE_CONDITIONS + _REPORTED_CONDITIONS:
        v = gen.mesh_cond[k]
        g = tri_every(v)
        gen_all[k] = tri_name(g)
        if g != TRUE and k in _PREMISE_CONDITIONS:
            prem_reasons.append(f"genericity {k} {tri_name(g)} for {int((v != TRUE).sum())} of {nS} submeshes")
    n_good = gen.n_good
    counts_ok = np.array([effective_premise(kind, order, int(n_good[b]), N) for b in range(nS)])
    if not counts_ok.all():
        prem_reasons.append(f"N = {N} positions: below the bound ({bound.N}, or {bound_g.N} for generic samples) "
                            f"for {int((~counts_ok).sum())} of {nS} submeshes (min {int(n_good.min())} samples "
                            f"certified generic)")
    left = gen.n_undecided - gen.escalated
    if left and prem_reasons:
        prem_reasons.append(f"{left} of the {gen.n_undecided} submeshes with conditions undecided in binary64 "
                            f"balls were not retried in arb (at most {MAX_ESCALATED_SUBMESHES} are)")
    theorem = {"N_required": bound.N, "N_required_generic": bound_g.N, "N_given": N,
               "N_good_min": int(n_good.min()), "order": order, "order_note": inp.order_note,
               "bound": bound.statement, "property_A": tri_name(pa_all), "genericity": gen_all,
               "premises_hold": not prem_reasons, "reasons": prem_reasons,
               "arb_escalation": {"undecided_in_binary64": gen.n_undecided, "retried_in_arb": gen.escalated,
                                  "max_retried": MAX_ESCALATED_SUBMESHES, "left_undecided_by_cap": left}}
    return theorem, prem_reasons, gen_all


def _verdict(inp, co, dres, subs, prem_reasons, gen_all, opts):
    """Verdict of the submeshes (DESIGN.md 5.5): ``(verdict, proof, reasons, basis)``.

    ``flexible`` needs every defect below ``tol`` over a certified stretch of
    at least ``MIN_STRETCH`` (``algebra.defect``); a submesh whose stretch is
    shorter ("short") counts only where Theorem 3.2's premises hold.  N > 1
    positions that are not mutually isometric (E_max > iso_tol) never give
    ``flexible``, whatever ``tol``."""
    N, nS, iso, tol = inp.n_positions, len(inp.sub), inp.iso, opts.tol
    dmax = float(np.max(dres.upper))
    dlo = float(np.max(dres.lower))
    degenerate = co.degenerate
    short = dres.short & (dres.upper_branch < tol)
    # the float chain beyond a failed point or tube: a gap above tol there is evidence against flexing
    gap_beyond = (dres.upper_branch < tol) & ~(dres.estimate_range < tol)
    reasons = []
    basis = "defect"
    algebraic = None
    unsupported = _rigid_only_where_still(inp, dres, opts) if (dres.lower > tol).any() else None
    if degenerate.any():
        verdict, proof, basis = "inconclusive", None, ""
        reasons.append(f"{int(degenerate.sum())} of {nS} submeshes have a degenerate vertex star (|sin| of a sector "
                       f"angle below {co.deg_thr:.0e}: within the data's precision a corner of 0 or 180 degrees, e.g. "
                       f"submesh {subs[int(np.argmax(degenerate))].origin}): a face turns about a straight hinge, "
                       f"the vertex relations do not apply")
    elif ((dres.upper_branch < tol).all() and not gap_beyond.any() and not _not_isometric(inp, opts)
          and (not short.any() or not prem_reasons)
          and (veto := _algebraic_veto(inp, co, dres, subs, opts)) is not None):
        verdict, proof, basis, reasons = veto["verdict"], veto["proof"], veto["basis"], list(veto["reasons"])
        algebraic = veto["record"]
    elif ((dres.upper_branch < tol).all() and not gap_beyond.any() and not _not_isometric(inp, opts)
          and (not short.any() or not prem_reasons)):
        verdict, proof = "flexible", "numerical"
        reasons.append(f"every 3x3 submesh ({nS}) has flexibility defect < {tol:.1e} rad "
                       f"(max certified bound {dmax:.2e}; {float(np.max(dres.upper_branch)):.2e} along the chain's "
                       f"whole branch, none above tol on its float chain)")
        if short.any():
            basis = "theorem_3_2"
            reasons.append(f"{int(short.sum())} of {nS} submeshes were measured over a certified stretch shorter "
                           f"than {MIN_STRETCH} rad: for them the verdict rests on Theorem 3.2, whose premises hold")
        if prem_reasons:
            reasons.append("Theorem 3.2 premises do not hold (" + "; ".join(prem_reasons)
                           + "): the verdict rests on the defect alone")
        if any(gen_all[k] != "certified" for k in gen_all):
            reasons.append("genericity not certified: H == 0 would prove nothing for those submeshes "
                           "(e.g. Miura-ori's A22 = A20 = 0); the defect does not rely on it")
    elif (dres.lower > tol).any() and unsupported is not None:
        verdict, proof, basis = "inconclusive", None, ""
        reasons.append(unsupported)
    elif (dres.lower > tol).any():
        verdict, proof = "rigid", "interval"
        worst = int(np.argmax(dres.lower))
        reasons.append(f"{int((dres.lower > tol).sum())} of {nS} submeshes have defect certifiably > {tol:.1e} rad "
                       f"(largest lower bound {dlo:.2e} at submesh {subs[worst].origin})")
        if N > 1 and iso.E_max <= opts.iso_tol and np.isfinite(dmax):
            reasons.append(f"the {N} positions are mutually isometric to E_max = {iso.E_max:.1e}: an optimised "
                           f"flexion is only that close to a flexing mesh, which shows in the defect amplified by the "
                           f"mesh's angles (or the positions are isolated configurations, not a flexion)")
    else:
        why = _inconclusive_reason(inp, dres, subs, prem_reasons, opts)
        veto = None if _not_isometric(inp, opts) else _algebraic_veto(inp, co, dres, subs, opts, undecided=why)
        if veto is not None and veto["verdict"] == "rigid":
            verdict, proof, basis, reasons = veto["verdict"], veto["proof"], veto["basis"], list(veto["reasons"])
            algebraic = veto["record"]
        else:
            verdict, proof, basis = "inconclusive", None, ""
            reasons.append(why)
    return verdict, proof, reasons, basis, algebraic


# --------------------------------------------------------------------------- the algebraic veto
def _veto_precision(inp, opts) -> float:
    """The data's relative precision for the algebraic veto (:func:`_h_certified_nonzero`).

    N >= 2 positions: measured, ``max(DATA_TOL_FLOOR, E_max, data_tol)`` (the positions agree with
    one another to E_max, so the mesh they show is known no better; a stated ``data_tol`` can only
    widen the box).  One position measures nothing: the precision the call states is ``data_tol``
    if given, else ``tol`` itself, widened by ``VETO_TOL_FACTOR`` (the defect of a mesh ``eps`` from
    a flexible one is ``c eps`` with ``c`` 0.72 .. 3.94 in ``benchmarks/calibration.py``, so every
    mesh that ``tol`` accepts as within tol of flexing lies inside the box)."""
    if inp.n_positions >= 2:
        return max(DATA_TOL_FLOOR, inp.iso.E_max, opts.data_tol or 0.0)
    if opts.data_tol is not None:
        return max(DATA_TOL_FLOOR, float(opts.data_tol))
    return VETO_TOL_FACTOR * opts.tol


def _take_raw(x, idx):
    """Items ``idx`` of every Ball in a nested tuple/list of Balls, as the results of the operations
    that computed them on those items alone (``Ball._new``: no normalisation of non-finite values)."""
    if isinstance(x, Ball):
        return Ball._new(x.mid[..., idx], x.rad[..., idx]) if x.ndim else x
    if isinstance(x, (list, tuple)):
        return [_take_raw(y, idx) for y in x]
    return x


def _side_by_side(rels):
    """One relation (nested 3x3) whose balls are the balls of ``rels`` (each nested 3x3 of Balls over the same
    items) concatenated along the items, in order."""
    n = max(int(np.size(rels[0][i][j].mid)) for i in range(3) for j in range(3))

    def items(b):
        return np.broadcast_to(b.mid, (n,)), np.broadcast_to(b.rad, (n,))
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            parts = [items(M[i][j]) for M in rels]
            row.append(Ball._new(np.concatenate([m for m, _ in parts]), np.concatenate([r for _, r in parts])))
        out.append(row)
    return out


def _box_of_genericity(co, delta, cand):
    """``(T, (F, G))`` of the algebraic veto's box on the submeshes ``cand`` when its radius ``delta`` is
    the genericity stage's (``co.delta``; the usual case: both are ``max(1e-12, E_max)`` x the anchor's
    mean edge length): T1..T4 are then ``co.relations_data`` on those submeshes and ``F``, ``G`` of the
    first rotation ``co.resultants_data`` -- every ball operation is elementwise over the submeshes, so
    the items of the whole batch's balls are those of computing them for the candidates alone, bit
    for bit (tests/test_certify_identity8.py).  None otherwise (the veto computes them itself)."""
    FG = getattr(co, "resultants_data", None)
    if FG is None or not (delta == co.delta):
        return None
    idx = np.flatnonzero(cand)
    T = [_take_raw(t, idx) for t in co.relations_data]
    return T, (_take_raw(FG[0], idx), _take_raw(FG[1], idx))


def _h_certified_nonzero(inp, co, precision, candidates=None):
    """Per submesh, on the box of every mesh whose anchor coordinates lie within ``precision`` x (mean
    edge length) of the data's: ``(nonzero (nS,) bool, margin (nS,))``.  ``nonzero``: for each of the
    four central folds ``x`` (w, z, v, u), the resultant ``H_x`` that ends in ``x`` (H of Appendix A
    for the relations taken from T1, T2, T3 or T4 round the central face) has a coefficient whose
    ball excludes 0.  ``margin``: the smallest over the four of the best coefficient's ``mig / mag``
    (1 for a point ball, 0 where every ball contains 0: how clearly it excludes 0).  ``candidates``
    (nS,) bool: only those submeshes are computed (the others count as not certified)."""
    P, F, sub = inp.P, inp.F, inp.sub
    nS = len(sub)
    cand = np.ones(nS, bool) if candidates is None else np.asarray(candidates, bool)
    nonzero, margin = np.zeros(nS, bool), np.zeros(nS)
    if not cand.any():
        return nonzero, margin
    X = P[co.anchor]
    elen = np.linalg.norm(X[F] - X[np.roll(F, -1, axis=1)], axis=2).mean()
    delta = precision * elen
    shared = _box_of_genericity(co, delta, cand)
    if shared is None:
        Pb = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(X[None], sub.index[cand])]
        Pb0 = [tuple(Ball(c.mid[0], c.rad[0]) for c in q) for q in Pb]
        T = list(submesh_relations(BALL64, Pb0).T)
        FG0 = None
    else:
        T, FG0 = shared
    nc = int(cand.sum())
    nz_c = np.ones(nc, bool)
    size = np.full(nc, np.inf)
    # [T1..T4] rotated by k: H ends in v, u, w, z in turn.  The rotations not taken from the genericity stage
    # as one batch (the rotations' relations side by side along the submeshes: elementwise ball operations, so
    # each rotation's balls are those of its own call, bit for bit; one call instead of four)
    rot = [k for k in range(4) if not (k == 0 and FG0 is not None)]
    H_rot = resultants_FGH(tuple(_side_by_side([T[(r + k) % 4] for k in rot]) for r in range(4)), BALL64).H
    for q in range(4):
        H = _take_raw(H_rot, slice(q * nc, (q + 1) * nc)) if q < len(rot) else res_H(*FG0)
        migs = np.stack([h.mig() for h in H])            # (33, nS)
        mags = np.stack([h.mag() for h in H])
        nz = (migs > 0).any(0)
        with np.errstate(all="ignore"):
            rel = np.where(nz, (migs / np.maximum(mags, 1e-300)).max(0), 0.0)
        nz_c &= nz
        size = np.minimum(size, rel)
    nonzero[cand], margin[cand] = nz_c, np.where(nz_c, size, 0.0)
    return nonzero, margin

def _algebraic_veto(inp, co, dres, subs, opts, undecided=None):
    """The algebraic veto on a ``flexible`` from the defect: None, or a dict (``verdict``, ``proof``,
    ``basis``, ``reasons``, ``record``) when some submesh is rigid for every mesh within the data's
    precision (:func:`_h_certified_nonzero` on the box of :func:`_veto_precision`).  The verdict is
    then ``rigid`` (proof ``algebraic``), or ``inconclusive`` where the data move every such submesh
    rigidly while others move (Prop. 2.2's 'only if' does not cover that flexion,
    :func:`_rigid_only_where_still`).  See the module docstring, "The algebraic veto".

    ``undecided``: the reason the defect left the verdict open (the veto then decides an
    ``inconclusive``, by the same argument: no mesh in the box flexes, whatever the defect says)."""
    precision = _veto_precision(inp, opts)
    # the box contains the data's own point balls: where their H (the resultants stage, radius = rounding) has
    # no coefficient excluding 0, the box's (wider balls, same operations) has none either, up to the rounding of
    # ball midpoints; skipping can only withhold a veto, never make one (a truly flexible mesh costs nothing here)
    candidates = np.array([s.H["degree"] >= 0 for s in subs])
    nonzero, size = _h_certified_nonzero(inp, co, precision, candidates)
    if not nonzero.any():
        return None
    nS, tol = len(inp.sub), opts.tol
    b = int(np.argmax(np.where(nonzero, size, -1.0)))
    source = (f"E_max = {inp.iso.E_max:.1e} of the {inp.n_positions} mutually isometric positions, at least "
              f"{DATA_TOL_FLOOR:.0e}" if inp.n_positions >= 2
              else ("the stated data_tol" if opts.data_tol is not None
                    else f"{VETO_TOL_FACTOR:g} x tol: one position states no precision of its own"))
    hsize = float(subs[b].H["normalized_size"])
    record = {"precision": precision, "precision_source": source, "rigid_submeshes": int(nonzero.sum()),
              "submesh": list(subs[b].origin), "h_normalized_size": hsize, "h_margin": float(size[b]),
              "defect_branch_upper": float(np.max(dres.upper_branch)), "defect_upper": float(np.max(dres.upper))}
    head = (f"{int(nonzero.sum())} of {nS} submeshes (e.g. {subs[b].origin}) are rigid for every mesh within the "
            f"data's precision (coordinates within {precision:.1e} x the mean edge length of the given ones; "
            f"{source}): each of their four resultants H (one ending in each central fold, Appendix A) has a "
            f"coefficient certifiably nonzero on that box (ball margin mig/mag {size[b]:.2f}; normalised |H| "
            f"{hsize:.1e}), and a 3x3 submesh "
            f"whose flexion moves a central fold has that H identically 0 (35)")
    within = (f"the flexibility defect is below tol = {tol:.1e} rad along the chain's whole branch (max certified "
              f"bound {np.max(dres.upper):.2e} over the fixed stretch, {np.max(dres.upper_branch):.2e} along the "
              f"branch): the mesh is within tol of closing all along it, but no mesh at the data's precision "
              f"flexes, so 'flexible' is not earned")
    record["defect_decides"] = undecided is None
    if undecided is not None:
        within = f"the flexibility defect alone leaves it undecided ({undecided}); the resultants decide it"
    still = _still_submeshes(inp) if inp.n_positions >= 2 else np.zeros(nS, bool)
    if still[nonzero].all() and not still.all():
        reasons = [head + f"; but every one of them is congruent in all {inp.n_positions} positions while "
                   f"{int((~still).sum())} others move: the data move them rigidly (Prop. 2.2's 'only if' does not "
                   f"cover that flexion), so the mesh as a whole is not certified either way", within]
        return {"verdict": "inconclusive", "proof": None, "basis": "", "reasons": reasons, "record": record}
    return {"verdict": "rigid", "proof": "algebraic", "basis": "resultant", "reasons": [head, within],
            "record": record}

def _still_submeshes(inp) -> np.ndarray:
    """(nS,) bool: the submesh is congruent in all N positions to the data's stated precision (the
    distances between its 16 vertices change by at most ``iso_tol``-level relative amounts,
    STILL_SUBMESH_REL): in the data's motion it moves as one rigid body."""
    lo = hi = None
    for X in inp.P[:, inp.sub.index]:                            # (nS, 16, 3) per position: small memory
        D = np.linalg.norm(X[:, :, None] - X[:, None, :], axis=-1)
        lo, hi = (D, D) if lo is None else (np.minimum(lo, D), np.maximum(hi, D))
    return (hi - lo).max(axis=(1, 2)) <= STILL_SUBMESH_REL * hi.max(axis=(1, 2))


def _rigid_only_where_still(inp, dres, opts):
    """Why a ``rigid`` would be unsupported, or None.  Prop. 2.2's "only if" (a flexible mesh has
    flexible 3x3 submeshes) does not cover a flexion that moves some submeshes rigidly: rigid blocks
    of faces turning about straight hinge segments (algebra.creases: a part can stay still only if
    it is hinged along straight lines).  When N > 1 mutually isometric positions move the mesh while
    every submesh whose defect is certifiably above tol stays congruent, the data show exactly such
    a motion, and those defects prove nothing about the mesh (measured: table1 row 16b, 27 positions
    isometric to 9e-14 folding only along straight segments, 144 of 372 submeshes still; a built
    flexion of rigid skew blocks of a flexing 2x2 strip, tests/test_certify.py; notes/refine1.md)."""
    if inp.n_positions < 2 or _not_isometric(inp, opts):
        return None
    still = _still_submeshes(inp)
    above = dres.lower > opts.tol
    if not still[above].all() or still.all():
        return None
    return (f"{int(above.sum())} of {len(above)} submeshes have defect certifiably > {opts.tol:.1e} rad, but every "
            f"one of them is congruent in all {inp.n_positions} positions while {int((~still).sum())} others move "
            f"(positions mutually isometric to E_max = {inp.iso.E_max:.1e}): the data move those submeshes "
            f"rigidly (rigid blocks turning about straight hinge segments), a flexion Prop. 2.2's 'only if' does "
            f"not cover, so their defects do not show the mesh rigid; the mesh as a whole is not certified either way")


def _not_isometric(inp, opts) -> bool:
    """N > 1 positions that are not mutually isometric to the data's stated precision."""
    return inp.n_positions > 1 and not inp.iso.E_max <= opts.iso_tol


def _inconclusive_reason(inp, dres, subs, prem_reasons, opts) -> str:
    """Why no verdict: positions not isometric, short stretches, or undecided submeshes."""
    nS, tol = len(inp.sub), opts.tol
    if _not_isometric(inp, opts):
        head = (f"the {inp.n_positions} positions are not mutually isometric: E_max = {inp.iso.E_max:.2e} > "
                f"iso_tol = {opts.iso_tol:.0e}; positions that disagree with the data's stated precision never "
                f"give 'flexible' (the defect measures the anchor's mesh only)")
        if (dres.upper_branch < tol).all():
            return head + f"; every defect is below {tol:.1e} rad"
        return head + "; and " + _defect_reason(inp, dres, subs, prem_reasons, nS, tol)
    return _defect_reason(inp, dres, subs, prem_reasons, nS, tol)


def _defect_reason(inp, dres, subs, prem_reasons, nS, tol) -> str:
    """The defect's side of an inconclusive verdict: beyond the data, short stretches, undecided."""
    seen = np.flatnonzero((dres.upper_branch < tol) & ~(dres.estimate_range < tol))
    if seen.size and (dres.upper_branch < tol).all():
        b = int(seen[np.argmax(dres.estimate_range[seen])])
        return (f"{seen.size} of {nS} submeshes have defect certifiably < {tol:.1e} rad on their certified branch "
                f"but the float chain beyond it (past a point or tube that failed certification) shows a closure "
                f"gap of {dres.estimate_range[b]:.2e} rad > tol (submesh {subs[b].origin}): not certified flexible")
    beyond = np.flatnonzero(dres.lower_beyond > tol)
    if beyond.size:
        b = int(beyond[np.argmax(dres.lower_beyond[beyond])])
        return (f"{beyond.size} of {nS} submeshes have defect certifiably > {tol:.1e} rad beyond the stretch the "
                f"{inp.n_positions} positions occupy (lower bound {dres.lower_beyond[b]:.2e} at submesh "
                f"{subs[b].origin}), not on it: the positions are isolated configurations close together, or a "
                f"flexion of limited range, within tol only near the data (the mesh does not keep flexing)")
    sh = [s for s in subs if s.defect_status == "short"]
    if sh and len(sh) + sum(s.defect_status == "below_tol" for s in subs) == nS:
        return (f"{len(sh)} of {nS} submeshes have defect < {tol:.1e} rad only over a certified stretch shorter "
                f"than {MIN_STRETCH} rad ({sh[0].note or 'stretch ' + str(sh[0].chain['certified_stretch'])}), "
                "and Theorem 3.2's premises do not hold (" + "; ".join(prem_reasons[:2]) + "): near isolated "
                "configurations the defect over a short stretch is small whether or not the mesh flexes")
    und = [s for s in subs if s.defect_status in ("undecided", "short")]
    why = sorted({s.note for s in und if s.note}) or ["defect bounds straddle the tolerance"]
    return f"{len(und)} of {nS} submeshes undecided: " + "; ".join(why[:3])


def _hinge_lines(inp, co, dres, subs, verdict, proof, reasons, basis, opts):
    """Straight hinge lines (``algebra.creases``): the mesh folds about them
    whatever its submeshes do (not from positions that are not mutually
    isometric).  Returns ``(verdict, proof, reasons, basis, lines)``."""
    tol = opts.tol
    dmax = float(np.max(dres.upper))
    dlo = float(np.max(dres.lower))
    lines = straight_lines(inp.P[co.anchor], inp.F, limit=3)      # the straightest three are all that is used
    dev = lines[0].deviation if lines else float("inf")
    if lines and dev <= tol and verdict != "flexible" and _not_isometric(inp, opts):
        reasons.append(f"the edge line through vertices {lines[0].vertices[0]} .. {lines[0].vertices[-1]} is "
                       f"straight to {dev:.1e} rad, but the positions are not mutually isometric "
                       f"(E_max = {inp.iso.E_max:.2e} > {opts.iso_tol:.0e}): no 'flexible' from them")
    elif lines and dev <= tol and verdict != "flexible":
        ln = lines[0]
        stiff = [s.origin for s in subs if s.defect_status == "above_tol"]
        open_ = [s for s in subs if s.defect_status not in ("above_tol", "below_tol")]
        reasons = [f"the mesh folds about a straight line of hinges through vertices {ln.vertices[0]} .. "
                   f"{ln.vertices[-1]} ({len(ln.vertices)} vertices, collinear to {ln.deviation:.1e} rad <= tol): "
                   f"its two sides turn as rigid bodies, a non-trivial flexion"]
        if stiff:
            reasons.append(f"{len(stiff)} submeshes (e.g. {stiff[0]}) are not flexible on their own: in this flexion "
                           f"they move rigidly (Prop. 2.2's 'only if' does not cover such flexions)")
        if open_:
            reasons.append(f"{len(open_)} submeshes (e.g. {open_[0].origin}) are undecided on their own "
                           f"({open_[0].note or open_[0].defect_status}); the verdict rests on the straight line, "
                           f"not on their defect")
        verdict, proof, basis = "flexible", "numerical", "straight_hinge_line"
    elif lines and verdict == "rigid" and dev < dlo:
        ln = lines[0]
        reasons.append(f"but the edge line through vertices {ln.vertices[0]} .. {ln.vertices[-1]} is straight to "
                       f"{dev:.1e} rad: the mesh is within about that of folding about a straight line of hinges")
    if verdict == "rigid" and proof != "algebraic" and not _not_isometric(inp, opts):
        along = max(dmax, float(np.max(dres.estimate_range)))      # the whole branch (float beyond the fixed stretch)
        accept = min(along if not dres.short.any() else np.inf, dev)
        if np.isfinite(accept):
            reasons.append(f"with --tol above about {accept:.1e} rad it would be accepted as flexible")
    return verdict, proof, reasons, basis, lines
