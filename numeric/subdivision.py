"""Catmull-Clark subdivision of quad meshes as a sparse linear map (paper section 4.2).

The coarse-to-fine pipeline of section 4.2 (Figs. 16-18, 20; Table 1 rows
16a-b, 17a-c, 18a-c, 20a-b) refines a sequence of mutually isometric
positions by Catmull-Clark subdivision and re-optimises them.  Subdivision
is linear in the vertex positions, so one sparse matrix ``S`` (n_fine,
n_coarse) subdivides every position of a sequence, and their velocities and
accelerations (15), at once: ``V_fine = S @ V``.

Rules (Catmull & Clark 1978, with the usual boundary rules)
-----------------------------------------------------------
- Face point: the centroid of the face's four vertices.
- Edge point, interior edge ``(a, b)`` between faces ``f, g``:
  ``(a + b + c_f + c_g) / 4`` (``c`` the face points), i.e. 3/8 on ``a``
  and ``b`` and 1/16 on each of the other four vertices of ``f`` and ``g``.
- Edge point, boundary edge: the midpoint ``(a + b) / 2``.
- Interior vertex of valence ``n`` (any ``n``: 3, 4, 5, 6, ...):
  ``v' = (n-2)/n v + 1/n^2 sum_j e_j + 1/n^2 sum_j c_j`` with ``e_j`` the
  ``n`` edge neighbours and ``c_j`` the ``n`` face points; for ``n = 4`` the
  weights 9/16 (vertex), 3/32 (edge neighbours), 1/64 (diagonal vertices).
- Boundary vertex in two or more faces: the cubic B-spline curve rule
  ``v' = 1/8 b_0 + 6/8 v + 1/8 b_1`` with ``b_0, b_1`` its two neighbours
  along the boundary; boundary curves are thus subdivided as cubic B-splines
  on their own, independently of the interior.
- Corner (boundary vertex in a single face): fixed, ``v' = v``.  So the
  boundary polygon is an endpoint-interpolating B-spline between corners,
  and a rectangular grid keeps its four corner vertices.

Fine mesh numbering
-------------------
- General meshes: fine vertices ``[old vertices (nV), edge points (nE, in the
  order of numeric.mesh.edge_list), face points (nF)]``; the coarse face
  ``f = (v0, v1, v2, v3)`` becomes the four fine faces ``4f + k`` =
  ``(v_k, e_k, c_f, e_{k-1})`` with ``e_k`` the point of edge
  ``v_k v_{k+1}``: the same orientation as ``f``, so a consistently
  oriented mesh stays consistently oriented.
- Regular grids (``grid_shape = (r, c)`` vertices): the fine mesh is the
  ``(2r-1) x (2c-1)`` vertex grid with the numbering of :mod:`numeric.mesh`
  (coarse vertex ``(i, j)`` becomes fine ``(2i, 2j)``, the point of edge
  ``(i, j)-(i, j+1)`` fine ``(2i, 2j+1)``, the point of face ``(i, j)``
  fine ``(2i+1, 2j+1)``) and faces :func:`numeric.mesh.grid_faces` of the
  fine grid.  If the coarse faces are oriented opposite to ``grid_faces``
  (allowed by ``MeshSequence``), the fine faces are ``grid_faces`` with the
  same reversed orientation ``(v0, v3, v2, v1)``, so orientation is kept.

Counts: ``nV' = nV + nE + nF``, ``nF' = 4 nF``: 16 -> 49 -> 169 vertices for
a 3x3 grid (Table 1 rows 17a-c), 51 -> 165 -> 585 for the 2 x 16 strip
(16a-b), 13 -> 37 -> 121 for the star of 6 quads (20a-b).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy import sparse

from .errors import MeshError
from .memory import check_memory, estimate_refine_memory
from .mesh import MeshSequence, grid_faces
from .topology import connectivity

__all__ = ["Subdivision", "catmull_clark", "subdivide_sequence"]


@dataclass(frozen=True)
class Subdivision:
    """One round of Catmull-Clark subdivision (module docstring for the rules).

    Attributes
    ----------
    S : scipy.sparse.csr_matrix, (n_fine, n_coarse) float64
        Subdivision matrix, ``V_fine = S @ V``; every row sums to 1 (affine
        invariance) and has non-negative entries.  Its arrays are read-only.
    F : (nF_fine, 4) int64
        Faces of the fine mesh, oriented like the coarse faces.
    grid_shape : (rows, cols) or None
        Vertex grid of the fine mesh when the coarse mesh was a grid.
    """

    S: sparse.csr_matrix
    F: np.ndarray
    grid_shape: Optional[tuple] = None

    @property
    def n_coarse(self) -> int:
        return int(self.S.shape[1])

    @property
    def n_fine(self) -> int:
        return int(self.S.shape[0])

    def apply(self, X) -> np.ndarray:
        """Subdivide ``X`` : (n_coarse, d) or (N, n_coarse, d) (positions,
        velocities, ...) in one sparse product; returns (n_fine, d) or
        (N, n_fine, d) float64."""
        X = np.asarray(X, dtype=np.float64)
        if X.ndim == 2 and X.shape[0] == self.n_coarse:
            return np.asarray(self.S @ X)
        if X.ndim == 3 and X.shape[1] == self.n_coarse:
            N, n, d = X.shape
            flat = X.transpose(1, 0, 2).reshape(n, N * d)
            Y = np.asarray(self.S @ flat)
            return np.ascontiguousarray(Y.reshape(self.n_fine, N, d).transpose(1, 0, 2))
        raise MeshError(f"cannot subdivide an array of shape {X.shape}: expected "
                        f"({self.n_coarse}, d) or (N, {self.n_coarse}, d)")


def _grid_permutation(F: np.ndarray, n_vertices: int, edges: np.ndarray,
                      grid_shape) -> tuple[np.ndarray, bool, tuple]:
    """Fine-grid index of every fine vertex in the general numbering, whether
    the coarse faces run like ``grid_faces`` (True) or reversed, and the fine
    grid shape; raises :class:`MeshError` unless ``F`` is the grid's faces."""
    try:
        r, c = (int(x) for x in np.asarray(grid_shape).ravel())
    except (TypeError, ValueError):
        raise MeshError(f"grid_shape must be two integers, got {grid_shape!r}") from None
    nV = r * c
    nF = F.shape[0]
    if r < 2 or c < 2 or nV != n_vertices or nF != (r - 1) * (c - 1):
        raise MeshError(f"faces do not match the regular grid of grid_shape ({r}, {c})")
    I, J = np.divmod(F, c)  # (nF, 4) coarse grid coordinates of the corners
    dI = I - I.min(axis=1, keepdims=True)
    dJ = J - J.min(axis=1, keepdims=True)
    step = np.abs(np.roll(I, -1, axis=1) - I) + np.abs(np.roll(J, -1, axis=1) - J)
    unit = (dI <= 1).all(axis=1) & (dJ <= 1).all(axis=1) & (step == 1).all(axis=1)
    cell = I.min(axis=1) * c + J.min(axis=1)
    if not unit.all() or np.unique(cell).size != nF:
        raise MeshError(f"faces do not match the regular grid of grid_shape ({r}, {c})")
    # signed area in the (x = j, y = i) plane: grid_faces is counter-clockwise
    area = (J * np.roll(I, -1, axis=1) - np.roll(J, -1, axis=1) * I).sum(axis=1)
    forward = bool(area[0] > 0)
    if not ((area > 0) == forward).all():
        raise MeshError("grid faces are not consistently oriented")
    cf = 2 * c - 1
    vI, vJ = np.divmod(np.arange(nV), c)
    eI = edges[:, 0] // c + edges[:, 1] // c
    eJ = edges[:, 0] % c + edges[:, 1] % c
    fI = I.sum(axis=1) // 2
    fJ = J.sum(axis=1) // 2
    fine = np.concatenate([2 * vI * cf + 2 * vJ, eI * cf + eJ, fI * cf + fJ])
    return fine, forward, (2 * r - 1, cf)


