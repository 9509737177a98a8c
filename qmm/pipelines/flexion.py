"""Certified flexions (3.5) and refinements (4.2): solve, then certify in the loop.

:func:`certified_flexion` runs one of numeric.flexion's methods (handle-driven
3.5.2, interpolation 3.5.3, extrapolation 3.5.1) and then
:func:`qmm.pipelines.certified.certified_sequence`; :func:`certified_refinement`
does the same for numeric.refine (the shape is free in its polish: after
subdivision the mesh is a new one).  Input checks (MeshError) come before any
work.  When the solver does not reach its goal the outcome has no pipeline
result (``pipeline is None``): nothing is certified, and the CLI writes nothing.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import numpy as np

from numeric.errors import MeshError

from .certified import certified_sequence
from .options import PIPELINE_OPTIONS, PipelineOptions
from .records import REFINED_BASE, PipelineResult, StageTime

__all__ = ["FlexRequest", "CertifiedRun", "certified_flexion", "certified_refinement", "shape_first_refinement",
           "subdivided_reference", "handle_within_reach", "exact_shift",
           "DEFAULT_HANDLE_RANGE", "DEFAULT_EXTRAPOLATION_TIME", "FLEX_SOLVER_TOL"]

#: Relative change of the handle distance each way (3.5.2).
DEFAULT_HANDLE_RANGE = 0.05
#: Last time t_N of an extrapolation (mean edge length 1, mean |velocity|^2 = 1; 3.5.1).
DEFAULT_EXTRAPOLATION_TIME = 0.5
#: E_max the LM solve of a flexion must reach before the polish (numeric.flexion's default).
FLEX_SOLVER_TOL = 1e-6


@dataclass(frozen=True)
class FlexRequest:
    """What to compute: ``method`` ("handle", "interpolate", "extrapolate"),
    ``n_positions`` (N >= 2), ``handle`` (i, j) or None, ``range`` (handle: relative
    range; extrapolate: last time; None: the defaults above), ``solver_tol`` (E_max
    of the LM solve), ``iterations`` (LM iterations per stage)."""

    method: str
    n_positions: int = 20
    handle: Optional[Tuple[int, int]] = None
    range: Optional[float] = None
    solver_tol: float = FLEX_SOLVER_TOL
    iterations: int = 100

    def check(self, seq) -> None:
        """MeshError for a request that cannot run on ``seq`` (before any work)."""
        if self.method not in ("handle", "interpolate", "extrapolate"):
            raise MeshError(f"method must be handle, interpolate or extrapolate, got {self.method!r}")
        if int(self.n_positions) < 2:
            raise MeshError(f"--positions must be at least 2 for {self.method}, got {self.n_positions}")
        if int(self.iterations) < 1:
            raise MeshError(f"--iterations must be at least 1, got {self.iterations}")
        if not (np.isfinite(self.solver_tol) and self.solver_tol > 0):
            raise MeshError(f"--tol must be positive, got {self.solver_tol}")
        if self.method == "interpolate" and seq.n_positions < 2:
            raise MeshError("interpolate needs two positions (first and last), got 1")
        if self.method == "extrapolate" and self.range is not None and not (
                np.isfinite(self.range) and self.range > 0):
            raise MeshError(f"--range must be a positive time for extrapolate, got {self.range}")
        if self.method == "handle" and self.range is not None and not (
                np.isfinite(self.range) and 0 < self.range < 1):
            raise MeshError(f"handle range must be in (0, 1), got {self.range}")
        if self.method == "handle" and self.handle is not None:
            from numeric.sequence.inputs import check_handle       # exist, differ, no common face: before any work
            check_handle(seq.faces, seq.n_vertices, int(self.handle[0]), int(self.handle[1]))


@dataclass(frozen=True)
class CertifiedRun:
    """The solver's record (FlexionResult / RefineResult) and, when it reached its goal,
    the certified pipeline's result."""

    solver: object
    pipeline: Optional[PipelineResult]
    notes: tuple = ()

    @property
    def success(self) -> bool:
        """The solver reached its goal (the certificate's verdict is ``pipeline.verdict``)."""
        return self.pipeline is not None


