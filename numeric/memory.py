"""Memory estimate for refining a sequence (paper section 4.2; issue 5 "Bad input").

Before subdividing ``rounds`` times a sequence of ``N`` positions and
re-optimising it, the pipeline estimates what it will hold and refuses with
the estimate when that exceeds the available memory (MemAvailable of
/proc/meminfo).  Everything is counted from the combinatorics alone (no
subdivision is run): the sizes after every round by numeric.subdivision_counts,
the Jacobian of the re-optimisation by numeric.jacobian_model (the model
below), the free memory by numeric.meminfo, and the linear solver at every
level by the rule of numeric.sparse.linsolve.auto_backend.  This module turns
those sizes into bytes and refuses.

Optimisation model (the joint re-optimisation of section 4.2 with the
weights of Table 1 rows 16-20: E_iso against position 0 plus E_flex,k, (21))
------------------------------------------------------------------------
- variables: all N positions free, each with ``3 nV`` coordinates and
  ``k = flexion_order`` derivative fields (velocities, accelerations) of
  ``3 nV`` each: ``3 (1 + k) nV N`` columns;
- residuals and Jacobian nonzeros per residual: c_len (10), 6 per face and
  position k >= 1, 12 nonzeros (two vertices in two positions); c_vol (11),
  1 per face and position k >= 1, 24; c_fl,1 (15), 6 per face and position,
  12; c_fl,2 (15), 6 per face and position, 18; c_fix (18), 3 per vertex of
  f_0, order and position, 1; c_fl,norm (17) when ``flexion_norm``, 1 per
  position, ``3 nV``;
- normal matrix J^T J (stored in full): a dense ``3(1+k)`` block for every
  ordered pair of vertices sharing a face (edges, diagonals, the vertex
  itself) in every position, a 3x3 block pair between position 0 and every
  other position for the same vertex pairs, and with ``flexion_norm`` a
  dense ``(3 nV)^2`` block per position (the rank-one term of (17), if the
  solver forms it explicitly rather than as a low-rank update);
- the factor of numeric.sparse.linsolve's ``"auto"`` solver for the level:
  ``"multifrontal"`` (numeric.sparse.multifrontal: the sparse Cholesky with the
  c_fl,norm rows as a low-rank term; the default above the smallest sizes):
  per position its stored fronts, :func:`multifrontal_entries` (measured on
  refined grids, :data:`MULTIFRONTAL_TABLE`), the dense hub ``(3 nV)^2``
  twice (the new and the previous factor), the working storage of the
  factorisation (fronts and pending updates of one chunk of positions,
  :data:`MULTIFRONTAL_TABLE` / numeric.sparse.multifrontal.CHUNK_BYTES) and the
  solve's buffers (``8 n (N + 6)`` bytes: the low-rank columns and
  forward-substitution work), and its assembly maps (``4 nnz(J^T J)`` bytes:
  an int64 per stored lower entry);
- or the dense blocks of the block-arrow solver (``"blockarrow"``, chosen
  while a position has at most numeric.sparse.linsolve.BLOCKARROW_MAX_BLOCK
  variables): per position a dense ``m x m`` block, ``m = 3 (1 + k) nV``, and
  its hub coupling (at most ``(3 nV)^2``), float64;
- for the explicitly named ``"splu"`` backend, a fill ratio times the
  nonzeros of the lower triangle of J^T J (measured, :data:`FILL_TABLE`, or
  given; ``factor_nnz``, ``factor_bytes``).
:meth:`MemoryEstimate.peak_bytes_for` follows the choice of ``"auto"`` for
the available memory; :attr:`MemoryEstimate.peak_bytes` is the largest of the
three models (an upper bound).  Every model also counts the Jacobian three
times (J, and J without its dense rows and its transpose for ``J^T J``,
numeric.lm.normal_equations) and the block-arrow solver its assembly maps
(``16 nnz(J^T J)`` bytes).  Measured against the peak resident set by
benchmarks/refine_scaling.py (benchmarks/RESULTS.md "refine-scaling").

Sparse matrices are counted as CSR with float64 values and int32 indices
(int64 once the nonzeros reach 2**31), as scipy stores them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .errors import MeshError
from .jacobian_model import csr_bytes, optimisation_sizes
from .meminfo import available_memory_bytes
from .sparse.linsolve import auto_backend
from .sparse.multifrontal import CHUNK_BYTES
from .subdivision_counts import subdivision_counts

__all__ = ["LevelEstimate", "MemoryEstimate", "estimate_refine_memory", "check_memory", "factor_fill_ratio",
           "FILL_TABLE", "MULTIFRONTAL_TABLE", "multifrontal_entries"]

#: Measured Cholesky fill, nnz(L) / nnz(lower triangle of J^T J), of the
#: model's normal matrix on grids refined from 4 x 4, factored by SuperLU in
#: symmetric mode with MMD ordering on A^T + A (scipy's sparse factorisation;
#: ``python3 benchmarks/factor_fill.py``, 2-core machine).  Up to 625
#: vertices at N = 20 (1.69, 2.77, 5.02, 9.15); 2401 and 9409 vertices at
#: N = 2 (13.72, 21.51) times 1.157, the N = 20 / N = 2 ratio measured at 625
#: vertices (9.15 / 7.91).  Interpolated log-log in nV, extrapolated with the
#: last slope.  A nested-dissection ordering (CHOLMOD) would fill less; pass
#: ``fill_ratio`` to use another solver's measured value.
FILL_TABLE = ((16, 1.69), (49, 2.77), (169, 5.02), (625, 9.15), (2401, 15.9), (9409, 24.9))


#: numeric.sparse.multifrontal on the joint problem of a refined 3x3 grid (order 2,
#: Table 1's weights): ``(|V|, stored factor entries per position, working
#: bytes of one position)`` from numeric.sparse.multifrontal.factor_statistics and
#: ``working_bytes`` (benchmarks/refine_scaling.py prints both; measured
#: 2026-12-14 at N = 20, within 10 % of N = 4).  Interpolated log-log in |V|,
#: extrapolated with the last slope.  A strip (Table 1 row 16b) stores less
#: than a grid of the same |V|: an upper bound there.
MULTIFRONTAL_TABLE = ((16, 17793, 256385), (49, 76602, 909647), (169, 418332, 6112915),
                      (625, 2503239, 62174624), (2401, 16197468, 787046256))


def _loglog(table, col: int, n_vertices: int) -> float:
    x = np.log([row[0] for row in table])
    y = np.log([row[col] for row in table])
    t = math.log(max(int(n_vertices), 1))  # python int: any number of rounds
    if t >= x[-1]:
        return float(math.exp(y[-1] + (t - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])))
    if t <= x[0]:
        return float(math.exp(y[0] + (t - x[0]) * (y[1] - y[0]) / (x[1] - x[0])))
    return float(np.exp(np.interp(t, x, y)))


def multifrontal_entries(n_vertices: int, flexion_order: int = 2) -> tuple:
    """``(factor entries, working bytes)`` of numeric.sparse.multifrontal for one
    position of a mesh of ``n_vertices`` (:data:`MULTIFRONTAL_TABLE`); for
    ``flexion_order < 2`` (fewer variables per vertex) scaled by
    ``(1 + k) / 3``, an upper bound (the hub part of a front grows linearly
    with the variables per vertex, the rest quadratically)."""
    f = (1 + int(flexion_order)) / 3.0
    return _loglog(MULTIFRONTAL_TABLE, 1, n_vertices) * f, _loglog(MULTIFRONTAL_TABLE, 2, n_vertices) * f


def factor_fill_ratio(n_vertices: int) -> float:
    """Cholesky fill assumed for a mesh of ``n_vertices`` (:data:`FILL_TABLE`)."""
    x = np.log([v for v, _ in FILL_TABLE])
    y = np.log([f for _, f in FILL_TABLE])
    t = math.log(max(int(n_vertices), 1))  # python int: any number of rounds
    if t >= x[-1]:
        return float(math.exp(y[-1] + (t - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])))
    return float(max(1.0, np.exp(np.interp(t, x, y))))


_GIB = 2.0 ** 30


@dataclass(frozen=True)
class LevelEstimate:
    """Sizes at one subdivision level (level 0 is the input mesh).

    ``nnz_S`` / ``S_bytes``: the subdivision matrix that produced this level
    from the previous one (0 at level 0); ``positions_bytes``: the N positions
    with their derivative fields; ``jacobian_*``, ``normal_*``, ``factor_*``:
    the re-optimisation at this level (module docstring for the model).
    """

    level: int
    n_vertices: int
    n_faces: int
    n_edges: int
    nnz_S: int
    S_bytes: int
    positions_bytes: int
    jacobian_rows: int
    jacobian_cols: int
    jacobian_nnz: int
    jacobian_bytes: int
    normal_nnz: int
    normal_bytes: int
    factor_nnz: int
    factor_bytes: int
    fill_ratio: float
    dense_bytes: int = 0
    multifrontal_bytes: int = 0
    block_variables: int = 0

    @property
    def subdivision_bytes(self) -> int:
        """Peak while subdividing into this level: the previous positions are
        held by the caller, plus S, the result and two working copies."""
        return int(self.S_bytes + 3 * self.positions_bytes)

    @property
    def optimisation_bytes(self) -> int:
        """Peak of one re-optimisation iteration at this level (the largest of
        the factor models)."""
        return max(self.optimisation_bytes_with(s) for s in ("blockarrow", "multifrontal", "splu"))

    def optimisation_bytes_with(self, solver: str) -> int:
        """Peak of one iteration with the factor of ``solver``:
        ``"blockarrow"`` (dense blocks), ``"multifrontal"`` or ``"splu"``
        (module docstring)."""
        factor = {"blockarrow": self.dense_bytes + 16 * self.normal_nnz,
                  "multifrontal": self.multifrontal_bytes + 4 * self.normal_nnz,
                  "splu": self.factor_bytes}[solver]
        return int(self.positions_bytes * 2 + 3 * self.jacobian_bytes + self.normal_bytes + factor)

    def auto_solver(self, available: int) -> str:
        """The solver numeric.sparse.linsolve's ``"auto"`` takes at this level when
        ``available`` bytes are free."""
        return auto_backend(self.block_variables, self.dense_bytes, available)


@dataclass(frozen=True)
class MemoryEstimate:
    """Per-level sizes for refining ``rounds`` times a sequence of
    ``n_positions`` positions, and the peaks."""

    levels: tuple
    n_positions: int
    flexion_order: int
    flexion_norm: bool

    @property
    def rounds(self) -> int:
        return len(self.levels) - 1

    @property
    def subdivision_peak_bytes(self) -> int:
        """Peak of subdividing only (no optimisation), over all rounds."""
        prev = [lv.positions_bytes for lv in self.levels[:-1]]
        return int(max([self.levels[0].positions_bytes]
                       + [p + lv.subdivision_bytes for p, lv in zip(prev, self.levels[1:])]))

    @property
    def peak_bytes(self) -> int:
        """Peak of subdividing and re-optimising after every round (the larger
        factor model at every level: an upper bound)."""
        opt = [lv.optimisation_bytes for lv in self.levels[1:]] or [self.levels[0].optimisation_bytes]
        return int(max(self.subdivision_peak_bytes, max(opt)))

    def peak_bytes_for(self, available: int) -> int:
        """Peak with the factor numeric.sparse.linsolve's ``"auto"`` picks at every
        level when ``available`` bytes are free (:meth:`LevelEstimate.auto_solver`)."""
        levels = self.levels[1:] or self.levels[:1]
        opt = [lv.optimisation_bytes_with(lv.auto_solver(available)) for lv in levels]
        return int(max(self.subdivision_peak_bytes, max(opt)))

    def summary(self, include_optimisation: bool = True) -> str:
        """One line: final level sizes and the peak in GiB."""
        last = self.levels[-1]
        text = (f"{self.rounds} round(s) of N={self.n_positions} positions: {last.n_vertices} vertices, "
                f"{last.n_faces} faces, nnz(S)={last.nnz_S}")
        if include_optimisation:
            text += (f", Jacobian {last.jacobian_rows} x {last.jacobian_cols} with nnz "
                     f"{last.jacobian_nnz}, nnz(J^T J)={last.normal_nnz}, peak about "
                     f"{self.peak_bytes / _GIB:.2f} GiB (dense block-arrow factor "
                     f"{last.dense_bytes / _GIB:.2f} GiB, sparse factor {last.factor_bytes / _GIB:.2f} GiB)")
        else:
            text += f", peak about {self.subdivision_peak_bytes / _GIB:.2f} GiB"
        return text


def estimate_refine_memory(F, n_vertices: int, rounds: int, n_positions: int,
                           flexion_order: int = 2, flexion_norm: bool = False,
                           fill_ratio: Optional[float] = None) -> MemoryEstimate:
    """Estimate sizes and bytes of refining a sequence ``rounds`` times.

    Parameters
    ----------
    F : (nF, 4) int
        Faces of the input mesh (checked: manifold, see
        :func:`numeric.topology.connectivity`).
    n_vertices : int
    rounds : int >= 0
        Rounds of Catmull-Clark subdivision (each followed by optimisation).
    n_positions : int >= 1
        Positions N of the sequence.
    flexion_order : 0, 1 or 2
        Derivative fields per position (Table 1: lambda_f,1 = lambda_f,2 = 1,
        so 2).
    flexion_norm : bool
        Count c_fl,norm (17) as a dense block of J^T J.
    fill_ratio : float, optional
        nnz(Cholesky factor) / nnz(lower triangle of J^T J); default the
        measured :func:`factor_fill_ratio` of each level's vertex count.

    Returns
    -------
    MemoryEstimate
        ``levels[0]`` the input, ``levels[r]`` after round r.  ``nnz_S`` is
        exact unless two faces share two edges (then an upper bound).
    """
    for name, val, lo in (("rounds", rounds, 0), ("n_positions", n_positions, 1)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < lo:
            raise MeshError(f"{name} must be an integer >= {lo}, got {val!r}")
    if flexion_order not in (0, 1, 2):
        raise MeshError(f"flexion_order must be 0, 1 or 2, got {flexion_order!r}")
    if fill_ratio is not None and not (np.isfinite(fill_ratio) and fill_ratio >= 1):
        raise MeshError(f"fill_ratio must be a number >= 1, got {fill_ratio!r}")
    N, k = int(n_positions), int(flexion_order)
    levels = []
    for counts in subdivision_counts(F, n_vertices, int(rounds)):
        level, nV, nF, nE, nnz_S = (counts.level, counts.n_vertices, counts.n_faces, counts.n_edges,
                                    counts.nnz_S)
        opt = optimisation_sizes(nV, nF, nE, N, k, flexion_norm)
        lower = (opt["normal_nnz"] + opt["jacobian_cols"]) // 2
        fill = factor_fill_ratio(nV) if fill_ratio is None else float(fill_ratio)
        factor_nnz = int(fill * lower)
        levels.append(LevelEstimate(
            level=level, n_vertices=nV, n_faces=nF, n_edges=nE, nnz_S=nnz_S,
            S_bytes=csr_bytes(nV, nnz_S) if level else 0,
            positions_bytes=int(N * nV * 3 * 8 * (1 + k)),
            factor_nnz=factor_nnz, factor_bytes=csr_bytes(opt["jacobian_cols"], factor_nnz),
            fill_ratio=fill,
            dense_bytes=int(8 * N * ((3 * (1 + k) * nV) ** 2 + (3 * nV) ** 2)) if (N > 1 or k) else 0,
            multifrontal_bytes=_multifrontal_bytes(nV, N, k, opt["jacobian_cols"]),
            block_variables=3 * (1 + k) * nV, **opt))
    return MemoryEstimate(levels=tuple(levels), n_positions=N, flexion_order=k,
                          flexion_norm=bool(flexion_norm))


def _multifrontal_bytes(nV: int, N: int, k: int, n: int) -> int:
    """Peak bytes of numeric.sparse.multifrontal at one level (module docstring)."""
    entries, work = multifrontal_entries(nV, k)
    per_chunk = max(work, min(N * work, max(CHUNK_BYTES, work)))
    hub = 8 * (3 * nV) ** 2 if N > 1 else 0
    return int(8 * N * entries + 2 * hub + per_chunk + 8 * n * (N + 6))


def check_memory(estimate: MemoryEstimate, available: Optional[int] = None,
                 include_optimisation: bool = True) -> None:
    """Raise :class:`MeshError` (one line, with the estimate) when the peak of
    ``estimate`` exceeds ``available`` bytes (default
    :func:`numeric.meminfo.available_memory_bytes`)."""
    avail = available_memory_bytes() if available is None else int(available)
    need = estimate.peak_bytes_for(avail) if include_optimisation else estimate.subdivision_peak_bytes
    if need > avail:
        raise MeshError(f"refusing: {estimate.summary(include_optimisation)}, but only "
                        f"{avail / _GIB:.2f} GiB of memory is available")
