"""Rigid 3x3 meshes given in several EXACTLY isometric configurations (test helper).

A small generator for the defect's adversarial tests (issue 10, item 1), kept in
``tests/`` (it joins ``numeric`` and ``algebra``, as tests may):

1. a random 3x3 mesh ``X`` (planar: a Q-net of targets, ``numeric.catalog``'s
   construction; skew: the targets themselves);
2. *design*: Gauss-Newton (minimum norm, finite differences) on the targets so
   that ``psi(X) + d * e`` is a second root of the four vertex relations of ``X``
   (a bistable snap, Fig. 9, with the two configurations ``d`` apart);
3. further real roots of the relations by multi-start Newton in fold-angle space;
4. each root is realised by turning the four side faces of ``X`` about their
   central edges (the central face stays) and placing each corner face on its
   two side faces (Kabsch): every face moves rigidly, so the positions are
   isometric to rounding (E_max ~ 1e-15) and planar faces stay planar.

The mesh is rigid: a generic mesh with a designed second root is not flexible
(tests check ``H != 0`` in ball arithmetic independently of the defect).
"""
from __future__ import annotations

import numpy as np

from algebra.bricard import CENTRAL, CORNER, LOCAL_FACES, SIDE, X_VAR, Y_VAR, submesh_fold_tangents, \
    submesh_relations, stack_matrices
from algebra.domains import FLOAT
from numeric.catalog import _qnet, _wavy_grid

IDX = np.arange(16)


def _points(X):
    return [tuple(X[..., q, k] for k in range(3)) for q in range(16)]


def fold_angles(X):
    """psi_1..psi_4 (w, z, v, u) of the central edges of 3x3 meshes (..., 16, 3) -> (..., 4)."""
    return 2 * np.arctan(np.stack(submesh_fold_tangents(FLOAT, _points(X)), -1))


def relations(X):
    """Normalised coefficient matrices (..., 4, 3, 3) of T1..T4 of meshes ``X`` (..., 16, 3)."""
    Q = [tuple(np.atleast_1d(c) for c in q) for q in _points(X)]
    T = stack_matrices(submesh_relations(FLOAT, Q).T)
    return T if X.ndim > 2 else T[0]


def _basis(a):
    s, c = np.sin(a / 2), np.cos(a / 2)
    return np.stack([c * c, s * c, s * s], -1), np.stack([-s * c, 0.5 * (c * c - s * s), s * c], -1)


def system(T, psi):
    """Values (..., 4) and Jacobian (..., 4, 4) of the four relations (trigonometric
    form R(a, b) = T(tan a/2, tan b/2) cos^2 cos^2) at fold angles psi (..., 4)."""
    T = np.broadcast_to(T, psi.shape[:-1] + (4, 3, 3))
    f = np.zeros(psi.shape)
    J = np.zeros(psi.shape + (4,))
    for k in range(4):
        fa, da = _basis(psi[..., X_VAR[k]])
        fb, db = _basis(psi[..., Y_VAR[k]])
        M = T[..., k, :, :]
        f[..., k] = np.einsum("...i,...ij,...j->...", fa, M, fb)
        J[..., k, X_VAR[k]] += np.einsum("...i,...ij,...j->...", da, M, fb)
        J[..., k, Y_VAR[k]] += np.einsum("...i,...ij,...j->...", fa, M, db)
    return f, J


def newton_roots(T, starts, iters=40):
    """Batched Newton on the square system from fold angles ``starts`` (S, 4):
    (roots (S, 4), converged (S,))."""
    p = np.array(starts, float)
    for _ in range(iters):
        f, J = system(T, p)
        with np.errstate(all="ignore"):
            try:
                dp = np.linalg.solve(J, f[..., None])[..., 0]
            except np.linalg.LinAlgError:
                dp = np.stack([np.linalg.lstsq(Jk, fk, rcond=None)[0] for Jk, fk in zip(J, f)])
        p = p - np.where(np.isfinite(dp), np.clip(dp, -0.5, 0.5), 0.0)
    f, _ = system(T, p)
    return p, (np.abs(f).max(-1) < 1e-13) & np.isfinite(p).all(-1)


def newton_root(T, psi):
    p, ok = newton_roots(T, np.asarray(psi, float)[None])
    return p[0], bool(ok[0])


def base_mesh(planar, seed):
    rng = np.random.default_rng(seed)
    targets = _wavy_grid(rng, 4, 4, 0.2 if planar else 0.3)
    return targets, rng


def mesh_of(targets, planar):
    return (_qnet(targets) if planar else targets).reshape(16, 3)


def design_second_root(planar, seed, d, direction=None, iters=30):
    """A mesh (16, 3) with a second configuration ``d`` (radians, 2-norm in
    fold angles) away from its own; returns (X, psi_own, psi_second) or None."""
    targets, rng = base_mesh(planar, seed)
    e = rng.standard_normal(4) if direction is None else np.asarray(direction, float)
    e = d * e / np.linalg.norm(e)
    h = 1e-7

    def resid(ts):                       # (K, 48) -> (K, 4)
        X = np.stack([mesh_of(t.reshape(4, 4, 3), planar) for t in ts])
        return system(relations(X), fold_angles(X) + e)[0]

    t = targets.ravel().copy()
    for _ in range(iters):
        R = resid(np.vstack([t, t + h * np.eye(48)]))
        r = R[0]
        if np.abs(r).max() < 1e-14:
            break
        J = ((R[1:] - r) / h).T
        t = t - np.clip(np.linalg.lstsq(J, r, rcond=None)[0], -0.05, 0.05)
    X = mesh_of(t.reshape(4, 4, 3), planar)
    T = relations(X)
    p0 = fold_angles(X)
    p1, ok = newton_root(T, p0 + e)
    if not ok or abs(np.linalg.norm(p1 - p0) - d) > 0.5 * d:
        return None
    return X, p0, p1


