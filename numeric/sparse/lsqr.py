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
side by side, recurrence by recurrence.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import scipy.sparse as sp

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
    m, n = A.shape
    col_block = np.asarray(col_block, dtype=np.int64)
    row_block = np.zeros(m, dtype=np.int64)
    nz = np.diff(A.indptr) > 0
    row_block[nz] = col_block[A.indices[A.indptr[:-1][nz]]]
    AT = A.T.tocsr()
    eps = np.finfo(np.float64).eps
    if iter_lim is None:
        iter_lim = 2 * int(np.bincount(col_block, minlength=nb).max())
    ctol = 1.0 / conlim if conlim > 0 else 0.0

    def norms(x, blk):
        return np.sqrt(np.bincount(blk, weights=x * x, minlength=nb))

    x = np.zeros(n)
    u = np.asarray(b, dtype=np.float64).copy()
    bnorm = norms(u, row_block)
    beta = bnorm.copy()
    safe = lambda a: np.where(a > 0, a, 1.0)  # noqa: E731
    u = np.where(beta[row_block] > 0, u / safe(beta)[row_block], u)
    v = np.where(beta[col_block] > 0, AT @ u, x)
    alfa = norms(v, col_block)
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
            u = A @ v - alfa[row_block] * u
            beta = norms(u, row_block)
            u = u / safe(beta)[row_block]
            anorm = np.sqrt(anorm ** 2 + alfa ** 2 + beta ** 2)
            v = AT @ u - beta[col_block] * v
            alfa = norms(v, col_block)
            v = v / safe(alfa)[col_block]
            cs, sn, rho = _sym_ortho(rhobar, beta)
            theta = sn * alfa
            rhobar = -cs * alfa
            phi = cs * phibar
            phibar = sn * phibar
            tau = sn * phi
            t1 = phi / rho
            t2 = -theta / rho
            ddnorm = ddnorm + np.bincount(col_block, weights=w * w, minlength=nb) / rho ** 2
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


def _sym_ortho(a, b):
    """``(c, s, r)`` with ``[c s; -s c] [a; b] = [r; 0]``, ``r = hypot(a, b) >= 0``,
    elementwise (the plane rotation of LSQR; scipy's ``_sym_ortho`` computes the
    same rotation with branches, equal to rounding; ``a = b = 0`` gives
    ``c = 1, s = 0``)."""
    r = np.hypot(a, b)
    safe = np.where(r > 0, r, 1.0)
    c = np.where(r > 0, a / safe, 1.0)
    return c, b / safe, r
