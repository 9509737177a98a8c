"""The truncated-SVD minimum-norm solve of the polish, through a rank-revealing QR.

numeric.polish's dense steps (paper 4.3.1: ``J h = -c`` solved by the Moore-Penrose
pseudo-inverse with singular values below ``rtol * sigma_max`` counted as zero) and its
derivatives stage (the null space of (13) + volume rows + (18), and ``D2 = -A^+ b`` of (15))
need, of the SVD ``A = U S V^T``, only three things: the rank ``r`` at the truncation, an
orthonormal basis of the null space and the minimum-norm solution of the rank-``r`` problem.
A QR factorisation with column pivoting (LAPACK geqp3) ``A P = Q [R11 R12; 0 R22]`` gives all
three at a third of the cost (measured on the 896 x 495 and 908 x 495 matrices of Table 1's row
16d, OPENBLAS_NUM_THREADS=1: 31-45 ms against numpy's gesdd 92-123 ms):

- **rank**: ``r`` = the number of ``|R_kk| > rtol |R_11|``, accepted only when the gap is
  provably clear for the SVD's rule as well: ``sigma_r(A) >= sigma_min(R11) >= 1 /
  ||R11^{-1}||_F`` (interlacing: ``R11`` is a submatrix of ``R``) must exceed ``2 rtol``
  times an upper bound of ``sigma_max`` (``min(||A||_F, sqrt(||A||_1 ||A||_inf))``), and
  ``sigma_{r+1}(A) <= ||R22||_F`` (Eckart-Young) must be at most ``rtol |R_11| / 2 <= rtol
  sigma_max / 2``.  Then the SVD's truncation keeps exactly ``r`` singular values (the factor 2
  is far above the rounding of either factorisation, ``~ eps ||A||`` against ``rtol = 1e-8``);
  otherwise :func:`rank_revealing_qr` returns None and the caller takes the SVD.
- **null space**: the columns of ``P [-R11^{-1} R12; I]``, orthonormalised: the exact null space
  of ``A`` with ``R22`` dropped, within ``||R22|| / sigma_r`` of the SVD's -- on the polish's
  matrices (``sigma_{r+1} / sigma_r ~ 1e-12``) the projections of a start velocity agree to
  1-2e-13 relative, the SVD's own rounding level (``eps sigma_max / sigma_r``), and ``|A d1|`` is
  as small (tests/test_minimum_norm.py).
- **minimum-norm solution**: the basic solution ``P [R11^{-1} (Q^T b)_1; 0]`` with its null-space
  part removed (every solution of the rank-``r`` system differs from it by a null vector):
  within :meth:`RankRevealingQR.deviation` (``3 ||R22|| ||b|| / sigma_r^2``, Wedin's bound) of
  ``V_r S_r^{-1} U_r^T b`` (measured 1e-12 relative on 16d's derivatives).  numeric.polish takes a
  Gauss-Newton step from the QR only when that bound is below half the last bit of the
  positions it moves (16d: a step of 1e-9, bound ~3e-17; the polished positions come out
  bitwise as with the SVD), else from the SVD: far from the solution set, where the flexion's
  singular value is small but kept, the two steps differ by more (row 17a at N = 11: 1e-7 of a
  step) and the positions would land elsewhere on the solution curve.

Libraries: numpy.linalg.svd (gesdd: already the QR-preconditioned path for tall enough
matrices, not taken at these shapes, ``m < 11 n / 6``), scipy.linalg.svd(gesvd) 306 ms, scipy's
lstsq gelsy 32 ms (the same geqp3 plus a complete orthogonal factorisation; no null basis, no
gap test), gelsd 50 ms (the SVD again); the eigen-decomposition of ``A^T A`` (30 ms) squares the
condition, so the truncation at ``rtol = 1e-8`` falls on its rounding (``eps sigma_max^2``): not
an option.  So geqp3 through scipy.linalg.qr(pivoting=True, mode="raw") and LAPACK dormqr for
``Q^T b``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.linalg import lapack, qr

from .tolerances import MINIMUM_NORM_GAP_MARGIN as GAP_MARGIN

__all__ = ["RankRevealingQR", "rank_revealing_qr"]


@dataclass(frozen=True)
class RankRevealingQR:
    """``A P = Q [R11 R12; 0 R22]`` of an (m, n) matrix, with the rank ``r`` the truncated SVD
    has at ``rtol`` (:func:`rank_revealing_qr`)."""

    shape: tuple
    rank: int
    reflectors: np.ndarray     # LAPACK geqp3's Householder vectors (m, min(m, n))
    tau: np.ndarray
    perm: np.ndarray           # column permutation: A[:, perm] = Q R
    R11_inv: np.ndarray        # (r, r)
    T: np.ndarray              # R11^{-1} R12, (r, n - r)
    tail: float = 0.0          # ||R22||_F >= sigma_{r+1}(A)
    sigma_r: float = 0.0       # 1 / ||R11^{-1}||_F <= sigma_r(A)

    @property
    def nullity(self) -> int:
        return int(self.shape[1] - self.rank)

    def deviation(self, b_norm: float) -> float:
        """A bound on ``||x - x_svd||`` for ``x = solve(b)`` and the truncated SVD's ``x_svd``
        (``||b|| = b_norm``): both are pseudo-inverse solutions of rank-r matrices within
        ``2 ||R22||`` of each other, so (Wedin) ``||x - x_svd|| <= sqrt(2) 2 ||R22|| ||b|| /
        sigma_r^2``; the factor 3 covers ``sqrt(2) 2`` and the rounding of both."""
        if self.nullity == 0 and self.tail == 0.0:
            return 0.0
        return 3.0 * self.tail * float(b_norm) / self.sigma_r ** 2

    def _unpermute(self, Y):
        out = np.empty_like(Y)
        out[self.perm] = Y
        return out

    def _null_in_permuted(self) -> np.ndarray:
        """Orthonormal basis (n, n - r) of the null space, in the permuted column order."""
        k = self.nullity
        if k == 0:
            return np.zeros((self.shape[1], 0))
        Q, _ = np.linalg.qr(np.vstack([-self.T, np.eye(k)]))
        return Q

    def null_basis(self) -> np.ndarray:
        """Orthonormal basis (n, n - r) of the null space of ``A`` (``R22`` dropped)."""
        return self._unpermute(self._null_in_permuted())

    def solve(self, b) -> np.ndarray:
        """The minimum-norm least-squares solution ``x`` (n,) of ``A x = b`` truncated at rank r."""
        m, n = self.shape
        r = self.rank
        c = lapack.dormqr("L", "T", self.reflectors, self.tau, np.asarray(b, dtype=np.float64)[:, None],
                          max(1, 64 * n), overwrite_c=0)
        if c[-1] != 0:
            raise ValueError(f"LAPACK dormqr failed (info {c[-1]})")
        x = np.zeros(n)
        x[:r] = self.R11_inv @ c[0][:r, 0]
        N = self._null_in_permuted()
        if N.shape[1]:
            x -= N @ (N.T @ x)
        return self._unpermute(x)


def rank_revealing_qr(A, rtol: float) -> Optional[RankRevealingQR]:
    """The pivoted QR of the dense (m, n) matrix ``A`` with the rank of its SVD truncated at
    ``rtol * sigma_max``, or None when that rank is not certain from the QR (no clear gap at the
    threshold, a zero matrix, a LAPACK failure): then the caller computes the SVD."""
    A = np.asarray(A, dtype=np.float64)
    m, n = A.shape
    if m == 0 or n == 0:
        return None
    (h, tau), R, perm = qr(A, mode="raw", pivoting=True, check_finite=False)
    k = min(m, n)
    d = np.abs(np.diag(R)[:k])
    if not d[0] > 0:
        return None
    r = int(np.sum(d > rtol * d[0]))
    inv, info = lapack.dtrtri(np.ascontiguousarray(R[:r, :r]), lower=0)
    if info != 0 or not np.all(np.isfinite(inv)):
        return None
    smax_upper = min(float(np.linalg.norm(A)),
                     float(np.sqrt(np.abs(A).sum(0).max() * np.abs(A).sum(1).max())))
    sr_lower = 1.0 / float(np.linalg.norm(inv))
    tail = float(np.linalg.norm(R[r:, r:])) if r < k else 0.0
    if not (sr_lower > GAP_MARGIN * rtol * smax_upper and tail <= rtol * d[0] / GAP_MARGIN):
        return None
    return RankRevealingQR((m, n), r, h[:, :k], tau, perm, inv, inv @ R[:r, r:], tail, sr_lower)
