"""Options of the sequence solver (numeric.flexion.solve_sequence): one frozen record."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

from ..admissible import ADMISSIBLE_FRACTION
from ..energies import Weights
from ..errors import MeshError
from ..lm import LMOptions
from ..polish import PolishOptions
from ..tolerances import FLEX_GOAL, FLEXION_TOL, GOAL_MARGIN

__all__ = ["SequenceOptions", "FLEXION_OPTIONS", "POSITIONS_GOAL", "DERIVATIVE_ITERATIONS",
           "JOINT_ITERATIONS"]

#: Default LM options of the flexions: Algorithm 3.16's defaults with at most
#: 100 iterations per stage, and a stage stops when F fell by less than 0.1 %
#: over 10 iterations (measured: row 17b crawled 76 iterations along the
#: admissible bound, ADMISSIBLE_FRACTION, without progress).
FLEXION_OPTIONS = LMOptions(max_iterations=100, stall_iterations=10)

#: Stage (1) of the staged strategy stops at ``E_max <= POSITIONS_GOAL * goal_margin * tol``.
POSITIONS_GOAL = 1.0

#: Iteration cap of stage (2) (derivatives of fixed positions: an initialisation).
DERIVATIVE_ITERATIONS = 10

#: Iteration cap of stage (3) (joint) of the staged strategy (Table 1 reports 10
#: iterations for every row); stage (4) restores isometry.
JOINT_ITERATIONS = 10


@dataclass(frozen=True)
class SequenceOptions:
    """Everything the sequence solver is told, apart from the data.

    reference : index of M_0 (the mesh every E_iso term compares with).
    fixed : positions held at their start (M_0 by default for extrapolation).
    order : 0, 1 or 2: derivatives optimised with the positions.
    fixed_face : f_0 of (18).  weights : the lambdas of (21).
    lm : LM options of every stage.  tol : the largest accepted E_max.
    strategy : "staged" (default) or "joint" (numeric.sequence.solve).
    goal_margin, flex_goal : LM stops at ``E_max <= goal_margin * tol`` and
        ``|c_fl,m| <= flex_goal`` (numeric.sequence.build.sequence_goal).
    planar : face normals of (20) as variables (faces kept planar).
    joint_iterations : cap of the joint stage (3).
    normalise_derivatives : rescale given derivatives to fulfil (17).
    derivative_start : ``"given"`` (the caller's derivatives, normalised if
        asked, refined by LM stage (2)) or ``"fitted"`` (given derivatives
        fitted to the positions of stage (1) by linear least squares,
        numeric.sequence.start.fitted_derivatives); without given derivatives
        3.1's initial derivatives either way.
    derivative_iterations : cap of LM stage (2) (0: no LM run there).
    admissible_fraction : numeric.admissible (0 switches the test off).
    anchor_weight : weight of the anchors of the input (numeric.residuals.
        CAnchor; interpolation's end meshes), 0 = off.
    polish : PolishOptions of the final stage (numeric.polish), None = no
        polish.  The shape is free in the polish exactly when no position is
        in ``fixed``.
    start_accelerations : without given derivatives, the start accelerations of
        (15): ``"lsqr"`` (numeric.scenarios.initial_derivatives' LSQR, default) or
        ``"truncated"`` (numeric.sequence.start.truncated_accelerations: orthogonal to
        D1, from D1's own SVD, where D1's direction is (15)'s only near-null one; the
        free-base handle flexion's choice; numeric.sequence.solve, notes/flex11.md).
    rigid_stop : (order >= 1, staged) end the solve after stage (1) where it
        reached its goal and every position is proved first-order rigid
        (numeric.sequence.solve._rigid_stop; numeric.refine's ``rigid_stop``);
        the proofs go to the result's ``meta["rigid_stop"]``.
    """

    reference: int = 0
    fixed: Tuple[int, ...] = ()
    order: int = 2
    fixed_face: int = 0
    weights: Weights = Weights()
    lm: LMOptions = FLEXION_OPTIONS
    tol: float = FLEXION_TOL
    strategy: str = "staged"
    goal_margin: float = GOAL_MARGIN
    flex_goal: float = FLEX_GOAL
    planar: bool = False
    joint_iterations: int = JOINT_ITERATIONS
    normalise_derivatives: bool = False
    derivative_start: str = "given"
    derivative_iterations: int = DERIVATIVE_ITERATIONS
    admissible_fraction: float = ADMISSIBLE_FRACTION
    anchor_weight: float = 0.0
    polish: Optional[PolishOptions] = PolishOptions()
    rigid_stop: bool = False
    start_accelerations: str = "lsqr"

    def __post_init__(self):
        if self.order not in (0, 1, 2):
            raise MeshError(f"order must be 0, 1 or 2, got {self.order}")
        if not (isinstance(self.tol, (int, float)) and self.tol == self.tol and 0 < self.tol < float("inf")):
            raise MeshError(f"tol must be a positive number, got {self.tol}")
        if self.strategy not in ("staged", "joint"):
            raise MeshError(f"strategy must be 'staged' or 'joint', got {self.strategy!r}")
        if self.derivative_start not in ("given", "fitted"):
            raise MeshError(f"derivative_start must be 'given' or 'fitted', got {self.derivative_start!r}")
        if self.start_accelerations not in ("lsqr", "truncated"):
            raise MeshError(f"start_accelerations must be 'lsqr' or 'truncated', got {self.start_accelerations!r}")
        if int(self.derivative_iterations) < 0:
            raise MeshError(f"derivative_iterations must be >= 0, got {self.derivative_iterations}")
        object.__setattr__(self, "fixed", tuple(int(k) for k in self.fixed))

    @property
    def free_shape(self) -> bool:
        """No position held: the mesh shape itself is a variable."""
        return not self.fixed
