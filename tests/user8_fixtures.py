"""Independent fixtures of engineer user8 (an outside user's and adversarial reviewer's runs, eighth session).

numpy only: nothing of ``numeric`` or ``algebra`` (nor of user4's / user5's fixtures) is imported, so the meshes,
their flexions and the rigidity evidence come from code that shares nothing with qmm.  Every builder returns
``(positions (N, nV, 3), faces (nF, 4), grid_shape)``, faces in grid order ``(i, j), (i, j+1), (i+1, j+1),
(i+1, j)``.

Constructions:

- :func:`tnet`: a generic (non-axial) T-net (Sauer): row 0 and column 0 are random space polylines and every
  face is a trapezoid, ``x[i+1, j+1] = x[i, j+1] + lam[i, j] (x[i+1, j] - x[i, j])`` with random ``lam``: the
  edges ``i -> i+1`` of each face are parallel.
- :func:`voss_net`: a discrete Voss net found by minimum-norm Gauss-Newton from a random smooth grid onto the
  variety "planar faces, every interior vertex isogonal (opposite sector angles equal)"; the Jacobian by the
  complex step.
- :func:`qnet`: a generic planar-faced net (each new vertex a random affine combination in the plane of three):
  rigid; :func:`skew_grid`: a random smooth grid with skew faces: rigid.
- :func:`flex`: this module's own flexion solver: continuation in the distance of two vertices with every
  face kept congruent (its six vertex-pair distances and, for skew faces, the signed volume), the first face held;
  minimum-norm Newton on the whole system (complex-step Jacobian).  A flexible net moves with residual ~1e-15;
  a rigid one cannot (the drive residual stays of order of the step): that is this module's independent
  evidence of flexibility / rigidity.
- :func:`other_configurations`: exactly isometric, incongruent configurations of a rigid net (Newton on the
  congruence system from random fold perturbations; only orientation-keeping solutions, deduplicated up to
  rigid motion), and :func:`mirror` (the reflected positions: isometric, every face's orientation reversed).
"""
from __future__ import annotations

import numpy as np

PAIRS = ((0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3))


def grid_faces(rows, cols):
    """Quads of a vertex grid ``rows x cols`` in grid order."""
    return np.array([[i * cols + j, i * cols + j + 1, (i + 1) * cols + j + 1, (i + 1) * cols + j]
                     for i in range(rows - 1) for j in range(cols - 1)], dtype=np.int64)


def _polyline(rng, n, step=1.0, direction=(1.0, 0.0, 0.0), wobble=0.35):
    d = np.asarray(direction, float)
    pts = [np.zeros(3)]
    for _ in range(n - 1):
        e = d + wobble * rng.standard_normal(3)
        pts.append(pts[-1] + step * e / np.linalg.norm(e) * rng.uniform(0.8, 1.2))
    return np.array(pts)


def _grid_from_boundary(rows, cols, seed, corner):
    """One position of a grid net: random row-0 and column-0 polylines, then each vertex (i + 1, j + 1) from
    its three neighbours by ``corner(rng, X, i, j)``, in row order (the draws in that order)."""
    rng = np.random.default_rng(seed)
    X = np.zeros((rows, cols, 3))
    X[0] = _polyline(rng, cols, direction=(0.0, 1.0, 0.0))
    X[:, 0] = _polyline(rng, rows, direction=(1.0, 0.0, 0.3))
    for i in range(rows - 1):
        for j in range(cols - 1):
            X[i + 1, j + 1] = corner(rng, X, i, j)
    return X.reshape(-1, 3)[None], grid_faces(rows, cols), (rows, cols)


def tnet(rows=4, cols=5, seed=0):
    """One position of a generic T-net (trapezoid faces, the ``i``-edges of each face parallel)."""
    def corner(rng, X, i, j):
        lam = rng.uniform(0.8, 1.25)
        return X[i, j + 1] + lam * (X[i + 1, j] - X[i, j])
    return _grid_from_boundary(rows, cols, seed, corner)


