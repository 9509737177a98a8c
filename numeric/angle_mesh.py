"""A planar-faced grid mesh from its sector angles and fold angles (paper 4.3.2).

For meshes with planar faces flexibility depends only on the angles at the
vertices (section 4.3.2, [Schief et al. 2008, Th. 3.1]).  This module realises
a regular grid mesh with planar faces from

- the four sector angles at every interior vertex,
- the fold angles of all interior edges, and
- a few edge lengths (the Combescure freedom: the lengths along row 1 and
  column 1 and the lengths of the edges leading to the boundary),

by an explicit construction (no optimisation): each interior vertex star is
built as a spherical 4-bar from two of its folds, the stars are glued along
their common edges, and the vertices follow by intersecting rays inside the
faces.  Keeping the angles and lengths and changing the folds along a curve on
which every vertex star still closes gives an exact flexion (this is how the
catalogue builds discrete Voss nets, :func:`numeric.catalog.voss_net`).
Derivatives of the positions: complex input to :func:`planar_mesh_positions`
(complex step, a batch of directions at once), or forward mode in real
arithmetic, :func:`planar_mesh_tangents` (hand-written: jax / autograd would
need the march rewritten in their array types and are not dependencies).

Conventions
-----------
Vertex grid ``(m, n)``, vertex ``(i, j)`` at index ``i*n + j``, faces as
:func:`numeric.mesh.grid_faces`.  Interior vertices ``1 <= i <= m-2``,
``1 <= j <= n-2``.  At an interior vertex the four edges are *right*
``(i, j+1)``, *down* ``(i+1, j)``, *left* ``(i, j-1)``, *up* ``(i-1, j)``, and
``sectors[i-1, j-1] = (s_rd, s_dl, s_lu, s_ur)`` are the angles of the faces
``(i, j)``, ``(i, j-1)``, ``(i-1, j-1)``, ``(i-1, j)`` at that vertex (the
faces between right/down, down/left, left/up and up/right).  Fold angles
follow :mod:`numeric.linkage` (0 when coplanar, positive when convex towards
the face normals).  ``row_folds[..., i-1, j]`` is the fold of the row edge
``(i, j)-(i, j+1)`` (``1 <= i <= m-2``, ``0 <= j <= n-2``) and
``col_folds[..., i, j-1]`` that of the column edge ``(i, j)-(i+1, j)``
(``0 <= i <= m-2``, ``1 <= j <= n-2``).  Leading batch axes of the folds give
several positions at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MeshError
from .linkage import rotation_matrices

__all__ = ["AngleMesh", "planar_mesh_from_angles", "planar_mesh_positions", "planar_mesh_tangents", "vertex_stars"]


@dataclass(frozen=True)
class AngleMesh:
    """Result of :func:`planar_mesh_from_angles`.

    positions : (..., m*n, 3) float64, vertex ``(0, 0)`` of the star frame at
        the origin-independent place the construction puts it.
    grid_shape : (m, n) vertices.
    vertex_closure : max over vertices of the star closure defects (radians):
        the angle of the left/up face against its sector angle and the
        computed left/up folds against the given ones.  Consistent input gives
        rounding; larger values mean the data is not a realisable mesh.
    frame_closure : max mismatch of the glued star frames around the faces
        (0 to rounding iff the angles of every interior face sum to 2 pi).
    ray_gap : max distance, relative to the mean edge length, between the two
        rays whose intersection places an interior vertex (rounding for
        consistent input).
    """

    positions: np.ndarray
    grid_shape: tuple
    vertex_closure: float
    frame_closure: float
    ray_gap: float


def _unit(v):
    return v / np.sqrt(np.sum(v * v, axis=-1, keepdims=True))     # np.linalg.norm's bits; analytic for complex


def _cross(a, b):
    """``np.cross(a, b)`` over the last axis (length 3): the same products and differences (the same bits),
    without np.cross's axis handling (a third of the march's Python time at 9 x 65 vertices)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _re(x):
    """The real part of complex-step input (the closure checks), ``x`` itself otherwise."""
    return x.real if np.iscomplexobj(x) else x


def _as_float(x):
    """float64 array, or complex128 for complex-step input (derivatives by ``Im f(z + ih) / h``)."""
    return np.asarray(x, dtype=np.complex128 if np.iscomplexobj(x) else np.float64)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _rotations_about_x(angle):
    """``rotation_matrices((1, 0, 0), angle)`` (numeric.linkage, Rodrigues), the axis's cross-product matrix
    ``K`` and ``K @ K`` made once instead of once per matrix: the same elementwise operations on the same
    values per matrix (``K`` and ``K @ K`` are exact: 0 and +-1), the same bits (tests/test_voss_stars7.py)."""
    dtype = np.complex128 if np.iscomplexobj(angle) else np.float64
    k = np.array([1.0, 0.0, 0.0], dtype=dtype)
    k = k / np.sqrt(np.sum(k * k, axis=-1, keepdims=True))
    K = np.zeros((3, 3), dtype=dtype)
    K[0, 1], K[0, 2] = -k[2], k[1]
    K[1, 0], K[1, 2] = k[2], -k[0]
    K[2, 0], K[2, 1] = -k[1], k[0]
    t = np.asarray(angle, dtype=dtype)
    c, s = np.cos(t), np.sin(t)
    return np.eye(3) + s[..., None, None] * K + (1.0 - c)[..., None, None] * (K @ K)


def _mv(A, x):
    return np.einsum("...ij,...j->...i", A, x)


def _column(A, j):
    """``_mv(A, e_j)`` for the unit vector ``e_j`` (+x or +z of the star frames), without the products: for
    finite ``A`` the same bits (einsum's sum ``0 + a_0 e_0 + a_1 e_1 + a_2 e_2`` adds exact zeros to ``a_j``,
    and turns a -0 into +0, as ``+ 0.0`` does; tests/test_voss_stars7.py)."""
    return A[..., :, j] + 0.0


def _star_axes(sectors, fold_right, fold_down):
    """The inputs of :func:`vertex_stars` broadcast, and its fixed vectors: ``(s, xr, xd, zero, ez, r, d)``."""
    s = _as_float(sectors)
    xr = _as_float(fold_right)
    xd = _as_float(fold_down)
    shape = np.broadcast_shapes(s.shape[:-1], xr.shape, xd.shape)
    s = np.broadcast_to(s, shape + (4,))
    xr = np.broadcast_to(xr, shape)
    xd = np.broadcast_to(xd, shape)
    zero = np.zeros(shape)
    one = np.ones(shape)
    ez = np.stack([zero, zero, one], axis=-1)
    r = np.stack([one, zero, zero], axis=-1)
    d = np.stack([np.cos(s[..., 0]), np.sin(s[..., 0]), zero], axis=-1)
    return s, xr, xd, zero, ez, r, d


def _star_up(s, xr, zero):
    """The up edge ``u`` and the normal ``n3`` of face ``(i-1, j)`` of :func:`vertex_stars` (the right fold)."""
    u_flat = np.stack([np.cos(s[..., 3]), -np.sin(s[..., 3]), zero], axis=-1)
    Rr = _rotations_about_x(xr)          # face (i, j) traverses the right edge away from the vertex (+r)
    return _mv(Rr, u_flat), _column(Rr, 2)       # n3 = Rr ez


def _star_left(s, xd, zero, ez, d):
    """The left edge ``l`` and the normal ``n1`` of face ``(i, j-1)`` of :func:`vertex_stars` (the down fold)."""
    l_flat = np.stack([np.cos(s[..., 0] + s[..., 1]), np.sin(s[..., 0] + s[..., 1]), zero], axis=-1)
    Rd = rotation_matrices(-d, xd)       # face (i, j) traverses the down edge towards the vertex (-d)
    return _mv(Rd, l_flat), _mv(Rd, ez)


