"""The discrete surface of revolution nearest a grid mesh, and its exact flexion (paper 4.1 with the
class kept; Fig. 7, Prop. 2.8; the T-nets of numeric.catalog.revolution).

Why: a remeshed pair of a surface of revolution and its isometric deformation (Fig. 7) gives, through
the conjugate cross field of meridians and parallels (3.2.2), a planar quad mesh M close to a discrete
surface of revolution

    V(i, j) = o + R (r_i cos(j theta), r_i sin(j theta), z_i),

whose faces are isosceles trapezoids.  Such a mesh flexes exactly: as the rotation step theta changes
to theta', every trapezoid stays congruent when ``r_i' = r_i sin(theta/2) / sin(theta'/2)`` (the
parallel chords kept) and ``z'_{i+1} - z'_i = s_i sqrt(l_i^2 - (r'_{i+1} - r'_i)^2)`` (the legs l_i
kept, s_i the sign of the meridian's rise).  The interpolation of 3.5.3 reaches E_max ~ 1e-6 but a
mesh that the certifier finds rigid (notes/remesh2.md: lower bound of a submesh's defect 3.4e-4 rad
at tol 1e-4); the shape-free polish moves it off the planar meshes.  Here the flexible mesh is chosen
*in* the class, as numeric.voss_refine does for Voss nets:

* :func:`fit_revolution_net` finds the axis (o, R), the step theta and the profile (r_i, z_i)
  minimising the vertex distances to a target grid, in both grid orientations (which index runs
  along the parallels is not known), started from plane and circle fits of the parallels, solved by
  scipy.optimize.least_squares (trust-region reflective, finite differences: 2 m + 7 parameters,
  a closed-form evaluation each, cheap).  It reports the distance reached (over the target's bbox
  diagonal); the caller decides whether that is near enough.
* :meth:`RevolutionFit.flexion_to` picks theta' so that the flexed net, rigidly aligned (Kabsch),
  is nearest a second target (the remeshed M'), and returns N exact positions from theta to theta'
  with a screw motion interpolating the two placements (rigid motions per position keep the
  isometry), velocities exact to rounding by the complex step.

Nothing here is specific to the remeshing pair: any grid mesh near a discrete surface of revolution
is fitted; a mesh that is not near one gets a large ``distance`` (measured, not raised).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, grid_faces

__all__ = ["RevolutionFit", "fit_revolution_net", "DOMAIN_MARGIN"]

#: Complex step of the velocities (exact to rounding for an analytic map).
_COMPLEX_STEP = 1e-30
#: Margin kept inside theta's domain (a leg turning horizontal ends it): the fraction of
#: ``l_i^2`` that ``(r'_{i+1} - r'_i)^2`` may reach.
DOMAIN_MARGIN = 0.98


def _rodrigues(w):
    """Rotation matrix of the rotation vector ``w`` (3,), complex-safe (no abs, no branch on w)."""
    t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]], dtype=np.result_type(w, 1.0))
    if abs(t2) < 1e-24:
        return np.eye(3) + K + 0.5 * K @ K
    t = np.sqrt(t2)
    return np.eye(3) + (np.sin(t) / t) * K + ((1 - np.cos(t)) / t2) * (K @ K)


def _log_rotation(R):
    """Rotation vector of a proper rotation R (angle below pi)."""
    c = np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)
    a = np.arccos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if a < 1e-12:
        return 0.5 * v
    return a / (2 * np.sin(a)) * v


def _local(r, z, theta, n):
    """Local vertices (m, n, 3) of the net with profile (r, z) and step theta."""
    ang = np.arange(n)[None, :] * theta
    return np.stack([r[:, None] * np.cos(ang), r[:, None] * np.sin(ang),
                     np.broadcast_to(z[:, None], (r.shape[0], n))], axis=-1)


def _kabsch(A, B):
    """(R, o): the proper rigid motion x -> R x + o taking A (k, 3) nearest B."""
    a0, b0 = A.mean(0), B.mean(0)
    U, _, Vt = np.linalg.svd((A - a0).T @ (B - b0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, b0 - R @ a0


@dataclass(frozen=True)
class RevolutionFit:
    """The fitted net: ``transposed`` (True: the target's grid columns are the meridians' index),
    ``rotation`` R (3, 3) and ``origin`` o (3,) of its axis frame, ``theta``, profile ``r``, ``z``
    (m,), ``grid_shape`` of the target, ``positions`` (nV, 3) in the target's vertex order,
    ``distance`` / ``rms`` (vertex distances to the target over its bbox diagonal), ``evaluations``."""

    transposed: bool
    rotation: np.ndarray
    origin: np.ndarray
    theta: float
    r: np.ndarray
    z: np.ndarray
    grid_shape: tuple
    positions: np.ndarray
    distance: float
    rms: float
    evaluations: int

    @property
    def chords(self):
        return 2 * self.r * np.sin(abs(self.theta) / 2)

    @property
    def legs(self):
        return np.hypot(np.diff(self.r), np.diff(self.z))

    def domain(self):
        """(lo, hi) of |theta'|: the legs stay non-horizontal (DOMAIN_MARGIN) and theta' < pi."""
        c, l = self.chords, self.legs
        s = float(np.max(np.abs(np.diff(c)) / (2 * l * np.sqrt(DOMAIN_MARGIN))))
        return (2 * np.arcsin(min(s, 1.0)), np.pi)

    def _order(self, G):
        """Local grid (m, n, 3) -> the target's vertex order (nV, 3)."""
        return (np.swapaxes(G, 0, 1) if self.transposed else G).reshape(-1, 3)

    def local(self, theta):
        """Local vertices (m, n, 3) of the flexed net at step ``theta`` (same sign as self.theta)."""
        sg = np.sign(self.theta)
        m, n = self.r.shape[0], (self.grid_shape[0] if self.transposed else self.grid_shape[1])
        ch, l = self.chords, self.legs
        r = ch / (2 * np.sin(sg * theta / 2))
        dr = np.diff(r)
        dz = np.sign(np.diff(self.z)) * np.sqrt(l ** 2 - dr * dr)
        z = self.z[0] + np.concatenate([np.zeros(1, dtype=np.result_type(theta, 1.0)), np.cumsum(dz)])
        return _local(r, z, theta, n)

    def flexion_to(self, target, n_positions: int, max_evaluations: int = 200):
        """N exact positions (MeshSequence with velocities) from this net (position 0, in place) to
        the flexed net nearest ``target`` (nV, 3) after a rigid alignment (position N-1), and the
        vertex distance of that last position to ``target`` over its bbox diagonal."""
        from scipy.optimize import minimize_scalar
        T = np.asarray(target, dtype=np.float64)
        diag = float(np.linalg.norm(T.max(0) - T.min(0)))
        lo, hi = self.domain()
        sg = float(np.sign(self.theta))

        def dist(a):
            X = self._order(self.local(sg * a))
            R, o = _kabsch(X, T)
            return float(np.sqrt(np.mean(np.sum((X @ R.T + o - T) ** 2, axis=1)))) / diag

        res = minimize_scalar(dist, bounds=(lo, hi), method="bounded",
                              options=dict(xatol=1e-12, maxiter=int(max_evaluations)))
        th1 = sg * float(res.x)
        X1 = self._order(self.local(th1))
        R1, o1 = _kabsch(X1, T)
        R0, o0 = self.rotation, self.origin
        w = _log_rotation(R1 @ R0.T)

        def place(t):
            th = self.theta + t * (th1 - self.theta)
            Rt = _rodrigues(t * w) @ R0
            return self._order(self.local(th)) @ Rt.T + ((1 - t) * o0 + t * o1)

        ts = np.linspace(0.0, 1.0, int(n_positions))
        P = np.stack([place(t) for t in ts])
        Vd = np.stack([place(t + 1j * _COMPLEX_STEP).imag / _COMPLEX_STEP for t in ts])
        d_end = float(np.max(np.linalg.norm(P[-1] - T, axis=1)) / diag)
        m, n = self.grid_shape
        seq = MeshSequence(P, grid_faces(m, n), (m, n), velocities=Vd,
                           meta=dict(flexible=True, planar=True, parameter="t: theta from the fitted "
                                     f"{self.theta:.6g} to {th1:.6g} (discrete surface of revolution)"))
        return seq, d_end, th1