def qnet(rows=4, cols=4, seed=0):
    """One position of a generic planar-faced net: rigid (no flexible class)."""
    def corner(rng, X, i, j):
        a, b = rng.uniform(0.8, 1.2, 2)
        return X[i, j] + a * (X[i + 1, j] - X[i, j]) + b * (X[i, j + 1] - X[i, j])
    return _grid_from_boundary(rows, cols, seed, corner)


def _smooth_grid(rows, cols, rng, amp=0.3):
    i, j = np.meshgrid(np.arange(rows, dtype=float), np.arange(cols, dtype=float), indexing="ij")
    c = rng.standard_normal(6)
    z = amp * (c[0] * np.sin(0.7 * i + c[1]) + c[2] * np.cos(0.6 * j + c[3]) + 0.3 * c[4] * i * j / (rows * cols))
    X = np.stack([i + 0.08 * rng.standard_normal(i.shape), j + 0.08 * rng.standard_normal(i.shape), z], axis=-1)
    return X.reshape(-1, 3)


def skew_grid(rows=4, cols=4, seed=0):
    """One position of a random smooth grid (skew faces): rigid."""
    return _smooth_grid(rows, cols, np.random.default_rng(seed))[None], grid_faces(rows, cols), (rows, cols)


# ------------------------------------------------------------------ residuals (complex-step safe)

def _angle(a, b):
    c = (a * b).sum(-1) / np.sqrt((a * a).sum(-1) * (b * b).sum(-1))
    return np.arccos(c)


def _star_edges(X, rows, cols):
    """(m, 4, 3) edges of the interior vertex stars, going round: (i, j+1), (i+1, j), (i, j-1), (i-1, j)."""
    G = X.reshape(rows, cols, 3)
    c = G[1:-1, 1:-1]
    return np.stack([G[1:-1, 2:] - c, G[2:, 1:-1] - c, G[1:-1, :-2] - c, G[:-2, 1:-1] - c], axis=2).reshape(-1, 4, 3)


def _voss_residual(x, F, rows, cols):
    X = x.reshape(-1, 3)
    Q = X[F]
    planar = ((np.cross(Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0]) * (Q[:, 3] - Q[:, 0])).sum(-1))
    E = _star_edges(X, rows, cols)
    s = [_angle(E[:, k], E[:, (k + 1) % 4]) for k in range(4)]
    return np.concatenate([planar, s[0] - s[2], s[1] - s[3]])


def _jacobian(fun, x, *args):
    h = 1e-30
    cols = []
    for k in range(x.size):
        xc = x.astype(complex)
        xc[k] += 1j * h
        cols.append(fun(xc, *args).imag / h)
    return np.array(cols).T


def _newton(fun, x, *args, iterations=60, goal=1e-15):
    """Minimum-norm Gauss-Newton onto ``fun == 0`` from ``x``; returns (x, |r|_inf)."""
    for _ in range(iterations):
        r = fun(x.astype(complex), *args).real
        if np.abs(r).max() < goal:
            break
        J = _jacobian(fun, x, *args)
        x = x - np.linalg.lstsq(J, r, rcond=None)[0]
    return x, np.abs(fun(x.astype(complex), *args).real).max()


def voss_net(rows=4, cols=5, seed=0, amp=1.0):
    """One position of a discrete Voss net (planar faces, isogonal interior vertices), to ~1e-15; ``amp``
    the height of the random start (0.3 gives nets within 0.05 rad of flat: near the flat state's node)."""
    rng = np.random.default_rng(seed)
    F = grid_faces(rows, cols)
    x, res = _newton(_voss_residual, _smooth_grid(rows, cols, rng, amp).ravel(), F, rows, cols)
    if res > 1e-13:
        raise RuntimeError(f"voss_net seed {seed}: residual {res:.1e}")
    return x.reshape(-1, 3)[None], F, (rows, cols)


