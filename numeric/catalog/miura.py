"""Miura-ori: closed-form flexion.

``miura_ori``
    Miura-ori of congruent parallelograms (sides ``a``, ``b``, angle
    ``gamma``).  ``V(i, j) = A_i + B_j`` with zigzag profiles
    ``A_{i+1} - A_i = (a cos psi, 0, (-1)^i a sin psi)`` (xz-plane) and
    ``B_{j+1} - B_j = ((-1)^j s, v, 0)``, ``s = b cos(gamma) / cos(psi)``,
    ``v = sqrt(b^2 - s^2)``: parameter ``psi`` (elevation of the a-edges),
    domain ``(0, gamma)`` (flat at 0, folded flat at ``gamma``).  Every vertex
    has sectors ``(g, g, pi - g, pi - g)`` going round: flat-foldable, opposite
    sectors supplementary; reversing one edge of each vertex star makes it
    isogonal, the sense in which Miura-ori is a (degenerate) Voss net.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, grid_faces
from .common import _int, _parameters, _positive, _sequence


def _miura_positions(rows, cols, a, b, gamma, psi, deriv=False):
    """Miura-ori positions (N, nV, 3) at psi (N,), or their exact psi-derivatives."""
    psi = np.asarray(psi, dtype=np.float64)[:, None, None]
    i = np.arange(rows + 1)[None, :, None]
    j = np.arange(cols + 1)[None, None, :]
    s = b * np.cos(gamma) / np.cos(psi)
    v = np.sqrt(b * b - s * s)
    if not deriv:
        x = i * a * np.cos(psi) + s * (j % 2)
        y = j * v + 0 * i
        z = a * np.sin(psi) * (i % 2) + 0 * j
    else:
        ds = s * np.tan(psi)
        x = -i * a * np.sin(psi) + ds * (j % 2)
        y = -j * s * ds / v + 0 * i
        z = a * np.cos(psi) * (i % 2) + 0 * j
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1).reshape(psi.shape[0], -1, 3)


def miura_ori(rows: int = 4, cols: int = 4, *, a: float = 1.0, b: float = 1.0,
              gamma: float = np.pi / 3, n_positions: int = 20, t_range=None,
              velocities: bool = True) -> MeshSequence:
    """Miura-ori with ``rows x cols`` faces (any sizes >= 1), closed form in ``psi``.

    Parallelogram faces with sides ``a`` (the zigzag direction i) and ``b``,
    angle ``gamma`` in (0, pi/2) between them.  Parameter ``psi`` in
    ``(0, gamma)``: the angle of the a-edges with the xy-plane (see the module
    docstring).  Default ``t_range = (0.2 gamma, 0.8 gamma)``.
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    a, b, gamma = _positive(a, "a"), _positive(b, "b"), _positive(gamma, "gamma")
    if gamma >= np.pi / 2:
        raise MeshError(f"gamma must lie in (0, pi/2), got {gamma}")
    domain = (0.0, gamma)
    ts = _parameters(t_range, n_positions, domain, (0.2 * gamma, 0.8 * gamma), "psi")
    return _sequence("miura_ori", lambda t: _miura_positions(rows, cols, a, b, gamma, t), ts,
                     grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="psi: elevation of the a-edges (rad)",
                          a=a, b=b, gamma=gamma, seed=None),
                     deriv=lambda t: _miura_positions(rows, cols, a, b, gamma, t, deriv=True))