def vertex_stars(sectors, fold_right, fold_down, *, checks: bool = True):
    """Vertex stars from sector angles and two adjacent folds (spherical 4-bar).

    sectors : (..., 4) ``(s_rd, s_dl, s_lu, s_ur)``; fold_right, fold_down :
    (...,) folds of the right and down edges.  In a local frame where face
    ``(i, j)`` has normal +z and the right edge is +x, returns a dict with unit
    edge directions ``r, d, l, u`` (..., 3), face normals ``n`` (..., 4, 3) of
    the faces ``(i, j), (i, j-1), (i-1, j-1), (i-1, j)``, the closure defect
    ``gap`` = angle(l, u) - s_lu, and the folds ``fold_left``, ``fold_up`` the
    star implies (``checks`` False: without these three, for
    :func:`planar_mesh_positions`, which does not measure closure).
    """
    s, xr, xd, zero, ez, r, d = _star_axes(sectors, fold_right, fold_down)
    l, n1 = _star_left(s, xd, zero, ez, d)
    u, n3 = _star_up(s, xr, zero)
    n0 = ez
    n2 = _unit(_cross(l, u))
    star = {"r": r, "d": d, "l": l, "u": u, "n": np.stack([n0, n1, n2, n3], axis=-2)}
    if not checks:             # the positions only (planar_mesh_positions): no closure checks
        return star
    gap = np.arccos(np.clip(_re(np.sum(l * u, axis=-1)), -1.0, 1.0)) - _re(s[..., 2])
    # face (i, j-1) traverses the left edge towards the vertex; face (i-1, j) the up edge away
    # (gap and the implied folds are closure checks: real parts of complex-step input)
    fold_left = np.arctan2(_re(np.sum(_cross(n1, n2) * (-l), axis=-1)), _re(np.sum(n1 * n2, axis=-1)))
    fold_up = np.arctan2(_re(np.sum(_cross(n3, n2) * u, axis=-1)), _re(np.sum(n3 * n2, axis=-1)))
    return {**star, "gap": gap, "fold_left": fold_left, "fold_up": fold_up}


def _frame(a, b):
    return np.stack([a, b, _cross(a, b)], axis=-1)


def _lengths(x, k, name):
    if x is None:
        return np.ones(k)
    x = np.asarray(x, dtype=np.float64).ravel()
    if x.shape != (k,) or not np.all(np.isfinite(x)) or np.any(x <= 0):
        raise MeshError(f"{name} must be {k} positive lengths, got {x.tolist()}")
    return x


def _glue_frames(st, batch, I, J, closure: bool = True):
    """Rotate the local frames of the vertex stars ``st`` (:func:`vertex_stars`
    on the ``I x J`` interior vertices) into one frame: along row 1 through the
    row edges, then down every column.  Returns the edge directions ``R, D,
    L, U`` in that frame and the frame closure (how far the edges and normals
    not used for gluing disagree)."""
    # glue the star frames: Q[..., a, b] for interior vertex (a+1, b+1)
    Q = np.zeros(batch + (I, J, 3, 3), dtype=st["l"].dtype)
    Q[..., 0, 0, :, :] = np.eye(3)
    r, d, l, u, nn = st["r"], st["d"], st["l"], st["u"], st["n"]

    def mv(A, x):
        return np.einsum("...ij,...j->...i", A, x)

    if not (batch == () and Q.dtype == np.float64 and _glue_row_values(Q, l, nn, J)):
        for b in range(J - 1):  # along row 1 through the row edges
            Fv = _frame(mv(Q[..., 0, b, :, :], r[..., 0, b, :]), mv(Q[..., 0, b, :, :], nn[..., 0, b, 0, :]))
            Fw = _frame(-l[..., 0, b + 1, :], nn[..., 0, b + 1, 1, :])
            Q[..., 0, b + 1, :, :] = Fv @ np.swapaxes(Fw, -1, -2)
    for a in range(I - 1):  # down every column through the column edges
        Fv = _frame(-mv(Q[..., a, :, :, :], d[..., a, :, :]), mv(Q[..., a, :, :, :], nn[..., a, :, 0, :]))
        Fw = _frame(u[..., a + 1, :, :], nn[..., a + 1, :, 3, :])
        Q[..., a + 1, :, :, :] = Fv @ np.swapaxes(Fw, -1, -2)
    R, D, L, U = (mv(Q, x) for x in (r, d, l, u))
    fclose = 0.0
    if not closure:            # the positions only (planar_mesh_positions)
        return R, D, L, U, fclose
    N = np.einsum("...ij,...kj->...ki", Q, nn)
    if J > 1:  # row adjacencies not used for gluing (rows >= 2) and all normals across row edges
        fclose = max(float(np.max(np.linalg.norm(R[..., :, :-1, :] + L[..., :, 1:, :], axis=-1))),
                     float(np.max(np.linalg.norm(N[..., :, :-1, 0, :] - N[..., :, 1:, 1, :], axis=-1))),
                     float(np.max(np.linalg.norm(N[..., :, :-1, 3, :] - N[..., :, 1:, 2, :], axis=-1))))
    if I > 1:
        fclose = max(fclose,
                     float(np.max(np.linalg.norm(D[..., :-1, :, :] + U[..., 1:, :, :], axis=-1))),
                     float(np.max(np.linalg.norm(N[..., :-1, :, 1, :] - N[..., 1:, :, 2, :], axis=-1))))

    return R, D, L, U, fclose


def _glue_row_values(Q, l, nn, J) -> bool:
    """The row-1 gluing of :func:`_glue_frames` for one real net (in place on ``Q`` (I, J, 3, 3)), where its frames
    are finite: every star's right factor ``Fw^T`` in one call (elementwise, the same bits), and the left factor
    ``frame(Q e0, Q e2)`` in Python floats (``Q e_j`` by einsum is ``Q[:, j] + 0`` for finite ``Q``, as
    :func:`_column`; the cross product's products and differences are IEEE double operations either way), so
    the same products go to the same 3 x 3 matmul: the same bits at a quarter of the per-edge numpy calls (the
    Voss fit's residual, numeric.voss_refine: 63 edges on Table 1 row 16b's 9 x 65 net).  False (nothing
    done) where a factor is not finite."""
    FwT = np.swapaxes(_frame(-l[0, 1:, :], nn[0, 1:, 1, :]), -1, -2)
    if not np.all(np.isfinite(FwT)):
        return False
    for b in range(J - 1):
        (a0, _, c0), (a1, _, c1), (a2, _, c2) = Q[0, b].tolist()
        a0, a1, a2, c0, c1, c2 = a0 + 0.0, a1 + 0.0, a2 + 0.0, c0 + 0.0, c1 + 0.0, c2 + 0.0
        Fv = np.array([[a0, c0, a1 * c2 - a2 * c1], [a1, c1, a2 * c0 - a0 * c2], [a2, c2, a0 * c1 - a1 * c0]])
        Q[0, b + 1] = Fv @ FwT[b]
    return True


def _ray_meet(D1, R2, Pa, Pb):
    """The closest points ``p1 = Pa + sd D1``, ``p2 = Pb + tr R2`` of the down ray ``D1`` from ``Pa`` and
    the right ray ``R2`` from ``Pb`` (:func:`_place_vertices`): ``(sd, tr, p1, p2)``."""
    w = Pb - Pa
    g11 = np.sum(D1 * D1, axis=-1)
    g12 = -np.sum(D1 * R2, axis=-1)
    g22 = np.sum(R2 * R2, axis=-1)
    h1 = np.sum(D1 * w, axis=-1)
    h2 = -np.sum(R2 * w, axis=-1)
    det = g11 * g22 - g12 * g12
    sd = (g22 * h1 - g12 * h2) / det
    tr = (g11 * h2 - g12 * h1) / det
    return sd, tr, Pa + sd[..., None] * D1, Pb + tr[..., None] * R2


