"""Inexact LM steps: preconditioned conjugate gradients on the normal equations.

Solves ``(J^T J + shift I) h = b`` approximately (a truncated Newton /
Levenberg-Marquardt step, Steihaug 1983; Nocedal & Wright 2006, 7.1) for the
block-arrow problems of 3.5 and 4.2, where ``E_iso(M_0, M_k)`` of (21) couples
position 0 to every other position and nothing else couples two positions.

Why: the direct factorisation of that structure (numeric.sparse.multifrontal)
fills the dense Schur complement of position 0's vertex positions (the hub,
``3 |V|`` variables): at 2401 vertices, N = 20, 1270 GFlop and 4.7 GiB per
iteration (notes/perf.md).  Without the coupling the positions are
independent sparse systems whose Cholesky factors stay small.  So:

- *preconditioner*: block Jacobi -- the diagonal blocks ``A_kk = J_k^T J_k``
  of ``J^T J`` (every position's own variables, position 0's included),
  ``+ shift I``, factored by the multifrontal Cholesky with one symbolic
  analysis shared by the positions (numeric.sparse.multifrontal, an empty
  hub), its pivot blocks inverted so that a solve is one batched product per
  front over all positions; the dense rows of c_fl,norm (17) live inside one position each, so
  ``G G^T`` is block diagonal too and enters by the Woodbury identity;
- *products*: matrix-free, ``(J^T J + shift I) v = J^T (J v) + shift v``
  with the Jacobian itself (``J^T J`` is never formed off its diagonal
  blocks);
- *stopping*: relative residual ``||b - M h|| <= rtol ||b||`` or
  ``max_iterations`` CG iterations, whichever comes first.

PCG started at ``h = 0`` keeps the Galerkin property ``h^T (J^T J + shift I)
h = h^T b`` at every iterate, so LM's predicted decrease ``L(0) - L(h) =
h^T (shift h - g) / 2`` (Madsen et al. 2004, (3.16); ``b = -g``) is exact
for the truncated step as well: the gain ratio and the acceptance test of
numeric.lm stay those of Algorithm 3.16, unchanged.  A step that is too
inexact only shows as a smaller gain ratio.

The backend is ``"pcg"`` of numeric.sparse.linsolve.make_spd_solver; LM
hands it the Jacobian through :meth:`BlockJacobiPCG.normal_equations`.
Given a full matrix instead (the :class:`numeric.sparse.base.SPDSolver`
call), it takes products with that matrix (and ``G``) and its diagonal
blocks as the preconditioner: the same iteration, for tests and benchmarks.
Measured against the direct solvers in benchmarks/sparse_solvers.py and
benchmarks/inexact_lm.py (notes/perf3.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp

from .base import NotPositiveDefinite, SPDSolver, block_arrow_labels, capacitance_factor, \
    capacitance_solve, check_finite
from .blockarrow import BlockArrow
from .multifrontal import MultifrontalCholesky

__all__ = ["PCGOptions", "BlockJacobiPCG", "PCG_RTOL", "PCG_MAX_ITERATIONS"]

#: Relative residual at which the CG iteration of one LM step stops
#: (measured on the refine-scaling systems, notes/perf3.md).
PCG_RTOL = 1e-3

#: Cap of CG iterations per LM step (notes/perf3.md).
PCG_MAX_ITERATIONS = 40


@dataclass(frozen=True)
class PCGOptions:
    """rtol : stop at ``||b - M h|| <= rtol ||b||``; max_iterations : CG cap."""

    rtol: float = PCG_RTOL
    max_iterations: int = PCG_MAX_ITERATIONS


@dataclass
class PCGStats:
    """What the last call did: CG iterations, relative residual reached."""

    iterations: int = 0
    relative_residual: float = float("nan")
    total_iterations: int = 0
    calls: int = 0


class BlockJacobiPCG(SPDSolver):
    """PCG with a block-Jacobi (per-position sparse Cholesky) preconditioner
    (module docstring).  ``structure``: the problem's block-arrow partition."""

    name = "pcg"

    def __init__(self, structure: BlockArrow, options: PCGOptions = PCGOptions()):
        if not isinstance(structure, BlockArrow):
            raise ValueError("the PCG solver needs the problem's BlockArrow partition")
        self.structure = structure
        self.options = options
        self.stats = PCGStats()
        self._mf = MultifrontalCholesky(structure.blocks)
        self._key = None            # pattern of the full matrix the mask below was made for
        self._mask = None           # entries of that pattern inside a diagonal block
        self._bd_key = None         # (indptr, indices) of the block-diagonal part
        self._J = self._JT = None   # matrix-free products (normal_equations)
        self._A_bd = None

    # -- the block-diagonal part of a pattern ------------------------------------
    def _block_diagonal(self, A: sp.csr_matrix) -> sp.csr_matrix:
        """The entries of CSR ``A`` inside the partition's diagonal blocks (a
        cached mask per sparsity pattern)."""
        if not (self._key is not None and self._key[0].size == A.indptr.size
                and self._key[1].size == A.indices.size and np.array_equal(self._key[0], A.indptr)
                and np.array_equal(self._key[1], A.indices)):
            n = A.shape[0]
            rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
            _, _, _, off = block_arrow_labels(self.structure.blocks, n, rows, A.indices.astype(np.int64))
            self._mask = np.flatnonzero(~off)
            counts = np.bincount(rows[self._mask], minlength=n)
            indptr = np.zeros(n + 1, dtype=A.indptr.dtype)
            np.cumsum(counts, out=indptr[1:])
            self._bd_key = (indptr, A.indices[self._mask])
            self._key = (A.indptr.copy(), A.indices.copy())
        ip, ix = self._bd_key
        return sp.csr_matrix((A.data[self._mask], ix, ip), shape=A.shape, copy=False)

    def normal_equations(self, r: np.ndarray, J: sp.spmatrix, dense: np.ndarray):
        """LM's linearisation for this backend: ``(A_bd, G, g)`` with ``A_bd``
        the diagonal blocks of ``J_rest^T J_rest``, ``G = J_dense^T`` (CSC or
        None) and ``g = J^T r``; the Jacobian is kept for the products."""
        J = sp.csr_matrix(J)
        keep = np.ones(J.shape[0], dtype=bool)
        keep[dense] = False
        Js = J[keep] if dense.size else J
        JsT = Js.T.tocsr()
        A_bd = self._block_diagonal((JsT @ Js).tocsr())
        del JsT, Js
        self._J, self._JT = J, J.T.tocsr()
        self._A_bd = A_bd
        G = J[dense].T.tocsc() if dense.size else None
        return A_bd, G, self._JT @ r

    # -- the solve ---------------------------------------------------------------
    def __call__(self, A, shift: float, b: np.ndarray, lowrank=None) -> np.ndarray:
        b = np.asarray(b, dtype=np.float64)
        if b.ndim != 1:
            return np.column_stack([self(A, shift, b[:, j], lowrank) for j in range(b.shape[1])])
        if self._A_bd is not None and A is self._A_bd:
            J, JT = self._J, self._JT

            def apply(v):
                return JT @ (J @ v) + shift * v
            A_bd = A
        else:
            A = sp.csr_matrix(A)
            Gl = None if lowrank is None else sp.csc_matrix(lowrank)
            GlT = None if Gl is None else Gl.T.tocsr()

            def apply(v):
                out = A @ v + shift * v
                return out if Gl is None else out + Gl @ (GlT @ v)
            A_bd = self._block_diagonal(A)
        precond = self._preconditioner(A_bd, shift, lowrank)
        h = _pcg(apply, precond, b, self.options, self.stats)
        return check_finite(h)

    def _preconditioner(self, A_bd, shift: float, lowrank):
        """``v -> (A_bd + G G^T + shift I)^{-1} v`` (one factorisation, its pivot
        blocks inverted for batched solves, Woodbury for ``G``)."""
        mf = self._mf
        mf.factor(A_bd, shift)
        mf.invert_pivots()
        if lowrank is None or lowrank.shape[1] == 0:
            return mf.solve_inverted
        G = lowrank.toarray() if sp.issparse(lowrank) else np.asarray(lowrank, dtype=np.float64)
        Z = mf.solve_inverted(G)
        LC = capacitance_factor(np.eye(G.shape[1]) + G.T @ Z)

        def precond(v):
            y = mf.solve_inverted(v)
            return y - Z @ capacitance_solve(LC, G.T @ y)
        return precond


