"""A batched LSQR: many independent sparse least-squares systems at once.

:func:`lsqr_batch` runs LSQR (Paige & Saunders 1982) with the recurrences,
estimates and stopping tests of ``scipy.sparse.linalg.lsqr`` on every block
of a block-diagonal system, all blocks in one sparse product per iteration
(numeric.scenarios solves the second-order derivatives (15) of every mesh of
a sequence this way).  Written here because scipy's ``lsqr`` takes one system:
run on one mesh at a time it took about 500 iterations per mesh, all Python
overhead (1.0 s of Table 1 row 17a's 1.2 s; benchmarks/RESULTS.md, "Initial
accelerations").  Agrees with scipy's ``lsqr`` to 1e-9 (tests/test_scenarios.py).
It is one function of about 90 lines, as scipy's ``lsqr`` is: the two read
side by side, recurrence by recurrence.  Its two sparse products and three block
sums per iteration call scipy's CSR kernel directly (:func:`_product`,
:func:`_block_sums`): the same sums in the same order as ``A @ v`` and
``np.bincount``, bit for bit, without their dispatch (lm9: 14 % less CPU on the
LSQRs of Table 1's rows 20b and 5/23l, tests/test_lm9.py).
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.sparse as sp
try:                                   # scipy's compiled CSR kernels (private; :func:`_product`)
    from scipy.sparse import _sparsetools
except ImportError:                    # pragma: no cover - a scipy without it: the plain product
    _sparsetools = None

__all__ = ["lsqr_batch"]


def lsqr_batch(A, b, col_block, nb: int, atol: float = 1e-6, btol: float = 1e-6,
               conlim: float = 1e8, iter_lim: Optional[int] = None) -> np.ndarray:
    """LSQR of Paige & Saunders (1982) on ``nb`` independent systems at once.

    ``A`` (m, n) sparse is block diagonal: column ``j`` belongs to system
    ``col_block[j]`` (int, non-decreasing) and every row touches one system
    only; ``b`` (m,).  Each system runs the recurrences, estimates and
    stopping tests of ``scipy.sparse.linalg.lsqr`` (``damp = 0``, ``x0 = 0``)
    as if solved alone: one sparse product per iteration serves them all, a
    system that has stopped is frozen.  Returns ``x`` (n,).
    """
    A = sp.csr_matrix(A)
    if A.dtype != np.float64:
        A = A.astype(np.float64)
    m, n = A.shape
    col_block = np.asarray(col_block, dtype=np.int64)
    row_block = np.zeros(m, dtype=np.int64)
    nz = np.diff(A.indptr) > 0
    row_block[nz] = col_block[A.indices[A.indptr[:-1][nz]]]
    AT = A.T.tocsr()
    matvec, matvec_t = _product(A), _product(AT)
    eps = np.finfo(np.float64).eps
    if iter_lim is None:
        iter_lim = 2 * int(np.bincount(col_block, minlength=nb).max())
    ctol = 1.0 / conlim if conlim > 0 else 0.0

    row_sums, col_sums = _block_sums(row_block, nb), _block_sums(col_block, nb)

    def norms(x, block_sums):
        return np.sqrt(block_sums(x * x))

    x = np.zeros(n)
    u = np.asarray(b, dtype=np.float64).copy()
    bnorm = norms(u, row_sums)
    beta = bnorm.copy()
    safe = lambda a: np.where(a > 0, a, 1.0)  # noqa: E731
    u = np.where(beta[row_block] > 0, u / safe(beta)[row_block], u)
    v = np.where(beta[col_block] > 0, AT @ u, x)
    alfa = norms(v, col_sums)
    v = np.where(alfa[col_block] > 0, v / safe(alfa)[col_block], v)
    w = v.copy()
    rhobar, phibar = alfa.copy(), beta.copy()
    anorm = np.zeros(nb)
    ddnorm = np.zeros(nb)
    xxnorm = np.zeros(nb)
    z = np.zeros(nb)
    cs2 = -np.ones(nb)
    sn2 = np.zeros(nb)
    active = alfa * beta != 0                        # arnorm == 0: x = 0 is the solution
    itn = 0
    # Only x is frozen once a system stops; its other iterates run on (the
    # products are block diagonal, so nothing leaks into other systems).
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while itn < iter_lim and active.any():
            itn += 1
            u = matvec(v) - alfa[row_block] * u
            beta = norms(u, row_sums)
            u = u / safe(beta)[row_block]
            anorm = np.sqrt(anorm ** 2 + alfa ** 2 + beta ** 2)
            v = matvec_t(u) - beta[col_block] * v
            alfa = norms(v, col_sums)
            v = v / safe(alfa)[col_block]
            cs, sn, rho = _sym_ortho(rhobar, beta)
            theta = sn * alfa
            rhobar = -cs * alfa
            phi = cs * phibar
            phibar = sn * phibar
            tau = sn * phi
            t1 = phi / rho
            t2 = -theta / rho
            ddnorm = ddnorm + col_sums(w * w) / rho ** 2
            x = np.where(active[col_block], x + t1[col_block] * w, x)
            w = v + t2[col_block] * w
            delta = sn2 * rho
            gambar = -cs2 * rho
            rhs = phi - delta * z
            zbar = rhs / gambar
            xnorm = np.sqrt(xxnorm + zbar ** 2)
            gamma = np.sqrt(gambar ** 2 + theta ** 2)
            cs2 = gambar / gamma
            sn2 = theta / gamma
            z = rhs / gamma
            xxnorm = xxnorm + z ** 2
            acond = anorm * np.sqrt(ddnorm)
            rnorm = np.abs(phibar)
            arnorm = alfa * np.abs(tau)
            test1 = rnorm / bnorm
            test2 = arnorm / (anorm * rnorm + eps)
            test3 = 1.0 / (acond + eps)
            t1 = test1 / (1 + anorm * xnorm / bnorm)
            rtol = btol + atol * anorm * xnorm / bnorm
            stop = ((1 + test3 <= 1) | (1 + test2 <= 1) | (1 + t1 <= 1) | (test3 <= ctol)
                    | (test2 <= atol) | (test1 <= rtol))
            active = active & ~stop
    return x


def _product(M):
    """``x -> M @ x`` for a float64 CSR matrix: scipy's own kernel (``_sparsetools.csr_matvec``,
    what ``M @ x`` runs after its checks) into a fresh zero vector, the same sums in the same
    order, without the dispatch around it (~20 us per product, two per iteration); ``M @ x``
    when scipy does not offer the kernel."""
    kernel = getattr(_sparsetools, "csr_matvec", None) if _sparsetools is not None else None
    if kernel is None:
        return lambda x: M @ x
    rows, cols = M.shape
    ip, ix, data = M.indptr, M.indices, M.data

    def apply(x):
        y = np.zeros(rows)
        kernel(rows, cols, ip, ix, data, x, y)
        return y
    return apply


def _block_sums(blk, nb: int):
    """``y -> np.bincount(blk, weights=y, minlength=nb)`` bit for bit, faster: the sums of the
    entries of each block in index order from 0 -- what ``bincount`` adds, in its order -- as
    one product with the 0/1 indicator matrix of the blocks (scipy's CSR kernel sums each row
    from 0 in its column order; ``1.0 * y_i`` is ``y_i``)."""
    blk = np.asarray(blk, dtype=np.int64)
    order = np.argsort(blk, kind="stable")
    S = sp.csr_matrix((np.ones(blk.size), order, np.searchsorted(blk[order], np.arange(nb + 1))),
                      shape=(nb, blk.size))
    return _product(S)


def _sym_ortho(a, b):
    """``(c, s, r)`` with ``[c s; -s c] [a; b] = [r; 0]``, ``r = hypot(a, b) >= 0``,
    elementwise (the plane rotation of LSQR; scipy's ``_sym_ortho`` computes the
    same rotation with branches, equal to rounding; ``a = b = 0`` gives
    ``c = 1, s = 0``)."""
    r = np.hypot(a, b)
    safe = np.where(r > 0, r, 1.0)
    c = np.where(r > 0, a / safe, 1.0)
    return c, b / safe, r