def _place_vertices(R, D, L, U, lengths, batch, m, n):
    """Vertex positions (batch + (m, n, 3)) from the glued edge directions and
    the free lengths ``(row, col, top, bottom, left, right)``: row 1 and
    column 1 by the given lengths, vertex ``(a+1, b+1)`` where the down ray of
    ``(a, b+1)`` meets the right ray of ``(a+1, b)`` (the midpoint of the
    closest points; their distance over the mean length is the ray gap), the
    boundary rows and columns by the given lengths, corners completing
    parallelograms.  Returns ``(P, ray gap)``."""
    Lr, Lc, Lt, Lb, Ll, Lrt = lengths
    I, J = m - 2, n - 2
    P = np.zeros(batch + (m, n, 3), dtype=np.result_type(R, *lengths))
    if batch == () and P.dtype == np.float64:    # the same sums in order (np.cumsum from P[1, 1] = 0)
        P[1, 1:J + 1] = np.cumsum(np.concatenate([P[1, 1:2], Lr[:, None] * R[0, :J - 1]]), axis=0)
        P[1:I + 1, 1] = np.cumsum(np.concatenate([P[1:2, 1], Lc[:, None] * D[:I - 1, 0]]), axis=0)
    else:
        for b in range(1, J):
            P[..., 1, b + 1, :] = P[..., 1, b, :] + Lr[..., b - 1, None] * R[..., 0, b - 1, :]
        for a in range(1, I):
            P[..., a + 1, 1, :] = P[..., a, 1, :] + Lc[..., a - 1, None] * D[..., a - 1, 0, :]
    scale = float(np.mean(_re(np.concatenate([np.reshape(x, (-1,)) for x in lengths]))))
    gap = 0.0
    if batch == () and P.dtype == np.float64 and I > 1 and J > 1:     # one real net: on anti-diagonal views
        gap = _place_interior_values(R, D, P, I, J, scale)
        _place_boundary(P, (Lt, Lb, Ll, Lrt), (U, D, L, R), I, J)
        return P, gap
    for s in range(2, I + J - 1):  # vertex (a+1, b+1) from the face (a, b), by anti-diagonals a + b = s (each
        a = np.arange(max(1, s - J + 1), min(I - 1, s - 1) + 1)   # needs the diagonal before; the same
        b = s - a                                                  # arithmetic per vertex, the same bits)
        if a.size == 0:                 # a grid of one interior row or column: no interior intersection
            continue
        D1 = D[..., a - 1, b, :]        # down ray of (a, b+1)
        R2 = R[..., a, b - 1, :]        # right ray of (a+1, b)
        sd, tr, p1, p2 = _ray_meet(D1, R2, P[..., a, b + 1, :], P[..., a + 1, b, :])
        bad = (_re(sd) <= 0) | (_re(tr) <= 0)
        if np.any(bad):
            k = int(np.argmax(bad.reshape(-1, a.size).any(axis=0)))
            raise MeshError(f"face ({a[k]}, {b[k]}) does not close with positive edge lengths "
                            f"(vertex ({a[k] + 1}, {b[k] + 1}))")
        for g in np.linalg.norm(p1 - p2, axis=-1).reshape(-1, a.size).max(axis=0):    # per vertex, as the
            gap = max(gap, float(g) / scale)                                        # march (NaN skipped alike)
        P[..., a + 1, b + 1, :] = 0.5 * (p1 + p2)
    _place_boundary(P, (Lt, Lb, Ll, Lrt), (U, D, L, R), I, J)
    return P, gap



def _place_interior_values(R, D, P, I, J, scale) -> float:
    """The interior intersections of :func:`_place_vertices` for one real net (in place on ``P`` (m, n, 3), rows
    and columns 1 placed): the same arithmetic per vertex (:func:`_ray_meet`, its Gram entries for every face in
    one call: elementwise, and a sum over 3 per vertex either way), on the anti-diagonals of :func:`_skewed`
    storage (slices instead of gathers), the gap of every anti-diagonal at once (``max`` skipping NaN, as the
    per-vertex loop); the same bits, ~40 % fewer numpy calls per anti-diagonal.  Returns the ray gap."""
    Y, X = _skewed((), I, J)                     # X[p, q]: interior vertex (p + 1, q + 1)
    X[...] = P[1:I + 1, 1:J + 1]
    Ds, Dg = _skewed((), I, J)
    Rs, Rg = _skewed((), I, J)
    Dg[...], Rg[...] = D, R
    gram = []
    for x, y, sign in ((Dg[:-1, 1:], Dg[:-1, 1:], 1), (Dg[:-1, 1:], Rg[1:, :-1], -1), (Rg[1:, :-1], Rg[1:, :-1], 1)):
        Gs, Gg = _skewed((), I, J, ())
        Gg[1:, 1:] = np.sum(x * y, axis=-1) if sign > 0 else -np.sum(x * y, axis=-1)
        gram.append(Gs)
    G11, G12, G22 = gram
    gap = 0.0
    for t in range(2, I + J - 1):
        lo, hi = max(1, t - J + 1), min(I - 1, t - 1)
        if lo > hi:
            continue
        D1, R2 = Ds[t - 1, lo - 1:hi], Rs[t - 1, lo:hi + 1]     # down ray of (p - 1, q), right ray of (p, q - 1)
        Pa, Pb = Y[t - 1, lo - 1:hi], Y[t - 1, lo:hi + 1]
        g11, g12, g22 = G11[t, lo:hi + 1], G12[t, lo:hi + 1], G22[t, lo:hi + 1]
        w = Pb - Pa
        h1 = np.sum(D1 * w, axis=-1)
        h2 = -np.sum(R2 * w, axis=-1)
        det = g11 * g22 - g12 * g12
        sd = (g22 * h1 - g12 * h2) / det
        tr = (g11 * h2 - g12 * h1) / det
        bad = (sd <= 0) | (tr <= 0)
        if np.any(bad):
            a = lo + int(np.argmax(bad))
            raise MeshError(f"face ({a}, {t - a}) does not close with positive edge lengths "
                            f"(vertex ({a + 1}, {t - a + 1}))")
        p1, p2 = Pa + sd[..., None] * D1, Pb + tr[..., None] * R2
        g = np.fmax.reduce(np.linalg.norm(p1 - p2, axis=-1) / scale)
        if g > gap:                              # NaN skipped, as max(gap, g) vertex by vertex
            gap = float(g)
        Y[t, lo:hi + 1] = 0.5 * (p1 + p2)
    P[1:I + 1, 1:J + 1] = X
    return gap


def _place_boundary(P, lengths, directions, I, J) -> None:
    """The boundary vertices of ``P`` (in place) from the interior ones: the top / bottom / left / right
    rows along their edge directions (``lengths`` = top, bottom, left, right edge lengths; ``directions``
    = U, D, L, R), then each corner closing its face as a parallelogram (its one free choice)."""
    Lt, Lb, Ll, Lrt = lengths
    U, D, L, R = directions
    m, n = P.shape[-3], P.shape[-2]
    P[..., 0, 1:n - 1, :] = P[..., 1, 1:n - 1, :] + Lt[..., :, None] * U[..., 0, :, :]
    P[..., m - 1, 1:n - 1, :] = P[..., m - 2, 1:n - 1, :] + Lb[..., :, None] * D[..., I - 1, :, :]
    P[..., 1:m - 1, 0, :] = P[..., 1:m - 1, 1, :] + Ll[..., :, None] * L[..., :, 0, :]
    P[..., 1:m - 1, n - 1, :] = P[..., 1:m - 1, n - 2, :] + Lrt[..., :, None] * R[..., :, J - 1, :]
    for (ci, cj), (ai, aj) in (((0, 0), (1, 1)), ((0, n - 1), (1, n - 2)),
                               ((m - 1, 0), (m - 2, 1)), ((m - 1, n - 1), (m - 2, n - 2))):
        P[..., ci, cj, :] = P[..., ci, aj, :] + P[..., ai, cj, :] - P[..., ai, aj, :]

