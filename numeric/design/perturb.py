"""Planar 3x3 meshes just off a type's variety, realised exactly (rigid controls).

:func:`off_variety` moves the sector ``s_dl`` of vertex (2,2) (an angle of the
bottom side face) by ``eps`` and keeps one configuration of the design
closed: with the folds of the left and up edges of (2,2) fixed, the star of
(2,2) closes again for one new ``s_rd`` (the corner face's angle, which no
other vertex sees) and new right and down folds, found by Newton on the three
closure residuals of :func:`numeric.angle_mesh.vertex_stars`.  The other
three stars are untouched, so the result is an exact planar-faced mesh (one
position) whose angles are off the variety (the closure residual of
:mod:`.curve` no longer vanishes along the curve): a rigid control for the
certifier at distance ``eps``.
"""
from __future__ import annotations

import numpy as np

from ..angle_mesh import planar_mesh_from_angles, vertex_stars
from ..errors import MeshError
from .curve import all_folds, central_candidates
from .newton import NewtonOptions, regularised_newton

__all__ = ["off_variety"]


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def off_variety(design, eps: float, index: int = 0, sector: str = "dl"):
    """One position (nV, 3) of the design's mesh with s_dl(2,2) (or, ``sector="ur"``,
    s_ur(2,2): the right side face's angle) moved by eps.

    Returns ``(positions (nV, 3), sectors (2, 2, 4), closure_gap)`` where
    ``closure_gap`` is the largest |closure residual| of the new angles along
    the design's drive folds (nonzero: off the variety).
    """
    S = np.array(design.sectors, dtype=np.float64)
    psi = float(design.psi[index])
    cand, res = central_candidates(S, np.tan(psi / 2))
    k = int(np.argmin(np.where(np.all(np.isfinite(cand), -1), np.abs(res), np.inf)))
    w, v, u = cand[k]
    RF, CF, _ = all_folds(S, np.tan(psi / 2), w, v, u)
    fl, fu = RF[1, 1], CF[1, 1]
    S2 = S.copy()
    if sector not in ("dl", "ur"):
        raise MeshError(f"sector must be 'dl' or 'ur', got {sector!r}")
    S2[1, 1, 1 if sector == "dl" else 3] += eps

    def fun(y):
        s = S2[1, 1].copy()
        s[0] = y[0]
        st = vertex_stars(s, y[1], y[2])
        return np.array([float(st["gap"]), _wrap(float(st["fold_left"]) - fl), _wrap(float(st["fold_up"]) - fu)])

    nr = regularised_newton(fun, [S[1, 1, 0], RF[1, 2], CF[2, 1]], NewtonOptions(tol=1e-14))
    if not nr.converged:
        raise MeshError(f"the perturbed star of vertex (2,2) does not close (residual {nr.residual:.1e})")
    S2[1, 1, 0] = nr.x[0]
    RF[1, 2], CF[2, 1] = nr.x[1], nr.x[2]
    res_mesh = planar_mesh_from_angles(S2, RF, CF, **design.lengths)
    closure = max(res_mesh.vertex_closure, res_mesh.frame_closure, res_mesh.ray_gap)
    if closure > 1e-9:
        raise MeshError(f"perturbed mesh closure defect {closure:.1e}")
    gaps = []
    for p in design.psi:
        _, r = central_candidates(S2, np.tan(p / 2))
        gaps.append(np.nanmin(np.abs(r)))
    return res_mesh.positions, S2, float(np.max(gaps))
