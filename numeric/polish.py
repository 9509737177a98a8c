"""Polishing a flexion to machine precision: Gauss-Newton with minimum-norm steps.

The LM stages of numeric.flexion minimise a weighted sum of squares (21) and
stop at E_max ~ 1e-7: good enough to see a flexion, not to certify one (the
certifier's default tolerance, 1e-8 rad of flexibility defect, is below the
defect such a sequence has).  This stage solves the constraints themselves,
``c(z) = 0``, to rounding, by the paper's regularised Newton method (4.3.1):
linearise, ``J h = -c``, and take the least-norm solution (Moore-Penrose
pseudo-inverse), i.e. move as little as possible onto the constraint set.
A step that does not reduce ``||c||`` is retried at coarser truncation, then
halved (at most 8 times).

Steps (``PolishOptions.step``)
------------------------------
- "normal" (the default of every shape-free stage and of the derivative
  stages): the Tikhonov-regularised normal equations ``(J^T J + mu I) h =
  -J^T c``, ``mu = rt^2 max diag(J^T J)``, ``rt = max(rank_rtol,
  POLISH_SPARSE_RTOL_MIN)`` (the limit mu -> 0 of LM), by numeric.sparse's
  SPD solvers (block-arrow / multifrontal Cholesky, the dense c_fl,norm rows
  by Woodbury), one solver per stage so that its symbolic analysis is kept.
  The solution ``-J^T (J J^T + mu I)^{-1} c`` lies in the row space of ``J``:
  a minimum-norm step that never moves along the rigid motions or the exact
  flexions of the linearisation (to the normal equations' rounding, ``~1/rt^2
  eps``: 0.1-0.7 % of ``h``).
- "svd": the dense truncated SVD (singular values below ``rank_rtol *
  sigma_max`` count as zero, so the near-null direction of a mechanism, whose
  singular value shrinks with the distance to the solution set, does not
  disturb the step) up to ``dense_limit`` free variables, "normal" above: the
  polish as it was, and the default of the small fixed-base position problems
  (one position against M_0, the handle continuation's corrector).  With
  ``dense_qr`` the full step is the same truncated-SVD solution
  computed by a pivoted QR (numeric.minimum_norm) whenever its gap test makes the
  SVD's rank certain: 36 against 123 ms at 896 x 495 (row 16d), the positions
  after the step bitwise as with the SVD there (loop7).
- "lsmr" / "lsmr-warm": scipy's LSMR on ``J`` with ``damp = rt sigma``
  (no squared condition), from zero (minimum-norm) or warm-started from the
  previous step; "qr": SuiteSparseQR through the optional ``sparseqr``.

Measured (benchmarks/polish_step_kinds.py: one shape-free positions step of
the captured Table 1 inputs, benchmarks/polish_inputs.py; CPU, load 19):
"normal" 5.6 ms at 960 variables (row 17a), 17 ms at 2160 (5/23l), 170 ms at
6615 (23r), against the dense SVD's 529 ms and 11.0 s (960, 2160); within
0.2-0.8 % of the exact Tikhonov step.  LSMR lost: 1.2-6.6 s per step (100-1000
times "normal") and still 10-100 % away from the Tikhonov step at ``atol =
btol = 1e-12`` (singular values down to 1e-7 of the largest: Krylov methods
need thousands of iterations); warm-started, it is no longer minimum-norm and
a 5-position T-net took 23 instead of 7 iterations.  SPQR lost: as fast as
"normal" (7-191 ms), but its rank-revealing solve gives a *basic* solution,
99-100 % of it in the Jacobian's null space (``||h||`` 57 to 18,000 times the
minimum-norm step's), so the iterates wander along the rigid motions and
flexions: a perturbed 4x5 Miura-ori stalled at ``||c||`` 2.6e-10 (no descent)
where "normal" converges (E_max 2e-14); a minimum-norm solve with SPQR needs a second
factorisation (of ``J^T``).  Whole polishes (benchmarks/polish_steps.py,
"before" = "svd" without the early stop): row 17a 5.95 -> 0.96 s CPU, 16d
39.4 -> 3.6 s, 23r 28.7 -> 3.8 s (the derivative stages' dense SVDs dropped
as well), the same stalls at the same residuals (notes/polish3.md).

Stalls: every stage stops early at a local minimum of ``||c||``
(:func:`_at_local_minimum`: ``minimum_window`` steps whose linearisation
removes less than 10 % of ``c``, with a non-zero extrapolated limit), and a
stage that did not converge says why in its :class:`StageReport`
(:func:`diagnose_stall`: gradient ratio, linear ratio, rate, class).  In
that regime (the last step's linearisation removed less than 10 % of ``c``
at a coarse truncation, ``||c||`` extrapolating to a plateau) the
shape-free positions stage skips, every other step, the finer trials that
raised ``||c||`` by ``POLISH_RESUME_MARGIN`` at the step before
(:func:`_resume_factor`; the whole schedule where nothing from there
reduces ``||c||``): row 20b 18 -> 14 factorisations, the same bits
(measured, not proved: notes/pos10.md).

Constraints (paper's equations; all unweighted, in units of the mean edge
length of M_0):

- positions: c_len (10) of all 6 vertex pairs of every face of M_k against
  M_0, c_vol (11) (so that a nearly planar skew face cannot pass through its
  mirror image, DESIGN.md section 4; the result counts orientation flips), and
  the handle distance of 3.5.2 when given.  M_0 is fixed unless the shape is
  free (``free_shape=True``: free base, interpolation, refinement; then every
  position is a variable).  The gauge (rigid motions) is fixed by the
  minimum-norm step itself: it never moves along the rigid motions.
- planarity (``PolishOptions.keep_planar``, default on): every face of M_0
  planar in the input stays planar (:func:`planar_input_faces`: all faces
  when the input is a planar-quad mesh to ``planar_tol``, else the faces
  planar to ``planar_face_tol``; numeric.metrics.face_planarity).  With the shape free, c_planar and c_norm of (20) on every
  position (a unit normal variable per face and position, as 3.5.3's E_geom)
  join the positions and joint stages, and the planarity of those faces is
  a target like E_max (``emax_goal``).  With M_0 fixed no row is added: c_len
  (10) on all six pairs and c_vol (11) make each face of M_k congruent to
  M_0's, so it is exactly as planar as given (rows on M_k would contradict
  them when M_0's face is planar only to ``planar_tol``).
- derivatives (positions fixed, each position on its own): c_fl,1 (13)/(15),
  the volume rows ``d/dt det`` (numeric.residuals.CVolDot, which exclude the
  spurious twist of planar faces), c_fix (18) on face ``fixed_face`` and
  c_fl,norm (17); for order 2 also c_fl,2 (15), ``d^2/dt^2 det`` and c_fix of
  the accelerations.  The velocities start from the sequence's own tangent
  (central differences, the rigid motion of face ``fixed_face`` removed), so
  the chosen infinitesimal flexion is the one the sequence follows and its
  sign is consistent along the sequence; a single position starts from the
  smallest right singular vector of (13)+(18).  Given velocities *and*
  accelerations (an exact flexion's own: the class route's Voss, T-net and
  translational flexions give them to rounding) are carried to the same frame
  and scale (:func:`_given_start`: face f_0's rigid motion removed to second
  order, (17) normalised) and, where they meet the stage's goal already (the
  test that ends its Gauss-Newton), kept: no factorisation at that position
  (``PolishOptions.keep_given``, default on; rows 18c / 17c / 16d / 23r: the
  polish 0.24-0.55 -> 0.03-0.15 s, notes/deriv9.md).  Where they miss it the
  stage runs on exactly the inputs it had before, bit for bit.
- jointly (``free_shape=True``): positions and derivatives together, so that
  the 2nd order conditions constrain the shape too -- what makes N samples a
  mechanism by Theorem 3.2.

Public API
----------
``PolishOptions`` (frozen): ``order`` (0, 1, 2), ``fixed_face``,
``max_iterations`` (per stage and position), ``emax_goal``, ``flex_goal``,
``rank_rtol``, ``dense_limit``, ``stall_window``, ``stall_factor``,
``keep_planar``, ``planar_tol``.

``planar_input_faces(X, faces, tol, face_tol)``: the faces the polish keeps planar.

``polish_sequence(positions, faces, *, reference=0, free_shape=False,
handle=None, velocities=None, accelerations=None, options=PolishOptions())
-> PolishResult``: positions (N, nV, 3) in input units; ``handle = (i, j,
distances (N,))``; optional starting derivatives (N, nV, 3).

``correct_position(X, X_ref, faces, *, handle=None, options) -> (X, CorrectionReport)``:
one position made isometric to the fixed ``X_ref`` (and to its handle
target ``handle = (i, j, d)``): the corrector of the handle continuation.

``sequence_derivatives(positions, faces, *, order=2, velocities=None, ...)``
-> ``(velocities, accelerations, [StageReport])``: the derivatives stage alone
(per position one dense SVD of (13) + volume rows + (18) -- computed through a
rank-revealing QR where that certifies the SVD's rank, numeric.minimum_norm --: D1 is
the start projected onto the null space, D2 the pseudo-inverse solution of (15), whose
D2-Jacobian is the same matrix; Gauss-Newton only when that misses the goal, and not where
that matrix has no null space and its smallest singular value proves the goal -- (13), (17),
(18) and the volume rows to ``flex_goal`` -- unreachable at the fixed position
(:func:`_flexion_unreachable`): there the stage's status is "unreachable", its reason the
bound, and it returns the least-squares derivatives (the smallest right singular vector,
(17)-normalised, and D2 from the pseudo-inverse); none of it where the given derivatives meet the goal
(``keep_given``: they are kept, the report's ``step`` "given").  Row 20b (121 vertices, every position
first-order rigid): the polish 1.29 -> 0.59 s CPU, the same positions and E_max; (13) of the
result 8.7e-4 -> 4.9e-4, (15) 4.5e-5 -> 5.1e-5 (notes/rigid7.md).

``flexion_basis(X, faces, fixed_face=0) -> (basis (k, nV, 3), singular values)``:
the non-trivial infinitesimal flexions of one position with f_0 held.

``PolishResult`` (frozen): ``positions``, ``velocities``, ``accelerations``
(input units; None below the order), ``reference``, ``free_shape``, ``emax``
(Table 1, against the reference), ``handle_error`` (largest relative error of
the handle distances, nan without a handle), ``residual_13``, ``residual_15``
((13) and (15) relative: ``max |c_fl,1| / max(|e| max|de|)`` and ``max
|c_fl,2| / max(|e| max|dde| + max|de|^2)``, the certifier's scales),
``volume_error`` (largest ``|c_vol|`` over the mean edge cubed),
``planar_faces`` (the faces kept planar), ``planarity`` (their largest
planarity over all positions, nan without any),
``orientation_flips`` (faces whose volume sign differs from M_0's where both
are clear of zero), ``motion`` (largest rigid deviation of a position from
M_0, numeric.metrics.rigid_deviation: near 0 the polish found the trivial,
congruent solution -- what a rigid mesh without a handle gets), ``nontrivial_flexions`` (per position: the nullity of
(13)+(18)+volume rows, i.e. the number of independent non-trivial
infinitesimal flexions of the polished position; a :class:`FlexionCounts`,
which computes the count of a position whose given derivatives were kept
where it is first read, by the stage's own matrix and rank decision), ``stages`` (one
:class:`StageReport` per stage), ``iterations``, ``time``, ``converged`` (all
targets met) and ``reason`` (why not: the stage, the residual at which it
stagnated, the rank of its Jacobian and what that means).

What it reaches (measured, tests/test_polish.py and the flexion tests): with
M_0 fixed, every position of an exactly flexible mesh converges
quadratically (2-3 iterations from 1e-6 to E_max ~1e-15; derivatives in 3-4);
with the shape free, exact flexions perturbed by up to 1e-6 (every position,
M_0 included) converge to E_max ~1e-15 as well.  From an LM interpolation of a
*rigid* mesh (a random skew 3x3 made 2nd order flexible by 3.1, certified
rigid with defect 2.5e-5 rad) the shape-free stages stop at ||c|| ~3e-5: a
least-squares minimum, not a zero (the residual is orthogonal to the
Jacobian's range); the result says so in ``reason`` and never claims
convergence.

Libraries measured for the steps: above ("Steps").  For the whole solver
(one position of a Miura-ori 4x5 with uneven strips moved
by 1e-4, M_0 fixed): scipy.optimize.least_squares also reaches machine
precision there (method "lm": E_max 4e-16 after 46 evaluations, 0.13 s;
"trf": 7e-16, 55 evaluations, 0.24 s) against 5e-15 in 2 Gauss-Newton
iterations, 0.02 s, here (stopped at the goal).  It lost for the rest: its
"lm" is dense MINPACK, its "trf" with the sparse LSMR does not take the
minimum-norm step the shape-free problems need (it damps, as LM does), and
neither reports the rank at a stall.  numpy's lstsq-style truncated SVD
(LAPACK gesdd) is the dense step; numeric.sparse's solvers the sparse one.
"""
from __future__ import annotations

import copy
import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

from .energies import Weights
from .errors import MeshError
from .sparse.base import NotPositiveDefinite
from .sparse.heap import retained_heap
from .sparse.linsolve import auto_backend, dense_rows, make_spd_solver
from .lm import _CachedNormalEquations, normal_equations
from .metrics import face_planarity, isometry_metrics, rigid_deviation
from .minimum_norm import rank_revealing_qr
from .problem import Problem, VariableLayout, position_partition
from .residuals import (CFix, CFl1, CFl2, CFlNorm, CHandle, CLen, CNorm, CPlanar, CVol, CVolDot,
                        face_pairs)
