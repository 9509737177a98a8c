"""Rigid faces and hinges: fold angles, the spherical 4-bar relation, rigid motions.

The numeric half's own vertex-linkage geometry (``numeric`` never imports
``algebra``; the certifier has an independent implementation).  Used by the
catalogue of known flexible classes (:mod:`numeric.catalog`) to construct
exact flexions and by the tests to check them.

Conventions (paper section 2.2, Appendix A)
-------------------------------------------
- Faces are consistently oriented (:func:`numeric.mesh.grid_faces`); the
  normal of face ``(q0, q1, q2, q3)`` is ``(q2 - q0) x (q3 - q1)`` (for a planar
  convex quad the area normal, right-handed with the vertex order).
- **Fold angle** of an interior edge shared by faces ``f`` and ``g``:
  ``psi = atan2(<n_f x n_g, d>, <n_f, n_g>)`` with unit normals ``n_f, n_g``
  and ``d`` the unit edge direction *as traversed by* ``f``.  Swapping ``f``
  and ``g`` changes both signs, so ``psi`` does not depend on which face comes
  first.  ``psi = 0`` when the faces are coplanar; ``psi > 0`` when the mesh is
  convex on the side the normals point to (a mountain fold when the normals
  point up); ``psi`` in ``(-pi, pi]``; ``nan`` on boundary edges.  For skew
  faces the normals above are the diagonal normals: a numeric indicator, not
  the tetrahedron-triangle angles of the skew Bricard equations.
- **Hinge rotation**: if face ``g`` moves with face ``f`` except for a
  rotation by ``delta`` about their common edge, the rigid motion of ``g`` is
  ``M_g = M_f o Rot(d, delta)`` with ``d`` the edge direction traversed by
  ``f`` (same sign rule as the fold angle).  For planar faces
  ``delta = psi_after - psi_before``.
- **Vertex relation** (the spherical 4-bar, [Izmestiev 2017, Lemma 4.3], the
  T_i of (28)): at a 4-valent vertex with sector angles ``a1`` (the face between
  the edges whose fold variables are ``x`` and ``y``), ``a2`` (next to the edge
  of ``y``), ``a3``, ``a4`` (next to the edge of ``x``), with
  ``x = tan(psi_x / 2)``, ``y = tan(psi_y / 2)`` in the fold convention above::

      [cos(a1-a2-a4) - cos a3] x^2 y^2 + [cos(a1+a2-a4) - cos a3] x^2
    + [cos(a1-a2+a4) - cos a3] y^2 + 4 sin a2 sin a4 x y
    + [cos(a1+a2+a4) - cos a3] = 0 .

  It is symmetric under ``(x, a2) <-> (y, a4)``, so it holds going round the
  vertex either way.  ``tests/test_linkage.py`` checks it on random vertex
  stars built from rotations (not from this formula).
"""
from __future__ import annotations

import numpy as np

from .face_geometry import face_normals
from .mesh import edge_list

__all__ = ["rotation_matrices", "frame_motions", "rigid_fit", "sphere_circle_intersection",
           "vertex_relation_coefficients", "vertex_relation", "interior_edges",
           "fold_angles", "hinge_rotations"]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def rotation_matrices(axis, angle) -> np.ndarray:
    """Rodrigues: rotations by ``angle`` (...,) about unit-normalised ``axis`` (..., 3).

    Returns (..., 3, 3) float64 (right-handed: positive angle turns
    counter-clockwise seen from the tip of ``axis``); complex input gives the analytic continuation
    (complex-step derivatives, numeric.voss_refine).
    """
    dtype = np.complex128 if np.iscomplexobj(axis) or np.iscomplexobj(angle) else np.float64
    k = np.asarray(axis, dtype=dtype)
    k = k / np.sqrt(np.sum(k * k, axis=-1, keepdims=True))      # np.linalg.norm's bits; analytic for complex
    t = np.asarray(angle, dtype=dtype)
    k, t = np.broadcast_arrays(k, t[..., None])
    t = t[..., 0]
    c, s = np.cos(t), np.sin(t)
    K = np.zeros(k.shape[:-1] + (3, 3), dtype=dtype)
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    eye = np.broadcast_to(np.eye(3), K.shape)
    return eye + s[..., None, None] * K + (1.0 - c)[..., None, None] * (K @ K)