def planar_mesh_from_angles(sectors, row_folds, col_folds, *, row_lengths=None,
                            col_lengths=None, top=None, bottom=None, left=None,
                            right=None) -> AngleMesh:
    """Realise a planar-faced grid mesh from sector angles, folds and lengths.

    Parameters
    ----------
    sectors : (m-2, n-2, 4) float, radians in (0, pi)
        Sector angles at the interior vertices (module docstring).
    row_folds : (..., m-2, n-1) float; col_folds : (..., m-1, n-2) float
        Fold angles of the interior row and column edges.
    row_lengths : (n-3,) lengths of the row-1 edges ``(1, j)-(1, j+1)``,
        ``1 <= j <= n-3``; col_lengths : (m-3,) of the column-1 edges
        ``(i, 1)-(i+1, 1)``; top, bottom : (n-2,) lengths of the edges
        ``(0, j)-(1, j)`` and ``(m-2, j)-(m-1, j)``; left, right : (m-2,) of
        ``(i, 0)-(i, 1)`` and ``(i, n-2)-(i, n-1)``.  Default 1.  The corner
        vertices complete their faces to parallelograms.

    The other interior edge lengths follow from the angles: vertex
    ``(i+1, j+1)`` is where the down ray from ``(i, j+1)`` meets the right ray
    from ``(i+1, j)``.  Raises :class:`MeshError` for wrong shapes or when a
    ray intersection has a non-positive length (the data does not close to a
    mesh with these lengths).  Closure defects are reported, not raised: the
    caller decides (the catalogue requires rounding-level values).
    """
    S = np.asarray(sectors, dtype=np.float64)
    if S.ndim != 3 or S.shape[2] != 4 or S.shape[0] < 1 or S.shape[1] < 1:
        raise MeshError(f"sectors must have shape (m-2, n-2, 4) with m, n >= 3, got {S.shape}")
    if not np.all(np.isfinite(S)) or np.any(S <= 0) or np.any(S >= np.pi):
        raise MeshError("sector angles must lie in (0, pi)")
    m, n = S.shape[0] + 2, S.shape[1] + 2
    RF = np.asarray(row_folds, dtype=np.float64)
    CF = np.asarray(col_folds, dtype=np.float64)
    if RF.shape[-2:] != (m - 2, n - 1) or CF.shape[-2:] != (m - 1, n - 2):
        raise MeshError(f"for a {m} x {n} vertex grid row_folds must end in {(m - 2, n - 1)} and "
                        f"col_folds in {(m - 1, n - 2)}, got {RF.shape} and {CF.shape}")
    batch = np.broadcast_shapes(RF.shape[:-2], CF.shape[:-2])
    RF = np.broadcast_to(RF, batch + RF.shape[-2:])
    CF = np.broadcast_to(CF, batch + CF.shape[-2:])
    Lr = _lengths(row_lengths, n - 3, "row_lengths")
    Lc = _lengths(col_lengths, m - 3, "col_lengths")
    Lt, Lb = _lengths(top, n - 2, "top"), _lengths(bottom, n - 2, "bottom")
    Ll, Lrt = _lengths(left, m - 2, "left"), _lengths(right, m - 2, "right")

    xr = RF[..., :, 1:]          # right edge of interior vertex (i, j): row edge (i, j)-(i, j+1)
    xl = RF[..., :, :-1]         # left edge: (i, j-1)-(i, j)
    xd = CF[..., 1:, :]          # down edge: (i, j)-(i+1, j)
    xu = CF[..., :-1, :]         # up edge: (i-1, j)-(i, j)
    st = vertex_stars(S, xr, xd)
    vclose = max(float(np.max(np.abs(st["gap"]), initial=0.0)),
                 float(np.max(np.abs(_wrap(st["fold_left"] - xl)), initial=0.0)),
                 float(np.max(np.abs(_wrap(st["fold_up"] - xu)), initial=0.0)))

    R, D, L, U, fclose = _glue_frames(st, batch, m - 2, n - 2)
    P, gap = _place_vertices(R, D, L, U, (Lr, Lc, Lt, Lb, Ll, Lrt), batch, m, n)
    return AngleMesh(P.reshape(batch + (m * n, 3)), (m, n), vclose, fclose, gap)


def _stars_like_last(S, xr, xd):
    """The vertex stars of a batch (B, I, J) as the gluing of :func:`planar_mesh_positions` reads them
    (:func:`_glue_like_last`): the cells whose inputs equal (bit for bit) those of the last batch element take
    its star, only the others are computed (each cell's star is elementwise in its inputs: the same bits
    either way, tests/test_fit_jacobians.py).  In the Voss fit's complex-step Jacobian every parameter moves
    only the cells after it (the face closure runs down and to the right): about half of the stars.  Returns
    ``(star, moved)``: ``star`` with ``d, u`` and the normal ``n3`` (B, I, J, 3) of :func:`vertex_stars`
    (``r`` and ``n0`` are +x and +z in every star frame), and its ``l`` and ``n1`` only where the gluing
    reads them: ``l_top``, ``n1_top`` (B, J, 3) on interior row 0, ``l_left`` (B, I, 3) on interior column 0
    (the down fold's rotation, half of a star's cost, is needed nowhere else; tests/test_voss_stars7.py)."""
    B, I, J = S.shape[:3]
    s, xr0, xd0, zero, ez, _, d = _star_axes(S[-1], xr[-1], xd[-1])
    l, n1 = _star_left(s, xd0, zero, ez, d)
    u, n3 = _star_up(s, xr0, zero)
    base = {"d": d, "u": u, "n3": n3, "l_top": l[0], "n1_top": n1[0], "l_left": l[:, 0]}
    moved = (S[:-1] != S[-1:]).any(axis=-1) | (xr[:-1] != xr[-1:]) | (xd[:-1] != xd[-1:])
    k, a, b = np.nonzero(moved)
    sm, xrm, xdm, zero, ez, _, d = _star_axes(S[:-1][k, a, b], xr[:-1][k, a, b], xd[:-1][k, a, b])
    u, n3 = _star_up(sm, xrm, zero)
    edge = (a == 0) | (b == 0)                   # the cells whose l and n1 the gluing reads
    e = np.flatnonzero(edge)
    l, n1 = _star_left(sm[e], xdm[e], zero[e], ez[e], d[e])
    top, left = a[e] == 0, b[e] == 0
    some = {"d": d, "u": u, "n3": n3}
    out = {}
    for key, v in some.items():
        full = np.empty((B, I, J, 3), dtype=np.result_type(base[key], v))
        full[:] = base[key]
        full[:-1][k, a, b] = v
        out[key] = full
    for key, v, where, idx in (("l_top", l, top, b), ("n1_top", n1, top, b), ("l_left", l, left, a)):
        full = np.empty((B,) + base[key].shape, dtype=np.result_type(base[key], v))
        full[:] = base[key]
        full[:-1][k[e][where], idx[e][where]] = v[where]
        out[key] = full
    return out, moved


def _first_moved(moved, Ls):
    """Per batch element of a :func:`_stars_like_last` batch (B, I, J), the first row ``r0`` and the first
    column ``c0`` of the interior vertices whose star differs from the last element's (I, J if none; 0, 0 for
    the last element itself, and for an element whose lengths differ from the last's).  Every glued frame,
    edge direction and interior position of vertex ``(a, b)`` with ``a < r0`` or ``b < c0`` depends on
    unmoved stars only (the gluing and the ray intersections run down and to the right)."""
    B, I, J = moved.shape[0] + 1, moved.shape[1], moved.shape[2]
    rows, cols = moved.any(axis=2), moved.any(axis=1)
    r0 = np.where(rows.any(axis=1), np.argmax(rows, axis=1), I)
    c0 = np.where(cols.any(axis=1), np.argmax(cols, axis=1), J)
    other = np.zeros(B - 1, dtype=bool)
    for x in Ls:
        xb = np.broadcast_to(x, (B,) + x.shape[-1:])
        other |= (xb[:-1] != xb[-1:]).any(axis=-1)
    r0, c0 = np.where(other, 0, r0), np.where(other, 0, c0)
    return np.append(r0, 0), np.append(c0, 0)


def _first_moved_lengths(Ls, I, J):
    """:func:`_first_moved` of a batch (B,) of placements on one set of edge directions whose lengths
    ``Ls`` (six arrays (B, k)) differ from the last element's: the interior position of vertex ``(a, b)``
    depends on the row-1 lengths before column ``b`` and the column-1 lengths before row ``a`` only (the
    top, bottom, left, right lengths on no interior vertex)."""
    def first(x, none):                   # first index where x differs from the last element's, per element
        dif = x[:-1] != x[-1:]
        if dif.shape[1] == 0:
            return np.full(dif.shape[0], none)
        return np.where(dif.any(axis=1), np.argmax(dif, axis=1), none)
    jr = first(Ls[0], J) + 1              # row-1 length j places interior vertex (0, j + 1) on
    ic = first(Ls[1], I) + 1              # column-1 length i places interior vertex (i + 1, 0) on
    both = (jr <= J - 1) & (ic <= I - 1)
    r0 = np.where(both, 0, np.where(jr <= J - 1, 0, np.minimum(ic, I)))
    c0 = np.where(both, 0, np.where(jr <= J - 1, jr, np.where(ic <= I - 1, 0, J)))
    return np.append(r0, 0), np.append(c0, 0)