from .scenarios import _second_order_given_first, initial_derivatives, mesh_scale
from .tolerances import (POLISH_UNREACHABLE_SAFETY, POLISH_VALUES_SVD_SPREAD, POLISH_INVERSE_ITERATION_TOL,
                         POLISH_INVERSE_ITERATION_MAX, POLISH_INVERSE_ITERATION_RATE, POLISH_INVERSE_ITERATION_SIGN,
                         FREE_SHAPE_MAX_ITERATIONS, FREE_SHAPE_STALL_FACTOR,
                         FREE_SHAPE_STALL_WINDOW, ORIENTATION_MIN_VOLUME, POLISH_DENSE_LIMIT, POLISH_DERIVATIVE_DENSE_LIMIT,
                         POLISH_EMAX_GOAL,
                         POLISH_FLEX_GOAL, POLISH_MAX_ITERATIONS, POLISH_RANK_RTOL,
                         POLISH_PLANAR_INPUT_TOL, POLISH_PLANAR_FACE_TOL, POLISH_STALL_FACTOR, POLISH_STALL_WINDOW,
                         POLISH_SPARSE_RTOL_MIN, POLISH_AUTO_DENSE_LIMIT, POLISH_LSMR_TOL,
                         POLISH_LSMR_MAX_ITERATIONS, STALL_LINEAR_MINIMUM, POLISH_FREE_SHAPE_STEP,
                         POLISH_MINIMUM_WINDOW, POLISH_MINIMUM_LINEAR, POLISH_MINIMUM_LIMIT,
                         POLISH_RESUME_MARGIN,
                         POLISH_FLEXION_COUNT_LIMIT)

__all__ = ["PolishOptions", "PolishResult", "PolishStamp", "array_digest", "stamp_sequence", "StageReport", "CorrectionReport", "polish_sequence",
           "correct_position", "sequence_derivatives", "flex_residuals", "orientation_flips", "flexion_basis",
           "gauss_newton", "planar_input_faces", "diagnose_stall", "STEP_KINDS"]


#: The kinds of minimum-norm step (``PolishOptions.step``).
STEP_KINDS = ("auto", "svd", "normal", "lsmr", "lsmr-warm", "qr")