def _within_reach(res, d0: float, n: int, lo: float, hi: float):
    """Handle targets (N - 1 of them, M_0's own distance apart) for a retry after a
    continuation that stopped short: a side whose targets were all reached keeps its
    range, the other goes half-way to its first unreached target.  ``(targets, lo, hi)``,
    or None when every target was reached (then the failure was something else)."""
    want = _targets(d0, n, lo, hi)
    got = np.asarray(res.meta.get("distances", []), dtype=np.float64)
    missed = np.array([t for t in want if not np.any(np.isclose(got, t, rtol=1e-12, atol=0.0))])
    if missed.size == 0 or got.size == 0:
        return None
    up, down = missed[missed > d0], missed[missed < d0]
    if up.size and down.size:
        return None                 # short on both sides: not a matter of range
    # the short side: half-way to its first unreached target, or dropped once that is tiny
    hi = hi if up.size == 0 else (0.5 * (up.min() - d0) / d0 if hi > REACH_DROP * lo else 0.0)
    lo = lo if down.size == 0 else (0.5 * (d0 - down.max()) / d0 if lo > REACH_DROP * hi else 0.0)
    return _targets(d0, n, lo, hi), lo, hi


def _targets(d0: float, n: int, lo: float, hi: float) -> np.ndarray:
    """N - 1 handle distances from ``d0 (1 - lo)`` to ``d0 (1 + hi)`` (``d0`` itself apart),
    shared between the sides in proportion to their ranges."""
    if hi <= 0 or lo <= 0:          # one side only (M_0 at an end of the sweep)
        k_hi = n - 1 if lo <= 0 else 0
    elif hi == lo:                  # numeric.flexion.handle_distances' split
        k_hi = n - 1 - (n - 1) // 2
    else:
        k_hi = min(n - 2, max(1, int(round((n - 1) * hi / (hi + lo)))))
    k_lo = n - 1 - k_hi
    below = d0 * (1 - lo * np.arange(k_lo, 0, -1) / k_lo) if k_lo else np.zeros(0)
    above = d0 * (1 + hi * np.arange(1, k_hi + 1) / k_hi) if k_hi else np.zeros(0)
    return np.concatenate([below, above])


#: A short side whose range fell below this fraction of the other side's is dropped (the sweep
#: then has M_0 at one end).
REACH_DROP = 0.05

#: Retries of a default handle range that is beyond the flexion's reach (each halves the
#: short side's range).
REACH_RETRIES = 4


def handle_within_reach(mesh, handle, n: int, rng: float, *, retry: bool = True, free_base: bool = False,
                        **kw):
    """numeric.flexion.handle_flexion of ``mesh`` over +-``rng`` (relative), ``n`` positions;
    with ``retry``, a range beyond the flexion's reach (the continuation stops at a turning
    point of the handle distance) is retried within it (:func:`_within_reach`, at most
    REACH_RETRIES times).  ``kw`` go to handle_flexion.  Returns ``(result, note)``."""
    import inspect
    from numeric.flexion import handle_flexion
    shift = exact_shift(mesh.V)
    if shift is not None:                 # a mesh far from the origin: traced where it is small (exact_shift)
        from numeric import QuadMesh
        near = QuadMesh(mesh.V - shift, mesh.F, grid_shape=mesh.grid_shape)
        res, note = handle_within_reach(near, handle, n, rng, retry=retry, free_base=free_base, **kw)
        return _moved_by(res, shift), note
    if free_base:
        out = _free_base_then_continuation(mesh, handle, n, rng, retry, kw)
        if out is not None:
            return out
    base = ({"free_base": free_base} if "free_base" in inspect.signature(handle_flexion).parameters
            else {"fix_base": not free_base})
    res = handle_flexion(mesh, handle=handle, n_positions=n, rel_range=rng, **base, **kw)
    if res.success or not retry or "unreached" not in res.meta or n < 3:
        return res, ""
    i, j = res.meta["handle"]
    d0 = float(np.linalg.norm(mesh.V[i] - mesh.V[j]))
    lo = hi = rng
    first = res.reason
    nxt = ()
    for _ in range(REACH_RETRIES):
        nxt = _within_reach(res, d0, n, lo, hi)
        if nxt is None:
            break
        dd, lo, hi = nxt
        res = handle_flexion(mesh, handle=(i, j), distances=dd, **base, **kw)
        if res.success:
            return res, (f"the handle range +-{rng:.0%} is beyond the flexion's reach ({first}); "
                         f"taken -{lo:.3%} .. +{hi:.3%} instead")
    # _one_side starts with the _within_reach that just said None (the same res, lo, hi): None again
    one_sided = None if nxt is None else _one_side(res, d0, n, lo, hi)
    if one_sided is not None:           # the retries ran out before the short side was dropped
        dd, lo, hi = one_sided
        res = handle_flexion(mesh, handle=(i, j), distances=dd, **base, **kw)
        if res.success:
            return res, (f"the handle range +-{rng:.0%} is beyond the flexion's reach ({first}); "
                         f"taken -{lo:.3%} .. +{hi:.3%} instead (M_0 next to a turning point of the "
                         f"handle distance)")
    return res, ""


