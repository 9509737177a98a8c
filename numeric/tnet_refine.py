"""A refinement that stays an axial T-net (4.2 with the class kept; Table 1's refined rows, issue 9 item 5).

An *axial T-net* on an ``m x n`` vertex grid is, up to a rigid motion,

    V(i, j) = lambda_i P_j + mu_i e_3,        P_j in the plane e_3 = 0,

every row a homothetic copy of one planar profile ``P`` about the axis ``e_3`` (rows in parallel planes),
every column in a plane through the axis; every face a trapezoid (its row edges parallel), so planar.
Discrete surfaces of revolution (numeric.catalog.t_net) are the case of ``P`` on a circle; design3's
numeric.design.tnet fits the 3x3 case to sector angles.  Catmull-Clark on a regular grid is a tensor product
of one affine-invariant curve rule, so it keeps the form (notes/design3.md), and one fit at the last round
is the nearest over every round.

Exact flexion (closed form, parameter ``kappa``; this is the T-hedron flexion of Sauer and Graf, written
for the axial case): keep ``lambda`` and the profile's edge lengths ``l_j = |P_{j+1} - P_j|``, change the
radii ``r_j = |P_j|`` and the height steps ``d mu_i`` to

    r_j(kappa)^2 = r_j^2 + kappa,         d mu_i(kappa)^2 = d mu_i^2 - kappa d lambda_i^2,

and march the new profile ``Q_j = r_j(kappa) (cos t_j, sin t_j)`` by the triangles (axis, Q_j, Q_{j+1})
(law of cosines, the original orientation of each turn).  Every face keeps its six vertex distances: the
row edges ``lambda_i l_j``, the legs ``d lambda_i^2 r_j^2 + d mu_i^2``, and both diagonals (the kappa
terms cancel because ``(lambda_{i+1} - lambda_i)^2 = d lambda_i^2``), so it is a flexion with rigid faces.
Velocities are exact too (complex-step derivatives of the closed form).
The positions are the fitted net plus displacements evaluated to rounding
(:func:`axial_tnet_flexion_displacements`): position 0 is the fit bit for bit, the others isometric to it to
the rounding of the fit's own coordinates (tflex8).

:func:`fit_axial_tnet_grid` returns the axial T-net nearest to a target grid (the Catmull-Clark
refinement of M_0): for a fixed axis (direction and a point on it) the best net is closed form (``mu_i``
the mean axial coordinate of row ``i``, ``lambda_i P_j`` the best rank-1 approximation of the radial
coordinates, an SVD); the axis (4 parameters) is found by least squares from a few starts (row-plane
normals and the rows' homothety centres, the principal directions), for both grid orientations (rows along
``i`` or along ``j``).  The starts of one orientation run together in one numeric.lockstep_lm run (one
residual call for the trial points of all of them, one for their two-point Jacobians), the rank-1 part by
the top eigenvector of the smaller Gram matrix instead of the SVD; before (tfit8), each start was one
scipy.optimize.least_squares (trf) run: the same stationary axes, 3-4x the CPU (notes/tfit8.md).
Reported ``distance``: the largest vertex distance to the target over its bounding-box diagonal.  The net is planar-faced: a nearer mesh of this class near a skew
target is still not skew (say so where it is used).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MeshError
from .fitted_net import FittedNet, fit_distances, grid_target
from .rigid_motion import frame_about, rotation_from_vector
from .tolerances import is_degenerate_length

__all__ = ["AxialTNetFit", "fit_axial_tnet_grid", "axial_tnet_flexion_positions", "axial_tnet_flexion_displacements"]

#: The flexion's default stretch: from kappa = 0 towards the longer side of the domain, this fraction of it.
FLEXION_DOMAIN_FRACTION = 0.7
#: Largest |fold angle| (rad) on the default stretch (as numeric.translational_refine).
FOLD_LIMIT = 2.0 * np.pi / 3.0
#: Parameter values scanned for the fold limit and the domain.
FOLD_SCAN = 41
#: Largest |kappa| / max r_j^2 considered (the domain is searched inside it).
KAPPA_CAP = 4.0
#: Complex step of the exact velocities (relative to max r_j^2).
COMPLEX_STEP = 1e-30
#: Difference step of the flexion's accelerations (relative to max r_j^2): truncation ~ step^2, rounding
#: ~ 1e-16 / step of the velocities' scale.
ACCELERATION_STEP = 1e-5
#: The flexion's accelerations by Cauchy's integral: points on the circle, its radius over the distance to the
#: nearer end of the kappa domain (truncation ~ fraction^points = 4e-15), and the largest relative disagreement
#: with the differences (their truncation: 1.5e-6 on row 16d) for which the circle's value is taken.
CAUCHY_POINTS = 48
CAUCHY_RADIUS_FRACTION = 0.5
CAUCHY_AGREEMENT = 1e-3
#: Least-squares evaluations per start of the axis search.
MAX_EVALUATIONS = 300
#: The axis search's xtol / ftol / gtol (as scipy's least_squares took them: converge to rounding).
AXIS_TOLERANCE = 1e-15




def axial_profiles(G, R, o):
    """Least-squares axial T-net of a grid ``G`` (m, n, 3) with axis through ``o`` along ``R[:, 2]``:
    ``(lam (m,), P (n, 2), mu (m,))``, net ``o + R @ (lam_i P_j, mu_i)``."""
    Y = (G - o) @ R
    mu = Y[..., 2].mean(axis=1)
    H = Y[..., :2].reshape(G.shape[0], -1)
    U, s, Vt = np.linalg.svd(H, full_matrices=False)
    lam = U[:, 0] * np.sqrt(s[0])
    P = (Vt[0] * np.sqrt(s[0])).reshape(G.shape[1], 2)
    if lam.sum() < 0:
        lam, P = -lam, -P
    return lam, P, mu


def _net(lam, P, mu, R, o):
    m, n = len(lam), len(P)
    C = np.concatenate([lam[:, None, None] * P[None], np.broadcast_to(mu[:, None, None], (m, n, 1))], axis=-1)
    return C @ R.T + o


def _half_angles(x, y):
    """``2 atan(sqrt(x / y))`` (the profile triangle's angle at the axis from ``x = 4 a b sin^2(phi/2)``,
    ``y = 4 a b cos^2(phi/2)``), complex-safe for the complex-step velocities."""
    if np.iscomplexobj(x) or np.iscomplexobj(y):
        return 2.0 * np.arctan(np.sqrt(x) / np.sqrt(y))
    return 2.0 * np.arctan2(np.sqrt(x), np.sqrt(y))


def axial_tnet_flexion_displacements(lam, P, mu, kappa):
    """Displacements (K, m, n, 3) of the axial T-net ``(lam, P, mu)`` (axis frame) from ``kappa = 0`` to the
    parameters ``kappa`` (K,) (module docstring; complex ``kappa`` allowed, for the complex-step velocities;
    exactly 0 at ``kappa = 0``).  Up to a translation that keeps the middle vertex ``(m // 2, n // 2)`` in
    place (a rigid motion: it keeps every distance and the world coordinates near the mesh's), the first
    vertex of the profile keeps its angle and the first row its height.  Raises MeshError outside the closed
    form's domain (real input).

    Evaluated to rounding (tflex8): each profile point is ``P_j`` turned by the change ``d_j`` of its angle
    and scaled by ``f_j = r_j(kappa) / r_j`` (``Q_j - P_j = (f cos d - 1) P_j + f sin d J P_j``, ``f cos d - 1
    = (kappa / r_j^2) / (f + 1) cos d - 2 sin^2(d / 2)``), each height ``mu_i`` moved by the change of its
    steps (``-kappa d lambda^2 / (|d mu| + sqrt(d mu^2 - kappa d lambda^2))``; a step ``d mu = 0`` stays 0,
    as before), so nothing at ``kappa = 0`` is rebuilt from lengths and a displacement carries rounding of
    its own size, not of the axis frame's coordinates (16d: radii ~210 in the axis frame, the mesh ~16
    across).  The angle at the axis of the triangle (axis, Q_j, Q_j+1) is the half-angle form
    ``2 atan(sqrt((l^2 - (a - b)^2) / ((a + b)^2 - l^2)))``, ``a - b = (r_j^2 - r_j+1^2) / (a + b)`` (kappa
    cancels: ``r_j^2 - r_j+1^2 = (P_j - P_j+1) . (P_j + P_j+1)``), not ``arccos`` of the law of cosines,
    which loses ``eps / phi`` per step (16d's profile: 32 steps of 0.002 rad; with the axis frame's
    rounding, positions isometric to ~5e-11 and position 0 1e-10 off the fit: the certified loop's polish
    then took a pivoted-QR step per position)."""
    k = np.atleast_1d(kappa)
    cplx = np.iscomplexobj(k)
    r2 = np.sum(P * P, axis=1)
    ell2 = np.sum(np.diff(P, axis=0) ** 2, axis=1)
    dr2 = np.sum((P[:-1] - P[1:]) * (P[:-1] + P[1:]), axis=1)            # r_j^2 - r_{j+1}^2, kappa-free
    turn = np.sign(P[:-1, 0] * P[1:, 1] - P[:-1, 1] * P[1:, 0])
    dl, dmu = np.diff(lam), np.diff(mu)
    rk2 = r2[None, :] + k[:, None]
    d2 = dmu[None, :] ** 2 - k[:, None] * dl[None, :] ** 2
    if not cplx and (np.any(rk2 <= 0) or np.any(d2 < 0)):
        raise MeshError("kappa outside the axial T-net's flexion domain (a radius or height step vanishes)")

    def angles(rk):
        s = rk[:, :-1] + rk[:, 1:]
        x, y = ell2[None, :] - (dr2[None, :] / s) ** 2, s * s - ell2[None, :]
        if not cplx and (np.any(x < 0) or np.any(y < 0)):
            raise MeshError("kappa outside the axial T-net's flexion domain (a profile triangle does not close)")
        return _half_angles(x, y)

    rk = np.sqrt(rk2)
    turned = turn[None, :] * (angles(rk) - angles(np.sqrt(r2)[None, :].astype(rk.dtype)))   # one form: 0 at 0
    delta = np.concatenate([np.zeros((k.size, 1)), np.cumsum(turned, axis=1)], axis=1)   # (K, n)
    f = np.sqrt(rk2 / r2[None, :])
    g = (k[:, None] / r2[None, :]) / (f + 1.0) * np.cos(delta) - 2.0 * np.sin(0.5 * delta) ** 2  # f cos - 1
    h = f * np.sin(delta)
    dQ = np.stack([g * P[:, 0] - h * P[:, 1], h * P[:, 0] + g * P[:, 1]], axis=-1)      # Q - P, (K, n, 2)
    den = np.where(dmu == 0, 1.0, np.sqrt(d2) + np.abs(dmu)[None, :])
    shift = np.where(dmu == 0, 0.0, -np.sign(dmu)[None, :] * k[:, None] * dl[None, :] ** 2 / den)  # step - d mu
    dM = np.concatenate([np.zeros((k.size, 1)), np.cumsum(shift, axis=1)], axis=1)       # (K, m)
    m, n = len(lam), len(P)
    XY = lam[None, :, None, None] * dQ[:, None, :, :]
    Z = np.broadcast_to(dM[:, :, None, None], (k.size, m, n, 1))
    D = np.concatenate([XY, Z], axis=-1)
    return D - D[:, m // 2:m // 2 + 1, n // 2:n // 2 + 1]           # a translation: the middle vertex stays


def axial_tnet_flexion_positions(lam, P, mu, kappa):
    """Positions (K, m, n, 3) of the axial T-net ``(lam, P, mu)`` (axis frame) at the parameters ``kappa``
    (K,): ``lam_i P_j, mu_i`` plus :func:`axial_tnet_flexion_displacements` (complex ``kappa`` allowed, for
    the complex-step velocities); ``kappa = 0`` gives ``lam_i P_j, mu_i`` bit for bit.  Raises MeshError
    outside the closed form's domain (real input)."""
    m, n = len(lam), len(P)
    base = np.concatenate([lam[:, None, None] * P[None], np.broadcast_to(mu[:, None, None], (m, n, 1))], axis=-1)
    return base[None] + axial_tnet_flexion_displacements(lam, P, mu, kappa)


@dataclass(frozen=True)
class AxialTNetFit(FittedNet):
    """The fitted axial T-net (the fields of numeric.fitted_net.FittedNet: ``grid_shape`` of the target,
    ``positions`` (nV, 3), ``distance`` / ``rms`` to the target over its bbox diagonal, ``evaluations``)
    with its axis frame ``R`` (3, 3; third column the axis), axis point ``origin``, ``scales`` lambda
    (rows,), ``profile`` P (cols, 2), ``heights`` mu (rows,) in the fit's orientation (``transposed``: its
    rows are the grid's columns)."""

    R: np.ndarray
    origin: np.ndarray
    scales: np.ndarray
    profile: np.ndarray
    heights: np.ndarray
    transposed: bool

    def _grid(self, kappa):
        # the fitted net (its own bits: kappa = 0 is ``positions``) plus the displacement turned into the world
        # frame; the axis frame's coordinates (radii lam_i r_j, far larger than the mesh where the axis is far)
        # are never rounded at kappa != 0 (tflex8)
        D = axial_tnet_flexion_displacements(self.scales, self.profile, self.heights, kappa)
        X = _net(self.scales, self.profile, self.heights, self.R, self.origin)[None] + D @ self.R.T
        if self.transposed:
            X = X.transpose(0, 2, 1, 3)
        return X.reshape(X.shape[0], -1, 3)

    def domain(self):
        """(lo, hi) of kappa where the closed form exists (scanned; 0 inside)."""
        scale = float(np.max(np.sum(self.profile ** 2, axis=1)))
        ends = []
        for side in (-1.0, 1.0):
            lo, hi = 0.0, KAPPA_CAP * scale
            if self._valid(side * hi):
                ends.append(side * hi)
                continue
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if self._valid(side * mid) else (lo, mid)
            ends.append(side * lo)
        return ends[0], ends[1]

    def _valid(self, kappa):
        try:
            axial_tnet_flexion_positions(self.scales, self.profile, self.heights, np.array([kappa]))
        except MeshError:
            return False
        return True

    def flexion(self, n_positions: int, t_range=None):
        """N exact positions (numeric.MeshSequence, exact velocities d/d kappa, accelerations by differences of
        them) of the fitted net; position
        0 is the fitted net itself (kappa = 0).  ``t_range`` (lo, hi) of kappa; default from 0 over
        FLEXION_DOMAIN_FRACTION of the domain on its longer side, shortened to keep folds within FOLD_LIMIT."""
        from .mesh import MeshSequence, grid_faces
        m, n = self.grid_shape
        if t_range is None:
            t_range = (0.0, self._stretch())
        ks = np.linspace(float(t_range[0]), float(t_range[1]), int(n_positions))
        X = self._grid(ks)
        scale = float(np.max(np.sum(self.profile ** 2, axis=1)))
        h = COMPLEX_STEP * scale
        D = np.imag(self._grid(ks + 1j * h)) / h
        # accelerations: one-sided second-order differences of the exact velocities towards the stretch
        # (kappa = 0 may be an end of the domain); a start the polish refines, so that it does not
        # solve (15) from nothing by LSQR (numeric.polish: 15.9 -> 1.1 s CPU on row 23r's T-net, N = 5)
        a = ACCELERATION_STEP * scale * (1.0 if ks[-1] >= ks[0] else -1.0)
        v1, v2 = (np.imag(self._grid(ks + j * a + 1j * h)) / h for j in (1, 2))
        A = self._cauchy_accelerations(ks, (4 * v1 - v2 - 3 * D) / (2 * a))
        meta = dict(name="axial_tnet_fit", flexible=True, planar=True, parameter="kappa (radius^2 shift) of the "
                    "fitted axial T-net", parameter_values=ks, frame=self.R, origin=self.origin)
        return MeshSequence(X, grid_faces(m, n), (m, n), velocities=D, accelerations=A, meta=meta)

    def _cauchy_accelerations(self, ks, A_diff):
        """d^2/dkappa^2 of the positions at ``ks`` to rounding: Cauchy's integral formula, ``f''(k) = 2 / (N
        rho^2) sum_q f(k + rho w^q) w^(-2q)`` (``w = exp(2 pi i / N)``, the trapezoid rule on the circle,
        error ``~ (rho / R)^N``), on a circle of ``CAUCHY_RADIUS_FRACTION`` of the distance to the nearer end
        of the domain (the closed form's singularities -- a radius, a height step or a profile triangle
        vanishing -- are real, at or beyond the ends), of the displacements (their own rounding, not the world
        coordinates').  Where a position is at an end of the domain, or the two estimates disagree beyond the
        differences' truncation (``CAUCHY_AGREEMENT``), the differences ``A_diff`` are kept (tflex8: the
        differences left (15) at 3e-9 .. 9e-8 on row 16d, whose kappa = 0 is 0.78 from the domain's end, so
        the polish's derivatives stage stepped at every position; the circle: 1e-13)."""
        lo, hi = self.domain()
        dist = np.minimum(ks - lo, hi - ks)
        ok = dist > 0
        if not ok.any():
            return A_diff
        rho = CAUCHY_RADIUS_FRACTION * dist[ok]
        w = np.exp(2j * np.pi * np.arange(CAUCHY_POINTS) / CAUCHY_POINTS)
        z = (ks[ok][:, None] + rho[:, None] * w[None]).ravel()
        Dz = axial_tnet_flexion_displacements(self.scales, self.profile, self.heights, z)
        Dz = Dz.reshape(int(ok.sum()), CAUCHY_POINTS, *Dz.shape[1:])
        S = np.einsum("q,kq...->k...", w ** -2, Dz)
        C = np.real(2.0 * S / (CAUCHY_POINTS * rho[:, None, None, None] ** 2)) @ self.R.T
        if self.transposed:
            C = C.transpose(0, 2, 1, 3)
        C = C.reshape(C.shape[0], -1, 3)
        A = A_diff.copy()
        size = np.abs(C).max(axis=(1, 2))
        agree = np.abs(C - A_diff[ok]).max(axis=(1, 2)) <= CAUCHY_AGREEMENT * np.maximum(size, np.finfo(float).tiny)
        idx = np.flatnonzero(ok)[agree]
        A[idx] = C[agree]
        return A

    def _stretch(self):
        from .linkage import fold_angles
        from .mesh import grid_faces
        lo, hi = self.domain()
        side = FLEXION_DOMAIN_FRACTION * (hi if hi >= -lo else lo)
        if side == 0:
            raise MeshError("the fitted axial T-net has no flexion stretch (kappa domain is a point)")
        ks = np.linspace(0.0, side, FOLD_SCAN)
        _, psi = fold_angles(self._grid(ks), grid_faces(*self.grid_shape))
        within = np.all(np.abs(psi) <= FOLD_LIMIT, axis=1) if psi.size else np.ones(FOLD_SCAN, bool)
        k = FOLD_SCAN - 1 if within.all() else int(np.argmin(within)) - 1
        return side * max(k, 1) / (FOLD_SCAN - 1)


def _starts(G):
    """Axis starts (direction, point) for a grid G (m, n, 3) whose rows are the homothetic copies."""
    c = G.reshape(-1, 3).mean(axis=0)
    normals = []
    for row in G:
        X = row - row.mean(axis=0)
        nrm = np.linalg.svd(X, full_matrices=False)[2][-1]
        if normals and nrm @ normals[0] < 0:
            nrm = -nrm
        normals.append(nrm)
    dirs = [np.mean(normals, axis=0)]
    dirs += list(np.linalg.svd(G.reshape(-1, 3) - c, full_matrices=False)[2])
    out = []
    for a in dirs:
        if np.linalg.norm(a) == 0:
            continue
        R = frame_about(a)
        pts = [c]
        centres = []                     # homothety centres of consecutive rows, in the plane of the axis
        for i in range(G.shape[0] - 1):
            A, B = (G[i] - c) @ R[:, :2], (G[i + 1] - c) @ R[:, :2]
            M = np.zeros((2 * len(A), 3))
            M[0::2, 0], M[1::2, 0] = A[:, 0], A[:, 1]
            M[0::2, 1], M[1::2, 2] = 1.0, 1.0
            sol = np.linalg.lstsq(M, B.ravel(), rcond=None)[0]
            if abs(1 - sol[0]) > 1e-6:
                centres.append(sol[1:] / (1 - sol[0]))
        if centres:
            pts.append(c + R[:, :2] @ np.median(np.array(centres), axis=0))
        out += [(R, p) for p in pts]
    return out


def _rank_one(X, Y):
    """The best rank-1 approximation of the (B, m, 2n) matrices ``H = [X Y]`` (the profiles' coordinates
    ``X``, ``Y`` (B, m, n) of :func:`axial_profiles`, its columns in another order), as its two halves
    (B, m, n): ``u u^T H`` with ``u`` the top eigenvector of ``H H^T`` (m x m), or ``H v v^T`` with ``v``
    that of ``H^T H`` (2n x 2n), whichever is smaller -- the Eckart-Young approximation of the SVD's first
    term, without the SVD (the product ``lambda_i P_j`` does not depend on the singular vectors' signs)."""
    m, n = X.shape[1:]
    if m <= 2 * n:
        u = np.linalg.eigh(X @ np.swapaxes(X, 1, 2) + Y @ np.swapaxes(Y, 1, 2))[1][..., -1]      # (B, m)
        return (u[:, :, None] * np.einsum("bm,bmn->bn", u, A)[:, None, :] for A in (X, Y))
    Xt, Yt = np.swapaxes(X, 1, 2), np.swapaxes(Y, 1, 2)
    M = np.concatenate([np.concatenate([Xt @ X, Xt @ Y], axis=2), np.concatenate([Yt @ X, Yt @ Y], axis=2)], axis=1)
    v = np.linalg.eigh(M)[1][..., -1]                                                         # (B, 2n)
    Hv = np.einsum("bmn,bn->bm", X, v[:, :n]) + np.einsum("bmn,bn->bm", Y, v[:, n:])
    return (Hv[:, :, None] * w[:, None, :] for w in (v[:, :n], v[:, n:]))


def _start_residuals(G, diag, R0s, p0s, which=None):
    """The axis searches' residuals of every start at once: ``resid(Z (B, 4), idx (B,))`` (B, 3*m*n) of
    start ``idx[b]`` (frame ``R0s[idx]``, point ``p0s[idx]``) at parameters ``Z[b]``: the net of
    :func:`axial_profiles` and :func:`_net` for that axis minus the target, over ``diag``, as
    ``R (C - Y)`` (``Y`` the target's axis-frame coordinates, ``C`` the net's: the profiles' rank-1 part by
    :func:`_rank_one`, ``mu`` the rows' mean heights), coordinates first (the residual's entries in another
    order; numeric.lockstep_lm's batch function).  Coordinates relative to the target's centroid.  World
    coordinates, not the axis frame's ``C - Y`` (the same cost and stationary axes): that took 2-3x the
    evaluations on row 23r (its Gauss-Newton matrix carries the frame's turn).  ``G`` one grid (m, n, 3),
    or a stack (K, m, n, 3) of grids of one shape (a square grid's two orientations) with ``which`` (S,) the
    grid of each start: one call for the starts of every grid, each start's row as in a call of its own grid
    alone, bit for bit (every operation is per row; tests/test_tnet_search10.py)."""
    Gs = np.asarray(G)[None] if np.ndim(G) == 3 else np.asarray(G)
    m, n = Gs.shape[1:3]
    which = np.zeros(len(R0s), dtype=int) if which is None else np.asarray(which)
    cs = np.stack([g.reshape(-1, 3).mean(axis=0) for g in Gs])                      # each grid's centroid
    Gcs = np.stack([(g.reshape(-1, 3) - c).T for g, c in zip(Gs, cs)])              # (K, 3, m n)
    R0s, q0s = np.asarray(R0s), np.asarray(p0s) - cs[which]
    one = Gcs.shape[0] == 1

    def resid(Z, idx):
        B = Z.shape[0]
        rv = np.zeros((B, 3))
        rv[:, :2] = Z[:, :2]
        R = R0s[idx] @ rotation_from_vector(rv)                                       # (B, 3, 3)
        o = q0s[idx] + np.einsum("bij,bj->bi", R[:, :, :2], Z[:, 2:4])
        Rt = np.swapaxes(R, 1, 2)
        Gc = Gcs[0] if one else Gcs[which[idx]]
        Y = (Rt @ Gc - np.einsum("bji,bj->bi", R, o)[:, :, None]).reshape(B, 3, m, n)
        D = np.empty((B, 3, m, n))
        for k, A in enumerate(_rank_one(Y[:, 0], Y[:, 1])):
            D[:, k] = A - Y[:, k]
        D[:, 2] = (np.add.reduce(Y[:, 2], axis=-1) / n)[:, :, None] - Y[:, 2]   # the rows' means (mean's bytes)
        return (R @ D.reshape(B, 3, m * n)).reshape(B, -1) / diag
    return resid


def _fit_oriented(G, diag, max_evaluations):
    """The axis search from every start of :func:`_starts` at once (numeric.lockstep_lm): ``(cost, R, o,
    evaluations)`` of the start that ends nearest in the least-squares sense."""
    return _search((G,), diag, max_evaluations)[0]


def _search(grids, diag, max_evaluations):
    """:func:`_fit_oriented` of each oriented grid of ``grids`` in **one** numeric.lockstep_lm run (the starts
    of every orientation problems of one batch: one loop's bookkeeping instead of one per orientation; each
    orientation's residual called on its own problems' rows, so every problem takes the steps it took in a run
    of its orientation alone): a list of ``(cost, R, o, evaluations)``.  Grids of one shape (a square grid's two
    orientations) share one residual call per batch (:func:`_start_residuals` of the stack: the same rows, bit
    for bit; half the calls, ~20 % of the fit's CPU on Table 1's 7 x 7 rows 17b / 18b, notes/small10.md)."""
    from .lockstep_lm import lockstep_least_squares
    parts, R0s, p0s, lo = [], [], [], 0
    for G in grids:
        starts = _starts(G)
        R0, p0 = np.stack([R for R, _ in starts]), np.stack([p for _, p in starts])
        parts.append((lo, lo + len(starts), G))
        R0s.append(R0)
        p0s.append(p0)
        lo += len(starts)
    width = 3 * grids[0].shape[0] * grids[0].shape[1]
    if len({G.shape for G in grids}) == 1:                      # one residual call for every grid's starts
        which = np.concatenate([np.full(end - first, g) for g, (first, end, _) in enumerate(parts)])
        batch = _start_residuals(np.stack(grids), diag, np.concatenate(R0s), np.concatenate(p0s), which)
    else:
        resids = [(first, end, _start_residuals(G, diag, R0, p0))
                  for (first, end, G), R0, p0 in zip(parts, R0s, p0s)]

        def batch(Z, idx):
            out = np.empty((Z.shape[0], width))
            for first, end, resid in resids:
                sel = (idx >= first) & (idx < end)
                if sel.any():
                    out[sel] = resid(Z[sel], idx[sel] - first)
            return out
    R0s, p0s = np.concatenate(R0s), np.concatenate(p0s)
    sol = lockstep_least_squares(batch, np.zeros((lo, 4)), np.array([1.0, 1.0, diag, diag]),
                                 max_nfev=int(max_evaluations), xtol=AXIS_TOLERANCE, ftol=AXIS_TOLERANCE,
                                 gtol=AXIS_TOLERANCE)
    out = []
    for first, end, _ in parts:
        b = first + int(np.argmin(sol.cost[first:end]))
        z = sol.x[b]
        R = R0s[b] @ rotation_from_vector(np.array([z[0], z[1], 0.0]))
        o = p0s[b] + R[:, :2] @ z[2:]
        out.append((float(sol.cost[b]), R, o, int(sol.nfev[first:end].sum())))
    return out


def fit_axial_tnet_grid(target, grid_shape, max_evaluations: int = MAX_EVALUATIONS) -> AxialTNetFit:
    """The axial T-net closest to ``target`` (nV, 3) on a ``grid_shape`` vertex grid (module docstring).
    Raises MeshError for fewer than 2 x 2 vertices, a non-finite target, or a fit whose net degenerates
    (a profile edge or a scale of zero length: no flexion)."""
    m, n, T, G, diag = grid_target(target, grid_shape, "an axial T-net fit")
    grids = (G, G.transpose(1, 0, 2))
    found = _search(grids, diag, max_evaluations)
    evals = sum(f[3] for f in found)
    cost, transposed, R, o, Gt = min(((f[0], t, f[1], f[2], Gt) for t, (f, Gt) in enumerate(zip(found, grids))),
                                     key=lambda f: f[0])
    transposed = bool(transposed)
    lam, P, mu = axial_profiles(Gt, R, o)
    if np.any(is_degenerate_length(np.linalg.norm(np.diff(P, axis=0), axis=1), diag)) or \
            np.any(is_degenerate_length(np.abs(lam) * np.linalg.norm(P, axis=1).max(), diag)):
        raise MeshError("the axial T-net fit degenerates (a profile edge or a row of zero length: no flexion)")
    X = _net(lam, P, mu, R, o)
    if transposed:
        X = X.transpose(1, 0, 2)
    X = X.reshape(-1, 3)
    return AxialTNetFit((m, n), X, *fit_distances(X, T), evals, R=R, origin=o, scales=lam, profile=P, heights=mu,
                        transposed=transposed)