@dataclass(frozen=True)
class PolishOptions:
    """Options of the polish (module docstring).

    order : derivatives to compute (0: positions only; 1; 2).
    fixed_face : the face f_0 of (18) (its vertices' derivatives are 0).
    max_iterations : Gauss-Newton iterations per stage (per position when
        positions are solved one by one).
    emax_goal : a positions stage stops at E_max (and handle error, and
        ``|c_vol|``) below this.
    flex_goal : a derivatives stage stops when (13), (15) relative, the
        volume rows, c_fix and c_fl,norm are below this.
    rank_rtol : singular values below ``rank_rtol * sigma_max`` count as zero
        in a dense step (the sparse step uses ``max(rank_rtol,
        POLISH_SPARSE_RTOL_MIN)``: normal equations square the condition).
    dense_limit : at most this many free variables: dense SVD step.
    stall_window, stall_factor : a stage has stagnated when ``||c||`` fell by
        less than ``stall_factor`` over ``stall_window`` iterations.
    minimum_window : a stage stops at a local minimum of ``||c||`` when, for
        this many steps, the linearisation removed less than 10 % of ``c``
        and ``||c||`` extrapolates to a non-zero limit (:func:`diagnose_stall`;
        0: never).
    keep_planar : keep the faces of M_0 that are planar in the input planar
        (c_planar and c_norm of (20) on every position, one normal variable
        per face and position) in the shape-free stages; with M_0 fixed they
        stay as planar as given without extra rows (c_len (10) + c_vol (11)
        make each face of M_k congruent to M_0's).  Default on.
    planar_tol, planar_face_tol : which faces of the input M_0 are kept
        planar (:func:`planar_input_faces`): all when every face's planarity
        (numeric.metrics.face_planarity) is at most ``planar_tol``
        (``POLISH_PLANAR_INPUT_TOL``), else those planar to ``planar_face_tol``
        (``POLISH_PLANAR_FACE_TOL``).
    dense_qr : compute the dense truncated-SVD steps and the derivatives stage's null space
        and pseudo-inverse through a rank-revealing QR (numeric.minimum_norm: the same rank,
        the same step to rounding, a third of the time) wherever its gap test makes the rank
        certain, the SVD elsewhere.  Default False (the SVD always, every bit as before); the
        certified loop's polish of a sequence with M_0 held turns it on
        (qmm.pipelines.polishing).  The shape-free polishes keep the SVD (their bits as
        before): their joint stage (sparse steps, tens of iterations) starts from the
        derivatives stage's output, and its sensitivity to that start's rounding was not
        measured.
    keep_given : the derivatives stage keeps given velocities and accelerations that already meet
        its goal at a position (carried to face f_0's frame and the (17) scale, then checked by the
        test that ends its Gauss-Newton: (13), (15), volume rows, (18), (17) to ``flex_goal``) instead
        of re-solving them (an exact flexion's own derivatives: the pivoted QR / SVD / sparse
        Gauss-Newton of every position skipped; notes/deriv9.md).  Where they miss it the stage runs
        as without the option, on the same inputs, bit for bit.  Default on.
    step : the minimum-norm step (module docstring, "Steps"): "svd" (dense
        truncated SVD up to ``dense_limit`` free variables, "normal" above),
        "normal" (sparse normal equations, Tikhonov mu -> 0, numeric.sparse's
        SPD solvers), "lsmr" / "lsmr-warm" (scipy's damped LSMR, from zero /
        from the previous step), "qr" (SuiteSparseQR through the optional
        ``sparseqr``; a basic, not minimum-norm, solution) or "auto".
    """

    order: int = 2
    fixed_face: int = 0
    max_iterations: int = POLISH_MAX_ITERATIONS
    emax_goal: float = POLISH_EMAX_GOAL
    flex_goal: float = POLISH_FLEX_GOAL
    rank_rtol: float = POLISH_RANK_RTOL
    dense_limit: int = POLISH_DENSE_LIMIT
    stall_window: int = POLISH_STALL_WINDOW
    stall_factor: float = POLISH_STALL_FACTOR
    minimum_window: int = POLISH_MINIMUM_WINDOW
    keep_planar: bool = True
    planar_tol: float = POLISH_PLANAR_INPUT_TOL
    planar_face_tol: float = POLISH_PLANAR_FACE_TOL
    step: str = "auto"
    dense_qr: bool = False
    keep_given: bool = True

    def __post_init__(self):
        if self.order not in (0, 1, 2):
            raise MeshError(f"polish order must be 0, 1 or 2, got {self.order}")
        if self.step not in STEP_KINDS:
            raise MeshError(f"polish step must be one of {', '.join(STEP_KINDS)}, got {self.step!r}")
        for name in ("emax_goal", "flex_goal", "rank_rtol", "stall_factor", "planar_tol",
                     "planar_face_tol"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise MeshError(f"polish option {name} must be positive, got {v}")
        if int(self.max_iterations) < 0:
            raise MeshError(f"polish max_iterations must be >= 0, got {self.max_iterations}")


@dataclass(frozen=True)
class StageReport:
    """One Gauss-Newton stage: name, iterations, ``||c||`` at start and end,
    status ('converged', 'stalled', 'no_descent', 'max_iterations'), rank and
    size of the last Jacobian (rank None for the sparse step), time, reason
    (the stall diagnosis, :func:`diagnose_stall`), and its measures:
    ``gradient_ratio`` ``||J^T c|| / (||J||_2 ||c||)`` at the last iterate,
    ``linear_ratio`` ``||c + J h|| / ||c||`` of the last step (what the
    linearisation could remove), ``rate`` the mean factor per iteration of
    ``||c||`` over the last ``stall_window`` iterations (nan when converged),
    ``step`` the step kind used, ``stall`` the diagnosis' class
    ("local_minimum", "no_descent", "linear"; "" when converged);
    ``history`` ``||c||`` per iterate, ``linear_history`` the linear ratio per step."""

    name: str
    iterations: int
    start_residual: float
    residual: float
    status: str
    rank: Optional[int]
    n_free: int
    time: float
    reason: str = ""
    gradient_ratio: float = float("nan")
    linear_ratio: float = float("nan")
    rate: float = float("nan")
    step: str = ""
    stall: str = ""
    history: tuple = field(default=(), compare=False, repr=False)
    linear_history: tuple = field(default=(), compare=False, repr=False)

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def short_report(self) -> str:
        rk = "" if self.rank is None else f", rank {self.rank}/{self.n_free}"
        return (f"{self.name}: {self.status} after {self.iterations} iterations, ||c|| "
                f"{self.start_residual:.1e} -> {self.residual:.1e}{rk}, {self.time:.3f} s")


#: One corrector run of the handle continuation (same record as a stage).
CorrectionReport = StageReport


@dataclass(frozen=True)
class PolishResult:
    """What the polish reached (module docstring, "Public API")."""

    positions: np.ndarray
    velocities: Optional[np.ndarray]
    accelerations: Optional[np.ndarray]
    reference: int
    free_shape: bool
    emax: float
    handle_error: float
    residual_13: float
    residual_15: float
    volume_error: float
    orientation_flips: int
    motion: float
    nontrivial_flexions: tuple
    stages: tuple
    time: float
    converged: bool
    reason: str
    meta: dict = field(default_factory=dict, compare=False)
    planar_faces: tuple = ()
    planarity: float = float("nan")

    @property
    def iterations(self) -> int:
        return int(sum(s.iterations for s in self.stages))

    def summary(self) -> str:
        verdict = "converged" if self.converged else "NOT converged: " + self.reason
        r15 = "" if not np.isfinite(self.residual_15) else f", (15) {self.residual_15:.1e}"
        r13 = "" if not np.isfinite(self.residual_13) else f", (13) {self.residual_13:.1e}"
        pl = (f", planarity {self.planarity:.1e} ({len(self.planar_faces)} planar faces)"
              if self.planar_faces else "")
        return (f"polish: {self.positions.shape[0]} positions, {self.iterations} iterations, "
                f"E_max {self.emax:.1e}{r13}{r15}{pl}, {self.orientation_flips} orientation flips, "
                f"{self.time:.2f} s, {verdict}")


@dataclass(frozen=True)
class PolishStamp:
    """The record a solver leaves on a sequence it built from a :class:`PolishResult`
    (``MeshSequence.meta["polish_stamp"]``, :func:`stamp_sequence`): the options, the reference,
    ``free_shape``, whether a handle constraint was added (3.5.2), ``converged`` and the
    :func:`array_digest` of the sequence's positions, velocities and accelerations as stored.
    A later polish (qmm.pipelines.polishing) may take the sequence as polished only when the
    digest of the arrays it is given equals this one (the arrays unchanged since) and the
    options, reference and freedom are its own."""

    options: "PolishOptions"
    reference: int
    free_shape: bool
    handle: bool
    converged: bool
    digest: str


def array_digest(*arrays) -> str:
    """blake2b of the arrays' dtypes, shapes and bytes (``None`` counted as such)."""
    import hashlib
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        if a is None:
            h.update(b"none;")
            continue
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def stamp_sequence(seq, result: "PolishResult", options: "PolishOptions", handle: bool = False):
    """Put a :class:`PolishStamp` of ``result`` (polished with ``options``) into ``seq.meta``;
    ``seq`` holds the result's arrays (as the solver stores them).  Returns ``seq``."""
    seq.meta["polish_stamp"] = PolishStamp(options, int(result.reference), bool(result.free_shape),
                                           bool(handle), bool(result.converged),
                                           array_digest(seq.positions, seq.velocities, seq.accelerations))
    return seq


# ----------------------------------------------------------------------------- the engine

_EPS = float(np.finfo(np.float64).eps)

#: Truncation levels tried in turn when a step does not reduce ``||c||``
#: (factors on ``rank_rtol``): a trust region on the minimum-norm step.
_CUT_FACTORS = (1.0, 1e2, 1e4, 1e6)


class _Stepper:
    """Minimum-norm solutions ``h`` of ``J h = -r`` at rising truncation
    levels for one ``J`` (module docstring, "Steps"): the dense truncated SVD,
    the sparse normal equations with Tikhonov ``mu``, damped LSMR, or a
    sparse QR."""

    def __init__(self, J, r, opts: PolishOptions, structure=None, kind: str = "normal", warm=None,
                 solver=None, x_scale: Optional[float] = None, normals=None):
        self.n = J.shape[1]
        self.x_scale = x_scale
        self.opts = opts
        self.rank = None
        self.J, self.r, self.warm = J, r, warm
        self.kind = kind
        if kind == "svd" and self.n > opts.dense_limit:
            self.kind = "normal"
        self.dense = self.kind == "svd"
        if self.n == 0:
            return
        if self.dense:
            Jd = J.toarray()
            # the full step (factor 1) through a rank-revealing QR where its rank is certain; the
            # SVD for the retries at coarser truncation (rare) or when the QR cannot tell the rank
            self.qr = (rank_revealing_qr(Jd, opts.rank_rtol) if opts.dense_qr and x_scale is not None
                       else None)
            self.Jd, self.s = Jd, None
            if self.qr is None:
                self._svd()
        elif self.kind == "normal":
            # ``normals``: the stage's numeric.lm._CachedNormalEquations (the same A, G, g bit for bit,
            # tests/test_lm_cache.py; the pattern's transposition and symbolic product done once)
            dense = dense_rows(J) if normals is None else normals.dense_rows(J)
            self.A, self.G, self.g = (normal_equations if normals is None else normals)(r, J, dense)
            d = self.A.diagonal()
            if self.G is not None:
                d = d + np.asarray(self.G.multiply(self.G).sum(axis=1)).ravel()
            self.dmax = float(d.max())
            # one solver per stage: its symbolic analysis (ordering, fronts) is kept between steps
            self.solve = solver if solver is not None else _direct_spd_solver(structure)
        else:
            self.dmax = float(np.asarray(J.multiply(J).sum(axis=0)).max())

    def _svd(self):
        U, self.s, self.Vt = np.linalg.svd(self.Jd, full_matrices=False)
        self.b = U.T @ self.r

    def step(self, factor: float) -> Optional[np.ndarray]:
        if self.n == 0:
            return np.zeros(0)
        rt = self.opts.rank_rtol * factor
        if self.dense:
            if factor == 1.0 and self.qr is not None:
                h = -self.qr.solve(self.r)
                # the SVD's step to below half the last bit of the positions it moves (minimum_norm)
                if self.qr.deviation(float(np.linalg.norm(self.r))) <= 0.5 * _EPS * self.x_scale:
                    self.rank = self.qr.rank
                    return h
                self.qr = None
            if self.s is None:
                self._svd()
            if self.s.size == 0 or self.s[0] == 0 or rt >= 1:
                return None
            keep = self.s > rt * self.s[0]
            self.rank = int(keep.sum())
            return -(self.Vt[keep].T @ (self.b[keep] / self.s[keep]))
        if self.kind in ("lsmr", "lsmr-warm"):
            return self._lsmr(rt) if rt < 1 else None
        if self.kind == "qr":
            return self._qr(rt) if rt < 1 else None
        rt = max(rt, POLISH_SPARSE_RTOL_MIN * factor)
        if rt >= 1:
            return None
        mu = rt * rt * self.dmax
        for _ in range(4):
            try:
                return self.solve(self.A, mu, -self.g, lowrank=self.G)
            except NotPositiveDefinite:
                mu *= 100.0
        return None

    def _lsmr(self, rt):
        """Damped LSMR: ``min ||J h + r||^2 + (rt sigma)^2 ||h||^2`` (sigma the largest
        column norm), from zero (minimum-norm) or from the previous step."""
        from scipy.sparse.linalg import lsmr
        x0 = self.warm if (self.kind == "lsmr-warm" and self.warm is not None
                           and self.warm.shape == (self.n,)) else None
        out = lsmr(self.J, -self.r, damp=rt * np.sqrt(self.dmax), atol=POLISH_LSMR_TOL,
                   btol=POLISH_LSMR_TOL, maxiter=POLISH_LSMR_MAX_ITERATIONS, x0=x0)
        self.lsmr_iterations = int(out[2])
        return out[0]

    def _qr(self, rt):
        """SuiteSparseQR's basic least-squares solution (column norms of ``R``
        below ``rt sigma`` count as zero); None without ``sparseqr``."""
        try:
            import sparseqr
        except ImportError:
            return None
        h = sparseqr.solve(self.J.tocoo(), -self.r, tolerance=rt * np.sqrt(self.dmax))
        return None if h is None else np.asarray(h, dtype=np.float64).ravel()


class _StageNormals(_CachedNormalEquations):
    """The normal equations of one Gauss-Newton stage: numeric.lm's cached analysis, and the dense rows
    (numeric.sparse.linsolve.dense_rows: a function of the row counts ``J.indptr`` only) kept while the
    stage's Jacobians share their ``indptr`` array (a Problem's Jacobians do: the same pattern)."""

    def __init__(self):
        super().__init__()
        self._rows_of = None

    def dense_rows(self, J) -> np.ndarray:
        if not sp.isspmatrix_csr(J):
            return dense_rows(J)
        ip = J.indptr
        if self._rows_of is None or self._rows_of[0] is not ip or self._rows_of[1] != J.shape:
            self._rows_of = (ip, J.shape, dense_rows(J))
        return self._rows_of[2]


def _direct_spd_solver(structure):
    """A direct (Cholesky) solver of numeric.sparse for the normal equations:
    "auto"'s choice without its inexact "pcg" (a CG step stopped at a
    relative residual is not the minimum-norm step the polish needs)."""
    if structure is None:
        return make_spd_solver("auto")
    return make_spd_solver(auto_backend(structure.largest, structure.dense_bytes()), structure=structure)


def _step_kind(opts: PolishOptions, n: int) -> str:
    """The step of a stage with ``n`` free variables: ``opts.step``, and for
    "auto" the measured choice (module docstring, "Steps")."""
    if opts.step != "auto":
        return opts.step
    return "svd" if n <= min(opts.dense_limit, POLISH_AUTO_DENSE_LIMIT) else "normal"


#: The "normal" steps' normal equations through numeric.lm's cached pattern analysis (one
#: ``_CachedNormalEquations`` per Gauss-Newton stage; its analyses shared across stages of one pattern, e.g.
#: the continuation's 19 correctors on 5/23l: 46 steps 9.3 -> 6.0 ms); False: ``normal_equations`` per step,
#: as before (the same numbers: tests/test_hflex10.py).
_CACHED_NORMALS = True

#: gauss_newton asks ``done`` once per vector: at the start before the residuals, after a step before that
#: vector's Jacobian (either unused where the goal is met but for the report's ||c||); False: as before; the
#: same numbers either way (tests/test_hflex10.py).
_JUDGED_ONCE = True

#: Judge a stage's start without building its Problem (:class:`_Unbuilt`); False: build it first, as
#: before (the same numbers either way: tests/test_check_first.py compares the two).
_CHECK_FIRST = True


class _Unbuilt:
    """The start-of-stage reads of a :class:`numeric.problem.Problem` without building it (no
    column map, no Jacobian pattern): the full vector ``z0`` (= ``prob.full(prob.x0)``), the
    weighted residuals ``r`` (``prob.evaluate(x0, jacobian=False)``), every block's largest
    unweighted ``|c|`` (``prob.max_abs_constraint(x0)``) and ``n_free`` -- the same calls in the
    same order on the same arrays, so the same bits.  "Check first, then build": a stage whose
    input meets its goal (an exact flexion held, a position already isometric) stops here, and
    the Problem is built only where a Gauss-Newton runs (flex9, notes/flex9.md)."""

    def __init__(self, lay: VariableLayout, blocks):
        self._lay, self._given = lay, blocks
        self.blocks = [b for b in blocks if b.weight != 0.0]       # Problem's filter
        self.z = lay.initial()
        self.n_free = int(np.count_nonzero(~lay.fixed_mask()))
        cs = [b.evaluate(self.z, False)[0] for b in self.blocks]
        rs = [np.sqrt(b.weight) * c for b, c in zip(self.blocks, cs)]
        self.r = np.concatenate(rs) if rs else np.zeros(0)
        self._cs = cs

    def max_abs_constraint(self) -> Dict[str, float]:
        out: Dict[str, float] = {}
        for b, c in zip(self.blocks, self._cs):
            m = float(np.abs(c).max()) if c.size else 0.0
            out[b.name] = max(out.get(b.name, 0.0), m)
        return out

    def problem(self) -> Problem:
        """The Problem, built now (where the start did not meet the goal)."""
        return Problem(self._lay, self._given)


class _Built:
    """:class:`_Unbuilt`'s reads from a Problem built first (``_CHECK_FIRST = False``: the code before)."""

    def __init__(self, lay: VariableLayout, blocks):
        self._prob = Problem(lay, blocks)
        x0 = self._prob.x0
        self.z, self.r, self.n_free = self._prob.full(x0), self._prob.residuals(x0), self._prob.n_free
        self.max_abs_constraint = lambda: self._prob.max_abs_constraint(x0)

    def problem(self) -> Problem:
        return self._prob


def _start_reads(lay: VariableLayout, blocks):
    """A stage's start read without (:class:`_Unbuilt`) or with (:class:`_Built`) its Problem."""
    return _Unbuilt(lay, blocks) if _CHECK_FIRST else _Built(lay, blocks)


def gauss_newton(prob: Problem, done: Callable[[np.ndarray], bool], opts: PolishOptions,
                 name: str, x0: Optional[np.ndarray] = None,
                 resume: bool = False) -> Tuple[np.ndarray, StageReport]:
    """Minimum-norm Gauss-Newton on ``prob``'s residuals (unweighted blocks)
    until ``done(x)``; returns ``(x, StageReport)``.  A step that does not
    reduce ``||c||`` is retried at a coarser truncation (``_CUT_FACTORS``)
    and then halved.  Never claims more than it reached: the report says why
    it stopped (:func:`diagnose_stall`).  ``resume`` (the shape-free positions
    stage): in the local-minimum regime a step after one that ran its whole
    schedule skips the finer trials that failed there by a margin
    (:func:`_resume_factor`)."""
    t0 = time.perf_counter()
    x = (prob.x0 if x0 is None else np.asarray(x0, dtype=np.float64)).copy()
    hist: List[float] = []
    rank = None
    status = "max_iterations"
    it = 0
    structure = getattr(prob, "block_structure", None)
    kind = _step_kind(opts, prob.n_free)
    lin = float("nan")
    lins: List[float] = []
    last = None
    solver = None
    start = 1.0             # the truncation factor the next step's trials start at (_resume_factor)
    normals = _StageNormals() if _CACHED_NORMALS else None      # one per stage, as the solver
    # an input that meets its goals already (an exact flexion, the positions of a densified sequence
    # that were solved before) stops at once, without the Jacobian it would never use
    # hflex10 (``_JUDGED_ONCE``): ``done`` is a pure test of x, asked once per x -- at the start before the
    # residuals, which only a start that meets it needs (its report; a non-finite ||c|| goes on to the loop,
    # which stops at once, as before), its answer kept for the loop's first test; after a step, asked before
    # the Jacobian, with ||c(x)|| as _descent measured it (``known``: the same residuals, the same bits as
    # ``evaluate``'s), so that the Jacobian at a vector that meets the goal (unused) is not evaluated
    verdict = None
    if _JUDGED_ONCE:
        verdict = bool(done(x))
        nr = float(np.linalg.norm(prob.evaluate(x, jacobian=False)[0])) if verdict else float("nan")
        met = verdict and np.isfinite(nr)
        verdict = None if verdict else False
    else:
        r, _ = prob.evaluate(x, jacobian=False)
        nr = float(np.linalg.norm(r))
        met = bool(np.isfinite(nr) and done(x))
    if met:
        rep = StageReport(name, 0, nr, nr, "converged", None, prob.n_free, time.perf_counter() - t0,
                          step=kind, history=(nr,), linear_history=())
        return x, rep
    known = None
    while True:
        if known is not None:
            if done(x):
                hist.append(known)
                status = "converged"
                break
            verdict = False
        r, J = prob.evaluate(x, jacobian=True)
        nr = float(np.linalg.norm(r))
        hist.append(nr)
        if not np.isfinite(nr):
            status = "no_descent"
            break
        if verdict is None and done(x):
            status = "converged"
            break
        verdict, known = None, None
        if it >= opts.max_iterations:
            break
        w = opts.stall_window
        if len(hist) > w and hist[-1] > opts.stall_factor * hist[-1 - w]:
            status = "stalled"
            break
        stepper = _Stepper(J, r, opts, structure, kind, warm=last, solver=solver,
                           x_scale=float(np.abs(x).max(initial=0.0)), normals=normals)
        solver = getattr(stepper, "solve", solver)
        seen: List[Tuple[float, float]] = []
        xn = _descent(prob, stepper, x, nr, start, seen)
        it += 1
        if xn is None:
            status = "no_descent"
            h = stepper.step(1.0)
            if h is not None and nr > 0:
                lin = float(np.linalg.norm(r + J @ h)) / nr
            break
        xnew, rank, n_new = xn          # n_new: ||c(xnew)||, as _descent evaluated it (the same bits)
        last = xnew - x
        if nr > 0:
            lin = float(np.linalg.norm(r + J @ last)) / nr
        lins.append(lin)
        start = (_resume_factor(seen, nr, lin, stepper.kind, hist + [n_new], opts)
                 if resume and start == _CUT_FACTORS[0] else _CUT_FACTORS[0])
        x = xnew
        known = n_new if _JUDGED_ONCE else None
        if (_at_local_minimum(hist + [n_new], lins, opts)
                and not done(x)):
            status = "stalled"
            r, J = prob.evaluate(x, jacobian=True)
            hist.append(float(np.linalg.norm(r)))
            break
    rep = StageReport(name, it, hist[0], hist[-1], status, rank, prob.n_free,
                      time.perf_counter() - t0, step=kind, history=tuple(hist), linear_history=tuple(lins))
    if status != "converged":
        rep = diagnose_stall(rep, r, J, hist, lin, opts.stall_window)
    return x, rep


def _extrapolated_limit(hist, k: int) -> float:
    """The limit of ``||c||`` if its last ``k`` decrements keep falling
    geometrically (their mean ratio ``q``): ``c_n - d_n q / (1 - q)``; -inf
    when they do not fall (no finite extrapolation)."""
    if k < 2 or len(hist) < k + 1:
        return float("-inf")
    c = np.asarray(hist[-k - 1:], dtype=np.float64)
    d = c[:-1] - c[1:]
    if not np.all(d > 0):
        return float("-inf")
    q = (d[-1] / d[0]) ** (1.0 / (k - 1))
    if not q < 1.0:
        return float("-inf")
    return float(c[-1] - d[-1] * q / (1.0 - q))


def _at_local_minimum(hist, lins, opts: PolishOptions) -> bool:
    """A stage sits in the basin of a local minimum of ``||c||`` (not of a
    zero) when, for the last ``minimum_window`` steps, the linearisation
    removed less than ``1 - POLISH_MINIMUM_LINEAR`` of ``c`` and the
    geometric extrapolation of ``||c||`` stays above
    ``POLISH_MINIMUM_LIMIT`` of its value: Gauss-Newton creeps towards a
    non-zero minimum (diagnose_stall)."""
    w = opts.minimum_window
    if w <= 0 or len(lins) < w or min(lins[-w:]) < POLISH_MINIMUM_LINEAR:
        return False
    return _extrapolated_limit(hist, w) >= POLISH_MINIMUM_LIMIT * hist[-1]


def _norm2_estimate(J, iterations: int = 30) -> float:
    """``||J||_2`` by power iteration on ``J^T J`` (a lower bound, within a
    few per cent after 30 iterations on these Jacobians)."""
    if J.shape[1] == 0 or J.nnz == 0:
        return 0.0
    v = np.random.default_rng(0).normal(size=J.shape[1])
    s = 0.0
    for _ in range(iterations):
        v /= np.linalg.norm(v)
        u = J @ v
        s = float(np.linalg.norm(u))
        v = J.T @ u
        if not np.linalg.norm(v) > 0:
            break
    return s


def diagnose_stall(rep: StageReport, r, J, hist, lin: float, window: int) -> StageReport:
    """Why a Gauss-Newton stage stopped short of its goal, measured at its last
    iterate (``r``, ``J``): the gradient ratio ``||J^T c|| / (||J||_2 ||c||)``
    (the cosine between ``c`` and the Jacobian's range), the linear ratio
    ``||c + J h|| / ||c||`` of the last step and the rate of ``||c||`` over the
    last ``window`` iterations.  Classification (``rep.reason``):

    - linear ratio >= ``STALL_LINEAR_MINIMUM``: the linearisation cannot
      remove ``c`` -- ``c`` is (nearly) orthogonal to the range of ``J``: a
      local minimum of ``||c||``, no exact solution near the start;
    - else, status "no_descent": the linear model would remove ``c`` but no
      trial point of the step reduces it (the constraints curve away within
      the step: the start is outside the region where Gauss-Newton converges);
    - else: the linear model removes most of ``c`` but ``||c||`` falls by
      only ``rate`` per iteration -- linear convergence, the signature of a
      rank-deficient (singular) solution set, where the minimum-norm step
      loses the quadratic rate.
    """
    nr = float(np.linalg.norm(r))
    g = float(np.linalg.norm(J.T @ r)) if J is not None else float("nan")
    nj = _norm2_estimate(J) if J is not None else float("nan")
    grad = g / (nj * nr) if nj > 0 and nr > 0 else float("nan")
    k = min(window, len(hist) - 1)
    rate = (hist[-1] / hist[-1 - k]) ** (1.0 / k) if k > 0 and hist[-1 - k] > 0 else float("nan")
    if np.isfinite(lin) and lin >= STALL_LINEAR_MINIMUM:
        kind = "local_minimum"
        lim = _extrapolated_limit(hist, min(5, len(hist) - 1))
        ext = (f", extrapolated limit of ||c|| {lim:.1e}" if np.isfinite(lim) and lim > 0 else "")
        why = (f"a local minimum of ||c|| ({rep.residual:.1e}{ext}): the linearised step removes only "
               f"{100 * (1 - lin):.2g} % of c (||c + J h|| / ||c|| = {lin:.3g}), "
               f"||J^T c|| / (||J|| ||c||) = {grad:.1e}: c is nearly orthogonal to the Jacobian's range, "
               f"no exact solution near the start")
    elif rep.status == "no_descent":
        kind = "no_descent"
        why = (f"no trial point of the step reduces ||c|| ({rep.residual:.1e}) although the linearisation "
               f"removes {100 * (1 - lin):.3g} % of it (||c + J h|| / ||c|| = {lin:.1e}, ||J^T c|| / "
               f"(||J|| ||c||) = {grad:.1e}): the constraints curve away within the step")
    else:
        kind = "linear"
        why = (f"slow linear convergence: ||c|| ({rep.residual:.1e}) falls by {rate:.3g} per iteration "
               f"although the linearised step removes {100 * (1 - lin):.3g} % of it (||c + J h|| / ||c|| = "
               f"{lin:.1e}, ||J^T c|| / (||J|| ||c||) = {grad:.1e}): a singular (rank-deficient) solution set "
               f"or a zero far away")
    return replace(rep, reason=why, gradient_ratio=grad, linear_ratio=lin, rate=rate, stall=kind)


def _resume_factor(seen, nr: float, lin: float, kind: str, hist, opts: PolishOptions) -> float:
    """Where the next step's trials start (:func:`gauss_newton`'s ``resume``), given this step's
    whole schedule ``seen`` (``(factor, ||c(x + h)||)`` of every full trial, the accepted one last)
    from ``||c(x)|| = nr``: past the finer trials that raised ``||c||`` by at least
    ``POLISH_RESUME_MARGIN``, up to the accepted factor, where the step is the sparse "normal" kind
    (every trial one factorisation) and the stage shows the signature of :func:`_at_local_minimum`
    as far as its history ``hist`` (``||c||`` of every iterate, the new one last) measures it: this
    step's linearisation removed less than ``1 - POLISH_MINIMUM_LINEAR`` of ``c`` (``lin``) and the
    geometric extrapolation of ``||c||`` over its last ``min(minimum_window, steps)`` (at least 2)
    decrements stays above ``POLISH_MINIMUM_LIMIT`` of its value.  Else the finest (1.0, as without
    it).  The caller asks only after a step that ran its whole schedule, so every skipped trial was
    measured one step before and is measured again at the next.

    Not a proof that a skipped trial would fail again: measured (notes/pos10.md) on every polish
    of benchmarks/table1.py, flex_table1.py, interpolate_rate.py, the captured Table 1 polish inputs
    and the tests' inputs, the path is the same bit for bit.  The guards are what keep out the
    stalled-looking stage that escapes (tests/test_free_base_continuation.py's flat corner: 14
    steps at 1e4 with linear ratios 0.93-0.95 while its 1e2 trial crept from 2.0 to 1.02, then 1e2,
    1 and converged; resumed on the linear ratio alone, it ran into max_iterations).  Where nothing
    from the resumed factor on reduces ``||c||``, :func:`_descent` runs the whole schedule."""
    finest = _CUT_FACTORS[0]
    if kind != "normal" or not seen or not seen[-1][1] < nr or not nr > 0:
        return finest
    if not (np.isfinite(lin) and lin >= POLISH_MINIMUM_LINEAR):
        return finest
    k = min(opts.minimum_window, len(hist) - 1)
    if k < 2 or not _extrapolated_limit(hist, k) >= POLISH_MINIMUM_LIMIT * hist[-1]:
        return finest
    start = finest
    for i, (_, nt) in enumerate(seen[:-1]):
        if not nt >= POLISH_RESUME_MARGIN * nr:
            break
        start = seen[i + 1][0]
    return start


def _descent(prob, stepper, x, nr, start: float = 1.0, seen=None):
    """The first trial point that reduces ``||c||``: full minimum-norm steps at
    rising truncation, then halved steps at the finest, as ``(x, rank, ||c(x)||)``
    (the norm it evaluated, so that the caller does not evaluate it again); None
    if none does.  ``start``: the trials begin at that truncation factor
    (:func:`_resume_factor`); where none from there reduces ``||c||``, the whole
    schedule from the finest runs as with ``start = 1``.  ``seen``: a list that
    receives ``(factor, ||c(x + h)||)`` of every full trial (of the whole schedule
    only: empty after a resumed step)."""
    first = None
    for factor in _CUT_FACTORS:
        if factor < start:
            continue
        h = stepper.step(factor)
        if h is None:
            break
        if first is None:
            first = (h, stepper.rank)
        nt = float(np.linalg.norm(prob.residuals(x + h)))
        if seen is not None and start == _CUT_FACTORS[0]:
            seen.append((factor, nt))
        if nt < nr:
            return x + h, stepper.rank, nt
    if start > _CUT_FACTORS[0]:
        return _descent(prob, stepper, x, nr, _CUT_FACTORS[0], seen)
    if first is None:
        return None
    h, rank = first
    t = 0.5
    for _ in range(8):
        nt = float(np.linalg.norm(prob.residuals(x + t * h)))
        if nt < nr:
            return x + t * h, rank, nt
        t *= 0.5
    return None


# ----------------------------------------------------------------------------- measures

def flex_residuals(P, F, D1, D2=None) -> Tuple[float, float]:
    """(13) and (15) relative residuals of derivatives ``D1`` (``D2``) of
    positions ``P`` (N, nV, 3): ``max |<e, de>| / max(|e| max|de|)`` and
    ``max |<e, dde> + |de|^2| / max(|e| max|dde| + max|de|^2)`` over the six
    pairs of every face (e, de, dde the pair differences); nan when absent."""
    pairs, _ = face_pairs(F)
    P = np.asarray(P, dtype=np.float64).reshape(-1, *np.shape(P)[-2:])
    e = P[:, pairs[:, 0]] - P[:, pairs[:, 1]]
    ne = np.linalg.norm(e, axis=-1)
    if D1 is None:
        return float("nan"), float("nan")
    D1 = np.asarray(D1, dtype=np.float64).reshape(P.shape)
    de = D1[:, pairs[:, 0]] - D1[:, pairs[:, 1]]
    nde = np.linalg.norm(de, axis=-1)
    c1 = np.abs(np.einsum("npk,npk->np", e, de))
    r13 = float(c1.max() / max(float((ne * nde.max()).max()), 1e-300))
    if D2 is None:
        return r13, float("nan")
    D2 = np.asarray(D2, dtype=np.float64).reshape(P.shape)
    dde = D2[:, pairs[:, 0]] - D2[:, pairs[:, 1]]
    c2 = np.abs(np.einsum("npk,npk->np", e, dde) + np.einsum("npk,npk->np", de, de))
    scale2 = ne * np.linalg.norm(dde, axis=-1).max() + (nde ** 2).max()
    return r13, float(c2.max() / max(float(scale2.max()), 1e-300))


def _face_volumes(P, F):
    Q = np.asarray(P)[..., np.asarray(F), :]
    a, b, c = Q[..., 1, :] - Q[..., 0, :], Q[..., 2, :] - Q[..., 0, :], Q[..., 3, :] - Q[..., 0, :]
    return np.einsum("...k,...k->...", a, np.cross(b, c))


def orientation_flips(P, F, reference: int = 0, scale: float = 1.0) -> int:
    """Faces x positions whose volume (11) has the opposite sign of M_0's,
    counted where both volumes exceed ``ORIENTATION_MIN_VOLUME * scale^3``."""
    vol = _face_volumes(P, F)
    thr = ORIENTATION_MIN_VOLUME * scale ** 3
    v0 = vol[reference]
    clear = (np.abs(vol) > thr) & (np.abs(v0) > thr)[None]
    return int(np.sum(clear & (np.sign(vol) != np.sign(v0)[None])))


def _handle_error(Ps, handle):
    if handle is None:
        return float("nan")
    i, j, d = handle
    got = np.linalg.norm(Ps[:, i] - Ps[:, j], axis=1)
    return float(np.max(np.abs(got - d) / d))


def _emax(Ps, F, reference):
    return isometry_metrics(Ps, F, reference=reference).emax


# ----------------------------------------------------------------------------- positions

def _position_problem(Ps, F, reference, free_shape, handle_s, planar=None):
    """Positions problem: c_len, c_vol of every position against the
    reference, the handle (M_0 fixed unless ``free_shape``); with the shape
    free and face indices ``planar``, c_planar / c_norm (20) of those faces
    on every position (:func:`_planar_blocks`)."""
    lay, X, blocks, part = _position_blocks(Ps, F, reference, free_shape, handle_s, planar)
    return lay, X, Problem(lay, blocks, partition=part)


def _position_blocks(Ps, F, reference, free_shape, handle_s, planar=None):
    """``(layout, X, blocks, partition)`` of :func:`_position_problem`, the Problem not built."""
    N, nV = Ps.shape[:2]
    lay = VariableLayout()
    X = lay.add("X", Ps.reshape(-1, 3)).reshape(N, nV, 3)
    if not free_shape:
        lay.fix("X", rows=np.arange(reference * nV, (reference + 1) * nV))
    others = np.array([k for k in range(N) if k != reference], dtype=np.int64)
    Y = np.repeat(X[reference:reference + 1], others.size, axis=0)
    blocks = [CLen(F, X[others], Y), CVol(F, X[others], Y)]
    if handle_s is not None:
        blocks.append(CHandle(handle_s[0], handle_s[1], X, handle_s[2]))
    groups = [X]
    if free_shape and planar is not None and len(planar):
        pblocks, Nidx = _planar_blocks(lay, X, Ps, F, planar)
        blocks += pblocks
        groups.append(Nidx)
    part = position_partition(groups, reference) if free_shape else None
    return lay, X, blocks, part


def planar_input_faces(X, F, tol: float = POLISH_PLANAR_INPUT_TOL,
                       face_tol: float = POLISH_PLANAR_FACE_TOL) -> np.ndarray:
    """Indices of the faces of ``X`` (nV, 3) that the polish keeps planar
    (planarity by numeric.metrics.face_planarity): every face when all are
    planar to ``tol`` (a planar-quad mesh to the precision of the solver that
    made it), else the faces planar to ``face_tol`` (planar by construction).
    A per-face test at ``tol`` would catch the faces of a fine skew mesh that
    are nearly planar by smoothness (refined rows 16b, 23r: 20 and 13 faces
    between 3.7e-6 and 1e-4, while the planar row 16d spans 1.2e-8 .. 9.6e-6)."""
    p = face_planarity(X, F)
    if p.size and float(p.max()) <= tol:
        return np.arange(p.size, dtype=np.int64)
    return np.flatnonzero(p <= face_tol).astype(np.int64)


def _planar_blocks(lay, X, Ps, F, planar):
    """Planarity (20) of the faces ``planar`` on every position: a normal
    variable ``n_f`` per face and position (group "N", started at the unit
    normal of the diagonals), c_planar ``<v_i - v_j, n_f>`` on the face's six
    pairs and c_norm ``|n_f|^2 - 1``.  Returns ``(blocks, N index (N, np, 3))``."""
    Fp = np.asarray(F)[np.asarray(planar, dtype=np.int64)]
    Q = Ps[:, Fp]                                       # (N, np, 4, 3)
    n = np.cross(Q[:, :, 2] - Q[:, :, 0], Q[:, :, 3] - Q[:, :, 1])
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    Nidx = lay.add("N", n.reshape(-1, 3)).reshape(Ps.shape[0], Fp.shape[0], 3)
    return [CPlanar(Fp, X, Nidx), CNorm(Nidx)], Nidx


@functools.lru_cache(maxsize=8)
def _pair_structure(shape, data, nV: int, handle_ij) -> Problem:
    """The Problem of :func:`_position_blocks` for a held pair ``(M_0, M_k)`` (reference 0, shape held)
    of faces ``(shape, data)``, ``nV`` vertices and the handle's vertex pair ``handle_ij`` (or None):
    its blocks and Jacobian pattern hold index arrays only (the handle's distances are set per call,
    :func:`_held_pair`), the same for every position of a sequence and every corrector step."""
    F = _faces_of((shape, data))
    lay = VariableLayout()
    X = lay.add("X", np.zeros((2 * nV, 3))).reshape(2, nV, 3)
    lay.fix("X", rows=np.arange(0, nV))
    Y = np.repeat(X[0:1], 1, axis=0)
    blocks = [CLen(F, X[[1]], Y), CVol(F, X[[1]], Y)]
    if handle_ij is not None:
        blocks.append(CHandle(handle_ij[0], handle_ij[1], X, np.ones(2)))
    return Problem(lay, blocks)


def _held_pair(Q, F, handle_s):
    """``(layout, blocks, problem())`` of a held pair ``Q = (M_0, M_k)`` (:func:`_position_blocks` with
    reference 0, the shape held): where ``_CHECK_FIRST``, the blocks and Problem of
    :func:`_pair_structure` evaluated at this pair's vector (the handle block a copy with this pair's
    distances, ``d2`` computed as CHandle does); ``problem()`` builds (or copies) the Problem."""
    if not _CHECK_FIRST:
        lay, _, blocks, _ = _position_blocks(Q, F, 0, False, handle_s)
        return lay, blocks, lambda: Problem(lay, blocks)
    nV = Q.shape[1]
    lay = VariableLayout()
    lay.add("X", Q.reshape(-1, 3))
    lay.fix("X", rows=np.arange(0, nV))
    ij = None if handle_s is None else (int(handle_s[0]), int(handle_s[1]))
    cached = _pair_structure(*_faces_key(F), nV, ij)
    blocks = list(cached.blocks)
    if ij is not None:
        h = copy.copy(blocks[2])
        d = np.asarray(handle_s[2], dtype=np.float64).ravel()
        if d.shape[0] != 2:
            raise MeshError(f"c_handle: {d.shape[0]} distances for 2 meshes")
        h.d2 = d * d
        blocks[2] = h

    def problem():
        prob = copy.copy(cached)
        prob.z0 = lay.initial()
        prob.blocks = blocks
        return prob
    return lay, blocks, problem


def _planarity(Ps, F, planar) -> float:
    """Largest planarity of the faces ``planar`` over all positions (nan: none)."""
    if planar is None or not len(planar):
        return float("nan")
    Fp = np.asarray(F)[planar]
    return float(max(face_planarity(Q, Fp).max() for Q in Ps))


def _positions_done(lay, prob, F, shape, reference, handle_s, goal, planar=None):
    N, nV = shape
    Xi = lay.index("X")

    def done(x):
        return _positions_met(prob.full(x)[Xi].reshape(N, nV, 3), F, reference, handle_s, goal, planar)
    return done


def _positions_met(Q, F, reference, handle_s, goal, planar=None) -> bool:
    """The test of :func:`_positions_done` on the positions ``Q`` (N, nV, 3)."""
    if _emax(Q, F, reference) > goal:
        return False
    if handle_s is not None and _handle_error(Q, handle_s) > goal:
        return False
    if planar is not None and len(planar) and not _planarity(Q, F, planar) <= goal:
        return False
    vol = _face_volumes(Q, F)
    return bool(np.abs(vol - vol[reference]).max() <= goal)


def correct_position(X, X_ref, F, *, handle=None, options: PolishOptions = PolishOptions(),
                     scale: Optional[float] = None) -> Tuple[np.ndarray, StageReport]:
    """One position ``X`` (nV, 3) made isometric to the fixed ``X_ref`` (c_len
    (10), c_vol (11)) and, with ``handle = (i, j, d)``, at handle distance
    ``d``: Gauss-Newton with minimum-norm steps.  Units: input; the problem
    is solved in units of ``scale`` (default the mean edge length of
    ``X_ref``).  Returns ``(X, StageReport)``."""
    F = np.asarray(F)
    s = mesh_scale(X_ref, F) if scale is None else float(scale)
    Ps = np.stack([np.asarray(X_ref, float), np.asarray(X, float)]) / s
    hs = None
    if handle is not None:
        hs = (int(handle[0]), int(handle[1]),
              np.array([np.linalg.norm(Ps[0, handle[0]] - Ps[0, handle[1]]), handle[2] / s]))
    lay, _, problem = _held_pair(Ps, F, hs)
    prob = problem()
    done = _positions_done(lay, prob, F, Ps.shape[:2], 0, hs, options.emax_goal)
    x, rep = gauss_newton(prob, done, options, "position")
    return lay.values(prob.full(x), "X").reshape(2, -1, 3)[1] * s, rep


def _patient(opts: PolishOptions) -> PolishOptions:
    """The options of a shape-free stage: at least FREE_SHAPE_* patience
    (linear convergence near singular solution sets); the "auto" step is
    the sparse normal equations (module docstring, "Steps")."""
    return replace(opts, stall_window=max(opts.stall_window, FREE_SHAPE_STALL_WINDOW),
                   stall_factor=max(opts.stall_factor, FREE_SHAPE_STALL_FACTOR),
                   max_iterations=max(opts.max_iterations, FREE_SHAPE_MAX_ITERATIONS),
                   step=POLISH_FREE_SHAPE_STEP if opts.step == "auto" else opts.step)


#: The shape-free positions stage skips, every other step, the finer trials that failed by a margin in
#: the local-minimum regime (:func:`_resume_factor`); ``[False]``: the whole schedule every step (the
#: code before, tests/test_resume_pos10.py compares the two).
_RESUME = [True]


def _polish_positions(Ps, F, reference, free_shape, handle_s, opts, planar=None):
    """All positions (scaled units): one coupled problem when the shape is
    free (with the planarity of the faces ``planar``), else one small problem
    per position against the fixed M_0."""
    N, nV = Ps.shape[:2]
    if free_shape or N == 1:
        pl = planar if free_shape else None
        lay, _, prob = _position_problem(Ps, F, reference, True, handle_s, planar=pl)
        done = _positions_done(lay, prob, F, (N, nV), reference, handle_s, opts.emax_goal, pl)
        x, rep = gauss_newton(prob, done, _patient(opts), "positions (shape free)", resume=_RESUME[0])
        return lay.values(prob.full(x), "X").reshape(N, nV, 3), [rep]
    out = Ps.copy()
    reps = []
    for k in range(N):
        if k == reference:
            continue
        hs = None
        if handle_s is not None:
            hs = (handle_s[0], handle_s[1], np.array([handle_s[2][reference], handle_s[2][k]]))
        Q = np.stack([Ps[reference], Ps[k]])
        lay, blocks, problem = _held_pair(Q, F, hs)
        rep = _positions_at_goal(lay, blocks, F, nV, hs, opts, f"position {k}") if _CHECK_FIRST else None
        if rep is not None:                 # gauss_newton's first test, the Problem not built
            out[k] = lay.values(lay.initial(), "X").reshape(2, nV, 3)[1]
            reps.append(rep)
            continue
        prob = problem()
        done = _positions_done(lay, prob, F, (2, nV), 0, hs, opts.emax_goal)
        x, rep = gauss_newton(prob, done, opts, f"position {k}")
        out[k] = lay.values(prob.full(x), "X").reshape(2, nV, 3)[1]
        reps.append(rep)
    return out, reps


def _positions_at_goal(lay, blocks, F, nV, handle_s, opts, name) -> Optional[StageReport]:
    """:func:`gauss_newton`'s report of a held position pair ``(M_0, M_k)`` that meets its goal at
    the start (0 iterations; its first test, ``||c||`` finite and :func:`_positions_done`), computed
    without building the Problem (:class:`_Unbuilt`: the same numbers); None where it does not."""
    t0 = time.perf_counter()
    u = _Unbuilt(lay, blocks)
    nr = float(np.linalg.norm(u.r))
    if not (np.isfinite(nr) and _positions_met(u.z[lay.index("X")].reshape(2, nV, 3), F, 0, handle_s,
                                               opts.emax_goal)):
        return None
    return StageReport(name, 0, nr, nr, "converged", None, u.n_free, time.perf_counter() - t0,
                       step=_step_kind(opts, u.n_free), history=(nr,), linear_history=())


# ----------------------------------------------------------------------------- derivatives

def _derivative_blocks(F, X, D1, D2, order, fixed_face):
    """(13)/(15) with the volume rows, (18) and (17) for index arrays (nb, nV, 3)."""
    f0 = np.asarray(F)[fixed_face]
    blocks = [CFl1(F, X, D1), CVolDot(F, X, D1, order=1), CFix(f0, D1, order=1), CFlNorm(D1)]
    if order == 2:
        blocks += [CFl2(F, X, D1, D2), CVolDot(F, X, D1, D2, order=2), CFix(f0, D2, order=2)]
    return blocks


def _rigid_fit(X, T, verts):
    """``(c, cbar)`` of the infinitesimal rigid motion ``c x v + cbar`` fitted to ``T`` on the
    vertices ``verts`` (least squares)."""
    A = np.zeros((3 * len(verts), 6))
    Xv = X[verts]
    for r, (x, y, z) in enumerate(Xv):
        A[3 * r:3 * r + 3, :3] = [[0, z, -y], [-z, 0, x], [y, -x, 0]]
        A[3 * r:3 * r + 3, 3:] = np.eye(3)
    sol = np.linalg.lstsq(A, T[verts].ravel(), rcond=None)[0]
    return sol[:3], sol[3:]


def _trivial_part(X, T, verts):
    """The rigid motion ``c x v + cbar`` fitted to ``T`` on the vertices ``verts``
    (least squares), evaluated at every vertex of ``X``."""
    c, cbar = _rigid_fit(X, T, verts)
    return np.cross(c, X) + cbar


def _start_velocities(Ps, F, given, fixed_face):
    """Velocities to start from (scaled units, (17) normalised): the given
    ones, else the sequence's tangent with face f_0's rigid motion removed,
    else (one position, or congruent neighbours) the smallest singular vector."""
    N = Ps.shape[0]
    f0 = np.asarray(F)[fixed_face]
    if given is not None:
        T = np.array(given, dtype=np.float64)
    elif N >= 2:
        T = np.empty_like(Ps)
        T[1:-1] = Ps[2:] - Ps[:-2]
        T[0], T[-1] = Ps[1] - Ps[0], Ps[-1] - Ps[-2]
    else:
        T = None
    out = np.empty_like(Ps)
    for k in range(N):
        t = None
        if T is not None:
            t = T[k] - _trivial_part(Ps[k], T[k], f0)
            if not np.linalg.norm(t) > 1e-9 * np.sqrt(Ps.shape[1]):
                t = None
        if t is None:
            t = initial_derivatives(Ps[k], F, 1, fixed_face)[0]
        out[k] = t / np.sqrt(np.mean(np.sum(t * t, axis=1)))
    return out


def _given_start(Ps, F, velocities, accelerations, D1, fixed_face, order):
    """The given derivatives carried to the stage's frame and scale, per position ``(D1[k], D2)``
    or None (scaled units; :func:`_derivatives_of_position` checks them against the stage's goal).

    :func:`_start_velocities` made the start ``D1[k] = a (T - W x - w)`` from the given velocity
    ``T``: face f_0's fitted rigid motion ``W x + w`` (``W v = c x v``) removed, then (17)-normalised
    (``a``).  That is the velocity of the path ``Q(t) P(t) + q(t)`` with ``Q(0) = I``, ``Q'(0) = -W``,
    reparametrised by ``t = a u``; its acceleration is ``a^2 (A - 2 W T + Q''(0) x + q''(0))`` with
    ``sym Q''(0) = W^2`` and the rest an infinitesimal rigid motion, chosen (fitted on f_0, as for
    ``T``) to hold f_0 to second order (18).  (13), (15), the volume rows are invariant under rigid
    motions of the path and (15) is homogeneous of degree 2 in the parameter, so this is the same
    flexion seen from f_0 -- exactly, for exact input; the check decides to rounding.  None where the
    start did not come from a given velocity (it fell back to the smallest singular vector) or an
    order-2 stage has no given accelerations."""
    if velocities is None or (order == 2 and accelerations is None):
        return None
    f0 = np.asarray(F)[fixed_face]
    T = np.asarray(velocities, dtype=np.float64)
    out = []
    for k in range(Ps.shape[0]):
        X = Ps[k]
        c, cbar = _rigid_fit(X, T[k], f0)
        t = T[k] - (np.cross(c, X) + cbar)
        rms = np.sqrt(np.mean(np.sum(t * t, axis=1)))
        if not np.linalg.norm(t) > 1e-9 * np.sqrt(Ps.shape[1]):
            out.append(None)                    # _start_velocities fell back: nothing given to check
            continue
        if order < 2:
            out.append((D1[k], None))
            continue
        A1 = np.asarray(accelerations[k], dtype=np.float64) - 2.0 * np.cross(c, T[k]) + np.cross(c, np.cross(c, X))
        A2 = A1 - _trivial_part(X, A1, f0)
        out.append((D1[k], A2 / (rms * rms)))
    return out


def _derivatives_done(lay, prob, F, order, goal, nb, nV):
    def done(x):
        return _derivatives_met(lay, prob.full(x), lambda: prob.max_abs_constraint(x), F, order, goal, nb, nV)
    return done


def _derivatives_met(lay, z, max_abs, F, order, goal, nb, nV, flex=None) -> bool:
    """The test of :func:`_derivatives_done` at the full vector ``z``; ``max_abs()``: the blocks'
    largest ``|c|`` there (read only when (13) / (15) pass); ``flex``: (13) / (15) at ``z`` when the
    caller computed them already (:func:`flex_residuals` of the same arrays)."""
    if flex is None:
        P = z[lay.index("X")].reshape(nb, nV, 3)
        d1 = z[lay.index("D1")].reshape(nb, nV, 3)
        d2 = z[lay.index("D2")].reshape(nb, nV, 3) if order == 2 else None
        flex = flex_residuals(P, F, d1, d2)
    r13, r15 = flex
    if r13 > goal or (order == 2 and r15 > goal):
        return False
    mc = max_abs()
    return all(mc[k] <= goal for k in mc if not k.startswith("c_fl,") or k == "c_fl,norm")


def _linear_derivatives(Xk, t, F, order, opts, nullity=None, unreachable=None):
    """Derivatives of one position by linear algebra (one dense SVD), or None
    for meshes above ``POLISH_DERIVATIVE_DENSE_LIMIT`` columns.

    The velocity rows (13) + volume + (18) form a matrix ``A``; c_fl,2, the
    2nd-order volume rows and c_fix^2 are ``A D2 + b(D1)``, with the same
    ``A``.  So ``D1`` = the projection of the start ``t`` onto ``null(A)``,
    (17)-normalised, and ``D2 = -A^+ b(D1)`` (truncated pseudo-inverse):
    exact when the position is 1st (2nd) order flexible along ``t``.  ``nullity``: a list
    that receives the nullity of ``A`` (the count of :func:`flexion_basis`) when the SVD ran.
    With ``opts.dense_qr`` the rank, null space and pseudo-inverse come from a pivoted QR
    where its gap test certifies the SVD's rank (numeric.minimum_norm; 16d: 35 against 92 ms
    per position; velocities within 2e-13, accelerations within 1e-12 relative of the SVD's,
    (13)/(15) residuals as small), else from the SVD as before.  ``unreachable``: a list that
    receives ``(reason, (D1, D2))`` where ``A`` has nullity 0 and its smallest singular value
    proves the derivatives goal unreachable at this position (:func:`_flexion_unreachable`; the
    QR's bound only as a pre-test, the SVD's decides): the reason and the least-squares
    derivatives (D1 the smallest right singular vector, D2 as above); the return value is None
    there as before."""
    nV = Xk.shape[0]
    if 3 * nV > POLISH_DERIVATIVE_DENSE_LIMIT:
        return None
    lay, X, D1, D2, A = _velocity_matrix(Xk, F, opts)
    f0 = np.asarray(F)[opts.fixed_face]
    qrf = rank_revealing_qr(A, opts.rank_rtol) if opts.dense_qr else None
    if qrf is not None:
        # the SVD's rank, null space and truncated pseudo-inverse through the pivoted QR
        # (numeric.minimum_norm: the same rank; the same projection and D2 to rounding)
        if nullity is not None:
            nullity.append(qrf.nullity)
        if not qrf.nullity:
            if unreachable is None or not _flexion_unreachable(A, qrf.sigma_r, _qr_margin(A, qrf), Xk,
                                                               F, opts.flex_goal, "pivoted QR"):
                return None
            # proved by the QR's bound: the SVD below gives the least-squares velocity (and its own bound)
        else:
            Nb = qrf.null_basis().T
            d1 = Nb.T @ (Nb @ t.ravel())
            if np.linalg.norm(d1) > 0:
                return _second_from_first(Xk, d1, F, order, lay, X, D1, D2, f0, lambda b: -qrf.solve(b))
        nullity = None          # counted above; the start is orthogonal to the null space: the SVD's choice
    if unreachable is not None and A.shape[0] >= A.shape[1]:
        first = _values_first(A, t, Xk, F, order, opts, (lay, X, D1, D2, f0))
        if first is not None:
            # the full SVD's decisions, taken from its values alone (nullity 0; proved or not)
            if nullity is not None:
                nullity.append(0)
            unreachable.extend(first)
            return None
    # the whole right singular basis (the null space) needs full matrices only when A is wide
    U, sv, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])
    svf = np.concatenate([sv, np.zeros(max(0, Vt.shape[0] - sv.size))])
    null = svf <= opts.rank_rtol * max(float(sv.max()), 1e-300)
    if nullity is not None:
        # A is the matrix of flexion_basis (same blocks, same columns, same SVD call): its nullity is
        # the position's count of non-trivial infinitesimal flexions, kept for the report
        nullity.append(int(null.sum()))
    keep = sv > opts.rank_rtol * max(float(sv.max()), 1e-300)

    def pinv(b):
        return -(Vt[:sv.size][keep].T @ ((U[:, :sv.size][:, keep].T @ b) / sv[keep]))
    if not null.any():
        # LAPACK's SVD: computed singular values within ~max(m, n) eps sigma_max of A's
        why = ([] if unreachable is None or A.shape[0] < A.shape[1] else
               _flexion_unreachable(A, float(sv[-1]), max(A.shape) * _EPS * float(sv[0]), Xk, F,
                                    opts.flex_goal, "SVD"))
        if why:
            # the least-squares velocity: the smallest right singular vector (minimises ||A d|| under
            # (17)), signed along the start; D2 the pseudo-inverse solution of (15) given it
            v = Vt[sv.size - 1].copy()
            v = -v if float(v @ t.ravel()) < 0 else v
            unreachable.append((why[0], _second_from_first(Xk, v, F, order, lay, X, D1, D2, f0, pinv)))
        return None
    Nb = Vt[null]
    d1 = Nb.T @ (Nb @ t.ravel())
    if not np.linalg.norm(d1) > 0:
        d1 = Nb[0].copy()
    return _second_from_first(Xk, d1, F, order, lay, X, D1, D2, f0, pinv)