def _one_side(res, d0: float, n: int, lo: float, hi: float):
    """The last resort of :func:`handle_within_reach`: when the continuation still stops short on one
    side only after REACH_RETRIES halvings (M_0 within a fraction of a per cent of a turning point of the
    handle distance: measured on a 4x5 Voss net, 0.03 %), the sweep with that side dropped (M_0 at one
    end, the other side's range kept); None when both sides, or neither, stop short."""
    nxt = _within_reach(res, d0, n, lo, hi)
    if nxt is None:
        return None
    _, lo2, hi2 = nxt
    if hi2 < hi and lo2 == lo and lo > 0:
        return _targets(d0, n, lo, 0.0), lo, 0.0
    if lo2 < lo and hi2 == hi and hi > 0:
        return _targets(d0, n, 0.0, hi), 0.0, hi
    return None


#: The free-base handle flexion (3.5.2, every mesh free) is solved on at most this many positions
#: first (every mesh free, LM to ``min(tol, FLEX_SOLVER_TOL)``: a start the polish finishes in a
#: few iterations, then polished); when that polish is exact, its moved M_0 flexes, and more
#: positions are traced from it by the continuation in the handle distance with it held
#: (numeric.continuation: each position corrected from the previous one).  Measured (row 5/23l of benchmarks/flex_table1.py, N = 20,
#: notes/iter4.md): every mesh free on all 20 positions took 59 + 10 + 10 + 2 LM iterations
#: (positions / derivatives / joint / isometry) and a polish that stalls at ||c|| 3.2e-6 (not
#: exact, E_max 2.5e-7); on 5 positions first: 9 + 10 + 0 LM iterations, an exact polish (4
#: iterations), then 19 continuation steps of 2.4 corrector iterations each, exact (E_max 7e-14),
#: 0.75 s CPU instead of 4.3 s (load ~12).  Table 1's N = 5 (LM to 1e-6 instead of the row's E_max 6.4e-5):
#: 8 + 10 + 10 LM iterations and 48 polish iterations -> 9 + 10 + 0 and 4, both exact.
FREE_BASE_POSITIONS = 5