def _glue_like_last(st, B, I, J, r0, c0):
    """:func:`_glue_frames` (no closure) of a batch (B,) whose element ``k`` differs from the last one only
    at interior vertices ``(a, b)``, ``a >= r0[k]`` and ``b >= c0[k]`` (:func:`_first_moved`), on the stars
    of :func:`_stars_like_last`: the frames and directions of the others are copied from the last element,
    each computed one with the arithmetic of :func:`_glue_frames` (the same bits,
    tests/test_fit_jacobians.py).  Returns ``R, D`` (B, I, J, 3) and ``L`` (B, I, 1, 3), ``U`` (B, 1, J, 3):
    the placement reads the left directions on interior column 0 and the up directions on row 0 only."""
    Q = np.empty((B, I, J, 3, 3), dtype=st["u"].dtype)      # every frame is written below
    Q[:, 0, 0, :, :] = np.eye(3)
    d, u, n3 = st["d"], st["u"], st["n3"]
    mv = _mv
    row = np.flatnonzero(r0 == 0)                # the last element is the last index of every selection
    for b in range(J - 1):
        k = row[c0[row] <= b + 1]
        A = Q[k, 0, b, :, :]                     # r = +x and n0 = +z in every star frame
        Fv = _frame(_column(A, 0), _column(A, 2))
        Fw = _frame(-st["l_top"][k, b + 1, :], st["n1_top"][k, b + 1, :])
        Qn = Fv @ np.swapaxes(Fw, -1, -2)
        Q[:, 0, b + 1, :, :] = Qn[-1]
        Q[k, 0, b + 1, :, :] = Qn
    cols = np.arange(J)
    for a in range(I - 1):
        k, b = np.nonzero((r0[:, None] <= a + 1) & (cols[None, :] >= c0[:, None]))
        A = Q[k, a, b, :, :]
        Fv = _frame(-mv(A, d[k, a, b, :]), _column(A, 2))
        Fw = _frame(u[k, a + 1, b, :], n3[k, a + 1, b, :])
        Qn = Fv @ np.swapaxes(Fw, -1, -2)
        Q[:, a + 1, :, :, :] = Qn[-J:]
        Q[k, a + 1, b, :, :] = Qn
    k, a, b = np.nonzero((np.arange(I)[None, :, None] >= r0[:, None, None])
                         & (cols[None, None, :] >= c0[:, None, None]))
    D = np.empty(Q.shape[:-1], dtype=np.result_type(Q, d))
    D[:] = mv(Q[-1], d[-1])
    D[k, a, b] = mv(Q[k, a, b], d[k, a, b])
    out = [_column(Q, 0), D]                     # R = Q r, r = +x: every element (the copies alike)
    kl, al = np.nonzero((np.arange(I)[None, :] >= r0[:, None]) & (c0[:, None] == 0))
    L = np.empty((B, I, 1, 3), dtype=np.result_type(Q, st["l_left"]))
    L[:, :, 0] = mv(Q[-1, :, 0], st["l_left"][-1])
    L[kl, al, 0] = mv(Q[kl, al, 0], st["l_left"][kl, al])
    ku, bu = np.nonzero((r0[:, None] == 0) & (cols[None, :] >= c0[:, None]))
    U = np.empty((B, 1, J, 3), dtype=np.result_type(Q, u))
    U[:, 0] = mv(Q[-1, 0], u[-1, 0])
    U[ku, 0, bu] = mv(Q[ku, 0, bu], u[ku, 0, bu])
    return out + [L, U]


def _place_like_last(R, D, L, U, lengths, B, m, n, r0, c0):
    """:func:`_place_vertices` (no ray gap) of a batch like :func:`_glue_like_last`'s: the interior
    intersections of vertex ``(a, b)`` (interior index) only where ``a >= r0[k]`` and ``b >= c0[k]``, the
    others the last element's; each the arithmetic of :func:`_place_vertices` (the same bits)."""
    Lr, Lc, Lt, Lb, Ll, Lrt = lengths
    I, J = m - 2, n - 2
    P = np.zeros((B, m, n, 3), dtype=np.result_type(R, *lengths))
    for b in range(1, J):
        P[..., 1, b + 1, :] = P[..., 1, b, :] + Lr[..., b - 1, None] * R[..., 0, b - 1, :]
    for a in range(1, I):
        P[..., a + 1, 1, :] = P[..., a, 1, :] + Lc[..., a - 1, None] * D[..., a - 1, 0, :]
    for s in range(2, I + J - 1):
        a = np.arange(max(1, s - J + 1), min(I - 1, s - 1) + 1)
        b = s - a
        k, j = np.nonzero((a[None, :] >= r0[:, None]) & (b[None, :] >= c0[:, None]))
        a_, b_ = a[j], b[j]
        sd, tr, p1, p2 = _ray_meet(D[k, a_ - 1, b_, :], R[k, a_, b_ - 1, :], P[k, a_, b_ + 1, :],
                                   P[k, a_ + 1, b_, :])
        bad = (_re(sd) <= 0) | (_re(tr) <= 0)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise MeshError(f"face ({a_[i]}, {b_[i]}) does not close with positive edge lengths "
                            f"(vertex ({a_[i] + 1}, {b_[i] + 1}))")
        Pn = 0.5 * (p1 + p2)
        P[:, a + 1, b + 1, :] = Pn[-a.size:]
        P[k, a_ + 1, b_ + 1, :] = Pn
    _place_boundary(P, (Lt, Lb, Ll, Lrt), (U, D, L, R), I, J)
    return P


def planar_mesh_positions(sectors, row_folds, col_folds, lengths, *, shared_lengths=None,
                          like_last: bool = False) -> np.ndarray:
    """The positions ``batch + (m*n, 3)`` of :func:`planar_mesh_from_angles`, without its input checks
    and closure measures, every input with leading batch axes and possibly complex: ``sectors``
    (..., m-2, n-2, 4), the folds as there, ``lengths`` the six arrays ``(row, col, top, bottom, left,
    right)``, each (..., k).  Complex input marches the analytic continuation, so one batched march
    gives complex-step derivatives ``Im X(z + i h e_k) / h`` for every parameter ``k`` at once (the Voss
    fit's Jacobian, numeric.voss_refine: one march of a batch instead of one march per parameter).
    Real input gives the same bits as :func:`planar_mesh_from_angles`.  Raises :class:`MeshError` where
    a ray intersection is not positive (on the real parts).

    ``shared_lengths`` (six arrays (K, k), a batch of one axis (B,) above): K more placements with the
    edge directions of the last batch element, returned after the B: ``(B + K, m*n, 3)``.  The directions
    depend on the angles only, so where only the lengths change (the Voss fit's length columns, ~60 % of
    its parameters) the vertex stars and the gluing are done once, and each placement is the same
    arithmetic, the same bits, as a batch element of its own.  ``like_last`` (a batch of one axis): the
    vertex stars of cells whose inputs are the last batch element's are copied from it
    (:func:`_stars_like_last`), and so are the glued frames, directions and interior positions that depend
    on such cells only (each element marched from its first moved row / column: :func:`_glue_like_last`,
    :func:`_place_like_last`; the shared-length placements likewise from their first moved length); the
    same bits (tests/test_voss_submarch.py)."""
    S = _as_float(sectors)
    RF, CF = _as_float(row_folds), _as_float(col_folds)
    Ls = tuple(_as_float(x) for x in lengths)
    m, n = S.shape[-3] + 2, S.shape[-2] + 2
    batch = np.broadcast_shapes(S.shape[:-3], RF.shape[:-2], CF.shape[:-2], *(x.shape[:-1] for x in Ls))
    RF = np.broadcast_to(RF, batch + RF.shape[-2:])
    CF = np.broadcast_to(CF, batch + CF.shape[-2:])
    if like_last and len(batch) == 1 and batch[0] > 1:
        st, moved = _stars_like_last(np.broadcast_to(S, batch + S.shape[-3:]), RF[..., :, 1:], CF[..., 1:, :])
        r0, c0 = _first_moved(moved, Ls)
        R, D, L, U = _glue_like_last(st, batch[0], m - 2, n - 2, r0, c0)
        P = _place_like_last(R, D, L, U, Ls, batch[0], m, n, r0, c0)
    else:
        st = vertex_stars(S, RF[..., :, 1:], CF[..., 1:, :], checks=False)
        R, D, L, U, _ = _glue_frames(st, batch, m - 2, n - 2, closure=False)
        P, _ = _place_vertices(R, D, L, U, Ls, batch, m, n)
    P = P.reshape(batch + (m * n, 3))
    if shared_lengths is None:
        return P
    Ks = tuple(_as_float(x) for x in shared_lengths)
    K = Ks[0].shape[0]
    Ks = tuple(np.concatenate([np.broadcast_to(x, (K,) + x.shape[-1:]), y[-1:]]) for x, y in zip(Ks, Ls))
    r0, c0 = _first_moved_lengths(Ks, m - 2, n - 2)       # K + 1: the last, z's own lengths, the base
    Q = _place_like_last(*(np.broadcast_to(x[-1], (K + 1,) + x.shape[1:]) for x in (R, D, L, U)),
                         Ks, K + 1, m, n, r0, c0)
    return np.concatenate([P, Q[:-1].reshape(K, m * n, 3)], axis=0)



