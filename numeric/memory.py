"""Memory estimate for refining a sequence (paper section 4.2; issue 5 "Bad input").

Before subdividing ``rounds`` times a sequence of ``N`` positions and
re-optimising it, the pipeline estimates what it will hold and refuses with
the estimate when that exceeds the available memory (MemAvailable of
/proc/meminfo).  Everything is counted from the combinatorics alone (no
subdivision is run): per round of Catmull-Clark subdivision
``nV' = nV + nE + nF``, ``nE' = 2 nE + 4 nF``, ``nF' = 4 nF``, boundary edges
double, old vertices keep their valence, edge and face points get valence 4
(3 on the boundary).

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
- the factor of numeric.linsolve's ``"auto"`` solver for the level:
  ``"multifrontal"`` (numeric.multifrontal: the sparse Cholesky with the
  c_fl,norm rows as a low-rank term; the default above the smallest sizes):
  per position its stored fronts, :func:`multifrontal_entries` (measured on
  refined grids, :data:`MULTIFRONTAL_TABLE`), the dense hub ``(3 nV)^2``
  twice (the new and the previous factor), the working storage of the
  factorisation (fronts and pending updates of one chunk of positions,
  :data:`MULTIFRONTAL_TABLE` / numeric.multifrontal.CHUNK_BYTES) and the
  solve's buffers (``8 n (N + 6)`` bytes: the low-rank columns and
  forward-substitution work), and its assembly maps (``4 nnz(J^T J)`` bytes:
  an int64 per stored lower entry);
- or the dense blocks of the block-arrow solver (``"blockarrow"``, chosen
  while a position has at most numeric.linsolve.BLOCKARROW_MAX_BLOCK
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
from pathlib import Path
from typing import Optional

import numpy as np
from scipy import sparse

from .errors import MeshError
from .topology import connectivity

__all__ = ["LevelEstimate", "MemoryEstimate", "estimate_refine_memory",
           "available_memory_bytes", "check_memory", "jacobian_pattern", "factor_fill_ratio",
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


#: numeric.multifrontal on the joint problem of a refined 3x3 grid (order 2,
#: Table 1's weights): ``(|V|, stored factor entries per position, working
#: bytes of one position)`` from numeric.multifrontal.factor_statistics and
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
    """``(factor entries, working bytes)`` of numeric.multifrontal for one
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