def _free_base_then_continuation(mesh, handle, n: int, rng: float, retry: bool, kw):
    """The free-base flexion of ``n`` positions through its first :data:`FREE_BASE_POSITIONS`
    positions (see there; ``n`` at most that: that solve itself); None when that small problem's
    polish is not exact, when a position has a face pair shorter or a corner flatter than
    numeric.admissible.ADMISSIBLE_FRACTION of the given mesh's smallest (a degenerate mesh is
    trivially flexible), or when the continuation from its M_0 does not complete (the caller then
    frees every mesh of all ``n``).
    The result's records refer to the given ``mesh``: ``meta["base_change"]``,
    ``meta["input_length_error"]`` against it, ``input_position`` None unless the base stayed
    exactly; ``meta["free_base_start"]`` is the small solve's summary, ``meta["stages"]`` its LM
    stages, and the iterations and time of both solves are counted."""
    from numeric.flexion import handle_flexion
    from numeric.mesh import QuadMesh
    from numeric.sequence.result import input_distance
    small_kw = dict(kw, tol=min(float(kw.get("tol", FLEX_SOLVER_TOL)), FLEX_SOLVER_TOL))
    from numeric.admissible import ADMISSIBLE_FRACTION, non_degenerate
    k = min(int(n), FREE_BASE_POSITIONS)
    small = handle_flexion(mesh, handle=handle, n_positions=k, rel_range=rng, free_base=True, **small_kw)
    admissible = non_degenerate(mesh.F, np.asarray(mesh.V, dtype=np.float64), ADMISSIBLE_FRACTION)
    if not (small.success and small.exact and admissible(small.positions)):
        return None         # e.g. exact only with a corner gone flat (found on random_skew_grid(4, 4, 11))
    if k == n:
        return small, ""
    V0 = small.positions[small.reference]
    moved = QuadMesh(V0, mesh.F, mesh.grid_shape)
    held_kw = {k: v for k, v in kw.items() if k not in ("init", "strategy", "planar")}
    res, note = handle_within_reach(moved, small.meta["handle"], n, rng, retry=retry, **held_kw)
    if not (res.success and res.exact and admissible(res.positions)):
        return None
    V = np.asarray(mesh.V, dtype=np.float64)
    P = res.positions
    same = bool(np.array_equal(P[res.reference], V))
    meta = dict(res.meta, stages=small.meta["stages"],
                iterations=int(res.meta.get("iterations", 0)) + small.iterations,
                free_base_start=small.summary() + "; " + "; ".join(f"{a}: {b}" for a, b in small.meta["stages"])
                + f"; {small.meta.get('polish', '')}",
                base_change=float(np.linalg.norm(P[res.reference] - V, axis=1).max()
                                  / np.linalg.norm(V.max(0) - V.min(0))),
                input_position=res.reference if same else None, **input_distance(P, V, mesh.F))
    # the same (read-only, validated) arrays with this meta: a copy of the record, not a new validation
    # of its 20 positions (numeric.mesh.MeshSequence.__post_init__, ~2 ms on flex 5/23l)
    seq = copy.copy(res.sequence)
    object.__setattr__(seq, "meta", dict(seq.meta, input_position=meta["input_position"]))
    text = (f"every mesh free on {k} positions (exact), then the continuation of "
            f"that moved M_0 to {n} positions" + (f"; {note}" if note else ""))
    return replace(res, sequence=seq, meta=meta, time=res.time + small.time), text


def _given_pair_flexion(seq, n: int, opts, tol, progress):
    """When the given first and last positions are already isometric to numeric.tolerances.EXACT_EMAX
    (two configurations of one mesh), the given mesh's own flexion from M_0 towards M_{N-1}: the
    continuation in the distance of the vertex pair (sharing no face) whose distance changes most
    between them, M_0 held (numeric.flexion.handle_flexion with the targets from M_0's distance to
    M_{N-1}'s), ordered from M_0.  ``(result, note)``, or None when the pair is not isometric or the
    continuation does not reach.  Measured (notes/user5.md): on an exactly flexible 5 x 6 axial
    T-net pair, 3.5.3's anchored interpolation (every mesh free) moved the mesh by 5.5e-10 of its
    lengths onto a rigid mesh with 8 near-exact configurations (certified rigid (algebraic); an
    independent loop-closure check agrees: gap 1e-7 .. 3e-5 rad away from the data); this route keeps
    the given mesh (E_max 9e-15 against it) and reaches the given last mesh."""
    from numeric.flexion import handle_flexion
    from numeric.metrics import isometry_metrics
    from numeric.tolerances import EXACT_EMAX
    A, B, F = seq.positions[0], seq.positions[-1], np.asarray(seq.faces)
    if n < 2 or isometry_metrics(np.array([A, B]), F).emax > EXACT_EMAX:
        return None
    nV = A.shape[0]
    if nV > HELD_PAIR_MAX_VERTICES:
        return None
    share = np.zeros((nV, nV), dtype=bool)
    for a in range(F.shape[1]):
        for b in range(F.shape[1]):
            share[F[:, a], F[:, b]] = True
    DA = np.linalg.norm(A[:, None] - A[None], axis=2)
    DB = np.linalg.norm(B[:, None] - B[None], axis=2)
    change = np.abs(DB - DA) / np.maximum(DA, np.finfo(float).tiny)
    change[share] = -1.0
    i, j = (int(v) for v in np.unravel_index(np.argmax(change), change.shape))
    if change[i, j] <= 0:
        return None
    if progress is not None and hasattr(progress, "say"):
        progress.say(f"interpolate: the given pair is isometric (E_max <= {EXACT_EMAX:g}): the given mesh "
                     f"traced from M_0 in the distance of vertices {i}, {j}")
    res = handle_flexion(seq.mesh(0), handle=(i, j), distances=np.linspace(DA[i, j], DB[i, j], n)[1:],
                         fix_base=True, options=opts, tol=tol, callback=progress)
    if not (res.success and res.exact):
        if progress is not None and hasattr(progress, "say"):
            progress.say(f"interpolate: the given mesh does not flex from M_0 that way ({res.reason or 'not exact'})")
        return None
    if res.reference != 0:                                   # ordered by handle distance: M_0 first
        s = res.sequence
        flip = (lambda D: None if D is None else D[::-1])   # noqa: E731
        seq2 = replace(s, positions=s.positions[::-1], velocities=flip(s.velocities),
                       accelerations=flip(s.accelerations))
        res = replace(res, sequence=seq2, positions=res.positions[::-1], motion=res.motion[::-1],
                      reference=len(res.positions) - 1 - int(res.reference))
    return res, (f"the given pair is isometric: the given mesh flexes from M_0 (handle {i}, {j} from "
                 f"{DA[i, j]:.6g} to {DB[i, j]:.6g}), held")


