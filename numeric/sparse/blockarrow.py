"""The dense block-arrow Cholesky of the flexion problems (paper 3.5, 4.2).

``E_iso(M_0, M_k)`` (21) couples position 0 (the hub) to every other
position; everything else (``E_flex,k``, handles) stays inside one position.
So ``A + mu I`` is block-arrow: diagonal blocks ``B_k``, hub couplings ``C_k``
(rows of block k, columns of the hub), nothing between two non-hub blocks.
Each ``B_k`` is factored by a dense LAPACK Cholesky (a loop over positions,
not over faces), the variables of block k that touch the hub (its positions
``X_k``) ordered last, so that ``L_k^{-1} C_k`` has only those rows; the hub
is solved through its Schur complement ``B_0 - sum_k C_k^T B_k^{-1} C_k``.
``G G^T`` is added to the dense blocks.  Fastest for the smallest meshes
(16 vertices; numeric.sparse.linsolve ``"blockarrow"``).

The loop over the positions makes three LAPACK / BLAS calls per position (``dpotrf``,
``dtrtrs``, ``dtrsm``; one more ``dtrtrs`` for the solution); the shift, the right-hand sides and
the solution of all blocks go in one array operation each.  Measured and not taken (notes/lmk7.md):
numpy's stacked Cholesky ``np.linalg.cholesky`` on the ``(N - 1, m, m)`` stack is slower than the
per-block ``dpotrf`` (20 blocks of 144: 1.9 against 1.0 ms) and gives other bits; numpy has no
stacked triangular solve; one ``dpotrf`` of the block-diagonal matrix costs the fill of the whole
matrix (200x); ``scipy.linalg.cho_factor`` per block adds ~5 us per call to ``dpotrf``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.linalg import blas as _blas
from scipy.linalg import lapack as _lapack
import scipy.sparse as sp

from .base import AnalysisCache, NotPositiveDefinite, SPDSolver, block_arrow_labels, check_finite, \
    same_pattern

__all__ = ["BlockArrow"]


@dataclass(frozen=True)
class BlockArrow:
    """A partition of the free variables into position blocks, hub first.

    ``blocks[0]`` are the indices (into the free variables, int64) of the hub
    position (M_0 of (21)); ``blocks[k]`` those of position k.  ``coupled``
    (optional, for the memory estimate only): per block, how many of its
    variables are coupled to another block (the positions X_k, X_0).  Every free
    variable must lie in exactly one block, and ``A`` may couple two
    different blocks only when one of them is the hub (checked on every call
    that brings a new sparsity pattern; a violation raises ``ValueError``).
    """

    blocks: tuple
    coupled: Optional[tuple] = None

    def __post_init__(self):
        object.__setattr__(self, "blocks", tuple(np.asarray(b, dtype=np.int64).ravel()
                                                 for b in self.blocks))
        if self.coupled is not None:
            object.__setattr__(self, "coupled", tuple(int(c) for c in self.coupled))
        # the block sizes once (every LM run asks for them: no loop over the blocks per run)
        object.__setattr__(self, "_sizes", np.array([b.size for b in self.blocks], dtype=np.int64))

    @property
    def n(self) -> int:
        return int(self._sizes.sum())

    @property
    def largest(self) -> int:
        return int(self._sizes.max()) if self._sizes.size else 0

    def dense_bytes(self) -> int:
        """Bytes of the dense blocks the block-arrow solver holds: every block
        ``m_k x m_k`` and its hub coupling ``c_k x c_0`` (``coupled``: the
        number of variables of each block that share a residual with the
        other side; without it the block sizes, an upper bound)."""
        m = self._sizes
        c = np.array(self.coupled, dtype=np.int64) if self.coupled is not None else m
        return int(8 * (int(m @ m) + (int(c[1:].sum()) * int(c[0]) if c.size else 0)))


#: Analyses of the block-arrow solver shared across solver instances (read-only).
_ANALYSES = AnalysisCache()

_ANALYSIS_FIELDS = ("_m", "_n_hub_rows", "_order", "_boff", "_hub_cpl", "_diag_sel", "_diag_pos",
                    "_coff", "_cpl_sel", "_cpl_pos", "_key", "_diag_all", "_order_rest")


class _BlockArrowSolver(SPDSolver):
    """Dense block-arrow Cholesky (module docstring, ``"blockarrow"``)."""

    name = "blockarrow"
    lowrank_dense = True

    def __init__(self, structure: BlockArrow):
        if not isinstance(structure, BlockArrow):
            raise ValueError("the block-arrow solver needs a BlockArrow partition")
        self.structure = structure
        self._key = None

    # -- pattern analysis (once per sparsity pattern) -------------------
    def _analyse(self, A: sp.csr_matrix) -> None:
        st = self.structure
        n = A.shape[0]
        if st.n != n:
            raise ValueError(f"block-arrow partition covers {st.n} variables, the matrix has {n}")
        nb = len(st.blocks)
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
        cols = A.indices.astype(np.int64)
        _, br, bc, off = block_arrow_labels(st.blocks, n, rows, cols)
        # variables of each non-hub block that touch the hub go last
        touches = np.zeros(n, dtype=bool)
        touches[rows[off & (bc == 0)]] = True
        local = np.empty(n, dtype=np.int64)
        self._m = np.array([b.size for b in st.blocks], dtype=np.int64)
        self._n_hub_rows = np.zeros(nb, dtype=np.int64)
        order = []
        for k, b in enumerate(st.blocks):
            if k == 0:
                ob = b
            else:
                t = touches[b]
                ob = np.concatenate([b[~t], b[t]])
                self._n_hub_rows[k] = int(t.sum())
            local[ob] = np.arange(ob.size)
            order.append(ob)
        self._order = order
        self._boff = np.concatenate([[0], np.cumsum(self._m * self._m)])
        diag = ~off
        # hub variables coupled to some block (the hub's positions X_0): the
        # couplings C_k and the hub's Schur update live on them only
        hub_cpl = np.unique(local[cols[off & (bc == 0)]])
        self._hub_cpl = hub_cpl
        hub_col = np.full(int(self._m[0]), -1, dtype=np.int64)
        hub_col[hub_cpl] = np.arange(hub_cpl.size)
        nc = hub_cpl.size
        # diagonal-block entries -> flat buffer of all B_k (row-major per block)
        pos = self._boff[br[diag]] + local[rows[diag]] * self._m[br[diag]] + local[cols[diag]]
        sel = np.flatnonzero(diag)
        srt = np.argsort(pos, kind="stable")          # sequential writes
        self._diag_sel, self._diag_pos = sel[srt], pos[srt]
        # coupling entries (row in block k != 0, column in the hub) -> C_k (hub rows x nc)
        cpl = off & (br != 0)
        k_of = br[cpl]
        self._coff = np.concatenate([[0], np.cumsum(self._n_hub_rows * nc)])
        pos = (self._coff[k_of] + (local[rows[cpl]] - (self._m[k_of] - self._n_hub_rows[k_of])) * nc
               + hub_col[local[cols[cpl]]])
        sel = np.flatnonzero(cpl)
        srt = np.argsort(pos, kind="stable")
        self._cpl_sel, self._cpl_pos = sel[srt], pos[srt]
        # every block's diagonal in buf (the shift goes on in one operation) and the variables of
        # blocks 1.. in order (the right-hand sides gathered, the solution scattered, at once)
        self._diag_all = np.concatenate([self._boff[k] + np.arange(mk) * (mk + 1)
                                         for k, mk in enumerate(self._m)])
        self._order_rest = np.concatenate(order[1:]) if nb > 1 else np.zeros(0, dtype=np.int64)
        self._key = (A.indptr.copy(), A.indices.copy())

    def _same_pattern(self, A) -> bool:
        return same_pattern(self._key, A)

    def factor_solve(self, A, shift, b):
        A = sp.csr_matrix(A)       # any index order: the analysis maps entries as they come
        if not self._same_pattern(A):
            hit = _ANALYSES.get(A, self.structure.blocks)
            if hit is not None:
                for name, value in zip(_ANALYSIS_FIELDS, hit):
                    setattr(self, name, value)
            else:
                self._analyse(A)
                _ANALYSES.put(A, self.structure.blocks, tuple(getattr(self, f) for f in _ANALYSIS_FIELDS),
                              pattern=self._key)
        m0 = int(self._m[0])
        # B_k row-major in buf; a symmetric row-major block is its own
        # column-major transpose, so LAPACK works on buf in place (no copies).
        buf = np.zeros(int(self._boff[-1]))
        buf[self._diag_pos] = A.data[self._diag_sel]
        buf[self._diag_all] += shift                  # every block's diagonal, the hub's too
        cbuf = np.zeros(int(self._coff[-1]))
        cbuf[self._cpl_pos] = A.data[self._cpl_sel]
        b = np.asarray(b, dtype=np.float64)
        h = np.empty_like(b)
        S = buf[:m0 * m0].reshape(m0, m0).T           # column-major view
        rhs0 = b[self._order[0]].copy()
        hc = self._hub_cpl
        factors, WTs, ys = _factor_blocks(buf, cbuf, b[self._order_rest], self._m.tolist(),
                                          self._n_hub_rows.tolist(), self._boff.tolist(), self._coff.tolist(),
                                          self._hub_cpl.size)
        if WTs:     # S[hc, hc] -= sum_k W_k^T W_k, one rank-update of all blocks
            WTall = np.hstack(WTs)
            S[np.ix_(hc, hc)] -= WTall @ WTall.T
            rhs0[hc] -= WTall @ np.concatenate(ys)
        if m0:
            U0 = _cholesky_upper(S)
            h0 = _trtrs(U0, _trtrs(U0, rhs0, trans=1), trans=0)
        else:       # no free hub variable (M_0 held fixed): block-diagonal
            h0 = rhs0
        h[self._order[0]] = h0
        h0c = h0[hc]
        xs = []
        trtrs = _lapack.dtrtrs
        for U, y, WT, mx in factors:
            if WT is not None:
                y[mx:] -= WT.T @ h0c
            x, info = trtrs(U, y, lower=0, trans=0)
            if info != 0:
                raise NotPositiveDefinite(f"singular triangular factor (dtrtrs info {info})")
            xs.append(x)
        if xs:
            h[self._order_rest] = np.concatenate(xs)
        return check_finite(h)


def _factor_blocks(buf, cbuf, b_rest, m, hr, boff, coff, nc):
    """The blocks ``k >= 1`` of :meth:`_BlockArrowSolver.factor_solve`: ``B_k = U^T U`` in place in
    ``buf`` (row-major block ``k`` at ``boff[k]``, shift added), ``U^T y = b_k`` (``b_rest``: the
    right-hand sides of blocks 1.. in order), and for a block with ``hr[k]`` hub rows ``W^T = C_k^T
    U_XX^{-1}`` (``C_k^T`` column-major in ``cbuf`` at ``coff[k]``, ``nc`` hub columns).  Returns
    ``(factors, WTs, ys)``: per block ``(U, y, W^T or None, first hub row)``, and the ``W^T`` and the
    hub rows of ``y`` of the blocks with hub rows.  Per block two LAPACK calls and a BLAS one, the
    rest plain Python ints (numpy's stacked Cholesky is slower than these calls and has no stacked
    triangular solve: notes/lmk7.md)."""
    factors, WTs, ys = [], [], []
    potrf, trtrs, trsm = _lapack.dpotrf, _lapack.dtrtrs, _blas.dtrsm
    off = 0
    for k in range(1, len(m)):
        mk, hk = m[k], hr[k]
        U, info = potrf(buf[boff[k]:boff[k + 1]].reshape(mk, mk).T, lower=0, clean=0, overwrite_a=1)
        if info != 0:                              # B_k = U^T U
            raise NotPositiveDefinite(f"dense block not positive definite (dpotrf info {info})")
        y, info = trtrs(U, b_rest[off:off + mk], lower=0, trans=1)     # U^T y = b_k
        if info != 0:
            raise NotPositiveDefinite(f"singular triangular factor (dtrtrs info {info})")
        off += mk
        WT = None
        if hk:
            # W = U_XX^{-T} C_k, computed as W^T = C_k^T U_XX^{-1} (column-major C_k^T)
            Ck_T = cbuf[coff[k]:coff[k + 1]].reshape(hk, nc).T
            UX = np.asfortranarray(U[mk - hk:, mk - hk:])
            WT = trsm(1.0, UX, Ck_T, side=1, lower=0, trans_a=0, overwrite_b=1)
            WTs.append(WT)
            ys.append(y[mk - hk:])
        factors.append((U, y, WT, mk - hk))
    return factors, WTs, ys


def _cholesky_upper(M: np.ndarray) -> np.ndarray:
    """Upper Cholesky factor ``U`` (``M = U^T U``) of the dense SPD, column-major
    ``M``, computed in place; raises :class:`NotPositiveDefinite` when LAPACK's
    dpotrf breaks down."""
    U, info = _lapack.dpotrf(M, lower=0, clean=0, overwrite_a=1)
    if info != 0:
        raise NotPositiveDefinite(f"dense block not positive definite (dpotrf info {info})")
    return U


def _trtrs(U: np.ndarray, b: np.ndarray, trans: int) -> np.ndarray:
    """Solve ``U x = b`` (trans 0) or ``U^T x = b`` (trans 1), ``U`` upper."""
    x, info = _lapack.dtrtrs(U, b, lower=0, trans=trans)
    if info != 0:
        raise NotPositiveDefinite(f"singular triangular factor (dtrtrs info {info})")
    return x
