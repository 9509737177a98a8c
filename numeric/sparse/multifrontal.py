"""Sparse Cholesky of the LM normal equations: supernodal multifrontal arms, a dense hub,
and dense rows as a low-rank (Woodbury) term.

Solves ``(A + G G^T + shift I) x = b`` for sparse symmetric ``A`` (n, n), an
optional low-rank ``G`` (n, r) and ``shift > 0``; the solver of numeric.lm for
the flexion problems of 3.5 and 4.2 at all but the smallest sizes
(numeric.sparse.linsolve ``"multifrontal"``).

Why this shape
--------------
The energies (21) of a sequence ``M_0, ..., M_n`` give ``J^T J`` three kinds of
structure:

- *mesh-local* terms: c_len (10), c_vol (11), c_fl,1 / c_fl,2 (15), c_fix (18),
  c_planar / c_norm (20), the handle of 3.5.2 couple a few variables of one
  or two positions (vertices sharing a face);
- *the hub*: ``E_iso(M_0, M_k)`` couples position 0 to every other position,
  nothing else couples two positions, so the matrix is block-arrow
  (:class:`numeric.sparse.blockarrow.BlockArrow`);
- *dense rows*: c_fl,norm (17) has one residual per position whose Jacobian
  row covers all velocities of that position, so it alone puts a dense
  ``(3 |V|)^2`` block per position into ``J^T J`` (at 169 vertices two thirds
  of its nonzeros).  numeric.lm passes such rows as ``G = J_dense^T``
  instead (numeric.sparse.linsolve.dense_rows), so ``A`` stays sparse.

The factorisation orders every *arm* (the variables of one position, and those
of position 0 that no other position sees) by nested dissection
(numeric.sparse.ordering) and the *hub* (the variables of position 0 coupled to other
positions: its vertex positions X_0) last.  Each arm is then factored by a
supernodal multifrontal Cholesky (Duff & Reid 1983; Liu 1992): a dense front
per supernode -- pivots and the later variables it touches, the hub variables
among them -- assembled from ``A`` and the children's update matrices, then
``dpotrf`` / ``dtrsm`` / ``dsyrk`` (LAPACK / BLAS).  The arms' updates sum into
the dense hub matrix, the Schur complement ``B_0 - sum_k C_k^T B_k^{-1} C_k``,
factored by ``dpotrf``.  That is one sparse Cholesky ``L L^T`` of ``A + shift
I`` in a fixed order, exact to rounding like any Cholesky; it only never forms
the fill between two arms (there is none) and keeps the arms' fronts small.

Arms with the same sparsity (every position k >= 1 of a sequence, as a rule)
share one symbolic analysis (numeric.sparse.fronts).  The analysis (grouping of variables with equal
sparsity into supernodes, the ordering, front patterns, assembly maps) runs
once per sparsity pattern; every call refactors numerically.

Low rank: ``(M + G G^T)^{-1} b = y - Z (I + G^T Z)^{-1} G^T y`` with ``M = A +
shift I``, ``y = M^{-1} b``, ``Z = M^{-1} G`` (Woodbury), i.e. ``r`` extra
right-hand sides through the same factor and an ``r x r`` Cholesky
(``I + G^T Z`` is SPD, eigenvalues >= 1).  Followed by one step of iterative
refinement against the exact ``A + G G^T + shift I``, so that the result has
the backward error of a direct Cholesky of the whole matrix (tested against
SuperLU and dense LAPACK in tests/test_multifrontal.py).
"""
from __future__ import annotations

from typing import Dict, List, Optional

import numpy as np
import scipy.sparse as sp
from scipy.linalg import blas as _blas
from scipy.linalg import lapack as _lapack

from .base import (AnalysisCache, NotPositiveDefinite, block_arrow_labels, capacitance_factor,
                   capacitance_solve, lowrank_residual, same_pattern)
from .fronts import _ArmAnalysis

__all__ = ["MultifrontalCholesky", "LEAF_WEIGHT", "factor_statistics"]

#: Variables of a nested-dissection leaf (one dense front); measured on the
#: refine-scaling problems (benchmarks/refine_scaling.py): 32..128 are within
#: 10 % of each other, smaller leaves cost Python overhead, larger ones flops.
LEAF_WEIGHT = 64


#: Bytes of working storage (fronts and pending updates) a chunk of arms may
#: take; arms with the same analysis are factored together in chunks that fit.
CHUNK_BYTES = 256 * 2 ** 20


