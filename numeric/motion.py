"""Partial motion: the 3x3 submeshes a sequence moves as rigid bodies (2.2.3, Prop. 2.2).

A sequence of mutually isometric positions that keeps some 3x3 submeshes
congruent while others move is not a flexion of the whole mesh in the sense
of Prop. 2.2: the still submeshes are rigid blocks, and the motion can only
turn them about straight hinge segments (a part of a mesh stays still only if
it is hinged along straight lines).  Measured (notes/refine1.md): the
shape-free polish of table1 row 16b (a 2 x 16 strip refined twice, 585
vertices) reaches 11 / 27 positions isometric to 3e-14 that fold only along
straight vertex lines, 144 of 372 submeshes still; the free-base handle
flexion of row 5/23l folds one column of faces about a straight line, 6 of 9
submeshes still.  Such a sequence is a mechanism of rigid blocks, not of the
refined mesh; the pipelines reject it (qmm.pipelines.polishing) and say so.

:func:`partial_motion` works on regular grids (``grid_shape``); the test is the
distances between the 16 vertices of each submesh (all pairs): a submesh is
still when none changes over the positions by more than ``STILL_SUBMESH_REL``
of its diameter.  Pure numpy (the pair distances of 16 vertices per submesh
are a few array operations; no library computes this).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .tolerances import STILL_SUBMESH_REL

__all__ = ["PartialMotion", "still_submeshes", "partial_motion"]


@dataclass(frozen=True)
class PartialMotion:
    """How many 3x3 submeshes the positions move (``n_moving``) and keep congruent (``n_still``),
    with the origins (row, col of the submesh's first vertex) of a few still ones."""

    n_submeshes: int
    n_still: int
    still_origins: tuple = ()

    @property
    def n_moving(self) -> int:
        return self.n_submeshes - self.n_still

    @property
    def partial(self) -> bool:
        """Some submeshes move, others stay congruent: a motion of rigid blocks."""
        return 0 < self.n_still < self.n_submeshes

    def summary(self) -> str:
        return (f"partial motion: {self.n_still} of {self.n_submeshes} 3x3 submeshes congruent in every position "
                f"while {self.n_moving} move (rigid blocks turning about straight hinge segments, e.g. submesh "
                f"{self.still_origins[0] if self.still_origins else '-'})")

    def to_dict(self) -> dict:
        return {"n_submeshes": self.n_submeshes, "n_still": self.n_still, "partial": self.partial,
                "still_origins": [list(o) for o in self.still_origins]}


def _submesh_index(rows: int, cols: int) -> np.ndarray:
    """(nS, 16) vertex indices of the 3x3 submeshes (4 x 4 vertices) of a rows x cols vertex grid."""
    i, j = np.meshgrid(np.arange(rows - 3), np.arange(cols - 3), indexing="ij")
    a, b = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    return ((i.reshape(-1, 1) + a.reshape(1, -1)) * cols + j.reshape(-1, 1) + b.reshape(1, -1)).astype(np.int64)


def still_submeshes(positions, grid_shape, rel: float = STILL_SUBMESH_REL) -> np.ndarray:
    """(nS,) bool, row-major over submesh origins: the submesh is congruent in all positions
    ``positions`` (N, nV, 3) of a ``grid_shape = (rows, cols)`` vertex grid (pair distances of its 16
    vertices change by at most ``rel`` times its diameter)."""
    P = np.asarray(positions, dtype=np.float64)
    rows, cols = (int(x) for x in grid_shape)
    if rows < 4 or cols < 4:
        return np.zeros(0, dtype=bool)
    idx = _submesh_index(rows, cols)
    lo = hi = None
    for X in P[:, idx]:                                               # (nS, 16, 3) per position
        D = np.linalg.norm(X[:, :, None] - X[:, None, :], axis=-1)
        lo, hi = (D, D) if lo is None else (np.minimum(lo, D), np.maximum(hi, D))
    return (hi - lo).max(axis=(1, 2)) <= rel * hi.max(axis=(1, 2))


def partial_motion(positions, grid_shape, rel: float = STILL_SUBMESH_REL) -> Optional[PartialMotion]:
    """The :class:`PartialMotion` of a grid sequence; None without a grid or a 3x3 submesh."""
    if grid_shape is None:
        return None
    still = still_submeshes(positions, grid_shape, rel)
    if still.size == 0:
        return None
    cols = int(grid_shape[1]) - 3
    origins = tuple((int(k) // cols, int(k) % cols) for k in np.flatnonzero(still)[:5])
    return PartialMotion(int(still.size), int(still.sum()), origins)