def _stencils(conn):
    """The Catmull-Clark weights of every fine point (module docstring) as
    ``(rows, cols, vals)`` lists of arrays: fine point, coarse vertex, weight
    (entries of a fine point summed later), fine points numbered vertices,
    edge points, face points."""
    F = conn.F
    nV, nF = conn.n_vertices, F.shape[0]
    nE = conn.edges.shape[0]
    corner_v = F.ravel()                                   # (4nF,)
    corner_next = np.roll(F, -1, axis=1).ravel()           # head of each half-edge
    corner_face = np.repeat(np.arange(nF), 4)
    face_verts = np.repeat(F, 4, axis=0)                   # (4nF, 4): the face of each corner
    e = conn.corner_edge.ravel()
    inner = conn.edge_faces[e] == 2

    rows, cols, vals = [], [], []

    def add(r, cc, w):
        r, cc = np.broadcast_arrays(np.asarray(r), np.asarray(cc))
        rows.append(r.ravel())
        cols.append(cc.ravel())
        vals.append(np.broadcast_to(np.asarray(w, dtype=np.float64), r.shape).ravel())

    # face points: centroid
    add(nV + nE + corner_face, corner_v, 0.25)
    # interior edge points: per half-edge, 1/16 on the 4 face vertices and
    # 1/8 on the 2 endpoints (two half-edges per edge give 3/8 and 1/16)
    ei = nV + e[inner]
    add(ei[:, None], face_verts[inner], 1.0 / 16.0)
    add(ei[:, None], np.stack([corner_v[inner], corner_next[inner]], axis=1), 0.125)
    # boundary edge points: midpoint
    eb = nV + e[~inner]
    add(eb[:, None], np.stack([corner_v[~inner], corner_next[~inner]], axis=1), 0.5)
    # interior vertices, valence n = number of faces = number of corners:
    # per corner (n-2)/n^2 on v, 1/n^2 on the outgoing edge neighbour and
    # 1/(4 n^2) on each vertex of the face (its face point share)
    iv = ~conn.is_boundary[corner_v]
    v = corner_v[iv]
    n = conn.face_count[v].astype(np.float64)
    add(v, v, (n - 2.0) / n ** 2)
    add(v, corner_next[iv], 1.0 / n ** 2)
    add(v[:, None], face_verts[iv], (0.25 / n ** 2)[:, None])
    # boundary vertices: 1/8, 6/8, 1/8 along the boundary; corners fixed
    corner = conn.is_corner
    smooth_b = conn.is_boundary & ~corner
    bedge = conn.edges[conn.edge_faces == 1]
    for a, b in ((bedge[:, 0], bedge[:, 1]), (bedge[:, 1], bedge[:, 0])):
        keep = smooth_b[a]
        add(a[keep], b[keep], 0.125)
    sb = np.flatnonzero(smooth_b)
    add(sb, sb, 0.75)
    cv = np.flatnonzero(corner)
    add(cv, cv, 1.0)

    return rows, cols, vals


