"""numeric/angle_mesh.py's ``_glue_tangents``, ``_skew_march``, ``_place_tangents`` and ``planar_mesh_tangents`` as they
were before voss11 (main bbcd02e), verbatim, bound to the unchanged helpers of that module (so each copy calls the
other copies, not the current functions).  Made by notes/voss11_scripts/make_reference.py.

tests/test_voss_eval11.py compares them with the current ones (``np.array_equal`` and the bytes).
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from numeric.angle_mesh import (MeshError, _ROW_FRAME, _cross, _frame, _glue_values, _mm, _mv, _ray_linear,
                                _ray_weights, _skewed, vertex_stars)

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
        new = Yb + _mm(Ma[t, lo:hi + 1], Ya - Yb)
        if F is not None:
            new += F[:, t, lo:hi + 1]
        Y[:, t, lo:hi + 1] = new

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
        FX[:Ka, 1:, 1:] = _mm(MD, dD[:, :-1, 1:]) + _mm(MR, dR[:, 1:, :-1])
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
