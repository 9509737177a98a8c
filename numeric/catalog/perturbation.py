"""Perturbing a mesh or a sequence by a fraction of its mean edge length
(the certifier's calibration: a flexible mesh moved by eps gives a defect of order eps).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import MeshError
from ..face_geometry import mean_edge_length
from ..mesh import MeshSequence, QuadMesh


def perturb(x, eps: float, vertex: Optional[int] = None, seed: int = 0):
    """Move one vertex (or every vertex) by ``eps`` times the mean edge length.

    x : :class:`QuadMesh` or :class:`MeshSequence`.  The mean edge length is
    that of position 0.  ``vertex`` given: that vertex moves by a random unit
    direction times ``eps * L``; ``vertex=None``: every vertex moves by its own
    random unit direction times ``eps * L``.  A sequence gets the same
    world-space displacement in every position (so a flexion is no longer
    isometric); velocities are dropped.  Returns the same type.  For the
    certifier's calibration (a flexible mesh moved by eps gives a defect of
    order eps).
    """
    if isinstance(x, QuadMesh):
        P, F, gs = x.V[None], x.F, x.grid_shape
    elif isinstance(x, MeshSequence):
        P, F, gs = x.positions, x.faces, x.grid_shape
    else:
        raise MeshError(f"perturb needs a QuadMesh or a MeshSequence, got {type(x).__name__}")
    try:
        eps = float(eps)
    except (TypeError, ValueError):
        raise MeshError(f"eps must be a number, got {eps!r}") from None
    if not np.isfinite(eps) or eps < 0:
        raise MeshError(f"eps must be finite and >= 0, got {eps}")
    nV = P.shape[1]
    rng = np.random.default_rng(seed)
    L = mean_edge_length(P[0], F)
    if vertex is None:
        d = rng.standard_normal((nV, 3))
    else:
        if isinstance(vertex, bool) or not isinstance(vertex, (int, np.integer)) or not 0 <= vertex < nV:
            raise MeshError(f"vertex must be an index in 0..{nV - 1}, got {vertex!r}")
        d = np.zeros((nV, 3))
        d[vertex] = rng.standard_normal(3)
    nrm = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, nrm, out=np.zeros_like(d), where=nrm > 0) * (eps * L)
    Q = P + d[None]
    if isinstance(x, QuadMesh):
        return QuadMesh(Q[0], F, gs)
    meta = dict(x.meta)
    meta.update(perturbed=dict(eps=eps, vertex=vertex, seed=seed, mean_edge=L))
    return MeshSequence(Q, F, gs, meta=meta)
