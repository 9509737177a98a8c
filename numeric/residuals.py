"""Residual blocks: the constraints (10), (11), (15), (17)-(20) and the handle
constraint of 3.5.2, each with an analytic sparse Jacobian.

Every constraint of the paper is a residual *block*: it evaluates the unweighted
constraint values ``c`` (the paper's left-hand sides, which vanish when the
constraint holds) and, on request, the values of its Jacobian ``dc/dz`` on a
sparsity pattern fixed at construction.  Blocks read their variables from one
flat vector ``z`` through integer index arrays: an index array ``X`` of shape
``(nb, nV, 3)`` says that batch member ``b`` has vertex ``i`` at
``z[X[b, i]]``.  A 2-D array ``(nV, 3)`` is promoted to ``nb = 1``.  Batching
lets one block hold e.g. all ``c_len(M_0, M_k)``, ``k = 1..n``, of 3.5.3 and be
evaluated by a few numpy calls: no Python loop over faces, pairs or positions.

Convention for vertex pairs of a face ("v_i, v_j in f" in (10), (15), (20)):
the six unordered pairs of ``f = (v0, v1, v2, v3)`` in the order
``(0,1), (1,2), (2,3), (3,0), (0,2), (1,3)`` (four edges, two diagonals); a
pair shared by two faces is counted once per face, as in the sums of (21).

Symbols (paper -> code): ``v_i`` -> ``X``; ``v'_i`` -> ``Y``; ``\\dot v_i`` ->
``D1``; ``\\ddot v_i`` -> ``D2``; ``n_f`` -> ``N``; ``v_i^*, n_i^*`` ->
``CClose.foot, CClose.normal``.

Weights are not applied here: :class:`numeric.problem.Problem` multiplies the
residuals of a block with weight ``lambda`` by ``sqrt(lambda)``, so that the sum
of squares is the energy (21).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from .errors import MeshError
from .face_geometry import face_pairs
from .tolerances import DIVISION_FLOOR, is_degenerate_length

__all__ = ["face_pairs", "ResidualBlock", "CLen", "CVol", "CFl1", "CFl2", "CFlNorm",
           "CFix", "CClose", "CPlanar", "CNorm", "CHandle", "CVolDot", "CAnchor", "closest_points"]

def _batch(idx: np.ndarray, name: str) -> np.ndarray:
    idx = np.asarray(idx, dtype=np.int64)
    if idx.ndim == 2:
        idx = idx[None]
    if idx.ndim != 3 or idx.shape[2] != 3:
        raise MeshError(f"{name}: index array must have shape (nb, n, 3) or (n, 3), got {idx.shape}")
    return idx


def _same_batch(*arrs):
    nb = {a.shape[0] for a in arrs}
    if len(nb) != 1:
        raise MeshError(f"index arrays have different batch sizes {sorted(nb)}")
    return nb.pop()


class ResidualBlock:
    """A vector of constraint values ``c(z)`` with a fixed Jacobian pattern.

    Subclasses set ``rows``, ``cols`` (the pattern, int64, same length) and
    ``n_residuals`` at construction and implement :meth:`evaluate`.

    Attributes
    ----------
    name : str
        Paper symbol of the constraint (``"c_len"``, ...), used in reports.
    weight : float
        The lambda of (21) that multiplies this block's squares.
    """

    name: str = "block"
    weight: float = 1.0
    n_residuals: int = 0
    rows: np.ndarray
    cols: np.ndarray

    def evaluate(self, z: np.ndarray, jacobian: bool = False):
        """Return ``c`` (n_residuals,) and, if ``jacobian``, the Jacobian
        values (len(rows),) in pattern order (else ``None``)."""
        raise NotImplementedError

    def residuals(self, z: np.ndarray) -> np.ndarray:
        return self.evaluate(z, False)[0]

    def jacobian_values(self, z: np.ndarray) -> np.ndarray:
        return self.evaluate(z, True)[1]

    def update(self, z: np.ndarray) -> None:
        """Recompute data held fixed during one iteration (only c_close has any)."""

    def _pattern(self, cols: np.ndarray) -> None:
        """Set ``rows``/``cols`` from a (n_residuals, k) array of columns."""
        k = cols.shape[-1]
        cols = cols.reshape(-1, k)
        self.n_residuals = cols.shape[0]
        self.rows = np.repeat(np.arange(self.n_residuals, dtype=np.int64), k)
        self.cols = cols.ravel()

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r}, weight={self.weight}, m={self.n_residuals})"


class CLen(ResidualBlock):
    """Isometry of face pairs, (10): ``c_len^ij = ||v_i - v_j||^2 - ||v'_i - v'_j||^2``.

    Parameters
    ----------
    F : (nF, 4) int
        Faces; residuals run over the six pairs of each face (``face_pairs``).
    X, Y : (nb, nV, 3) or (nV, 3) int
        Index arrays of the meshes M (``v``) and M' (``v'``).  ``Y`` may
        repeat one mesh for the whole batch (E_iso(M_0, M_k) of 3.5.3).

    Residual order: batch-major, then face, then pair.
    """

    name = "c_len"

    def __init__(self, F, X, Y, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_len X")
        self.Y = _batch(Y, "c_len Y")
        _same_batch(self.X, self.Y)
        pairs, _ = face_pairs(F)
        self.i, self.j = pairs[:, 0], pairs[:, 1]
        cols = np.concatenate([self.X[:, self.i], self.X[:, self.j],
                               self.Y[:, self.i], self.Y[:, self.j]], axis=2)
        self._pattern(cols)

    def evaluate(self, z, jacobian=False):
        ea = z[self.X[:, self.i]] - z[self.X[:, self.j]]          # (nb, P, 3)
        eb = z[self.Y[:, self.i]] - z[self.Y[:, self.j]]
        c = (np.einsum("bpk,bpk->bp", ea, ea) - np.einsum("bpk,bpk->bp", eb, eb)).ravel()
        if not jacobian:
            return c, None
        ea2, eb2 = 2.0 * ea, 2.0 * eb
        vals = np.concatenate([ea2, -ea2, -eb2, eb2], axis=2).ravel()
        return c, vals


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` for (..., 3) arrays, componentwise: the same values as
    ``np.cross`` without its per-call overhead (axis handling, ``moveaxis``),
    which on the small batches of one LM iteration cost more than the
    arithmetic (measured: 12,844 calls, 1.35 s of a 17a flexion's 8 s CPU)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    # equal shapes (every call of _det_and_grad): the shape itself, without broadcast_shapes' Python
    # (close10, hflex10: ~1,600 calls on flex 5/23l)
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _det_and_grad(P0, P1, P2, P3):
    """``det(a, b, c)`` with ``a = P1-P0``, ``b = P2-P0``, ``c = P3-P0`` and its
    gradients w.r.t. P0..P3 (each (..., 3))."""
    a, b, c = P1 - P0, P2 - P0, P3 - P0
    bxc = _cross(b, c)
    cxa = _cross(c, a)
    axb = _cross(a, b)
    det = np.einsum("...k,...k->...", a, bxc)
    return det, (-(bxc + cxa + axb), bxc, cxa, axb)


class CVol(ResidualBlock):
    """Orientation of faces, (11):
    ``c_vol,f = det(v1-v0, v2-v0, v3-v0) - det(v'1-v'0, v'2-v'0, v'3-v'0)``.

    Parameters as :class:`CLen`; one residual per face (batch-major).
    """

    name = "c_vol"

    def __init__(self, F, X, Y, weight: float = 1.0):
        self.weight = float(weight)
        self.F = np.asarray(F, dtype=np.int64)
        self.X = _batch(X, "c_vol X")
        self.Y = _batch(Y, "c_vol Y")
        _same_batch(self.X, self.Y)
        # the corners' index arrays, composed once (every evaluation read them through two indexings)
        self._cx = [self.X[:, self.F[:, k]] for k in range(4)]
        self._cy = [self.Y[:, self.F[:, k]] for k in range(4)]
        self._pattern(np.concatenate(self._cx + self._cy, axis=2))

    def evaluate(self, z, jacobian=False):
        PX = [z[ix] for ix in self._cx]
        PY = [z[iy] for iy in self._cy]
        dx, gx = _det_and_grad(*PX)
        dy, gy = _det_and_grad(*PY)
        c = (dx - dy).ravel()
        if not jacobian:
            return c, None
        vals = np.concatenate(list(gx) + [-g for g in gy], axis=2).ravel()
        return c, vals


class CFl1(ResidualBlock):
    """1st order infinitesimal flexibility, (15) and (13):
    ``c_fl,1,ij = <v_i - v_j, \\dot v_i - \\dot v_j>`` for the six pairs of each face.

    Parameters: ``F``; ``X`` positions and ``D1`` velocities, index arrays
    (nb, nV, 3).  This is the rigidity matrix (13) applied to ``D1``.
    """

    name = "c_fl,1"

    def __init__(self, F, X, D1, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_fl,1 X")
        self.D1 = _batch(D1, "c_fl,1 D1")
        _same_batch(self.X, self.D1)
        pairs, _ = face_pairs(F)
        self.i, self.j = pairs[:, 0], pairs[:, 1]
        cols = np.concatenate([self.X[:, self.i], self.X[:, self.j],
                               self.D1[:, self.i], self.D1[:, self.j]], axis=2)
        self._pattern(cols)

    def evaluate(self, z, jacobian=False):
        e = z[self.X[:, self.i]] - z[self.X[:, self.j]]
        de = z[self.D1[:, self.i]] - z[self.D1[:, self.j]]
        c = np.einsum("bpk,bpk->bp", e, de).ravel()
        if not jacobian:
            return c, None
        vals = np.concatenate([de, -de, e, -e], axis=2).ravel()
        return c, vals


class CFl2(ResidualBlock):
    """2nd order infinitesimal flexibility, (15):
    ``c_fl,2,ij = <v_i - v_j, \\ddot v_i - \\ddot v_j> + ||\\dot v_i - \\dot v_j||^2``.

    Parameters: ``F``; index arrays ``X``, ``D1``, ``D2`` (nb, nV, 3).
    """

    name = "c_fl,2"

    def __init__(self, F, X, D1, D2, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_fl,2 X")
        self.D1 = _batch(D1, "c_fl,2 D1")
        self.D2 = _batch(D2, "c_fl,2 D2")
        _same_batch(self.X, self.D1, self.D2)
        pairs, _ = face_pairs(F)
        self.i, self.j = pairs[:, 0], pairs[:, 1]
        cols = np.concatenate([self.X[:, self.i], self.X[:, self.j],
                               self.D1[:, self.i], self.D1[:, self.j],
                               self.D2[:, self.i], self.D2[:, self.j]], axis=2)
        self._pattern(cols)

    def evaluate(self, z, jacobian=False):
        e = z[self.X[:, self.i]] - z[self.X[:, self.j]]
        de = z[self.D1[:, self.i]] - z[self.D1[:, self.j]]
        dde = z[self.D2[:, self.i]] - z[self.D2[:, self.j]]
        c = (np.einsum("bpk,bpk->bp", e, dde) + np.einsum("bpk,bpk->bp", de, de)).ravel()
        if not jacobian:
            return c, None
        de2 = 2.0 * de
        vals = np.concatenate([dde, -dde, de2, -de2, e, -e], axis=2).ravel()
        return c, vals


class CFlNorm(ResidualBlock):
    """Normalisation of the velocities, (17):
    ``c_fl,norm = (1/|V|) sum_i ||\\dot v_i||^2 - 1``; one residual per batch member.

    Parameters: ``D1`` index array (nb, nV, 3).
    """

    name = "c_fl,norm"

    def __init__(self, D1, weight: float = 1.0):
        self.weight = float(weight)
        self.D1 = _batch(D1, "c_fl,norm D1")
        self._pattern(self.D1.reshape(self.D1.shape[0], -1))

    def evaluate(self, z, jacobian=False):
        d = z[self.D1]                                             # (nb, nV, 3)
        nV = d.shape[1]
        c = np.einsum("bvk,bvk->b", d, d) / nV - 1.0
        if not jacobian:
            return c, None
        return c, (2.0 / nV * d).ravel()


class CFix(ResidualBlock):
    """Fixing a face's derivatives, (18): ``c_fix,i^m = \\dot v_i`` (m = 1) or
    ``\\ddot v_i`` (m = 2) for the vertices ``v_i`` of the face ``f_0``.

    Parameters: ``vertices`` (k,) int (the vertices of f_0); ``D`` index array
    (nb, nV, 3) of the derivative of order m.  Three residuals per vertex.
    """

    name = "c_fix"

    def __init__(self, vertices, D, weight: float = 1.0, order: int = 1):
        self.weight = float(weight)
        self.name = f"c_fix^{order}"
        self.D = _batch(D, "c_fix D")
        self.vertices = np.asarray(vertices, dtype=np.int64).ravel()
        sel = self.D[:, self.vertices].reshape(-1)
        self.n_residuals = sel.size
        self.rows = np.arange(sel.size, dtype=np.int64)
        self.cols = sel

    def evaluate(self, z, jacobian=False):
        c = z[self.cols]
        if not jacobian:
            return c, None
        return c, np.ones_like(c)


class CHandle(ResidualBlock):
    """Handle-driven flexion, 3.5.2: ``||v_i - v_j||^2 - d^2`` for a chosen
    vertex pair (not in one face) and a target distance ``d`` per batch member.

    Parameters: ``i, j`` vertex indices; ``X`` index array (nb, nV, 3);
    ``distances`` (nb,) the targets ``d_ij``.
    """

    name = "c_handle"

    def __init__(self, i: int, j: int, X, distances, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_handle X")
        self.vi, self.vj = int(i), int(j)
        d = np.asarray(distances, dtype=np.float64).ravel()
        if d.shape[0] != self.X.shape[0]:
            raise MeshError(f"c_handle: {d.shape[0]} distances for {self.X.shape[0]} meshes")
        self.d2 = d * d
        cols = np.concatenate([self.X[:, self.vi], self.X[:, self.vj]], axis=1)  # (nb, 6)
        self._pattern(cols)

    def evaluate(self, z, jacobian=False):
        e = z[self.X[:, self.vi]] - z[self.X[:, self.vj]]           # (nb, 3)
        c = np.einsum("bk,bk->b", e, e) - self.d2
        if not jacobian:
            return c, None
        return c, np.concatenate([2.0 * e, -2.0 * e], axis=1).ravel()


class CPlanar(ResidualBlock):
    """Planarity of faces, (20): ``<v_i - v_j, n_f>`` for the six pairs of each
    face ``f`` with the face normal variable ``n_f``.

    (20) writes ``c_planar^f`` as the sum over the pairs; a sum of signed terms
    cancels (over ordered pairs it is identically zero), so, as the squares in
    (21) intend, each pair is one residual and ``E_geom`` gets
    ``lambda_pl * sum_f sum_{ij in f} <v_i - v_j, n_f>^2``.

    Parameters: ``F``; ``X`` (nb, nV, 3) and ``N`` (nb, nF, 3) index arrays.
    """

    name = "c_planar"

    def __init__(self, F, X, N, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_planar X")
        self.N = _batch(N, "c_planar N")
        _same_batch(self.X, self.N)
        pairs, face = face_pairs(F)
        self.i, self.j, self.f = pairs[:, 0], pairs[:, 1], face
        cols = np.concatenate([self.X[:, self.i], self.X[:, self.j], self.N[:, self.f]], axis=2)
        self._pattern(cols)

    def evaluate(self, z, jacobian=False):
        e = z[self.X[:, self.i]] - z[self.X[:, self.j]]
        n = z[self.N[:, self.f]]
        c = np.einsum("bpk,bpk->bp", e, n).ravel()
        if not jacobian:
            return c, None
        return c, np.concatenate([n, -n, e], axis=2).ravel()


class CNorm(ResidualBlock):
    """Unit face normals, (20): ``c_norm^f = ||n_f||^2 - 1``.

    Parameters: ``N`` index array (nb, nF, 3).
    """

    name = "c_norm"

    def __init__(self, N, weight: float = 1.0):
        self.weight = float(weight)
        self.N = _batch(N, "c_norm N")
        self._pattern(self.N)

    def evaluate(self, z, jacobian=False):
        n = z[self.N]
        c = np.einsum("bfk,bfk->bf", n, n).ravel() - 1.0
        if not jacobian:
            return c, None
        return c, (2.0 * n).ravel()


class CClose(ResidualBlock):
    """Closeness to a reference surface, (19): ``<v_i - v_i^*, n_i^*>`` per vertex,
    with ``v_i^*`` the closest point of the reference mesh Phi and
    ``n_i^* = (v_i - v_i^*)/||v_i - v_i^*||``.

    ``v_i^*`` and ``n_i^*`` are constants of one iteration, recomputed by
    :meth:`update` at every iterate (3.1, "[Tang et al. 2014]"); the
    Jacobian row of vertex ``i`` is then ``n_i^*`` (point-to-plane distance,
    so vertices glide along Phi).  Where ``v_i`` lies on Phi (distance below
    ``DEGENERACY_RELATIVE`` of the reference's size) ``n_i^*`` is the unit normal of the
    reference triangle holding ``v_i^*``.

    (19) writes ``c_close`` as the *sum* of the squares and (21) squares it
    again; as LM residuals we take the per-vertex terms, so that ``E_geom``
    gets ``lambda_cl * sum_i <v_i - v_i^*, n_i^*>^2`` (= ``lambda_cl * c_close``
    of (19)).  A single residual ``c_close`` would have a zero Jacobian at its
    minimum and give LM no direction.

    Parameters
    ----------
    X : (nb, nV, 3) int
        Index arrays of the meshes that must stay close.
    ref_V : (nR, 3) float, ref_F : (nRF, 4) int
        The reference mesh Phi; each quad is split into the triangles
        (0, 1, 2) and (0, 2, 3).
    """

    name = "c_close"

    def __init__(self, X, ref_V, ref_F, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_close X")
        ref_V = np.asarray(ref_V, dtype=np.float64)
        ref_F = np.asarray(ref_F, dtype=np.int64)
        self.tris = np.concatenate([ref_F[:, [0, 1, 2]], ref_F[:, [0, 2, 3]]], axis=0)
        self.ref_V = ref_V
        self._scale = float(np.linalg.norm(ref_V.max(0) - ref_V.min(0))) or 1.0
        self._pattern(self.X)   # (nb, nV, 3): one residual per vertex, 3 columns
        self.foot: Optional[np.ndarray] = None
        self.normal: Optional[np.ndarray] = None

    def update(self, z):
        P = z[self.X].reshape(-1, 3)
        foot, tri = closest_points(P, self.ref_V, self.tris)
        d = P - foot
        dist = np.linalg.norm(d, axis=1)
        T = self.ref_V[self.tris[tri]]
        tn = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
        tn /= np.maximum(np.linalg.norm(tn, axis=1, keepdims=True), DIVISION_FLOOR)
        on = is_degenerate_length(dist, self._scale)
        n = np.where(on[:, None], tn, d / np.where(on, 1.0, dist)[:, None])
        self.foot, self.normal = foot, n

    def evaluate(self, z, jacobian=False):
        if self.foot is None:
            self.update(z)
        P = z[self.X].reshape(-1, 3)
        c = np.einsum("vk,vk->v", P - self.foot, self.normal)
        if not jacobian:
            return c, None
        return c, self.normal.ravel()


def closest_points(P: np.ndarray, V: np.ndarray, T: np.ndarray, chunk: int = 2_000_000):
    """Closest points of triangles ``V[T]`` to the points ``P``.

    Parameters: ``P`` (n, 3) float; ``V`` (m, 3) float; ``T`` (t, 3) int.
    Returns ``(foot, tri)``: ``foot`` (n, 3) the closest points and ``tri``
    (n,) the triangle each lies on.  Brute force over all triangles,
    vectorised (Ericson, *Real-Time Collision Detection*, 5.1.5), in chunks of
    at most ``chunk`` point-triangle pairs; above ``TREE_PAIRS`` pairs over the
    triangles that can be nearest only (:func:`_closest_points_tree`, the same
    answer: ties go to the lowest triangle index in both).
    """
    P = np.asarray(P, dtype=np.float64)
    A, B, C = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
    nT = T.shape[0]
    if P.shape[0] * nT > TREE_PAIRS and nT > TREE_SEEDS:
        return _closest_points_tree(P, A, B, C, chunk)
    step = max(1, chunk // max(nT, 1))
    feet = np.empty_like(P)
    tris = np.empty(P.shape[0], dtype=np.int64)
    for s in range(0, P.shape[0], step):
        p = P[s:s + step, None, :]                                  # (n, 1, 3)
        q = _closest_on_triangles(p, A[None], B[None], C[None])     # (n, t, 3)
        d2 = np.einsum("ntk,ntk->nt", q - p, q - p)
        k = np.argmin(d2, axis=1)
        feet[s:s + step] = q[np.arange(q.shape[0]), k]
        tris[s:s + step] = k
    return feet, tris


#: closest_points: point-triangle pairs above which a KD-tree of the triangles' centroids picks
#: the candidates (measured in the remeshing pipeline, 576 points on 2048 triangles: the brute
#: force took about half of the interpolation's time), and the nearest centroids giving the
#: first upper bound.
TREE_PAIRS = 200_000
TREE_SEEDS = 8
#: Largest padded point-candidate chunk of :func:`_closest_points_tree` (points sorted by their
#: number of candidates, so the padding stays small).
TREE_CHUNK = 20_000


def _closest_points_tree(P, A, B, C, chunk):
    """:func:`closest_points` over candidates: the TREE_SEEDS triangles of nearest centroid give
    an upper bound ``d`` of each point's distance; a triangle can be nearer only if its centroid
    lies within ``d + R`` (R: the largest centroid-to-corner distance), so those (a superset of
    the nearest) are searched exactly, in ascending index order (the brute force's tie rule)."""
    from scipy.spatial import cKDTree
    cen = (A + B + C) / 3.0
    R = float(np.sqrt(max(np.max(np.sum((X - cen) ** 2, axis=1)) for X in (A, B, C))))
    tree = cKDTree(cen)
    _, seeds = tree.query(P, k=TREE_SEEDS)
    q = _closest_on_triangles(P[:, None, :], A[seeds], B[seeds], C[seeds])
    bound = np.sqrt(np.min(np.einsum("ntk,ntk->nt", q - P[:, None], q - P[:, None]), axis=1))
    cands = tree.query_ball_point(P, bound * (1 + 1e-12) + R * (1 + 1e-12) + 1e-300, return_sorted=True)
    feet = np.empty_like(P)
    tris = np.empty(P.shape[0], dtype=np.int64)
    sizes = np.array([len(c) for c in cands])
    order = np.argsort(sizes, kind="stable")
    s, chunk = 0, min(int(chunk), TREE_CHUNK)
    while s < P.shape[0]:                       # chunks of points with about ``chunk`` pairs each
        kmax = int(sizes[order[s]])
        e = s
        while e < P.shape[0] and (e - s + 1) * max(kmax, int(sizes[order[e]])) <= max(chunk, int(sizes[order[e]])):
            kmax = max(kmax, int(sizes[order[e]]))
            e += 1
        idx = order[s:e]
        K = np.empty((idx.size, kmax), dtype=np.int64)
        for r, i in enumerate(idx):
            c = cands[i]
            K[r, :len(c)] = c
            K[r, len(c):] = c[-1]
        p = P[idx, None, :]
        q = _closest_on_triangles(p, A[K], B[K], C[K])
        d2 = np.einsum("ntk,ntk->nt", q - p, q - p)
        k = np.argmin(d2, axis=1)
        feet[idx] = q[np.arange(idx.size), k]
        tris[idx] = K[np.arange(idx.size), k]
        s = e
    return feet, tris


def _closest_on_triangles(p, a, b, c):
    """Closest point on triangle (a, b, c) to p, all broadcast to (..., 3)."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("...k,...k->...", ab, ap)
    d2 = np.einsum("...k,...k->...", ac, ap)
    bp = p - b
    d3 = np.einsum("...k,...k->...", ab, bp)
    d4 = np.einsum("...k,...k->...", ac, bp)
    cp = p - c
    d5 = np.einsum("...k,...k->...", ab, cp)
    d6 = np.einsum("...k,...k->...", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    shape = np.broadcast(d1, va).shape
    out = np.empty(shape + (3,))
    done = np.zeros(shape, dtype=bool)
    tiny = DIVISION_FLOOR

    def put(mask, val):
        nonlocal done
        m = mask & ~done
        if m.any():
            out[m] = np.broadcast_to(val, shape + (3,))[m]
        done = done | m

    put((d1 <= 0) & (d2 <= 0), a)
    put((d3 >= 0) & (d4 <= d3), b)
    put((d6 >= 0) & (d5 <= d6), c)
    v = d1 / np.where(np.abs(d1 - d3) > tiny, d1 - d3, 1.0)
    put((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + v[..., None] * ab)
    w = d2 / np.where(np.abs(d2 - d6) > tiny, d2 - d6, 1.0)
    put((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + w[..., None] * ac)
    den = (d4 - d3) + (d5 - d6)
    w = (d4 - d3) / np.where(np.abs(den) > tiny, den, 1.0)
    put((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), b + w[..., None] * (c - b))
    s = va + vb + vc
    s = np.where(np.abs(s) > tiny, s, 1.0)
    v, w = vb / s, vc / s
    put(np.ones(shape, dtype=bool), a + v[..., None] * ab + w[..., None] * ac)
    return out


_TERMS_VOLDOT = {
    # d/dt det(a, b, c) and d^2/dt^2 det(a, b, c) by multilinearity: (coefficient,
    # derivative level of the a-, b- and c-argument)
    1: ((1.0, (1, 0, 0)), (1.0, (0, 1, 0)), (1.0, (0, 0, 1))),
    2: ((1.0, (2, 0, 0)), (1.0, (0, 2, 0)), (1.0, (0, 0, 2)),
        (2.0, (1, 1, 0)), (2.0, (1, 0, 1)), (2.0, (0, 1, 1))),
}


class CVolDot(ResidualBlock):
    """Derivatives of the face volume (11) along a flexion: order 1
    ``d/dt det(v1-v0, v2-v0, v3-v0)`` (the volume row of the rigidity
    matrix, numeric.infinitesimal) and order 2 ``d^2/dt^2 det(...)`` with
    ``\\dot v = D1``, ``\\ddot v = D2``.

    A rigid face keeps its volume, so both vanish on a rigid-face flexion.
    For a skew face they follow from (15); for a planar face they do not:
    (13) alone lets one vertex move normal to the face plane (a spurious
    "twist", numeric.infinitesimal's module docstring), which these rows
    exclude.  Parameters: ``F``; index arrays ``X``, ``D1`` (and ``D2`` for
    order 2), (nb, nV, 3).  One residual per face (batch-major).
    """

    name = "c_vol'"

    def __init__(self, F, X, D1, D2=None, weight: float = 1.0, order: int = 1):
        if order not in (1, 2) or (order == 2 and D2 is None):
            raise MeshError("CVolDot: order 1 needs D1, order 2 needs D1 and D2")
        self.weight = float(weight)
        self.order = int(order)
        self.name = "c_vol'" if order == 1 else "c_vol''"
        self.F = np.asarray(F, dtype=np.int64)
        levels = [_batch(X, "c_vol' X"), _batch(D1, "c_vol' D1")]
        if order == 2:
            levels.append(_batch(D2, "c_vol'' D2"))
        _same_batch(*levels)
        self.levels = levels
        # the corners' index arrays per level, composed once (every evaluation read them through two indexings)
        self._corners = [[L[:, self.F[:, k]] for k in range(4)] for L in levels]
        self._pattern(np.concatenate([ix for level in self._corners for ix in level], axis=2))

    def evaluate(self, z, jacobian=False):
        abc = []
        for level in self._corners:
            P = [z[ix] for ix in level]
            abc.append((P[1] - P[0], P[2] - P[0], P[3] - P[0]))
        c = 0.0
        grads = [[np.zeros_like(abc[0][0]) for _ in range(3)] for _ in self.levels]
        for coef, (la, lb, lc) in _TERMS_VOLDOT[self.order]:
            u, v, w = abc[la][0], abc[lb][1], abc[lc][2]
            vxw = _cross(v, w)
            c = c + coef * np.einsum("...k,...k->...", u, vxw)
            if jacobian:
                grads[la][0] += coef * vxw
                grads[lb][1] += coef * _cross(w, u)
                grads[lc][2] += coef * _cross(u, v)
        c = np.asarray(c).ravel()
        if not jacobian:
            return c, None
        vals = []
        for ga, gb, gc in grads:
            vals += [-(ga + gb + gc), ga, gb, gc]
        return c, np.concatenate(vals, axis=2).ravel()


class CAnchor(ResidualBlock):
    """Closeness to given positions, a point-to-point form of (19):
    ``c_i = v_i - v_i^target`` (three residuals per vertex) for the meshes of
    the index array ``X`` (nb, nV, 3) against ``targets`` (nb, nV, 3).

    Unlike c_close, a mesh cannot glide along the target surface, nor move
    rigidly: interpolation (3.5.3) anchors its two end meshes to the given
    pair with it, so that the trivial solution (every mesh congruent to
    M_0) is excluded while the weight is positive.
    """

    name = "c_anchor"

    def __init__(self, X, targets, weight: float = 1.0):
        self.weight = float(weight)
        self.X = _batch(X, "c_anchor X")
        self.targets = np.asarray(targets, dtype=np.float64).reshape(self.X.shape)
        self.n_residuals = self.X.size
        self.rows = np.arange(self.X.size, dtype=np.int64)
        self.cols = self.X.ravel()

    def evaluate(self, z, jacobian=False):
        c = (z[self.X] - self.targets).ravel()
        if not jacobian:
            return c, None
        return c, np.ones_like(c)
