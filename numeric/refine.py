"""The coarse-to-fine pipeline (paper section 4.2): refine a sequence and restore isometry.

"A sequence of mutually isometric small meshes undergoes Catmull-Clark
subdivision and is again optimized for being isometric.  After two rounds, we
get a sequence of finer meshes" (4.2, Figs. 16-18, 20; Table 1 rows 16b, 16d,
17b-c, 18b-c, 20b, 23r).  :func:`refine_sequence` runs ``rounds`` rounds of

1. Catmull-Clark subdivision of every position *and* of its velocities and
   accelerations by the same sparse map ``S`` (:mod:`numeric.subdivision`;
   ``S`` is linear, so the subdivided derivatives are those of the subdivided
   flexion) -- the sequence is no longer isometric;
2. re-optimisation of all positions, all derivatives (and, with
   ``planar=True``, face normals) for

       sum_{k != r} E_iso(M_r, M_k) + sum_k E_flex,k(M_k) [+ sum_k E_geom(M_k)]   (21)

   with the weights of Table 1 (``lambda_len = lambda_vol = lambda_fl,1 =
   lambda_fl,2 = lambda_fix = 1``; row 16d also ``lambda_pl = lambda_n,1 =
   1``), every mesh free, by Levenberg-Marquardt (numeric.lm; the
   multifrontal sparse Cholesky of numeric.sparse.linsolve above 16 vertices), in
   the stages of numeric.flexion's staged strategy: (1) the positions (and
   normals) alone until ``E_max <= goal_margin * tol``, (2) the derivatives
   of the fixed positions (at most numeric.flexion.DERIVATIVE_ITERATIONS =
   10 iterations, started from the *subdivided* derivatives rescaled so that
   c_fl,norm (17) holds, :func:`numeric.flexion.normalised_derivatives`),
   (3) everything jointly, at most ``iterations`` (Table 1: 10) iterations,
   stopping at ``E_max <= goal_margin * tol`` with every ``|c_fl,m|`` (15)
   at most ``FLEX_GOAL``; (4) only if (3) left E_max above its goal, the
   positions alone again.  If (3)-(4) end above the goal, the isometric
   positions of (1) are returned with the derivatives of (2)
   (``meta["fallback"]`` of the flexion result; measured on row 17b).  Every
   stage rejects steps that shrink a vertex pair of a face below
   numeric.flexion.ADMISSIBLE_FRACTION of its length at the start of the
   round and stops when it stalls; LM takes the faster damping decrease
   (:data:`REFINE_OPTIONS`).
   Measured: optimising everything jointly from the subdivided sequence
   (E_max 0.1 .. 0.7 after subdivision) lets faces collapse -- a degenerate
   sequence is trivially isometric -- on a Miura-ori 2x2, a vertex star of 6
   quads and rows 17c, 18b, 20b of Table 1; (1) first does not.

   Why a round needs more than the paper's 10 iterations
   (benchmarks/RESULTS.md "table1"): (1) takes 3-5 iterations (quadratic
   convergence from E_max 0.1-0.7 to the target), (3) its 10 (the flex goal
   is never met: the refined meshes are not infinitesimally flexible at
   isometry, certified rigid), and (4) 0-4 of linear convergence back to the
   target (the solution sets are singular).  Before the fitted start, (2)
   took 10 LM iterations that never converged and (4) up to 47 (row 17b).

The joint stage on a first-order rigid mesh (``rigid_stop=True``, off by
default).  Stage (3)'s goal asks every ``|c_fl,m| <= FLEX_GOAL``, an
infinitesimal flexion of every position; where stage (1) reached ``E_max <=
goal_margin * tol`` and every position it returned is *proved* first-order
rigid (numeric.infinitesimal.first_order_rigidity: the 7th smallest singular
value of (13) above a stated rounding bound), the round stops there: the
positions of (1) with the fitted derivatives, no stage (3) or (4), and the
round reports ``stopped = "first-order rigid: ..."`` (its joint stage
"stopped: first-order rigid after 0 iterations"); the flex goal is *not*
reached, and the round says so (``max_fl`` gives the |c_fl| left).  Where a
position is not proved rigid the solve goes on exactly as without
the option (stage (1) runs once: the test sits in numeric.sequence.solve
after it, loop8).  What this does and does not prove:
no non-trivial infinitesimal flexion at the positions of (1) -- stage (3)
also moves the positions (0.2-0.4 mean edge lengths on row 20b), and the
rigid meshes of 20b have sigma_7 of only 4e-7 .. 6e-5 (mean edge length 1),
so the proof does not show that (3) could never reach its goal; measured on
20b (notes/r20b7.md): (3) with 100 iterations gets round 1 to |c_fl| 8e-6
(still falling slowly) and stalls in round 2 at |c_fl| 6e-4 (F 3.8e-6 after
47 iterations).  Row 20b with the stop: 10 LM iterations (5 + 5), E_max
8.0e-5 before and 1.9e-5 after the polish (without: 34 iterations, 9.1e-5,
2.9e-5; paper 1.2e-4); on other vertex stars the E_max after the polish is
better or worse (3.3e-6 against 1.2e-5, 1.1e-5 against 3.9e-6), inside the
target always.

The input need not be exactly isometric: its E_max is reported
(``start_metrics``) and a warning is recorded when it exceeds ``tol``; it is
refined all the same.  When the input has no derivatives they are initialised
on the coarse input (numeric.scenarios.initial_derivatives, cheap there) and
subdivided with the positions.  Before anything runs, numeric.memory's
estimate of the rounds is checked against the available memory (refusal with
the estimate: :class:`MeshError`).

Success (``RefineResult.success``) of a round and of the whole: ``E_max <=
tol`` after the round, the positions not all congruent to ``M_r``
(``MIN_MOTION``) and no face collapsed (``MIN_PAIR_LENGTH``), exactly the
tests of numeric.flexion.  The pipeline stops at the first round that fails;
``sequence`` is then None (the caller never writes a sequence that is not
isometric) and ``positions`` holds what was reached.

Units: every round is solved with the mesh scaled to mean edge length 1
(numeric.scenarios.mesh_scale), results are returned in input units.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np

from .energies import Weights
from .errors import MeshError
from .flexion import FLEXION_OPTIONS, _solve_sequence
from .lm import LMOptions
from .memory import check_memory, estimate_refine_memory
from .mesh import MeshSequence
from .metrics import IsometryMetrics, isometry_metrics
from .scenarios import initial_derivatives, mesh_scale
from .sparse.heap import retained_heap
from .subdivision import catmull_clark

__all__ = ["RefineRound", "RefineResult", "refine_sequence", "REFINE_ITERATIONS", "REFINE_TOL"]

#: LM stops a round as soon as ``E_max <= REFINE_GOAL_MARGIN * tol``: at the
#: target (Table 1's E_max of the row in benchmarks/table1.py); the 1 % keeps
#: the final test, made in input units, clear of rounding.  (numeric.flexion's
#: margin 0.25 made the last factor 4 cost up to 20 more iterations of linear
#: convergence, benchmarks/RESULTS.md "table1".)
REFINE_GOAL_MARGIN = 0.99

#: LM options of a round: numeric.flexion's, with the faster damping decrease
#: (numeric.lm ``fast_decrease``; measured: row 16d 92 -> 33 iterations, the
#: other refined rows within +-2).
REFINE_OPTIONS = replace(FLEXION_OPTIONS, fast_decrease=True)

#: Rescale the subdivided derivatives so that c_fl,norm (17) holds before a round.
NORMALISE_DERIVATIVES = True

#: How a round starts its derivatives (numeric.sequence.options.SequenceOptions
#: ``derivative_start``) and the LM iterations of stage (2) after that start:
#: the subdivided derivatives fitted to the positions of stage (1) by linear
#: least squares (numeric.sequence.start.fitted_derivatives), no LM stage (2).
#: Measured (benchmarks/table1.py rows, one round each, CPU time; before: the
#: subdivided derivatives rescaled to (17) and 10 LM iterations of stage (2)):
#: 17b 71 -> 18 iterations (0.62 -> 0.28 s), 17c 27 -> 19 (1.95 -> 1.19 s),
#: 18b 29 -> 17, 18c 29 -> 21 (1.50 -> 1.37 s), 20b 25 -> 15; E_max at the
#: same targets.  Stage (2) never converged in its 10 iterations (the
#: subdivided derivatives do not fit the moved positions: F 165 .. 5033 at
#: its start) and the joint stage then had to repair them.
ROUND_DERIVATIVE_START = "fitted"
ROUND_DERIVATIVE_ITERATIONS = 0

#: Joint iterations per round (Table 1 reports 10 for every refined row).
REFINE_ITERATIONS = 10

#: Default largest accepted E_max after refinement: Table 1's refined rows
#: reach 4.4e-5 .. 1.3e-4 (16b, 16d, 17b-c, 18b-c, 20b, 23r).
REFINE_TOL = 1e-4


@dataclass(frozen=True)
class RoundOptions:
    """The options every round of :func:`refine_sequence` shares (its
    arguments after validation; see there): the reference position, the
    derivative order, the fixed face, the weights of (21), ``planar``, the
    accepted E_max ``tol``, the joint ``iterations``, the LM options ``lm``,
    ``goal_margin`` and the progress ``callback``."""

    reference: int
    order: int
    fixed_face: int
    weights: Weights
    planar: bool
    tol: float
    iterations: int
    lm: LMOptions
    goal_margin: float
    callback: Optional[Callable[[int, int, str], None]] = None
    rigid_stop: bool = False


@dataclass(frozen=True)
class RefineRound:
    """One round: subdivision level ``level`` (1 = after the first round).

    start_metrics : E_2 / E_max right after subdivision (before optimising);
    metrics : after optimising; iterations : LM iterations of all stages;
    stages : one-line LM reports; max_fl : largest ``|c_fl,m|`` (15) at the
    returned positions and derivatives (scaled units); planarity : largest
    face planarity (Table 2 measure) over all positions, when ``planar``;
    stopped : '' or why the round stopped before its joint stage reached its
    goal (``rigid_stop``: "first-order rigid: ..."; the goal is not reached).
    """

    level: int
    n_vertices: int
    n_faces: int
    n_positions: int
    start_metrics: IsometryMetrics
    metrics: IsometryMetrics
    iterations: int
    time: float
    success: bool
    reason: str
    stages: tuple
    max_fl: tuple
    motion: float
    planarity: Optional[float] = None
    stopped: str = ""

    def summary(self) -> str:
        verdict = "ok" if self.success else "FAILED: " + self.reason
        return (f"round {self.level}: {self.n_vertices} vertices, {self.n_faces} faces, "
                f"{self.n_positions} positions: E_max {self.start_metrics.emax:.2e} -> "
                f"{self.metrics.emax:.2e}, E_2 {self.metrics.e2:.2e}, {self.iterations} iterations, "
                f"{self.time:.2f} s, {verdict}" + (f"; stopped: {self.stopped}" if self.stopped else ""))


@dataclass(frozen=True)
class RefineResult:
    """What :func:`refine_sequence` reached.

    sequence : the refined MeshSequence (input units, with velocities and
        accelerations when ``order >= 1``/``2``), None unless ``success``.
    positions : (N, nV', 3) the positions of the last round run, valid or not.
    start_metrics : E_2 / E_max of the input; warnings : e.g. the input was
        not isometric to ``tol``.
    rounds : one RefineRound per round run (fewer than asked when one failed).
    """

    sequence: Optional[MeshSequence]
    positions: np.ndarray
    faces: np.ndarray
    start_metrics: IsometryMetrics
    rounds: tuple
    reference: int
    tol: float
    success: bool
    time: float
    warnings: tuple = ()
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def metrics(self) -> IsometryMetrics:
        return self.rounds[-1].metrics if self.rounds else self.start_metrics

    @property
    def iterations(self) -> int:
        return int(sum(r.iterations for r in self.rounds))

    @property
    def reason(self) -> str:
        bad = [r for r in self.rounds if not r.success]
        return bad[0].reason if bad else ""

    def summary(self) -> str:
        verdict = "ok" if self.success else "FAILED: " + self.reason
        return (f"refine: {len(self.rounds)} round(s), {self.positions.shape[1]} vertices, "
                f"{self.positions.shape[0]} positions, {self.iterations} iterations, "
                f"E_2 {self.metrics.e2:.2e}, E_max {self.metrics.emax:.2e} "
                f"(input {self.start_metrics.emax:.2e}), {self.time:.2f} s, {verdict}")


def refine_sequence(seq: MeshSequence, rounds: int = 1, *, reference: int = 0, order: int = 2,
                    fixed_face: int = 0, weights: Weights = Weights(), planar: bool = False,
                    tol: float = REFINE_TOL, iterations: int = REFINE_ITERATIONS,
                    options: LMOptions = REFINE_OPTIONS,
                    goal_margin: float = REFINE_GOAL_MARGIN, memory_limit: Optional[int] = None,
                    callback: Optional[Callable[[int, int, str], None]] = None,
                    rigid_stop: bool = False) -> RefineResult:
    """Refine a sequence ``rounds`` times, restoring isometry after each (4.2).

    Parameters
    ----------
    seq : MeshSequence, N >= 2 positions (one mesh, manifold quads; boundary
        and irregular vertices allowed), velocities / accelerations optional.
    rounds : int >= 1.
    reference : the position playing M_0 in the E_iso terms (default 0).
    order : 0, 1 or 2: derivatives optimised with the positions (Table 1: 2).
    weights : the lambdas of (21) (default: Table 1's); with ``planar=True``
        the face normals of (20) are variables too and ``lambda_pl``,
        ``lambda_n,1`` default to 1 if given as 0 (row 16d).
    tol : largest accepted E_max after every round (default REFINE_TOL).
    iterations : joint LM iterations per round (Table 1: 10).
    options : LM options of the stages (:data:`REFINE_OPTIONS`).
    goal_margin : every stage stops at ``E_max <= goal_margin * tol``
        (:data:`REFINE_GOAL_MARGIN`: at the target).
    memory_limit : bytes (default: MemAvailable).
    callback : progress ``(k, n, note)``; called with LM's iterations.
    rigid_stop : stop a round after stage (1) where its positions are proved
        first-order rigid (module docstring; off by default: the stopping
        rule of the paper's method is then unchanged).

    Returns a :class:`RefineResult`; raises :class:`MeshError` for bad input
    and for rounds that would exceed memory (the message gives the estimate).
    """
    t0 = time.perf_counter()
    if not isinstance(seq, MeshSequence):
        raise MeshError(f"refine needs a MeshSequence, got {type(seq).__name__}")
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 1:
        raise MeshError(f"rounds must be an integer >= 1, got {rounds!r}")
    if seq.n_positions < 2:
        raise MeshError("refine needs a sequence of at least 2 positions (a flexion), got 1")
    if not -seq.n_positions <= reference < seq.n_positions:
        raise MeshError(f"reference position {reference} outside 0..{seq.n_positions - 1}")
    reference %= seq.n_positions
    if order not in (0, 1, 2):
        raise MeshError(f"order must be 0, 1 or 2, got {order}")
    if not (np.isfinite(tol) and tol > 0):
        raise MeshError(f"tol must be a positive number, got {tol}")
    if int(iterations) < 1:
        raise MeshError(f"iterations must be at least 1, got {iterations}")
    if planar and (weights.pl == 0 or weights.n1 == 0):
        weights = weights.but(pl=weights.pl or 1.0, n1=weights.n1 or 1.0)
    est = estimate_refine_memory(seq.faces, seq.n_vertices, int(rounds), seq.n_positions,
                                 flexion_order=order)
    check_memory(est, available=memory_limit)

    P = np.array(seq.positions, dtype=np.float64)
    F, gs = seq.faces, seq.grid_shape
    start = isometry_metrics(P, F, reference=reference)
    warnings = []
    if start.emax > tol:
        warnings.append(f"input positions are not isometric to tol: starting E_max {start.emax:.2e} "
                        f"> {tol:.0e} (refining anyway)")
    D1 = D2 = None
    if order >= 1:
        if seq.velocities is not None and (order == 1 or seq.accelerations is not None):
            D1 = np.array(seq.velocities, dtype=np.float64)
            D2 = np.array(seq.accelerations, dtype=np.float64) if order == 2 else None
        else:       # initialise on the coarse input (scaled units), then subdivide
            s = mesh_scale(P[reference], F)
            d1, d2 = initial_derivatives(P / s, F, order, fixed_face, weights)
            D1, D2 = d1 * s, (d2 * s if order == 2 else None)
    round_options = RoundOptions(reference=reference, order=order, fixed_face=fixed_face,
                                 weights=weights, planar=planar, tol=float(tol),
                                 iterations=int(iterations), lm=options, goal_margin=goal_margin,
                                 callback=callback, rigid_stop=bool(rigid_stop))
    done = []
    ok = True
    for level in range(1, int(rounds) + 1):
        tr = time.perf_counter()
        sub = catmull_clark(F, P.shape[1], gs)
        P = sub.apply(P)
        D1 = None if D1 is None else sub.apply(D1)
        D2 = None if D2 is None else sub.apply(D2)
        F, gs = np.array(sub.F), sub.grid_shape
        # the round's stages, rigid-stop proofs and fitted derivatives with freed memory kept in
        # the heap (numeric.sparse.heap, as inside each LM run; returned to the kernel after the
        # round): speed only, the same operations on the same values (r20b11)
        with retained_heap():
            rnd, P, D1, D2 = _restore(P, F, gs, D1, D2, level, round_options, t0=tr)
        done.append(rnd)
        if not rnd.success:
            ok = False
            break
    seq_out = None
    if ok:
        try:
            seq_out = MeshSequence(P, F, gs, velocities=D1, accelerations=D2,
                                   meta=dict(seq.meta, method="refine", reference=reference,
                                             catmull_clark_rounds=int(seq.meta.get(
                                                 "catmull_clark_rounds", 0)) + len(done)))
        except MeshError as exc:    # a degenerate mesh is a failure, not bad input
            ok = False
            done[-1] = replace(done[-1], success=False, reason=f"degenerate mesh: {exc}")
    return RefineResult(sequence=seq_out, positions=P, faces=F, start_metrics=start,
                        rounds=tuple(done), reference=reference, tol=float(tol), success=ok,
                        time=time.perf_counter() - t0, warnings=tuple(warnings),
                        meta={"grid_shape": gs, "memory_estimate": est.summary()})


def _restore(P, F, gs, D1, D2, level: int, opts: RoundOptions, t0: float):
    """Step 2 of round ``level`` (module docstring) on subdivided ``P`` (N, nV, 3):
    the staged strategy of numeric.flexion started from the subdivided
    derivatives ``D1``, ``D2``, with the options ``opts`` of every round
    (with ``opts.rigid_stop``: :func:`_rigid_stop_solve` first).
    Returns ``(RefineRound, positions, velocities, accelerations)``."""
    N, nV = P.shape[0], P.shape[1]
    start = isometry_metrics(P, F, reference=opts.reference)
    derivs = None
    if opts.order >= 1:
        derivs = (D1, D2 if D2 is not None else np.zeros_like(D1))
    res, stopped = None, ""
    if opts.rigid_stop and opts.order >= 1:
        res, stopped = _rigid_stop_solve(P, F, gs, derivs, opts)
    if res is None:
        res = _round_solve(P, F, gs, derivs, opts, opts.iterations)
    stages = tuple(f"{name}: {rep}" for name, rep in res.meta["stages"])
    if stopped:
        stages = tuple(f"joint: stopped: first-order rigid after 0 iterations ({stopped})"
                       if st.startswith("joint:") else st for st in stages)
    rnd = RefineRound(level=level, n_vertices=nV, n_faces=int(F.shape[0]), n_positions=N,
                      start_metrics=start, metrics=res.metrics, iterations=res.iterations,
                      time=time.perf_counter() - t0, success=res.success, reason=res.reason,
                      stages=stages, max_fl=tuple(res.meta.get("max_fl", ())),
                      motion=float(res.motion.max()), planarity=res.meta.get("planarity"),
                      stopped=f"first-order rigid: {stopped}" if stopped else "")
    seq = res.sequence
    vel = None if seq is None else seq.velocities
    acc = None if seq is None else seq.accelerations
    return rnd, res.positions, vel, acc


def _round_solve(P, F, gs, derivs, opts: RoundOptions, joint_iterations: int, rigid_stop: bool = False):
    """numeric.flexion's staged solve of one round with ``joint_iterations`` in stage (3)
    (``rigid_stop``: numeric.sequence.solve's stop after stage (1))."""
    return _solve_sequence(P, F, gs, reference=opts.reference, fixed=[], order=opts.order,
                           fixed_face=opts.fixed_face, weights=opts.weights, options=opts.lm,
                           handle=None, derivatives=derivs, callback=opts.callback, method="refine",
                           tol=opts.tol, meta={}, goal_margin=opts.goal_margin, planar=opts.planar,
                           joint_iterations=joint_iterations,
                           normalise_derivatives=NORMALISE_DERIVATIVES,
                           derivative_start=ROUND_DERIVATIVE_START,
                           derivative_iterations=ROUND_DERIVATIVE_ITERATIONS, rigid_stop=rigid_stop)


def _rigid_stop_solve(P, F, gs, derivs, opts: RoundOptions):
    """The round solved once with the stop tested after stage (1) (numeric.sequence.solve.
    _rigid_stop: stage (3) capped at 0 iterations, kept when stage (1) reached its goal and every
    position it returned is proved first-order rigid, numeric.infinitesimal.first_order_rigidity).
    Returns ``(result, what was proved)`` when it stopped; ``(result, "")`` when it did not (the
    solve went on: the round as without the option); ``(None, "")`` when it stopped but the result
    failed (the caller solves the round as usual).  Before (loop8) the capped round was a solve of
    its own and a round not proved rigid was solved again from the start (stage (1) twice)."""
    res = _round_solve(P, F, gs, derivs, opts, opts.iterations, rigid_stop=True)
    proofs = res.meta.pop("rigid_stop", None)
    if not proofs:
        return res, ""
    if res.sequence is None or not res.success:
        return None, ""                 # the stopped round failed: solved again without the stop
    low = min(proofs, key=lambda p: p.sigma / max(p.bound, 1e-300))
    left = ", ".join(f"{v:.1e}" for v in res.meta.get("max_fl", ()))
    return res, (f"every one of the {len(proofs)} positions of stage (1) has no non-trivial infinitesimal "
                 f"flexion (least margin: {low.summary()}); flex goal NOT reached (max |c_fl,1|, "
                 f"|c_fl,2| {left})")