def _frame_tangent(a, b, da, db):
    """The tangent of :func:`_frame` ``(a, b)`` along ``(da, db)``: the columns ``da, db`` and
    ``da x b + a x db`` (forward mode; :func:`planar_mesh_tangents`)."""
    return np.stack([da, db, _cross(da, b) + _cross(a, db)], axis=-1)


def _mm(A, x):
    """``A x`` over the last axes (..., 3, 3) x (..., 3), broadcast: three products and two sums (the
    tangents' matrix-vector products; faster than einsum on these shapes)."""
    return A[..., 0] * x[..., 0, None] + A[..., 1] * x[..., 1, None] + A[..., 2] * x[..., 2, None]


#: The columns ``e0, e2, e0 x e2 = -e1``: ``_frame(Q e0, Q e2) = Q _ROW_FRAME`` for a rotation ``Q``.
_ROW_FRAME = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _glue_values(val, I, J):
    """:func:`_glue_frames` of one (real) element whose stars are ``val`` (:func:`_stars_like_last`'s keys):
    the frames ``Q`` (I, J, 3, 3), the down directions ``D`` (I, J, 3) and the row / column gluing's right
    factors ``Fw_row`` (J - 1, 3, 3), ``Fw_col`` (I, J, 3, 3) (frames of the stars, not transposed)."""
    Q = np.empty((I, J, 3, 3))
    Q[0, 0] = np.eye(3)
    Fw_row = _frame(-val["l_top"][1:], val["n1_top"][1:])
    for b in range(J - 1):                       # _frame(Q e0, Q e2) in Python floats (IEEE double either way)
        (a0, _, c0), (a1, _, c1), (a2, _, c2) = Q[0, b].tolist()
        Fv = np.array([[a0, c0, a1 * c2 - a2 * c1], [a1, c1, a2 * c0 - a0 * c2], [a2, c2, a0 * c1 - a1 * c0]])
        Q[0, b + 1] = Fv @ Fw_row[b].T
    Fw_col = _frame(val["u"], val["n3"])
    D = np.empty((I, J, 3))
    for a in range(I - 1):
        D[a] = _mv(Q[a], val["d"][a])
        Q[a + 1] = _frame(-D[a], Q[a, :, :, 2]) @ np.swapaxes(Fw_col[a + 1], -1, -2)
    D[I - 1] = _mv(Q[I - 1], val["d"][I - 1])
    return Q, D, Fw_row, Fw_col


#: Angle directions x columns (K J) from which :func:`_glue_tangents` marches its columns a component at a time (the
#: same bits either way).  Measured (notes/voss11.md, the Voss fits of Table 1): 6.7 against 7.8 ms at 9 x 65
#: vertices (K J = 139 x 63), 3.2 against 3.4 at 21 x 21 (75 x 19), 1.23 against 1.26 at 5 x 33 (67 x 31), but 1.09
#: against 1.08 at 13 x 13 (43 x 11), 0.83 against 0.80 at 11 x 11 (35 x 9), 0.48 against 0.44 at 7 x 7 (19 x 5):
#: there the three times as many numpy calls per step cost more than the shorter inner loops save.
COMPONENT_MARCH_MIN = 1024


def _glue_tangents(S, xr, xd, ds, dxr, dxd):
    """Forward-mode :func:`_glue_frames`: the stars (:func:`vertex_stars`) and glued frames
    (:func:`_glue_values`) of real sectors ``S`` (I, J, 4) and right and down folds ``xr``, ``xd`` (I, J),
    marched once, and their tangents along ``K`` directions ``ds`` (K, I, J, 4), ``dxr``, ``dxd`` (K, I, J).
    The frames are rotations: a frame's tangent is ``dQ = Q [omega]x`` (omega (K, I, J, 3) in the frame's
    own axes), and a gluing step ``Q' = Q M`` (``M = _ROW_FRAME Fw^T`` along row 1, ``M =
    frame(-d, e2) Fw^T`` down a column, as ``frame(Q a, Q b) = Q frame(a, b)``) gives ``omega' = M^T omega +
    mu`` with ``[mu]x = M^T dM``.  The star frames are products of rotations about the star's axes:
    ``frame(u, n3) = Rx(x_r) Rz(-s_ur) C`` and ``frame(-l, n1) = Rz(s_rd) Rx(-x_d) Rz(s_dl + pi) C``, ``d =
    Rz(s_rd) e0`` (:func:`vertex_stars`), so they turn by ``sigma_up = dx_r e0 - ds_ur n3`` and
    ``sigma_left = ds_rd e2 - dx_d d + ds_dl n1``, and ``mu = -sigma_left`` along row 1, ``(ds_rd + ds_ur')
    n3' - dx_r' e0`` down a column (primes: the star below).  A step is one 3 x 3 matrix-vector product per
    element and cell, and the stars are not differentiated at all (the complex march builds each moved
    star in complex arithmetic and multiplies complex 3 x 3 frames).  Returns the directions ``(R, D, L,
    U)`` (I, J, 3), (I, J, 3), (I, 3), (J, 3) and their tangents (K, ...).  The column march keeps omega a
    component at a time (three (K, I, J) arrays): the same products and sums as :func:`_mm`'s, 6.7 against 7.8
    ms at 9 x 65 vertices, K = 347 (notes/voss11.md; tests/test_voss_eval11.py)."""
    st = vertex_stars(S, xr, xd, checks=False)
    d, l, u, n1, n3 = st["d"], st["l"], st["u"], st["n"][..., 1, :], st["n"][..., 3, :]
    I, J = d.shape[:2]
    Q, D, Fw_row, Fw_col = _glue_values({"d": d, "u": u, "n3": n3, "l_top": l[0], "n1_top": n1[0],
                                         "l_left": l[:, 0]}, I, J)
    K = ds.shape[0]
    e2 = np.array([0.0, 0.0, 1.0])

    def left_spin(a, b):                         # sigma_left of the cells [a, b]
        return ds[:, a, b, 0, None] * e2 - dxd[:, a, b, None] * d[a, b] + ds[:, a, b, 1, None] * n1[a, b]
    om = np.zeros((3, K, I, J))                  # omega by component, each (K, I, J) contiguous (_mm's bits)
    if J > 1:                                    # along row 1
        MrowT = Fw_row @ _ROW_FRAME.T
        mu = -left_spin(0, slice(1, None))
        row = np.zeros((K, J, 3))
        for b in range(J - 1):
            row[:, b + 1] = _mm(MrowT[b], row[:, b]) + mu[:, b]
        om[:, :, 0] = np.moveaxis(row, -1, 0)
    if I > 1:                                    # down every column, a component at a time: _mm's sums
        ez = np.broadcast_to(e2, d[:-1].shape)   # ``(M_c0 w_0 + M_c1 w_1) + M_c2 w_2`` on (K, J) rows, whose
        McolT = Fw_col[1:] @ np.swapaxes(_frame(-d[:-1], ez), -1, -2)   # inner loops run over J, not over 3
        s = ds[:, :-1, :, 0] + ds[:, 1:, :, 3]
        if K * J < COMPONENT_MARCH_MIN:          # small rows: fewer numpy calls per step (_mm on the 3-vectors)
            mu = s[..., None] * n3[1:]
            mu[..., 0] -= dxr[:, 1:]
            for a in range(I - 1):
                om[:, :, a + 1] = np.moveaxis(_mm(McolT[a], np.moveaxis(om[:, :, a], 0, -1)) + mu[:, a], -1, 0)
        else:
            mu = [s * n3[1:, :, c] for c in range(3)]
            mu[0] -= dxr[:, 1:]
            for a in range(I - 1):
                for c in range(3):
                    o = McolT[a, :, c, 0] * om[0, :, a]
                    o += McolT[a, :, c, 1] * om[1, :, a]
                    o += McolT[a, :, c, 2] * om[2, :, a]
                    np.add(o, mu[c][:, a], out=om[c, :, a + 1])
    up = -ds[:, 0, :, 3, None] * n3[0]           # sigma_up on row 0
    up[..., 0] += dxr[:, 0]
    Q1, Q2 = Q[..., 1], Q[..., 2]
    dR = om[2][..., None] * Q1 - om[1][..., None] * Q2                # Q (omega x e0)
    # Q (omega x d + ds_rd e2 x d) with d = (d0, d1, 0): (omega_2 + ds_rd) Q (e2 x d) + (omega_0 d1 - omega_1 d0) Q e2
    Qe2d = Q1 * d[..., 0, None] - Q[..., 0] * d[..., 1, None]
    dD = ((om[2] + ds[..., 0])[..., None] * Qe2d
          + (om[0] * d[..., 1] - om[1] * d[..., 0])[..., None] * Q2)
    L = _mv(Q[:, 0], l[:, 0])
    dL = _mm(Q[:, 0], _cross(np.moveaxis(om[:, :, :, 0], 0, -1) + left_spin(slice(None), 0), l[:, 0]))
    U = _mv(Q[0], u[0])
    dU = _mm(Q[0], _cross(np.moveaxis(om[:, :, 0], 0, -1) + up, u[0]))
    return (Q[..., 0], D, L, U), (dR, dD, dL, dU)


