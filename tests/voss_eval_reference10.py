"""The Voss fit's evaluation functions as they were before veval10 (main a340f28), verbatim: numeric/angle_mesh.py's
``_glue_frames``, ``_place_vertices``, ``planar_mesh_from_angles`` (the residual's march), ``_glue_values``,
``_glue_tangents``, ``planar_mesh_tangents`` (the Jacobian's); numeric/catalog/voss.py's ``voss_sectors``,
``voss_sectors_tangents``; numeric/rigid_motion.py's ``aligned_onto_derivative``, ``_rows_times``;
numeric/voss_refine.py's ``positions_jacobian`` (its tangent path) and ``_barrier_jacobian``; numeric/trust_region.py's
``_step`` and ``trust_region_lsq``.  Bound to the unchanged helpers of those modules (so each copy calls the other
copies, not the current functions).  Made by notes/veval10_scripts/make_reference.py.

tests/test_voss_eval10.py compares them with the current ones (``np.array_equal`` and the bytes) on Table 1's
Voss targets and random data, and installs them in numeric.voss_refine to run whole fits against the current code.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np
from scipy.linalg import LinAlgError

from numeric.angle_mesh import (AngleMesh, _ROW_FRAME, _cross, _frame, _lengths, _mm, _mv, _place_boundary,
                                _place_tangents, _ray_meet, _re, _wrap, vertex_stars)
from numeric.catalog.voss import _isogonal_beta, _isogonal_beta_slopes
from numeric.errors import MeshError
from numeric.rigid_motion import proper_rigid_motion
from numeric.trust_region import (TrustRegionResult, _Cholesky, _Singular, _check_termination, _jac_scale, _radius,
                                  _subproblem)
from numeric.voss_refine import (BARRIER_WEIGHT, JACOBIAN_METHOD, JACOBIAN_METHODS, _LENGTH_KEYS, _barrier,
                                 _complex_step_jacobian, _folds, _unpack)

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
    for b in range(1, J):
        P[..., 1, b + 1, :] = P[..., 1, b, :] + Lr[..., b - 1, None] * R[..., 0, b - 1, :]
    for a in range(1, I):
        P[..., a + 1, 1, :] = P[..., a, 1, :] + Lc[..., a - 1, None] * D[..., a - 1, 0, :]
    scale = float(np.mean(_re(np.concatenate([np.reshape(x, (-1,)) for x in lengths]))))
    gap = 0.0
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

def _glue_values(val, I, J):
    """:func:`_glue_frames` of one (real) element whose stars are ``val`` (:func:`_stars_like_last`'s keys):
    the frames ``Q`` (I, J, 3, 3), the down directions ``D`` (I, J, 3) and the row / column gluing's right
    factors ``Fw_row`` (J - 1, 3, 3), ``Fw_col`` (I, J, 3, 3) (frames of the stars, not transposed)."""
    Q = np.empty((I, J, 3, 3))
    Q[0, 0] = np.eye(3)
    Fw_row = _frame(-val["l_top"][1:], val["n1_top"][1:])
    for b in range(J - 1):
        Q[0, b + 1] = _frame(Q[0, b, :, 0], Q[0, b, :, 2]) @ Fw_row[b].T
    Fw_col = _frame(val["u"], val["n3"])
    D = np.empty((I, J, 3))
    for a in range(I - 1):
        D[a] = _mv(Q[a], val["d"][a])
        Q[a + 1] = _frame(-D[a], Q[a, :, :, 2]) @ np.swapaxes(Fw_col[a + 1], -1, -2)
    D[I - 1] = _mv(Q[I - 1], val["d"][I - 1])
    return Q, D, Fw_row, Fw_col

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
    U)`` (I, J, 3), (I, J, 3), (I, 3), (J, 3) and their tangents (K, ...)."""
    st = vertex_stars(S, xr, xd, checks=False)
    d, l, u, n1, n3 = st["d"], st["l"], st["u"], st["n"][..., 1, :], st["n"][..., 3, :]
    I, J = d.shape[:2]
    Q, D, Fw_row, Fw_col = _glue_values({"d": d, "u": u, "n3": n3, "l_top": l[0], "n1_top": n1[0],
                                         "l_left": l[:, 0]}, I, J)
    K = ds.shape[0]
    e2 = np.array([0.0, 0.0, 1.0])

    def left_spin(a, b):                         # sigma_left of the cells [a, b]
        return ds[:, a, b, 0, None] * e2 - dxd[:, a, b, None] * d[a, b] + ds[:, a, b, 1, None] * n1[a, b]
    om = np.zeros((K, I, J, 3))
    if J > 1:                                    # along row 1
        MrowT = Fw_row @ _ROW_FRAME.T
        mu = -left_spin(0, slice(1, None))
        for b in range(J - 1):
            om[:, 0, b + 1] = _mm(MrowT[b], om[:, 0, b]) + mu[:, b]
    if I > 1:                                    # down every column
        ez = np.broadcast_to(e2, d[:-1].shape)
        McolT = Fw_col[1:] @ np.swapaxes(_frame(-d[:-1], ez), -1, -2)
        mu = (ds[:, :-1, :, 0] + ds[:, 1:, :, 3])[..., None] * n3[1:]
        mu[..., 0] -= dxr[:, 1:]
        for a in range(I - 1):
            om[:, a + 1] = _mm(McolT[a], om[:, a]) + mu[:, a]
    up = -ds[:, 0, :, 3, None] * n3[0]           # sigma_up on row 0
    up[..., 0] += dxr[:, 0]
    Q1, Q2 = Q[..., 1], Q[..., 2]
    dR = om[..., 2, None] * Q1 - om[..., 1, None] * Q2                # Q (omega x e0)
    # Q (omega x d + ds_rd e2 x d) with d = (d0, d1, 0): (omega_2 + ds_rd) Q (e2 x d) + (omega_0 d1 - omega_1 d0) Q e2
    Qe2d = Q1 * d[..., 0, None] - Q[..., 0] * d[..., 1, None]
    dD = ((om[..., 2] + ds[..., 0])[..., None] * Qe2d
          + (om[..., 0] * d[..., 1] - om[..., 1] * d[..., 0])[..., None] * Q2)
    L = _mv(Q[:, 0], l[:, 0])
    dL = _mm(Q[:, 0], _cross(om[:, :, 0] + left_spin(slice(None), 0), l[:, 0]))
    U = _mv(Q[0], u[0])
    dU = _mm(Q[0], _cross(om[:, 0] + up, u[0]))
    return (Q[..., 0], D, L, U), (dR, dD, dL, dU)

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

def voss_sectors(al_row, al_col, x, y):
    """Sector angles (I, J, 4) ``(alpha, beta, alpha, beta)`` of the Voss net with alpha ``al_row`` (J,) on
    row 1 and ``al_col`` (I,) on column 1 (``al_col[0]`` is replaced by ``al_row[0]``) and folds x (I,),
    y (J,): alpha by the face closure, beta by the isogonal vertex relation (:func:`_isogonal_beta`).
    Leading batch axes (every input alike) give ``batch + (I, J, 4)``; complex input, complex-step
    derivatives (numeric.voss_refine's Jacobian)."""
    x, y = np.asarray(x), np.asarray(y)
    al_row, al_col = np.asarray(al_row), np.asarray(al_col)
    I, J = x.shape[-1], y.shape[-1]
    P = x[..., :, None] * y[..., None, :]
    shape = np.broadcast_shapes(al_row.shape[:-1], al_col.shape[:-1], P.shape[:-2]) + (I, J)
    dtype = np.result_type(al_row, al_col, P, np.float64)
    al = np.zeros(shape, dtype=dtype)
    be = np.zeros(shape, dtype=dtype)
    al[..., 0, :] = al_row
    al[..., 1:, 0] = al_col[..., 1:]
    P = np.broadcast_to(P, shape)
    be[..., 0, :] = _isogonal_beta(al[..., 0, :], P[..., 0, :])
    be[..., :, 0] = _isogonal_beta(al[..., :, 0], P[..., :, 0])
    for s in range(2, I + J - 1):      # by anti-diagonals a + b = s: each cell needs the two diagonals before
        a = np.arange(max(1, s - J + 1), min(I - 1, s - 1) + 1)      # (same arithmetic per cell as the
        b = s - a                                                     # cell-by-cell march: the same bits)
        al[..., a, b] = 2 * np.pi - al[..., a - 1, b - 1] - be[..., a - 1, b] - be[..., a, b - 1]
        be[..., a, b] = _isogonal_beta(al[..., a, b], P[..., a, b])
    return np.stack([al, be, al, be], axis=-1)

def voss_sectors_tangents(al_row, al_col, x, y, d_al_row, d_al_col, dx, dy):
    """:func:`voss_sectors` (I, J, 4) of real data and its directional derivatives (K, I, J, 4) along K
    directions ``d_al_row`` (K, J), ``d_al_col`` (K, I) (column 0 unused: replaced by row 1's), ``dx`` (K,
    I), ``dy`` (K, J): forward mode, the face closure (each cell's d alpha minus the three earlier cells'
    d alpha, d beta, d beta) and the vertex relation's slopes (:func:`_isogonal_beta_slopes`) by the same
    anti-diagonals (the Voss fit's Jacobian, numeric.voss_refine.positions_jacobian)."""
    S = voss_sectors(al_row, al_col, x, y)
    al = S[..., 0]
    I, J = al.shape
    P = x[:, None] * y[None, :]
    ga, gP = _isogonal_beta_slopes(al, P)
    dP = gP * (dx[:, :, None] * y[None, None, :] + x[None, :, None] * dy[:, None, :])      # beta's part by P
    K = dP.shape[0]
    dal = np.zeros((K, I, J))
    dbe = np.zeros((K, I, J))
    dal[:, 0, :] = d_al_row
    dal[:, 1:, 0] = d_al_col[:, 1:]
    dbe[:, 0, :] = ga[0] * dal[:, 0, :] + dP[:, 0, :]
    dbe[:, 1:, 0] = ga[1:, 0] * dal[:, 1:, 0] + dP[:, 1:, 0]
    for s in range(2, I + J - 1):      # by anti-diagonals, as voss_sectors
        a = np.arange(max(1, s - J + 1), min(I - 1, s - 1) + 1)
        b = s - a
        dal[:, a, b] = -dal[:, a - 1, b - 1] - dbe[:, a - 1, b] - dbe[:, a, b - 1]
        dbe[:, a, b] = ga[a, b] * dal[:, a, b] + dP[:, a, b]
    return S, np.stack([dal, dbe, dal, dbe], axis=-1)

def aligned_onto_derivative(A, dA, B) -> np.ndarray:
    """Derivatives ``(k, nV, 3)`` of :func:`aligned_onto` ``(A, B)`` along the ``k`` directions ``dA``
    (k, nV, 3) of ``A`` (nV, 3), ``B`` held (the chain rule through Kabsch, exactly).

    With ``Ac = A - mean(A)``, ``H = Ac^T (B - mean(B))`` and the optimal ``R``, ``S = H R`` is symmetric;
    differentiating that, ``dR = R [w]_x`` with ``(tr(S) I - S) w = b``, ``[b]_x = R^T dH^T - dH R``;
    the aligned points move by ``Ac dR^T + (dA - mean(dA)) R^T``.  Valid where ``tr(S) I - S`` is
    regular (a unique best rotation)."""
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    dA = np.asarray(dA, dtype=np.float64)
    R, _ = proper_rigid_motion(A, B)
    Ac, Bc = A - A.mean(0), B - B.mean(0)
    dAc = dA - dA.mean(axis=1, keepdims=True)
    H = Ac.T @ Bc
    S = H @ R
    dH = np.einsum("kvi,vj->kij", dAc, Bc)
    Bm = R.T @ np.swapaxes(dH, 1, 2) - dH @ R                     # skew (k, 3, 3)
    b = np.stack([Bm[:, 2, 1], Bm[:, 0, 2], Bm[:, 1, 0]], axis=1)
    w = np.linalg.solve(np.trace(S) * np.eye(3) - S, b.T).T
    Wx = np.zeros(w.shape[:1] + (3, 3))
    Wx[:, 0, 1], Wx[:, 0, 2], Wx[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    Wx[:, 1, 0], Wx[:, 2, 0], Wx[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    dR = R @ Wx
    out = _rows_times(Ac, dR)
    out += dAc @ R.T
    return out

def _rows_times(Ac, dR) -> np.ndarray:
    """``out[k, v, i] = sum_j Ac[v, j] dR[k, i, j]`` (k, nV, 3), the products summed as ``((p0 + p2) + p1) + 0``:
    elementwise IEEE operations on contiguous (k, nV) rows, 3 ms against 9.5 ms for
    ``np.einsum("vj,kij->kvi", Ac, dR)`` at k = 347, nV = 585 (the Voss fit of Table 1 row 16b), and the
    einsum's bytes on this build (numpy 2.4 sums the three products in two lanes, p0 + p2 and p1:
    notes/kabsch7.md, tests/test_voss_final_jacobian.py), so the fits it feeds keep theirs."""
    AcT = np.ascontiguousarray(Ac.T)
    out = np.empty((dR.shape[0], Ac.shape[0], 3))
    for i in range(3):
        o = dR[:, i, 0, None] * AcT[0]
        o += dR[:, i, 2, None] * AcT[2]
        o += dR[:, i, 1, None] * AcT[1]
        o += 0.0                                 # -0 -> +0, as the einsum's sum from +0 (nothing else moves)
        out[:, :, i] = o
    return out

def positions_jacobian(z, cut, grid_shape, method: str | None = None) -> np.ndarray:
    """Derivatives ``(k, m*n, 3)`` of the Voss net's positions (numeric.angle_mesh's march of the data
    :func:`_unpack` ``(z, cut)``, folds at parameter 0) by the ``k`` parameters, exact to rounding.
    ``method`` (default :data:`JACOBIAN_METHOD`): "complex", the complex step through one batched march
    (numeric.angle_mesh.planar_mesh_positions; notes/voss7.md); "tangent", forward mode: the net marched once
    and the ``k`` directions propagated in real arithmetic (numeric.catalog.voss.voss_sectors_tangents,
    numeric.angle_mesh.planar_mesh_tangents; the angle parameters move the sectors and folds, the logs of the
    lengths the lengths), ~3.5x less CPU at 9 x 65 vertices; the two agree to ~1e-14 relative per column
    (tests/test_voss_tangents8.py), not bit for bit."""
    method = JACOBIAN_METHOD if method is None else method
    if method not in JACOBIAN_METHODS:
        raise ValueError(f"positions_jacobian: method must be one of {JACOBIAN_METHODS}, got {method!r}")
    if method == "complex":
        return _complex_step_jacobian(z, cut, grid_shape)
    m, n = grid_shape
    z = np.asarray(z, dtype=np.float64)
    na = int(cut[3])                 # the angle parameters (alphas, folds); then the logs of the lengths
    ar, ac, x, y, L = _unpack(z, cut)
    dar, dac, dx, dy = np.split(np.eye(na), cut[:3], axis=1)
    dac = np.concatenate([dar[:, :1], dac], axis=1)                  # as _unpack: column 1 starts on row 1
    S, dS = voss_sectors_tangents(ar, ac, x, y, dar, dac, dx, dy)
    rf, cf = _folds(x, y, m, n, 0.0)
    g = 2 / (1 + x * x), 2 / (1 + y * y)                             # d (2 arctan x)
    drf = np.repeat((dx * g[0])[:, :, None], n - 1, axis=2)
    dcf = np.repeat((dy * g[1])[:, None, :], m - 1, axis=1)
    lengths = [L[k] for k in _LENGTH_KEYS]
    sizes = [v.size for v in lengths]
    dL = np.split(np.diag(np.concatenate(lengths)), np.cumsum(sizes)[:-1], axis=1)   # d exp(log l) = l
    return planar_mesh_tangents(S, rf[0], cf[0], lengths, dS, drf, dcf, dL)

def _barrier_jacobian(X, P, E, e_b, e_c):
    """Rows (nE, k) of the barrier's Jacobian from the positions' derivatives P (k, nV, 3)."""
    r, e, d = _barrier(X, E, e_b, e_c)
    out = np.zeros((E.shape[0], P.shape[0]))
    act = np.nonzero(e < e_b)[0]
    if act.size:
        u = d[act] / e[act, None]
        de = np.einsum("kai,ai->ak", P[:, E[act, 1]] - P[:, E[act, 0]], u)
        out[act] = (-BARRIER_WEIGHT * (e_b - e_c) / (e[act] - e_c) ** 2)[:, None] * de
    return out

def _step(J_h, f, g_h, Delta, alpha, counts):
    """The subproblem's step from the normal matrix, or from the SVD where that cannot decide."""
    g_norm = np.linalg.norm(g_h)
    try:
        return _subproblem(_Cholesky(J_h.T @ J_h, g_h), g_norm, Delta, alpha)
    except LinAlgError:
        counts["svd"] += 1
        return _subproblem(_Singular(J_h, f), g_norm, Delta, alpha)

def trust_region_lsq(fun, jac, x0, x_scale=1.0, max_nfev=None, ftol=1e-8, xtol=1e-8,
                     gtol=1e-8) -> TrustRegionResult:
    """Minimise ``0.5 ||fun(x)||^2`` from ``x0`` as ``scipy.optimize.least_squares(fun, x0, jac=jac,
    method="trf", x_scale=x_scale, max_nfev=max_nfev)`` does without bounds (module docstring).
    ``fun`` must be finite at ``x0``; a non-finite trial residual shrinks the radius (scipy's rule)."""
    x = np.array(x0, dtype=np.float64)
    n = x.size
    f = np.asarray(fun(x), dtype=np.float64)
    if not np.all(np.isfinite(f)):
        raise ValueError("Residuals are not finite in the initial point.")
    J = np.asarray(jac(x), dtype=np.float64)
    nfev, njev, counts = 1, 1, {"svd": 0}
    max_nfev = n * 100 if max_nfev is None else int(max_nfev)
    cost, g = 0.5 * np.dot(f, f), J.T.dot(f)
    jac_scale = isinstance(x_scale, str) and x_scale == "jac"
    if jac_scale:
        scale, scale_inv = _jac_scale(J)
    else:
        scale = np.resize(np.asarray(x_scale, dtype=np.float64), x.shape)
        scale_inv = 1 / scale
    Delta = np.linalg.norm(x * scale_inv) or 1.0
    alpha, status = 0.0, None
    while True:
        g_norm = np.linalg.norm(g, ord=np.inf)
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break
        d = scale
        g_h, J_h = d * g, J * d
        actual = -1
        while actual <= 0 and nfev < max_nfev:
            step_h, alpha = _step(J_h, f, g_h, Delta, alpha, counts)
            Js = J_h.dot(step_h)
            predicted = -(0.5 * np.dot(Js, Js) + np.dot(step_h, g_h))
            step = d * step_h
            x_new = x + step
            f_new = np.asarray(fun(x_new), dtype=np.float64)
            nfev += 1
            step_h_norm = np.linalg.norm(step_h)
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * np.dot(f_new, f_new)
            actual = cost - cost_new
            Delta_new, ratio = _radius(Delta, actual, predicted, step_h_norm, step_h_norm > 0.95 * Delta)
            status = _check_termination(actual, cost, np.linalg.norm(step), np.linalg.norm(x), ratio, ftol, xtol)
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual > 0:
            x, f, cost = x_new, f_new, cost_new
            if status is None and nfev == max_nfev:
                break                   # the cap: scipy's last Jacobian would only report the gradient
            J = np.asarray(jac(x), dtype=np.float64)
            njev += 1
            g = J.T.dot(f)
            if jac_scale:
                scale, scale_inv = _jac_scale(J, scale_inv)
    return TrustRegionResult(x, float(cost), nfev, njev, 0 if status is None else int(status), float(g_norm),
                             counts["svd"])