def _velocity_matrix(Xk, F, opts):
    """``(layout, X, D1, D2, A)`` of :func:`_linear_derivatives`: ``A`` the dense matrix of (13) +
    volume rows + (18) at the fixed position ``Xk`` (the D1-Jacobian, written on the D2 columns)."""
    lay = VariableLayout()
    X = lay.add("X", Xk)[None]
    D1 = lay.add("D1", np.zeros_like(Xk))[None]
    D2 = lay.add("D2", np.zeros_like(Xk))[None]
    lay.fix("X")
    lay.fix("D1")
    if _CHECK_FIRST:
        # the blocks and the Problem's pattern depend on F and |V| only (index arrays, no values): built
        # once per mesh, evaluated at this position's vector (the same Problem.evaluate, the same bits)
        f0 = tuple(np.asarray(F)[opts.fixed_face].tolist())
        prob = copy.copy(_velocity_structure(*_faces_key(F), Xk.shape[0], f0)[0])
        prob.z0 = lay.initial()
    else:
        f0 = np.asarray(F)[opts.fixed_face]
        prob = Problem(lay, [CFl1(F, X, D2), CVolDot(F, X, D2, order=1), CFix(f0, D2, order=1)])
    A = prob.jacobian(lay.initial()[~lay.fixed_mask()]).toarray()
    return lay, X, D1, D2, A