#: Largest mesh whose given pair :func:`_given_pair_flexion` searches (all vertex pairs: nV^2 distances).
HELD_PAIR_MAX_VERTICES = 3000


def _solve(seq, req: FlexRequest, options: PipelineOptions, progress):
    pipeline_options = options
    from numeric.flexion import FLEXION_OPTIONS, extrapolate, interpolate
    from numeric.scenarios import flexion_derivatives
    opts = replace(FLEXION_OPTIONS, max_iterations=int(req.iterations))
    n = int(req.n_positions)
    if req.method == "handle":
        rng = DEFAULT_HANDLE_RANGE if req.range is None else req.range
        return handle_within_reach(seq.mesh(0), req.handle, n, rng, retry=req.range is None,
                                   free_base=options.free_base, options=opts, tol=req.solver_tol,
                                   callback=progress)
    if req.method == "interpolate":
        from numeric.closure import is_3x3
        held = _given_pair_flexion(seq, n, opts, req.solver_tol, progress)
        if held is not None:
            return held
        if is_3x3(seq.faces, seq.grid_shape):
            from .interpolation import judged_interpolation
            if progress is not None and hasattr(progress, "say"):
                progress.say("interpolate: flexible meshes near M_0 (numeric.closure), each certified")
            j = judged_interpolation(seq.mesh(0), seq.mesh(seq.n_positions - 1), n, options=pipeline_options,
                                     options_lm=opts, tol=req.solver_tol, callback=progress)
            return j.result, ("interpolation candidates: " + "; ".join(j.tried)) if j.tried else ""
        return interpolate(seq.mesh(0), seq.mesh(seq.n_positions - 1), n_positions=n, options=opts,
                           tol=req.solver_tol, callback=progress), ""
    T = DEFAULT_EXTRAPOLATION_TIME if req.range is None else req.range
    der = flexion_derivatives(seq.mesh(0), order=2, init="first_order", options=opts)
    times = T * np.arange(1, n) / (n - 1)
    return extrapolate(seq.mesh(0), times, der.velocities, der.accelerations, options=opts,
                       tol=req.solver_tol, callback=progress), ""


def certified_flexion(seq, req: FlexRequest, options: PipelineOptions = PIPELINE_OPTIONS,
                      progress=None) -> CertifiedRun:
    """A time-discrete flexion of ``seq`` (numeric.MeshSequence; its first position is
    M_0, for interpolation its first and last), certified in the loop.  The base (M_0)
    is kept unless ``options.free_base``; interpolation frees every mesh (3.5.3)."""
    req.check(seq)
    shift = exact_shift(seq.positions)
    if shift is not None:                 # a mesh far from the origin: solved where it is small
        run = certified_flexion(_moved_by(seq, -shift), req, options, progress)
        return CertifiedRun(_moved_by(run.solver, shift), _certified_back(run.pipeline, shift, seq, options,
                                                                           progress), run.notes)
    if req.method == "interpolate":
        options = replace(options, free_base=True)
    res, note = _solve(seq, req, options, progress)
    notes = (note,) if note else ()
    if not res.success:
        return CertifiedRun(res, None, notes)
    if req.method == "interpolate" and res.exact:
        # every mesh was free (3.5.3) and the result is exact: its M_0 is the mesh that flexes, so
        # the loop holds it (more positions are isometric positions of a flexing mesh, each exactly
        # solvable; a shape-free polish of inserted midpoints stalls near 5e-12: table1 row 17a)
        options = replace(options, free_base=False, free_shape=False)
    solve = StageTime(float(res.time), int(res.iterations), 1)
    out = certified_sequence(res.sequence, options, reference=int(res.reference), base=seq.positions[0],
                             solve=solve, progress=progress)
    return CertifiedRun(res, out, notes)


