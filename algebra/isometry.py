"""Isometry errors of a sequence of positions (Table 1), orientation, planarity (Table 2).

Definitions (Table 1 of the paper): for two positions M, M' the lengths
``l_ij = |v_i - v_j|`` of all vertex pairs in a face (6 per face) form
vectors ``L``, ``L'``; ``E_2 = |L - L'|_2 / |L|_2`` and
``E_max = max |l_ij - l'_ij| / l_ij``.  For a sequence, position 0 is
compared to each other position: ``E_max`` is the largest value over all of
them and ``E_2`` is the relative l2 error over all of them together
(``sqrt(sum_k |L_k - L_0|^2 / (n |L_0|^2))``, the root mean square of the
per-position values).  Rigid faces also need orientation kept (11): the sign
of ``det(v1 - v0, v2 - v0, v3 - v0)`` of each face must not flip (for planar
faces it is ~0 and carries no information).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .tolerances import ORIENTATION_REL

__all__ = ["Isometry", "isometry_errors", "face_pair_lengths", "face_planarity", "FACE_PAIRS"]

#: The six vertex pairs of a quad face (four edges, two diagonals): c_len (10), Table 1's l_ij.
FACE_PAIRS = np.array([(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)])


def face_pair_lengths(positions, faces):
    """Lengths (N, nF, 6) of the six vertex pairs of every face."""
    P = np.asarray(positions, float)
    Q = P[:, faces]                                    # (N, nF, 4, 3)
    d = Q[:, :, FACE_PAIRS[:, 0]] - Q[:, :, FACE_PAIRS[:, 1]]
    return np.linalg.norm(d, axis=3)


@dataclass(frozen=True)
class Isometry:
    """``E_2``, ``E_max`` (Table 1), per-position ``E_max_per_position`` (N,),
    and ``orientation_flips``: faces whose volume sign (11) changes while its
    magnitude exceeds the planarity noise."""

    E_2: float
    E_max: float
    E_max_per_position: np.ndarray
    orientation_flips: int


def isometry_errors(positions, faces) -> Isometry:
    P = np.asarray(positions, float)
    L = face_pair_lengths(P, faces)
    N = P.shape[0]
    if N < 2:
        return Isometry(0.0, 0.0, np.zeros(N), 0)
    L0 = L[0]
    rel = np.abs(L[1:] - L0) / L0
    per = np.concatenate([[0.0], rel.reshape(N - 1, -1).max(1)])
    e2 = float(np.sqrt(((L[1:] - L0) ** 2).sum() / ((N - 1) * (L0 ** 2).sum())))
    Q = P[:, faces]
    vol = np.linalg.det(np.stack([Q[:, :, 1] - Q[:, :, 0], Q[:, :, 2] - Q[:, :, 0], Q[:, :, 3] - Q[:, :, 0]], -1))
    scale = L0.max(1) ** 3
    sig = np.abs(vol) > ORIENTATION_REL * scale[None]
    s = np.sign(vol)
    flips = int(((s != s[0:1]) & sig & sig[0:1]).any(0).sum())
    return Isometry(e2, float(per.max()), per, flips)


def face_planarity(V, faces) -> np.ndarray:
    """Planarity of each face (Table 2): distance between the two diagonal
    lines over the mean diagonal length (0 for planar faces)."""
    Q = V[faces]
    d1 = Q[:, 2] - Q[:, 0]
    d2 = Q[:, 3] - Q[:, 1]
    n = np.cross(d1, d2)
    nn = np.linalg.norm(n, axis=1)
    dist = np.abs(np.einsum("ij,ij->i", n, Q[:, 1] - Q[:, 0])) / np.where(nn > 0, nn, 1.0)
    mean = 0.5 * (np.linalg.norm(d1, axis=1) + np.linalg.norm(d2, axis=1))
    return dist / mean