def _faces_key(F) -> tuple:
    """A hashable key of the face array ``F`` (the structure caches below)."""
    F = np.ascontiguousarray(F, dtype=np.int64)
    return F.shape, F.tobytes()


def _faces_of(key) -> np.ndarray:
    shape, data = key
    return np.frombuffer(data, dtype=np.int64).reshape(shape).copy()


@functools.lru_cache(maxsize=8)
def _velocity_structure(shape, data, nV: int, f0: tuple):
    """``(Problem, rows2)`` of :func:`_velocity_matrix` / :func:`_second_from_first` for faces
    ``(shape, data)`` and ``nV`` vertices: the layout X, D1, D2 (X, D1 fixed), the rows (13) + volume +
    (18) on the D2 columns and the right-hand-side blocks c_fl,2, the 2nd-order volume rows, c_fix^2
    (``f0``: the vertices of the fixed face).
    Index arrays only (every position of a sequence has the same); the values are the caller's."""
    F = _faces_of((shape, data))
    lay = VariableLayout()
    zero = np.zeros((nV, 3))
    X, D1, D2 = (lay.add(n, zero)[None] for n in ("X", "D1", "D2"))
    lay.fix("X")
    lay.fix("D1")
    f0 = np.asarray(f0, dtype=np.int64)
    prob = Problem(lay, [CFl1(F, X, D2), CVolDot(F, X, D2, order=1), CFix(f0, D2, order=1)])
    rows2 = (CFl2(F, X, D1, D2), CVolDot(F, X, D1, D2, order=2), CFix(f0, D2, order=2))
    return prob, rows2