class _Chunk:
    """Arms of one analysis factored together: their global variables
    ``globs`` (g, m), per front the indices into ``A.data`` of the entries
    assembled into it (``S11``, ``S21``: (g, e)), and after :func:`_factor_chunk`
    the stacked factor blocks ``L11[t]`` (g, p, p) and ``L21[t]`` (g, p, b)
    (transposed storage, :class:`_ExtendAdd`)."""

    def __init__(self, an: "_ArmAnalysis", globs: np.ndarray, srcs: np.ndarray):
        self.an, self.globs = an, globs
        self.g = globs.shape[0]
        self.S11 = [srcs[:, fr.e11] for fr in an.fronts]
        self.S21 = [srcs[:, fr.e21] for fr in an.fronts]
        self.L11: list = []
        self.Linv: list = []
        self.L21: list = []

    def fresh(self) -> "_Chunk":
        """The same arms and assembly maps (shared, read-only), no factor."""
        out = _Chunk.__new__(_Chunk)
        out.an, out.globs, out.g, out.S11, out.S21 = self.an, self.globs, self.g, self.S11, self.S21
        out.L11, out.Linv, out.L21 = [], [], []
        return out


def factor_statistics(solver: "MultifrontalCholesky") -> dict:
    """Sizes of an analysed solver (for benchmarks and numeric.memory's check):
    multiply-adds per factorisation, stored factor entries, hub size."""
    fl, ent, arms, fronts = 0.0, 0, 0, 0
    for ch in solver._chunks:
        fl += ch.g * ch.an.flops()
        ent += ch.g * ch.an.factor_entries()
        arms += ch.g
        fronts += ch.g * len(ch.an.fronts)
    nh = solver._hub.size
    return {"flops": fl + nh ** 3 / 3.0, "factor_entries": ent + nh * nh, "hub": int(nh),
            "arms": arms, "groups": len(solver._groups), "chunks": len(solver._chunks),
            "fronts": fronts, "working_bytes": int(max((ch.g * ch.an.working_bytes()
                                                        for ch in solver._chunks), default=0))}


#: Symbolic analyses shared across solver instances (the chunks' factors are not:
#: every instance gets fresh chunks over the shared maps).
_ANALYSES = AnalysisCache()


