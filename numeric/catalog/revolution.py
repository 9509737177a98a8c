"""T-nets: discrete surfaces of revolution, closed-form flexion.

``t_net``
    Discrete surface of revolution ``V(i, j) = (r_i cos j theta, r_i sin j
    theta, z_i)`` of isosceles trapezoids, each fixed by its bases (chords
    ``2 r_i sin(theta/2)``) and legs.  Parameter ``theta``; domain
    ``2 asin(max_i |c_{i+1} - c_i| / (2 l_i)) < theta < pi`` (a leg turns
    horizontal at the lower end).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, grid_faces
from .common import _int, _parameters, _positive, _sequence, _smooth


def _revolution_positions(chords, legs, signs, z0, cols, theta, deriv=False):
    """Surface-of-revolution positions (N, nV, 3) at theta (N,), or exact theta-derivatives."""
    th = np.asarray(theta, dtype=np.float64)[:, None]
    r = chords[None, :] / (2 * np.sin(th / 2))
    dr = np.diff(r, axis=1)
    dz = signs[None, :] * np.sqrt(np.maximum(legs[None, :] ** 2 - dr * dr, 0.0))
    ang = np.arange(cols + 1)[None, None, :] * th[:, :, None]
    if not deriv:
        z = z0 + np.concatenate([np.zeros((th.shape[0], 1)), np.cumsum(dz, axis=1)], axis=1)
        x = r[:, :, None] * np.cos(ang)
        y = r[:, :, None] * np.sin(ang)
    else:  # dr/dtheta = -r cot(theta/2) / 2, dz ddz = -dr ddr
        r_t = -0.5 * r / np.tan(th / 2)
        dz_t = -dr * np.diff(r_t, axis=1) / dz
        z = np.concatenate([np.zeros((th.shape[0], 1)), np.cumsum(dz_t, axis=1)], axis=1)
        jj = np.arange(cols + 1)[None, None, :]
        x = r_t[:, :, None] * np.cos(ang) - r[:, :, None] * jj * np.sin(ang)
        y = r_t[:, :, None] * np.sin(ang) + r[:, :, None] * jj * np.cos(ang)
    zz = np.broadcast_to(z[:, :, None], x.shape)
    return np.stack([x, y, zz], axis=-1).reshape(th.shape[0], -1, 3)


def t_net(rows: int = 4, cols: int = 6, *, seed: int = 0, profile=None, theta: Optional[float] = None,
          n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """Discrete surface of revolution (a T-net): ``rows x cols`` isosceles trapezoids.

    profile : (rows+1, 2) meridian points ``(r_i, z_i)`` with ``r_i > 0`` and
    ``z_{i+1} != z_i``; default random (``seed``).  theta : the reference angle
    between meridians (default ``pi / cols``, half a turn).  Parameter
    ``theta``; default ``t_range`` from ``0.75 theta_0`` (or just inside the
    domain) to ``min(1.5 theta_0, 2 pi / cols)`` (no overlap).
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    rng = np.random.default_rng(seed)
    if profile is None:
        k = np.arange(rows + 1)
        r = 2.0 + _smooth(rng, rows + 1, 1.2) + rng.uniform(-0.1, 0.1, rows + 1)
        z = 0.8 * k + rng.uniform(-0.15, 0.15, rows + 1)
        profile = np.stack([r, z], axis=1)
    prof = np.asarray(profile, dtype=np.float64)
    if prof.shape != (rows + 1, 2) or not np.all(np.isfinite(prof)):
        raise MeshError(f"profile must be finite with shape ({rows + 1}, 2), got {prof.shape}")
    if np.any(prof[:, 0] <= 0) or np.any(np.diff(prof[:, 1]) == 0):
        raise MeshError("profile needs r_i > 0 and z_{i+1} != z_i")
    theta0 = np.pi / cols if theta is None else _positive(theta, "theta")
    if theta0 >= np.pi:
        raise MeshError(f"theta must lie in (0, pi), got {theta0}")
    chords = 2 * prof[:, 0] * np.sin(theta0 / 2)
    legs = np.hypot(np.diff(prof[:, 0]), np.diff(prof[:, 1]))
    signs = np.sign(np.diff(prof[:, 1]))
    sig = float(np.max(np.abs(np.diff(chords)) / (2 * legs)))
    domain = (2 * np.arcsin(min(sig, 1.0)), np.pi)
    lo = max(0.75 * theta0, domain[0] + 0.2 * (theta0 - domain[0]))
    hi = min(1.5 * theta0, 2 * np.pi / cols, theta0 + 0.8 * (np.pi - theta0))
    ts = _parameters(t_range, n_positions, domain, (lo, hi), "theta")
    return _sequence("t_net", lambda t: _revolution_positions(chords, legs, signs, prof[0, 1], cols, t),
                     ts, grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="theta: angle between meridians (rad)",
                          profile=prof, theta0=theta0, chords=chords, legs=legs, seed=seed),
                     deriv=lambda t: _revolution_positions(chords, legs, signs, prof[0, 1], cols, t, deriv=True))