@functools.lru_cache(maxsize=8)
def _derivative_structure(shape, data, nV: int, order: int, fixed_face: int) -> tuple:
    """:func:`_derivative_blocks` on the layout X, D1[, D2] of one position (index arrays only)."""
    F = _faces_of((shape, data))
    lay = VariableLayout()
    zero = np.zeros((nV, 3))
    X = lay.add("X", zero)[None]
    D1 = lay.add("D1", zero)[None]
    D2 = lay.add("D2", zero)[None] if order == 2 else None
    return tuple(_derivative_blocks(F, X, D1, D2, order, fixed_face))


def _position_derivative_blocks(F, X, D1, D2, order, fixed_face):
    """:func:`_derivative_blocks` of one position's layout (X, D1[, D2] in that order): the cached
    blocks where ``_CHECK_FIRST`` (:func:`_derivative_structure`; the same index arrays)."""
    if not _CHECK_FIRST:
        return _derivative_blocks(F, X, D1, D2, order, fixed_face)
    return list(_derivative_structure(*_faces_key(F), X.shape[1], int(order), int(fixed_face)))


def _stage_nullity(Xk, F, opts) -> int:
    """The nullity :func:`_linear_derivatives` reports for the position ``Xk`` (the same matrix, the
    same rank decision: the pivoted QR where its gap test certifies the SVD's rank and
    ``opts.dense_qr``, else the SVD's count at ``rank_rtol``), computed on its own: the count of a
    position whose given derivatives met the goal, so that the stage did not factorise ``A``."""
    A = _velocity_matrix(Xk, F, opts)[4]
    qrf = rank_revealing_qr(A, opts.rank_rtol) if opts.dense_qr else None
    if qrf is not None:
        return int(qrf.nullity)
    _, sv, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])     # the stage's call, bit for bit
    svf = np.concatenate([sv, np.zeros(max(0, Vt.shape[0] - sv.size))])
    return int((svf <= opts.rank_rtol * max(float(sv.max()), 1e-300)).sum())


def _qr_margin(A, qrf) -> float:
    """How far ``qrf.sigma_r`` (``1 / ||R^{-1}||_F`` of the computed factors) may lie above
    ``sigma_min(A)``: Householder QR is backward stable (``A + dA = Q R``, ``||dA||_2 <= m n eps
    ||A||_F``, generous against Higham's Thm. 19.4) and the computed triangular inverse has
    relative error ``<= n eps kappa_F(R)`` (Higham 8.2); the margin adds both, in absolute terms."""
    m, n = A.shape
    kappa = float(np.linalg.norm(qrf.R11_inv)) * float(np.linalg.norm(A))   # ||R||_F = ||A||_F (to rounding)
    return m * n * _EPS * float(np.linalg.norm(A)) + n * _EPS * kappa * qrf.sigma_r


def _flexion_unreachable(A, sigma, margin, Xk, F, goal, how, tau=None) -> list:
    """``[text]`` when no velocity ``d`` of the fixed position ``Xk`` meets the derivatives goal
    (:func:`_derivatives_done`: (13) relative, the volume rows and c_fix (18) to ``goal``, c_fl,norm
    (17) to ``goal``), else ``[]``.  ``A`` = the rows (13) + volume + (18) (in that order, m13 =
    6 |F| pair rows first), ``sigma`` a computed smallest singular value of ``A`` (m >= n), ``margin``
    how far it may lie above the true one.

    Proof.  (17) to ``goal``: ``||d||_2^2 >= |V| (1 - goal)``.  (13) relative to ``goal``: every pair
    row ``|<e, de>| <= goal L max|de| <= goal L sqrt(2) ||d||_2`` (L the longest pair vector,
    ``|d_i - d_j|^2 <= 2 (|d_i|^2 + |d_j|^2)``); the other m_o rows ``<= goal``.  So
    ``||A d||_2^2 <= goal^2 (2 m13 L^2 ||d||^2 + m_o)`` (the inf-norm against the 2-norm over the
    row count), while ``||A d||_2 >= sigma_min(A) ||d||_2``: the goal is met only if
    ``sigma_min(A) <= tau = goal sqrt(2 m13 L^2 + m_o / (|V| (1 - goal)))``.  It is proved
    unreachable when ``sigma - margin > POLISH_UNREACHABLE_SAFETY tau`` -- for every ``d`` (any D2
    too: order 2 only adds conditions), not only along the Gauss-Newton path.  ``tau``: that
    threshold when already computed (:func:`_unreachable_tau`)."""
    tau = _unreachable_tau(A, Xk, F, goal) if tau is None else tau
    low = sigma - margin
    if not (goal < 1.0 and A.shape[0] >= A.shape[1] and low > POLISH_UNREACHABLE_SAFETY * tau):
        return []
    return [f"no infinitesimal flexion (bound: sigma_min of (13)+(18)+volume rows >= {low:.2e} "
            f"({how}) > {POLISH_UNREACHABLE_SAFETY:g} x {tau:.2e}, the largest sigma_min at which "
            f"(13), (17), (18) could hold to {goal:.0e})"]


def _unreachable_tau(A, Xk, F, goal) -> float:
    """``tau`` of :func:`_flexion_unreachable`: the largest ``sigma_min(A)`` at which (13), (17), (18)
    and the volume rows could all hold to ``goal``."""
    pairs, _ = face_pairs(F)
    nV = Xk.shape[0]
    m13 = pairs.shape[0]
    L = float(np.linalg.norm(Xk[pairs[:, 0]] - Xk[pairs[:, 1]], axis=1).max())
    return goal * float(np.sqrt(2.0 * m13 * L * L + (A.shape[0] - m13) / (nV * (1.0 - goal))))


