"""Edges of a quad mesh with their faces and a signed fold angle (for FOLD).

Convention (FOLD specification, ``edges_assignment`` / ``edges_foldAngle``):
a *valley* fold points the two face normals into each other, a *mountain*
fold points them away; the fold angle is the deviation from flat, in degrees
in [-180, 180], positive for valleys, negative for mountains, 0 on the
boundary.  The normal of a quad ``(q0, q1, q2, q3)`` is the normalised cross
product of its diagonals ``(q2 - q0) x (q3 - q1)`` (right-hand rule of the
face's orientation; the mean plane of a skew face).  The magnitude is the
angle between the two normals; the sign is that of ``<n_f, c_g - m>`` (face
``g``'s centroid on the normal side of face ``f``: a valley), ``m`` the edge's
midpoint.

This is the angle an origami tool reads; it is not the certifier's fold angle
psi of ``algebra.fold_angles`` (which measures skew faces at the edge's ends),
and ``numeric`` does not import ``algebra``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["mesh_edges", "edge_fold_angles"]

FLAT_DEGREES = 1e-9   # |fold angle| below which an interior edge is assigned "F" (flat)


def mesh_edges(F):
    """Undirected edges and their faces.

    Returns ``E`` (nE, 2) int with ``E[:, 0] < E[:, 1]`` (lexicographic order)
    and ``EF`` (nE, 2) int: the face traversing the edge from ``E[:, 0]`` to
    ``E[:, 1]`` (or the only face) first, the other face or -1.
    """
    F = np.asarray(F, dtype=np.int64)
    a = F.ravel()
    b = np.roll(F, -1, axis=1).ravel()
    face = np.repeat(np.arange(F.shape[0]), F.shape[1])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = int(F.max()) + 1
    keys, inv = np.unique(lo * n + hi, return_inverse=True)
    E = np.stack([keys // n, keys % n], axis=1)
    EF = np.full((E.shape[0], 2), -1, dtype=np.int64)
    fwd = a < b
    EF[inv[fwd], 0] = face[fwd]
    EF[inv[~fwd], 1] = face[~fwd]
    only_back = EF[:, 0] < 0                     # boundary edge traversed b -> a: move it first
    EF[only_back, 0], EF[only_back, 1] = EF[only_back, 1], -1
    return E, EF


def _normals(V, F):
    Q = V[F]
    n = np.cross(Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 1])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def edge_fold_angles(V, F, E=None, EF=None):
    """Signed fold angle (degrees) of every edge of ``mesh_edges`` order; 0 on the boundary."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if E is None or EF is None:
        E, EF = mesh_edges(F)
    out = np.zeros(E.shape[0])
    inner = EF[:, 1] >= 0
    f, g = EF[inner, 0], EF[inner, 1]
    N = _normals(V, F)
    C = V[F].mean(axis=1)
    mid = 0.5 * (V[E[inner, 0]] + V[E[inner, 1]])
    cosang = np.clip(np.einsum("ij,ij->i", N[f], N[g]), -1.0, 1.0)
    side = np.einsum("ij,ij->i", N[f], C[g] - mid)
    out[inner] = np.degrees(np.arccos(cosang)) * np.where(side >= 0, 1.0, -1.0)
    return out
