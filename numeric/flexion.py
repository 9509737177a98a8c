"""Time-discrete flexions (3.5): extrapolation, handle-driven flexion, interpolation.

- :func:`extrapolate` (3.5.1): from a 2nd order flexible ``M_0`` with
  derivatives, ``M_i = M(t_i)``, ``v_i(t) = v_i + t \\dot v_i + t^2/2 \\ddot v_i``,
  then all ``M_i`` optimised to be isometric to ``M_0`` (held exactly as
  given unless ``free_base=True``) and polished to machine precision.
- :func:`handle_flexion` (3.5.2): two vertices not in one face and a sweep of
  their distance.  By default the given mesh is the one that flexes: M_0 is
  held exactly and the flexion is traced by continuation in the handle
  distance (numeric.continuation), every position exactly isometric to the
  input; it stops with a reason where the range cannot be reached.
  ``free_base=True`` is the paper's formulation with every mesh free
  (``sum_k E_iso(M_0, M_k) + sum_k E_flex,k(M_k)`` by LM), so a mesh that is
  not flexible may be moved to a nearby flexible one; the result then says
  how far (``meta["base_change"]``, ``meta["input_length_error"]``) and no
  position is the input (``meta["input_position"]`` None).
- :func:`interpolate` (3.5.3): between two positions, every mesh free
  including the two given ones; the trivial congruent solution is excluded
  by anchoring the end meshes to the given pair with a decreasing weight
  (numeric.interpolation), then polished with the shape free.

The sequence solver (:func:`solve_sequence`) runs in stages, each in one
module of numeric.sequence: input and scaling, start, problem building,
the LM solve, the polish (numeric.polish) and the result record
(numeric.sequence.result.FlexionResult: the sequence, the LM / continuation
/ polish records, Table 1's metrics, ``success`` and ``exact``).  Its options
are one frozen record, :class:`numeric.sequence.options.SequenceOptions`.
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable, Optional, Tuple

import numpy as np

from .continuation import ContinuationOptions, handle_continuation
from .energies import Weights
from .errors import MeshError
from .closure import is_3x3
from .interpolation import anchored_interpolation, closure_candidates
from .lm import LMOptions
from .polish import PolishOptions, polish_sequence, stamp_sequence
from .scenarios import initial_derivatives, mesh_scale
from .sequence.build import build_problem, face_normals, sequence_goal
from .sequence.inputs import check_handle, sequence_input
from .sequence.options import (DERIVATIVE_ITERATIONS, FLEXION_OPTIONS, JOINT_ITERATIONS,
                               POSITIONS_GOAL, SequenceOptions)
from .sequence.result import FlexionResult, Solution, make_result
from .sequence.driver import solve_sequence
from .sequence.start import normalised_derivatives
from .problem import position_partition
from .tolerances import ANCHOR_SCHEDULE, FLEX_GOAL, FLEXION_TOL, GOAL_MARGIN, MIN_MOTION, MIN_PAIR_LENGTH

__all__ = ["FlexionResult", "SequenceOptions", "solve_sequence", "extrapolate", "handle_flexion",
           "interpolate", "sequence_goal", "default_handle", "handle_distances", "MIN_MOTION",
           "MIN_PAIR_LENGTH", "GOAL_MARGIN", "FLEX_GOAL", "FLEXION_OPTIONS", "FLEXION_TOL",
           "normalised_derivatives", "face_normals", "position_partition",
           "POSITIONS_GOAL", "DERIVATIVE_ITERATIONS", "JOINT_ITERATIONS"]

#: The problem builder under its former name (tests and benchmarks build
#: sequence problems with it).
_build = build_problem


def _solve_sequence(P, F, grid_shape, *, reference, fixed, order, fixed_face, weights, options,
                    handle, derivatives=None, callback=None, method, tol, meta,
                    strategy="staged", goal_margin=GOAL_MARGIN, flex_goal=FLEX_GOAL,
                    planar=False, joint_iterations=JOINT_ITERATIONS,
                    normalise_derivatives=False, admissible_fraction=None,
                    polish: Optional[PolishOptions] = None, derivative_start: str = "given",
                    derivative_iterations: int = DERIVATIVE_ITERATIONS,
                    rigid_stop: bool = False) -> FlexionResult:
    """The former keyword interface of the sequence solver (numeric.refine
    calls it): the same run as :func:`solve_sequence` with the options
    gathered into a :class:`SequenceOptions` (polish off unless given)."""
    opts = SequenceOptions(reference=reference, fixed=tuple(fixed), order=order,
                           fixed_face=fixed_face, weights=weights, lm=options, tol=tol,
                           strategy=strategy, goal_margin=goal_margin, flex_goal=flex_goal,
                           planar=planar, joint_iterations=joint_iterations,
                           normalise_derivatives=normalise_derivatives, polish=polish,
                           derivative_start=derivative_start,
                           derivative_iterations=derivative_iterations, rigid_stop=rigid_stop,
                           **({} if admissible_fraction is None
                              else {"admissible_fraction": admissible_fraction}))
    return solve_sequence(P, F, grid_shape, opts, handle=handle, derivatives=derivatives,
                          callback=callback, method=method, meta=meta)


def _check_tol(tol):
    if not (np.isfinite(tol) and tol > 0):
        raise MeshError(f"tol must be a positive number, got {tol}")


def _check_order(order):
    if order not in (0, 1, 2):
        raise MeshError(f"order must be 0, 1 or 2, got {order}")


def extrapolate(mesh, times, velocities=None, accelerations=None, *, order: int = 2,
                free_base: bool = False, fixed_face: int = 0, weights: Weights = Weights(),
                options: LMOptions = FLEXION_OPTIONS, tol: float = FLEXION_TOL,
                strategy: str = "staged", polish: Optional[PolishOptions] = PolishOptions(),
                callback: Optional[Callable] = None) -> FlexionResult:
    """Extrapolation from a 2nd order flexible mesh (3.5.1).

    Parameters
    ----------
    mesh : QuadMesh (or MeshSequence: its position 0 and its derivatives).
    times : (n,) float, the instants ``t_1, ..., t_n`` (non-zero); the result
        has ``n + 1`` positions ``M_0, M(t_1), ..., M(t_n)``, M_0 first.
    velocities, accelerations : (nV, 3) the derivatives of ``M_0`` (default:
        those stored in a MeshSequence; they are required).
    free_base : optimise M_0 too (default False: "all M_i are isometric to
        M_0", M_0 held exactly as given).
    polish : PolishOptions of the final polish (None: LM only).
    """
    seq = sequence_input(mesh)
    _check_order(order)
    _check_tol(tol)
    V, F = seq.positions[0], seq.faces
    if velocities is None:
        velocities = None if seq.velocities is None else seq.velocities[0]
    if accelerations is None:
        accelerations = None if seq.accelerations is None else seq.accelerations[0]
    if velocities is None:
        raise MeshError("extrapolate needs the velocities of M_0 (compute them with "
                        "scenarios.flexion_derivatives)")
    D1 = np.asarray(velocities, dtype=np.float64)
    D2 = np.zeros_like(D1) if accelerations is None else np.asarray(accelerations, dtype=np.float64)
    for name, D in (("velocities", D1), ("accelerations", D2)):
        if D.shape != V.shape or not np.all(np.isfinite(D)):
            raise MeshError(f"{name} must be a finite array of shape {V.shape}, got {D.shape}")
    t = np.asarray(times, dtype=np.float64).ravel()
    if t.size < 1 or not np.all(np.isfinite(t)) or np.any(t == 0):
        raise MeshError("times must be at least one finite, non-zero instant")
    P = np.concatenate([V[None], V + t[:, None, None] * D1 + 0.5 * t[:, None, None] ** 2 * D2])
    opts = SequenceOptions(reference=0, fixed=() if free_base else (0,), order=order,
                           fixed_face=fixed_face, weights=weights, lm=options, tol=tol,
                           strategy=strategy, polish=polish)
    return solve_sequence(P, F, seq.grid_shape, opts, callback=callback, method="extrapolate",
                          meta={"times": np.concatenate([[0.0], t])})


def default_handle(F, V) -> Tuple[int, int]:
    """Two far-apart vertices sharing no face: the pair of largest distance in
    ``V`` (nV, 3) among vertex pairs not in a common face."""
    F = np.asarray(F)
    nV = V.shape[0]
    share = np.zeros((nV, nV), dtype=bool)
    for a in range(4):
        for b in range(4):
            share[F[:, a], F[:, b]] = True
    D = np.linalg.norm(V[:, None] - V[None], axis=2)
    D[share] = -1.0
    i, j = np.unravel_index(np.argmax(D), D.shape)
    if D[i, j] < 0:
        raise MeshError("every vertex pair shares a face: no handle pair exists")
    return (int(min(i, j)), int(max(i, j)))


def moving_handle(F, V) -> Optional[Tuple[int, int]]:
    """The vertex pair (not in a common face) whose distance the mesh's first-order flexion changes
    fastest relative to the distance squared, ``|<V_i - V_j, U_i - U_j>| / |V_i - V_j|^2`` (2.3: ``U``
    the non-trivial infinitesimal flexion of (13), numeric.infinitesimal).  None unless the mesh has
    exactly one.  A handle for a mesh whose farthest pair (:func:`default_handle`) barely moves to
    first order, where a continuation in that distance stalls at once (measured on refined axial
    T-nets: relative rate 0.02 of the largest, notes/design3.md)."""
    from .infinitesimal import infinitesimal_flexibility
    F = np.asarray(F)
    inf = infinitesimal_flexibility(V, F)
    if inf.n_nontrivial != 1:
        return None
    U = inf.basis[0]
    D = V[:, None] - V[None]
    rate = np.abs(np.sum(D * (U[:, None] - U[None]), axis=2)) / np.maximum(np.sum(D * D, axis=2), 1e-300)
    for a in range(4):
        for b in range(4):
            rate[F[:, a], F[:, b]] = -1.0
    i, j = np.unravel_index(np.argmax(rate), rate.shape)
    if rate[i, j] <= 0:
        return None
    return (int(min(i, j)), int(max(i, j)))


def handle_distances(d0: float, n_positions: int, rel_range: float) -> Tuple[np.ndarray, int]:
    """Sweep of handle distances around ``d0``: ``n_positions`` values from
    ``d0 (1 - rel_range)`` to ``d0 (1 + rel_range)``, one of them ``d0``
    itself (the given mesh).  Returns ``(distances ascending, index of d0)``."""
    if n_positions < 2:
        raise MeshError(f"handle-driven flexion needs at least 2 positions, got {n_positions}")
    if not (np.isfinite(rel_range) and 0 < rel_range < 1):
        raise MeshError(f"handle range must be in (0, 1), got {rel_range}")
    below = (n_positions - 1) // 2
    above = n_positions - 1 - below
    lo = d0 * (1 - rel_range * np.arange(below, 0, -1) / max(below, 1))
    hi = d0 * (1 + rel_range * np.arange(1, above + 1) / above)
    return np.concatenate([lo, [d0], hi]), below


def _handle_targets(V, F, handle, n_positions, rel_range, distances):
    """The handle pair and its target distances (ascending, d0 among them) and d0's index."""
    nV = V.shape[0]
    i, j = default_handle(F, V) if handle is None else (int(handle[0]), int(handle[1]))
    check_handle(F, nV, i, j)
    d0 = float(np.linalg.norm(V[i] - V[j]))
    if distances is None:
        dist, ref = handle_distances(d0, n_positions, rel_range)
    else:
        dd = np.asarray(distances, dtype=np.float64).ravel()
        if dd.size < 1 or not np.all(np.isfinite(dd)) or np.any(dd <= 0):
            raise MeshError("handle distances must be positive finite numbers")
        dist, ref = np.concatenate([[d0], dd]), 0
    return i, j, dist, ref


def handle_flexion(mesh, handle: Optional[Tuple[int, int]] = None, n_positions: int = 20,
                   rel_range: float = 0.05, distances=None, *, order: int = 2,
                   fixed_face: int = 0, weights: Weights = Weights(),
                   options: LMOptions = FLEXION_OPTIONS, tol: float = FLEXION_TOL,
                   init: str = "copies", free_base: bool = False, fix_base: Optional[bool] = None,
                   strategy: str = "staged",
                   planar: bool = False, polish: Optional[PolishOptions] = PolishOptions(),
                   continuation: ContinuationOptions = ContinuationOptions(),
                   callback: Optional[Callable] = None) -> FlexionResult:
    """Handle-driven flexion (3.5.2).

    Parameters
    ----------
    mesh : QuadMesh (or the first position of a MeshSequence): M_0.
    handle : (i, j) vertices not in one face (default :func:`default_handle`).
    n_positions, rel_range : the sweep of :func:`handle_distances` (M_0 among
        them at its own distance), unless ``distances`` (N,) gives the targets
        explicitly (then M_0 is added in front with its own distance).
    free_base : False (default): M_0 is held exactly and the flexion traced by
        continuation (numeric.continuation; ``continuation`` its options),
        then the derivatives polished (numeric.polish).  Targets that cannot
        be reached are left out and ``success`` is False with the reason
        (``meta["unreached"]``).  True: every mesh free, solved by LM
        (``options``, ``strategy``, ``init``, ``planar`` apply) and polished
        with the shape free; the moved M_0's distance to the input is in
        ``meta["base_change"]`` (largest vertex distance over the bbox
        diagonal) and ``meta["input_length_error"]``.
    fix_base : the former keyword, ``fix_base=b`` means ``free_base=not b``.
    init : free base only: ``"copies"`` (every ``M_k = M_0``) or
        ``"derivatives"`` (``M_k = M_0 + t_k \\dot v + t_k^2/2 \\ddot v``, ``t_k``
        solving the handle constraint to 2nd order).
    planar : free base only: keep faces planar (face normals of (20); set
        ``weights.pl``, ``weights.n1``).  With M_0 held, isometric faces are
        congruent: planar faces stay planar by construction
        (``meta["planarity"]`` measures it).

    The result orders positions by handle distance; ``result.reference`` is
    the index of M_0.
    """
    seq = sequence_input(mesh)
    _check_order(order)
    _check_tol(tol)
    V, F = seq.positions[0], seq.faces
    if fix_base is not None:
        free_base = not fix_base
    i, j, dist, ref = _handle_targets(V, F, handle, n_positions, rel_range, distances)
    meta = {"handle": (i, j), "distances": dist}
    if free_base:
        P = _free_base_start(V, F, i, j, dist, ref, init, fixed_face, weights)
        # the start accelerations from D1's SVD where that applies (numeric.sequence.start.
        # truncated_accelerations; Table 1's 5/23l: the same outputs, its LSQR's 27 ms saved; flex11)
        opts = SequenceOptions(reference=ref, fixed=(), order=order, fixed_face=fixed_face,
                               weights=weights, lm=options, tol=tol, strategy=strategy,
                               planar=planar, polish=polish, start_accelerations="truncated")
        return solve_sequence(P, F, seq.grid_shape, opts, handle=(i, j, dist), callback=callback,
                              method="handle", meta=meta)
    return _handle_by_continuation(V, F, seq.grid_shape, i, j, dist, order, fixed_face, weights,
                                   tol, polish, continuation, meta, callback)


def _free_base_start(V, F, i, j, dist, ref, init, fixed_face, weights):
    """Start positions of the free-base handle flexion (see ``init``)."""
    N = dist.size
    if init == "copies":
        return np.repeat(V[None], N, axis=0)
    if init != "derivatives":
        raise MeshError(f"init must be 'derivatives' or 'copies', got {init!r}")
    s = mesh_scale(V, F)
    D1, D2 = initial_derivatives(V / s, F, 2, fixed_face, weights)
    D1, D2 = D1 * s, D2 * s
    e, de, dde = V[i] - V[j], D1[i] - D1[j], D2[i] - D2[j]
    a, b = de @ de + e @ dde, 2.0 * (e @ de)
    d0 = dist[ref]
    t = np.array([_small_root(a, b, d0 * d0 - d * d) for d in dist])
    P = V[None] + t[:, None, None] * D1 + 0.5 * t[:, None, None] ** 2 * D2
    P[ref] = V
    return P


def _handle_by_continuation(V, F, grid_shape, i, j, dist, order, fixed_face, weights, tol,
                            polish, continuation, meta, callback=None):
    """M_0 held: continuation through the targets, then the derivatives."""
    t0 = time.perf_counter()
    cont = handle_continuation(V, F, (i, j), dist,
                               options=replace(continuation, fixed_face=fixed_face), callback=callback)
    P, ref = cont.positions, cont.reference
    meta = dict(meta, distances=cont.distances, continuation=(
        f"{cont.steps} steps, {cont.rejected} rejected, {cont.corrector_iterations} corrector "
        f"iterations, {cont.time:.2f} s"))
    if not cont.complete:
        missing = np.sort(np.asarray(dist))[~cont.reached]
        meta["unreached"] = (f"{missing.size} of {dist.size} handle distances not reached "
                             f"({missing.min():.6g} .. {missing.max():.6g}): {cont.reason}")
    pol, d1, d2 = None, None, None
    s = mesh_scale(V, F)
    if P.shape[0] >= 2 and (order >= 1 or polish is not None):
        # M_0 held: the dense steps and derivatives through the pivoted QR where it certifies the SVD's
        # rank, as the certified loop's polish of a held sequence (qmm.pipelines.polishing; the same
        # rank, the same results to rounding: 5/23l's polish 96 -> 72 ms CPU, notes/close8.md)
        po = replace(polish or PolishOptions(), order=order, fixed_face=fixed_face, dense_qr=True)
        pol = polish_sequence(P, F, reference=ref, handle=(i, j, cont.distances), options=po)
        meta["polish"] = pol.summary()
        P = pol.positions
        d1 = None if pol.velocities is None else pol.velocities / s
        d2 = None if pol.accelerations is None else pol.accelerations / s
    opts = SequenceOptions(reference=ref, order=order, fixed_face=fixed_face, weights=weights, tol=tol)
    sol = Solution(P / s, d1, d2, held={ref: V}, polish=pol, continuation=cont)
    res = make_result("handle", V, F, grid_shape, s, opts, sol, handle=(i, j, cont.distances),
                      meta=meta, elapsed=time.perf_counter() - t0)
    if pol is not None and res.sequence is not None:
        # what the certified loop's polish needs to know that this sequence is polished (its arrays)
        stamp_sequence(res.sequence, pol, po, handle=True)
    return res


def _small_root(a: float, b: float, c: float) -> float:
    """Root of ``a t^2 + b t + c`` of least modulus (linear root if none is real)."""
    if c == 0:
        return 0.0
    if abs(a) > 1e-14 * max(abs(b), 1e-300):
        disc = b * b - 4 * a * c
        if disc >= 0:
            r = np.roots([a, b, c]).real
            return float(r[np.argmin(np.abs(r))])
    return float(-c / b) if b != 0 else 0.0


def interpolate(first, last=None, n_positions: int = 20, *, order: int = 2, fixed_face: int = 0,
                weights: Weights = Weights(), options: LMOptions = FLEXION_OPTIONS,
                tol: float = FLEXION_TOL, strategy: str = "staged",
                polish: Optional[PolishOptions] = PolishOptions(), schedule=ANCHOR_SCHEDULE,
                callback: Optional[Callable] = None, start: str = "auto") -> FlexionResult:
    """Interpolation between two positions (3.5.3), all meshes free.

    Parameters
    ----------
    first, last : QuadMesh each, or ``first`` a MeshSequence whose first and
        last positions are used (``last`` omitted).
    n_positions : N >= 2; ``M_k = (1 - k/(N-1)) M + k/(N-1) M'`` initially,
        then ``E_iso(M_0, M_1) + ... + E_iso(M_0, M_{N-1})`` (+ ``E_flex,k`` of
        every mesh) minimised over all of them, the given two included, and
        polished with the shape free.
    schedule : decreasing weights of the anchors of the end meshes to the
        given pair (numeric.interpolation: they exclude the trivial solution).
    start : "closure" (3x3 meshes only: the two phases of
        numeric.interpolation.closure_interpolation -- the shape made exactly
        flexible first, then its flexion traced towards the second mesh and
        polished), "anchored" (the anchored LM of every mesh free, then the
        shape-free polish), or "auto" (closure for a 3x3 mesh, anchored when
        its first phase finds no usable flexible mesh, and for other meshes).
        The first phase tries the flexible meshes of
        numeric.closure.flexible_candidates in turn (isogonal starts, then the
        general one) and keeps the first whose polish converges (else the first).
    """
    if last is None:
        seq = sequence_input(first)
        if seq.n_positions < 2:
            raise MeshError("interpolate needs two positions (the first and last of the input); got 1")
        A, B, F, gs = seq.positions[0], seq.positions[-1], seq.faces, seq.grid_shape
    else:
        sa, sb = sequence_input(first), sequence_input(last)
        if not np.array_equal(sa.faces, sb.faces):
            raise MeshError("interpolate: the two positions have different faces")
        A, B, F, gs = sa.positions[0], sb.positions[0], sa.faces, sa.grid_shape
    if int(n_positions) < 2:
        raise MeshError(f"interpolation needs N >= 2 positions, got {n_positions}")
    _check_order(order)
    _check_tol(tol)
    if start not in ("auto", "closure", "anchored"):
        raise MeshError(f"start must be auto, closure or anchored, got {start!r}")
    opts = SequenceOptions(reference=0, fixed=(), order=order, fixed_face=fixed_face,
                           weights=weights, lm=options, tol=tol, strategy=strategy, polish=polish)
    note = None
    if start != "anchored" and is_3x3(F, gs):
        if callable(getattr(callback, "stage", None)):
            callback.stage("interpolate: shape made flexible (closure of the vertex chain)")
        first = None
        for res, cl in closure_candidates(A, B, F, gs, int(n_positions), opts):
            if res.exact:
                return res
            first = first or res
        if first is not None:
            return first
        note = "two-phase start not used: no flexible mesh found near the first position"
        if start == "closure":
            raise MeshError(f"interpolate: {note}")
    elif start == "closure":
        raise MeshError("interpolate: start 'closure' needs a 3x3 mesh (4 x 4 vertices)")
    res = anchored_interpolation(A, B, F, gs, int(n_positions), opts, schedule=schedule,
                                 callback=callback)
    if note is not None:
        res = replace(res, meta=dict(res.meta, closure=note))
    return res