# ------------------------------------------------------------------ this module's flexion solver

def _signed_volumes(Q):
    return (np.cross(Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0]) * (Q[:, 3] - Q[:, 0])).sum(-1)


class _Congruence:
    """Residuals of 'every face congruent to the reference, face 0 held, |x_a - x_b| = d'."""

    def __init__(self, X0, F, handle):
        self.F, self.X0, self.handle = F, X0, handle
        Q = X0[F]
        self.scale = np.abs(X0 - X0.mean(0)).max()
        self.L2 = np.stack([((Q[:, a] - Q[:, b]) ** 2).sum(-1) for a, b in PAIRS], axis=1)
        self.vol = _signed_volumes(Q)
        self.held = np.unique(F[0])
        self.target = None

    def __call__(self, x):
        X = x.reshape(-1, 3)
        Q = X[self.F]
        L2 = np.stack([((Q[:, a] - Q[:, b]) ** 2).sum(-1) for a, b in PAIRS], axis=1)
        s = self.scale
        parts = [(L2 - self.L2).ravel() / s ** 2, (_signed_volumes(Q) - self.vol) / s ** 3,
                 (X[self.held] - self.X0[self.held]).ravel() / s]
        if self.target is not None:
            a, b = self.handle
            parts.append(np.atleast_1d((np.sqrt(((X[a] - X[b]) ** 2).sum()) - self.target) / s))
        return np.concatenate(parts)


def handle_distance(X, handle):
    a, b = handle
    return float(np.linalg.norm(X[a] - X[b]))


def flex(X0, F, handle, targets, goal=1e-14):
    """Positions of ``X0``'s flexion at the handle distances ``targets`` (continuation from X0 in small
    steps); raises RuntimeError where a step's residual stays above ``goal`` (no flexion reaches it)."""
    sys = _Congruence(np.asarray(X0, float), F, handle)
    x = sys.X0.ravel().copy()
    d0 = handle_distance(sys.X0, handle)
    out, prev = [], None
    for t in targets:
        n_steps = max(1, int(np.ceil(abs(t - d0) / (0.01 * sys.scale))))
        for d in np.linspace(d0, t, n_steps + 1)[1:]:
            sys.target = d
            guess = x if prev is None else x + (x - prev)            # secant predictor
            prev_x = x
            x, res = _newton(sys, guess, iterations=30, goal=goal)
            if res > goal:
                x, res = _newton(sys, prev_x, iterations=30, goal=goal)
            if res > goal:
                raise RuntimeError(f"no flexion reaches handle distance {d:.6g} (residual {res:.1e})")
            prev = prev_x
            d0 = d
        out.append(x.reshape(-1, 3).copy())
    return np.array(out)


def isometry_error(P, F):
    """max over positions and faces of the relative change of the six distances against position 0."""
    Q = P[:, F]
    L = np.stack([np.linalg.norm(Q[:, :, a] - Q[:, :, b], axis=-1) for a, b in PAIRS], axis=-1)
    return float(np.abs(L - L[:1]).max() / L.mean())


def mirror(X):
    """The reflected mesh (x -> -x): every pair distance kept, every face's orientation reversed."""
    Y = np.array(X, float).copy()
    Y[..., 0] *= -1.0
    return Y


def congruence_distance(A, B):
    """Kabsch: the least max vertex distance of B to A over proper rigid motions (relative to A's size)."""
    a, b = A - A.mean(0), B - B.mean(0)
    U, _, Vt = np.linalg.svd(b.T @ a)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    R = U @ D @ Vt
    return float(np.abs(b @ R - a).max() / np.abs(a).max())


