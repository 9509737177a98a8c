"""A least-squares problem: residual blocks, a variable layout and fixed variables.

Built apart from solving (the Ceres pattern): :class:`VariableLayout` names the
variable groups (positions ``X``, velocities ``D1``, accelerations ``D2``,
face normals ``N`` of each mesh), each an ``(n, 3)`` array stored in one flat
vector ``z``; :class:`Problem` holds weighted residual blocks and which entries
of ``z`` are fixed.  The solver sees only the free entries ``x = z[free]``.

The objective is ``E(x) = sum_blocks lambda_b * sum c_b(x)^2 = ||r(x)||^2`` with
``r = sqrt(lambda_b) * c_b`` stacked: exactly the energies of (21).  LM
(numeric.lm) minimises ``F = E / 2`` (Madsen et al. 2004, (3.1)).

The Jacobian ``J = dr/dx`` is assembled without a Python loop over faces: each
block's pattern is mapped once to CSR (columns of fixed variables dropped,
duplicate entries summed by ``np.add.reduceat``); each evaluation only
computes the values and permutes them into place.
"""
from __future__ import annotations

from typing import Dict, Iterable, List, Optional, Sequence

import numpy as np
import scipy.sparse as sp

from .errors import MeshError
from .sparse.blockarrow import BlockArrow
from .residuals import ResidualBlock

__all__ = ["VariableLayout", "Problem", "position_partition"]


def position_partition(groups, reference: int):
    """The variables of each position (index arrays (N, nV, 3) of X, D1, D2
    stacked per position), position ``reference`` first: the block-arrow
    partition of a sequence problem (numeric.sparse.BlockArrow)."""
    N = groups[0].shape[0]
    order = [reference] + [k for k in range(N) if k != reference]
    return [np.concatenate([g[k].ravel() for g in groups]) for k in order]