def catmull_clark(F, n_vertices: int, grid_shape=None) -> Subdivision:
    """One round of Catmull-Clark subdivision of a quad mesh as a sparse map.

    Implements the refinement step of the coarse-to-fine pipeline (paper
    section 4.2); rules, boundary treatment and fine numbering in the module
    docstring.

    Parameters
    ----------
    F : (nF, 4) int
        Consistently oriented quads of a manifold mesh (single fans at every
        vertex, see :mod:`numeric.topology`); boundaries and interior
        vertices of any valence are allowed.
    n_vertices : int
        Number of coarse vertices ``nV`` (every one must be in a face).
    grid_shape : (rows, cols), optional
        If given, ``F`` must be the faces of that vertex grid (as in
        ``MeshSequence``) and the fine mesh is numbered as the fine grid.

    Returns
    -------
    Subdivision
        ``S`` (nV + nE + nF, nV) csr, fine faces (4 nF, 4), fine grid shape.

    Raises
    ------
    MeshError
        Non-manifold or badly oriented input (naming the edge or vertex),
        faces that are not the given grid.

    Construction is vectorised over corners and edges (no loop over faces).
    """
    conn = connectivity(F, n_vertices)
    F = conn.F
    nV, nF = conn.n_vertices, F.shape[0]
    nE = conn.edges.shape[0]
    rows, cols, vals = _stencils(conn)
    corner_v = F.ravel()
    corner_face = np.repeat(np.arange(nF), 4)
    e = conn.corner_edge.ravel()
    n_fine = nV + nE + nF
    r = np.concatenate(rows)
    fine_faces = np.stack([corner_v, nV + e,
                           nV + nE + corner_face,
                           nV + conn.corner_edge[:, [3, 0, 1, 2]].ravel()], axis=1)
    fine_shape = None
    if grid_shape is not None:
        perm, forward, fine_shape = _grid_permutation(F, nV, conn.edges, grid_shape)
        r = perm[r]
        fine_faces = grid_faces(*fine_shape)
        if not forward:
            fine_faces = fine_faces[:, [0, 3, 2, 1]]
    S = sparse.csr_matrix((np.concatenate(vals), (r, np.concatenate(cols))),
                          shape=(n_fine, nV))
    S.sum_duplicates()
    S.sort_indices()
    for arr in (S.data, S.indices, S.indptr):
        arr.flags.writeable = False
    fine_faces = np.ascontiguousarray(fine_faces, dtype=np.int64)
    fine_faces.flags.writeable = False
    return Subdivision(S=S, F=fine_faces, grid_shape=fine_shape)


