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

- ``"multifrontal"``: numeric.sparse.multifrontal -- nested-dissection ordering of
  every position (computed once per pattern), a supernodal multifrontal
  Cholesky with LAPACK/BLAS fronts, the positions coupled only through the
  dense Schur complement of position 0's vertex positions (the *hub*), and
  ``G`` by the Woodbury identity with one step of iterative refinement.
  Needs only numpy / scipy; the default above the smallest sizes.
- ``"blockarrow"``: numeric.sparse.blockarrow -- dense LAPACK Cholesky of
  every position's block and the hub's Schur complement, for the block-arrow
  structure of the flexion problems (3.5) given as a :class:`BlockArrow`
  partition of the variables into positions.  Fastest for the smallest meshes
  (16 vertices).
- ``"pcg"``: numeric.sparse.pcg -- an *inexact* step: preconditioned CG on
  the normal equations, block-Jacobi preconditioner (every position's own
  block factored by the multifrontal Cholesky, no hub), matrix-free ``J^T J``
  products, stopped at a relative residual (``LMOptions.pcg``).  Never forms
  the dense hub; for the large refined systems (measured in
  benchmarks/inexact_lm.py, notes/perf3.md).
The library backends (numeric.sparse.backends):

- ``"splu"``: scipy's SuperLU (``scipy.sparse.linalg.splu``) with the
  symmetric-mode settings (ordering ``MMD_AT_PLUS_A``, ``diag_pivot_thresh=0``,
  no equilibration), i.e. an LU without pivoting that is a Cholesky in
  disguise; ``G`` by Woodbury.
- ``"cholmod"``: CHOLMOD through scikit-sparse (supernodal Cholesky, symbolic
  analysis reused, ``A + mu I`` factored in place via ``beta``); ``G`` by
  Woodbury.  Optional: on PyPI scikit-sparse is a source tarball that needs
  SuiteSparse headers and a C compiler, so it does not install by plain
  ``pip`` on a fresh machine.  Linked to OpenBLAS (Debian's
  libopenblas0-pthread as the libblas.so.3 alternative) it refactors the
  625-vertex refined system (benchmarks/sparse_solvers.py) in 2.9 s CPU
  against the multifrontal solver's 2.3 s (with the reference BLAS: 220 s).
- ``"pardiso"``: MKL PARDISO through pypardiso (MKL from pip wheels, real SPD
  mode, METIS ordering, analysis once per pattern); ``G`` by Woodbury.
  Optional (extra ``sparse``); 7.5 s CPU on the 625-vertex system, 1 thread.
- ``"qdldl"``: the QDLDL LDL^T of OSQP (wheels on PyPI), symbolic analysis
  reused through ``Solver.update``; ``G`` by Woodbury.  Optional; slower
  than ``"multifrontal"`` at every size measured (no BLAS), so not needed.
- ``"spsolve"``: ``scipy.sparse.linalg.spsolve`` (SuperLU, general settings).
- ``"dense"``: LAPACK Cholesky of the densified matrix (``scipy.linalg.cho_factor``);
  a reference for small systems.

