"""Stage 2 of the sequence solver: the start derivatives.

Positions start where the caller puts them (copies of M_0, the straight
path between two positions, an extrapolation along the derivatives).  The
derivatives start from the exact E_flex,1 minimiser and the least-squares
accelerations of (15) (numeric.scenarios.initial_derivatives, 3.1; or, with
``SequenceOptions.start_accelerations = "truncated"``, those accelerations
orthogonal to D1 from D1's own SVD where D1's direction is (15)'s only
near-null one, :func:`truncated_accelerations`), or from
the caller's derivatives, rescaled to fulfil (17) when asked, or fitted to
the positions (:func:`fitted_derivatives`: the caller's velocities corrected
by the minimum-norm least-squares step onto (13) and (18), then (17), and the
least-squares accelerations of (15) given them).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..energies import Weights
from ..problem import VariableLayout, Problem
from ..residuals import CFix, CFl1
from ..scenarios import _first_order, _second_order_given_first, _second_order_system, initial_derivatives
from ..sparse.lsqr import lsqr_batch
from ..tolerances import START_D2_GAUGE_COS_TOL, START_D2_RTOL
from .inputs import SequenceInput
from .options import SequenceOptions

__all__ = ["start_derivatives", "normalised_derivatives", "fitted_derivatives", "truncated_accelerations",
           "truncated_start_derivatives"]

#: LSQR settings of :func:`fitted_derivatives`: ``atol = btol = FIT_LSQR_TOL``,
#: at most ``min(FIT_LSQR_ITERATIONS_PER_VARIABLE * n, FIT_LSQR_MAX_ITERATIONS)``
#: iterations per position (n = 3 |V|).  A start, not a solution: stopped early, LSQR is a regularised
#: least-squares solve (measured on Table 1's refined rows 17b, 17c, 18b, 18c,
#: 20b: with 3.1's settings, 1e-14 and 20 n, the accelerations of a refined
#: Voss net reach 7e4 on the near-singular (15) and the fit costs 2-3x the
#: round's LM time; with 1e-8 and 2 n they stay O(100), the fit takes 0.3 s at
#: 169 vertices, and the rounds need the same or fewer LM iterations; the cap of
#: 300 keeps the fit at 0.4 s CPU at 625 vertices instead of 4.4 s, with the
#: same iteration counts on rows 17b-20b; a cap of 100 gave 53-59 iterations on
#: 17c / 18c).
FIT_LSQR_TOL = 1e-8
FIT_LSQR_ITERATIONS_PER_VARIABLE = 2
FIT_LSQR_MAX_ITERATIONS = 300


def normalised_derivatives(d1: np.ndarray, d2: np.ndarray):
    """Derivatives ``(l d1, l^2 d2)`` of every position (N, nV, 3), scaled units,
    with ``l`` per position such that c_fl,norm (17) holds: the mean of
    ``|l d1_i|^2`` is 1.  (15) is homogeneous under this scaling
    (``c_fl,1 -> l c_fl,1``, ``c_fl,2 -> l^2 c_fl,2``), so a flexion stays a
    flexion; positions whose velocities vanish are left as they are."""
    m = np.mean(np.sum(d1 * d1, axis=2), axis=1)                 # (N,)
    lam = np.where(m > 0, 1.0 / np.sqrt(np.where(m > 0, m, 1.0)), 1.0)
    return d1 * lam[:, None, None], d2 * (lam * lam)[:, None, None]


def start_derivatives(inp: SequenceInput, Ps: np.ndarray, opts: SequenceOptions):
    """``(D1, D2)`` (scaled units, (N, nV, 3)) at positions ``Ps``: the given
    derivatives (normalised if ``opts.normalise_derivatives``) or
    numeric.scenarios.initial_derivatives; ``(None, None)`` for order 0."""
    if opts.order == 0:
        return None, None
    if inp.derivatives_s is None:
        if opts.order == 2 and opts.start_accelerations == "truncated":
            return _truncated_start(Ps, inp.F, opts.fixed_face, opts.weights)[:2]
        return initial_derivatives(Ps, inp.F, opts.order, opts.fixed_face, opts.weights)
    d1, d2 = inp.derivatives_s
    d2 = np.zeros_like(d1) if d2 is None else d2
    if opts.normalise_derivatives:
        d1, d2 = normalised_derivatives(d1, d2)
    return d1, d2


def fitted_derivatives(Ps: np.ndarray, F, d1: np.ndarray, order: int, fixed_face: int = 0,
                       weights: Weights = Weights(), tol: float = None,
                       iterations_per_variable: int = None, max_iterations: int = None):
    """Derivatives of positions ``Ps`` (N, nV, 3, scaled units) near the guess
    ``d1`` (N, nV, 3), e.g. the subdivided velocities of 4.2:

    - ``D1 = d1 + delta`` with ``delta`` the minimum-norm least-squares solution
      of ``A (d1 + delta) = 0``, ``A`` the rigidity matrix (13) with the fixed
      face's rows (18) (weights ``lambda_fl,1``, ``lambda_fix``) of each
      position: LSQR from 0 (numeric.sparse.lsqr.lsqr_batch, all positions at
      once), so ``D1`` keeps the direction of the guess wherever (13) does not
      decide it; then normalised to (17) (:func:`normalised_derivatives`);
    - ``D2`` (order 2) the least-squares accelerations of (15) and (18) given
      ``D1`` (numeric.scenarios, as for 3.1's initial derivatives).

    Linear solves only (no LM iteration), LSQR with ``atol = btol = tol`` and
    at most ``iterations_per_variable * 3 |V|`` iterations per position, and
    never more than ``max_iterations`` (defaults :data:`FIT_LSQR_TOL`,
    :data:`FIT_LSQR_ITERATIONS_PER_VARIABLE`, :data:`FIT_LSQR_MAX_ITERATIONS`).
    Returns ``(D1, D2)``."""
    tol = FIT_LSQR_TOL if tol is None else float(tol)
    ipv = FIT_LSQR_ITERATIONS_PER_VARIABLE if iterations_per_variable is None else int(iterations_per_variable)
    Ps = np.asarray(Ps, dtype=np.float64)
    N, nV = Ps.shape[0], Ps.shape[1]
    lay = VariableLayout()
    xi = lay.add("X", Ps.reshape(-1, 3)).reshape(N, nV, 3)
    di = lay.add("D1", np.asarray(d1, dtype=np.float64).reshape(-1, 3)).reshape(N, nV, 3)
    lay.fix("X")
    f0 = np.asarray(F)[fixed_face]
    prob = Problem(lay, [CFl1(F, xi, di, max(weights.fl1, 1e-300)),
                         CFix(f0, di, max(weights.fix, 1e-300))])
    r, J = prob.evaluate(prob.x0)
    n = 3 * nV
    col_block = np.repeat(np.arange(N), n)
    lim = min(ipv * n, FIT_LSQR_MAX_ITERATIONS if max_iterations is None else int(max_iterations))
    delta = lsqr_batch(J, -r, col_block, N, atol=tol, btol=tol, iter_lim=lim)
    D1 = np.asarray(d1, dtype=np.float64) + delta.reshape(N, nV, 3)
    D1, _ = normalised_derivatives(D1, np.zeros_like(D1))
    if order < 2:
        return D1, np.zeros_like(D1)
    return D1, _second_order_given_first(Ps, D1, F, fixed_face, weights, tol=tol,
                                         iterations_per_variable=ipv, max_iterations=lim)


def truncated_start_derivatives(inp: SequenceInput, Ps: np.ndarray, opts: SequenceOptions):
    """``(D1, D2, truncated)``: :func:`start_derivatives` with ``start_accelerations =
    "truncated"`` (no given derivatives, order 2), and whether D2 is the truncated solve
    (False: the LSQR's, where :func:`truncated_accelerations` does not apply)."""
    return _truncated_start(Ps, inp.F, opts.fixed_face, opts.weights)


def _truncated_start(Ps: np.ndarray, F, fixed_face: int, weights: Weights):
    """``(D1, D2, truncated)`` of ``start_accelerations = "truncated"``: D1 3.1's exact E_flex,1
    minimiser of every position (numeric.scenarios.initial_derivatives' D1, the same bits) and D2
    :func:`truncated_accelerations` from the SVD that found D1; where that does not apply to every
    position, D2 the LSQR of initial_derivatives (the same bits as there) and ``truncated`` False."""
    Ps = np.asarray(Ps, dtype=np.float64)
    D1 = np.empty_like(Ps)
    factors = []
    for k in range(Ps.shape[0]):
        svd = []
        D1[k] = _first_order(Ps[k], F, fixed_face, weights, svd=svd)[0]
        factors.append(svd[0] if svd else None)
    D2 = truncated_accelerations(Ps, D1, F, factors, fixed_face, weights)
    if D2 is None:
        return D1, _second_order_given_first(Ps, D1, F, fixed_face, weights), False
    return D1, D2, True


def truncated_accelerations(Ps: np.ndarray, D1: np.ndarray, F, factors: list, fixed_face: int = 0,
                            weights: Weights = Weights(), rtol: float = None) -> Optional[np.ndarray]:
    """Accelerations (N, nV, 3) of (15) and (18) given positions ``Ps`` and velocities ``D1``
    (scaled units, (N, nV, 3)), each position on its own: the least-squares solution orthogonal to
    D1 -- the truncated pseudo-inverse that drops D1's own singular direction --, or None where
    that is not what the truncation at ``rtol`` (default numeric.tolerances.START_D2_RTOL) times the largest
    singular value drops.

    ``factors``: per position ``(A, U, s, Vt)``, the dense matrix of (13) + (18) and its SVD
    (numeric.scenarios' D1 is the smallest right singular vector of ``A``), or None.  The matrix
    of (15) in D2 is that rigidity matrix (equal weights of (13) and (15)): near a flexion its
    smallest singular value belongs to D1's direction, and adding ``c D1`` to D2 changes (15) by
    ``c sigma_min`` only -- the reparametrisation ``t -> t + c t^2 / 2`` of the flexion.  The
    truncated solve takes none of that direction.  The LSQR of
    numeric.scenarios.initial_derivatives stops at its condition limit (1e8) with a few per cent of
    the least-squares component along it (0.4 - 5 % on Table 1's 5/23l, after ~700 iterations per
    position: 27 ms against < 1 ms here); the full least-squares solution (``rcond`` at rounding)
    takes all of it, ``1 / sigma_min`` times the residual's part there: O(1) relative to D2, and
    LM stage (2) then needs 10 iterations instead of 1 (flex11, notes/flex11.md).

    None (the caller takes the LSQR) unless, for every position, ``factors`` holds the matrix of
    (15) bit for bit, it is not wide, and exactly one singular value is at most ``rtol`` times the
    largest, with its right singular vector D1's direction (``|cos| >= 1 - 1e-9``): a second
    small singular value is not the reparametrisation (measured: a T-net of the catalogue, seed
    3, freed: a second one at 2.3e-7, where the truncation gave a 14x larger (15) residual than the
    LSQR), and none at all is a well-conditioned system LSQR solves itself."""
    rtol = START_D2_RTOL if rtol is None else float(rtol)
    if any(f is None for f in factors):
        return None
    r, J, nb, nV = _second_order_system(Ps, D1, F, fixed_face, weights)
    n = 3 * nV
    J = J.tocsr()
    counts = np.diff(J.indptr)
    row_mesh = np.full(J.shape[0], -1, dtype=np.int64)
    row_mesh[counts > 0] = J.indices[J.indptr[:-1][counts > 0]] // n     # every row touches one mesh
    out = np.empty((nb, n))
    for k in range(nb):
        rows = np.flatnonzero(row_mesh == k)
        A0, U, s, Vt = factors[k]
        A = J[rows][:, k * n:(k + 1) * n].toarray()        # one position's block (the whole J dense is N^2 blocks)
        if A.shape != A0.shape or A.shape[0] < A.shape[1] or not np.array_equal(A0, A):
            return None
        drop = s <= rtol * s.max()
        u = D1[k].ravel()
        norm = float(np.linalg.norm(u))
        if not norm > 0:
            return None
        u = u / norm
        if int(drop.sum()) != 1 or not abs(float(Vt[:s.size][drop][0] @ u)) >= 1.0 - START_D2_GAUGE_COS_TOL:
            return None
        keep = ~drop
        out[k] = Vt[:s.size][keep].T @ ((U[:, :s.size][:, keep].T @ -r[rows]) / s[keep])
    return out.reshape(nb, nV, 3)
