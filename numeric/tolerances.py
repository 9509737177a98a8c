"""Named thresholds of ``numeric``: one home for every tolerance of the solver half.

Each constant says what it decides and where its value comes from.  (The
engineer "numclean" creates this module for the rest of numeric; the section
below holds the flexion and polish thresholds.  Merge: additive.)
"""
from __future__ import annotations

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

#: Velocity columns (3 |V|) up to which the derivatives of a position are
#: computed by one dense SVD (numeric.polish._linear_derivatives) and the
#: number of infinitesimal flexions is counted; above, Gauss-Newton with the
#: sparse step.
POLISH_DERIVATIVE_DENSE_LIMIT = 1500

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