def _pcg(apply, precond, b: np.ndarray, options: PCGOptions, stats: PCGStats) -> np.ndarray:
    """Preconditioned CG from ``h = 0`` for ``M h = b`` (``apply`` = M, SPD;
    ``precond`` ~ M^{-1}); raises NotPositiveDefinite on a non-positive
    curvature ``p^T M p`` (M not positive definite in floating point)."""
    h = np.zeros_like(b)
    res = b.copy()
    nb = float(np.linalg.norm(b))
    stats.calls += 1
    if nb == 0.0:
        stats.iterations, stats.relative_residual = 0, 0.0
        return h
    z = precond(res)
    p = z.copy()
    rz = float(res @ z)
    k, rel = 0, 1.0
    while k < int(options.max_iterations):
        k += 1
        q = apply(p)
        curv = float(p @ q)
        if not (curv > 0.0 and np.isfinite(curv)):
            raise NotPositiveDefinite(f"CG: curvature p^T M p = {curv:.3e} at iteration {k}")
        alpha = rz / curv
        h += alpha * p
        res -= alpha * q
        rel = float(np.linalg.norm(res)) / nb
        if rel <= options.rtol:
            break
        z = precond(res)
        rz_new = float(res @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    stats.iterations, stats.relative_residual = k, rel
    stats.total_iterations += k
    return h