def other_configurations(X0, F, count=2, seed=0, tries=80, kick=0.4):
    """Up to ``count`` further configurations of ``X0`` with every face congruent to its own (orientation kept),
    pairwise incongruent (Kabsch distance > 1e-3); Newton from random rotations of the vertices about face 0."""
    rng = np.random.default_rng(seed)
    sys = _Congruence(np.asarray(X0, float), F, (0, 1))
    found = [sys.X0]
    for _ in range(tries):
        Y = sys.X0 + kick * sys.scale * rng.standard_normal(sys.X0.shape) * 0.3
        Y[sys.held] = sys.X0[sys.held]
        y, res = _newton(sys, Y.ravel(), iterations=60, goal=1e-15)
        Y = y.reshape(-1, 3)
        if res > 1e-14:
            continue
        if all(congruence_distance(Z, Y) > 1e-3 for Z in found):
            found.append(Y)
            if len(found) > count:
                break
    return np.array(found[1:])


def axial_tnet(rows=4, cols=5, seed=0, axis=(0.0, 0.0, 1.0)):
    """One position of a T-net of homothetic rows: row ``i`` is ``c_i + s_i q`` for one planar, non-regular
    polygon ``q`` in the plane z = 0, with centres ``c_i`` on the line through 0 along ``axis`` at heights
    ``h_i``.  A vertical ``axis`` gives an axial T-net (flexible); an oblique one (measured: (0.4, 0.1, 1))
    does not flex (this module's :func:`flex` stalls at a residual 2e-6 on the first 1 % step)."""
    rng = np.random.default_rng(seed)
    ang = np.cumsum(rng.uniform(0.3, 0.6, cols - 1))
    r = rng.uniform(0.8, 1.2, cols)
    q = np.stack([3 * np.cos(np.r_[0, ang]) * r, 3 * np.sin(np.r_[0, ang]) * r, np.zeros(cols)], axis=1)
    w = np.asarray(axis, float)
    h = np.cumsum(np.r_[0, rng.uniform(0.7, 1.3, rows - 1)])
    s = np.cumprod(np.r_[1, rng.uniform(0.75, 1.3, rows - 1)])
    X = np.concatenate([h[i] * w / w[2] + s[i] * q for i in range(rows)])
    return X[None], grid_faces(rows, cols), (rows, cols)


def close_configurations(X0, F, delta, seed=1, skew=False):
    """A rigid mesh near ``X0`` in two exactly isometric configurations ``X``, ``Y`` whose handle distances
    (vertices 0 and last) differ by ``delta`` times the mesh's size: minimum-norm Newton on both positions
    (``X`` planar-faced unless ``skew``, faces of ``Y`` congruent to those of ``X`` with the same signed
    volumes, face 0 held in both).  Returns ``(X, Y, residual)``."""
    nV = len(X0)
    rng = np.random.default_rng(seed)
    h = (0, nV - 1)
    s = np.abs(X0 - X0.mean(0)).max()
    held = np.unique(F[0])

    def fun(z):
        X, Y = z[:3 * nV].reshape(-1, 3), z[3 * nV:].reshape(-1, 3)
        QX, QY = X[F], Y[F]
        parts = [] if skew else [_signed_volumes(QX) / s ** 3]
        parts += [(((QX[:, a] - QX[:, b]) ** 2).sum(-1) - ((QY[:, a] - QY[:, b]) ** 2).sum(-1)) / s ** 2
                  for a, b in PAIRS]
        parts += [(_signed_volumes(QX) - _signed_volumes(QY)) / s ** 3, (X[held] - Y[held]).ravel() / s,
                  (X[held] - X0[held]).ravel() / s]
        dY = np.sqrt(((Y[h[0]] - Y[h[1]]) ** 2).sum())
        dX = np.sqrt(((X[h[0]] - X[h[1]]) ** 2).sum())
        parts.append(np.atleast_1d((dY - dX - delta * s) / s))
        return np.concatenate(parts)

    z = np.concatenate([X0.ravel(), (X0 + 1e-3 * s * rng.standard_normal(X0.shape)).ravel()])
    z, res = _newton(fun, z, iterations=80, goal=1e-15)
    return z[:3 * nV].reshape(-1, 3), z[3 * nV:].reshape(-1, 3), res
