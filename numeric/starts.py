"""Starting data for the flexion pipelines of Table 1 (rows 17a, 22, 5/23l).

The paper does not publish its meshes; these functions build the most
faithful starts we can, each a documented construction:

- :func:`random_skew_grid` -- a random quad grid with skew faces near the unit
  grid (rows 17a and 22 start from "a 3x3 quad mesh with nonplanar faces").
- :func:`second_position` -- the paper's pipeline for a second position M'
  (3.1 then 3.5.1): make M 2nd order infinitesimally flexible close to itself
  (:func:`numeric.scenarios.make_flexible`), extrapolate
  ``M(t) = M + t \\dot v + t^2/2 \\ddot v`` and optimise ``M(t)`` for isometry to
  the (fixed) flexible M (:func:`numeric.flexion.extrapolate`).  Returns M
  and M' for the interpolation of 3.5.3 ("two initial positions M, M' which
  have been optimized for isometry").
- :func:`cylinder_moebius_grid` -- row 5/23l: "Stachel [2011] found flexible
  meshes inscribed in a cylinder of revolution.  Applying a gentle nonlinear
  transformation (in this case, a Moebius transform) destroys flexibility,
  which is subsequently restored by optimization" (4.3.3).  We do not
  reproduce Stachel's construction: we inscribe a screw-symmetric quad net in
  a cylinder of revolution (vertex (i, j) at angle ``j alpha + i beta`` and
  height ``j h + i k``: every face is the image of one face under a screw
  motion about the axis), then apply an inversion in a sphere far away (a
  gentle Moebius transformation).  Whether the net on the cylinder flexes is
  not claimed; the optimisation of 3.5.2 has to restore flexibility.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

from .errors import MeshError
from .flexion import extrapolate
from .mesh import QuadMesh, grid_faces
from .scenarios import make_flexible
from .tolerances import SHORTEST_PAIR_MIN

__all__ = ["random_skew_grid", "second_position", "cylinder_moebius_grid"]


def random_skew_grid(rows: int = 3, cols: int = 3, seed: int = 0, jitter: float = 0.25,
                     height: float = 0.3) -> QuadMesh:
    """A ``rows x cols``-face grid: vertex (i, j) at ``(j, i, 0)`` moved by
    uniform noise of amplitude ``jitter`` in x, y and normal noise of standard
    deviation ``height`` in z (so the faces are skew)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(rows + 1), np.arange(cols + 1), indexing="ij")
    shape = i.shape
    V = np.stack([j + jitter * rng.uniform(-1, 1, shape), i + jitter * rng.uniform(-1, 1, shape),
                  height * rng.normal(size=shape)], -1).reshape(-1, 3)
    return QuadMesh(V, grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1))


def second_position(mesh: QuadMesh, t: float = 0.6) -> Tuple[QuadMesh, QuadMesh, dict]:
    """M (made 2nd order flexible) and M' (extrapolated to time ``t`` and
    optimised for isometry to M), see the module docstring.

    ``t`` is in units where the mean edge length is 1 and the velocities have
    mean square 1 (17).  Returns ``(M, M_prime, info)``; ``info`` has the two
    runs' E_max and LM reports.  Raises :class:`MeshError` when the
    optimisation degenerates a face.
    """
    mf = make_flexible(mesh, order=2)
    if mf.meta["shortest_pair"] < SHORTEST_PAIR_MIN:
        raise MeshError("making the mesh flexible collapsed a face; try another start")
    M = QuadMesh(mf.positions[0], mesh.F, mesh.grid_shape)
    ex = extrapolate(M, [t], mf.velocities[0], mf.accelerations[0])
    Mp = QuadMesh(ex.positions[1], mesh.F, mesh.grid_shape)
    info = {"make_flexible": mf.lm.short_report(), "max_fl": mf.max_fl[0],
            "extrapolate": ex.summary(), "extrapolate_emax": ex.metrics.emax,
            "motion": float(ex.motion.max())}
    return M, Mp, info


def cylinder_moebius_grid(rows: int = 5, cols: int = 5, radius: float = 1.0,
                          alpha: float = 0.35, beta: float = 0.1, h: float = 0.05,
                          k: float = 0.38, inversion_distance: float = 6.0) -> QuadMesh:
    """Row 5/23l's start (module docstring): a screw-symmetric ``rows x cols``
    face net on the cylinder of radius ``radius`` (angle ``j alpha + i beta``,
    height ``j h + i k``), inverted in the sphere of radius
    ``inversion_distance`` centred at that distance from the mesh's centroid,
    off the cylinder axis, and rescaled to the original mean edge length."""
    i, j = np.meshgrid(np.arange(rows + 1), np.arange(cols + 1), indexing="ij")
    theta = j * alpha + i * beta
    V = np.stack([radius * np.cos(theta), radius * np.sin(theta), j * h + i * k], -1).reshape(-1, 3)
    c = V.mean(0)
    centre = c + inversion_distance * np.array([0.6, 0.0, 0.8])
    d = V - centre
    W = centre + inversion_distance ** 2 * d / np.sum(d * d, axis=1, keepdims=True)
    F = grid_faces(rows + 1, cols + 1)
    e0 = np.linalg.norm(V[F[:, 1]] - V[F[:, 0]], axis=1).mean()
    e1 = np.linalg.norm(W[F[:, 1]] - W[F[:, 0]], axis=1).mean()
    W = (W - W.mean(0)) * (e0 / e1)
    return QuadMesh(W, F, (rows + 1, cols + 1))
