"""Refinement in a flexible class (4.2 with the class kept; issue 9 item 5), certified in the loop.

The refined meshes of Table 1 are rigid to first order where Catmull-Clark leaves the flexible class of
the coarse mesh (notes/refine1.md).  :func:`class_refinement` subdivides M_0 and replaces the result by
the nearest mesh of a flexible class with a closed-form or exactly constructed flexion, tries every class
asked for, and certifies the exact flexion of the nearest to the Catmull-Clark refinement ``CC^r(M_0)``
in the loop with the fitted mesh held (more positions come from the same flexion); when that verdict is
not ``flexible`` (a Voss net whose certified stretch is short: row 17b), the next nearest class is
certified, and so on (the nearest certified mechanism; the first verdict is kept when none certifies):

- ``"translational"`` (numeric.translational_refine): the flexible translational net (profiles in
  orthogonal planes) nearest to ``CC^r(M_0)``; Catmull-Clark keeps the class, so one fit at the last
  round is the nearest over every round;
- ``"voss"`` (numeric.voss_refine): per round the discrete Voss net nearest to the subdivided mesh
  (one fit per round, the next round subdividing the fitted net); every round stops on its tolerances
  (numeric.voss_refine's edge barrier) or, on meshes above VOSS_FIT_FULL_VERTICES vertices, at
  VOSS_FIT_EVALUATIONS evaluations per run (a cap chosen by measurement: the capped fits are stable too),
  the last round's runs stopped where their cost stalls and no nearer net comes (VOSS_STOP_STALLED);
- ``"tnet"`` (numeric.tnet_refine): the axial T-net (rows homothetic planar profiles about one axis,
  columns in planes through it; surfaces of revolution a special case) nearest to ``CC^r(M_0)``, with its
  closed-form T-hedron flexion; Catmull-Clark keeps the class, so one fit at the last round suffices;
- ``"helical"`` (numeric.helical_refine): the helical lattice (orbit of a point under two commuting screws:
  every face congruent and **skew**, every vertex on one cylinder) nearest to ``CC^r(M_0)``, with its
  exact one-parameter flexion (the lattice rolled onto other cylinders);
- ``"skew_vhedron"`` (numeric.skew_vhedra): a **skew**-faced V-hedron (isogram vertices, the Moebius
  closure of every face: Nawratil 2023's skew V-hedra on any grid) reached from the nearest Voss net by
  tangent steps towards ``CC^r(M_0)`` with the class held, with its exact flexion (folds by the Moebius
  maps, positions by rigid faces turned about their edges);
- ``"isogonal"`` (numeric.design.isonet): per round the isogonal net (isograms and anti-isograms, every
  3x3 submesh of Izmestiev's isogonal type) nearest to the subdivided mesh: the designed ``isogonal``
  type refined in its class (issue 14 item 4);
- ``"orthodiagonal"``, ``"linear_conjugate"``, ``"equimodular"`` (numeric.design.nets): the net whose
  every 3x3 block is of that type nearest (in sector angles) to the subdivided mesh; measured to exist
  for some orthodiagonal designs (4 of 10 seeds), for none of the other two (notes/design4.md).

Every candidate's ``distance`` is measured the same way, against ``CC^r(M_0)`` itself after the best
rigid alignment (largest vertex distance over its bounding-box diagonal), so candidates and rows compare.
A class whose fit does not exist (no Voss net closes near the target, a profile that does not advance)
is recorded with the reason and skipped.  Nothing is claimed when no class fits.  The flexion is exact, so
positions cost nothing: where the certificate is inconclusive at the asked N (a short certified stretch
on some submesh, with Theorem 3.2's premises short of positions), Theorem 3.2's count for the certified
order is asked of the same flexion and certified again (item 3: positions added while the premises lack
them); the verdict is always the certificate's.

:func:`class_fit` does the same for a given grid mesh without subdivision (4.3.3's closeness to a reference
surface met inside a class: benchmarks/fig23.py).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from numeric.errors import MeshError

from .certified import certified_sequence
from .flexion import CertifiedRun, subdivided_reference
from .options import PIPELINE_OPTIONS, PipelineOptions
from .records import REFINED_BASE, StageTime

__all__ = ["CLASSES", "DESIGN_CLASSES", "ALL_CLASSES", "SKEW_FACED", "faces_label", "ClassCandidate", "ClassRefinement",
           "class_refinement", "class_fit", "aligned_distance"]

#: The classes :func:`class_refinement` tries when none is named, in the order tried.
CLASSES = ("translational", "voss", "tnet", "helical", "skew_vhedron")
#: The designed types' nets (issue 14 item 4), tried only when named: their fits are slower and they
#: exist only near meshes of their type (notes/design4.md).
DESIGN_CLASSES = ("isogonal", "orthodiagonal", "linear_conjugate", "equimodular")
ALL_CLASSES = CLASSES + DESIGN_CLASSES
#: least_squares budgets of the isogonal fit (any data gives an exact net: a smaller budget costs distance,
#: not flexibility; about 1 s CPU per 100 evaluations on a 7x7 grid, measured)
ISOGONAL_FIT_EVALUATIONS = 400
ISOGONAL_START_EVALUATIONS = 300
#: The classes whose meshes have skew faces (the others are planar-faced: a nearer planar net near a skew
#: target is still planar).
SKEW_FACED = frozenset({"helical", "skew_vhedron"})

#: Largest grid (faces per side) on which the skew V-hedron candidate is fitted.  At a Voss net the class has
#: 3 / 4 / 3 skew directions beyond the four free corner vertices at 3x3 / 4x4 / 5x5 faces and none from 6x6 on
#: (benchmarks/skew_vhedra_counts.py, notes/skew5.md): on 17b's 6x6 grid its fit (118 s CPU) moved only the
#: corners (interior faces planar to 8e-13); on 17c / 23r it stayed at the Voss distance.  Larger grids record
#: the reason instead of paying for a candidate the counts say cannot be genuinely skew.
SKEW_VHEDRON_MAX_FACES = 5
#: Interior planarity (over the mean edge) below which a skew V-hedron counts as skew at its corners only.
CORNER_ONLY_PLANARITY = 1e-9


def faces_label(candidate) -> str:
    """'planar', 'skew', or 'skew corner faces only' (a skew V-hedron whose only skew faces are the four
    corner faces: a Voss net with free corner vertices, numeric.skew_vhedra.planarity)."""
    if candidate.name not in SKEW_FACED:
        return "planar"
    inner = getattr(candidate.fit, "skew_interior", None)
    return "skew corner faces only" if inner is not None and inner < CORNER_ONLY_PLANARITY else "skew"

#: The Voss fit of a round whose mesh has more than VOSS_FIT_FULL_VERTICES vertices stops after
#: VOSS_FIT_EVALUATIONS residual evaluations per run (scipy least_squares ``max_nfev``; smaller meshes keep
#: numeric.voss_refine's default).  Its Jacobian is exact since voss5 (complex step, one batched march:
#: 23r's Voss fit 54 -> ~8 s CPU, notes/voss5.md); before, by finite differences, one march of the whole
#: net per parameter (numeric.angle_mesh): measured (notes/iter4.md, CPU at load ~15) 0.4-1.4 s per
#: accepted step at 121-441 vertices, about 8 s at 585 (row 16b's 9 x 65 strip), and the uncapped
#: fit of 16b's second round ran 30 min of wall time (9 min CPU) without ending.  With the cap:
#: 23r's fit (441 vertices) 38 s CPU, distance to CC^2(M_0) 7.4e-2 (5 evaluations: 8.8e-2; the
#: translational net: 1.3e-1); rounds of 169 vertices and fewer (18b, 18c, 17b, 17c) end within
#: the cap or are not capped (18c: 6 evaluations per round either way).
VOSS_FIT_FULL_VERTICES = 100
#: Session 9 (notes/voss9.md): the cap was 20 from session 4 to 8, and every round above 100 vertices (rows 16b,
#: 16d, 23r, 17c round 2) stopped there far from a stationary point, its end point a draw of rounding (a relative
#: 1e-15 change of the Jacobian moved 23r's distance over 5.4e-2 .. 1.2e-1).  With the fit's edge barrier and
#: pulled angle start the fits converge (ftol; at most 466 evaluations per run, 16d) and capped runs are stable
#: too.  The cap chosen by measurement (notes/vcap9.md; class_fits.py --rows 16b,16d,17c,23r; relative move of
#: the route's Voss distance over 2 draws of 1e-15 Jacobian perturbations; Voss-fit evaluations per route):
#:   cap | 16b: voss (evals, move) | 16d: tnet 1.4209e-2 (Voss evals) | 17c: voss (evals) | 23r: voss (evals, move)
#:    60 | 2.0345e-2 (167, 2e-12)   | 120                              | 9.4342e-2 (55)    | 3.3976e-2 (240, 2e-13)
#:   100 | 2.0381e-2 (233, 9e-13)   | 200                              | same              | 3.4200e-2 (276, 6e-14)
#:   150 | 2.0482e-2 (287, 4e-12)   | 300                              | same              | 3.4240e-2 (215, 9e-14)
#:   600 | 2.0494e-2 (223, 5e-13)   | 466                              | same              | 3.4240e-2 (215, 9e-14)
#: (every row flexible, N 6 / 6 / 4 / 5 at every cap; 17c's rounds converge within 14 / 41 evaluations).  60 is
#: the smallest cap tried where every row is stable, no chosen distance is farther and no verdict or N changes.
#: Route CPU over the four rows (best of 4, load 2-10) 25.2 s at 600 -> 20.0 s at 60 (16d 7.6 -> 2.8; but 23r
#: 5.8 -> 6.5: both scalings then run to the cap).
VOSS_FIT_EVALUATIONS = 60
#: Whether the scored last round of a capped fit (fit_voss_net's ``reference=`` CC^r(M_0), the evaluated net
#: nearest it kept; above VOSS_FIT_FULL_VERTICES vertices) stops a run where its cost stalls with no nearer net
#: found meanwhile, and runs no second scaling after a run stopped so or stalled at the cap
#: (numeric.voss_refine's ``stop_stalled``: STOP_DROP, STALL_DROP, STALL_WINDOW).  True since session 10
#: (notes/voss10.md; the other rounds as in session 9: every run to its tolerances or the cap, and the second
#: scaling after the cap).  Measured, the route's Voss distance the same bits on every Table 1 row: 23r round 2
#: (441 vertices) its second run's end 3.529e-2 and nearest evaluated 3.552e-2 against the first run's 3.3976e-2,
#: the chosen net: 240 -> 180 evaluations; 16b round 2 (585) stops at its 39th evaluation instead of ftol at the
#: 47th (the route's net its 29th): 167 -> 159; 16d (165, one round, the T-net chosen) stops at its 27th, its
#: second run gone (its nearest evaluated 1.44568108691735e-2 against the first run's 1.44568108692617e-2,
#: both the 5th evaluation): 120 -> 27.  A run still descending at the cap keeps the second scaling
#: (perturb(t_net(4,6,seed=1), 0.02), class_fits.py --inputs: its second run the nearer, 5.006e-2 against
#: 1.187e-1).  An earlier round keeps every evaluation: its net is the next round's start, and on 23r round 1
#: (stalled at the cap, 4e-5) the second run's is the nearer to its own target (4.0886e-2 against 4.1059e-2);
#: without it 23r ends at 3.4147e-2, farther.
VOSS_STOP_STALLED = True


@dataclass(frozen=True)
class ClassCandidate:
    """One class tried: ``name``, ``distance`` / ``rms`` to CC^r(M_0) over its bbox diagonal (None when
    the fit does not exist), ``round_distances`` (each round's fit to its own subdivided mesh),
    ``evaluations``, ``cpu_seconds`` (time.process_time), ``note`` (why it was skipped), ``fit``, and
    ``lower_bound`` for a class deferred because a sound lower bound on its distance exceeds a nearer net's
    (:func:`_deferred`; None otherwise): not fitted (``distance`` None), or fitted later when the nearer nets
    failed to certify (:func:`_fitted_late`: ``distance`` set, the bound kept and ``note`` saying so)."""

    name: str
    distance: Optional[float]
    rms: Optional[float]
    round_distances: tuple
    evaluations: int
    cpu_seconds: float
    note: str = ""
    fit: object = None
    lower_bound: Optional[float] = None

    def to_dict(self) -> dict:
        out = dict(name=self.name, distance=self.distance, rms=self.rms, round_distances=list(self.round_distances),
                   evaluations=self.evaluations, cpu_seconds=self.cpu_seconds, note=self.note)
        return out if self.lower_bound is None else dict(out, lower_bound=self.lower_bound)


@dataclass(frozen=True)
class ClassRefinement:
    """The solver record of :func:`class_refinement`: the chosen candidate (None: no class fits) and all."""

    chosen: Optional[ClassCandidate]
    candidates: tuple

    @property
    def success(self) -> bool:
        return self.chosen is not None

    def summary(self) -> str:
        parts = [f"{c.name}: " + (f"distance {c.distance:.1e}" if c.distance is not None else c.note)
                 for c in self.candidates]
        head = f"refined in the class {self.chosen.name}" if self.chosen else "no flexible class fits"
        return head + " (" + "; ".join(parts) + ")"


def aligned_distance(X, T) -> tuple:
    """``(max, rms)`` vertex distance of ``X`` (nV, 3) from ``T`` after the best proper rigid motion of
    ``X`` onto ``T`` (Kabsch), over ``T``'s bounding-box diagonal."""
    X, T = np.asarray(X, dtype=np.float64), np.asarray(T, dtype=np.float64)
    a0, b0 = X.mean(0), T.mean(0)
    U, _, Vt = np.linalg.svd((X - a0).T @ (T - b0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    A = (X - a0) @ (Vt.T @ D @ U.T).T + b0
    d = np.linalg.norm(A - T, axis=1) / float(np.linalg.norm(T.max(0) - T.min(0)))
    return float(d.max()), float(np.sqrt(np.mean(d ** 2)))


def _translational(seq, rounds, reference, target):
    from numeric.translational_refine import fit_translational_net
    fit = fit_translational_net(target.V, target.grid_shape)
    return fit, (fit.distance,), fit.evaluations


def _tnet(seq, rounds, reference, target):
    from numeric.tnet_refine import fit_axial_tnet_grid
    fit = fit_axial_tnet_grid(target.V, target.grid_shape)
    return fit, (fit.distance,), fit.evaluations


def _helical(seq, rounds, reference, target):
    from numeric.helical_refine import fit_helical_lattice
    fit = fit_helical_lattice(target.V, target.grid_shape)
    return fit, (fit.distance,), fit.evaluations


def _skew_vhedron(seq, rounds, reference, target, earlier=None):
    """From the Voss candidate's net when one was fitted (a member with planar faces), else from the
    per-round Voss fit made here."""
    from numeric.skew_vhedra import fit_skew_vhedron
    faces = tuple(int(k) - 1 for k in target.grid_shape)
    if max(faces) > SKEW_VHEDRON_MAX_FACES:
        raise MeshError(f"skew V-hedron not fitted on {faces[0]} x {faces[1]} faces: beyond "
                        f"{SKEW_VHEDRON_MAX_FACES} x {SKEW_VHEDRON_MAX_FACES} the class has no skew direction at a Voss net "
                        "beyond its free corner vertices (benchmarks/skew_vhedra_counts.py)")
    voss = (earlier or {}).get("voss")
    if voss is not None and voss.fit is not None:
        start, ev0 = voss.fit.positions, 0
    else:
        vfit, _, ev0 = _voss(seq, rounds, reference, target)
        start = vfit.positions
    fit = fit_skew_vhedron(target.V, target.grid_shape, start=start)    # budget: numeric.skew_vhedra.FIT_BUDGET
    return fit, (fit.distance,), fit.evaluations + ev0


def _per_round(fit_net, scored=False):
    """A fitter that subdivides and fits ``fit_net(X, grid_shape)`` once per round (the next round
    subdivides the fitted net); ``rounds == 0`` fits the mesh itself (:func:`class_fit`).  ``scored``: the last
    round's fit is also given ``reference=`` the route's target (numeric.voss_refine.fit_voss_net keeps the
    evaluated net nearest to it as an alternative).  ``target`` is the route's CC^rounds(M_0)
    (:func:`class_refinement`): with one round it is the first round's mesh itself, not subdivided again."""
    def fitter(seq, rounds, reference, target):
        from numeric.subdivision import catmull_clark
        X, F, gs = np.asarray(seq.positions[reference], dtype=np.float64), np.asarray(seq.faces), seq.grid_shape
        if int(rounds) == 0:
            fit = fit_net(X, gs, reference=X) if scored else fit_net(X, gs)
            return fit, (fit.distance,), fit.evaluations
        fits = []
        for r in range(int(rounds)):
            if r == 0 and int(rounds) == 1:                     # CC^1(M_0) is the route's target, subdivided
                X, gs = np.array(target.V), target.grid_shape   # once already (the same bytes; 0.8 ms)
            else:
                sub = catmull_clark(F, X.shape[0], grid_shape=gs)
                X, F, gs = np.asarray(sub.S @ X), np.asarray(sub.F), sub.grid_shape
            last = scored and r == int(rounds) - 1
            fits.append(fit_net(X, gs, reference=target.V) if last else fit_net(X, gs))
            X = fits[-1].positions
        # the last round's other runs (numeric.voss_refine's two scalings) measured against CC^r(M_0) too:
        # nearest to its own target is not always nearest to CC^r(M_0) (row 17c: 9.5e-2 against 1.0e-1)
        last = min((fits[-1],) + tuple(getattr(fits[-1], "alternatives", ())),
                   key=lambda f: aligned_distance(f.positions, target.V)[0])
        return last, tuple(f.distance for f in fits[:-1]) + (last.distance,), sum(f.evaluations for f in fits)
    return fitter


def _voss_fit(X, gs, reference=None):
    """One round's Voss fit: capped above VOSS_FIT_FULL_VERTICES, and then, in the scored last round
    (``reference`` given), its runs stopped at a stall (VOSS_STOP_STALLED)."""
    from numeric.voss_refine import fit_voss_net
    if X.shape[0] <= VOSS_FIT_FULL_VERTICES:
        return fit_voss_net(X, gs, reference=reference)
    return fit_voss_net(X, gs, reference=reference, max_evaluations=VOSS_FIT_EVALUATIONS,
                        stop_stalled=VOSS_STOP_STALLED and reference is not None)


def _isogonal_fit(X, gs):
    from numeric.design.isonet import fit_isogonal_net
    return fit_isogonal_net(X, gs, max_evaluations=ISOGONAL_FIT_EVALUATIONS,
                            start_evaluations=ISOGONAL_START_EVALUATIONS)


def _type_net_fit(type_name):
    def fit(X, gs):
        from numeric.design.nets import fit_type_net
        return fit_type_net(X, gs, type_name)
    return fit


_voss = _per_round(_voss_fit, scored=True)
_FITTERS = {"translational": _translational, "voss": _voss, "tnet": _tnet, "helical": _helical,
            "skew_vhedron": _skew_vhedron,
            "isogonal": _per_round(_isogonal_fit),
            "orthodiagonal": _per_round(_type_net_fit("orthodiagonal")),
            "linear_conjugate": _per_round(_type_net_fit("linear_conjugate")),
            "equimodular": _per_round(_type_net_fit("equimodular"))}


#: Sound lower bounds on a class's distance to the target, whatever net its fit finds: name -> (module,
#: function(target (nV, 3), grid_shape) -> bound over the target's bbox diagonal, after any rigid motion).
#: Measured (notes/fits9.md): the helical bound exceeds the Voss net's distance on Table 1's 18b, 18c and on
#: the 7 other inputs of benchmarks/class_fits.py, never on 16b, 16d, 17b, 17c, 23r.  The T-net bounds measured
#: there (planarity, notes/tfit8.md; homothety of the rows) were too weak to keep; on 17b a T-net nearer than the
#: Voss net exists (notes/small10.md), so no T-net bound can get there.  The translational bound (notes/small10.md)
#: exceeds the nearest net's distance on 18b, 18c, 23r and 5 of the 7 other inputs.  The classes with a bound are
#: fitted after those without (:func:`_fit_and_certify`), so that a nearer net is known when their turn comes.
_LOWER_BOUNDS = {"helical": ("numeric.helical_refine", "helical_distance_lower_bound"),
                 "translational": ("numeric.translational_refine", "translational_distance_lower_bound")}


def _deferred(name, target, earlier):
    """The record of class ``name`` left unfitted (for now) -- its lower bound beyond the distance of a
    candidate fitted before it, so that it cannot be nearer than that one -- or None (no bound, no such
    candidate, or the bound not beyond).  :func:`_fit_and_certify` fits it after all when the certification
    reaches its bound."""
    near = [c for c in earlier.values() if c.distance is not None]
    if name not in _LOWER_BOUNDS or not near:
        return None
    from importlib import import_module
    c0 = time.process_time()
    module, function = _LOWER_BOUNDS[name]
    try:
        bound = float(getattr(import_module(module), function)(target.V, target.grid_shape))
    except MeshError:
        return None
    nearest = min(near, key=lambda c: c.distance)
    if not bound > nearest.distance:
        return None
    return ClassCandidate(name, None, None, (), 0, time.process_time() - c0,
                          f"not fitted: every {name} net is at least {bound:.1e} away ({module}.{function}), "
                          f"farther than the {nearest.name} net ({nearest.distance:.1e})", lower_bound=bound)


def _fitted_late(deferral, cand) -> ClassCandidate:
    """``cand``, the fit of a class :func:`_deferred` left out and fitted after all (the certification reached
    its bound), with the deferral kept in its record: the bound and a note (its CPU the bound's and the fit's)."""
    why = (f"fitted late: deferred by its lower bound {deferral.lower_bound:.1e}, fitted when the nearer "
           "nets failed to certify")
    return replace(cand, lower_bound=deferral.lower_bound, cpu_seconds=deferral.cpu_seconds + cand.cpu_seconds,
                   note=f"{cand.note}; {why}" if cand.note else why)


#: Fitters that start from an earlier candidate's fit (name -> ClassCandidate of the classes fitted before).
_STARTS_FROM_EARLIER = frozenset({"skew_vhedron"})


def _candidate(name, seq, rounds, reference, target, progress, earlier=None) -> ClassCandidate:
    c0 = time.process_time()
    try:
        extra = (earlier,) if name in _STARTS_FROM_EARLIER else ()
        fit, per_round, evals = _FITTERS[name](seq, rounds, reference, target, *extra)
    except MeshError as exc:
        return ClassCandidate(name, None, None, (), 0, time.process_time() - c0, str(exc))
    dmax, drms = aligned_distance(fit.positions, target.V)
    cand = ClassCandidate(name, dmax, drms, per_round, int(evals), time.process_time() - c0, "", fit)
    if progress is not None and hasattr(progress, "say"):
        progress.say(f"class fit {name}: distance {dmax:.1e} of the bbox diagonal from "
                     + (f"CC^{rounds}(M_0)" if rounds else "the given mesh"))
    return cand


def class_refinement(seq, rounds: int = 1, options: PipelineOptions = PIPELINE_OPTIONS, *,
                     classes=CLASSES, reference: int = 0, n_positions: Optional[int] = None,
                     progress=None) -> CertifiedRun:
    """Refine ``seq``'s position ``reference`` by ``rounds`` rounds of Catmull-Clark in a flexible class
    (module docstring): the nearest candidate's exact flexion (N positions, default the sequence's N,
    position 0 the fitted mesh) certified in the loop with the fitted mesh held.  ``solver`` of the
    result: a :class:`ClassRefinement`; ``pipeline`` None when no class fits (nothing claimed)."""
    if int(rounds) < 1:
        raise MeshError(f"rounds must be at least 1, got {rounds}")
    if seq.grid_shape is None:
        raise MeshError("a refinement in a flexible class needs a regular grid (grid_shape)")
    if not 0 <= int(reference) < seq.n_positions:
        raise MeshError(f"reference must lie in 0..{seq.n_positions - 1}, got {reference}")
    unknown = [c for c in classes if c not in _FITTERS]
    if unknown or not classes:
        raise MeshError(f"classes must be among {', '.join(ALL_CLASSES)}, got {', '.join(unknown) or 'none'}")
    n = int(seq.n_positions if n_positions is None else n_positions)
    if n < 2:
        raise MeshError(f"n_positions must be at least 2, got {n}")
    t0 = time.perf_counter()
    target = subdivided_reference(seq, rounds, reference)
    return _fit_and_certify(seq, rounds, reference, target, classes, n, options, progress, t0,
                            f"CC^{rounds}(M_0)")


def class_fit(mesh, classes=CLASSES, n_positions: int = 8, options: PipelineOptions = PIPELINE_OPTIONS, *,
              progress=None) -> CertifiedRun:
    """The nearest mesh of a flexible class to the given grid mesh ``mesh`` (a numeric.QuadMesh: no
    subdivision; paper 4.3.3's closeness to a reference surface, met inside a class), its exact flexion
    (``n_positions``, position 0 the fitted mesh) certified in the loop with it held, as
    :func:`class_refinement` (same candidates, distances over ``mesh``'s bbox diagonal)."""
    from numeric import MeshSequence
    if mesh.grid_shape is None:
        raise MeshError("a class fit needs a regular grid (grid_shape)")
    unknown = [c for c in classes if c not in _FITTERS]
    if unknown or not classes:
        raise MeshError(f"classes must be among {', '.join(CLASSES)}, got {', '.join(unknown) or 'none'}")
    if int(n_positions) < 2:
        raise MeshError(f"n_positions must be at least 2, got {n_positions}")
    seq = MeshSequence(np.asarray(mesh.V, dtype=np.float64)[None], mesh.F, mesh.grid_shape)
    return _fit_and_certify(seq, 0, 0, mesh, classes, int(n_positions), options, progress, time.perf_counter(),
                            "the given mesh")


def _fit_and_certify(seq, rounds, reference, target, classes, n, options, progress, t0, what):
    """Every class fitted to ``target``; the nearest whose exact flexion certifies flexible (a flexion that
    degenerates, or a verdict short of flexible, passes to the next class: row 23r's nearest net, a Voss net
    once its fit is bounded, has faces meeting at position 0 and is inconclusive); none flexible: the
    nearest's verdict.  A class with a sound lower bound on its distance (:data:`_LOWER_BOUNDS`) beyond a
    candidate fitted before it is fitted only when the certification reaches that bound (the candidates
    nearer than it all failed): it could not be chosen otherwise, so the chosen class, its distance, N and
    verdict are those of fitting every class (:func:`_deferred`)."""
    earlier, deferred = {}, {}
    for c in sorted(classes, key=lambda c: c in _LOWER_BOUNDS):      # those with a bound last (the order kept)
        got = _deferred(c, target, earlier)
        if got is not None:
            deferred[c] = got
            if progress is not None and hasattr(progress, "say"):
                progress.say(f"class fit {c}: {got.note}")
            continue
        earlier[c] = _candidate(c, seq, rounds, reference, target, progress, earlier)
    fitted = [earlier[c] for c in classes if c in earlier and earlier[c].distance is not None]
    if not fitted:
        cands = tuple(earlier[c] for c in classes)
        return CertifiedRun(ClassRefinement(None, cands), None, (f"no flexible class fits {what}",))
    solve = StageTime(time.perf_counter() - t0, int(sum(c.evaluations for c in earlier.values())), int(rounds))
    failed, first, tried, found = [], None, set(), False
    while not found:                                            # nearest first (ties: the classes' order)
        left = sorted((earlier[c] for c in classes if c in earlier and earlier[c].distance is not None
                       and c not in tried), key=lambda c: c.distance)
        late = [c for c in classes if c in deferred and (not left or deferred[c].lower_bound <= left[0].distance)]
        if late:                                                # a bound reached: fit that class first
            for c in late:
                earlier[c] = _fitted_late(deferred.pop(c), _candidate(c, seq, rounds, reference, target,
                                                                      progress, earlier))
            continue
        if not left:
            break
        best = left[0]
        tried.add(best.name)
        try:                                                    # a flexion that degenerates, or a verdict
            out, notes = _certified_with_count(best.fit, n, options, solve, progress)   # short of flexible,
        except MeshError as exc:                                # passes to the next class
            failed.append(f"{best.name} net at distance {best.distance:.1e}: its flexion degenerates ({exc})")
            continue
        if first is None:
            first = (best, out, notes)
        found = out.verdict == "flexible"
        if not found:
            failed.append(f"{best.name} net at distance {best.distance:.1e}: {out.verdict} at N = "
                          f"{out.n_positions}; the next class is tried")
    cands = tuple(earlier[c] if c in earlier else deferred[c] for c in classes)
    if not found:
        if first is None:
            return CertifiedRun(ClassRefinement(None, cands), None, tuple(failed))
        best, out, notes = first                                # none flexible: the nearest's verdict
    note = (f"{'refined' if rounds else 'fitted'} in the class {best.name}: the nearest of " + ", ".join(
        f"{c.name} ({c.distance:.1e})" if c.distance is not None else f"{c.name} (not fitted: at least "
        f"{c.lower_bound:.1e})" if c.lower_bound is not None else f"{c.name} (no fit: {c.note})"
        for c in cands) + f" to {what}, as distances over its bbox diagonal")
    return CertifiedRun(ClassRefinement(best, cands), out, (note, *failed, *notes))


def _certified_with_count(fit, n, options, solve, progress):
    """:func:`_certified` at N = ``n``, and again at Theorem 3.2's count when inconclusive short of
    positions (:func:`_count_asked`): ``(result, notes)``."""
    out = _certified(fit, n, options, solve, progress)
    n_more = _count_asked(out, options)
    notes = []
    if n_more:
        try:
            more = _certified(fit, n_more, options, solve, progress)
        except MeshError as exc:
            notes.append(f"inconclusive with the exact flexion at N = {n}; Theorem 3.2's count N = {n_more} "
                         f"not reached: the flexion degenerates ({exc})")
        else:
            notes.append(f"inconclusive with the exact flexion at N = {n}: Theorem 3.2's count N = {n_more} "
                         f"asked of the same flexion: {more.verdict}")
            if more.verdict == "flexible" or out.verdict != "flexible":
                out = more
    return out, notes


def _certified(fit, n, options, solve, progress):
    """The fitted mesh's exact flexion at N = ``n`` through the certified loop, the fitted mesh held
    (more positions, where the loop asks for them, come from the same flexion)."""
    exact = fit.flexion(n)
    out = certified_sequence(exact, replace(options, free_base=False, free_shape=False), reference=0,
                             base=exact.positions[0], producer=lambda k: fit.flexion(int(k)),
                             solve=solve, progress=progress)
    return replace(out, meta={**out.meta, "base_label": REFINED_BASE})


def _count_asked(out, options) -> int:
    """Positions to ask of the exact flexion when the certificate of ``out`` is inconclusive (not rigid)
    with fewer positions than Theorem 3.2 counts for its certified order (any samples; capped at
    ``options.max_positions``): the certificate lets Theorem 3.2 decide a submesh whose defect is below
    tol over a short stretch only when the premises hold.  0 when nothing more is to be asked."""
    cert = out.certificate
    if cert is None or cert.verdict != "inconclusive" or not cert.submeshes:
        return 0
    from algebra.theorem32 import samples_required
    order = int(cert.theorem_3_2.get("order", 0) or 0)
    need = min(samples_required(cert.faces, order, generic=False).N, int(options.max_positions))
    return need if need > cert.n_positions else 0


def class_refinement_any_position(seq, rounds: int = 1, options: PipelineOptions = PIPELINE_OPTIONS, *,
                                  classes=CLASSES, reference: int = 0, n_positions: Optional[int] = None,
                                  progress=None) -> CertifiedRun:
    """:func:`class_refinement` of position ``reference``; when no class gives a certified run there, the
    other positions of ``seq`` (the same mesh flexed) in turn, nearest index first, the notes saying
    which one was refined.  Measured (notes/design3.md): designed Voss 3x3 nets whose reference position
    has folds near 150 degrees have no Voss net near its refinement, while other positions do.  This is
    what ``qmm refine --in-class`` runs (and ``--voss``, its alias for ``--in-class voss``)."""
    if not 0 <= int(reference) < seq.n_positions:
        raise MeshError(f"reference must lie in 0..{seq.n_positions - 1}, got {reference}")
    n = int(seq.n_positions if n_positions is None else n_positions)
    order = [int(reference)] + sorted((k for k in range(seq.n_positions) if k != int(reference)),
                                      key=lambda k: (abs(k - int(reference)), k))
    first = None
    for ref in order:
        run = class_refinement(seq, rounds, options, classes=classes, reference=ref, n_positions=n, progress=progress)
        if run.success:
            if ref == int(reference):
                return run
            why = first.solver.summary() if hasattr(first.solver, "summary") else "; ".join(first.notes)
            return replace(run, notes=run.notes + (f"position {ref} of the input refined (at position "
                                                   f"{int(reference)}: {why})",))
        first = first or run
        if progress is not None and hasattr(progress, "say") and ref != order[-1]:
            progress.say(f"position {ref}: {'; '.join(run.notes)}; trying another position")
    return first
