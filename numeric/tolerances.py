"""Named thresholds of ``numeric``: one home for every tolerance of the solver half.

Each constant says what it decides and where its value comes from (the paper,
a reference algorithm, or a measurement in this repository).  Modules import
them from here instead of writing literals; ``qmm/`` imports them instead of
copying them.  The algebra half (the verifier) keeps its own thresholds in
``algebra/``: the two halves share no code, tolerances included.

Performance knobs that decide *how* something is computed, not *whether* a
number counts as zero (block sizes, memory fractions, dense-row cut-offs of the
sparse solvers), stay next to the code they tune (``numeric/sparse/``).
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "RIGIDITY_SVD_SAFETY", "RIGIDITY_DENSE_COLUMNS", "POLISH_UNREACHABLE_SAFETY", "POLISH_VALUES_SVD_SPREAD",
    "POLISH_INVERSE_ITERATION_TOL", "POLISH_INVERSE_ITERATION_MAX", "POLISH_INVERSE_ITERATION_RATE",
    "POLISH_INVERSE_ITERATION_SIGN", "MINIMUM_NORM_GAP_MARGIN",
    "DEGENERACY_RELATIVE", "degeneracy_threshold", "is_degenerate_length", "COORDINATE_MAX",
    "DIVISION_FLOOR",
    "ADMISSIBLE_FRACTION",
    "CLOSURE_DEFECT_MAX", "ROOT_RESIDUAL_MAX", "ROOT_XTOL", "CONVEXITY_MIN",
    "SECTOR_ANGLE_MARGIN", "CANDIDATE_CONVEXITY_MIN",
    "DERIVATIVE_STEP",
    "SHORTEST_PAIR_MIN",
    "INFINITESIMAL_RANK_TOL", "EIGSH_SHIFT_RELATIVE",
    "LM_TAU", "LM_EPS1", "LM_EPS2", "LM_STALL_DECREASE", "LM_MU_MAX",
    # flexions, polish, continuation, interpolation (numeric.flexion, numeric.polish, ...)
    "FLEXION_TOL", "FLEX_GOAL", "GOAL_MARGIN", "MIN_MOTION", "MIN_PAIR_LENGTH", "STILL_SUBMESH_REL",
    "CLOSURE_USABLE_GAP", "CLOSURE_ISOGONAL_GAP", "CLOSURE_ISOGONAL_STARTS", "CLOSURE_MIN_ANGLE", "CLOSURE_MIN_RATE", "CLOSURE_BARRIER_RATE", "CLOSURE_BARRIER_ANGLE",
    "CLOSURE_HOPELESS_ROWS",
    "INTERPOLATION_SCAN_STEP", "INTERPOLATION_MIN_SPAN",
    "POLISH_EMAX_GOAL", "POLISH_FLEX_GOAL", "EXACT_EMAX", "EXACT_FLEX",
    "POLISH_MAX_ITERATIONS", "POLISH_RANK_RTOL", "POLISH_SPARSE_RTOL_MIN",
    "POLISH_DENSE_LIMIT", "POLISH_STALL_WINDOW", "POLISH_STALL_FACTOR",
    "ORIENTATION_MIN_VOLUME", "CONTINUATION_INITIAL_STEP", "CONTINUATION_MAX_STEP",
    "CONTINUATION_MIN_STEP", "CONTINUATION_GROW", "CONTINUATION_MAX_STEPS",
    "CONTINUATION_MAX_CORRECTION", "CORRECTOR_MAX_ITERATIONS", "CONTINUATION_MIN_RATE",
    "ANCHOR_SCHEDULE", "POLISH_DERIVATIVE_DENSE_LIMIT", "FREE_SHAPE_STALL_WINDOW",
    "FREE_SHAPE_STALL_FACTOR", "FREE_SHAPE_MAX_ITERATIONS", "INTERPOLATION_LM_GOAL",
    "POLISH_PLANAR_INPUT_TOL", "POLISH_PLANAR_FACE_TOL", "POLISH_AUTO_DENSE_LIMIT", "POLISH_LSMR_TOL",
    "POLISH_LSMR_MAX_ITERATIONS", "STALL_LINEAR_MINIMUM", "POLISH_FREE_SHAPE_STEP",
    "POLISH_MINIMUM_WINDOW", "POLISH_MINIMUM_LINEAR", "POLISH_MINIMUM_LIMIT",
    "POLISH_RESUME_MARGIN", "POLISH_FLEXION_COUNT_LIMIT",
    "START_D2_RTOL", "START_D2_GAUGE_COS_TOL",
]

# --- geometry: when is a length zero -------------------------------------------

#: A length counts as zero (an edge collapsed, a point on a surface) when it is
#: at most this fraction of the mesh's size.  1e-12 is about 4500 float64
#: rounding units (2.2e-16): far above the rounding of coordinates of size 1,
#: far below any edge a user means.  Used by numeric.mesh (zero-length edges,
#: degenerate faces) and numeric.residuals (c_close (19): a vertex on Phi).
DEGENERACY_RELATIVE = 1e-12

#: Largest coordinate magnitude accepted: beyond it squared lengths and cross products of edges
#: overflow binary64 (1.8e308; measured: coordinates of 1e300 gave overflow warnings and a wrong
#: "degenerate face" message).  Read by numeric.mesh.
COORDINATE_MAX = 1e150


def degeneracy_threshold(scale):
    """The largest length that counts as zero on an object of size ``scale``:
    ``DEGENERACY_RELATIVE * scale`` (scalar or array, as ``scale``)."""
    return DEGENERACY_RELATIVE * scale


def is_degenerate_length(length, scale):
    """``length <= DEGENERACY_RELATIVE * scale`` elementwise: the length is
    zero at rounding on an object of size ``scale``."""
    return np.asarray(length) <= degeneracy_threshold(scale)


#: Guard of a denominator that may be exactly 0 (a zero normal, a zero
#: barycentric denominator): the smallest positive normal float64 is 2.2e-308,
#: so 1e-300 turns 0/0 into 0 without changing any non-zero quotient.
DIVISION_FLOOR = 1e-300

# --- the admissible set of the optimisations -----------------------------------

#: A trial step that makes a vertex pair of a face shorter (a corner flatter)
#: than this fraction of its start value is rejected by LM
#: (numeric.admissible.non_degenerate).  Measured: row 17b of Table 1 collapsed
#: an edge to 3e-10 mean edge lengths in the positions stage; 0.05 stalls there
#: at the bound, 0.1 reaches a non-degenerate isometric sequence.
ADMISSIBLE_FRACTION = 0.1

# --- the catalogue's constructions (numeric.catalog) ---------------------------

#: A construction from angles (planar_mesh_from_angles) must close to rounding:
#: vertex and frame closure and ray gaps at most 1e-9 (tests/test_catalog.py
#: measures below 1e-13 on its classes; 1e-9 leaves room for larger meshes),
#: else it raises MeshError.
CLOSURE_DEFECT_MAX = 1e-9

#: A sign change of the closure function found by Brent's method is a root only
#: if the closure there is at most 1e-12 (a pole gives a sign change too, with a
#: large value).  Brent's xtol = rtol = ROOT_XTOL: a few float64 rounding units.
ROOT_RESIDUAL_MAX = 1e-12
ROOT_XTOL = 1e-15

#: A Voss net whose smallest face convexity (numeric.catalog.common._convexity) is at
#: most 1e-6 has a face that is non-convex or about to be: refused.
CONVEXITY_MIN = 1e-6

#: Step of the Richardson-extrapolated five-point derivative of the catalogue's
#: velocities: with steps h and h/2 the error is O(h^6), about 1e-12 relative.
DERIVATIVE_STEP = 1e-3

#: Sector angles of a generated Voss net must lie in (0.05, pi - 0.05) radians
#: (2.9 degrees from a degenerate corner): a margin of the construction, not a
#: measurement (sector angles near 0 or pi make degenerate vertex stars);
#: larger fold or shape amplitudes raise MeshError.
SECTOR_ANGLE_MARGIN = 0.05

#: A flat-foldable 3 x 3 candidate is kept only if the convexity of every corner
#: (numeric.catalog's ``_convexity``: sine of the turning angle) exceeds 0.05,
#: the same margin of about 3 degrees from a straight corner; else the next
#: candidate is tried.
CANDIDATE_CONVEXITY_MIN = 0.05

# --- starts of the flexion generators (numeric.starts) -------------------------

#: Making a mesh flexible (3.1) must keep every vertex pair of a face at least
#: 1e-3 mean edge lengths long; shorter means a face collapsed (the start is
#: useless, try another).
SHORTEST_PAIR_MIN = 1e-3

# --- infinitesimal flexibility (2.3, numeric.infinitesimal) --------------------

#: A singular value of the row-normalised rigidity matrix (13) counts as zero
#: when at most this fraction of the largest.  1e-8 is about sqrt(float64
#: eps) = 1.5e-8, the usual rank cut when the matrix is exact to rounding and
#: the decision must survive a perturbation of the positions of that size; the
#: gap around the cut is reported with every count so a caller sees how clear
#: the decision is.
INFINITESIMAL_RANK_TOL = 1e-8

#: Shift of the shift-invert Lanczos iteration on R^T R: slightly below 0
#: (relative to the largest eigenvalue) so the factorised matrix is definite.
EIGSH_SHIFT_RELATIVE = 1e-10

# --- Levenberg-Marquardt (Madsen, Nielsen, Tingleff 2004, 3.2; numeric.lm) -----

#: Initial damping mu0 = tau * max diag(J^T J); the paper (3.1) prescribes 1e-6.
LM_TAU = 1e-6
#: Gradient stop ||g||_inf <= eps1 (Algorithm 3.16).  Set when numeric.lm was
#: written (commit 6cc8105; no measurement recorded): it fires only at a
#: stationary point to rounding, e.g. the derivatives stage of a flexion (a
#: linear least-squares problem, done in one step).
LM_EPS1 = 1e-12
#: Relative step stop ||h|| <= eps2 (||x|| + eps2) (Algorithm 3.16): 14
#: digits, about 50 float64 rounding units of x (same origin as LM_EPS1).
LM_EPS2 = 1e-14
#: Stall stop: F fell by less than this fraction over the stall window
#: (``LMOptions.stall_iterations``, off by default): LM crawling along the
#: boundary of the admissible set (numeric.admissible) -- set with the
#: admissible set (commit a434265), no measurement recorded.
LM_STALL_DECREASE = 1e-3
#: Damping above this (or not finite) means no step can be taken: stop
#: (DAMPING_OVERFLOW); 1e300 is just below float64's largest, 1.8e308.
LM_MU_MAX = 1e300


# --- flexions (numeric.flexion, numeric.continuation) and polish (numeric.polish)

#: Default largest accepted E_max of an LM flexion (``qmm flex --tol``; the
#: literal ``tol=1e-6`` of numeric.flexion before): LM alone reaches about
#: 1e-7 on the catalogue's meshes, the polish then goes to rounding.
FLEXION_TOL = 1e-6

#: Largest ``|c_fl,m|`` (15), in units of the squared mean edge length, at
#: which the joint LM stage may stop early (numeric.flexion).
FLEX_GOAL = 1e-6

#: LM stops a flexion once ``E_max <= GOAL_MARGIN * tol`` (numeric.flexion).
GOAL_MARGIN = 0.25

#: Smallest rigid deviation (rms over bbox diagonal) of some position from
#: M_0 for a sequence to count as a non-trivial flexion (2.2.3).
MIN_MOTION = 1e-4

#: A 3x3 submesh whose 16 vertices keep their pair distances over all positions to this fraction of
#: its diameter is still: the sequence moves it as a rigid body (numeric.motion).  Judgement: the
#: certifier's iso_tol default (1e-6), the precision at which positions count as isometric; the
#: still submeshes of the measured partial motions vary by 1e-15 .. 1e-12, moving ones by >= 1e-3.
STILL_SUBMESH_REL = 1e-6

#: Shortest admissible distance of two vertices of a face, in mean edge
#: lengths of the input: below it a flexion is degenerate.
MIN_PAIR_LENGTH = 1e-3

#: The polish's targets (issue 9 item 2: E_max <= 1e-12, (13)/(15) <= 1e-10
#: relative), with a factor 10 of margin so that the figures, re-measured in
#: input units, stay below the targets.
POLISH_EMAX_GOAL = 1e-13
POLISH_FLEX_GOAL = 1e-11

#: What the polish promises (the targets above without the margin).
EXACT_EMAX = 1e-12
EXACT_FLEX = 1e-10

#: Gauss-Newton iterations per polish stage (per position when positions are
#: solved one by one); quadratic convergence needs about 5 from 1e-6.
POLISH_MAX_ITERATIONS = 40

#: Singular values below this fraction of the largest count as zero in the
#: minimum-norm step (truncated SVD).  The near-null direction of a
#: mechanism has a singular value proportional to the distance from the
#: solution set: truncating it keeps the convergence quadratic.
POLISH_RANK_RTOL = 1e-8

#: The sparse step solves the normal equations, which square the condition:
#: its truncation level is at least this (sqrt of double precision's eps).
POLISH_SPARSE_RTOL_MIN = 1e-7

#: Free variables up to which the step is a dense SVD.
POLISH_DENSE_LIMIT = 1200

#: A polish stage has stagnated when ``||c||`` fell by less than the factor
#: ``POLISH_STALL_FACTOR`` over ``POLISH_STALL_WINDOW`` iterations.
POLISH_STALL_WINDOW = 4
POLISH_STALL_FACTOR = 0.5

#: Face volumes (11) below this (units: mean edge length cubed) have no
#: reliable sign: orientation flips are counted only above it.
ORIENTATION_MIN_VOLUME = 1e-9

#: Handle continuation (numeric.continuation): steps are relative changes of
#: the handle distance.  The first step 1 %, at most 5 % (Miura-ori 3x3 over
#: +-15 % in about 10 steps each way), at least 1e-6 (below: a singular
#: position), growth 1.5 after a corrector of <= 3 iterations.
CONTINUATION_INITIAL_STEP = 0.01
CONTINUATION_MAX_STEP = 0.05
CONTINUATION_MIN_STEP = 1e-6
CONTINUATION_GROW = 1.5
CONTINUATION_MAX_STEPS = 2000

#: A corrector that moves the prediction by more than this fraction of the
#: predictor's step is rejected (it may have jumped to another branch).
CONTINUATION_MAX_CORRECTION = 0.5

#: Gauss-Newton iterations of one corrector run (quadratic convergence from
#: a good prediction needs 2-4).
CORRECTOR_MAX_ITERATIONS = 10

#: Below this rate ``d|v_i - v_j|/dt`` of the unit-normalised velocity (scaled
#: units) the handle distance is stationary on the flexion (an extremum).
CONTINUATION_MIN_RATE = 1e-9

#: Interpolation (3.5.3, numeric.interpolation): weights of the anchors of the
#: two end meshes to the given pair (numeric.residuals.CAnchor), one LM solve
#: per weight, decreasing.  The last weight stays positive: with 0 the LM
#: slides to the trivial solution (every mesh congruent to M_0; measured on
#: random skew 3x3 pairs with a 2 % deformation); the polish then solves the
#: exact constraints without anchors by minimum-norm steps from there.
ANCHOR_SCHEDULE = (1.0, 1e-2, 1e-4, 0.0)

#: Velocity columns (3 |V|) up to which the derivatives of a position start
#: from one dense SVD (numeric.polish._linear_derivatives); above, Gauss-Newton
#: with the sparse step alone.  Measured on row 23r's polish (441 vertices,
#: 1323 columns, 5 positions): with the SVDs 13.4 s CPU, without 3.5 s, the
#: same derivatives ((13) 1.4e-5, (15) 5.8e-6 at the stalled positions); was 1500.
POLISH_DERIVATIVE_DENSE_LIMIT = 600

#: The polish's input M_0 is a planar-quad mesh, and the shape-free polish
#: keeps all its faces planar (c_planar (20), ``PolishOptions.keep_planar``),
#: when every face's planarity (numeric.metrics.face_planarity: distance of
#: the diagonals over their mean length) is at most this.  Measured: the
#: planar catalogue classes are planar to <= 5e-14, the LM-refined planar row
#: 16d to 9.6e-6, the interpolation of the remeshing pipeline to 2.4e-5 (the
#: paper's Table 2: 4.9e-5); the skew classes' *most* planar face is at 1.6e-2
#: (strip_2xn), 1.9e-2 (vertex_star), 2.9e-2 (rigid_skew), and their least
#: planar faces above 6e-2.
POLISH_PLANAR_INPUT_TOL = 1e-4

#: Otherwise only the faces planar to this are kept planar (planar by
#: construction; the certifier's DEFAULT_PLANAR_TOL is the same number).  The
#: faces of fine skew meshes that are nearly planar by smoothness (refined
#: rows 16b, 23r: 3.7e-6 .. 1e-4) stay free.
POLISH_PLANAR_FACE_TOL = 1e-10

#: ``PolishOptions(step="auto")``: free variables up to which a Gauss-Newton
#: step is the dense truncated SVD; above, the sparse normal equations
#: (numeric.polish's module docstring, "Steps", says what was measured).
POLISH_AUTO_DENSE_LIMIT = 1200

#: LSMR steps (``step="lsmr"``): stopping tolerances ``atol = btol`` and the
#: iteration cap of one solve.
POLISH_LSMR_TOL = 1e-12
POLISH_LSMR_MAX_ITERATIONS = 20000

#: The "auto" step of the shape-free stages (positions of every mesh, joint):
#: the sparse normal equations (numeric.polish's module docstring, "Steps").
POLISH_FREE_SHAPE_STEP = "normal"

#: Early stop at a local minimum of ||c|| (numeric.polish._at_local_minimum):
#: for POLISH_MINIMUM_WINDOW steps the linearised step removed less than
#: 1 - POLISH_MINIMUM_LINEAR of c, and the geometric extrapolation of ||c||
#: stays above POLISH_MINIMUM_LIMIT of its value.  Measured on the stalled
#: Table 1 polishes (17a, 17b, 18b, 23r, 5/23l): the ratio ||c + J h|| / ||c||
#: is 0.92-0.997 from the second step on, and ||c|| creeps down by 0.3-8 % per
#: step towards a non-zero limit; the converging polishes have ratios below
#: 1e-2.
POLISH_MINIMUM_WINDOW = 5
POLISH_MINIMUM_LINEAR = 0.9
POLISH_MINIMUM_LIMIT = 0.5

#: The shape-free positions stage skips a finer trial of the next step (numeric.polish._resume_factor)
#: only where that trial, measured at this step, raised ||c|| by at least this factor
#: (||c(x + h)|| >= POLISH_RESUME_MARGIN ||c||), in the local-minimum regime above; a skipped trial is
#: measured again at the step after.  Measured: 20b's finer trials 12.7-13 (1e2) and 270-310 (1,
#: every step); the one stalled-looking stage seen to escape (tests/test_free_base_continuation.py's
#: flat corner) had its 1e2 trial at 2.0 -> 1.02 over 13 steps before it was taken, 1.96 from step 2.
POLISH_RESUME_MARGIN = 2.0

#: A stalled Gauss-Newton stage whose last linearised step removes less than
#: half of the residual (``||c + J h|| >= 0.5 ||c||``) sits at a local minimum
#: of ``||c||`` (c nearly orthogonal to the Jacobian's range), not on a slow
#: path to a zero (numeric.polish.diagnose_stall).
STALL_LINEAR_MINIMUM = 0.5

#: Velocity columns (3 |V|) up to which the polish counts each position's
#: non-trivial infinitesimal flexions (PolishResult.nontrivial_flexions, a
#: report: one dense SVD per position); above, -1.  Measured (row 23r, 441
#: vertices, 1323 columns): 2-3 s CPU per position, a third of its polish.
POLISH_FLEXION_COUNT_LIMIT = 600

#: Shape-free polish stages (positions of every mesh, joint): near a singular
#: solution set Gauss-Newton converges linearly, so these stages get more
#: patience: stagnation is a fall of less than 10 % over 10 iterations, at
#: most 100 iterations.  Measured (benchmarks/interpolate_rate.py seed 5): the
#: positions stage converges from 4e-7 to 1.5e-14 in 68 iterations (rate
#: 0.78), and the sequence certifies flexible; with the fixed-base settings
#: it was declared stalled after 4.
FREE_SHAPE_STALL_WINDOW = 10
FREE_SHAPE_STALL_FACTOR = 0.9
FREE_SHAPE_MAX_ITERATIONS = 100

#: The last LM run of an interpolation aims at E_max <= this (not at the
#: acceptance ``GOAL_MARGIN * tol``): the polish starts closer, and a
#: sequence the polish cannot improve keeps LM's precision.  Measured
#: (benchmarks/interpolate_rate.py seeds 0, 2, 6, 8, 9): seed 6 then reaches
#: E_max 5e-13 and certifies flexible (defect 1.7e-11 rad); the others stay
#: as they were.
INTERPOLATION_LM_GOAL = 1e-11


#: Two-phase interpolation of a 3x3 pair (numeric.interpolation.closure_interpolation):
#: the largest closure gap (numeric.closure, cos of the corner angle) at which the
#: shape of phase 1 is used (below it the polish with the shape held finishes; above
#: it the anchored LM of every mesh free is run instead).
CLOSURE_USABLE_GAP = 1e-9
#: Smallest corner angle of a face (radians; and pi minus it the largest) phase 1 may make.
CLOSURE_MIN_ANGLE = 0.1
#: Least |component| of the chain's unit tangent phase 1 may make (a hinge that stays put), and
#: where its barrier rows start pushing back: off (0) by default -- the given random meshes
#: themselves have components 0.001-0.05 (seeds 4, 0, 3 of benchmarks/interpolate_rate.py), and
#: with 0.005 / 0.05 seed 3 no longer closed (gap 4.8e-8) while it closes exactly without them.
CLOSURE_MIN_RATE = 0.0
CLOSURE_BARRIER_RATE = 0.0
#: Where phase 1's barrier rows against degenerate corner angles start pushing back (radians).
CLOSURE_BARRIER_ANGLE = 0.2
#: Isogonal start of phase 1 (numeric.closure.make_isogonal_flexible): the largest closure gap over
#: the stretch at which its mesh is offered as a candidate (the Moebius rows are solved to rounding
#: / spacing^2 of their samples, ~1e-13; the certifier judges the candidates), and the largest
#: number of isogonal sign patterns tried (there are 16).
CLOSURE_ISOGONAL_GAP = 1e-12
CLOSURE_ISOGONAL_STARTS = 16
#: An isogonal start whose Gauss-Newton stopped with its Moebius closure rows above this (and its
#: isogonal rows below a hundredth of them) is refused without tracing its chain
#: (numeric.closure.isogonal_start): on isogonal vertices the composed vertex map is then that far
#: from the identity, and the chain's gap over the stretch is at least ~0.05 of it (the map fixes 0;
#: its offset from ``x -> x`` is linear in x with these coefficients, sampled up to tan(1/2)), i.e.
#: >= ~5e-10, far above CLOSURE_ISOGONAL_GAP.  Measured (notes/flex6.md: 704 starts, 16 patterns x 2
#: dampings on 22 inputs): 180 refused this way, none of them accepted by its measured gap (3.0e-4 ..
#: 0.8, or the chain ends; gap / rows >= 0.06 where the rows are below 0.5, they saturate near 1); the
#: accepted starts stop at rows <= 1.1e-11.
CLOSURE_HOPELESS_ROWS = 1e-8
#: Arclength step (radians of the edge-face turns) of the scan for the position nearest M_1.
INTERPOLATION_SCAN_STEP = 0.01
#: Least arclength the positions span (radians): a flexion, not a snap between close positions.
INTERPOLATION_MIN_SPAN = 0.2

#: Safety factor on the rounding bound of numeric.infinitesimal.first_order_rigidity (the bound
#: itself: ``max(m, n) eps sigma_max + eps ||R||_F``, module text there).
RIGIDITY_SVD_SAFETY = 10.0

#: Largest number of columns (3 |V|) numeric.infinitesimal.first_order_rigidity decides by a
#: dense SVD (18 ms at 363 columns, 1.4 s at 1323 on this 2-core VM); larger
#: meshes are reported undecided (``rigid`` False, ``checked`` False).
RIGIDITY_DENSE_COLUMNS = 900

#: Factor by which the lower bound on ``sigma_min`` of the velocity matrix must exceed the
#: threshold of numeric.polish._flexion_unreachable (covers the rounding of the goal test itself:
#: ``flex_residuals`` and the constraint values are computed to a few eps of |e| |de|, far below
#: ``flex_goal``).
POLISH_UNREACHABLE_SAFETY = 2.0

#: numeric.polish's values-first derivatives stage (r20b9): how far apart, in units of
#: ``max(m, n) eps sigma_max``, the singular values of one matrix from LAPACK's values-only gesdd and
#: from its gesdd with vectors may lie (each is within about one unit of the exact ones; measured on
#: 20b's 684 x 363 matrices: 0.04 units).  A decision (rank, unreachability, the printed bound) is taken
#: from the values only when it is this far from its threshold; else the full SVD decides, as before.
POLISH_VALUES_SVD_SPREAD = 4.0

#: The least-squares velocity of a position proved unreachable by inverse iteration on the R of a
#: QR of the velocity matrix (numeric.polish._least_squares_derivatives): stop when two unit iterates
#: differ by at most this (2-norm) ...
POLISH_INVERSE_ITERATION_TOL = 1e-14
#: ... in at most this many iterations ...
POLISH_INVERSE_ITERATION_MAX = 60
#: ... and only where the values' convergence factor (sigma_n / sigma_{n-1})^2 is at most this
#: (so the error after the stop is at most the tolerance); elsewhere the full SVD as before.
POLISH_INVERSE_ITERATION_RATE = 0.5
#: ... and where the start's component along the limit is at least this (relative): the sign of
#: the SVD's vector, chosen along the start, is then the same.
POLISH_INVERSE_ITERATION_SIGN = 1e-6

#: numeric.minimum_norm's gap test margin (its module docstring): sigma_r above, sigma_{r+1} below the SVD's
#: threshold ``rtol sigma_max`` by at least this factor.
MINIMUM_NORM_GAP_MARGIN = 2.0

#: numeric.sequence.start.truncated_accelerations (flex11): the start accelerations of (15) are taken
#: orthogonal to D1 where exactly one singular value of (15)'s matrix is at most this fraction of its
#: largest.  Measured on the free-base start of Table 1's 5/23l: the five 162 x 108 matrices have one
#: singular value at 0.9e-8 .. 3.1e-8 of the largest -- D1's own direction -- and the next at 3e-4 ..
#: 3.5e-4: the cut falls two orders of magnitude from either.
START_D2_RTOL = 1e-6
#: ... and only where that singular vector is D1's direction: ``|cos| >= 1 - START_D2_GAUGE_COS_TOL``
#: (measured on 5/23l: 1 - 1e-15).
START_D2_GAUGE_COS_TOL = 1e-9