def _dot(x, y):
    return x[..., 0] * y[..., 0] + x[..., 1] * y[..., 1] + x[..., 2] * y[..., 2]


def _ray_weights(D1, R2):
    """The ray meet of :func:`_ray_meet` for fixed rays ``D1``, ``R2`` (..., 3) is affine in the two
    positions: ``0.5 (p1 + p2) = 0.5 (Pa + Pb) + Mw (Pb - Pa)`` (``sd``, ``tr`` are linear in ``Pb - Pa``).
    Returns ``Mw`` (..., 3, 3), the Gram entries ``(g11, g12, g22, det)`` and the gradients of ``sd``, ``tr``
    by ``Pb - Pa``."""
    g11, g12, g22 = _dot(D1, D1), -_dot(D1, R2), _dot(R2, R2)
    det = (g11 * g22 - g12 * g12)[..., None]
    gsd = (g22[..., None] * D1 + g12[..., None] * R2) / det
    gtr = -(g11[..., None] * R2 + g12[..., None] * D1) / det
    Mw = 0.5 * (D1[..., :, None] * gsd[..., None, :] + R2[..., :, None] * gtr[..., None, :])
    return Mw, (g11, g12, g22, det[..., 0]), gsd, gtr


def _ray_linear(D1, R2, w, gram, gsd, gtr):
    """The derivatives ``(MD, MR)`` (..., 3, 3) of :func:`_ray_meet`'s midpoint by its rays ``D1``, ``R2``
    at the gap ``w = Pb - Pa`` (:func:`_ray_weights`' ``gram``, ``gsd``, ``tr``), and the ray parameters
    ``(sd, tr)``: ``dP = 0.5 (dPa + dPb) + Mw (dPb - dPa) + MD dD1 + MR dR2``."""
    g11, g12, g22, det = gram
    e = lambda x: x[..., None]                   # noqa: E731  (scalars against vectors)
    sd, tr = _dot(gsd, w), _dot(gtr, w)
    h1, h2 = _dot(D1, w), -_dot(R2, w)
    gdet_D = 2 * e(g22) * D1 + 2 * e(g12) * R2   # gradients of det, sd, tr by D1 and R2 (by hand)
    gdet_R = 2 * e(g11) * R2 + 2 * e(g12) * D1
    gsd_D = (e(g22) * w + e(h2) * R2 - e(sd) * gdet_D) / e(det)
    gtr_D = (2 * e(h2) * D1 + e(h1) * R2 - e(g12) * w - e(tr) * gdet_D) / e(det)
    gsd_R = (2 * e(h1) * R2 + e(h2) * D1 + e(g12) * w - e(sd) * gdet_R) / e(det)
    gtr_R = (-e(g11) * w + e(h1) * D1 - e(tr) * gdet_R) / e(det)

    def outer(x, y):
        return x[..., :, None] * y[..., None, :]
    eye = np.eye(3)
    MD = 0.5 * (outer(D1, gsd_D) + outer(R2, gtr_D) + sd[..., None, None] * eye)
    MR = 0.5 * (outer(D1, gsd_R) + outer(R2, gtr_R) + tr[..., None, None] * eye)
    return MD, MR, sd, tr


def _skewed(lead, I, J, tail=(3,)):
    """Zeroed storage ``Y`` (lead + (I + J - 1, I) + tail) of the interior vertices' anti-diagonals
    (``Y[..., t, p, :]`` is interior vertex ``(p + 1, t - p + 1)``, local ``(p, q = t - p)``) and the grid
    view ``X`` (lead + (I, J) + tail) of the same memory (``X[..., p, q, :] = Y[..., p + q, p, :]``), so the
    march reads each anti-diagonal as a slice and the rest reads and writes the grid, without copies."""
    lead, tail = tuple(lead), tuple(tail)
    Y = np.zeros(lead + (I + J - 1, I) + tail)
    st = Y.strides
    k = len(lead)
    X = np.lib.stride_tricks.as_strided(Y, lead + (I, J) + tail,
                                        st[:k] + (st[k] + st[k + 1], st[k]) + st[k + 2:], writeable=True)
    return Y, X


def _skew_march(Y, Ma, F, I, J):
    """The interior vertices' recurrence of :func:`_place_vertices` (in place) on the anti-diagonals ``Y``
    of :func:`_skewed`: each anti-diagonal ``t`` one slice, from two slices of ``t - 1``: ``X(p, q) =
    X(p, q-1) + Ma (X(p-1, q) - X(p, q-1)) + F`` (``Ma`` (I + J - 1, I, 3, 3), ``F`` like ``Y`` or None,
    on the same layout)."""
    for t in range(2, I + J - 1):
        lo, hi = max(1, t - J + 1), min(I - 1, t - 1)
        if lo > hi:
            continue
        Ya, Yb = Y[:, t - 1, lo - 1:hi], Y[:, t - 1, lo:hi + 1]
        new = np.add(Yb, _mm(Ma[t, lo:hi + 1], Ya - Yb), out=Y[:, t, lo:hi + 1])   # Yb, Ya: anti-diagonal t - 1
        if F is not None:
            new += F[:, t, lo:hi + 1]


def _forcing(MD, x, MR, y, out):
    """``out[...] = _mm(MD, x) + _mm(MR, y)`` (the rays' part of :func:`_place_tangents`; ``MD``, ``MR`` (I, J, 3,
    3), ``x``, ``y``, ``out`` (K, I, J, 3); ``out`` overlaps neither), a component at a time: the same products and
    sums in the same order (``((M_i0 x_0 + M_i1 x_1) + M_i2 x_2) + ((...) + ...)``) on (K, I, J) rows, whose inner
    loops run over the grid instead of over 3 (2.3 against 3.8 ms at 9 x 65 vertices, K = 347, with the store into
    the skewed storage; measured, notes/voss11.md; tests/test_voss_eval11.py)."""
    MDc = np.ascontiguousarray(np.moveaxis(MD, (-2, -1), (0, 1)))       # (3, 3, I, J): MDc[i, j] = MD[..., i, j]
    MRc = np.ascontiguousarray(np.moveaxis(MR, (-2, -1), (0, 1)))
    s, t = np.empty(x.shape[:-1]), np.empty(x.shape[:-1])
    for i in range(3):
        np.multiply(MDc[i, 0], x[..., 0], out=s)
        s += np.multiply(MDc[i, 1], x[..., 1], out=t)
        s += np.multiply(MDc[i, 2], x[..., 2], out=t)
        o = out[..., i]
        np.multiply(MRc[i, 0], y[..., 0], out=t)
        t += np.multiply(MRc[i, 1], y[..., 1], out=o)
        t += np.multiply(MRc[i, 2], y[..., 2], out=o)
        np.add(s, t, out=o)


