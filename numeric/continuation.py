"""Handle-driven flexion (3.5.2) of the given mesh by continuation in the handle distance.

For an exactly flexible M_0 every position at handle distance ``d`` is an
exactly solvable problem: the positions isometric to M_0 (c_len (10), c_vol
(11)) form a curve (times the rigid motions), and fixing ``|v_i - v_j| = d``
cuts it in isolated points.  So the flexion is traced, M_0 held exactly as
given, by a predictor-corrector continuation in ``d`` (Allgower & Georg,
*Introduction to Numerical Continuation Methods*, ch. 2):

- predictor: along the tangent of the curve -- at M_0 the mechanism's
  velocity (the non-trivial infinitesimal flexion of (13), numeric.polish.
  flexion_basis, the combination that changes the handle fastest when there
  are several), scaled to the step in ``d``; further on the secant (two
  points) or the quadratic (three points) through the last positions;
- corrector: numeric.polish.correct_position, Gauss-Newton with
  minimum-norm steps on c_len, c_vol and the handle constraint, to E_max
  ``<= options.corrector.emax_goal`` (1e-13); the steps through the sparse
  normal equations (``step="normal"``, Tikhonov ``mu -> 0``: numeric.polish,
  "Steps") rather than the dense SVD, which was half the continuation's CPU
  (row 5/23l of benchmarks/flex_table1.py: 48 SVDs of 177 x 108, 86 of 160 ms;
  with "normal" 0.32 -> 0.17 s, the same 19 steps and 46 corrector iterations,
  the positions the same up to a rigid motion of each (9e-5 of the bbox: the
  Tikhonov steps' rounding along the rigid motions, which no constraint
  fixes), 9e-15 after aligning them; notes/close8.md);
- adaptive step: a step is accepted when the corrector converged within
  ``corrector.max_iterations`` and moved the prediction by less than
  ``options.max_correction`` of the step (otherwise it may have jumped to
  another branch); the step grows by ``grow`` after an easy step and halves
  after a rejection; targets are hit exactly.

It stops with a reason when a requested distance cannot be reached: M_0 has
no non-trivial infinitesimal flexion (rigid to first order), the handle
distance has an extremum on the flexion (its rate along the tangent vanishes:
further distances are not on this flexion near M_0), or the step fell below
``min_step`` (a singular position or the end of the flexion's reach).
Collisions of the surface are not checked.

Libraries: not measured against one.  The continuation packages of the
field (PyDSTool's PyCont, the AUTO family) trace solution curves of square
systems ``f(x, lambda) = 0`` with pseudo-arclength steps; here the system is
underdetermined and rank-deficient (the rigid motions, redundant c_vol rows)
and the parameter is the handle distance itself, which the minimum-norm
corrector of numeric.polish handles directly, so the loop is written here
(about 100 lines).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
import numpy as np

from .errors import MeshError
from .polish import PolishOptions, correct_position, flexion_basis
from .scenarios import mesh_scale
from .tolerances import (CONTINUATION_GROW, CONTINUATION_INITIAL_STEP, CONTINUATION_MAX_CORRECTION,
                         CONTINUATION_MAX_STEP, CONTINUATION_MAX_STEPS, CONTINUATION_MIN_RATE,
                         CONTINUATION_MIN_STEP, CORRECTOR_MAX_ITERATIONS)

__all__ = ["ContinuationOptions", "ContinuationResult", "handle_continuation", "CORRECTOR_STEP"]

#: The corrector's minimum-norm step (numeric.polish.PolishOptions.step; module docstring): the sparse
#: normal equations.  "svd" is the dense truncated SVD of the code before notes/close8.md.
CORRECTOR_STEP = "normal"


@dataclass(frozen=True)
class ContinuationOptions:
    """Steps are relative changes of the handle distance (units: ``d_0``).

    initial_step, min_step, max_step : first, smallest and largest step.
    grow : factor after a step whose corrector needed at most 3 iterations.
    max_correction : largest corrector displacement relative to the
        predictor's step (larger: rejected, possibly another branch).
    max_steps : accepted + rejected steps in all.
    fixed_face : the face f_0 held in the velocities of the first predictor (18).
    corrector : PolishOptions of the corrector (order ignored; its step :data:`CORRECTOR_STEP`).
    """

    initial_step: float = CONTINUATION_INITIAL_STEP
    min_step: float = CONTINUATION_MIN_STEP
    max_step: float = CONTINUATION_MAX_STEP
    grow: float = CONTINUATION_GROW
    max_correction: float = CONTINUATION_MAX_CORRECTION
    max_steps: int = CONTINUATION_MAX_STEPS
    fixed_face: int = 0
    corrector: PolishOptions = PolishOptions(order=0, max_iterations=CORRECTOR_MAX_ITERATIONS, step=CORRECTOR_STEP)


@dataclass(frozen=True)
class ContinuationResult:
    """positions : (n, nV, 3) input units, the targets reached in ascending
    distance (M_0 among them); distances : (n,) their targets; reference :
    index of M_0 in them; reached : (N,) bool per requested target (ascending);
    steps, rejected : predictor-corrector steps accepted / rejected;
    corrector_iterations : Gauss-Newton iterations in all; reason : '' when
    every target was reached, else why not (per direction)."""

    positions: np.ndarray
    distances: np.ndarray
    reference: int
    reached: np.ndarray
    steps: int
    rejected: int
    corrector_iterations: int
    time: float
    reason: str

    @property
    def complete(self) -> bool:
        return bool(self.reached.all())


def _tangent(X, F, i, j, fixed_face):
    """The mechanism's velocity at ``X`` that changes the handle distance
    fastest, with its rate ``d|v_i - v_j| / dt`` (1 for the returned vector),
    or ``(None, why)``."""
    B, sv = flexion_basis(X, F, fixed_face)
    if B.shape[0] == 0:
        return None, (f"no non-trivial infinitesimal flexion (13) (smallest singular value "
                      f"{sv[0]:.1e}): the mesh is rigid to first order")
    e = X[i] - X[j]
    e = e / np.linalg.norm(e)
    rates = np.einsum("k,bk->b", e, B[:, i] - B[:, j])          # per basis vector
    nr = float(np.linalg.norm(rates))
    if nr < CONTINUATION_MIN_RATE:
        return None, (f"the handle distance is stationary along every infinitesimal flexion "
                      f"(rate {nr:.1e}): an extremum of the distance on the flexion")
    v = np.einsum("b,bvk->vk", rates / nr, B)
    return v / nr, ""


class _Tangents:
    """:func:`_tangent` at the positions of one continuation, M_0's computed once: both directions
    start at M_0 (the same array, the same call, so the same bits), and where M_0 is rigid to first
    order both stop there with the same reason -- one flexion basis (an SVD of the rigidity matrix)
    instead of two (row 5/23l of benchmarks/flex_table1.py: the given mesh's failed attempt and the
    moved M_0's continuation each computed it twice)."""

    def __init__(self, V, F, i, j, fixed_face):
        self.V, self.F, self.i, self.j, self.fixed_face = V, F, i, j, fixed_face
        self._at_start = None

    def __call__(self, X):
        if X is not self.V:
            return _tangent(X, self.F, self.i, self.j, self.fixed_face)
        if self._at_start is None:
            self._at_start = _tangent(self.V, self.F, self.i, self.j, self.fixed_face)
        return self._at_start


def _predict(X, F, hist, d_next, i, j, fixed_face, tangent=None):
    """Prediction at handle distance ``d_next`` from the accepted ``hist``
    (list of (d, X), nearest last): tangent, secant or quadratic.  ``tangent``:
    a :class:`_Tangents` of the continuation (default: :func:`_tangent` at ``X``)."""
    ds = np.array([h[0] for h in hist[-3:]])
    Xs = [h[1] for h in hist[-3:]]
    if len(hist) == 1:
        v, why = _tangent(X, F, i, j, fixed_face) if tangent is None else tangent(X)
        if v is None:
            return None, why
        return X + (d_next - ds[-1]) * v, ""
    w = np.ones(len(ds))
    for a in range(len(ds)):                                      # Lagrange weights at d_next
        for b in range(len(ds)):
            if a != b:
                w[a] *= (d_next - ds[b]) / (ds[a] - ds[b])
    return sum(wa * Xa for wa, Xa in zip(w, Xs)), ""


def _march(V, F, i, j, targets, sign, s, opts, counts, callback=None, tangent=None):
    """Positions at ``targets`` (all on one side of d_0, ordered away from it),
    scaled units; returns (list of positions reached, reason).  ``tangent``: the
    continuation's :class:`_Tangents` (shared by both directions; default: a new one)."""
    tangent = _Tangents(V, F, i, j, opts.fixed_face) if tangent is None else tangent
    d0 = float(np.linalg.norm(V[i] - V[j]))
    hist = [(d0, V)]
    out = []
    step = opts.initial_step
    k = 0
    while k < len(targets):
        if counts["steps"] + counts["rejected"] >= opts.max_steps:
            return out, f"step limit {opts.max_steps} reached at handle distance {hist[-1][0] * s:.6g}"
        d, X = hist[-1]
        d_next = d + sign * step * d0
        hit = sign * (d_next - targets[k]) >= 0
        if hit:
            d_next = targets[k]
        P, why = _predict(X, F, hist, d_next, i, j, opts.fixed_face, tangent)
        if P is None:
            return out, f"at handle distance {d * s:.6g}: {why}"
        Xc, rep = correct_position(P, V, F, handle=(i, j, d_next), options=opts.corrector, scale=1.0)
        counts["corrector"] += rep.iterations
        moved = float(np.linalg.norm(Xc - P))
        span = float(np.linalg.norm(P - X)) + 1e-12
        if rep.converged and moved <= opts.max_correction * span:
            counts["steps"] += 1
            hist.append((d_next, Xc))
            if hit:
                out.append(Xc)
                k += 1
                if callback is not None:
                    callback(k, len(targets), f"handle distance {d_next * s:.6g} reached")
            if rep.iterations <= 3:
                step = min(opts.max_step, step * opts.grow)
            continue
        counts["rejected"] += 1
        step *= 0.5
        if step < opts.min_step:
            v, why = tangent(X)
            if v is None:
                extra = f": {why}"
            elif rep.converged:
                extra = (f": the corrector lands {moved / span:.0f} predictor steps away (another "
                         "branch): a turning point of the handle distance or a singular position")
            else:
                extra = (f" (last corrector {rep.status} at ||c|| {rep.residual:.1e}): a singular "
                         "position or the end of the flexion's reach")
            return out, (f"cannot continue beyond handle distance {d * s:.6g} (step below "
                         f"{opts.min_step:.0e} d_0){extra}")
    return out, ""


def handle_continuation(V, F, handle, distances, *,
                        options: ContinuationOptions = ContinuationOptions(),
                        callback=None) -> ContinuationResult:
    """Trace the flexion of ``V`` (nV, 3) (held exactly) through the handle
    ``distances`` (module docstring).

    V : M_0; F : (nF, 4); handle : (i, j) vertices sharing no face;
    distances : (N,) positive targets (input units, any order; d_0 = |v_i - v_j|
    may be among them); callback : progress ``(k, n, note)`` after every
    target reached (each direction counts from 1).  Returns a
    :class:`ContinuationResult`.
    """
    t0 = time.perf_counter()
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    i, j = int(handle[0]), int(handle[1])
    d_all = np.sort(np.asarray(distances, dtype=np.float64).ravel())
    if d_all.size < 1 or not np.all(np.isfinite(d_all)) or np.any(d_all <= 0):
        raise MeshError("handle distances must be positive finite numbers")
    if not 0 <= options.fixed_face < F.shape[0]:
        raise MeshError(f"fixed face {options.fixed_face} outside 0..{F.shape[0] - 1}")
    s = mesh_scale(V, F)
    Vs = V / s
    d0 = float(np.linalg.norm(V[i] - V[j])) / s               # as the targets are: M_0's own one matches exactly
    ds = d_all / s
    at0 = np.isclose(ds, d0, rtol=1e-14, atol=0.0)
    up, down = ds[(ds > d0) & ~at0], ds[(ds < d0) & ~at0][::-1]
    counts = {"steps": 0, "rejected": 0, "corrector": 0}
    tangent = _Tangents(Vs, F, i, j, options.fixed_face)     # M_0's tangent once for both directions
    hi, why_up = _march(Vs, F, i, j, up, +1, s, options, counts, callback, tangent)
    lo, why_down = _march(Vs, F, i, j, down, -1, s, options, counts, callback, tangent)
    reached_d = np.concatenate([down[:len(lo)][::-1], [d0], up[:len(hi)]])
    Ps = np.stack(lo[::-1] + [Vs] + hi) * s
    ref = len(lo)
    Ps[ref] = V                                               # M_0 exactly as given
    reached = np.zeros(d_all.size, dtype=bool)
    reached[at0] = True
    for d in reached_d:
        reached |= np.isclose(ds, d, rtol=1e-14, atol=0.0)
    why = "; ".join(w for w in (("increasing: " + why_up) if why_up else "",
                                ("decreasing: " + why_down) if why_down else "") if w)
    if not at0.any():              # M_0's own distance was not requested: drop it
        Ps = np.delete(Ps, ref, axis=0)
        reached_d = np.delete(reached_d, ref)
        ref = -1
    return ContinuationResult(positions=Ps, distances=reached_d * s, reference=ref, reached=reached,
                              steps=counts["steps"], rejected=counts["rejected"],
                              corrector_iterations=counts["corrector"],
                              time=time.perf_counter() - t0, reason=why)
