"""Stage 1 of the sequence solver: input and scaling.

Problems are solved in units of the mean edge length of M_0 (the weights of
Table 1 assume terms "of the same order of magnitude", sec. 5); this stage
scales the start positions, the handle distances and any given derivatives
once, and the result stage scales back.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, QuadMesh
from ..scenarios import mesh_scale
from .options import SequenceOptions

__all__ = ["SequenceInput", "prepare_input", "sequence_input", "check_handle"]


@dataclass(frozen=True)
class SequenceInput:
    """The data of one sequence problem, scaled.

    P : (N, nV, 3) the start positions in input units (kept for the record);
    Ps : the same over ``scale``; F : (nF, 4); grid_shape : or None;
    scale : mean edge length of M_0 (input units); handle_s : ``(i, j,
    distances (N,))`` scaled, or None; derivatives_s : ``(D1, D2)`` scaled,
    or None; anchors_s : ``(indices, targets (k, nV, 3))`` scaled, or None
    (the weight is ``SequenceOptions.anchor_weight``).
    """

    P: np.ndarray
    Ps: np.ndarray
    F: np.ndarray
    grid_shape: Optional[Tuple[int, int]]
    scale: float
    handle_s: Optional[tuple]
    derivatives_s: Optional[tuple]
    anchors_s: Optional[tuple] = None

    @property
    def shape(self) -> Tuple[int, int]:
        return self.Ps.shape[0], self.Ps.shape[1]


def prepare_input(P, F, grid_shape, options: SequenceOptions, handle=None,
                  derivatives=None, anchors=None) -> SequenceInput:
    """Scale positions ``P`` (N, nV, 3), the handle ``(i, j, distances)``,
    the derivatives ``(velocities, accelerations)`` and the anchors
    ``(indices, targets)`` (input units)."""
    P = np.asarray(P, dtype=np.float64)
    F = np.asarray(F)
    N = P.shape[0]
    if not 0 <= options.reference < N:
        raise MeshError(f"reference position {options.reference} outside 0..{N - 1}")
    s = mesh_scale(P[options.reference], F)
    hs = None
    if handle is not None:
        hs = (int(handle[0]), int(handle[1]), np.asarray(handle[2], dtype=np.float64) / s)
    ds = None
    if derivatives is not None:
        d1 = np.asarray(derivatives[0], dtype=np.float64) / s
        d2 = None if derivatives[1] is None else np.asarray(derivatives[1], dtype=np.float64) / s
        ds = (d1, d2)
    an = None
    if anchors is not None:
        an = (np.asarray(anchors[0], dtype=np.int64), np.asarray(anchors[1], dtype=np.float64) / s)
    return SequenceInput(P, P / s, F, grid_shape, s, hs, ds, an)


def sequence_input(mesh) -> MeshSequence:
    """A QuadMesh or MeshSequence as a MeshSequence (one position for a mesh)."""
    if isinstance(mesh, MeshSequence):
        return mesh
    if isinstance(mesh, QuadMesh):
        return MeshSequence(mesh.V[None], mesh.F, mesh.grid_shape)
    raise MeshError(f"expected a QuadMesh or MeshSequence, got {type(mesh).__name__}")


def check_handle(F, nV: int, i: int, j: int) -> None:
    """Handle vertices must exist, differ and share no face (3.5.2)."""
    for v in (i, j):
        if not 0 <= v < nV:
            raise MeshError(f"handle vertex {v} outside 0..{nV - 1}")
    if i == j:
        raise MeshError(f"handle vertices must differ, got ({i}, {j})")
    F = np.asarray(F)
    both = np.flatnonzero((F == i).any(axis=1) & (F == j).any(axis=1))
    if both.size:
        raise MeshError(f"handle vertices ({i}, {j}) lie in one face ({int(both[0])}): "
                        "their distance is fixed by that face (3.5.2)")
