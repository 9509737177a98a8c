"""The checkerboard-isometry residual of equation (8) (paper 2.2.1).

For corresponding faces ``v0..v3`` and ``v0'..v3'`` the three conditions of (8)
are ``|v0 - v2|^2 = |v0' - v2'|^2``, ``|v1 - v3|^2 = |v1' - v3'|^2`` and
``<v0 - v2, v1 - v3> = <v0' - v2', v1' - v3'>``: the inscribed parallelograms of
edge midpoints are congruent.  The residual is reported absolute (squared
length units) and relative to the face's mean squared diagonal length in ``M``,
so that it compares across grid steps: a sampled smooth isometry gives a
relative residual of order h^2 (the diagonals' central-difference error).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .pairs import SurfacePair

__all__ = ["IsometryResidual", "checkerboard_residual", "face_diagonals"]


@dataclass(frozen=True)
class IsometryResidual:
    """Residual of (8) per face.

    absolute : (nF, 3) float, the three differences of (8) (M minus M');
    relative : (nF,) float, ``max |absolute|`` over the face's mean squared
    diagonal length in M; max_relative, mean_relative : float.
    """

    absolute: np.ndarray
    relative: np.ndarray
    max_relative: float
    mean_relative: float


def face_diagonals(V: np.ndarray, F: np.ndarray):
    """The diagonals ``v0 - v2`` and ``v1 - v3`` of each face, (nF, 3) each."""
    return V[F[:, 0]] - V[F[:, 2]], V[F[:, 1]] - V[F[:, 3]]


def _invariants(V, F):
    d1, d2 = face_diagonals(V, F)
    return np.stack([np.einsum("ij,ij->i", d1, d1), np.einsum("ij,ij->i", d2, d2),
                     np.einsum("ij,ij->i", d1, d2)], axis=1)


def checkerboard_residual(pair: SurfacePair) -> IsometryResidual:
    """Residual of the checkerboard isometry (8) between ``pair.V0`` and ``pair.V1``."""
    g0, g1 = _invariants(pair.V0, pair.F), _invariants(pair.V1, pair.F)
    absolute = g0 - g1
    scale = 0.5 * (g0[:, 0] + g0[:, 1])  # > 0: MeshSequence rejects degenerate faces
    relative = np.max(np.abs(absolute), axis=1) / scale
    return IsometryResidual(absolute, relative, float(relative.max()), float(relative.mean()))
