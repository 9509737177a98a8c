"""Stage 4 of the sequence solver: the staged Levenberg-Marquardt solve.

``strategy="joint"`` minimises the whole energy from the start.
``strategy="staged"`` (default) first initialises, then minimises the same
whole energy: (1) the positions alone (E_iso and the handle, no
derivatives), (2) the derivatives of every position with the positions of
(1) held fixed (E_flex,k), (3) everything jointly from there (at most
``joint_iterations``), and (4), only if (3) left ``E_max`` above its goal, the
positions alone again from the result of (3), derivatives kept.  (1) and (2)
give (3) a start near the solution set (the coupling of positions and
derivatives in (15) makes the joint problem hard from afar); (4) restores
isometry where the weighted sum of (3) settled for a compromise between
E_iso and E_flex,k.  If (1) reached its goal but (3)-(4) end above it, the
positions of (1) are returned with the derivatives of (2) (``fallback``): an
isometric sequence found is never lost.

Goals: near solutions these problems converge linearly (the solution sets are
singular: flexible meshes are special), so LM also stops as soon as the
sequence is good enough (numeric.sequence.build.sequence_goal): stage (1) at
``E_max <= POSITIONS_GOAL * goal_margin * tol``, stage (2) after at most
``DERIVATIVE_ITERATIONS`` iterations, the last stage at ``E_max <= goal_margin *
tol`` with every ``|c_fl,m|`` (15) at most ``flex_goal``.  When (1) reached
``E_max <= goal_margin * tol``, (2) stops as soon as the joint stage's goal holds
(the positions held: every ``|c_fl,m| <= flex_goal``), and (3) then starts at its
goal: measured (notes/flex6.md), row 5/23l's free solve 10 -> 1 derivative
iterations, a 4x4 skew mesh 3 -> 0, the polished outputs the same bits (the
polish refits the derivatives); where (1) does not reach it, (2) runs as before.  With
``start_accelerations="truncated"`` (the free-base handle flexion) stage (2) starts, where (1)
reached its goal, from the truncated-SVD accelerations (numeric.sequence.start.truncated_accelerations);
where (2) does not reach its goal from them it is run again from the LSQR start (forgotten: the
record and the result as without the option), and where (1) did not reach its goal the LSQR start
is taken at once (notes/flex11.md).  Every stage
rejects steps that leave the admissible set (numeric.admissible).  Exactness
is the polish's job (numeric.polish), not LM's.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from ..infinitesimal import first_order_rigidity
from ..lm import LMResult, Termination, levenberg_marquardt
from .build import admissible_test, build_problem, face_normals, sequence_goal
from .inputs import SequenceInput
from .options import POSITIONS_GOAL, SequenceOptions
from .start import fitted_derivatives, start_derivatives, truncated_start_derivatives

__all__ = ["LMStages", "solve_lm"]


@dataclass(frozen=True)
class LMStages:
    """What the LM stages reached (scaled units): positions ``Ps``, face
    normals (or None), derivatives ``d1``, ``d2`` (None below the order),
    ``stages`` ((name, LMResult) per run), ``final`` (the last run),
    ``fallback`` ('' or why the positions of stage (1) were returned) and
    ``rigid`` (``opts.rigid_stop``: the first-order rigidity proofs of every
    returned position when the solve stopped after stage (1), else ())."""

    Ps: np.ndarray
    normals: Optional[np.ndarray]
    d1: Optional[np.ndarray]
    d2: Optional[np.ndarray]
    stages: tuple
    final: LMResult
    fallback: str = ""
    rigid: tuple = ()


def _stage_callback(callback, name: str):
    """The progress callback for LM stage ``name``: ``callback.stage(name)`` when
    the callback offers it (``qmm.progress.Progress`` does: its lines then name
    the stage), else ``callback`` itself (called as ``callback(k, n, note)``)."""
    if callback is not None and callable(getattr(callback, "stage", None)):
        return callback.stage(name)
    return callback


class _Stager:
    """Runs LM stages of one sequence problem and keeps their records."""

    def __init__(self, inp: SequenceInput, opts: SequenceOptions, callback):
        self.inp, self.opts, self.callback = inp, opts, callback
        self.target = opts.goal_margin * opts.tol
        self.admissible = admissible_test(inp.F, inp.Ps, opts.admissible_fraction)
        self.stages = []
        self.normals = face_normals(inp.Ps, inp.F) if opts.planar else None

    def run(self, name, Ps, order, d1, d2, goal_emax=None, with_flex=False, iterations=None,
            fix_positions=False):
        o, inp = self.opts, self.inp
        lay, prob = build_problem(Ps, inp.F, reference=o.reference, fixed=o.fixed, order=order,
                                  fixed_face=o.fixed_face, weights=o.weights, handle_s=inp.handle_s,
                                  D1=d1, D2=d2, fix_positions=fix_positions,
                                  normals=None if fix_positions else self.normals,
                                  anchors=None if inp.anchors_s is None
                                  else (*inp.anchors_s, o.anchor_weight))
        lm = o.lm if iterations is None else replace(o.lm, max_iterations=min(o.lm.max_iterations,
                                                                                iterations))
        goal = None if goal_emax is None else self.goal(lay, prob, goal_emax, with_flex)
        res = levenberg_marquardt(prob, lm, callback=_stage_callback(self.callback, name), goal=goal,
                                  admissible=None if fix_positions else self.admissible(lay, prob))
        self.stages.append((name, res))
        N, nV = inp.shape
        out = {"X": lay.values(res.z, "X").reshape(N, nV, 3), "lay": lay, "prob": prob, "res": res}
        if order >= 1:
            out["D1"] = lay.values(res.z, "D1").reshape(N, nV, 3)
            out["D2"] = lay.values(res.z, "D2").reshape(N, nV, 3) if order == 2 else None
        if self.normals is not None and not fix_positions:
            self.normals = lay.values(res.z, "N").reshape(N, -1, 3)
        return out

    def goal(self, lay, prob, emax_goal, with_flex):
        o = self.opts
        return sequence_goal(lay, prob, self.inp.F, self.inp.shape, o.reference, emax_goal,
                             with_flex, o.flex_goal, self.inp.handle_s)

    def reached(self, out) -> bool:
        return self.goal(out["lay"], out["prob"], self.target, False)(out["res"].x)


def solve_lm(inp: SequenceInput, opts: SequenceOptions,
             callback: Optional[Callable] = None) -> LMStages:
    """The staged (or joint) LM solve of the module docstring."""
    st = _Stager(inp, opts, callback)
    staged = opts.strategy == "staged"
    Ps, isometric = inp.Ps, None
    if staged and opts.order >= 1:                                     # (1)
        out = st.run("positions", Ps, 0, None, None, goal_emax=st.target * POSITIONS_GOAL)
        Ps = out["X"]
        if st.reached(out):
            isometric = {"X": Ps.copy(), "N": None if st.normals is None else st.normals.copy()}
    # the truncated start accelerations only where stage (2) has its goal (stage (1) met E_max), and
    # kept only where stage (2) reaches it from them; else the LSQR start (notes/flex11.md)
    truncated = (opts.start_accelerations == "truncated" and staged and opts.order == 2
                 and opts.derivative_iterations > 0 and isometric is not None and inp.derivatives_s is None)
    lsqr_opts = opts if opts.start_accelerations == "lsqr" else replace(opts, start_accelerations="lsqr")
    if truncated:
        d1, d2, truncated = truncated_start_derivatives(inp, Ps, opts)
    else:
        d1, d2 = start_derivatives(inp, Ps, lsqr_opts)
    if opts.order >= 1 and opts.derivative_start == "fitted" and inp.derivatives_s is not None:
        d1, d2 = fitted_derivatives(Ps, inp.F, d1, opts.order, opts.fixed_face, opts.weights)
    if staged and opts.order == 2 and opts.derivative_iterations > 0:   # (2)
        def derivatives_stage(d1, d2):
            return st.run("derivatives", Ps, 2, d1, d2, iterations=opts.derivative_iterations,
                          fix_positions=True, with_flex=True,         # (3)'s goal, once (1) met E_max
                          goal_emax=None if isometric is None else st.target)
        out = derivatives_stage(d1, d2)
        if truncated and out["res"].termination is not Termination.GOAL:
            st.stages.pop()                  # forgotten: stage (2) again from the LSQR start, as before
            out = derivatives_stage(*start_derivatives(inp, Ps, lsqr_opts))
        d1, d2 = out["D1"], out["D2"]
    if isometric is not None:
        isometric["D"] = (d1.copy(), None if d2 is None else d2.copy())
        if opts.rigid_stop and staged and opts.order >= 1:
            stop = _rigid_stop(st, Ps, d1, d2)
            if stop is not None:
                return stop
    out = st.run("joint", Ps, opts.order, d1, d2, goal_emax=st.target, with_flex=opts.order >= 1,
                 iterations=None if not staged else opts.joint_iterations)    # (3)
    Ps = out["X"]
    if opts.order >= 1:
        d1, d2 = out["D1"], out["D2"]
    fallback = ""
    if staged and opts.order >= 1 and not st.reached(out):              # (4)
        out = st.run("isometry", Ps, 0, None, None, goal_emax=st.target)
        Ps = out["X"]
        if isometric is not None and not st.reached(out):
            Ps, (d1, d2) = isometric["X"], isometric["D"]
            st.normals = isometric["N"]
            fallback = (f"the joint and isometry stages did not reach E_max <= {st.target:.1e} "
                        f"({out['res'].termination.message}); returned the positions of stage (1) "
                        "with the derivatives of stage (2)")
    return LMStages(Ps, st.normals, d1, d2 if opts.order == 2 else None, tuple(st.stages),
                    st.stages[-1][1], fallback)


def _rigid_stop(st: _Stager, Ps, d1, d2) -> Optional[LMStages]:
    """``opts.rigid_stop`` (numeric.refine's round stop, notes/r20b7.md), tested where stage (1)
    reached ``E_max <= goal_margin * tol``: the joint stage (3) capped at 0 iterations (the joint
    problem evaluated once, its record kept) and every returned position, in input units as the
    result stage writes them, proved first-order rigid (numeric.infinitesimal.first_order_rigidity).
    Then the solve ends here (``LMStages.rigid`` = the proofs); else the capped run is forgotten
    (its record dropped, the face normals put back) and None: the solve goes on from stage (3)
    as without the option -- so stage (1) runs once either way (before: a second solve from the
    start, which repeated it bit for bit)."""
    o, inp = st.opts, st.inp
    normals = None if st.normals is None else st.normals.copy()
    out = st.run("joint", Ps, o.order, d1, d2, goal_emax=st.target, with_flex=True, iterations=0)
    proofs = []
    if st.reached(out):
        P_out = out["X"] * inp.scale                 # numeric.sequence.result.make_result's Pout
        for k in o.fixed:
            P_out[k] = inp.P[k]
        for X in P_out:                              # the first position not proved rigid ends the test
            proofs.append(first_order_rigidity(X, inp.F))
            if not proofs[-1].rigid:
                break
    if not proofs or not proofs[-1].rigid:
        st.stages.pop()
        st.normals = normals
        return None
    d2_out = out["D2"] if o.order == 2 else None
    return LMStages(out["X"], st.normals, out["D1"], d2_out, tuple(st.stages), st.stages[-1][1], "",
                    rigid=tuple(proofs))