def _initial(G):
    """Start (R, o, theta, r, z) from a local grid G (m, n, 3) whose index 1 runs along the
    parallels: plane fits of the parallels give the axis direction, circle fits its point."""
    m, n = G.shape[:2]
    normals = []
    for i in range(m):
        Q = G[i] - G[i].mean(0)
        nrm = np.linalg.svd(Q)[2][-1]
        normals.append(nrm if not normals or nrm @ normals[0] >= 0 else -nrm)
    a = np.mean(normals, axis=0)
    a /= np.linalg.norm(a)
    e1 = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, 0]           # any unit vector orthogonal to a
    e2 = np.cross(a, e1)
    uv = np.stack([G @ e1, G @ e2], axis=-1)                        # (m, n, 2)
    centres = []
    for i in range(m):                                             # Kasa circle fit
        x, y = uv[i, :, 0], uv[i, :, 1]
        A = np.stack([x, y, np.ones_like(x)], axis=1)
        sol = np.linalg.lstsq(A, x * x + y * y, rcond=None)[0]
        centres.append(sol[:2] / 2)
    c = np.mean(centres, axis=0)
    o = c[0] * e1 + c[1] * e2
    rel = uv - c
    phi = np.unwrap(np.arctan2(rel[..., 1], rel[..., 0]), axis=1)
    theta = float(np.median(np.diff(phi, axis=1)))
    phi0 = float(np.mean(phi[:, 0]))
    ex = np.cos(phi0) * e1 + np.sin(phi0) * e2
    R = np.stack([ex, np.cross(a, ex), a], axis=1)
    r = np.linalg.norm(rel, axis=-1).mean(1)
    z = (G @ a).mean(1)
    return R, o, theta, r, z


