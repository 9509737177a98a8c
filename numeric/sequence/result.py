"""Stage 6 of the sequence solver: the result record (metrics, success).

:class:`FlexionResult` holds the sequence in input units, Table 1's isometry
metrics against M_0, the LM, continuation and polish records, and
``success``: ``E_max <= tol``, some position not congruent to M_0 (a trivial
flexion, 2.2.3, is no success) and no degenerate mesh.  ``exact`` says
whether the polish reached machine precision (numeric.polish).  The mesh's
fate is recorded in ``meta``: ``input_position`` is the index of the position
that *is* the input (None when the base was moved, ``free_base``), and
``base_change`` / ``input_length_error`` measure how far the moved M_0 and
the positions are from the input.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import MeshError
from ..lm import LMResult
from ..mesh import MeshSequence
from ..metrics import IsometryMetrics, face_pair_list, isometry_metrics, planarity, rigid_deviation
from ..tolerances import MIN_MOTION, MIN_PAIR_LENGTH
from .build import build_blocks, max_abs_constraints

__all__ = ["FlexionResult", "Solution", "make_result", "input_distance"]


@dataclass(frozen=True)
class FlexionResult:
    """A time-discrete flexion and how well it was reached.

    sequence : MeshSequence, positions in input units (velocities and
        accelerations of every position when ``order >= 1`` / ``2``); None
        when the solver produced a degenerate mesh (then ``success`` is False).
    positions : (N, nV, 3) the positions reached, valid meshes or not.
    lm : the last LM run (None when no LM ran: the handle continuation);
        ``meta["stages"]`` lists all runs and ``meta["iterations"]`` their
        total iterations.
    metrics : E_2 / E_max of Table 1 of every position against ``reference``.
    reference : index of M_0 in ``sequence`` (the mesh the E_iso terms use).
    motion : (N,) rigid deviation of each position from M_0 (0 = congruent).
    success : ``metrics.emax <= tol``, ``motion.max() >= MIN_MOTION``, no pair
        of vertices of a face shorter than ``MIN_PAIR_LENGTH`` mean edge
        lengths, and nothing left unreached (``meta["unreached"]``).
    polish : numeric.polish.PolishResult of the final stage, or None.
    continuation : numeric.continuation.ContinuationResult, or None.
    """

    method: str
    sequence: Optional[MeshSequence]
    positions: np.ndarray
    lm: Optional[LMResult]
    metrics: IsometryMetrics
    reference: int
    motion: np.ndarray
    tol: float
    success: bool
    time: float
    meta: dict = field(default_factory=dict, compare=False)
    polish: Optional[object] = None
    continuation: Optional[object] = None

    @property
    def iterations(self) -> int:
        """LM iterations of all stages (plus polish and corrector iterations)."""
        n = int(self.meta.get("iterations", 0 if self.lm is None else self.lm.iterations))
        if self.polish is not None:
            n += self.polish.iterations
        if self.continuation is not None:
            n += self.continuation.corrector_iterations
        return n

    @property
    def exact(self) -> bool:
        """The polish reached machine precision (E_max, (13), (15) at its targets)."""
        return bool(self.polish is not None and self.polish.converged)

    @property
    def reason(self) -> str:
        """Why ``success`` is False ('' when it is True)."""
        if self.success:
            return ""
        why = []
        if "unreached" in self.meta:
            why.append(self.meta["unreached"])
        if not self.metrics.emax <= self.tol:
            why.append(f"E_max {self.metrics.emax:.2e} > tol {self.tol:.0e}")
        if "invalid" in self.meta:
            why.append(f"degenerate mesh: {self.meta['invalid']}")
        if not self.motion.max() >= MIN_MOTION:
            why.append(f"positions are congruent to M_0 (motion {self.motion.max():.1e} < {MIN_MOTION:.0e})")
        tail = f" ({self.lm.termination.message})" if self.lm is not None else ""
        return "; ".join(why) + tail

    def summary(self) -> str:
        """One line: method, positions, iterations, E_2, E_max, time, verdict."""
        verdict = "ok" if self.success else "FAILED: " + self.reason
        ex = ", exact" if self.exact else ""
        return (f"{self.method}: {self.positions.shape[0]} positions, {self.iterations} iterations, "
                f"E_2 {self.metrics.e2:.2e}, E_max {self.metrics.emax:.2e}{ex}, {self.time:.2f} s, "
                f"{verdict}")


def input_distance(P, V_input, F) -> dict:
    """How far positions ``P`` (N, nV, 3) are from the input mesh ``V_input``
    in lengths: ``input_length_error``, the largest relative error of the
    face-pair lengths of any position against the input's (Table 1's E_max
    against the input, whatever M_0 the sequence ended with)."""
    pairs = face_pair_list(F)
    L0 = np.linalg.norm(V_input[pairs[:, 0]] - V_input[pairs[:, 1]], axis=1)
    L = np.linalg.norm(P[:, pairs[:, 0]] - P[:, pairs[:, 1]], axis=2)
    return {"input_length_error": float(np.max(np.abs(L - L0) / L0))}


def _derivative_residuals(Ps, F, d1, d2, order, fixed_face, weights):
    """Largest |c_fl,1|, |c_fl,2| (15) at the returned positions and derivatives."""
    if order == 0 or d1 is None:
        return ()
    lay, blocks, _ = build_blocks(Ps, F, reference=0, fixed=(), order=order, fixed_face=fixed_face,
                                  weights=weights, handle_s=None, D1=d1, D2=d2 if d2 is not None else d1,
                                  fix_positions=True)
    names = ("c_fl,1", "c_fl,2")                      # the problem's own numbers, the problem not built
    mc = max_abs_constraints(lay, blocks, names)
    return tuple(mc[k] for k in names if k in mc)


@dataclass(frozen=True)
class Solution:
    """What the solving stages hand to the result stage (scaled units).

    Ps : (N, nV, 3) positions; d1, d2 : derivatives or None; held : index ->
    exact input coordinates of the positions that were held (put back
    unscaled); lm : the last LM run or None; stages : (name, LMResult) of all
    runs; polish, continuation : their records or None."""

    Ps: np.ndarray
    d1: Optional[np.ndarray] = None
    d2: Optional[np.ndarray] = None
    held: dict = field(default_factory=dict)
    lm: Optional[LMResult] = None
    stages: tuple = ()
    polish: Optional[object] = None
    continuation: Optional[object] = None


def make_result(method: str, V_input, F, grid_shape, scale: float, options, sol: Solution, *,
                handle=None, meta=None, elapsed: float = 0.0) -> FlexionResult:
    """Assemble a :class:`FlexionResult` from a :class:`Solution`.  ``V_input``
    (nV, 3) is the given M_0 (the mesh whose fate ``meta`` records);
    ``options`` a numeric.sequence.options.SequenceOptions (reference, order,
    fixed_face, weights, tol); ``handle`` ``(i, j, distances)`` input units."""
    Ps, d1, d2, lm, stages = sol.Ps, sol.d1, sol.d2, sol.lm, sol.stages
    reference, order, tol = options.reference, options.order, options.tol
    meta = dict(meta or {})
    s = scale
    Pout = Ps * s
    for k, X in sol.held.items():
        Pout[k] = X
    N = Pout.shape[0]
    vel = None if d1 is None else d1 * s
    acc = None if (order < 2 or d2 is None) else d2 * s
    V_in = np.asarray(V_input, dtype=np.float64)
    bbox = float(np.linalg.norm(V_in.max(0) - V_in.min(0)))
    meta = dict(meta, scale=s, stages=[(name, r.short_report()) for name, r in stages],
                cost_histories={name: r.cost_history for name, r in stages},
                iterations=sum(r.iterations for _, r in stages),
                max_fl=_derivative_residuals(Ps, F, d1, d2, order, options.fixed_face, options.weights),
                base_change=float(np.linalg.norm(Pout[reference] - V_in, axis=1).max() / bbox),
                planarity=max(planarity(Pout[k], F)[1] for k in range(N)),
                input_position=reference if np.array_equal(Pout[reference], V_in) else None,
                **input_distance(Pout, V_in, F))
    if handle is not None:
        i, j, dist = handle
        got = np.linalg.norm(Pout[:, i] - Pout[:, j], axis=1)
        meta["handle_error"] = float(np.max(np.abs(got - dist) / dist))
    metrics = isometry_metrics(Pout, F, reference=reference)
    motion = rigid_deviation(Pout, reference=reference)
    try:
        seq = MeshSequence(Pout, F, grid_shape, velocities=vel, accelerations=acc,
                           meta={"method": method, "reference": reference,
                                 "input_position": meta["input_position"]})
    except MeshError as exc:   # the solver produced a degenerate position: a failure, not bad input
        seq = None
        meta["invalid"] = str(exc)
    pairs = face_pair_list(F)
    shortest = float(np.linalg.norm(Pout[:, pairs[:, 0]] - Pout[:, pairs[:, 1]], axis=2).min())
    meta["shortest_pair"] = shortest / s
    degenerate = shortest < MIN_PAIR_LENGTH * s
    if degenerate and seq is not None:
        meta["invalid"] = (f"a vertex pair of a face shrank to {shortest / s:.1e} mean edge "
                           f"lengths (< {MIN_PAIR_LENGTH:.0e}): a degenerate mesh")
    ok = bool(seq is not None and not degenerate and "unreached" not in meta
              and (lm is None or lm.termination.name != "NON_FINITE")
              and metrics.emax <= tol and motion.max() >= MIN_MOTION)
    return FlexionResult(method, seq, Pout, lm, metrics, reference, motion, tol, ok, elapsed, meta,
                         polish=sol.polish, continuation=sol.continuation)
