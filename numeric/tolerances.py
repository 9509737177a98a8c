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
    "DEGENERACY_RELATIVE", "degeneracy_threshold", "is_degenerate_length",
    "DIVISION_FLOOR",
    "ADMISSIBLE_FRACTION",
    "CLOSURE_DEFECT_MAX", "ROOT_RESIDUAL_MAX", "ROOT_XTOL", "CONVEXITY_MIN",
    "SECTOR_ANGLE_MARGIN", "CANDIDATE_CONVEXITY_MIN",
    "DERIVATIVE_STEP",
    "SHORTEST_PAIR_MIN",
    "INFINITESIMAL_RANK_TOL", "EIGSH_SHIFT_RELATIVE",
    "LM_TAU", "LM_EPS1", "LM_EPS2", "LM_STALL_DECREASE", "LM_MU_MAX",
]

# --- geometry: when is a length zero -------------------------------------------

#: A length counts as zero (an edge collapsed, a point on a surface) when it is
#: at most this fraction of the mesh's size.  1e-12 is about 4500 float64
#: rounding units (2.2e-16): far above the rounding of coordinates of size 1,
#: far below any edge a user means.  Used by numeric.mesh (zero-length edges,
#: degenerate faces) and numeric.residuals (c_close (19): a vertex on Phi).
DEGENERACY_RELATIVE = 1e-12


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