def subdivide_sequence(seq: MeshSequence, rounds: int = 1, memory_limit: Optional[int] = None) -> MeshSequence:
    """Catmull-Clark subdivide every position of a sequence, ``rounds`` times.

    Every position, velocity and acceleration (15) is mapped by the SAME
    matrix ``S`` of each round (derivatives of a subdivided flexion are the
    subdivided derivatives, since ``S`` is linear and constant).  The grid
    shape is kept for grid input ((r, c) -> (2r-1, 2c-1) per round).  The
    subdivided positions are no longer isometric in general (section 4.2:
    subdivision destroys flexibility, optimisation restores it).

    Parameters
    ----------
    seq : MeshSequence
    rounds : int >= 0
    memory_limit : int, optional
        Bytes the result may use (default: MemAvailable of /proc/meminfo).

    Returns
    -------
    MeshSequence
        ``meta`` is a copy of ``seq.meta`` with ``catmull_clark_rounds``
        increased by ``rounds``.

    Raises
    ------
    MeshError
        Bad ``rounds``, non-manifold faces, or a result that would not fit
        in memory (the message gives the estimate).
    """
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 0:
        raise MeshError(f"rounds must be a non-negative integer, got {rounds!r}")
    rounds = int(rounds)
    n_fields = (seq.velocities is not None) + (seq.accelerations is not None)
    est = estimate_refine_memory(seq.faces, seq.n_vertices, rounds, seq.n_positions,
                                 flexion_order=n_fields)
    check_memory(est, available=memory_limit, include_optimisation=False)
    F, gs = seq.faces, seq.grid_shape
    arrays = {"positions": seq.positions, "velocities": seq.velocities,
              "accelerations": seq.accelerations}
    for _ in range(rounds):
        sub = catmull_clark(F, arrays["positions"].shape[1], gs)
        arrays = {k: (None if X is None else sub.apply(X)) for k, X in arrays.items()}
        F, gs = sub.F, sub.grid_shape
    meta = dict(seq.meta)
    meta["catmull_clark_rounds"] = int(meta.get("catmull_clark_rounds", 0)) + rounds
    return MeshSequence(arrays["positions"], F, gs, velocities=arrays["velocities"],
                        accelerations=arrays["accelerations"], meta=meta)