def _frames(p0, p1, p2) -> np.ndarray:
    """Orthonormal frames (..., 3, 3) (columns e1, e2, e3) of triangles p0 p1 p2."""
    e1 = _unit(p1 - p0)
    e3 = _unit(np.cross(e1, p2 - p0))
    e2 = np.cross(e3, e1)
    return np.stack([e1, e2, e3], axis=-1)


def frame_motions(tri_ref, tri_cur) -> tuple[np.ndarray, np.ndarray]:
    """Rigid motions ``x -> R x + t`` taking reference triangles onto current ones.

    tri_ref, tri_cur : (..., 3, 3) float, the three points of each triangle.
    Exact (to rounding) when the triangles are congruent: ``p0`` goes to
    ``p0'``, ``p1`` onto the ray ``p0' p1'`` and ``p2`` into the plane.
    Returns ``R`` (..., 3, 3) and ``t`` (..., 3).
    """
    A = np.asarray(tri_ref, dtype=np.float64)
    B = np.asarray(tri_cur, dtype=np.float64)
    Fa = _frames(A[..., 0, :], A[..., 1, :], A[..., 2, :])
    Fb = _frames(B[..., 0, :], B[..., 1, :], B[..., 2, :])
    R = Fb @ np.swapaxes(Fa, -1, -2)
    t = B[..., 0, :] - np.einsum("...ij,...j->...i", R, A[..., 0, :])
    return R, t


def rigid_fit(P_ref, P_cur) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best proper rigid motions (Kabsch) of point sets (..., k, 3) -> (..., k, 3).

    Returns ``R`` (..., 3, 3) with det +1, ``t`` (..., 3) and the RMS
    residual (...,) of ``R p + t`` against the current points.
    """
    A = np.asarray(P_ref, dtype=np.float64)
    B = np.asarray(P_cur, dtype=np.float64)
    ca = A.mean(axis=-2, keepdims=True)
    cb = B.mean(axis=-2, keepdims=True)
    H = np.swapaxes(A - ca, -1, -2) @ (B - cb)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    D = np.zeros(H.shape)
    D[..., 0, 0] = 1.0
    D[..., 1, 1] = 1.0
    D[..., 2, 2] = np.where(d == 0, 1.0, d)
    R = np.swapaxes(Vt, -1, -2) @ D @ np.swapaxes(U, -1, -2)
    t = cb[..., 0, :] - np.einsum("...ij,...j->...i", R, ca[..., 0, :])
    fit = np.einsum("...ij,...kj->...ki", R, A) + t[..., None, :]
    rms = np.sqrt(np.mean(np.sum((fit - B) ** 2, axis=-1), axis=-1))
    return R, t, rms


def sphere_circle_intersection(A, ca, B, cb, sign) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors ``u`` with ``<u, A> = ca`` and ``<u, B> = cb``.

    A, B : (..., 3) unit vectors (not parallel); ca, cb : (...,) cosines;
    sign : (...,) +1 or -1 picks the solution with that sign of
    ``<u, A x B>``.  Returns ``u`` (..., 3) and the discriminant ``s^2``
    (...,): the two circles on the unit sphere meet iff ``s^2 >= 0`` (tangent
    at 0).  Where ``s^2 < 0`` the returned ``u`` is ``nan``.
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    G = np.sum(A * B, axis=-1)
    den = 1.0 - G * G
    p = (ca - cb * G) / den
    q = (cb - ca * G) / den
    s2 = 1.0 - (p * p + q * q + 2.0 * p * q * G)
    N = np.cross(A, B) / np.sqrt(den)[..., None]
    s = np.where(s2 >= 0, np.sqrt(np.abs(s2)), np.nan) * np.sign(sign)
    u = p[..., None] * A + q[..., None] * B + s[..., None] * N
    return u, s2


def vertex_relation_coefficients(a1, a2, a3, a4) -> np.ndarray:
    """Coefficients ``(k22, k20, k02, k11, k00)`` (..., 5) of the vertex relation.

    ``k22 x^2 y^2 + k20 x^2 + k02 y^2 + k11 x y + k00 = 0`` with the sector
    labels and fold convention of the module docstring (unnormalised:
    ``k11 = 4 sin a2 sin a4``; (28) divides by ``k11 / 2``).
    """
    a1, a2, a3, a4 = (np.asarray(a, dtype=np.float64) for a in (a1, a2, a3, a4))
    c3 = np.cos(a3)
    return np.stack([np.cos(a1 - a2 - a4) - c3, np.cos(a1 + a2 - a4) - c3,
                     np.cos(a1 - a2 + a4) - c3, 4.0 * np.sin(a2) * np.sin(a4),
                     np.cos(a1 + a2 + a4) - c3], axis=-1)


def vertex_relation(a1, a2, a3, a4, x, y) -> np.ndarray:
    """Value of the vertex relation at ``x = tan(psi_x/2)``, ``y = tan(psi_y/2)``."""
    k = vertex_relation_coefficients(a1, a2, a3, a4)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    return (k[..., 0] * x * x * y * y + k[..., 1] * x * x + k[..., 2] * y * y
            + k[..., 3] * x * y + k[..., 4])


def interior_edges(F) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Interior edges with their two faces.

    Returns ``E`` (nE, 2) (``E[:, 0] < E[:, 1]``, the order of
    :func:`numeric.mesh.edge_list` restricted to interior edges), ``f``, ``g``
    (nE,) the faces on either side, where ``f`` traverses the edge from
    ``E[:, 0]`` to ``E[:, 1]`` and ``g`` the other way.
    """
    F = np.asarray(F, dtype=np.int64)
    nF = F.shape[0]
    a = F.ravel()
    b = np.roll(F, -1, axis=1).ravel()
    face = np.repeat(np.arange(nF), 4)
    n = int(F.max()) + 1
    key = a * n + b
    order = np.argsort(key)
    skey = key[order]
    E, count = edge_list(F)
    E = E[count == 2]
    fwd = np.searchsorted(skey, E[:, 0] * n + E[:, 1])
    bwd = np.searchsorted(skey, E[:, 1] * n + E[:, 0])
    return E, face[order[fwd]], face[order[bwd]]