def exact_shift(positions) -> Optional[np.ndarray]:
    """A translation ``c`` (3,) that brings a mesh lying far from the origin (on some axis every
    coordinate within a factor 2 of the others: the offset at least the spread) next to it, exactly:
    per such axis ``c`` is the coordinate nearest 0, so ``X - c`` is exact (Sterbenz) and ``(X - c) + c``
    gives back ``X`` bit for bit (a held base stays the given mesh).  None when no axis needs it.
    Measured (notes/user5.md): a 5 x 6 mesh of size 7 translated by 1000 or 5000 made the handle
    continuation stall (corrector at ||c|| 1.1e-11: binary64's rounding of coordinates of 5000), while
    at the origin it flexes and certifies; solving the moved mesh and moving the result back does not
    change the mechanism (a translation is an isometry of every position)."""
    P = np.asarray(positions, dtype=np.float64)
    lo, hi = P.reshape(-1, 3).min(axis=0), P.reshape(-1, 3).max(axis=0)
    c = np.where((lo > 0) & (hi <= 2 * lo), lo, np.where((hi < 0) & (lo >= 2 * hi), hi, 0.0))
    return c if np.any(c != 0) else None


def _certified_back(pr, shift, seq, options, progress):
    """The pipeline result ``pr`` (solved with the mesh moved by ``-shift``) moved back and certified
    again where the user's mesh lies, so that the verdict, E_max and defect are those of the sequence
    written (binary64 rounds coordinates of a far mesh more coarsely: measured E_max 7e-14 moved,
    1.7e-12 back at an offset of 5000 for a mesh of size 7).  No polish, no more positions."""
    if pr is None:
        return None
    back = _moved_by(pr.sequence, shift)
    if not options.certify:
        return replace(pr, sequence=back)
    again = certified_sequence(back, replace(options, polish=False, max_rounds=1, free_base=False, free_shape=False),
                               reference=int(pr.reference), base=seq.positions[0],
                               solve=pr.stages.get("solve"), progress=progress)
    note = (f"solved with the mesh translated by ({', '.join(f'{v:.6g}' for v in -shift)}) (exactly: the base "
            f"comes back bit for bit), certified where it was given")
    return replace(again, notes=pr.notes + (note,) + again.notes, stages={**pr.stages, **again.stages})


def _moved_by(obj, t):
    """``obj`` (a MeshSequence, a solver record with ``sequence`` / ``positions``, a PipelineResult, or
    None) with every position translated by ``t``."""
    if obj is None:
        return None
    if hasattr(obj, "faces") and hasattr(obj, "positions") and not hasattr(obj, "sequence"):
        return replace(obj, positions=obj.positions + t)
    kw = {}
    if getattr(obj, "sequence", None) is not None:
        kw["sequence"] = _moved_by(obj.sequence, t)
    if isinstance(getattr(obj, "positions", None), np.ndarray):
        kw["positions"] = obj.positions + t
    return replace(obj, **kw) if kw else obj


def certified_refinement(seq, rounds: int = 1, options: PipelineOptions = PIPELINE_OPTIONS, *,
                         progress=None, **refine_kw) -> CertifiedRun:
    """numeric.refine.refine_sequence(seq, rounds, **refine_kw), then the certified loop
    with the shape free in the polish (the refined mesh is a new mesh)."""
    from numeric.refine import refine_sequence
    res = refine_sequence(seq, rounds, callback=progress, **refine_kw)
    if not res.success:
        return CertifiedRun(res, None)
    solve = StageTime(float(res.time), int(res.iterations), len(res.rounds))
    out = certified_sequence(res.sequence, replace(options, free_shape=True), reference=int(res.reference),
                             base=None, solve=solve, progress=progress)
    return CertifiedRun(res, out)