class MultifrontalCholesky:
    """Factor-and-solve of ``(A + G G^T + shift I) x = b`` (module docstring).

    Parameters
    ----------
    blocks : sequence of int arrays, optional
        The block-arrow partition (numeric.sparse.blockarrow.BlockArrow.blocks, the hub
        position first).  Without it the whole matrix is one arm.
    leaf_weight : int
        Nested-dissection leaf size in variables (:data:`LEAF_WEIGHT`).
    refine : int
        Steps of iterative refinement after a solve with a low-rank term.

    Call ``solver(A, shift, b, lowrank=G)``; ``A`` CSR/CSC symmetric with a
    sparsity pattern shared by later calls (a new pattern triggers a new
    analysis); ``b`` (n,) or (n, k); ``G`` (n, r) dense or sparse, or None.
    Raises :class:`numeric.sparse.base.NotPositiveDefinite` when a pivot block is
    not positive definite, ``ValueError`` when the matrix couples two arms.
    """

    def __init__(self, blocks=None, leaf_weight: int = LEAF_WEIGHT, refine: int = 1):
        self.blocks = None if blocks is None else [np.asarray(b, dtype=np.int64).ravel() for b in blocks]
        self.leaf_weight = int(leaf_weight)
        self.refine = int(refine)
        self._key = None

    # -- analysis ---------------------------------------------------------------
    def _arms_and_hub(self, n: int, rows_all: np.ndarray, cols_all: np.ndarray):
        """The arms (global variables of each, non-empty) and the hub (variables
        of block 0 coupled to another block) of the partition for the pattern
        ``rows_all, cols_all``; ``ValueError`` when the partition does not fit."""
        if self.blocks is None or len(self.blocks) < 2:
            arms = [np.arange(n, dtype=np.int64)] if self.blocks is None else [self.blocks[0]]
            hub = np.zeros(0, dtype=np.int64)
        else:
            _, br, bc, off = block_arrow_labels(self.blocks, n, rows_all, cols_all)
            is_hub = np.zeros(n, dtype=bool)
            is_hub[rows_all[off & (br == 0)]] = True
            b0 = self.blocks[0]
            hub = b0[is_hub[b0]]
            arms = [b0[~is_hub[b0]]] + list(self.blocks[1:])
            arms = [a for a in arms if a.size]
        if sum(a.size for a in arms) + hub.size != n:
            raise ValueError(f"block partition covers {sum(a.size for a in arms) + hub.size} variables, "
                             f"the matrix has {n}")
        return arms, hub

    def analyse(self, A: sp.csr_matrix) -> None:
        """Symbolic analysis of the pattern of ``A`` (module docstring): arms
        grouped by equal patterns, each group's supernodes and fronts, the hub
        ordered after the most frequent arm, and the assembly maps."""
        n = A.shape[0]
        A = sp.csr_matrix(A)
        idx = np.int32 if n < 2 ** 31 else np.int64          # half the bytes of the analysis's largest arrays
        rows_all = np.repeat(np.arange(n, dtype=idx), np.diff(A.indptr))
        cols_all = A.indices if A.indices.dtype == idx else A.indices.astype(idx)
        arms, hub = self._arms_and_hub(n, rows_all, cols_all)
        nh = hub.size
        code_of = np.full(n, -1, dtype=np.int64)
        groups: Dict[tuple, list] = {}
        made = []
        for glob in arms:
            m = glob.size
            code_of[hub] = m + np.arange(nh)
            code_of[glob] = np.arange(m)
            cnt = np.diff(A.indptr)[glob]
            e = _ranges(A.indptr[glob], cnt)
            r = np.repeat(np.arange(m, dtype=np.int64), cnt)
            c = code_of[cols_all[e]]
            code_of[glob] = -1
            if np.any(c < 0):
                raise ValueError("matrix couples two non-hub blocks: not block-arrow")
            o = np.lexsort((c, r))
            r, c, e = r[o], c[o], e[o]
            key = (m, r.size, hash(r.tobytes()), hash(c.tobytes()))
            an = None
            for cand_r, cand_c, cand_an in groups.get(key, []):
                if np.array_equal(cand_r, r) and np.array_equal(cand_c, c):
                    an = cand_an
                    break
            if an is None:
                an = _ArmAnalysis(m, nh, r, c, self.leaf_weight)
                groups.setdefault(key, []).append((r, c, an))
                an.count = 0
            an.count += 1
            made.append((glob, an, e))
        self._groups = [g[2] for v in groups.values() for g in v]
        # the hub's order follows the most frequent arm's elimination order
        # (the position k's X_k of the hub's X_0 when the blocks correspond)
        hub_rank = np.zeros(nh, dtype=np.int64)
        if nh:
            rep = max(self._groups, key=lambda a: (a.count, a.m))
            rep_glob = next(g for g, a, _ in made if a is rep)
            b0 = self.blocks[0]
            if rep_glob.size == b0.size:
                loc0 = np.full(n, -1, dtype=np.int64)
                loc0[b0] = np.arange(b0.size)
                key = rep.rank[loc0[hub]]
            else:
                key = rep.hub_first_touch()
            hub_rank[np.argsort(key, kind="stable")] = np.arange(nh)
        for an in self._groups:
            an.build_fronts(hub_rank)
        self._chunks: List[_Chunk] = []
        for an in self._groups:
            mine = [(glob, e) for glob, a, e in made if a is an]
            size = max(1, min(len(mine), CHUNK_BYTES // max(an.working_bytes(), 1)))
            for c0 in range(0, len(mine), size):
                part = mine[c0:c0 + size]
                srcs = np.stack([e for _, e in part])
                if A.nnz < 2 ** 31:                # entries of A.data: int32 halves the maps' memory
                    srcs = srcs.astype(np.int32)
                self._chunks.append(_Chunk(an, np.stack([g for g, _ in part]), srcs))
        # the hub in the order of the dense hub matrix; hub-hub entries (lower, column-major)
        self._hub = hub[np.argsort(hub_rank)] if nh else hub
        self._hub_rank = hub_rank
        hpos = np.full(n, -1, dtype=np.int64)
        hpos[hub] = hub_rank
        sel = np.flatnonzero((hpos[rows_all] >= 0) & (hpos[cols_all] >= 0))
        hr, hc = hpos[rows_all[sel]], hpos[cols_all[sel]]
        low = hr >= hc
        self._hsrc, self._hdst = sel[low], hr[low] + hc[low] * nh
        self._n = n
        self._key = (A.indptr.copy(), A.indices.copy())

    def _same_pattern(self, A) -> bool:
        return same_pattern(self._key, A)

    # -- numeric factorisation ------------------------------------------------------
    def release(self) -> None:
        """Drop the numeric factor (and inverted pivots), keep the analysis: a caller that
        will factor a new matrix frees the old factor's memory before building that matrix
        (numeric.sparse.pcg)."""
        self._LH = None
        for ch in getattr(self, "_chunks", ()):
            ch.L11, ch.L21, ch.Linv = [], [], []

    def factor(self, A, shift: float, invert=None) -> None:
        """Numeric factorisation of ``A + shift I`` (analysis if the pattern is new).
        ``invert`` (a dtype; matrices without a hub only): each front's pivot blocks are
        inverted as :meth:`invert_pivots` does, right after that front is factored (nothing
        later reads them: its update has gone to its parent), so that the factor is never held
        whole in double precision (the same numbers as ``factor`` then ``invert_pivots``; the
        peak memory of numeric.sparse.pcg's preconditioner: at 2401 vertices, N = 20, all 20
        arms are one chunk, notes/flex5.md)."""
        A = sp.csr_matrix(A)
        if not self._same_pattern(A):
            key = [np.array([self.leaf_weight, -1 if self.blocks is None else len(self.blocks), CHUNK_BYTES])]
            key += [] if self.blocks is None else list(self.blocks)
            hit = _ANALYSES.get(A, key)
            if hit is not None:
                (self._groups, chunks, self._hub, self._hub_rank, self._hsrc, self._hdst, self._n,
                 self._key) = hit
                self._chunks = [ch.fresh() for ch in chunks]
            else:
                self.analyse(A)
                _ANALYSES.put(A, key, (self._groups, [ch.fresh() for ch in self._chunks], self._hub,
                                       self._hub_rank, self._hsrc, self._hdst, self._n, self._key),
                              pattern=self._key)
        data = A.data
        nh = self._hub.size
        self._LH = None                            # the previous factor goes before the new one comes
        for ch in self._chunks:
            ch.L11, ch.L21, ch.Linv = [], [], []
        HT = np.zeros((nh, nh))                    # transposed storage: H = HT.T
        Hv = HT.reshape(-1)
        Hv[self._hdst] = data[self._hsrc]
        Hv[np.arange(nh) * (nh + 1)] += shift
        if invert is not None and nh:
            raise ValueError("factor(invert=...): only for matrices without a hub (block diagonal)")
        if invert is not None:
            self._inv_dtype = np.dtype(invert)
        for ch in self._chunks:
            _factor_chunk(ch, data, shift, HT, None if invert is None else self._inv_dtype)
        if nh:
            _potrf(HT)
        self._LH = HT.T if nh else None

    # -- solves ---------------------------------------------------------------------------
    def _forward(self, B: np.ndarray, G: Optional[np.ndarray] = None, gcols=None):
        """Forward substitution ``L u = [B, G]`` with the last factorisation.

        ``B`` (n, k); ``G`` (n, r) with ``gcols[c][i]`` the columns of ``G``
        with support in arm ``i`` of chunk ``c``.  Returns ``(U, U_hub)``: per
        chunk the stacked arm rows (g, m, k + r_c) of ``[u_B, u_G[:, cols]]``
        (zero-padded to the chunk's widest ``cols``) and the hub rows (nh, k + r)
        of ``[u_B, u_G]`` in dense-hub order."""
        k = B.shape[1]
        r = 0 if G is None else G.shape[1]
        nh = self._hub.size
        HubR = np.zeros((nh, k + r))
        HubR[:, :k] = B[self._hub]
        if r:
            HubR[:, k:] = G[self._hub]
        out = []
        for c, ch in enumerate(self._chunks):
            an, g = ch.an, ch.g
            m = an.m
            cols = gcols[c] if r else [()] * g
            ca = self._garr[c] if r else None            # (g, rc): every arm rc columns, or None
            rc = ca.shape[1] if ca is not None else max((len(cc) for cc in cols), default=0)
            Y = np.zeros((g, m + nh, k + rc))
            Y[:, :m, :k] = B[ch.globs]
            if ca is not None:
                Y[:, :m, k:] = G[ch.globs[:, :, None], ca[:, None, :]]
            else:
                for i, cc in enumerate(cols):
                    if len(cc):
                        Y[i, :m, k:k + len(cc)] = G[ch.globs[i]][:, cc]
            for fr, L11, L21 in zip(an.fronts, ch.L11, ch.L21):
                yp = Y[:, fr.piv]
                for i in range(g):
                    yp[i] = _blas.dtrsm(1.0, L11[i].T, yp[i], side=0, lower=1, trans_a=0)
                Y[:, fr.piv] = yp
                if fr.bnd.size:
                    Y[:, fr.bnd] -= np.matmul(L21.transpose(0, 2, 1), yp)
            if nh:
                HubR[self._hub_rank, :k] += Y[:, m:, :k].sum(axis=0)
                if ca is not None:      # the arms' columns are distinct: one add per entry, as below
                    HubR[np.ix_(self._hub_rank, k + ca.ravel())] += Y[:, m:, k:].transpose(1, 0, 2).reshape(nh, -1)
                else:
                    for i, cc in enumerate(cols):
                        if len(cc):
                            HubR[np.ix_(self._hub_rank, k + np.asarray(cc))] += Y[i, m:, k:k + len(cc)]
            out.append(Y[:, :m])
        if nh:
            HubR = _blas.dtrsm(1.0, self._LH, HubR, side=0, lower=1, trans_a=0)
        return out, HubR

    def _backward(self, W, W_hub: np.ndarray) -> np.ndarray:
        """Backward substitution ``L^T x = w``; ``W`` per chunk (g, m, k),
        ``W_hub`` (nh, k) in dense-hub order.  Returns ``x`` (n, k)."""
        k = W_hub.shape[1]
        X = np.zeros((self._n, k))
        nh = self._hub.size
        if nh:
            xh = _blas.dtrsm(1.0, self._LH, W_hub, side=0, lower=1, trans_a=1)
            X[self._hub] = xh
        for ch, Wc in zip(self._chunks, W):
            an, g = ch.an, ch.g
            m = an.m
            Y = np.empty((g, m + nh, k))
            Y[:, :m] = Wc
            if nh:
                Y[:, m:] = xh[self._hub_rank]
            for fr, L11, L21 in zip(an.fronts[::-1], ch.L11[::-1], ch.L21[::-1]):
                xp = Y[:, fr.piv]
                if fr.bnd.size:
                    xp -= np.matmul(L21, Y[:, fr.bnd])
                for i in range(g):
                    xp[i] = _blas.dtrsm(1.0, L11[i].T, xp[i], side=0, lower=1, trans_a=1)
                Y[:, fr.piv] = xp
            X[ch.globs] = Y[:, :m]
        return X

    def solve_factored(self, B: np.ndarray) -> np.ndarray:
        """``(A + shift I)^{-1} B`` with the last factorisation; ``B`` (n, k)."""
        B = np.asarray(B, dtype=np.float64).reshape(self._n, -1)
        U, UH = self._forward(B)
        return self._backward(U, UH)

    def invert_pivots(self, dtype=np.float32) -> None:
        """After :meth:`factor`: the inverses of every front's diagonal factor
        block, stacked over the arms of a chunk, for :meth:`solve_inverted`
        (one batched product per front instead of one ``dtrsm`` per arm and
        front; the solves of a preconditioner, numeric.sparse.pcg), stored
        with the off-diagonal factor blocks in ``dtype`` (default single
        precision: a solve reads the whole factor twice and is bound by memory
        bandwidth, so half the bytes is nearly half the time, and half the
        memory; a preconditioner needs no more than single precision).  They
        replace the factor (memory): :meth:`solve_factored` needs a new
        :meth:`factor` afterwards."""
        self._inv_dtype = np.dtype(dtype)
        for ch in self._chunks:
            _invert_chunk(ch, self._inv_dtype)

    def solve_inverted(self, b: np.ndarray) -> np.ndarray:
        """``(A + shift I)^{-1} b`` for ``b`` (n,) or (n, k) with the factor of
        the last :meth:`factor` and the inverted pivot blocks of
        :meth:`invert_pivots`, in their precision (products with triangular
        inverses: the rounding of an explicit inverse, fine for a
        preconditioner); float64 out.  No hub: the block-diagonal matrices of
        numeric.sparse.pcg."""
        if self._hub.size:
            raise ValueError("solve_inverted: only for matrices without a hub (block diagonal)")
        b = np.asarray(b, dtype=np.float64)
        B = b.reshape(self._n, -1)
        x = np.zeros(B.shape)
        for ch in self._chunks:
            fronts = ch.an.fronts
            Y = B[ch.globs].astype(self._inv_dtype)             # (g, m, k), a copy
            for fr, Li, L21 in zip(fronts, ch.Linv, ch.L21):
                yp = np.matmul(Li, Y[:, fr.piv])
                Y[:, fr.piv] = yp
                if fr.bnd.size:
                    Y[:, fr.bnd] -= np.matmul(L21.transpose(0, 2, 1), yp)
            for fr, Li, L21 in zip(fronts[::-1], ch.Linv[::-1], ch.L21[::-1]):
                xp = Y[:, fr.piv]
                if fr.bnd.size:
                    xp -= np.matmul(L21, Y[:, fr.bnd])
                Y[:, fr.piv] = np.matmul(Li.transpose(0, 2, 1), xp)
            x[ch.globs] = Y
        return x.reshape(b.shape)

    def __call__(self, A, shift: float, b: np.ndarray, lowrank=None) -> np.ndarray:
        A = sp.csr_matrix(A)
        self.factor(A, shift)
        b = np.asarray(b, dtype=np.float64)
        vec = b.ndim == 1
        B = b.reshape(b.shape[0], -1)
        if lowrank is None or lowrank.shape[1] == 0:
            X = self.solve_factored(B)
        else:
            X = self._woodbury(A, shift, B, lowrank)
        if not np.all(np.isfinite(X)):
            raise NotPositiveDefinite("solution has NaN or inf")
        return X.ravel() if vec else X

    def _lowrank_columns(self, Gs: sp.csc_matrix) -> list:
        """Per chunk and arm the columns of ``G`` with support in that arm (sorted int64 arrays),
        for the pattern of ``Gs`` (CSC): computed once per pattern of ``G`` and analysis of
        ``A`` (``G``'s pattern is that of the dense Jacobian rows, fixed in an LM run)."""
        key = getattr(self, "_gkey", None)
        if key is not None and key[2] is self._chunks and same_pattern(key[:2], Gs):
            return self._gcols
        r = Gs.shape[1]
        owner = np.full(self._n, -1, dtype=np.int64)
        slot = np.zeros(self._n, dtype=np.int64)
        for c, ch in enumerate(self._chunks):
            owner[ch.globs] = c
            slot[ch.globs] = np.arange(ch.g)[:, None]
        col_of = np.repeat(np.arange(r), np.diff(Gs.indptr))
        own = owner[Gs.indices]
        gcols = []
        for c, ch in enumerate(self._chunks):
            here = own == c
            gcols.append([np.unique(col_of[here & (slot[Gs.indices] == i)]) for i in range(ch.g)])
        self._gcols = gcols
        self._garr = [_uniform_columns(cols) for cols in gcols]
        self._gkey = (Gs.indptr.copy(), Gs.indices.copy(), self._chunks)
        return gcols

    def _woodbury(self, A, shift, B, lowrank):
        """``(M + G G^T)^{-1} B``, ``M = L L^T``: with ``u = L^{-1} B``,
        ``V = L^{-1} G`` (forward substitutions only; a column of ``G`` living
        in one arm stays in that arm and the hub), ``x = L^{-T} (u - V c)``,
        ``(I + V^T V) c = V^T u``; then :attr:`refine` steps of iterative
        refinement with the same ``V`` (measured: without it the residual of
        ``(A + G G^T + shift I) x = b`` grows to 1e-12 .. 1e-10 relative at
        ``shift = 1e-10 .. 1e-14 max diag``, with one step it is at the level
        of SuperLU and dense LAPACK, 4e-15)."""
        Gs = sp.csc_matrix(lowrank)
        G = Gs.toarray()
        r = G.shape[1]
        gcols = self._lowrank_columns(Gs)
        k = B.shape[1]
        U, UH = self._forward(B, G, gcols)
        VH = UH[:, k:]
        C = np.eye(r) + VH.T @ VH
        V = [_ArmColumns(Uc, k, cols, ca) for Uc, cols, ca in zip(U, gcols, self._garr)]
        for Vc in V:
            Vc.add_gram(C)
        LC = capacitance_factor(C)

        def finish(Ub, UHb):
            kk = UHb.shape[1]
            rhs = VH.T @ UHb
            for Vc, Uc in zip(V, Ub):
                Vc.add_transposed_product(rhs, Uc[:, :, :kk])
            coef = capacitance_solve(LC, rhs)
            W = [Vc.subtract_product(Uc[:, :, :kk].copy(), coef) for Vc, Uc in zip(V, Ub)]
            return self._backward(W, UHb - VH @ coef)

        X = finish(U, UH[:, :k])
        for _ in range(self.refine):
            X = X + finish(*self._forward(lowrank_residual(A, shift, G, Gs.T, X, B)))
        return X


def _uniform_columns(cols: list):
    """The columns of ``G`` per arm of a chunk (``cols``, :meth:`MultifrontalCholesky._lowrank_columns`)
    as one (g, rc) int64 array when every arm has the same number ``rc >= 1`` of them and no column is
    in two arms (then the per-arm products and additions of the Woodbury step are stacked: each entry
    gets the same single addition as in the loop over the arms); else None."""
    widths = {len(cc) for cc in cols}
    if len(widths) != 1 or 0 in widths:
        return None
    ca = np.stack([np.asarray(cc, dtype=np.int64) for cc in cols])
    return ca if np.unique(ca).size == ca.size else None


class _ArmColumns:
    """``V = L^{-1} G`` on the arms of one chunk (:meth:`MultifrontalCholesky._woodbury`): the rows
    ``Uc[i, :, k:k + len(cols[i])]`` of arm ``i`` for its columns ``cols[i]`` of ``G``.  With
    ``ca`` (:func:`_uniform_columns`) the products run on the stack of arms in one ``np.matmul``
    (per arm the same matrix product, the same operands and strides, so the same BLAS call as the
    product of that arm alone: the same bits, tests/test_lmk7_batched.py); else one per arm."""

    def __init__(self, Uc: np.ndarray, k: int, cols: list, ca):
        self.ca, self.cols = ca, cols
        if ca is not None:
            self.Vs = Uc[:, :, k:k + ca.shape[1]]                   # (g, m, rc)
        else:
            self.Va = [Uc[i, :, k:k + len(cc)] for i, cc in enumerate(cols)]

    def add_gram(self, C: np.ndarray) -> None:
        """``C[cc, cc] += V_i^T V_i`` for every arm ``i``."""
        if self.ca is not None:
            C[self.ca[:, :, None], self.ca[:, None, :]] += np.matmul(self.Vs.transpose(0, 2, 1), self.Vs)
            return
        for Va, cc in zip(self.Va, self.cols):
            if len(cc):
                C[np.ix_(cc, cc)] += Va.T @ Va

    def add_transposed_product(self, rhs: np.ndarray, Ub: np.ndarray) -> None:
        """``rhs[cc] += V_i^T Ub[i]`` for every arm ``i``."""
        if self.ca is not None:
            rhs[self.ca.ravel()] += np.matmul(self.Vs.transpose(0, 2, 1), Ub).reshape(-1, Ub.shape[2])
            return
        for i, (Va, cc) in enumerate(zip(self.Va, self.cols)):
            if len(cc):
                rhs[cc] += Va.T @ Ub[i]

    def subtract_product(self, W: np.ndarray, coef: np.ndarray) -> np.ndarray:
        """``W[i] -= V_i coef[cc]`` for every arm ``i``; returns ``W``."""
        if self.ca is not None:
            W -= np.matmul(self.Vs, coef[self.ca])
            return W
        for i, (Va, cc) in enumerate(zip(self.Va, self.cols)):
            if len(cc):
                W[i] -= Va @ coef[cc]
        return W


def _potrf(T: np.ndarray) -> None:
    """In-place lower Cholesky of the matrix ``T.T`` (``T`` C-contiguous, so
    ``T.T`` is column-major); raises NotPositiveDefinite."""
    L, info = _lapack.dpotrf(T.T, lower=1, clean=0, overwrite_a=1)
    if info != 0:
        raise NotPositiveDefinite(f"front not positive definite (dpotrf info {info})")
    if not np.may_share_memory(L, T):
        T.T[...] = L


def _factor_chunk(ch: _Chunk, data: np.ndarray, shift: float, HT: np.ndarray, invert=None) -> None:
    """Numeric multifrontal factorisation of the arms of a chunk (postorder
    over their fronts, all arms of the chunk at once).  A front's update
    ``F22 - L21 L21^T`` goes to its parent for the columns of arm variables;
    its hub x hub part ``- L21_H L21_H^T`` (summed over the chunk) straight into
    the hub matrix (transposed storage ``HT``), not up through the tree.
    ``invert`` (a dtype): each front's blocks go into ``ch.Linv`` / ``ch.L21``
    inverted and in that precision as soon as it is factored (:func:`_invert_front`)."""
    an, g = ch.an, ch.g
    fronts = an.fronts
    pending: Dict[int, np.ndarray] = {}
    ch.L11, ch.L21 = [], []
    for t, fr in enumerate(fronts):
        p, b, na = fr.piv.size, fr.bnd.size, fr.na
        T11 = np.zeros((g, p, p))
        v = T11.reshape(g, -1)
        v[:, fr.d11] = data[ch.S11[t]]
        v[:, np.arange(p) * (p + 1)] += shift
        T21 = np.zeros((g, p, b))
        T21.reshape(g, -1)[:, fr.d21] = data[ch.S21[t]]
        T22 = np.zeros((g, na, b)) if na else None
        for c in fr.children:
            fronts[c].add.apply(pending.pop(c), T11, T21, T22)
        # the hub x hub update: straight into the hub matrix when the front's hub
        # boundary is the whole hub in order (every arm's root front), else via W
        direct = na < b and fr.hub_add.covers(HT.shape[0])
        W = HT.T if direct else (np.zeros((b - na, b - na), order="F") if na < b else None)
        # per arm: dpotrf, dtrsm, dgemm, dsyrk in place (f2py returns its argument itself when it
        # did not copy; else the copy is written back): the loop's Python work is these four calls
        # (lapack.dpotrf / blas.* bound once; numpy has no stacked triangular solve, and its
        # stacked Cholesky is slower than these calls on every front here: notes/lmk7.md)
        potrf, trsm, gemm, syrk = _lapack.dpotrf, _blas.dtrsm, _blas.dgemm, _blas.dsyrk
        for i in range(g):
            L11 = T11[i].T
            L, info = potrf(L11, lower=1, clean=0, overwrite_a=1)
            if info != 0:
                raise NotPositiveDefinite(f"front not positive definite (dpotrf info {info})")
            if L is not L11:
                L11[...] = L
            if b:
                L21 = T21[i].T
                X = trsm(1.0, L11, L21, side=1, lower=1, trans_a=1, overwrite_b=1)
                if X is not L21:
                    L21[...] = X
                if na:
                    C = T22[i].T
                    U = gemm(-1.0, L21, L21[:na], beta=1.0, c=C, trans_b=1, overwrite_c=1)
                    if U is not C:
                        C[...] = U
                if W is not None:
                    Wn = syrk(-1.0, L21[na:], beta=1.0, c=W, lower=1, overwrite_c=1)
                    if Wn is not W:
                        W[...] = Wn
        if na and fr.parent >= 0:
            pending[t] = T22
        if W is not None and not direct:
            fr.hub_add.apply(W.T[None], None, None, HT[None])
        if invert is None:
            ch.L11.append(T11)
            ch.L21.append(T21)
        else:
            ch.Linv.append(_invert_front(T11, invert))
            ch.L21.append(T21.astype(invert))
            del T11, T21


def _invert_chunk(ch: _Chunk, dtype) -> None:
    """A factored chunk's pivot blocks inverted and its factor stored in ``dtype``
    (:meth:`MultifrontalCholesky.invert_pivots`); each front's double-precision blocks are
    freed as its inverse is made."""
    inv, l21 = [], []
    while ch.L11:
        L11, L21 = ch.L11.pop(0), ch.L21.pop(0)
        inv.append(_invert_front(L11, dtype))
        l21.append(L21.astype(dtype))
        del L11, L21
    ch.Linv, ch.L21 = inv, l21


def _invert_front(L11: np.ndarray, dtype) -> np.ndarray:
    """The inverses (in ``dtype``) of a front's stacked diagonal factor blocks (g, p, p)
    (transposed storage); ``L11`` is overwritten."""
    Li = np.empty(L11.shape, dtype=dtype)
    for i in range(L11.shape[0]):
        # the lower triangle of L11[i].T is the factor (dpotrf leaves the
        # other triangle as it was): dtrtri reads only that triangle
        T, info = _lapack.dtrtri(L11[i].T, lower=1, overwrite_c=1)
        if info != 0:
            raise NotPositiveDefinite(f"singular pivot block (dtrtri info {info})")
        Li[i] = np.tril(T)
    return Li


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenated ``arange(s, s + c)`` for every start ``s`` and count ``c``."""
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    offs = np.repeat(np.asarray(starts, dtype=np.int64) - np.concatenate([[0], np.cumsum(counts)[:-1]]),
                     counts)
    return offs + np.arange(total, dtype=np.int64)
