"""Sparse symmetric positive definite solves for the LM normal equations.

Levenberg-Marquardt (numeric.lm) solves ``(A + G G^T + mu I) h = -g`` at
every iteration, ``J^T J = A + G G^T``: ``A = J_rest^T J_rest`` sparse and
``G = J_dense^T`` the few dense rows of the Jacobian (:func:`dense_rows`: the
c_fl,norm (17) residuals, one per position, each over all ``3 |V|``
velocities of its position; kept in ``J^T J`` they alone fill a dense
``(3 |V|)^2`` block per position).  The sparsity pattern never changes within
one problem, so a solver analyses it once (fill-reducing ordering, symbolic
factorisation) and only refactors numerically afterwards.

Backends (``make_spd_solver(name)``), all measured by
``benchmarks/flex_table1.py`` and ``benchmarks/refine_scaling.py``:

- ``"multifrontal"``: numeric.multifrontal -- nested-dissection ordering of
  every position (computed once per pattern), a supernodal multifrontal
  Cholesky with LAPACK/BLAS fronts, the positions coupled only through the
  dense Schur complement of position 0's vertex positions (the *hub*), and
  ``G`` by the Woodbury identity with one step of iterative refinement.
  Needs only numpy / scipy; the default above the smallest sizes.
- ``"blockarrow"``: the block-arrow structure of the flexion problems (3.5),
  given as a :class:`BlockArrow` partition of the variables into positions.
  ``E_iso(M_0, M_k)`` (21) couples position 0 (the hub) to every other
  position; everything else (``E_flex,k``, handles) stays inside one
  position.  So ``A + mu I`` is block-arrow: diagonal blocks ``B_k``, hub
  couplings ``C_k`` (rows of block k, columns of the hub), nothing between two
  non-hub blocks.  Each ``B_k`` is factored by a dense LAPACK Cholesky (a
  loop over positions, not over faces), the variables of block k that touch
  the hub (its positions ``X_k``) ordered last, so that ``L_k^{-1} C_k`` has
  only those rows; the hub is solved through its Schur complement
  ``B_0 - sum_k C_k^T B_k^{-1} C_k``.  ``G G^T`` is added to the dense blocks.
  Fastest for the smallest meshes (16 vertices).
- ``"splu"``: scipy's SuperLU (``scipy.sparse.linalg.splu``) with the
  symmetric-mode settings (ordering ``MMD_AT_PLUS_A``, ``diag_pivot_thresh=0``,
  no equilibration), i.e. an LU without pivoting that is a Cholesky in
  disguise; ``G`` by Woodbury.
- ``"cholmod"``: CHOLMOD through scikit-sparse (supernodal Cholesky, symbolic
  analysis reused, ``A + mu I`` factored in place via ``beta``); ``G`` by
  Woodbury.  Optional: on PyPI scikit-sparse is a source tarball that needs
  SuiteSparse headers and a C compiler, so it does not install by plain
  ``pip`` on a fresh machine (and on this machine it links the reference
  BLAS: 3 s for a factorisation the multifrontal solver does in 0.3 s).
- ``"qdldl"``: the QDLDL LDL^T of OSQP (wheels on PyPI), symbolic analysis
  reused through ``Solver.update``; ``G`` by Woodbury.  Optional; slower
  than ``"multifrontal"`` at every size measured (no BLAS), so not needed.
- ``"spsolve"``: ``scipy.sparse.linalg.spsolve`` (SuperLU, general settings).
- ``"dense"``: LAPACK Cholesky of the densified matrix (``scipy.linalg.cho_factor``);
  a reference for small systems.

``"auto"`` takes ``"blockarrow"`` when the problem supplies its partition and
a position has at most :data:`BLOCKARROW_MAX_BLOCK` variables (and the dense
blocks fit :data:`BLOCKARROW_MEMORY_FRACTION` of the memory), ``"dense"``
for a problem without partition of at most that many variables, else
``"multifrontal"``.  A solver raises :class:`NotPositiveDefinite` when the
factorisation breaks down; LM then treats the step as failed and raises the
damping.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np
import scipy.linalg as sla
from scipy.linalg import blas as _blas
from scipy.linalg import lapack as _lapack
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .multifrontal import same_pattern

__all__ = ["NotPositiveDefinite", "SPDSolver", "BlockArrow", "make_spd_solver", "dense_rows",
           "available_solvers", "BLOCKARROW_MAX_BLOCK", "BLOCKARROW_MEMORY_FRACTION",
           "DENSE_ROW_MIN", "DENSE_ROW_FACTOR"]

#: Largest block (variables of one position) for which ``"auto"`` takes the
#: dense block-arrow solver, and largest problem without partition it solves
#: densely.  Measured 2026-12-14 on this 2-core machine, one factorisation +
#: solve (benchmarks/RESULTS.md "flex"): 16 vertices, order 2 (144 variables
#: per position) blockarrow 1.5 / multifrontal 2.2 ms at N = 4, 6.7 / 7.5 ms
#: at N = 20; 49 vertices of positions only (147) 3.4 / 2.8 ms; 49 vertices,
#: order 2 (441) 16.9 / 14.9 ms at N = 4, 80 / 55 ms at N = 20; 169 vertices
#: (1521) 295 / 72 ms at N = 4.
BLOCKARROW_MAX_BLOCK = 160

#: ``"auto"`` takes the block-arrow solver only while its dense blocks
#: (:meth:`BlockArrow.dense_bytes`) take at most this fraction of the
#: available memory (numeric.memory.available_memory_bytes).
BLOCKARROW_MEMORY_FRACTION = 0.25


class NotPositiveDefinite(ArithmeticError):
    """The matrix given to an SPD solver is not (numerically) positive definite."""


class SPDSolver:
    """Solve ``(A + G G^T + shift I) x = b`` for sparse symmetric ``A`` (CSR or
    CSC) and an optional low-rank ``G`` (n, r) (the dense Jacobian rows,
    :func:`dense_rows`).

    Call ``solver(A, shift, b, lowrank=G)``; the first call fixes the sparsity
    pattern that later calls must share (the pattern of ``J^T J`` of one
    problem).  Backends implement :meth:`factor_solve` (``A + shift I`` only);
    the low-rank term is then handled by the Woodbury identity on top of that
    factorisation (``r`` extra right-hand sides, one step of iterative
    refinement against the whole matrix), or, for backends that hold dense
    blocks anyway (``lowrank_dense = True``), added to ``A`` explicitly.
    """

    name = "abstract"
    lowrank_dense = False

    def factor_solve(self, A: sp.spmatrix, shift: float, B: np.ndarray) -> np.ndarray:
        """Factor ``A + shift I`` and solve for ``B`` (n,) or (n, k)."""
        raise NotImplementedError

    def __call__(self, A: sp.spmatrix, shift: float, b: np.ndarray, lowrank=None) -> np.ndarray:
        if lowrank is None or lowrank.shape[1] == 0:
            return self.factor_solve(A, shift, b)
        if self.lowrank_dense:
            Gs = sp.csr_matrix(lowrank)
            return self.factor_solve((A + Gs @ Gs.T).tocsr(), shift, b)
        return _woodbury(self, A, shift, np.asarray(b, dtype=np.float64), lowrank)


def _woodbury(solver, A, shift, b, lowrank, refine: int = 1):
    """``(A + shift I + G G^T)^{-1} b`` by the Woodbury identity on one
    factorisation of ``A + shift I`` (``solver.factor_solve`` with the extra
    right-hand sides ``G``, then ``solver.solve_again``)."""
    G = lowrank.toarray() if sp.issparse(lowrank) else np.asarray(lowrank, dtype=np.float64)
    vec = b.ndim == 1
    B = b.reshape(b.shape[0], -1)
    k = B.shape[1]
    W = solver.factor_solve(A, shift, np.hstack([B, G]))
    Y, Z = W[:, :k], W[:, k:]
    C = np.eye(G.shape[1]) + G.T @ Z
    try:
        LC = sla.cho_factor(0.5 * (C + C.T), lower=True, check_finite=False)
    except np.linalg.LinAlgError as exc:
        raise NotPositiveDefinite(f"Woodbury capacitance not positive definite: {exc}") from None

    def wood(Yv):
        return Yv - Z @ sla.cho_solve(LC, G.T @ Yv, check_finite=False)
    X = wood(Y)
    for _ in range(refine):
        R = B - (A @ X + shift * X + G @ (G.T @ X))
        X = X + wood(solver.solve_again(R))
    X = _check(X)
    return X.ravel() if vec else X


def _with_shift(A: sp.spmatrix, shift: float) -> sp.csc_matrix:
    n = A.shape[0]
    return (A + shift * sp.identity(n, format="csc", dtype=A.dtype)).tocsc()


def _check(x: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(x)):
        raise NotPositiveDefinite("solution has NaN or inf")
    return x


class _SuperLUSymmetric(SPDSolver):
    name = "splu"

    def factor_solve(self, A, shift, b):
        M = _with_shift(A, shift)
        try:
            lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True, "Equil": False})
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise NotPositiveDefinite(str(exc)) from None
        d = lu.U.diagonal()
        if np.any(d <= 0):  # no pivoting: U's diagonal is D of LDL^T
            raise NotPositiveDefinite("non-positive pivot")
        self._lu = lu
        return _check(lu.solve(b))

    def solve_again(self, b):
        return self._lu.solve(b)


class _SpSolve(SPDSolver):
    name = "spsolve"
    lowrank_dense = True

    def factor_solve(self, A, shift, b):
        M = _with_shift(A, shift)
        with np.errstate(all="ignore"):
            x = spla.spsolve(M, b)
        return _check(np.asarray(x))


class _Dense(SPDSolver):
    name = "dense"
    lowrank_dense = True

    def factor_solve(self, A, shift, b):
        M = A.toarray()
        M[np.diag_indices_from(M)] += shift
        try:
            c = sla.cho_factor(M, lower=True, check_finite=False)
        except np.linalg.LinAlgError as exc:
            raise NotPositiveDefinite(str(exc)) from None
        return _check(sla.cho_solve(c, b, check_finite=False))


class _Cholmod(SPDSolver):
    name = "cholmod"

    def __init__(self):
        from sksparse import cholmod  # noqa: F401  (ImportError if unavailable)
        self._cholmod = cholmod
        self._factor = None

    def factor_solve(self, A, shift, b):
        A = sp.csc_matrix(A)
        try:
            if self._factor is None:
                self._factor = self._cholmod.analyze(A, mode="supernodal")
            self._factor.cholesky_inplace(A, beta=shift)
        except self._cholmod.CholmodNotPositiveDefiniteError as exc:
            raise NotPositiveDefinite(str(exc)) from None
        return _check(self._factor(b))

    def solve_again(self, b):
        return self._factor(b)


class _QDLDL(SPDSolver):
    name = "qdldl"

    def __init__(self):
        import qdldl  # noqa: F401  (ImportError if unavailable)
        self._qdldl = qdldl
        self._solver = None
        self._n = None

    def factor_solve(self, A, shift, b):
        M = sp.triu(_with_shift(A, shift), format="csc")
        try:
            if self._solver is None:
                self._solver = self._qdldl.Solver(M)
            else:
                self._solver.update(M)
        except ValueError as exc:
            raise NotPositiveDefinite(str(exc)) from None
        return _check(self.solve_again(b))

    def solve_again(self, b):
        b = np.asarray(b, dtype=np.float64)
        if b.ndim == 1:
            return self._solver.solve(b)
        return np.column_stack([self._solver.solve(np.ascontiguousarray(b[:, j])) for j in range(b.shape[1])])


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

    @property
    def n(self) -> int:
        return int(sum(b.size for b in self.blocks))

    @property
    def largest(self) -> int:
        return int(max((b.size for b in self.blocks), default=0))

    def dense_bytes(self) -> int:
        """Bytes of the dense blocks the block-arrow solver holds: every block
        ``m_k x m_k`` and its hub coupling ``c_k x c_0`` (``coupled``: the
        number of variables of each block that share a residual with the
        other side; without it the block sizes, an upper bound)."""
        m = [b.size for b in self.blocks]
        c = list(self.coupled) if self.coupled is not None else m
        return int(8 * (sum(x * x for x in m) + sum(ck * c[0] for ck in c[1:])))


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
        blk = np.full(n, -1, dtype=np.int64)
        for k, b in enumerate(st.blocks):
            blk[b] = k
        if np.any(blk < 0):
            raise ValueError("block-arrow partition misses some variables (or repeats some)")
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
        cols = A.indices.astype(np.int64)
        br, bc = blk[rows], blk[cols]
        off = (br != bc)
        if np.any(off & (br != 0) & (bc != 0)):
            raise ValueError("matrix couples two non-hub blocks: not block-arrow")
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
        self._key = (A.indptr.copy(), A.indices.copy())

    def _same_pattern(self, A) -> bool:
        return same_pattern(self._key, A)

    def factor_solve(self, A, shift, b):
        A = sp.csr_matrix(A)       # any index order: the analysis maps entries as they come
        if not self._same_pattern(A):
            self._analyse(A)
        m, hr = self._m, self._n_hub_rows
        m0 = int(m[0])
        # B_k row-major in buf; a symmetric row-major block is its own
        # column-major transpose, so LAPACK works on buf in place (no copies).
        buf = np.zeros(int(self._boff[-1]))
        buf[self._diag_pos] = A.data[self._diag_sel]
        cbuf = np.zeros(int(self._coff[-1]))
        cbuf[self._cpl_pos] = A.data[self._cpl_sel]
        b = np.asarray(b, dtype=np.float64)
        h = np.empty_like(b)
        S = buf[:m0 * m0].reshape(m0, m0).T           # column-major view
        S[np.diag_indices(m0)] += shift
        rhs0 = b[self._order[0]].copy()
        hc = self._hub_cpl
        nc = hc.size
        factors, WTs, ys = [], [], []
        for k in range(1, len(m)):
            mk, hk = int(m[k]), int(hr[k])
            Bk = buf[self._boff[k]:self._boff[k + 1]].reshape(mk, mk).T
            Bk[np.diag_indices(mk)] += shift
            U = _cholesky_upper(Bk)                    # B_k = U^T U
            y = _trtrs(U, b[self._order[k]], trans=1)  # U^T y = b_k
            WT = None
            if hk:
                # W = U_XX^{-T} C_k, computed as W^T = C_k^T U_XX^{-1} (column-major C_k^T)
                Ck_T = cbuf[self._coff[k]:self._coff[k + 1]].reshape(hk, nc).T
                UX = np.asfortranarray(U[mk - hk:, mk - hk:])
                WT = _blas.dtrsm(1.0, UX, Ck_T, side=1, lower=0, trans_a=0, overwrite_b=1)
                WTs.append(WT)
                ys.append(y[mk - hk:])
            factors.append((U, y, WT))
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
        for k, (U, y, WT) in zip(range(1, len(m)), factors):
            if WT is not None:
                y[int(m[k]) - int(hr[k]):] -= WT.T @ h0[hc]
            h[self._order[k]] = _trtrs(U, y, trans=0)
        return _check(h)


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


_BACKENDS: Dict[str, Callable[[], SPDSolver]] = {
    "splu": _SuperLUSymmetric,
    "spsolve": _SpSolve,
    "dense": _Dense,
    "cholmod": _Cholmod,
    "qdldl": _QDLDL,
}


def available_solvers() -> List[str]:
    """Names of the backends that import on this machine."""
    out = []
    for name, make in _BACKENDS.items():
        try:
            make()
        except ImportError:
            continue
        out.append(name)
    return out


class _Multifrontal(SPDSolver):
    """numeric.multifrontal: nested-dissection multifrontal arms, dense hub, Woodbury."""

    name = "multifrontal"

    def __init__(self, structure: Optional[BlockArrow] = None):
        from .multifrontal import MultifrontalCholesky
        self._mf = MultifrontalCholesky(None if structure is None else structure.blocks)

    def factor_solve(self, A, shift, b):
        return self._mf(A, shift, b)

    def __call__(self, A, shift, b, lowrank=None):
        return self._mf(A, shift, b, lowrank=lowrank)


_BACKENDS["multifrontal"] = _Multifrontal


class _AutoUnstructured(SPDSolver):
    """``"auto"`` without a partition: dense LAPACK up to BLOCKARROW_MAX_BLOCK
    variables, else the multifrontal solver (one arm), decided on the first call."""

    name = "auto"

    def __init__(self):
        self._impl = None

    def __call__(self, A, shift, b, lowrank=None):
        if self._impl is None:
            self._impl = _Dense() if A.shape[0] <= BLOCKARROW_MAX_BLOCK else _Multifrontal(None)
            self.name = self._impl.name
        return self._impl(A, shift, b, lowrank=lowrank)


def dense_rows(J: sp.spmatrix) -> np.ndarray:
    """Rows of the Jacobian ``J`` treated as low rank (sorted int64 indices):
    those with more than ``max(DENSE_ROW_MIN, DENSE_ROW_FACTOR x median)``
    nonzeros -- in the problems of (21) the c_fl,norm (17) residuals, one per
    position, each over all ``3 |V|`` velocities of its position.  numeric.lm
    passes them to the solver as ``G = J_dense^T``
    (``J^T J = J_rest^T J_rest + G G^T``)."""
    J = sp.csr_matrix(J)
    nnz = np.diff(J.indptr)
    if nnz.size == 0:
        return np.zeros(0, dtype=np.int64)
    lim = max(DENSE_ROW_MIN, DENSE_ROW_FACTOR * float(np.median(nnz)))
    return np.flatnonzero(nnz > lim).astype(np.int64)


#: A Jacobian row is dense (:func:`dense_rows`) above this many nonzeros ...
DENSE_ROW_MIN = 32
#: ... and above this multiple of the median row (the rows of (10), (15) have
#: 12-18 nonzeros; c_fl,norm (17) has 3 |V|, 108 at 36 vertices).
DENSE_ROW_FACTOR = 4.0


def make_spd_solver(name: str = "auto", structure: Optional[BlockArrow] = None) -> SPDSolver:
    """A fresh solver (it keeps the symbolic analysis of one problem).

    ``name``: one of ``"auto"``, ``"multifrontal"``, ``"blockarrow"``,
    ``"splu"``, ``"cholmod"``, ``"qdldl"``, ``"spsolve"``, ``"dense"``.
    ``structure``: the problem's block-arrow partition (required by
    ``"blockarrow"``, used by ``"multifrontal"`` and ``"auto"``).  ``"auto"``
    takes ``"blockarrow"`` for sequence problems whose largest block has at
    most :data:`BLOCKARROW_MAX_BLOCK` variables (and whose dense blocks fit
    :data:`BLOCKARROW_MEMORY_FRACTION` of the memory), else ``"multifrontal"``
    (measured, benchmarks/RESULTS.md "flex" and "refine-scaling").  An
    explicitly named backend that does not import raises ``ImportError``.
    """
    if name == "blockarrow":
        if structure is None:
            raise ValueError("linear solver 'blockarrow' needs the problem's BlockArrow partition")
        return _BlockArrowSolver(structure)
    if name == "multifrontal":
        return _Multifrontal(structure)
    if name == "auto":
        if structure is not None and structure.largest <= BLOCKARROW_MAX_BLOCK:
            from .memory import available_memory_bytes
            if structure.dense_bytes() <= BLOCKARROW_MEMORY_FRACTION * available_memory_bytes():
                return _BlockArrowSolver(structure)
        return _Multifrontal(structure) if structure is not None else _AutoUnstructured()
    if name not in _BACKENDS:
        raise ValueError(f"unknown linear solver {name!r}; choose from "
                         f"{['auto', 'blockarrow', *_BACKENDS]}")
    return _BACKENDS[name]()
