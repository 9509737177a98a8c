"""The Jacobian the refinement's memory estimate assumes (paper 4.2, energies (21)).

The joint re-optimisation after a round of subdivision (4.2, Table 1 rows
16-20: E_iso against position 0 plus E_flex,k): variables, residuals and
Jacobian nonzeros counted from the combinatorics alone
(:func:`optimisation_sizes`; the model is written out in numeric.memory's
module docstring), and the same sparsity built explicitly on small meshes
(:func:`jacobian_pattern`) to measure factor fill (benchmarks/factor_fill.py).
tests/test_memory.py checks the counts against the Jacobian of the real
problem numeric.refine builds (numeric.problem.Problem).
"""
from __future__ import annotations

import numpy as np
from scipy import sparse

from .face_geometry import FACE_PAIRS
from .topology import connectivity

__all__ = ["optimisation_sizes", "jacobian_pattern", "csr_bytes"]


def csr_bytes(n_rows: int, nnz: int) -> int:
    """Bytes of a CSR matrix with ``n_rows`` rows and ``nnz`` float64 values,
    int32 indices (int64 once the nonzeros reach 2**31), as scipy stores it."""
    idx = 4 if nnz < 2 ** 31 and n_rows < 2 ** 31 else 8
    return int(nnz * (8 + idx) + (n_rows + 1) * idx)


def optimisation_sizes(nV: int, nF: int, nE: int, N: int, k: int, norm: bool) -> dict:
    """Rows, columns, nonzeros and bytes of the Jacobian and of ``J^T J`` of the
    joint problem on a mesh of ``nV`` vertices, ``nF`` faces, ``nE`` edges with
    ``N`` positions and ``k`` derivative fields (with c_fl,norm (17) rows when
    ``norm``); keys ``jacobian_rows``, ``jacobian_cols``, ``jacobian_nnz``,
    ``jacobian_bytes``, ``normal_nnz``, ``normal_bytes``."""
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
                jacobian_bytes=csr_bytes(rows, nnz), normal_nnz=int(normal),
                normal_bytes=csr_bytes(cols, normal))


def jacobian_pattern(F, n_vertices: int, n_positions: int, flexion_order: int = 2,
                     flexion_norm: bool = False) -> sparse.csr_matrix:
    """The Jacobian sparsity the estimate assumes (numeric.memory's docstring), built
    explicitly: a (rows, cols) csr matrix of ones (module docstring).  Column of coordinate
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
    pairs = Fm[:, FACE_PAIRS].reshape(-1, 2)                   # (6nF, 2)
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