``"auto"`` takes ``"pcg"`` when the partition's hub has at least
:data:`PCG_MIN_HUB` coupled variables, else ``"blockarrow"`` when the problem supplies its partition and
a position has at most :data:`BLOCKARROW_MAX_BLOCK` variables (and the dense
blocks fit :data:`BLOCKARROW_MEMORY_FRACTION` of the memory, and not most of a
block's variables are coupled to the hub: :data:`BLOCKARROW_MAX_COUPLED_FRACTION`), ``"dense"``
for a problem without partition of at most that many variables, else
``"multifrontal"`` (:func:`auto_backend`).  A solver raises
:class:`numeric.sparse.base.NotPositiveDefinite` when the
factorisation breaks down; LM then treats the step as failed and raises the
damping.
"""
from __future__ import annotations

from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
import scipy.sparse as sp

from ..meminfo import available_memory_bytes
from .backends import LIBRARY_BACKENDS, _Dense
from .base import SPDSolver
from .blockarrow import BlockArrow, _BlockArrowSolver
from .multifrontal import MultifrontalCholesky
from .pcg import BlockJacobiPCG, PCGOptions

__all__ = ["make_spd_solver", "dense_rows", "available_solvers", "auto_backend", "PCG_MIN_HUB",
           "BLOCKARROW_MAX_BLOCK", "BLOCKARROW_MAX_COUPLED", "BLOCKARROW_MAX_COUPLED_FRACTION",
           "BLOCKARROW_MEMORY_FRACTION", "DENSE_ROW_MIN", "DENSE_ROW_FACTOR"]

#: Largest block (variables of one position) for which ``"auto"`` takes the
#: dense block-arrow solver, and largest problem without partition it solves
#: densely.  Measured 2026-12-14 on this 2-core machine, one factorisation +
#: solve (benchmarks/RESULTS.md "flex"): 16 vertices, order 2 (144 variables
#: per position) blockarrow 1.5 / multifrontal 2.2 ms at N = 4, 6.7 / 7.5 ms
#: at N = 20; 49 vertices of positions only (147) 3.4 / 2.8 ms; 49 vertices,
#: order 2 (441) 16.9 / 14.9 ms at N = 4, 80 / 55 ms at N = 20; 169 vertices
#: (1521) 295 / 72 ms at N = 4.
BLOCKARROW_MAX_BLOCK = 160

#: ... but not when more than this fraction of a block's variables is coupled to the hub and the
#: blocks have at least :data:`BLOCKARROW_MAX_COUPLED` coupled variables in all: the positions stage
#: (E_iso alone, order 0: every variable of a position is a vertex position of (21), coupled to
#: M_0), where the block-arrow's dense per-position Schur updates cost more than the multifrontal's
#: sparse arms.  Measured (kern6, 2026-12-17, load 10, one factorisation + solve, CPU ms,
#: blockarrow / multifrontal, random skew grids; notes/kern6.md): order 0 at 25 / 36 / 40 / 49
#: vertices, N = 20: 2.56 / 1.83, 5.24 / 3.67, 5.99 / 6.21, 10.30 / 6.56; N = 4: 0.45 / 0.45
#: (300 coupled), 0.85 / 0.77 (432), 1.01 / 1.03 (480), 2.50 / 1.97 (588); whereas with
#: derivatives the block-arrow's case stays (order 1 at 25 vertices, 75 of 150 coupled, N = 4:
#: 1.58 / 1.99; order 2 at 16 vertices, 48 of 144 coupled: the figures above).
BLOCKARROW_MAX_COUPLED_FRACTION = 0.5
BLOCKARROW_MAX_COUPLED = 512

#: ``"auto"`` takes the block-arrow solver only while its dense blocks
#: (:meth:`BlockArrow.dense_bytes`) take at most this fraction of the
#: available memory (numeric.meminfo.available_memory_bytes).
BLOCKARROW_MEMORY_FRACTION = 0.25


#: ``"auto"`` takes the inexact ``"pcg"`` step (numeric.sparse.pcg) when the
#: hub -- the variables of position 0 coupled to other positions, whose dense
#: Schur complement the direct solvers form -- has at least this many
#: variables (3 |V|).  Measured (benchmarks/inexact_lm.py, notes/perf3.md):
#: the joint LM stage at 625 vertices (hub 1875) is as fast or faster direct,
#: at 2401 vertices (hub 7203) the direct factorisation costs 43 s and 4.7 GiB
#: per iteration (the hub's fill), the PCG step a fraction of that.
PCG_MIN_HUB = 4000


def auto_backend(largest_block: int, dense_bytes: int, available: Optional[int] = None,
                 hub: int = 0, coupled: Tuple[int, ...] = (), sizes: Tuple[int, ...] = ()) -> str:
    """The backend ``"auto"`` takes for a sequence problem whose largest
    position block has ``largest_block`` variables and whose dense block-arrow
    blocks take ``dense_bytes``: ``"blockarrow"`` while the block has at most
    :data:`BLOCKARROW_MAX_BLOCK` variables and the blocks fit
    :data:`BLOCKARROW_MEMORY_FRACTION` of ``available`` bytes (default
    MemAvailable, read only when needed), else ``"multifrontal"``.  The one
    rule: make_spd_solver and numeric.memory's estimate both ask it.  With
    ``hub`` (coupled variables of the hub block) at least :data:`PCG_MIN_HUB`:
    ``"pcg"`` (numeric.memory, which does not pass ``hub``, keeps estimating
    the direct path: an upper bound of the inexact one's memory).  With ``coupled`` and ``sizes``
    (per block: variables coupled to another block, variables; numeric.sparse.blockarrow.BlockArrow)
    ``"multifrontal"`` also when a block has more than :data:`BLOCKARROW_MAX_COUPLED_FRACTION` of
    its variables coupled and all blocks at least :data:`BLOCKARROW_MAX_COUPLED` coupled variables."""
    if hub >= PCG_MIN_HUB:
        return "pcg"
    dense_coupling = bool(coupled) and sum(coupled) >= BLOCKARROW_MAX_COUPLED and any(
        c > BLOCKARROW_MAX_COUPLED_FRACTION * m for c, m in zip(coupled, sizes) if m)
    if largest_block <= BLOCKARROW_MAX_BLOCK and not dense_coupling:
        avail = available_memory_bytes() if available is None else available
        if dense_bytes <= BLOCKARROW_MEMORY_FRACTION * avail:
            return "blockarrow"
    return "multifrontal"


_BACKENDS: Dict[str, Callable[[], SPDSolver]] = dict(LIBRARY_BACKENDS)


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
    """numeric.sparse.multifrontal: nested-dissection multifrontal arms, dense hub, Woodbury."""

    name = "multifrontal"

    def __init__(self, structure: Optional[BlockArrow] = None):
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


def make_spd_solver(name: str = "auto", structure: Optional[BlockArrow] = None,
                    pcg: Optional[PCGOptions] = None) -> SPDSolver:
    """A fresh solver (it keeps the symbolic analysis of one problem).

    ``name``: one of ``"auto"``, ``"multifrontal"``, ``"blockarrow"``, ``"pcg"``,
    ``"splu"``, ``"cholmod"``, ``"pardiso"``, ``"qdldl"``, ``"spsolve"``, ``"dense"``.
    ``structure``: the problem's block-arrow partition (required by
    ``"blockarrow"``, used by ``"multifrontal"`` and ``"auto"``).  ``"auto"``
    takes ``"blockarrow"`` for sequence problems whose largest block has at
    most :data:`BLOCKARROW_MAX_BLOCK` variables (and whose dense blocks fit
    :data:`BLOCKARROW_MEMORY_FRACTION` of the memory, and whose blocks are not
    coupled to the hub throughout: :func:`auto_backend`), else ``"multifrontal"``
    (measured, benchmarks/RESULTS.md "flex" and "refine-scaling").  An
    explicitly named backend that does not import raises ``ImportError``.
    ``pcg``: the options of the inexact backend ``"pcg"`` (numeric.sparse.pcg).
    """
    if name == "blockarrow":
        if structure is None:
            raise ValueError("linear solver 'blockarrow' needs the problem's BlockArrow partition")
        return _BlockArrowSolver(structure)
    if name == "multifrontal":
        return _Multifrontal(structure)
    if name == "pcg":
        if structure is None:
            raise ValueError("linear solver 'pcg' needs the problem's BlockArrow partition")
        return BlockJacobiPCG(structure, PCGOptions() if pcg is None else pcg)
    if name == "auto":
        if structure is None:
            return _AutoUnstructured()
        hub = structure.coupled[0] if structure.coupled else 0
        choice = auto_backend(structure.largest, structure.dense_bytes(), hub=hub,
                              coupled=structure.coupled or (), sizes=tuple(b.size for b in structure.blocks))
        if choice == "pcg":
            return BlockJacobiPCG(structure, PCGOptions() if pcg is None else pcg)
        if choice == "blockarrow":
            return _BlockArrowSolver(structure)
        return _Multifrontal(structure)
    if name not in _BACKENDS:
        raise ValueError(f"unknown linear solver {name!r}; choose from "
                         f"{['auto', 'blockarrow', 'pcg', *_BACKENDS]}")
    return _BACKENDS[name]()
