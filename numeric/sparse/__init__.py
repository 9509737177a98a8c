"""The sparse linear algebra of the numeric half: the LM normal equations and LSQR.

Modules (one job each):

- ``base``: what every solver shares -- :class:`NotPositiveDefinite`,
  ``same_pattern``, the block-arrow partition check, the Woodbury update for
  the dense Jacobian rows, the :class:`SPDSolver` interface;
- ``linsolve``: :func:`make_spd_solver` (the backends by name and the
  ``"auto"`` rule), :func:`dense_rows`;
- ``blockarrow``: the dense block-arrow Cholesky and its :class:`BlockArrow`
  partition (paper 3.5: E_iso(M_0, M_k) couples position 0 to every other);
- ``multifrontal``, ``fronts`` and ``ordering``: the supernodal multifrontal
  Cholesky (numeric factorisation and solves; the symbolic analysis of an
  arm; nested dissection), the default above the smallest sizes;
- ``backends``: the library backends (SuperLU, CHOLMOD, QDLDL, dense LAPACK);
- ``pcg``: inexact LM steps, block-Jacobi preconditioned CG with matrix-free
  ``J^T J`` products (the backend ``"pcg"``);
- ``lsqr``: :func:`lsqr_batch`, LSQR on many independent systems at once.

No module of the package imports the package itself, nor anything of numeric
but numeric.meminfo (the free memory for the ``"auto"`` rule).
"""
from .base import NotPositiveDefinite, SPDSolver
from .blockarrow import BlockArrow
from .linsolve import available_solvers, dense_rows, make_spd_solver
from .lsqr import lsqr_batch
from .multifrontal import MultifrontalCholesky, factor_statistics

__all__ = ["NotPositiveDefinite", "SPDSolver", "BlockArrow", "make_spd_solver", "dense_rows",
           "available_solvers", "lsqr_batch", "MultifrontalCholesky", "factor_statistics"]