def _csr_bytes(n_rows: int, nnz: int) -> int:
    idx = 4 if nnz < 2 ** 31 and n_rows < 2 ** 31 else 8
    return int(nnz * (8 + idx) + (n_rows + 1) * idx)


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
        """The solver numeric.linsolve's ``"auto"`` takes at this level when
        ``available`` bytes are free."""
        from .linsolve import BLOCKARROW_MAX_BLOCK, BLOCKARROW_MEMORY_FRACTION
        if (self.block_variables <= BLOCKARROW_MAX_BLOCK
                and self.dense_bytes <= BLOCKARROW_MEMORY_FRACTION * available):
            return "blockarrow"
        return "multifrontal"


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
        """Peak with the factor numeric.linsolve's ``"auto"`` picks at every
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


def _optimisation_sizes(nV: int, nF: int, nE: int, N: int, k: int, norm: bool) -> dict:
    iso = max(N - 1, 0)
    rows = 7 * nF * iso + 6 * k * nF * N + 12 * k * N + (N if norm and k else 0)
    cols = 3 * (1 + k) * nV * N
    per_fl = (12, 18)
    nnz = (6 * 12 + 24) * nF * iso + sum(6 * nF * N * per_fl[m] for m in range(k)) + 12 * k * N
    if norm and k:
        nnz += 3 * nV * N
    pairs = nV + 2 * (nE + 2 * nF)            # ordered vertex pairs sharing a face
    d = 3 * (1 + k)
    normal = (N * pairs * d * d if (k or iso) else 0) + 2 * iso * pairs * 9
    if norm and k:
        normal += N * ((3 * nV) ** 2 - pairs * 9)
    return dict(jacobian_rows=int(rows), jacobian_cols=int(cols), jacobian_nnz=int(nnz),
                jacobian_bytes=_csr_bytes(rows, nnz), normal_nnz=int(normal),
                normal_bytes=_csr_bytes(cols, normal))


_PAIRS = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]])


def jacobian_pattern(F, n_vertices: int, n_positions: int, flexion_order: int = 2,
                     flexion_norm: bool = False) -> sparse.csr_matrix:
    """The Jacobian sparsity the estimate assumes (module docstring), built
    explicitly: a (rows, cols) csr matrix of ones.  Column of coordinate
    ``x`` of field ``m`` (0 position, 1 velocity, 2 acceleration) of vertex
    ``i`` in position ``p``: ``((p*(1+k) + m)*nV + i)*3 + x``.  For checking
    the counts and measuring factor fill on small meshes; not for solving.
    """
    c = connectivity(F, n_vertices)
    Fm, nV, N, k = c.F, c.n_vertices, int(n_positions), int(flexion_order)
    ncol = 3 * (1 + k) * nV * N

    def col(p, m, v):  # broadcasting: (..., vertices) -> (..., vertices, 3)
        base = ((np.asarray(p)[..., None] * (1 + k) + np.asarray(m)[..., None]) * nV
                + np.asarray(v)) * 3
        return base[..., None] + np.arange(3)

    blocks = []  # each (n_residuals, entries_per_residual) of column indices
    pairs = Fm[:, _PAIRS].reshape(-1, 2)                   # (6nF, 2)
    for p in range(1, N):
        blocks.append(np.concatenate([col(0, 0, pairs), col(p, 0, pairs)], axis=1)
                      .reshape(pairs.shape[0], -1))        # c_len (10)
        blocks.append(np.concatenate([col(0, 0, Fm), col(p, 0, Fm)], axis=1)
                      .reshape(Fm.shape[0], -1))           # c_vol (11)
    for p in range(N):
        for m in range(1, k + 1):                          # c_fl,m (15)
            fields = [col(p, f, pairs) for f in range(m + 1)]
            blocks.append(np.concatenate(fields, axis=1).reshape(pairs.shape[0], -1))
            blocks.append(col(p, m, Fm[0]).reshape(-1, 1))  # c_fix (18)
        if flexion_norm and k:
            blocks.append(col(p, 1, np.arange(nV)).reshape(1, -1))  # c_fl,norm (17)
    rows, cols = [], []
    start = 0
    for b in blocks:
        rows.append(np.repeat(np.arange(start, start + b.shape[0]), b.shape[1]))
        cols.append(b.ravel())
        start += b.shape[0]
    r = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    cc = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
    J = sparse.csr_matrix((np.ones(r.size), (r, cc)), shape=(start, ncol))
    J.data[:] = 1.0
    return J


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
    c = connectivity(F, n_vertices)
    N, k = int(n_positions), int(flexion_order)
    # python ints: no overflow however many rounds are asked for
    nV, nF = int(c.n_vertices), int(c.F.shape[0])
    e_bnd = int((c.edge_faces == 1).sum())
    e_int = int(c.edges.shape[0]) - e_bnd
    interior = ~c.is_boundary
    n_int, val_int = int(interior.sum()), int(c.valence[interior].sum())
    n_corner = int(c.is_corner.sum())
    n_bnd = int(c.is_boundary.sum()) - n_corner
    levels = []
    nnz_S = 0
    for level in range(int(rounds) + 1):
        if level:
            nnz_S = 4 * nF + 6 * e_int + 2 * e_bnd + 2 * val_int + n_int + 3 * n_bnd + n_corner
            nV, n_int, val_int, n_bnd = (nV + e_int + e_bnd + nF, n_int + e_int + nF,
                                         val_int + 4 * (e_int + nF), n_bnd + e_bnd)
            e_int, e_bnd, nF = 2 * e_int + 4 * nF, 2 * e_bnd, 4 * nF
        nE = e_int + e_bnd
        opt = _optimisation_sizes(nV, nF, nE, N, k, flexion_norm)
        lower = (opt["normal_nnz"] + opt["jacobian_cols"]) // 2
        fill = factor_fill_ratio(nV) if fill_ratio is None else float(fill_ratio)
        factor_nnz = int(fill * lower)
        levels.append(LevelEstimate(
            level=level, n_vertices=nV, n_faces=nF, n_edges=nE, nnz_S=nnz_S,
            S_bytes=_csr_bytes(nV, nnz_S) if level else 0,
            positions_bytes=int(N * nV * 3 * 8 * (1 + k)),
            factor_nnz=factor_nnz, factor_bytes=_csr_bytes(opt["jacobian_cols"], factor_nnz),
            fill_ratio=fill,
            dense_bytes=int(8 * N * ((3 * (1 + k) * nV) ** 2 + (3 * nV) ** 2)) if (N > 1 or k) else 0,
            multifrontal_bytes=_multifrontal_bytes(nV, N, k, opt["jacobian_cols"]),
            block_variables=3 * (1 + k) * nV, **opt))
    return MemoryEstimate(levels=tuple(levels), n_positions=N, flexion_order=k,
                          flexion_norm=bool(flexion_norm))


def _multifrontal_bytes(nV: int, N: int, k: int, n: int) -> int:
    """Peak bytes of numeric.multifrontal at one level (module docstring)."""
    from .multifrontal import CHUNK_BYTES
    entries, work = multifrontal_entries(nV, k)
    per_chunk = max(work, min(N * work, max(CHUNK_BYTES, work)))
    hub = 8 * (3 * nV) ** 2 if N > 1 else 0
    return int(8 * N * entries + 2 * hub + per_chunk + 8 * n * (N + 6))


def available_memory_bytes(meminfo: str = "/proc/meminfo") -> int:
    """MemAvailable of ``meminfo`` in bytes (MemFree if the kernel has no
    MemAvailable; physical memory from ``os.sysconf`` without /proc)."""
    try:
        text = Path(meminfo).read_text()
    except OSError:
        import os
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    fields = {}
    for line in text.splitlines():
        parts = line.replace(":", " ").split()
        if len(parts) >= 2 and parts[1].isdigit():
            scale = 1024 if len(parts) > 2 and parts[2].lower() == "kb" else 1
            fields[parts[0]] = int(parts[1]) * scale
    for key in ("MemAvailable", "MemFree"):
        if key in fields:
            return fields[key]
    raise MeshError(f"{meminfo}: no MemAvailable or MemFree line")


def check_memory(estimate: MemoryEstimate, available: Optional[int] = None,
                 include_optimisation: bool = True) -> None:
    """Raise :class:`MeshError` (one line, with the estimate) when the peak of
    ``estimate`` exceeds ``available`` bytes (default
    :func:`available_memory_bytes`)."""
    avail = available_memory_bytes() if available is None else int(available)
    need = estimate.peak_bytes_for(avail) if include_optimisation else estimate.subdivision_peak_bytes
    if need > avail:
        raise MeshError(f"refusing: {estimate.summary(include_optimisation)}, but only "
                        f"{avail / _GIB:.2f} GiB of memory is available")