def other_roots(T, known, rng, n_starts=200):
    """Further distinct real roots (fold angles within +-(pi - 0.2))."""
    P, ok = newton_roots(T, rng.uniform(-2.6, 2.6, (n_starts, 4)))
    roots = [np.asarray(k) for k in known]
    for p in P[ok & (np.abs(P).max(1) < np.pi - 0.2)]:
        if all(np.linalg.norm(p - r) > 1e-6 for r in roots):
            roots.append(p)
    return roots[len(known):]


def _rotation(axis, angle):
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _kabsch(A, B):
    """Proper rigid motion (R, t) with R A_i + t ~ B_i."""
    ca, cb = A.mean(0), B.mean(0)
    H = (A - ca).T @ (B - cb)
    U, _, Wt = np.linalg.svd(H)
    D = np.diag([1, 1, np.sign(np.linalg.det(Wt.T @ U.T))])
    R = Wt.T @ D @ U.T
    return R, cb - R @ ca


def realise(X, psi0, psi, sign=1.0):
    """Positions (16, 3) of the mesh X (at fold angles psi0) at the root psi:
    side faces turned about the central edges, corner faces placed by Kabsch."""
    Y = X.copy()
    for k in range(4):
        a, b = CENTRAL[k], CENTRAL[(k + 1) % 4]
        R = _rotation(X[b] - X[a], sign * (psi[X_VAR[k]] - psi0[X_VAR[k]]))
        for q in LOCAL_FACES[SIDE[k]]:
            if q not in (a, b):
                Y[q] = X[a] + R @ (X[q] - X[a])
    for k in range(4):
        face = LOCAL_FACES[CORNER[k]]
        c = CENTRAL[k]
        shared = [q for q in face if q != c and (q in LOCAL_FACES[SIDE[k]] or q in LOCAL_FACES[SIDE[(k - 1) % 4]])]
        far = [q for q in face if q != c and q not in shared][0]
        src = X[[c] + shared]
        R, t = _kabsch(src, Y[[c] + shared])
        Y[far] = R @ X[far] + t
    return Y


def realise_checked(X, psi0, psi):
    """Realise with the rotation sign that reproduces psi (fold angles of the result)."""
    for sign in (1.0, -1.0):
        Y = realise(X, psi0, psi, sign)
        if np.abs(fold_angles(Y) - psi).max() < 1e-9:
            return Y
    raise RuntimeError("realisation does not reproduce the fold angles")


def multiconfig(planar, seed, d, n_configs=2):
    """``(positions (N, 16, 3), fold angles (N, 4))`` of a rigid 3x3 mesh in
    N >= 2 exactly isometric configurations, the first two ``d`` apart, or None."""
    out = design_second_root(planar, seed, d)
    if out is None:
        return None
    X, p0, p1 = out
    roots = [p0, p1]
    if n_configs > 2:
        more = other_roots(relations(X), roots, np.random.default_rng(seed + 7))
        roots += more[:n_configs - 2]
        if len(roots) < n_configs:
            return None
    P = np.stack([realise_checked(X, p0, p) for p in roots])
    return P, np.stack(roots)


def track_chain(T, psi0, drop=3, length=1.0, h=0.005):
    """An independent, plain float tracker of the chain of the three relations other than
    ``drop`` (small predictor steps along the SVD null vector, Newton on the relations plus the
    step's hyperplane), both ways from ``psi0``.  Returns (arclength (K,), psi (K, 4),
    first-order distance |R_drop| / |grad R_drop| (K,))."""
    keep = [k for k in range(4) if k != drop]
    out = [(0.0, np.array(psi0, float))]
    for sign in (-1.0, 1.0):
        p = np.array(psi0, float)
        t_prev = None
        s = 0.0
        while s < length:
            _, J = system(T, p)
            t = np.linalg.svd(J[keep])[2][-1]
            t = t * (np.sign(t @ t_prev) if t_prev is not None else sign)
            q = p + h * t
            for _ in range(20):
                f, J = system(T, q)
                A = np.vstack([J[keep], t])
                rhs = np.concatenate([f[keep], [t @ (q - p) - h]])
                dq = np.linalg.solve(A, rhs)
                q = q - dq
                if np.abs(dq).max() < 1e-15:
                    break
            s += np.linalg.norm(q - p)
            p, t_prev = q, t
            out.append((sign * s, p.copy()))
    out.sort(key=lambda x: x[0])
    S = np.array([o[0] for o in out])
    Psi = np.stack([o[1] for o in out])
    f, J = system(T, Psi)
    return S, Psi, np.abs(f[:, drop]) / np.linalg.norm(J[:, drop], axis=1)