def _values_first(A, t, Xk, F, order, opts, blocks) -> Optional[list]:
    """The SVD path of :func:`_linear_derivatives` for a tall ``A`` (m >= n) from the singular values
    alone (LAPACK's values-only gesdd: 17 against 42 ms at 20b's 684 x 363) where that path's
    decisions do not need the singular vectors: ``[]`` when ``A`` has nullity 0 and the goal is not
    proved unreachable (the full path returns None), ``[(reason, (D1, D2))]`` when it is proved (the
    reason the same text; the least-squares derivatives of :func:`_least_squares_derivatives`), None
    when the full SVD must run (a null space: its basis needs the vectors; a decision or a printed
    digit within reach of the two SVDs' difference; the inverse iteration not certain).

    The two computations of the values each lie within about ``max(m, n) eps sigma_max`` of the
    exact ones (the margin :func:`_flexion_unreachable` already allows for), so they differ by at
    most ``d = POLISH_VALUES_SVD_SPREAD max(m, n) eps sigma_max``; each decision is taken here only
    where every value within ``d`` of the computed one decides it the same way: the rank
    (``sigma_n > rank_rtol sigma_1``, the threshold itself moving by ``rank_rtol d``), the proof and
    its reason's printed bound (:func:`_flexion_unreachable` at ``sigma_n - d`` and ``sigma_n + d``
    giving the same text, the margin's own change ``max(m, n) eps d`` included)."""
    m, n = A.shape
    sv = np.linalg.svd(A, compute_uv=False)
    smax = max(float(sv.max()), 1e-300)
    d = POLISH_VALUES_SVD_SPREAD * max(m, n) * _EPS * smax
    if not float(sv[-1]) - opts.rank_rtol * smax > (1.0 + opts.rank_rtol) * d:
        return None
    margin = max(m, n) * _EPS * float(sv[0])
    tau = _unreachable_tau(A, Xk, F, opts.flex_goal)
    dd = d * (1.0 + max(m, n) * _EPS)
    lo, hi, mid = (_flexion_unreachable(A, float(sv[-1]) + e, margin, Xk, F, opts.flex_goal, "SVD", tau)
                   for e in (-dd, dd, 0.0))
    if not lo == mid == hi:
        return None
    if not mid:
        return []
    ls = _least_squares_derivatives(A, t, sv, Xk, F, order, blocks)
    return None if ls is None else [(mid[0], ls)]


def _least_squares_derivatives(A, t, sv, Xk, F, order, blocks):
    """``(D1, D2)`` of a position proved unreachable (full column rank, ``sv`` the singular values of
    ``A``), as the full SVD path defines them -- D1 the smallest right singular vector signed along
    the start ``t``, (17)-normalised, D2 ``-A^+ b(D1)`` -- from one Householder QR ``A = Q R`` (LAPACK
    geqrf, 6 ms at 684 x 363): D1 by inverse iteration ``x <- (R^T R)^{-1} x`` from ``t`` (two
    triangular solves a step), D2 the least-squares solution ``R^{-1} (Q^T b)``.  Returns None (the
    caller runs the full SVD) where the values' convergence factor ``(sigma_n / sigma_{n-1})^2``
    exceeds ``POLISH_INVERSE_ITERATION_RATE``, the start's component along the limit is below
    ``POLISH_INVERSE_ITERATION_SIGN`` (the sign could differ), or two unit iterates still differ by
    more than ``POLISH_INVERSE_ITERATION_TOL`` after ``POLISH_INVERSE_ITERATION_MAX`` steps.  Not the
    SVD's bits: both are backward-stable computations of the same vectors (the test compares them)."""
    m, n = A.shape
    tn = float(np.linalg.norm(t))
    if n < 2 or not tn > 0 or not (float(sv[-1]) / float(sv[-2])) ** 2 <= POLISH_INVERSE_ITERATION_RATE:
        return None
    qr_, tau_h, _, info = lapack.dgeqrf(A)
    if info != 0:
        return None
    R = np.asfortranarray(qr_[:n])          # LAPACK's trtrs reads only its upper triangle
    x = t.ravel() / tn
    for _ in range(POLISH_INVERSE_ITERATION_MAX):
        z, info1 = lapack.dtrtrs(R, x, lower=0, trans=1)
        y, info2 = lapack.dtrtrs(R, z, lower=0, trans=0)
        if info1 != 0 or info2 != 0:
            return None
        ny = float(np.linalg.norm(y))
        if not np.isfinite(ny) or not ny > 0:
            return None
        y /= ny
        step = float(np.linalg.norm(y - x))
        x = y
        if step <= POLISH_INVERSE_ITERATION_TOL:
            break
    else:
        return None
    if not abs(float(x @ t.ravel())) > POLISH_INVERSE_ITERATION_SIGN * tn:
        return None

    def pinv(b):
        c = lapack.dormqr("L", "T", qr_, tau_h, np.asarray(b, dtype=np.float64)[:, None], max(1, 64 * n),
                          overwrite_c=0)
        if c[-1] != 0:
            raise ValueError(f"LAPACK dormqr failed (info {c[-1]})")
        x2, info3 = lapack.dtrtrs(R, c[0][:n, 0], lower=0, trans=0)
        if info3 != 0:
            raise ValueError(f"LAPACK dtrtrs failed (info {info3})")
        return -x2
    lay, X, D1, D2, f0 = blocks
    return _second_from_first(Xk, x, F, order, lay, X, D1, D2, f0, pinv)


def _second_from_first(Xk, d1, F, order, lay, X, D1, D2, f0, pinv):
    """``(D1, D2)`` of :func:`_linear_derivatives`: ``d1`` (17)-normalised and, for order 2,
    ``D2 = pinv(b(D1))`` (``pinv``: minus the truncated pseudo-inverse applied to the
    right-hand side of c_fl,2, the 2nd-order volume rows and c_fix^2)."""
    nV = Xk.shape[0]
    d1 = (d1 / np.sqrt(np.mean(np.sum(d1.reshape(nV, 3) ** 2, axis=1)))).reshape(nV, 3)
    if order < 2:
        return d1, None
    z = lay.initial()
    z[lay.index("D1").ravel()] = d1.ravel()
    if _CHECK_FIRST:
        rows2 = _velocity_structure(*_faces_key(F), nV, tuple(np.ravel(f0).tolist()))[1]
    else:
        rows2 = [CFl2(F, X, D1, D2), CVolDot(F, X, D1, D2, order=2), CFix(f0, D2, order=2)]
    b = np.concatenate([blk.residuals(z) for blk in rows2])
    return d1, pinv(b).reshape(nV, 3)


def _given_meet_goal(Xk, given, F, order, opts, name, t0):
    """``(D1, D2, StageReport)`` when the given derivatives ``given = (D1, D2)`` (scaled units, in the
    stage's frame: :func:`_given_start`) meet the stage's own goal at ``Xk`` -- the test that ends its
    Gauss-Newton, :func:`_derivatives_done`: (13) and (15) relative, the volume rows, c_fix (18) and
    c_fl,norm (17) to ``flex_goal`` --, else None."""
    if given is None:
        return None
    # (13) / (15) first (the first test of _derivatives_done, without building the problem): a densified
    # sequence's new positions (Hermite derivatives) miss it by orders of magnitude
    r13, r15 = flex_residuals(Xk[None], F, given[0][None], None if order < 2 else given[1][None])
    if not (r13 <= opts.flex_goal and (order < 2 or r15 <= opts.flex_goal)):
        return None
    lay = VariableLayout()
    X = lay.add("X", Xk)[None]
    D1 = lay.add("D1", given[0])[None]
    D2 = lay.add("D2", given[1])[None] if order == 2 else None
    lay.fix("X")
    u = _start_reads(lay, _position_derivative_blocks(F, X, D1, D2, order, opts.fixed_face))
    r = u.r
    if not (np.all(np.isfinite(r)) and _derivatives_met(lay, u.z, u.max_abs_constraint, F, order,
                                                        opts.flex_goal, 1, Xk.shape[0], (r13, r15))):
        return None
    c = float(np.linalg.norm(r))
    why = (f"the given derivatives meet the goal ((13) {r13:.1e}" + (f", (15) {r15:.1e}" if order == 2 else "")
           + f", (17), (18), volume rows to {opts.flex_goal:.0e}): kept, not re-solved")
    rep = StageReport(name, 0, c, c, "converged", None, u.n_free, time.perf_counter() - t0, reason=why,
                      step="given")
    return given[0], given[1], rep


def _derivatives_of_position(Xk, D1k, D2k, F, order, opts, name, nullity=None, skip_unreachable=True,
                             given=None):
    """Derivatives of one position: linear algebra first, Gauss-Newton on
    (13)/(15)/(17)/(18) from there when that did not meet the goal (several
    infinitesimal flexions, a velocity that does not extend to 2nd order).  Where the
    dense SVD / QR found no non-trivial flexion and :func:`_flexion_unreachable` proves
    the goal unreachable at this fixed position, no Gauss-Newton: the SVD's least-squares
    derivatives are returned, the report's status "unreachable" and its reason the
    bound (the goal is never claimed); elsewhere, and always when not ``skip_unreachable``
    (the output is a later stage's start), the Gauss-Newton as before.  ``given``: the given
    derivatives in the stage's frame (:func:`_given_start`); where they meet the goal already
    (:func:`_given_meet_goal`) they are returned as they are, with no factorisation and no count
    (``nullity`` gets nothing: :class:`FlexionCounts` computes it where it is read); elsewhere
    everything above runs on exactly the inputs it had without ``given``."""
    t0 = time.perf_counter()
    kept = _given_meet_goal(Xk, given, F, order, opts, name, t0)
    if kept is not None:
        return kept
    nV = Xk.shape[0]
    unreachable = []
    fast = _linear_derivatives(Xk, D1k, F, order, opts, nullity,
                               unreachable if skip_unreachable else None)
    if fast is not None:
        D1k = fast[0]
        if order == 2:
            D2k = fast[1]
    elif unreachable:
        why, (D1k, D2k) = unreachable[0]
    elif order == 2 and D2k is None:
        D2k = _second_order_start(Xk, D1k, F, opts.fixed_face)
    lay = VariableLayout()
    X = lay.add("X", Xk)[None]
    D1 = lay.add("D1", D1k)[None]
    D2 = lay.add("D2", D2k)[None] if order == 2 else None
    lay.fix("X")
    blocks = _position_derivative_blocks(F, X, D1, D2, order, opts.fixed_face)
    # check first, then build: the Problem (its Jacobian pattern) only where a Gauss-Newton runs
    u = _start_reads(lay, blocks) if unreachable or fast is not None else None
    if unreachable:
        # proved (_flexion_unreachable): no velocity meets the goal at this fixed position, so the
        # Gauss-Newton could only stall; returned: the SVD's least-squares derivatives, reported as
        # they are (0 iterations, their ||c||), the goal not claimed
        c = float(np.linalg.norm(u.r))
        rep = StageReport(name, 0, c, c, "unreachable", None, u.n_free, time.perf_counter() - t0,
                          reason=why + "; returned: the least-squares velocity (the smallest right "
                          "singular vector, signed along the start, (17)-normalised) and the "
                          "pseudo-inverse accelerations of (15) given it")
        return D1k, D2k, rep
    if fast is not None and _derivatives_met(lay, u.z, u.max_abs_constraint, F, order, opts.flex_goal, 1, nV):
        c = float(np.linalg.norm(u.r))
        rep = StageReport(name, 0, c, c, "converged", None, u.n_free, time.perf_counter() - t0)
        return D1k, D2k, rep
    prob = Problem(lay, blocks) if u is None else u.problem()
    done = _derivatives_done(lay, prob, F, order, opts.flex_goal, 1, nV)
    # "auto": the sparse normal equations here too (a 165-vertex position of row 16d, 990 variables:
    # 49 dense-SVD steps took 123 s of its polish)
    dopts = replace(opts, step=POLISH_FREE_SHAPE_STEP) if opts.step == "auto" else opts
    x, rep = gauss_newton(prob, done, dopts, name)
    z = prob.full(x)
    d1 = lay.values(z, "D1")
    d2 = lay.values(z, "D2") if order == 2 else None
    return d1, d2, rep


def _second_order_start(Ps, D1, F, fixed_face):
    """Least-squares accelerations of (15) given ``D1`` (numeric.scenarios, LSQR)."""
    return _second_order_given_first(Ps, D1, F, fixed_face, Weights())


def sequence_derivatives(positions, faces, *, order: int = 2, velocities=None, accelerations=None,
                         reference: int = 0, options: PolishOptions = PolishOptions()):
    """The derivatives stage alone (positions fixed): velocities and
    accelerations (input units) of every position fulfilling (13), (15),
    (17), (18) to ``options.flex_goal``.  Returns ``(velocities,
    accelerations or None, [StageReport per position])``."""
    P = np.asarray(positions, dtype=np.float64)
    F = np.asarray(faces)
    s = mesh_scale(P[reference], F)
    Ps = P / s
    d1, d2, reps = _polish_derivatives(Ps, F, order, velocities, accelerations, s, options)
    return d1 * s, (None if d2 is None else d2 * s), reps


def _polish_derivatives(Ps, F, order, velocities, accelerations, s, opts, counts=None,
                        skip_unreachable=True):
    """Derivatives of every position (:func:`_derivatives_of_position`); ``counts``: a dict
    that receives per position the nullity its dense SVD found (:func:`_linear_derivatives`);
    ``skip_unreachable``: no Gauss-Newton where the goal is proved unreachable (False when the
    shape-free joint stage will start from these derivatives)."""
    given = None if velocities is None else np.asarray(velocities, dtype=np.float64) / s
    D1 = _start_velocities(Ps, F, given, opts.fixed_face)
    D2 = None if accelerations is None else np.asarray(accelerations, dtype=np.float64) / s
    starts = _given_start(Ps, F, given, D2, D1, opts.fixed_face, order) if opts.keep_given else None
    out2 = np.zeros_like(D1) if order == 2 else None
    reps = []
    for k in range(Ps.shape[0]):
        nullity = []
        d1, d2, rep = _derivatives_of_position(Ps[k], D1[k], None if D2 is None else D2[k], F,
                                               order, opts, f"derivatives {k}", nullity,
                                               skip_unreachable, None if starts is None else starts[k])
        if counts is not None and nullity:
            counts[k] = nullity[0]
        D1[k] = d1
        if d2 is not None:
            out2[k] = d2
        reps.append(rep)
    return D1, out2, reps


