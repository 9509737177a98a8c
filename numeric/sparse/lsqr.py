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
``np.bincount``, bit for bit, without their dispatch; the per-system scalars
run on Python floats (:class:`_BlockScalars`; hflex10: divisions inline where the divisor is
not 0, the state bound to locals, the activity mask a list: 31 -> 27 ms on 5/23l's start
accelerations, the same bits).  lm9: the six LSQRs of Table 1's
rows 20b and 5/23l 170 -> 115 ms CPU, the same bits (tests/test_lm9.py).
"""
from __future__ import annotations

import math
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
    st = _BlockScalars(alfa, beta, nb)
    active = (alfa * beta != 0).tolist()             # arnorm == 0: x = 0 is the solution
    alfa_l = alfa.tolist()
    itn = 0
    # Only x is frozen once a system stops; its other iterates run on (the
    # products are block diagonal, so nothing leaks into other systems).
    # ``active`` is a list of Python bools (hflex10: the mask's numpy calls per iteration, the same
    # values); ``alfa_old`` is the last iteration's list.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while itn < iter_lim and any(active):
            itn += 1
            u = matvec(v) - alfa[row_block] * u
            beta = norms(u, row_sums)
            beta_l = beta.tolist()
            u = u / _safe(beta_l)[row_block]
            v = matvec_t(u) - beta[col_block] * v
            alfa_old_l, alfa = alfa_l, norms(v, col_sums)
            alfa_l = alfa.tolist()
            v = v / _safe(alfa_l)[col_block]
            rho = np.hypot(np.array(st.rhobar), beta)          # _sym_ortho's r
            t1, t2, stop = st.step(alfa_old_l, alfa_l, beta_l, rho.tolist(),
                                   col_sums(w * w).tolist(), atol, btol, ctol)
            # every system active (the common case): the update itself, what np.where takes for all of x
            step = x + t1[col_block] * w
            x = step if all(active) else np.where(np.array(active)[col_block], step, x)
            w = v + t2[col_block] * w
            active = [a and not b for a, b in zip(active, stop)]
    return x


def _safe(values) -> np.ndarray:
    """``np.where(a > 0, a, 1.0)`` of the list ``values`` (the divisor of a normalisation)."""
    return np.array([a if a > 0 else 1.0 for a in values])


def _div(a: float, b: float) -> float:
    """``a / b`` of IEEE arithmetic (numpy's, under ``errstate(divide="ignore", invalid="ignore")``)
    on Python floats: +-inf or nan where Python would raise ZeroDivisionError."""
    if b != 0.0:
        return a / b
    if a != a or a == 0.0:
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


class _BlockScalars:
    """The per-system scalars of LSQR (Paige & Saunders; ``scipy.sparse.linalg.lsqr``'s names):
    the recurrences of one iteration on Python floats, system by system -- the operations, and
    their order, of the former array code (``x ** 2`` as ``x * x``, numpy's ``np.square``;
    ``math.sqrt`` and numpy's ``sqrt`` both IEEE's correctly rounded root; the division by
    :func:`_div`), bit for bit (tests/test_lm9.py against the array code): at the 5-6 systems of a
    sequence, ~45 array operations of a few elements each cost more than the floats
    (lm9: the start accelerations' LSQR of Table 1's 5/23l, 748 iterations, 52 -> 33 ms CPU)."""

    def __init__(self, alfa, beta, nb: int):
        self.rhobar, self.phibar = alfa.tolist(), beta.tolist()
        self.bnorm = beta.tolist()
        self.anorm, self.ddnorm, self.xxnorm = [0.0] * nb, [0.0] * nb, [0.0] * nb
        self.z, self.cs2, self.sn2 = [0.0] * nb, [-1.0] * nb, [0.0] * nb

    def step(self, alfa_old, alfa, beta, rho, wsq, atol: float, btol: float, ctol: float):
        """One iteration's scalars given the new ``alfa``, ``beta`` (and the last ``alfa_old``), ``rho``
        (``hypot(rhobar, beta)``) and the block sums of ``w * w``: ``(t1, t2)`` arrays and ``stop``, a
        list of bools.  ``a / b`` where ``b != 0`` and :func:`_div` otherwise: the same quotient
        (hflex10: the call only where IEEE and Python differ; the state lists bound to locals)."""
        eps = _EPS
        nb = len(alfa)
        t1s, t2s, stops = [0.0] * nb, [0.0] * nb, [False] * nb
        s_anorm, s_rhobar, s_phibar, s_ddnorm = self.anorm, self.rhobar, self.phibar, self.ddnorm
        s_xxnorm, s_z, s_cs2, s_sn2, s_bnorm = self.xxnorm, self.z, self.cs2, self.sn2, self.bnorm
        div, sqrt = _div, math.sqrt
        for k in range(nb):
            a, bt, r, al = alfa[k], beta[k], rho[k], alfa_old[k]
            an = s_anorm[k]
            anorm = sqrt(an * an + al * al + bt * bt)
            rb = s_rhobar[k]
            if r > 0:                                 # _sym_ortho
                cs, sn = rb / r, bt / r
            else:
                cs, sn = 1.0, bt / 1.0
            theta = sn * a
            s_rhobar[k] = -cs * a
            pb = s_phibar[k]
            phi = cs * pb
            phibar = sn * pb
            s_phibar[k] = phibar
            tau = sn * phi
            t1s[k] = phi / r if r != 0.0 else div(phi, r)
            t2s[k] = -theta / r if r != 0.0 else div(-theta, r)
            rr = r * r
            ddnorm = s_ddnorm[k] + (wsq[k] / rr if rr != 0.0 else div(wsq[k], rr))
            delta = s_sn2[k] * r
            gambar = -s_cs2[k] * r
            rhs = phi - delta * s_z[k]
            zbar = rhs / gambar if gambar != 0.0 else div(rhs, gambar)
            xnorm = sqrt(s_xxnorm[k] + zbar * zbar)
            gamma = sqrt(gambar * gambar + theta * theta)
            if gamma != 0.0:
                s_cs2[k] = gambar / gamma
                s_sn2[k] = theta / gamma
                z = rhs / gamma
            else:
                s_cs2[k] = div(gambar, gamma)
                s_sn2[k] = div(theta, gamma)
                z = div(rhs, gamma)
            s_z[k] = z
            s_xxnorm[k] = s_xxnorm[k] + z * z
            acond = anorm * sqrt(ddnorm)
            rnorm = abs(phibar)
            arnorm = a * abs(tau)
            bnorm = s_bnorm[k]
            axb = anorm * xnorm
            if bnorm != 0.0:
                test1 = rnorm / bnorm
                q = axb / bnorm
                rtol = btol + (atol * anorm * xnorm) / bnorm
            else:
                test1 = div(rnorm, bnorm)
                q = div(axb, bnorm)
                rtol = btol + div(atol * anorm * xnorm, bnorm)
            den2 = anorm * rnorm + eps
            test2 = arnorm / den2 if den2 != 0.0 else div(arnorm, den2)
            den3 = acond + eps
            test3 = 1.0 / den3 if den3 != 0.0 else div(1.0, den3)
            den1 = 1 + q
            t1 = test1 / den1 if den1 != 0.0 else div(test1, den1)
            stops[k] = ((1 + test3 <= 1) or (1 + test2 <= 1) or (1 + t1 <= 1) or (test3 <= ctol)
                        or (test2 <= atol) or (test1 <= rtol))
            s_anorm[k], s_ddnorm[k] = anorm, ddnorm
        return np.array(t1s), np.array(t2s), stops


_EPS = float(np.finfo(np.float64).eps)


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
    ``c = 1, s = 0``).  :meth:`_BlockScalars.step` computes it system by system on
    floats, from the same ``r``; this array form is the reference of tests/test_lm9.py."""
    r = np.hypot(a, b)
    safe = np.where(r > 0, r, 1.0)
    c = np.where(r > 0, a / safe, 1.0)
    return c, b / safe, r
