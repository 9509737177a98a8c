"""Vertex-star relations of a planar-faced 3x3 mesh in the design variables (4.3.1).

Design variables (NOTATION.md, "Design of 3x3 meshes"): the 16 sector angles
``X = sectors.reshape(16)`` with ``sectors`` (2, 2, 4) in the order of
:mod:`numeric.angle_mesh`: interior vertex ``(a+1, b+1)`` of the 4x4 vertex
grid, sectors ``(s_rd, s_dl, s_lu, s_ur)`` between its edges right/down,
down/left, left/up, up/right.  Edge index at a vertex: right 0, down 1,
left 2, up 3; sector ``k`` lies between edges ``k`` and ``k+1``.

The spherical 4-bar relation of :mod:`numeric.linkage` (the T_i of (28)) for
the adjacent edges ``k, k+1`` of one vertex, with ``x = tan(psi_k/2)``,
``y = tan(psi_{k+1}/2)``: slots ``a1 = s_k`` (between them), ``a2 = s_{k+1}``
(next to y's edge), ``a3 = s_{k+2}`` (opposite), ``a4 = s_{k-1}`` (next to
x's edge).
"""
from __future__ import annotations

import numpy as np

from ..linkage import vertex_relation_coefficients

__all__ = ["pair_coefficients", "solve_y", "solve_x", "quadratic_roots"]


def pair_coefficients(S, k):
    """(k22, k20, k02, k11, k00) (..., 5) of the relation between edges k, k+1.

    S : (..., 4) sectors of one vertex (module order).
    """
    S = np.asarray(S, dtype=np.float64)
    idx = [(k + i) % 4 for i in (0, 1, 2, 3)]
    return vertex_relation_coefficients(S[..., idx[0]], S[..., idx[1]], S[..., idx[2]], S[..., idx[3]])


def quadratic_roots(a, b, c):
    """Both roots of ``a t^2 + b t + c = 0`` (stable form), (..., 2); nan when complex.

    Root 0 is ``q / a`` and root 1 is ``c / q`` with ``q = -(b + sign(b) sqrt(disc))/2``
    (a vanishing ``a`` gives root 0 = inf: the root at infinity).
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (a, b, c)))
    disc = b * b - 4 * a * c
    sq = np.where(disc >= 0, np.sqrt(np.abs(disc)), np.nan)
    sgn = np.where(b >= 0, 1.0, -1.0)
    q = -0.5 * (b + sgn * sq)
    with np.errstate(divide="ignore", invalid="ignore"):
        r0 = q / a
        r1 = c / q
    return np.stack([r0, r1], axis=-1)


def solve_y(coef, x):
    """Roots y (..., 2) of the pair relation for given x."""
    k22, k20, k02, k11, k00 = np.moveaxis(np.asarray(coef), -1, 0)
    return quadratic_roots(k22 * x * x + k02, k11 * x, k20 * x * x + k00)


def solve_x(coef, y):
    """Roots x (..., 2) of the pair relation for given y."""
    k22, k20, k02, k11, k00 = np.moveaxis(np.asarray(coef), -1, 0)
    return quadratic_roots(k22 * y * y + k20, k11 * y, k02 * y * y + k00)
