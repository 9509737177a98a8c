"""Per-face geometry shared by the numeric half: the six vertex pairs of a
face, face normals and the mean edge length.

- :data:`FACE_PAIRS`: the six vertex pairs of a quad face ``(q0, q1, q2, q3)``,
  the four edges then the two diagonals.  c_len (10) constrains all six
  distances (they fix a face up to a rigid motion and its mirror image, which
  c_vol (11) excludes); the rigidity matrix (13) has one row per pair.
- :func:`face_normals`: unit diagonal normals ``(q2 - q0) x (q3 - q1)``, the
  starts of the normal variables of (20) and the normals of the fold angles.
- :func:`mean_edge_length`: the unit of the scaled problems (every optimisation
  runs on the mesh scaled to mean edge length 1, sec. 5) and of the perturbations
  of the catalogue.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

from .mesh import edge_list
from .tolerances import DIVISION_FLOOR

__all__ = ["FACE_PAIRS", "face_pairs", "face_normals", "mean_edge_length"]

#: The six vertex pairs of a face ``(q0, q1, q2, q3)``: edges 01, 12, 23, 30,
#: then diagonals 02, 13 (local corner indices, (6, 2) int64).
FACE_PAIRS = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]], dtype=np.int64)


def face_pairs(F: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The six vertex pairs of every face (:data:`FACE_PAIRS`).

    Returns ``(pairs, face)``: ``pairs`` (6*nF, 2) int64 vertex indices and
    ``face`` (6*nF,) int64 the face each pair belongs to (pairs of face ``f``
    are rows ``6f .. 6f+5``).
    """
    F = np.asarray(F, dtype=np.int64)
    pairs = F[:, FACE_PAIRS].reshape(-1, 2)
    face = np.repeat(np.arange(F.shape[0], dtype=np.int64), 6)
    return pairs, face


def face_normals(P, F) -> np.ndarray:
    """Unit diagonal normals ``(q2 - q0) x (q3 - q1)`` of the faces ``F``
    (nF, 4) for positions ``P`` (..., nV, 3): (..., nF, 3).  A face whose
    diagonals are parallel gets the zero vector."""
    Q = np.asarray(P, dtype=np.float64)[..., np.asarray(F), :]
    n = np.cross(Q[..., 2, :] - Q[..., 0, :], Q[..., 3, :] - Q[..., 1, :])
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), DIVISION_FLOOR)


def mean_edge_length(V, F):
    """Mean length of the edges of ``F`` (nF, 4) (each edge once) for
    positions ``V`` (..., nV, 3): a float for one mesh, (...,) for a stack."""
    E, _ = edge_list(F)
    V = np.asarray(V, dtype=np.float64)
    m = np.mean(np.linalg.norm(V[..., E[:, 0], :] - V[..., E[:, 1], :], axis=-1), axis=-1)
    return float(m) if np.ndim(m) == 0 else m