def _fit_oriented(G, diag, max_evaluations):
    from scipy.optimize import least_squares
    m, n = G.shape[:2]
    R0, o0, th0, r0, z0 = _initial(G)
    if not (np.isfinite(th0) and np.all(np.isfinite(r0)) and abs(th0) > 0):
        return None

    def unpack(x):
        return _rodrigues(x[:3]) @ R0, o0 + x[3:6], x[6], x[7:7 + m], x[7 + m:]

    def resid(x):
        R, o, th, r, z = unpack(x)
        return ((_local(r, z, th, n) @ R.T + o - G) / diag).ravel()

    x0 = np.concatenate([np.zeros(6), [th0], r0, z0])
    sol = least_squares(resid, x0, method="trf", x_scale="jac", max_nfev=int(max_evaluations))
    R, o, th, r, z = unpack(sol.x)
    X = _local(r, z, th, n) @ R.T + o
    return R, o, float(th), r, z, X, int(sol.nfev)


def fit_revolution_net(target, grid_shape, max_evaluations: int = 2000) -> RevolutionFit:
    """The discrete surface of revolution nearest ``target`` (nV, 3) on a ``grid_shape`` vertex grid
    (module docstring), the better of the two grid orientations.  Raises MeshError for a grid with
    fewer than 3 vertices a side; a target far from every such net gives a large ``distance``."""
    m, n = (int(v) for v in grid_shape)
    T = np.asarray(target, dtype=np.float64)
    if m < 3 or n < 3 or T.shape != (m * n, 3):
        raise MeshError(f"a surface-of-revolution fit needs a grid of at least 3 x 3 vertices and positions "
                        f"({m * n}, 3), got {m} x {n} and {T.shape}")
    diag = float(np.linalg.norm(T.max(0) - T.min(0)))
    G = T.reshape(m, n, 3)
    best = None
    for transposed, Gl in ((False, G), (True, np.swapaxes(G, 0, 1))):
        out = _fit_oriented(Gl, diag, max_evaluations)
        if out is None:
            continue
        R, o, th, r, z, X, nfev = out
        d = np.linalg.norm(X - Gl, axis=-1) / diag
        if np.any(r <= 0):
            continue
        fit = RevolutionFit(transposed, R, o, th, r, z, (m, n),
                            (np.swapaxes(X, 0, 1) if transposed else X).reshape(-1, 3),
                            float(d.max()), float(np.sqrt(np.mean(d * d))), nfev)
        if best is None or fit.rms < best.rms:
            best = fit
    if best is None:
        raise MeshError("no discrete surface of revolution fits the target (degenerate parallels)")
    return best
