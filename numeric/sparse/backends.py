"""Library backends of the sparse SPD solve (numeric.sparse.linsolve):
SuperLU in symmetric mode, SuperLU general (``spsolve``), dense LAPACK,
CHOLMOD (scikit-sparse, optional), MKL PARDISO (pypardiso, optional) and
QDLDL (optional).  What each is and how
it measured: numeric.sparse.linsolve's module docstring and
benchmarks/RESULTS.md "flex".
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .base import NotPositiveDefinite, SPDSolver, check_finite, with_shift

__all__ = ["LIBRARY_BACKENDS"]


class _SuperLUSymmetric(SPDSolver):
    name = "splu"

    def factor_solve(self, A, shift, b):
        M = with_shift(A, shift)
        try:
            lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True, "Equil": False})
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise NotPositiveDefinite(str(exc)) from None
        d = lu.U.diagonal()
        if np.any(d <= 0):  # no pivoting: U's diagonal is D of LDL^T
            raise NotPositiveDefinite("non-positive pivot")
        self._lu = lu
        return check_finite(lu.solve(b))

    def solve_again(self, b):
        return self._lu.solve(b)


class _SpSolve(SPDSolver):
    name = "spsolve"
    lowrank_dense = True

    def factor_solve(self, A, shift, b):
        M = with_shift(A, shift)
        with np.errstate(all="ignore"):
            x = spla.spsolve(M, b)
        return check_finite(np.asarray(x))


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
        return check_finite(sla.cho_solve(c, b, check_finite=False))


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
        return check_finite(self._factor(b))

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
        M = sp.triu(with_shift(A, shift), format="csc")
        try:
            if self._solver is None:
                self._solver = self._qdldl.Solver(M)
            else:
                self._solver.update(M)
        except ValueError as exc:
            raise NotPositiveDefinite(str(exc)) from None
        return check_finite(self.solve_again(b))

    def solve_again(self, b):
        b = np.asarray(b, dtype=np.float64)
        if b.ndim == 1:
            return self._solver.solve(b)
        return np.column_stack([self._solver.solve(np.ascontiguousarray(b[:, j])) for j in range(b.shape[1])])


class _Pardiso(SPDSolver):
    """MKL PARDISO (through pypardiso's ctypes wrapper, MKL from pip wheels) as a
    real SPD solver (``mtype = 2``: supernodal Cholesky, METIS ordering): the
    upper triangle of ``A + shift I`` in CSR, the symbolic analysis (phase 11)
    once per pattern, then numeric factorisation (22) and solves (33).  A
    non-positive pivot (PARDISO error -4) is :class:`NotPositiveDefinite`.
    Threads: MKL's (``MKL_NUM_THREADS``)."""

    name = "pardiso"

    def __init__(self):
        import pypardiso  # noqa: F401  (ImportError if unavailable)
        self._ps = pypardiso.PyPardisoSolver(mtype=2)
        self._err = pypardiso.pardiso_wrapper.PyPardisoError
        self._key = None
        self._M = None

    def _call(self, phase, M, b):
        self._ps.set_phase(phase)
        try:
            return self._ps._call_pardiso(M, np.asfortranarray(b))
        except self._err as exc:
            raise NotPositiveDefinite(f"PARDISO error {exc}") from None

    def factor_solve(self, A, shift, b):
        M = sp.triu(with_shift(A, shift), format="csr")
        M.sort_indices()
        self._ps.set_iparm(12, 0)
        key = (M.indptr.copy(), M.indices.copy())
        b = np.asarray(b, dtype=np.float64)
        if self._key is None or not (np.array_equal(key[0], self._key[0])
                                     and np.array_equal(key[1], self._key[1])):
            self._call(11, M, np.zeros((M.shape[0], 1)))
            self._key = key
        self._call(22, M, np.zeros((M.shape[0], 1)))
        self._M = M
        return check_finite(self.solve_again(b))

    def solve_again(self, b):
        b = np.asarray(b, dtype=np.float64)
        x = self._call(33, self._M, b.reshape(b.shape[0], -1))
        return x.reshape(b.shape)


#: The library backends by name (numeric.sparse.linsolve.make_spd_solver).
LIBRARY_BACKENDS = {
    "splu": _SuperLUSymmetric,
    "spsolve": _SpSolve,
    "dense": _Dense,
    "cholmod": _Cholmod,
    "qdldl": _QDLDL,
    "pardiso": _Pardiso,
}