class VariableLayout:
    """Named groups of 3-vectors concatenated into one flat vector ``z``.

    ``add(name, values)`` appends an ``(n, 3)`` group and returns its index
    array ``(n, 3)`` int64 into ``z`` (pass it to residual blocks); ``fix``
    marks a group (or some of its rows) as constant.
    """

    def __init__(self):
        self._index: Dict[str, np.ndarray] = {}
        self._values: List[np.ndarray] = []
        self._fixed: List[np.ndarray] = []
        self.size = 0

    def add(self, name: str, values) -> np.ndarray:
        if name in self._index:
            raise MeshError(f"variable group {name!r} added twice")
        v = np.asarray(values, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 3:
            raise MeshError(f"variable group {name!r} must have shape (n, 3), got {v.shape}")
        idx = np.arange(self.size, self.size + v.size, dtype=np.int64).reshape(-1, 3)
        self._index[name] = idx
        self._values.append(v.ravel().copy())
        self._fixed.append(np.zeros(v.size, dtype=bool))
        self.size += v.size
        return idx

    def index(self, name: str) -> np.ndarray:
        return self._index[name]

    def names(self) -> List[str]:
        return list(self._index)

    def fix(self, name: str, rows: Optional[Sequence[int]] = None) -> None:
        """Hold group ``name`` (or only its ``rows``) at its initial values."""
        idx = self._index[name]
        sel = idx if rows is None else idx[np.asarray(rows, dtype=np.int64)]
        z = np.zeros(self.size, dtype=bool)
        z[sel.ravel()] = True
        off = 0
        for k, f in enumerate(self._fixed):
            f |= z[off:off + f.size]
            off += f.size

    def initial(self) -> np.ndarray:
        """The initial full vector ``z0``."""
        return np.concatenate(self._values) if self._values else np.zeros(0)

    def fixed_mask(self) -> np.ndarray:
        return np.concatenate(self._fixed) if self._fixed else np.zeros(0, dtype=bool)

    def values(self, z: np.ndarray, name: str) -> np.ndarray:
        """Group ``name`` of the full vector ``z`` as an ``(n, 3)`` array (a copy)."""
        return np.array(z[self._index[name]])


class Problem:
    """Weighted residual blocks over the free entries of a layout.

    Parameters
    ----------
    layout : VariableLayout
        Variables, their initial values and which are fixed.
    blocks : iterable of ResidualBlock
        Blocks with ``weight == 0`` are dropped (a zero lambda switches a term
        of (21) off).
    partition : sequence of int arrays, optional
        Indices into ``z`` of the variables of each position of a sequence,
        the hub position (M_0 of the E_iso terms) first: the block-arrow
        structure of (21) that the linear solver may exploit
        (:class:`numeric.sparse.blockarrow.BlockArrow`).  Fixed entries are dropped;
        positions left with no free variable are dropped.

    Attributes
    ----------
    n_free : int            number of free variables (columns of J)
    n_residuals : int       rows of J
    x0 : (n_free,) float    initial free variables
    """

    def __init__(self, layout: VariableLayout, blocks: Iterable[ResidualBlock],
                 partition: Optional[Sequence[np.ndarray]] = None):
        self.layout = layout
        self.blocks = [b for b in blocks if b.weight != 0.0]
        for b in self.blocks:
            if not np.isfinite(b.weight) or b.weight < 0:
                raise MeshError(f"weight of {b.name} must be finite and >= 0, got {b.weight}")
        self.z0 = layout.initial()
        fixed = layout.fixed_mask()
        self.free = np.flatnonzero(~fixed)
        self.n_free = int(self.free.size)
        colmap = np.full(layout.size, -1, dtype=np.int64)
        colmap[self.free] = np.arange(self.n_free)
        self._sqrt_w = []
        self._offsets = []
        rows, cols, keep = [], [], []
        off = 0
        for b in self.blocks:
            c = colmap[b.cols]
            k = c >= 0
            rows.append(b.rows[k] + off)
            cols.append(c[k])
            keep.append(k)
            self._offsets.append(off)
            self._sqrt_w.append(np.sqrt(b.weight))
            off += b.n_residuals
        self.n_residuals = off
        self._keep = keep
        R = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        C = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        order = np.lexsort((C, R))
        R, C = R[order], C[order]
        new = np.ones(R.size, dtype=bool)
        new[1:] = (R[1:] != R[:-1]) | (C[1:] != C[:-1])
        self._order = order
        self._starts = np.flatnonzero(new)
        self._has_dups = bool(self._starts.size != R.size)
        self._indices = C[self._starts].astype(np.int32)
        self._indptr = np.zeros(self.n_residuals + 1, dtype=np.int64)
        np.cumsum(np.bincount(R[self._starts], minlength=self.n_residuals), out=self._indptr[1:])
        self._indptr = self._indptr.astype(np.int32)
        self.block_structure: Optional[BlockArrow] = None
        if partition is not None:
            parts = [colmap[np.asarray(p, dtype=np.int64).ravel()] for p in partition]
            parts = [p[p >= 0] for p in parts]
            hub, rest = parts[0], [p for p in parts[1:] if p.size]
            covered = np.zeros(self.n_free, dtype=np.int64)
            for p in [hub] + rest:
                np.add.at(covered, p, 1)
            if not np.all(covered == 1):
                raise MeshError("partition must cover every free variable exactly once")
            blocks = (hub, *rest)
            # variables sharing a residual with another block (E_iso's X_k, X_0)
            owner = np.full(self.n_free, -1, dtype=np.int64)
            for k, p in enumerate(blocks):
                owner[p] = k
            ob = owner[C]
            lo = np.minimum.reduceat(ob, self._starts_rows(R)) if R.size else ob
            hi = np.maximum.reduceat(ob, self._starts_rows(R)) if R.size else ob
            mixed_rows = np.flatnonzero(lo != hi)
            mixed = np.zeros(self.n_free, dtype=bool)
            if mixed_rows.size:
                in_mixed = np.isin(R, np.unique(R[self._starts_rows(R)][mixed_rows]))
                mixed[C[in_mixed]] = True
            self.block_structure = BlockArrow(blocks, coupled=tuple(int(mixed[p].sum()) for p in blocks))

    @staticmethod
    def _starts_rows(R: np.ndarray) -> np.ndarray:
        """First index of every run of equal (sorted) row numbers in ``R``."""
        new = np.ones(R.size, dtype=bool)
        new[1:] = R[1:] != R[:-1]
        return np.flatnonzero(new)

    # -- variables -------------------------------------------------------
    @property
    def x0(self) -> np.ndarray:
        return self.z0[self.free].copy()

    def full(self, x: np.ndarray) -> np.ndarray:
        """The full vector ``z`` with the free entries set to ``x``."""
        z = self.z0.copy()
        z[self.free] = x
        return z

    def values(self, x: np.ndarray, name: str) -> np.ndarray:
        """Variable group ``name`` at free variables ``x`` as an (n, 3) array."""
        return self.layout.values(self.full(x), name)

    # -- evaluation ------------------------------------------------------
    def update(self, x: np.ndarray) -> None:
        """Recompute per-iteration data of the blocks (closest points of (19))."""
        z = self.full(x)
        for b in self.blocks:
            b.update(z)

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """Weighted residual vector ``r`` (n_residuals,)."""
        return self.evaluate(x, jacobian=False)[0]

    def jacobian(self, x: np.ndarray) -> sp.csr_matrix:
        return self.evaluate(x, jacobian=True)[1]

    def evaluate(self, x: np.ndarray, jacobian: bool = True):
        """Return ``(r, J)``: weighted residuals (m,) and, if ``jacobian``, the
        CSR Jacobian (m, n_free) of ``r`` w.r.t. the free variables (else None)."""
        z = self.full(x)
        rs, vs = [], []
        for b, s, k in zip(self.blocks, self._sqrt_w, self._keep):
            c, v = b.evaluate(z, jacobian)
            rs.append(s * c)
            if jacobian:
                vs.append(s * v[k])
        r = np.concatenate(rs) if rs else np.zeros(0)
        if not jacobian:
            return r, None
        vals = np.concatenate(vs)[self._order] if vs else np.zeros(0)
        if self._has_dups:
            vals = np.add.reduceat(vals, self._starts)
        J = sp.csr_matrix((vals, self._indices, self._indptr),
                          shape=(self.n_residuals, self.n_free), copy=False)
        return r, J

    def energies(self, x: np.ndarray) -> Dict[str, float]:
        """Weighted energy ``lambda * sum c^2`` of every block, by block name
        (blocks of the same name are added)."""
        z = self.full(x)
        out: Dict[str, float] = {}
        for b in self.blocks:
            c = b.residuals(z)
            out[b.name] = out.get(b.name, 0.0) + b.weight * float(c @ c)
        return out

    def max_abs_constraint(self, x: np.ndarray) -> Dict[str, float]:
        """Largest unweighted ``|c|`` of every block, by block name."""
        z = self.full(x)
        out: Dict[str, float] = {}
        for b in self.blocks:
            c = b.residuals(z)
            m = float(np.abs(c).max()) if c.size else 0.0
            out[b.name] = max(out.get(b.name, 0.0), m)
        return out

    def __repr__(self):
        return (f"Problem(n_free={self.n_free}, n_residuals={self.n_residuals}, "
                f"blocks={[b.name for b in self.blocks]})")
