"""Interpolation between two positions (3.5.3) without collapse to the trivial solution.

The paper frees every mesh, the given two included, and minimises
``E_iso(M_0, M_1) + ... + E_iso(M_0, M_{N-1})`` (+ ``E_flex,k``).  From the
straight path between a mesh and a deformed copy, LM then slides to the
trivial solution: every mesh congruent to M_0 (measured: random skew 3x3
pairs with a 2 % deformation end "congruent to M_0").  Here the trivial
solution is excluded by construction:

- the distance of one vertex pair sharing no face (:func:`motion_handle`:
  the pair whose distance changes most, relatively, from the first given
  mesh to the second) is prescribed in every mesh, interpolated linearly
  between its two given values (the handle constraint of 3.5.2): congruent
  meshes cannot meet it;
- the two end meshes are anchored to the given pair (numeric.residuals.
  CAnchor, a point-to-point closeness (19)) with a decreasing weight
  (``ANCHOR_SCHEDULE``, one staged LM solve per weight, each from the
  previous one, the last with weight 0: the paper's energy plus the
  handle, run to E_max <= INTERPOLATION_LM_GOAL), so that the sequence
  stays near the given pair;
- the final polish (numeric.polish, shape free, with the handle) solves the
  exact constraints by minimum-norm steps, which move the sequence as little
  as possible.

Measured (benchmarks/interpolate_rate.py, 20 random skew 3x3 pairs with a 2 %
deformation, N = 20), the anchored LM alone: 13 give a non-trivial sequence
at LM precision, 5 certify flexible at the certifier's default tolerance; the
others stall in the polish at a least-squares minimum -- a random skew 3x3
is rigid, and an exactly flexible mesh is not always within reach.  For a
3x3 the two-phase start (:func:`closure_candidates`: a flexible mesh first,
numeric.closure's isogonal start) is the default; with each candidate judged
by the certificate (qmm.pipelines.interpolation) 40 of 40 pairs certify
flexible (notes/interp3.md).  Pairs of positions of a flexible mesh
(catalogue) interpolate exactly and certify flexible (5 of 5).

The result records how far the end meshes ended from the given pair
(``meta["end_distance"]``: largest vertex distance over the bbox diagonal,
for M_0 and M_{N-1}) and the runs (``meta["schedule"]``).
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .closure import ClosureOptions, chain_positions, flexible_candidates, make_flexible, _trace
from .linkage import rigid_fit
from .polish import PolishOptions, polish_sequence, stamp_sequence
from .scenarios import mesh_scale
from .sequence.driver import solve_sequence
from .sequence.options import SequenceOptions
from .sequence.result import FlexionResult, Solution, make_result
from .tolerances import (ANCHOR_SCHEDULE, CLOSURE_USABLE_GAP, INTERPOLATION_LM_GOAL,
                         INTERPOLATION_MIN_SPAN, INTERPOLATION_SCAN_STEP)

__all__ = ["anchored_interpolation", "closure_interpolation", "closure_candidates", "motion_handle",
           "end_distances"]


def _end_distance(P, A, B):
    diag = float(np.linalg.norm(A.max(0) - A.min(0)))
    return (float(np.linalg.norm(P[0] - A, axis=1).max() / diag),
            float(np.linalg.norm(P[-1] - B, axis=1).max() / diag))


def _rigid_distance(X, Y, diag):
    """Largest vertex distance of ``X`` (.., nV, 3) to ``Y`` after the best
    rigid motion of X onto Y, over ``diag``."""
    R, t, _ = rigid_fit(X, np.broadcast_to(Y, np.shape(X)))
    Xf = np.einsum("...ij,...kj->...ki", R, X) + t[..., None, :]
    return np.linalg.norm(Xf - Y, axis=-1).max(axis=-1) / diag


def end_distances(P, A, B) -> dict:
    """How far the end meshes of ``P`` (N, nV, 3) are from the given pair
    ``A``, ``B``: the largest vertex distance over the bbox diagonal of ``A``,
    as placed (``end_distance``) and up to a rigid motion (``end_distance_rigid``)."""
    diag = float(np.linalg.norm(A.max(0) - A.min(0)))
    return {"end_distance": _end_distance(P, A, B),
            "end_distance_rigid": (float(_rigid_distance(P[0], A, diag)),
                                   float(_rigid_distance(P[-1], B, diag)))}


def motion_handle(A, B, F):
    """The vertex pair sharing no face whose distance changes most (relative)
    from ``A`` to ``B`` (nV, 3): ``(i, j, d_A, d_B)``."""
    F = np.asarray(F)
    nV = A.shape[0]
    share = np.zeros((nV, nV), dtype=bool)
    for a in range(4):
        for b in range(4):
            share[F[:, a], F[:, b]] = True
    DA = np.linalg.norm(A[:, None] - A[None], axis=2)
    DB = np.linalg.norm(B[:, None] - B[None], axis=2)
    rel = np.abs(DB - DA) / np.where(DA > 0, DA, np.inf)
    rel[share | np.tri(nV, dtype=bool)] = -1.0
    i, j = np.unravel_index(np.argmax(rel), rel.shape)
    return int(i), int(j), float(DA[i, j]), float(DB[i, j])


def anchored_interpolation(A, B, F, grid_shape, n_positions: int, options: SequenceOptions,
                           schedule=ANCHOR_SCHEDULE, callback=None) -> FlexionResult:
    """Interpolation from ``A`` to ``B`` (nV, 3) through ``n_positions``
    meshes, every mesh free (module docstring).  ``options`` apply to every
    LM run; the polish (``options.polish``) runs after the last."""
    lam = np.linspace(0.0, 1.0, int(n_positions))[:, None, None]
    P = (1 - lam) * A[None] + lam * B[None]
    N = P.shape[0]
    i, j, dA, dB = motion_handle(A, B, F)
    handle = (i, j, dA + (dB - dA) * lam.ravel())
    anchors = ([0, N - 1], np.stack([A, B]))
    derivs, runs, total = None, [], 0
    for k, w in enumerate(schedule):
        last = k == len(schedule) - 1
        o = replace(options, anchor_weight=float(w), polish=options.polish if last else None)
        if last:
            o = replace(o, goal_margin=min(o.goal_margin, INTERPOLATION_LM_GOAL / o.tol))
        res = solve_sequence(P, F, grid_shape, o, derivatives=derivs, anchors=anchors,
                             handle=handle, callback=callback, method="interpolate")
        runs.append(f"anchor weight {w:.0e}: E_max {res.metrics.emax:.2e}, "
                    f"{res.meta['iterations']} LM iterations")
        total += int(res.meta["iterations"])
        P = res.positions
        if res.sequence is not None and res.sequence.velocities is not None:
            derivs = (res.sequence.velocities, res.sequence.accelerations)
    meta = dict(res.meta, schedule=tuple(runs), end_distance=_end_distance(res.positions, A, B),
                handle=(i, j), distances=handle[2], iterations=total)
    return replace(res, meta=meta)


# ----------------------------------------------------------------------------- two phases (3x3)

def _stretch_towards(X, B, back, forward):
    """Signed arclength in ``[-back, forward]`` along the chain of the flexible
    ``X`` whose position is nearest (up to rigid motion) to ``B``, at least
    INTERPOLATION_MIN_SPAN (or the longer side when the stretch is shorter)."""
    n = int(np.ceil(max(back, forward) / INTERPOLATION_SCAN_STEP))
    turns, _ = _trace(X[None], n, INTERPOLATION_SCAN_STEP)
    arc = (np.arange(2 * n + 1) - n) * INTERPOLATION_SCAN_STEP
    ok = np.all(np.isfinite(turns[0]), axis=1) & (arc >= -back) & (arc <= forward)
    diag = float(np.linalg.norm(X.max(0) - X.min(0)))
    d = np.full(arc.size, np.inf)
    d[ok] = _rigid_distance(chain_positions(X, turns[0][ok]), B, diag)
    k = int(np.argmin(d))
    s = float(arc[k])
    if abs(s) < INTERPOLATION_MIN_SPAN:
        side = 1.0 if s > 0 or (s == 0 and forward >= back) else -1.0
        s = side * min(INTERPOLATION_MIN_SPAN, forward if side > 0 else back)
    return s, float(d[k])


def _align_to(P, B, lam):
    """Rigid motions of the positions (N, nV, 3) growing with ``lam`` (N,) from
    the identity to the one that puts the last position best onto ``B``
    (positions stay isometric; the first is untouched when lam[0] = 0)."""
    from scipy.spatial.transform import Rotation
    R, t, _ = rigid_fit(P[-1], B)
    rv = Rotation.from_matrix(R).as_rotvec()
    c = P[-1].mean(axis=0)
    c_to = R @ c + t
    out = np.empty_like(P)
    for k, l in enumerate(lam):
        Rk = Rotation.from_rotvec(l * rv).as_matrix()
        ck = P[k].mean(axis=0)
        out[k] = (P[k] - ck) @ Rk.T + ck + l * (c_to - c)
    return out


def closure_interpolation(A, B, F, grid_shape, n_positions: int, options: SequenceOptions,
                          closure: ClosureOptions = ClosureOptions(), callback=None, phase1=None):
    """Interpolation of a 3x3 pair in two phases (module docstring): the shape
    of ``A`` made exactly flexible (numeric.closure.make_flexible), its
    flexion traced by pseudo-arclength continuation from the moved ``A``
    towards the position nearest ``B``, ``n_positions`` positions spread
    evenly in arclength, then the polish with that shape held.  Returns a
    FlexionResult, or None when the first phase does not reach
    CLOSURE_USABLE_GAP (the caller falls back to the anchored LM).  ``phase1``:
    a ClosureResult of phase 1 already computed (numeric.closure.flexible_candidates)."""
    t0 = time.perf_counter()
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    cl = make_flexible(A, F, grid_shape, closure) if phase1 is None else phase1
    if not cl.gap <= CLOSURE_USABLE_GAP:
        return None, cl
    X = cl.positions
    arc, near = _stretch_towards(X, B, cl.step[0] * cl.n_steps, cl.step[1] * cl.n_steps)
    N = int(n_positions)
    turns, _ = _trace(X[None], N - 1, abs(arc) / (N - 1))
    T = turns[0, N - 1:] if arc > 0 else turns[0, :N][::-1]
    if not np.all(np.isfinite(T)):
        return None, cl
    lam = np.linspace(0.0, 1.0, N)
    P = _align_to(chain_positions(X, T), B, lam)
    s = mesh_scale(X, F)
    po = replace(options.polish or PolishOptions(), order=options.order, fixed_face=options.fixed_face)
    # the shape held: the pivoted QR's steps and derivatives where it certifies the SVD's rank, as the
    # certified loop's polish of a held sequence (qmm.pipelines.polishing; the same results to rounding)
    used = replace(po, dense_qr=True)
    pol = polish_sequence(P, F, reference=0, free_shape=False, options=used)
    if not pol.converged:
        # phase 1 closed the chain to CLOSURE_USABLE_GAP only: let the shape move too
        free = polish_sequence(P, F, reference=0, free_shape=True, options=po)
        if free.converged or free.emax < pol.emax:
            pol, X, used = free, free.positions[0], po
    d1 = None if pol.velocities is None else pol.velocities / s
    d2 = None if pol.accelerations is None else pol.accelerations / s
    meta = {"closure": (f"shape made flexible: largest closure gap {cl.gap_start:.1e} -> {cl.gap:.1e} "
                        f"over -{cl.step[0] * cl.n_steps:.2f} .. +{cl.step[1] * cl.n_steps:.2f} rad in {cl.iterations} Gauss-Newton iterations, "
                        f"vertices moved <= {cl.moved:.3f} bbox diagonals"
                        + (f" ({cl.reason})" if cl.reason else "")),
            "closure_gap": cl.gap, "shape_change": cl.moved, "arclength": arc,
            "polish": pol.summary(), **end_distances(pol.positions, A, B)}
    opts = replace(options, reference=0)
    sol = Solution(pol.positions / s, d1, d2, held={0: X}, polish=pol)
    res = make_result("interpolate", A, F, grid_shape, s, opts, sol, meta=meta,
                      elapsed=time.perf_counter() - t0)
    if res.sequence is not None:
        stamp_sequence(res.sequence, pol, used)     # for the certified loop's polish (its arrays)
    return res, cl


def closure_candidates(A, B, F, grid_shape, n_positions: int, options: SequenceOptions,
                       closure: ClosureOptions = ClosureOptions(), starts=None, general: bool = True):
    """Two-phase interpolations of a 3x3 pair, one per flexible mesh of
    numeric.closure.flexible_candidates (isogonal starts nearest first, then
    the general start): a generator of ``(FlexionResult, ClosureResult)``, the
    caller judges them (numeric.flexion.interpolate: the first exact one;
    qmm.pipelines.interpolation: the first the certificate calls flexible)."""
    A = np.asarray(A, dtype=np.float64)
    kw = {} if starts is None else {"starts": int(starts)}
    for cl in flexible_candidates(A, F, grid_shape, closure, general=general, **kw):
        res, cl = closure_interpolation(A, B, F, grid_shape, n_positions, options, closure, phase1=cl)
        if res is not None:
            yield res, cl