def fold_angles(V, F) -> tuple[np.ndarray, np.ndarray]:
    """Signed fold angles of the interior edges (convention of the module docstring).

    V : (..., nV, 3) float (one position or a stack); F : (nF, 4) int.
    Returns ``E`` (nE, 2) and ``psi`` (..., nE) in ``(-pi, pi]``.
    """
    V = np.asarray(V, dtype=np.float64)
    E, f, g = interior_edges(F)
    n = face_normals(V, F)
    nf, ng = n[..., f, :], n[..., g, :]
    d = _unit(V[..., E[:, 1], :] - V[..., E[:, 0], :])
    psi = np.arctan2(np.sum(np.cross(nf, ng) * d, axis=-1), np.sum(nf * ng, axis=-1))
    return E, psi


def hinge_rotations(V_ref, V, F) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation of each face relative to its neighbour about their common edge.

    For each interior edge (faces ``f``, ``g``) the best-fit proper rigid
    motions ``R_f``, ``R_g`` of the two faces from ``V_ref`` (nV, 3) to ``V``
    (..., nV, 3) give ``R_f^T R_g``, a rotation about the reference edge for an
    isometric pair.  Returns ``E`` (nE, 2), ``delta`` (..., nE) its signed angle
    about the edge direction traversed by ``f`` (the hinge convention of the
    module docstring; for planar faces the change of fold angle), and
    ``off_axis`` (..., nE): ``|sin(delta)|`` times the sine of the angle between
    the rotation axis and the edge, i.e. the part of the relative rotation that
    is not a turn about the hinge (0 to rounding for an exact isometry).
    """
    V_ref = np.asarray(V_ref, dtype=np.float64)
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    E, f, g = interior_edges(F)
    R, _, _ = rigid_fit(np.broadcast_to(V_ref[F], V[..., F, :].shape), V[..., F, :])
    Rrel = np.swapaxes(R[..., f, :, :], -1, -2) @ R[..., g, :, :]
    w = 0.5 * np.stack([Rrel[..., 2, 1] - Rrel[..., 1, 2], Rrel[..., 0, 2] - Rrel[..., 2, 0],
                        Rrel[..., 1, 0] - Rrel[..., 0, 1]], axis=-1)
    d = _unit(V_ref[E[:, 1]] - V_ref[E[:, 0]])
    cosang = 0.5 * (np.trace(Rrel, axis1=-2, axis2=-1) - 1.0)
    along = np.sum(w * d, axis=-1)
    delta = np.arctan2(along, cosang)
    off = np.linalg.norm(np.cross(w, d), axis=-1)
    return E, delta, off

