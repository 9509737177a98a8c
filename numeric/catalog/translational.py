"""Translational nets: closed-form flexion.

``translational_net``
    ``V(i, j) = a_i + b_j`` with ``a`` in the xz-plane and ``b`` in the
    yz-plane (parallelogram faces; Miura-ori is the case of zigzag profiles with
    the common axis along x).  Increments ``(p_i, 0, z_i)`` and ``(0, q_j, w_j)``;
    the flexion keeps ``|a_{i+1} - a_i|``, ``|b_{j+1} - b_j|`` and every
    product ``z_i w_j`` (the face angles): ``z -> lambda z``,
    ``w -> w / lambda``, ``p, q`` recomputed with their signs.  Parameter
    ``log(lambda)``, domain ``lambda in (max_j |w_j|/|db_j|, min_i |da_i|/|z_i|)``
    (an increment turns vertical at either end).
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, grid_faces
from .common import _int, _parameters, _sequence, _smooth


def _translational_positions(pa, za, qb, wb, t, deriv=False):
    """Translational-net positions (N, nV, 3) at t = log(lambda) (N,), or exact t-derivatives
    (``deriv`` True or 1: the first, 2: the second)."""
    lam = np.exp(np.asarray(t, dtype=np.float64))[:, None]
    la = np.hypot(pa, za)
    lb = np.hypot(qb, wb)
    z = lam * za
    w = wb / lam
    p = np.sign(pa) * np.sqrt(np.maximum(la * la - z * z, 0.0))
    q = np.sign(qb) * np.sqrt(np.maximum(lb * lb - w * w, 0.0))
    if deriv == 2:  # z'' = z, w'' = w, p'' = (-z^2 / p)' = -z^2 (2 p^2 + z^2) / p^3, q'' = -w^2 (2 q^2 + w^2) / q^3
        p, q = -z * z * (2 * p * p + z * z) / p ** 3, -w * w * (2 * q * q + w * w) / q ** 3
    elif deriv:  # dz/dt = z, dw/dt = -w, p dp = -z dz, q dq = -w dw
        p, q, z, w = -z * z / p, w * w / q, z, -w
    zero = np.zeros((lam.shape[0], 1))
    P = np.concatenate([zero, np.cumsum(p, axis=1)], axis=1)
    Z = np.concatenate([zero, np.cumsum(z, axis=1)], axis=1)
    Q = np.concatenate([zero, np.cumsum(q, axis=1)], axis=1)
    W = np.concatenate([zero, np.cumsum(w, axis=1)], axis=1)
    x = np.broadcast_to(P[:, :, None], (lam.shape[0], P.shape[1], Q.shape[1]))
    y = np.broadcast_to(Q[:, None, :], x.shape)
    zz = Z[:, :, None] + W[:, None, :]
    return np.stack([x, y, zz], axis=-1).reshape(lam.shape[0], -1, 3)


def translational_net(rows: int = 4, cols: int = 4, *, seed: int = 0, profile_a=None,
                      profile_b=None, n_positions: int = 20, t_range=None,
                      velocities: bool = True) -> MeshSequence:
    """Translational net ``V(i, j) = a_i + b_j``, profiles in orthogonal planes.

    profile_a : (rows, 2) increments ``(p_i, z_i)`` of ``a`` (xz-plane);
    profile_b : (cols, 2) increments ``(q_j, w_j)`` of ``b`` (yz-plane); every
    ``p_i`` and ``q_j`` nonzero.  Default: random (``seed``) with
    ``p, q in [0.8, 1.2]`` and ``z, w`` smooth in about ``[-0.8, 0.8]``.
    Parameter ``log(lambda)`` (module docstring); default ``t_range`` is 70 %
    of the domain on either side of 0 (capped at +-1).
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    rng = np.random.default_rng(seed)
    if profile_a is None:
        profile_a = np.stack([rng.uniform(0.8, 1.2, rows),
                              _smooth(rng, rows, 1.0) + rng.uniform(-0.2, 0.2, rows)], axis=1)
    if profile_b is None:
        profile_b = np.stack([rng.uniform(0.8, 1.2, cols),
                              _smooth(rng, cols, 1.0) + rng.uniform(-0.2, 0.2, cols)], axis=1)
    A = np.asarray(profile_a, dtype=np.float64)
    B = np.asarray(profile_b, dtype=np.float64)
    if A.shape != (rows, 2) or B.shape != (cols, 2):
        raise MeshError(f"profile_a must have shape ({rows}, 2) and profile_b ({cols}, 2), "
                        f"got {A.shape} and {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))) or np.any(A[:, 0] == 0) or np.any(B[:, 0] == 0):
        raise MeshError("profile increments must be finite with p_i != 0 and q_j != 0")
    pa, za = A[:, 0], A[:, 1]
    qb, wb = B[:, 0], B[:, 1]
    lo = np.max(np.abs(wb) / np.hypot(qb, wb))
    hi = np.min(np.where(za != 0, np.hypot(pa, za) / np.where(za != 0, np.abs(za), 1.0), np.inf))
    domain = (float(np.log(lo)) if lo > 0 else -np.inf, float(np.log(hi)))
    default = (max(0.7 * domain[0], -1.0), min(0.7 * domain[1], 1.0))
    ts = _parameters(t_range, n_positions, domain, default, "log(lambda)")
    return _sequence("translational_net", lambda t: _translational_positions(pa, za, qb, wb, t), ts,
                     grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="log(lambda): z-increments of a times "
                          "lambda, of b divided by lambda", profile_a=A, profile_b=B, seed=seed),
                     deriv=lambda t: _translational_positions(pa, za, qb, wb, t, deriv=True))