def _place_tangents(vals, tans, lengths, dlengths, m, n):
    """Forward-mode :func:`_place_like_last`: the positions of the base placed once and the tangents (Ka +
    Ks, m, n, 3) of the positions along Ka directions that move the edge directions (``tans`` = dR, dD, dL,
    dU (Ka, ...) of :func:`_glue_tangents`; the lengths fixed) and Ks that move the lengths only
    (``dlengths``, six arrays (Ks, k); the directions fixed).  A placed vertex is affine in its two
    neighbours for fixed rays (:func:`_ray_weights`: ``0.5 (Pa + Pb) + Mw (Pb - Pa)``), so the base and the
    tangents run the same recurrence (:func:`_skew_march`, one slice per anti-diagonal for every element
    at once), the tangents with the rays' part ``MD dD1 + MR dR2`` (:func:`_ray_linear`, every cell in one
    call).  Raises :class:`MeshError` where a ray parameter of the base is not positive (as
    :func:`_place_vertices`)."""
    R, D, L, U = vals
    dR, dD, dL, dU = tans
    I, J = m - 2, n - 2
    Ka, Ks = dR.shape[0], dlengths[0].shape[0]
    Lr, Lc, Lt, Lb, Ll, Lrt = lengths
    dLr, dLc, dLt, dLb, dLl, dLrt = dlengths
    Yv, Xv = _skewed((1,), I, J)                 # the base: row 1 and column 1 by their lengths
    Xv[0, 0, 1:] = np.cumsum(Lr[:, None] * R[0, :J - 1], axis=0)
    Xv[0, 1:, 0] = np.cumsum(Lc[:, None] * D[:I - 1, 0], axis=0)
    inner = np.flatnonzero((dLr != 0).any(axis=1) | (dLc != 0).any(axis=1))   # the others: the boundary only
    Y, X = _skewed((Ka + inner.size,), I, J)
    X[:Ka, 0, 1:] = np.cumsum(Lr[:, None] * dR[:, 0, :J - 1], axis=1)
    X[Ka:, 0, 1:] = np.cumsum(dLr[inner, :, None] * R[0, :J - 1], axis=1)
    X[:Ka, 1:, 0] = np.cumsum(Lc[:, None] * dD[:, :I - 1, 0], axis=1)
    X[Ka:, 1:, 0] = np.cumsum(dLc[inner, :, None] * D[:I - 1, 0], axis=1)
    if I > 1 and J > 1:                          # face (a, b) = interior vertex (a, b), 1 <= a < I, 1 <= b < J
        D1, R2 = D[:-1, 1:], R[1:, :-1]
        Mw, gram, gsd, gtr = _ray_weights(D1, R2)
        Ma, Ma_grid = _skewed((), I, J, (3, 3))
        Ma_grid[1:, 1:] = 0.5 * np.eye(3) - Mw
        _skew_march(Yv, Ma, None, I, J)
        MD, MR, sd, tr = _ray_linear(D1, R2, Xv[0, 1:, :-1] - Xv[0, :-1, 1:], gram, gsd, gtr)
        bad = (sd <= 0) | (tr <= 0)
        if np.any(bad):
            a, b = (int(v[0]) + 1 for v in np.nonzero(bad))
            raise MeshError(f"face ({a}, {b}) does not close with positive edge lengths "
                            f"(vertex ({a + 1}, {b + 1}))")
        F, FX = _skewed((Ka + inner.size,), I, J)
        _forcing(MD, dD[:, :-1, 1:], MR, dR[:, 1:, :-1], FX[:Ka, 1:, 1:])
        _skew_march(Y, Ma, F, I, J)
    dP = np.zeros((Ka + Ks, m, n, 3))
    A, S = dP[:Ka], dP[Ka:]
    A[:, 1:I + 1, 1:J + 1] = X[:Ka]
    S[inner, 1:I + 1, 1:J + 1] = X[Ka:]
    dP[:, 0, 1:n - 1] = dP[:, 1, 1:n - 1]        # the boundary (_place_boundary), differentiated
    A[:, 0, 1:n - 1] += Lt[:, None] * dU
    S[:, 0, 1:n - 1] += dLt[:, :, None] * U
    dP[:, m - 1, 1:n - 1] = dP[:, m - 2, 1:n - 1]
    A[:, m - 1, 1:n - 1] += Lb[:, None] * dD[:, I - 1]
    S[:, m - 1, 1:n - 1] += dLb[:, :, None] * D[I - 1]
    dP[:, 1:m - 1, 0] = dP[:, 1:m - 1, 1]
    A[:, 1:m - 1, 0] += Ll[:, None] * dL
    S[:, 1:m - 1, 0] += dLl[:, :, None] * L
    dP[:, 1:m - 1, n - 1] = dP[:, 1:m - 1, n - 2]
    A[:, 1:m - 1, n - 1] += Lrt[:, None] * dR[:, :, J - 1]
    S[:, 1:m - 1, n - 1] += dLrt[:, :, None] * R[:, J - 1]
    for (ci, cj), (ai, aj) in (((0, 0), (1, 1)), ((0, n - 1), (1, n - 2)),
                               ((m - 1, 0), (m - 2, 1)), ((m - 1, n - 1), (m - 2, n - 2))):
        dP[:, ci, cj] = dP[:, ci, aj] + dP[:, ai, cj] - dP[:, ai, aj]
    return dP


def planar_mesh_tangents(sectors, row_folds, col_folds, lengths, d_sectors, d_row_folds, d_col_folds,
                         d_lengths) -> np.ndarray:
    """Directional derivatives of the positions of :func:`planar_mesh_positions` (one net: ``sectors``
    (m-2, n-2, 4), the folds as there, ``lengths`` the six arrays ``(row, col, top, bottom, left, right)``,
    all real) in forward mode: ``(Ka + Ks, m*n, 3)`` along ``Ka`` directions that move the angles
    (``d_sectors`` (Ka, m-2, n-2, 4), ``d_row_folds`` (Ka, m-2, n-1), ``d_col_folds`` (Ka, m-1, n-2); the
    lengths fixed) and then ``Ks`` that move the lengths (``d_lengths``, six arrays (Ks, k); the angles
    fixed).  The net is marched once and the ``Ka + Ks`` tangents propagated in real arithmetic
    (:func:`_glue_tangents`: the glued frames' angular velocities; :func:`_place_tangents`: the placement's
    affine recurrence), where a complex-step batch (:func:`planar_mesh_positions` with ``like_last``)
    recomputes the net's real part in every element and pays 2-4 real operations per complex one: the same
    derivatives to rounding (tests/test_voss_tangents8.py), not the same bits.  Raises :class:`MeshError`
    where a ray intersection is not positive."""
    S = np.asarray(sectors, dtype=np.float64)
    m, n = S.shape[0] + 2, S.shape[1] + 2
    RF, CF = np.asarray(row_folds, dtype=np.float64), np.asarray(col_folds, dtype=np.float64)
    dS = np.asarray(d_sectors, dtype=np.float64)
    dRF, dCF = np.asarray(d_row_folds, dtype=np.float64), np.asarray(d_col_folds, dtype=np.float64)
    Ls = [np.asarray(x, dtype=np.float64) for x in lengths]
    dLs = [np.asarray(x, dtype=np.float64) for x in d_lengths]
    vals, tans = _glue_tangents(S, RF[:, 1:], CF[1:, :], dS, dRF[:, :, 1:], dCF[:, 1:, :])
    dP = _place_tangents(vals, tans, Ls, dLs, m, n)
    return dP.reshape(dP.shape[0], m * n, 3)