def subdivided_reference(seq, rounds: int = 1, reference: int = 0):
    """Position ``reference`` of ``seq`` refined by ``rounds`` rounds of Catmull-Clark
    (numeric.subdivision, 4.2) and nothing else: a numeric.QuadMesh."""
    from numeric import QuadMesh
    from numeric.subdivision import catmull_clark
    X, F, gs = np.asarray(seq.positions[reference], dtype=np.float64), np.asarray(seq.faces), seq.grid_shape
    for _ in range(int(rounds)):
        sub = catmull_clark(F, X.shape[0], grid_shape=gs)
        X, F, gs = np.asarray(sub.S @ X), np.asarray(sub.F), sub.grid_shape
    return QuadMesh(X, F, gs)


def shape_first_refinement(seq, rounds: int = 1, options: PipelineOptions = PIPELINE_OPTIONS, *,
                           reference: int = 0, n_positions: Optional[int] = None,
                           rel_range: float = DEFAULT_HANDLE_RANGE, progress=None, **flex_kw) -> CertifiedRun:
    """Shape first, positions second (4.2 done the other way round): refine the user's mesh
    M_0 alone (:func:`subdivided_reference`), then flex that refined mesh with M_0' held
    (numeric.flexion.handle_flexion: continuation in the handle distance, each position
    solved from the previous one; the range retried within the flexion's reach) and certify
    in the loop with the base held.  Exact wherever the refinement keeps the mesh in a
    flexible class: Catmull-Clark on a regular grid is a tensor product of one curve rule,
    so a translational net (Miura-ori included) refines to a translational net, which flexes
    (measured: tests/test_refine_shape_first.py).  Where the refined M_0' is rigid the
    continuation stops at its first step ("rigid to first order") and the run has no
    pipeline result: nothing is claimed.  ``n_positions`` defaults to the sequence's N."""
    if int(rounds) < 1:
        raise MeshError(f"rounds must be at least 1, got {rounds}")
    if not 0 <= int(reference) < seq.n_positions:
        raise MeshError(f"reference must lie in 0..{seq.n_positions - 1}, got {reference}")
    n = int(seq.n_positions if n_positions is None else n_positions)
    if n < 2:
        raise MeshError(f"n_positions must be at least 2, got {n}")
    mesh = subdivided_reference(seq, rounds, reference)
    if progress is not None and hasattr(progress, "say"):
        progress.say(f"shape first: M_0 refined {rounds}x to {mesh.V.shape[0]} vertices; flexing it (held)")
    res, note = handle_within_reach(mesh, None, n, rel_range, free_base=False, callback=progress, **flex_kw)
    notes = (note,) if note else ()
    if not res.success and "rigid to first order" not in str(res.reason):
        res, notes = _moving_handle_retry(mesh, res, notes, n, rel_range, progress, flex_kw)
    if not res.success:
        return CertifiedRun(res, None, notes)
    solve = StageTime(float(res.time), int(res.iterations), 1)
    out = certified_sequence(res.sequence, replace(options, free_base=False, free_shape=False),
                             reference=int(res.reference), base=mesh.V, solve=solve, progress=progress)
    return CertifiedRun(res, replace(out, meta={**out.meta, "base_label": REFINED_BASE}), notes)


def _moving_handle_retry(mesh, res, notes, n, rel_range, progress, flex_kw):
    """The shape-first continuation again with the handle its first-order flexion moves fastest
    (numeric.flexion.moving_handle) after the default (farthest) pair stalled; ``(result, notes)``."""
    from numeric.flexion import moving_handle
    pair = moving_handle(mesh.F, mesh.V)
    if pair is None or tuple(pair) == tuple(res.meta.get("handle", ())):
        return res, notes
    first = res.reason
    res2, note = handle_within_reach(mesh, pair, n, rel_range, free_base=False, callback=progress, **flex_kw)
    if not res2.success:
        return res, notes
    return res2, (f"the farthest handle pair {tuple(res.meta.get('handle', ()))} did not flex ({first}); "
                  f"handle {pair} (the pair the first-order flexion moves fastest) instead",) + ((note,) if note else ())