# ----------------------------------------------------------------------------- joint

def _polish_joint(Ps, D1, D2, F, reference, handle_s, opts, planar=None):
    """Positions and derivatives together, every position free (scaled units),
    the faces ``planar`` kept planar (:func:`_planar_blocks`)."""
    N, nV = Ps.shape[:2]
    order = opts.order
    lay = VariableLayout()
    X = lay.add("X", Ps.reshape(-1, 3)).reshape(N, nV, 3)
    I1 = lay.add("D1", D1.reshape(-1, 3)).reshape(N, nV, 3)
    I2 = lay.add("D2", D2.reshape(-1, 3)).reshape(N, nV, 3) if order == 2 else None
    others = np.array([k for k in range(N) if k != reference], dtype=np.int64)
    Y = np.repeat(X[reference:reference + 1], others.size, axis=0)
    blocks = [CLen(F, X[others], Y), CVol(F, X[others], Y)]
    if handle_s is not None:
        blocks.append(CHandle(handle_s[0], handle_s[1], X, handle_s[2]))
    blocks += _derivative_blocks(F, X, I1, I2, order, opts.fixed_face)
    groups = [X, I1] + ([I2] if order == 2 else [])
    if planar is not None and len(planar):
        pblocks, Nidx = _planar_blocks(lay, X, Ps, F, planar)
        blocks += pblocks
        groups.append(Nidx)
    prob = Problem(lay, blocks, partition=position_partition(groups, reference))
    pos_done = _positions_done(lay, prob, F, (N, nV), reference, handle_s, opts.emax_goal, planar)
    der_done = _derivatives_done(lay, prob, F, order, opts.flex_goal, N, nV)
    x, rep = gauss_newton(prob, lambda x: pos_done(x) and der_done(x), _patient(opts),
                          "joint (shape free)")
    z = prob.full(x)
    P = lay.values(z, "X").reshape(N, nV, 3)
    d1 = lay.values(z, "D1").reshape(N, nV, 3)
    d2 = lay.values(z, "D2").reshape(N, nV, 3) if order == 2 else None
    return P, d1, d2, rep


# ----------------------------------------------------------------------------- driver

def flexion_basis(X, F, fixed_face: int = 0, rtol: float = POLISH_RANK_RTOL):
    """Non-trivial infinitesimal flexions of one position ``X`` (nV, 3) with
    face ``fixed_face`` held (18): an orthonormal basis ``(k, nV, 3)`` of the
    null space of (13) + volume rows (numeric.residuals.CVolDot) + (18), and
    the singular values ascending (smallest 8).  Dense SVD."""
    lay = VariableLayout()
    Xi = lay.add("X", np.asarray(X, dtype=np.float64))[None]
    D = lay.add("D1", np.zeros_like(X, dtype=np.float64))[None]
    lay.fix("X")
    f0 = np.asarray(F)[fixed_face]
    prob = Problem(lay, [CFl1(F, Xi, D), CVolDot(F, Xi, D, order=1), CFix(f0, D, order=1)])
    A = prob.jacobian(prob.x0).toarray()
    _, s, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])   # Vt square either way
    s = np.concatenate([s, np.zeros(max(0, A.shape[1] - s.size))])
    order = np.argsort(s)
    null = s[order] <= rtol * max(float(s.max()), 1e-300)
    basis = Vt[order[null]].reshape(-1, *np.shape(X))
    return basis, s[order][:8]


def _nontrivial_flexions(Ps, F, fixed_face, rtol, known=None):
    """Per position: the number of non-trivial infinitesimal flexions
    (:func:`flexion_basis`); -1 where the mesh has more than
    ``POLISH_FLEXION_COUNT_LIMIT`` velocity columns (a report only: at 441
    vertices its five dense SVDs were a third of a polish's CPU time).  ``known``: position ->
    count already found by the derivatives stage's SVD of the same matrix at the same position
    (:func:`_linear_derivatives`; bitwise the same matrix, tests/test_polish.py), not computed
    again: that second SVD was half the polish of an exact class flexion at 169 vertices."""
    out = []
    for k in range(Ps.shape[0]):
        if known and k in known:
            out.append(int(known[k]))
            continue
        if 3 * Ps.shape[1] > POLISH_FLEXION_COUNT_LIMIT:
            out.append(-1)
            continue
        out.append(int(flexion_basis(Ps[k], F, fixed_face, rtol)[0].shape[0]))
    return tuple(out)


class FlexionCounts(Sequence):
    """:attr:`PolishResult.nontrivial_flexions`: per position the number of non-trivial infinitesimal
    flexions (a tuple's behaviour: indexing, iteration, ``==`` with a tuple), computed where it is
    first read.  Positions whose derivatives stage factorised its matrix carry that stage's count
    (``known``); a position whose given derivatives met the goal (``deferred``: the stage kept them and
    factorised nothing, :func:`_given_meet_goal`) gets the count the stage would have reported --
    the same matrix and the same rank decision, :func:`_stage_nullity` -- when it is read; the rest as
    :func:`_nontrivial_flexions`.  No pipeline reads the count (qmm.pipelines.polishing returns the
    sequence); the tests and the callers that do get the stage's numbers (tests/test_keep_given.py)."""

    def __init__(self, Ps, F, opts, known, deferred=()):
        self._args = (Ps, F, opts, dict(known), tuple(deferred))
        self._n = int(Ps.shape[0])
        self._values = None

    def _get(self) -> tuple:
        if self._values is None:
            Ps, F, opts, known, deferred = self._args
            stage = {k: _stage_nullity(Ps[k], F, opts) for k in deferred
                     if k not in known and 3 * Ps.shape[1] <= POLISH_DERIVATIVE_DENSE_LIMIT}
            self._values = _nontrivial_flexions(Ps, F, opts.fixed_face, opts.rank_rtol, {**known, **stage})
            self._args = None
        return self._values

    def __len__(self):
        return self._n

    def __getitem__(self, i):
        return self._get()[i]

    def __iter__(self):
        return iter(self._get())

    def __eq__(self, other):
        try:
            return tuple(self) == tuple(other)
        except TypeError:
            return NotImplemented

    __hash__ = None

    def __repr__(self):
        return repr(self._get())


def _stall_reason(rep: StageReport, what: str) -> str:
    """The result's reason: the stage, where it stopped, the measured diagnosis
    (:func:`diagnose_stall`) and, for a local minimum, what that means (``what``)."""
    rk = "" if rep.rank is None else f", Jacobian rank {rep.rank} of {rep.n_free}"
    head = f"{rep.name}: {rep.status} at ||c|| {rep.residual:.1e} after {rep.iterations} iterations{rk}"
    if rep.stall == "local_minimum" or not rep.reason:
        return f"{head}: {what}" + (f" -- {rep.reason}" if rep.reason else "")
    return f"{head}: {rep.reason}"


def polish_sequence(positions, faces, *, reference: int = 0, free_shape: bool = False,
                    handle=None, velocities=None, accelerations=None,
                    options: PolishOptions = PolishOptions()) -> PolishResult:
    """Polish a sequence to machine precision (module docstring).

    positions : (N, nV, 3) input units; faces : (nF, 4).
    reference : the index of M_0 (the mesh the isometry constraints use).
    free_shape : every position is a variable, M_0 included (free base,
        interpolation, refinement); else M_0 is fixed exactly as given.
    handle : ``(i, j, distances (N,))`` handle constraint of 3.5.2, optional.
    velocities, accelerations : (N, nV, 3) starting derivatives, optional
        (default: the sequence's tangent, see :func:`sequence_derivatives`).

    The stages run with freed memory kept in the heap (numeric.sparse.heap, as numeric.lm's
    iterations do: every Gauss-Newton step's Jacobian, normal equations and factor fronts, and
    the derivatives stage's dense matrices, reuse the pages of the last; speed only, the same
    operations on the same values; r20b11: row 20b's certified pipeline 0.47 -> 0.40 s CPU).
    """
    with retained_heap():
        return _polish_sequence(positions, faces, reference, free_shape, handle, velocities, accelerations,
                                options)


def _polish_sequence(positions, faces, reference, free_shape, handle, velocities, accelerations,
                     options: PolishOptions) -> PolishResult:
    """The body of :func:`polish_sequence`."""
    t0 = time.perf_counter()
    P = np.asarray(positions, dtype=np.float64)
    F = np.asarray(faces)
    if P.ndim != 3 or P.shape[2] != 3 or not np.all(np.isfinite(P)):
        raise MeshError(f"positions must be a finite (N, nV, 3) array, got shape {P.shape}")
    N, nV = P.shape[:2]
    if not -N <= reference < N:
        raise MeshError(f"reference position {reference} outside 0..{N - 1}")
    reference %= N
    if not 0 <= options.fixed_face < F.shape[0]:
        raise MeshError(f"fixed face {options.fixed_face} outside 0..{F.shape[0] - 1}")
    s = mesh_scale(P[reference], F)
    Ps = P / s
    hs = None
    if handle is not None:
        i, j, d = handle
        hs = (int(i), int(j), np.asarray(d, dtype=np.float64).ravel() / s)
        if hs[2].shape != (N,):
            raise MeshError(f"handle needs {N} distances, got {hs[2].shape[0]}")
    stages = []
    planar = (planar_input_faces(Ps[reference], F, options.planar_tol, options.planar_face_tol)
              if options.keep_planar else np.zeros(0, dtype=np.int64))
    planar0 = _planarity(Ps[reference:reference + 1], F, planar)
    Ps, reps = _polish_positions(Ps, F, reference, free_shape, hs, options, planar)
    stages += reps
    reason = ""
    bad = [r for r in reps if not r.converged]
    if bad:
        reason = _stall_reason(bad[0], "no exact isometric position near the start (M_0 does not "
                               "flex there, or the handle distance is beyond the flexion's reach)")
    D1 = D2 = None
    kept = ()
    counts = {}         # position -> nullity of (13)+(18)+volume rows, from the derivatives stage's SVD
    if options.order >= 1:
        # the shape-free joint stage follows a converged positions stage and starts from these
        # derivatives: there they are computed as before (no unreachable-goal skip), bit for bit
        D1, D2, dreps = _polish_derivatives(Ps, F, options.order, velocities, accelerations, s, options,
                                            counts, skip_unreachable=not (free_shape and not bad))
        stages += dreps
        kept = tuple(k for k, r in enumerate(dreps) if r.step == "given")    # counted where read
        dbad = [r for r in dreps if not r.converged]
        if dbad and free_shape and not bad:
            Ps, D1, D2, jrep = _polish_joint(Ps, D1, D2, F, reference, hs, options, planar)
            counts.clear()                      # the positions moved: the counts are of the old ones
            kept = ()
            stages.append(jrep)
            if not jrep.converged:
                reason = _stall_reason(jrep, "the nearest exact solution is not a mechanism "
                                       "(isometry and 2nd order flexibility do not hold together)")
        elif dbad and not reason:
            reason = _stall_reason(dbad[0], f"the positions are not {options.order}"
                                   f"{'st' if options.order == 1 else 'nd'} order infinitesimally "
                                   "flexible: (13)/(15) have a least-squares minimum, not a zero")
    emax = _emax(Ps, F, reference)
    r13, r15 = flex_residuals(Ps, F, D1, D2)
    out = Ps * s
    if not free_shape:
        out[reference] = P[reference]           # M_0 exactly as given (not rescaled)
    vol = _face_volumes(Ps, F)
    res = PolishResult(
        positions=out, velocities=None if D1 is None else D1 * s,
        accelerations=None if D2 is None else D2 * s, reference=reference, free_shape=free_shape,
        emax=float(emax), handle_error=_handle_error(Ps, hs), residual_13=r13, residual_15=r15,
        volume_error=float(np.abs(vol - vol[reference]).max()),
        motion=float(rigid_deviation(Ps, reference).max()),
        orientation_flips=orientation_flips(Ps, F, reference),
        nontrivial_flexions=FlexionCounts(Ps, F, options, counts, kept) if options.order >= 1 else (),
        stages=tuple(stages), time=time.perf_counter() - t0, converged=False, reason=reason,
        planar_faces=tuple(int(f) for f in planar), planarity=_planarity(Ps, F, planar),
        meta={"scale": s,
              # held M_0: its faces' planarity is what the positions can have (congruent faces)
              "planarity_goal": options.emax_goal + (0.0 if free_shape or not len(planar) else planar0)})
    ok = _targets_met(res, options)
    if ok:
        reason = ""
    elif not reason:
        reason = "targets not met: " + _unmet(res, options)
    return _replace(res, converged=ok, reason=reason)


def _targets_met(res: PolishResult, opts: PolishOptions) -> bool:
    return not _unmet(res, opts)


def _unmet(res: PolishResult, opts: PolishOptions) -> str:
    out = []
    if not res.emax <= opts.emax_goal:
        out.append(f"E_max {res.emax:.1e}")
    if np.isfinite(res.handle_error) and not res.handle_error <= opts.emax_goal:
        out.append(f"handle error {res.handle_error:.1e}")
    if opts.order >= 1 and not res.residual_13 <= opts.flex_goal:
        out.append(f"(13) {res.residual_13:.1e}")
    if opts.order == 2 and not res.residual_15 <= opts.flex_goal:
        out.append(f"(15) {res.residual_15:.1e}")
    if res.planar_faces and not res.planarity <= res.meta.get("planarity_goal", opts.emax_goal):
        out.append(f"planarity {res.planarity:.1e} of {len(res.planar_faces)} planar faces")
    if res.orientation_flips:
        out.append(f"{res.orientation_flips} orientation flips")
    return ", ".join(out)


def _replace(res, **kw):
    return replace(res, **kw)
