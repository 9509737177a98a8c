"""Quality metrics of Tables 1 and 2.

Isometry (Table 1): for the distances ``l_ij = ||v_i - v_j||`` of the vertex
pairs that lie in a common face (each such pair once: four edges and two
diagonals per face, shared edges not repeated), with ``L`` for M_0 and ``L'``
for M_k,

    E_2 = ||L - L'||_2 / ||L||_2,      E_max = max |l_ij - l'_ij| / l_ij .

"In figures with multiple instances M_0, ..., M_n of a flexing mesh, we compare
M_0 to M_1, ..., M_n": ``E_max`` is the maximum over k, and ``E_2`` is the
relative l2 error of the stacked vectors ``(L'_1, ..., L'_n)`` against
``(L, ..., L)`` (= the root mean square over k of the per-position E_2); the
per-position values are returned too.

Planarity (Table 2): distance between the two diagonal lines of a face divided
by the mean length of its two diagonals.  Closeness (Table 2): distance of each
vertex to the reference surface divided by the reference's bounding box
diagonal.  Both reported as l2 average (root mean square) and maximum.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MeshError
from .face_geometry import face_pairs
from .residuals import closest_points
from .tolerances import DIVISION_FLOOR

__all__ = ["IsometryMetrics", "isometry_metrics", "face_pair_list", "face_planarity", "planarity", "closeness",
           "rigid_deviation", "corner_sines"]


#: The last few face arrays' pair lists (:func:`face_pair_list`): the polish and the continuation's
#: corrector measure E_max of the same faces at every iteration (84 np.unique calls, 10 % of 5/23l's
#: continuation in cProfile, notes/close8.md).
_PAIR_LISTS: dict = {}
_PAIR_LISTS_SIZE = 8


def face_pair_list(F: np.ndarray) -> np.ndarray:
    """Unique vertex pairs (i < j) lying in a common face: (nP, 2) int64 (a fresh array; remembered
    for the last few ``F``)."""
    F = np.asarray(F)
    key = (F.shape, F.dtype.str, F.tobytes())
    hit = _PAIR_LISTS.get(key)
    if hit is None:
        pairs, _ = face_pairs(F)
        hit = np.unique(np.sort(pairs, axis=1), axis=0)
        if len(_PAIR_LISTS) >= _PAIR_LISTS_SIZE:
            _PAIR_LISTS.pop(next(iter(_PAIR_LISTS)))
        _PAIR_LISTS[key] = hit
    return hit.copy()


def corner_sines(P, F) -> np.ndarray:
    """``|sin|`` of every corner angle of every face: at corner ``p`` of face
    ``(p, a, b, c)`` the angle between the edges ``p -> a`` and ``p -> c`` (the
    sector angle of the vertex relations (28); for skew faces the angle of the
    corner triangle (p, a, c)).  ``P`` (..., nV, 3), ``F`` (nF, 4); returns
    (..., nF, 4).  Near 0: a corner of 0 or 180 degrees, where a face can turn
    about a straight hinge and the mesh flexes trivially."""
    P = np.asarray(P, dtype=float)
    F = np.asarray(F)
    p = P[..., F, :]                                   # (..., nF, 4, 3)
    a = np.roll(p, -1, axis=-2) - p
    c = np.roll(p, 1, axis=-2) - p
    cr = np.linalg.norm(np.cross(a, c), axis=-1)
    den = np.linalg.norm(a, axis=-1) * np.linalg.norm(c, axis=-1)
    return cr / np.where(den > 0, den, np.inf)


@dataclass(frozen=True)
class IsometryMetrics:
    """E_2 and E_max of Table 1 for positions 1..n against position 0.

    e2, emax : floats over all positions; e2_per_position, emax_per_position :
    (n,) arrays for k = 1..n (empty for a single position).
    """

    e2: float
    emax: float
    e2_per_position: np.ndarray
    emax_per_position: np.ndarray

    def __str__(self):
        return f"E_2 {self.e2:.2e}, E_max {self.emax:.2e}"


def isometry_metrics(positions, F, reference: int = 0) -> IsometryMetrics:
    """Table 1's isometry errors of ``positions`` (N, nV, 3), faces ``F`` (nF, 4).

    ``reference`` is the position playing M_0 (default 0); the others are
    compared with it in their order."""
    P = np.asarray(positions, dtype=np.float64)
    if P.ndim != 3 or P.shape[2] != 3:
        raise MeshError(f"positions must have shape (N, nV, 3), got {P.shape}")
    if not -P.shape[0] <= reference < P.shape[0]:
        raise MeshError(f"reference position {reference} outside 0..{P.shape[0] - 1}")
    pairs = face_pair_list(F)
    L = np.linalg.norm(P[:, pairs[:, 0]] - P[:, pairs[:, 1]], axis=2)   # (N, nP)
    L0, Lk = L[reference], np.delete(L, reference % P.shape[0], axis=0)
    if Lk.shape[0] == 0:
        return IsometryMetrics(0.0, 0.0, np.zeros(0), np.zeros(0))
    diff = Lk - L0
    e2k = np.linalg.norm(diff, axis=1) / np.linalg.norm(L0)
    emaxk = np.max(np.abs(diff) / L0, axis=1)
    e2 = float(np.sqrt(np.sum(diff * diff) / (Lk.shape[0] * np.sum(L0 * L0))))
    return IsometryMetrics(e2, float(emaxk.max()), e2k, emaxk)


def face_planarity(V, F) -> np.ndarray:
    """Planarity of each face (Table 2): the distance of its two diagonal
    lines over the mean length of its diagonals, (nF,) float (0: planar)."""
    Q = np.asarray(V, dtype=np.float64)[np.asarray(F)]
    d1 = Q[:, 2] - Q[:, 0]
    d2 = Q[:, 3] - Q[:, 1]
    n = np.cross(d1, d2)
    nn = np.linalg.norm(n, axis=1)
    w = Q[:, 1] - Q[:, 0]
    dist = np.abs(np.einsum("fk,fk->f", w, n)) / np.maximum(nn, DIVISION_FLOOR)
    mean_diag = 0.5 * (np.linalg.norm(d1, axis=1) + np.linalg.norm(d2, axis=1))
    return dist / mean_diag


def planarity(V, F):
    """Planarity of faces (Table 2): ``(rms, max)`` of :func:`face_planarity`."""
    p = face_planarity(V, F)
    return float(np.sqrt(np.mean(p * p))), float(p.max())


def closeness(V, ref_V, ref_F):
    """Closeness to a reference (Table 2): ``(rms, max)`` of vertex distances to
    the reference mesh over its bounding box diagonal."""
    ref_V = np.asarray(ref_V, dtype=np.float64)
    ref_F = np.asarray(ref_F, dtype=np.int64)
    tris = np.concatenate([ref_F[:, [0, 1, 2]], ref_F[:, [0, 2, 3]]], axis=0)
    foot, _ = closest_points(np.asarray(V, dtype=np.float64), ref_V, tris)
    d = np.linalg.norm(np.asarray(V) - foot, axis=1) / np.linalg.norm(ref_V.max(0) - ref_V.min(0))
    return float(np.sqrt(np.mean(d * d))), float(d.max())


def rigid_deviation(positions, reference: int = 0) -> np.ndarray:
    """How far each position is from a rigid motion of the reference position.

    For each position ``P_k`` (N, nV, 3): the root mean square vertex distance
    after the best proper rigid alignment onto ``P_ref`` (Kabsch), divided by
    the bounding box diagonal of ``P_ref``.  Zero means congruent (a trivial
    flexion, 2.2.3); returns (N,) float.
    """
    P = np.asarray(positions, dtype=np.float64)
    R0 = P[reference] - P[reference].mean(0)
    Q = P - P.mean(1, keepdims=True)
    H = np.einsum("nvi,vj->nij", Q, R0)                  # (N, 3, 3)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("nij,njk->nik", U, Vt)))
    D = np.ones((P.shape[0], 3))
    D[:, 2] = d
    Rot = np.einsum("nij,nj,njk->nik", U, D, Vt)         # Q_k @ Rot_k ~ R0
    A = np.einsum("nvi,nij->nvj", Q, Rot)
    rms = np.sqrt(np.mean(np.sum((A - R0) ** 2, axis=2), axis=1))
    return rms / np.linalg.norm(P[reference].max(0) - P[reference].min(0))
