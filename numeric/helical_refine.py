"""Helical lattices: a skew-faced flexible class of any grid size (issue 9 item 5, issue 14 item 3, Fig. 23).

A *helical lattice* is the orbit of one point under two commuting screw motions ``A``, ``B`` about one
axis: in the axis frame

    V(i, j) = ( r cos(phi_0 + i a + j b),  r sin(phi_0 + i a + j b),  z_0 + i h + j k ),

every vertex on the circular cylinder of radius ``r``.  Every face is the image of face (0, 0) under
``A^i B^j``, so all faces are congruent; they are skew (a tetrahedron) unless ``a b`` and ``h k`` are
special.  The faces stay congruent to face (0, 0) exactly when the four distances of its vertex ``p``
to ``A p``, ``B p``, ``A B p`` and ``A^-1 B p`` stay, where a screw ``(angle t, shift s)`` moves ``p`` by

    |S p - p|^2 = 2 r^2 (1 - cos t) + s^2                                      (*)

(the two remaining face distances, ``|A B p - A p| = |B p - p|`` and ``|A B p - B p| = |A p - p|``, follow
from the symmetry).  Four equations (*) in the five unknowns ``(r, a, b, h, k)``: a one-parameter family,
so every helical lattice flexes, with all faces rigid and hinges in the edges, whatever its size (the
degree-of-freedom count of benchmarks/skew_counts.py is beaten by the symmetry: a generic ``m x n``-face
mesh has ``(m - 2)(n - 2) - 1`` more face-distance constraints than unknowns per position).  The flexion
rolls the lattice onto cylinders of other radii: the discrete counterpart of the isometric bending of a
cylinder, and the vertices stay on the (bent) cylinder at every position.

:meth:`HelicalFit.flexion` follows the family in the parameter ``log(r / r_0)``: at each ``r`` the two
unknowns ``(a, b)`` solve two equations (``h``, ``k`` then follow from (*) with their signs) by Newton's
method continued from the previous sample, to rounding (where a shift (*) would turn imaginary -- it crosses
0 there -- by Newton in all four unknowns ``(a, b, h, k)``; the family ends at a turning point of r); velocities
are exact (implicit-function theorem on (*)).  :func:`fit_helical_lattice` finds the helical lattice nearest to a target grid
(least squares over the 11 parameters: axis direction 2, axis point 2, ``r, phi_0, z_0, a, b, h, k``;
start from a cylinder fit about each principal direction; the three starts in one numeric.lockstep_lm run,
scipy trf's trust region: before fits9 one scipy.optimize.least_squares (trf) run per start, the same minima,
its per-iteration overhead ~1.4x the CPU; Levenberg-Marquardt's damping lost, one start running off to an
infinite radius: notes/fits9.md).  Reported ``distance``: the largest vertex distance to the target over its
bounding-box diagonal.  :func:`helical_distance_lower_bound` bounds that distance from below for every helical
lattice (qmm.pipelines.class_refine skips the fit when a nearer net is known).

Only cylinders: a target that is not close to a helical lattice on a cylinder (e.g. a Moebius-inverted
one, Table 1 rows 5/23l, 23r) is far from the class; the distance says how far.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MeshError
from .fitted_net import FittedNet, fit_distances, grid_target
from .rigid_motion import frame_about

__all__ = ["HelicalFit", "fit_helical_lattice", "helical_positions", "helical_family", "helical_distance_lower_bound"]

#: Newton iterations per sample of the family, and the residual accepted (relative to r^2).
NEWTON_ITERATIONS = 50
NEWTON_TOL = 1e-15
#: Default stretch of log(r / r_0) (either side is tried; the first that the family reaches is used).
FLEXION_STRETCH = 0.3
#: Largest |fold angle| on the default stretch (rad), as the other class fits.
FOLD_LIMIT = 2.0 * np.pi / 3.0
#: Largest step of the continuation in log(r / r_0) (sub-steps between two samples as needed).
MAX_STEP = 0.005
#: Samples of the default stretch scanned for the fold limit and the family's end.
STRETCH_SAMPLES = 21
MAX_EVALUATIONS = 2000
#: The fit's xtol / ftol / gtol (numeric.lockstep_lm's tests, scipy's meaning: converge to rounding).
FIT_TOLERANCE = 1e-15
#: Below this turn (rad) the axis rotation's Rodrigues coefficients are their series (error ~ t^4 / 120).
SMALL_TURN = 1e-4
#: Subtracted from :func:`helical_distance_lower_bound` (relative to the bounding-box diagonal): it absorbs the
#: rounding of the target's pair distances (each a few ulps of the diagonal), so the bound stays a bound.
LOWER_BOUND_SLACK = 1e-12
#: A target whose centroid is farther from the origin than this (x its bounding-box diagonal) is fitted about
#: its centroid and placed back: the fit's residuals of coordinates ~1e8 lost the fit (user11: a lattice at 1e-3
#: noise shifted by 1e8 fitted at 6.8e-2 instead of 1.5e-4, 1e7 at 1.535e-4); nearer targets keep their bits.
FAR_FROM_ORIGIN = 1e4


def helical_positions(r, a, b, h, k, phi0, z0, grid_shape):
    """Vertices (m*n, 3) of the helical lattice in its axis frame (module docstring)."""
    m, n = grid_shape
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    t = phi0 + i * a + j * b
    return np.stack([r * np.cos(t), r * np.sin(t), z0 + i * h + j * k], axis=-1).reshape(-1, 3)


def _invariants(r, a, b, h, k):
    """The four squared distances (*) of p to A p, B p, A B p, A^-1 B p."""
    q = lambda t, s: 2 * r * r * (1 - np.cos(t)) + s * s       # noqa: E731
    return np.array([q(a, h), q(b, k), q(a + b, h + k), q(b - a, k - h)])


def _hk(r, a, b, c, sh, sk):
    h2 = c[0] - 2 * r * r * (1 - np.cos(a))
    k2 = c[1] - 2 * r * r * (1 - np.cos(b))
    if h2 < 0 or k2 < 0:
        raise MeshError("the helical lattice's family leaves its domain (a screw shift turns imaginary)")
    return sh * np.sqrt(h2), sk * np.sqrt(k2)


def _newton(r, ab, c, sh, sk):
    """(a, b, h, k) at radius r with the invariants c, Newton from ab."""
    ab = np.array(ab, dtype=np.float64)

    def res(x):
        h, k = _hk(r, x[0], x[1], c, sh, sk)
        return (_invariants(r, x[0], x[1], h, k) - c)[2:]

    def jac(x):
        eps = 1e-7 * max(1.0, float(np.max(np.abs(x))))
        return np.stack([(res(x + eps * e) - res(x - eps * e)) / (2 * eps) for e in np.eye(2)], axis=1)

    ab = _damped_newton(res, jac, ab, c, r, "")
    h, k = _hk(r, ab[0], ab[1], c, sh, sk)
    return np.array([ab[0], ab[1], h, k])


def helical_family(r0, a, b, h, k, log_r):
    """Samples (K, 5) of ``(r, a, b, h, k)`` on the family through the given lattice at ``log(r / r0)``
    = ``log_r`` (K,), continued from the given lattice, and their
    exact derivatives d/d log r (K, 5).  Raises MeshError where the family ends.  Continuation steps are at
    most MAX_STEP, so the samples do not change the branch followed."""
    c = _invariants(r0, a, b, h, k)
    log_r = np.asarray(log_r, dtype=np.float64)
    order = np.argsort(np.abs(log_r))
    out, der = np.zeros((log_r.size, 5)), np.zeros((log_r.size, 5))
    for side in (-1.0, 1.0):
        y, t_prev = np.array([a, b, h, k], dtype=np.float64), 0.0
        for idx in order:
            t = float(log_r[idx])
            if (t < 0) != (side < 0):
                continue
            steps = max(1, int(np.ceil(abs(t - t_prev) / MAX_STEP)))
            for s in np.linspace(t_prev, t, steps + 1)[1:]:
                y = _continued(r0 * np.exp(s), y, c)
            t_prev = t
            r = r0 * np.exp(t)
            sol = _continued(r, y, c) if t != 0 else np.array([a, b, h, k])
            out[idx] = np.concatenate([[r], sol])
            der[idx] = _tangent(r, sol)
    return out, der


def _continued(r, y, c):
    """(a, b, h, k) at radius ``r`` from ``y``, the solution at the previous sample: Newton in (a, b) with the
    shifts from (*) and the signs of ``y`` (:func:`_newton`); where that Newton's start or steps leave the domain
    (a shift (*) imaginary: it crosses 0 there, or r turns), Newton in all four unknowns, whose equations (*)
    have no domain (:func:`_newton4`); the family ends where that fails too (a turning point of r)."""
    sh, sk = (1.0 if y[2] >= 0 else -1.0), (1.0 if y[3] >= 0 else -1.0)
    try:
        return _newton(r, y[:2], c, sh, sk)
    except MeshError:
        return _newton4(r, y, c)


def _newton4(r, y, c):
    """(a, b, h, k) at radius r with the invariants c: damped Newton on the four equations (*) from ``y``."""
    return _damped_newton(lambda x: _invariants(r, *x) - c, lambda x: _jacobian(r, *x)[:, 1:],
                          np.array(y, dtype=np.float64), c, r, "a turning point of r; ")


def _damped_newton(res, jac, x, c, r, why):
    """Newton on ``res(x) = 0`` from ``x`` to NEWTON_TOL relative to the invariants ``c``, each step halved while
    it leaves the domain (``res`` raises MeshError) or does not descend; MeshError where it does not converge."""
    scale = max(float(np.max(np.abs(c))), 1e-300)
    f = res(x)
    for _ in range(NEWTON_ITERATIONS):
        if np.max(np.abs(f)) <= NEWTON_TOL * scale:
            break
        try:
            step = np.linalg.solve(jac(x), f)
        except np.linalg.LinAlgError:
            break
        for _ in range(30):
            try:
                g = res(x - step)
            except MeshError:
                g = None
            if g is not None and np.max(np.abs(g)) < np.max(np.abs(f)):
                break
            step = 0.5 * step
        else:
            break
        x, f = x - step, g
    if not np.all(np.isfinite(f)) or np.max(np.abs(f)) > 1e3 * NEWTON_TOL * scale:
        raise MeshError(f"the helical lattice's family does not continue to r = {r:.6g} "
                        f"({why}residual {np.max(np.abs(f)):.1e})")
    return x


def _jacobian(r, a, b, h, k):
    """Gradient rows (4, 5) of the four invariants (*) in (r, a, b, h, k)."""
    def row(t, s, ca, cb, ch, ck):
        return np.array([4 * r * (1 - np.cos(t)), 2 * r * r * np.sin(t) * ca, 2 * r * r * np.sin(t) * cb,
                         2 * s * ch, 2 * s * ck])
    return np.stack([row(a, h, 1, 0, 1, 0), row(b, k, 0, 1, 0, 1), row(a + b, h + k, 1, 1, 1, 1),
                     row(b - a, k - h, -1, 1, -1, 1)])


def _tangent(r, sol):
    """d (r, a, b, h, k) / d log r on the family (implicit-function theorem on (*))."""
    J = _jacobian(r, *sol)
    d = np.linalg.solve(J[:, 1:], -J[:, 0] * r)
    return np.concatenate([[r], d])


@dataclass(frozen=True)
class HelicalFit(FittedNet):
    """The fitted helical lattice (the fields of numeric.fitted_net.FittedNet: ``grid_shape``,
    ``positions`` (nV, 3) in the target's frame, ``distance`` / ``rms`` to the target over its bbox
    diagonal, ``evaluations``) with its axis frame ``R`` (3, 3; third column the axis), axis point
    ``origin``, ``params`` ``(r, a, b, h, k, phi0, z0)`` (module docstring) and ``skew`` (the largest face
    planarity: distance of a vertex from the plane of the other three over the mean edge)."""

    R: np.ndarray
    origin: np.ndarray
    params: tuple
    skew: float

    def flexion(self, n_positions: int, t_range=None):
        """N exact positions (numeric.MeshSequence, exact velocities d / d log r) of the fitted lattice;
        position 0 is the fitted lattice (log r = 0).  ``t_range`` (lo, hi) of log(r / r_0); default
        (0, +-FLEXION_STRETCH), the side the family reaches, shortened to keep folds within FOLD_LIMIT (or the
        part it reaches where it ends on both sides: :meth:`_stretch`)."""
        from .mesh import MeshSequence, grid_faces
        m, n = self.grid_shape
        if t_range is None:
            t_range = (0.0, self._stretch())
        ts = np.linspace(float(t_range[0]), float(t_range[1]), int(n_positions))
        X, D = self._positions(ts)
        meta = dict(name="helical_fit", flexible=True, planar=False, parameter="log(r / r_0) of the fitted "
                    "helical lattice", parameter_values=ts, frame=self.R, origin=self.origin)
        return MeshSequence(X, grid_faces(m, n), (m, n), velocities=D, meta=meta)

    def _positions(self, ts):
        r0, a, b, h, k, phi0, z0 = self.params
        fam, der = helical_family(r0, a, b, h, k, ts)
        X, D = [], []
        for (r, a_, b_, h_, k_), d in zip(fam, der):
            Y = helical_positions(r, a_, b_, h_, k_, phi0, z0, self.grid_shape)
            X.append(Y @ self.R.T + self.origin)
            m, n = self.grid_shape
            i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
            t = (phi0 + i * a_ + j * b_).ravel()
            dt = (i * d[1] + j * d[2]).ravel()
            dY = np.stack([d[0] * np.cos(t) - r * np.sin(t) * dt, d[0] * np.sin(t) + r * np.cos(t) * dt,
                           (i * d[3] + j * d[4]).ravel()], axis=-1)
            D.append(dY @ self.R.T)
        return np.array(X), np.array(D)

    def _stretch(self):
        """The default end of log(r / r_0): the first side (+FLEXION_STRETCH, then -FLEXION_STRETCH) the family
        reaches whole, shortened to keep folds within FOLD_LIMIT; when the family ends on both sides (r has a
        turning point there, which the parameter log r cannot pass: :func:`_continued`), the reachable part of
        the side whose folds move most before its end."""
        best = (0.0, 0.0)
        for whole in (True, False):
            for side in (FLEXION_STRETCH, -FLEXION_STRETCH):
                ts = np.linspace(0.0, side, STRETCH_SAMPLES)
                k, motion = self._within_fold_limit(ts if whole else ts[:self._reach(ts)])
                if whole and k >= 1:
                    return float(ts[k])
                if not whole and k >= 1 and motion > best[1]:
                    best = (float(ts[k]), motion)
            if best[1] > 0.0:
                return best[0]
        raise MeshError("the fitted helical lattice's family has no stretch within the fold limit")

    def _within_fold_limit(self, ts):
        """(k, motion): the last index of ``ts`` up to which every fold stays within FOLD_LIMIT (-1 when the
        family does not reach all of ``ts``) and the largest fold change up to it."""
        from .linkage import fold_angles
        from .mesh import grid_faces
        if ts.size < 2:
            return -1, 0.0
        try:
            X, _ = self._positions(ts)
        except MeshError:
            return -1, 0.0
        _, psi = fold_angles(X, grid_faces(*self.grid_shape))
        if not psi.size:
            return ts.size - 1, 0.0
        within = np.all(np.abs(psi) <= FOLD_LIMIT, axis=1)
        k = ts.size - 1 if within.all() else int(np.argmin(within)) - 1
        return k, (float(np.max(np.abs(psi[k] - psi[0]))) if k >= 1 else 0.0)

    def _reach(self, ts):
        """How many of the samples ``ts`` (from 0, one side) the family reaches: bisection on the prefix
        length (the continuation from 0 either reaches a sample or has ended before it)."""
        lo, hi = 1, ts.size + 1             # ts[:lo] is reached (log r = 0 is the lattice itself), ts[:hi] not
        while hi - lo > 1:
            mid = (lo + hi) // 2
            try:
                helical_family(*self.params[:5], ts[:mid])
                lo = mid
            except MeshError:
                hi = mid
        return lo


def helical_distance_lower_bound(target, grid_shape) -> float:
    """A lower bound, over the target's bounding-box diagonal, on the largest vertex distance of ``target``
    (nV, 3) from **every** helical lattice on ``grid_shape`` after any rigid motion -- so on the distance of
    :func:`fit_helical_lattice`'s net and of qmm.pipelines.class_refine's aligned candidate, whatever the fit
    finds.  Why: in a helical lattice the vertices ``(i, j)`` and ``(i + di, j + dj)`` are ``p`` and
    ``A^di B^dj p`` moved by ``A^i B^j`` (module docstring), so every pair of one grid offset ``(di, dj)`` is
    the same distance apart, ``|S p - p|`` of (*) for the screw ``S = A^di B^dj``; a mesh whose vertices lie
    within ``d`` of the target's changes each pair distance by at most ``2 d`` (triangle inequality), so
    ``d >= (max - min) / 4`` of the target's pair distances over any one offset.  The largest over all offsets,
    less LOWER_BOUND_SLACK (rounding), at least 0.  Raises MeshError as :func:`fit_helical_lattice`."""
    m, n, T, G, diag = grid_target(target, grid_shape, "a helical lattice bound")
    if m > n:                                         # the offsets cover both directions: loop the shorter
        G, m, n = G.transpose(1, 0, 2), n, m
    j, k = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    lo = np.full((m, 2 * n - 1), np.inf)
    hi = np.full((m, 2 * n - 1), -np.inf)
    for di in range(m):                               # pairs (r + di, j) - (r, k): offset (di, j - k)
        L = np.linalg.norm(G[di:, :, None, :] - G[:m - di, None, :, :], axis=-1)        # (m - di, n, n)
        np.minimum.at(lo[di], (j - k + n - 1).ravel(), L.min(axis=0).ravel())
        np.maximum.at(hi[di], (j - k + n - 1).ravel(), L.max(axis=0).ravel())
    width = np.where(np.isfinite(lo), hi - lo, 0.0)
    return max(float(width.max()) / 4.0 / diag - LOWER_BOUND_SLACK, 0.0)


def _start(G, axis):
    """Cylinder start about ``axis``: (R, origin, r, phi0, z0, a, b, h, k)."""
    m, n, _ = G.shape
    R = frame_about(axis)
    c = G.reshape(-1, 3).mean(axis=0)
    Y = (G - c) @ R
    x, y = Y[..., 0].ravel(), Y[..., 1].ravel()
    A = np.stack([x, y, np.ones_like(x)], axis=1)              # Kasa circle fit: x^2 + y^2 = 2 u x + 2 v y + w
    u, v, w = np.linalg.lstsq(A, x * x + y * y, rcond=None)[0] * np.array([0.5, 0.5, 1.0])
    r = float(np.sqrt(max(w + u * u + v * v, 1e-300)))
    o = c + R[:, 0] * u + R[:, 1] * v
    Z = (G - o) @ R
    phi = np.arctan2(Z[..., 1], Z[..., 0])
    phi = np.unwrap(np.unwrap(phi, axis=0), axis=1)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    M = np.stack([np.ones(m * n), i.ravel(), j.ravel()], axis=1)
    p0, a, b = np.linalg.lstsq(M, phi.ravel(), rcond=None)[0]
    z0, h, k = np.linalg.lstsq(M, Z[..., 2].ravel(), rcond=None)[0]
    return R, o, np.array([r, p0, z0, a, b, h, k])


def _skew(X, grid_shape):
    from .mesh import grid_faces
    F = grid_faces(*grid_shape)
    P = X[F]
    nrm = np.cross(P[:, 1] - P[:, 0], P[:, 3] - P[:, 0])
    d = np.abs(np.sum((P[:, 2] - P[:, 0]) * nrm, axis=1)) / np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)
    e = np.linalg.norm(P[:, 1] - P[:, 0], axis=1).mean()
    return float(d.max() / e)


def _axis_rotations(Z):
    """The rotations (B, 3, 3) of the rotation vectors ``(Z[:, 0], Z[:, 1], 0)`` (Rodrigues' formula
    ``I + sin(t) / t K + (1 - cos t) / t^2 K^2``, ``K`` the cross-product matrix, written out for a vector in
    the ``e1, e2`` plane; the series below SMALL_TURN).  (Session 11: each product formed once, ``-(a y)``
    for ``(-a) y`` -- negation is exact --, the nine entries stacked in one call: the same bytes.)"""
    x, y = Z[:, 0], Z[:, 1]
    t2 = x * x + y * y
    t = np.sqrt(t2)
    small = t < SMALL_TURN
    if small.any():
        ts = np.where(small, 1.0, t)
        a = np.where(small, 1.0 - t2 / 6.0, np.sin(ts) / ts)
        b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(ts)) / (ts * ts))
    else:                                                       # (ts is t: the same quotients)
        a, b = np.sin(t) / t, (1.0 - np.cos(t)) / (t * t)
    bx, by, ax, ay = b * x, b * y, a * x, a * y
    bxy = bx * y
    return np.stack([1.0 - by * y, bxy, ay, bxy, 1.0 - bx * x, -ax, -ay, ax, 1.0 - b * t2],
                    axis=1).reshape(Z.shape[0], 3, 3)


def _placed(Z, R0s, o0s, grid_shape, ij=None):
    """The lattices (B, m*n, 3) of parameter rows ``Z`` (B, 11) about the start frames ``R0s`` (B, 3, 3) and
    points ``o0s`` (B, 3): the frame ``R0`` turned by ``(Z[:, 0], Z[:, 1], 0)`` in its own frame, the axis
    point moved by ``Z[:, 2:4]`` along the turned frame's first two columns, :func:`helical_positions` of
    ``Z[:, 4:]`` placed there; and the frames ``R`` (B, 3, 3), axis points ``o`` (B, 3).  ``ij``: the grid's
    indices (:func:`_grid_indices`), when the caller keeps them."""
    i, j = _grid_indices(grid_shape) if ij is None else ij
    R = R0s @ _axis_rotations(Z)
    o = o0s + R[:, :, 0] * Z[:, 2, None] + R[:, :, 1] * Z[:, 3, None]
    P = Z[:, 4:, None]
    r, p0, z0, a, b, h, k = P[:, 0], P[:, 1], P[:, 2], P[:, 3], P[:, 4], P[:, 5], P[:, 6]
    t = p0 + i * a + j * b
    Y = np.stack([r * np.cos(t), r * np.sin(t), z0 + i * h + j * k], axis=1)             # (B, 3, m n)
    return np.swapaxes(R @ Y, 1, 2) + o[:, None, :], R, o


def _grid_indices(grid_shape):
    """``(i, j)`` (m n,) floats of vertex ``i n + j`` of an ``m x n`` grid (exact)."""
    m, n = grid_shape
    return np.divmod(np.arange(m * n, dtype=np.float64), n)


def _start_residuals(T, diag, R0s, o0s, grid_shape):
    """The fit's residuals of every start at once: ``resid(Z (B, 11), idx (B,))`` (B, m*n*3) of start
    ``idx[b]`` at parameters ``Z[b]``, ``(lattice - T) / diag`` (:func:`_placed`; numeric.lockstep_lm's batch
    function: each row depends on its own start and parameters only)."""
    R0s, o0s = np.asarray(R0s), np.asarray(o0s)
    ij = _grid_indices(grid_shape)

    def resid(Z, idx):
        X = _placed(Z, R0s[idx], o0s[idx], grid_shape, ij)[0]
        return ((X - T) / diag).reshape(Z.shape[0], -1)
    return resid


def fit_helical_lattice(target, grid_shape, max_evaluations: int = MAX_EVALUATIONS) -> HelicalFit:
    """The helical lattice nearest to ``target`` (nV, 3) on a ``grid_shape`` vertex grid (module
    docstring): the three starts of :func:`_start` (cylinders about the principal directions) in one
    numeric.lockstep_lm run (trust region, Gauss-Newton model), the least cost kept.  Raises MeshError for
    fewer than 2 x 2 vertices, a non-finite target, or a lattice that degenerates (zero radius or zero screw
    steps)."""
    from .lockstep_lm import lockstep_least_squares
    m, n, T, G, diag = grid_target(target, grid_shape, "a helical lattice fit")
    c = T.mean(axis=0)
    if float(np.abs(c).max()) > FAR_FROM_ORIGIN * diag:       # fitted about the centroid, placed back (user11)
        fit = fit_helical_lattice(T - c, (m, n), max_evaluations)
        r, a, b, h, k, p0, z0 = fit.params
        o = fit.origin + c
        X = helical_positions(r, a, b, h, k, p0, z0, (m, n)) @ fit.R.T + o      # as HelicalFit.flexion places it
        return HelicalFit((m, n), X, *fit_distances(X, T), fit.evaluations, R=fit.R, origin=o, params=fit.params,
                          skew=_skew(X, (m, n)))
    starts = [_start(G, ax) for ax in np.linalg.svd(T - c, full_matrices=False)[2]]
    R0s, o0s = np.stack([s[0] for s in starts]), np.stack([s[1] for s in starts])
    Z0 = np.stack([np.concatenate([np.zeros(4), s[2]]) for s in starts])
    sol = lockstep_least_squares(_start_residuals(T, diag, R0s, o0s, (m, n)), Z0, max_nfev=int(max_evaluations),
                                 xtol=FIT_TOLERANCE, ftol=FIT_TOLERANCE, gtol=FIT_TOLERANCE, secant=False,
                                 method="trust")
    best = int(np.argmin(sol.cost))
    Xb, Rb, ob = _placed(sol.x[best:best + 1], R0s[best:best + 1], o0s[best:best + 1], (m, n))
    X, R, o = Xb[0], Rb[0], ob[0]
    r, p0, z0, a, b, h, k = (float(v) for v in sol.x[best, 4:])
    if r <= 0 or (abs(a) <= 1e-12 and abs(h) <= 1e-12) or (abs(b) <= 1e-12 and abs(k) <= 1e-12):
        raise MeshError("the helical lattice fit degenerates (zero radius or a zero screw step)")
    return HelicalFit((m, n), X, *fit_distances(X, T), int(sol.nfev.sum()), R=R, origin=o,
                      params=(r, a, b, h, k, p0, z0), skew=_skew(X, (m, n)))
