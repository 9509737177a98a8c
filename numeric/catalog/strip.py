"""2 x n strips, skew or planar: exact 4-bar propagation.

``strip_2xn``
    ``2 x n`` faces, skew or planar: each interior vertex is a spherical 4-bar;
    fixing the first face and turning the hinge between the first two faces
    by ``t`` (radians), the next middle vertex is where two circles on a sphere
    meet (:func:`numeric.linkage.sphere_circle_intersection`, the branch of the
    reference) and the next two faces follow by rigid motions.  Domain: the
    interval around 0 where every intersection exists (found by scanning).
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..linkage import frame_motions, rotation_matrices, sphere_circle_intersection
from ..mesh import MeshSequence, grid_faces
from .common import _int, _parameters, _qnet, _scan_domain, _sequence, _wavy_grid


def _strip_positions(Vr, t, *, strict=True):
    """Exact flexion of a 2 x n strip: Vr (3, n+1, 3), t (N,) -> ((N, 3(n+1), 3), min disc (N,))."""
    t = np.asarray(t, dtype=np.float64)
    N, ncol = t.shape[0], Vr.shape[1]
    cur = np.zeros((N,) + Vr.shape)
    cur[:, :2, :2] = Vr[:2, :2]
    M1 = Vr[1, 1]
    Rt = rotation_matrices(Vr[1, 0] - Vr[1, 1], t)       # face (0, 0) traverses (1,1) -> (1,0)
    cur[:, 2, :2] = M1 + np.einsum("nij,kj->nki", Rt, Vr[2, :2] - M1)
    dmin = np.full(N, np.inf)
    for j in range(1, ncol - 1):
        Mj, T, B = cur[:, 1, j], cur[:, 0, j], cur[:, 2, j]
        e = Vr[1, j + 1] - Vr[1, j]
        r = np.linalg.norm(e)
        a1r, a2r = Vr[0, j] - Vr[1, j], Vr[2, j] - Vr[1, j]
        c1 = np.dot(a1r, e) / (np.linalg.norm(a1r) * r)
        c2 = np.dot(a2r, e) / (np.linalg.norm(a2r) * r)
        sgn = np.sign(np.dot(e, np.cross(a1r, a2r)))
        A1 = (T - Mj) / np.linalg.norm(T - Mj, axis=-1, keepdims=True)
        A2 = (B - Mj) / np.linalg.norm(B - Mj, axis=-1, keepdims=True)
        u, disc = sphere_circle_intersection(A1, np.full(N, c1), A2, np.full(N, c2), np.full(N, sgn))
        dmin = np.minimum(dmin, np.where(np.isnan(disc), -np.inf, disc))
        Mn = Mj + r * u
        for row, other in ((0, T), (2, B)):
            tri_ref = np.stack([Vr[1, j], Vr[row, j], Vr[1, j + 1]])
            R, tt = frame_motions(np.broadcast_to(tri_ref, (N, 3, 3)), np.stack([Mj, other, Mn], axis=1))
            cur[:, row, j + 1] = np.einsum("nij,j->ni", R, Vr[row, j + 1]) + tt
        cur[:, 1, j + 1] = Mn
    if strict and np.any(~(dmin > 0)):
        raise MeshError("strip_2xn: the flexion does not exist at some parameter (circle intersection lost)")
    return cur.reshape(N, -1, 3), dmin


def strip_2xn(n: int = 4, *, seed: int = 0, planar: bool = False, roughness: float = 0.15,
              n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """A random ``2 x n`` strip (2 rows of faces, any n >= 1) with its exact flexion.

    Reference: a gently curved sheet of unit squares folded into a valley
    along the middle row (about 60 degrees, away from the singular flat
    state) with jitter ``roughness`` (``seed``); ``planar=True`` makes it a Q-net (planar faces),
    otherwise the faces are skew.  Parameter ``t``: the change of the hinge
    angle between faces (0, 0) and (1, 0) (radians, hinge convention of
    :mod:`numeric.linkage`).  Default ``t_range``: 80 % of the domain on either
    side, capped at +-1 rad.
    """
    n = _int(n, "n", 1)
    roughness = float(roughness)
    if not np.isfinite(roughness) or roughness < 0 or roughness > 0.3:
        raise MeshError(f"roughness must lie in [0, 0.3], got {roughness}")
    rng = np.random.default_rng(seed)
    T = _wavy_grid(rng, 3, n + 1, roughness)
    T[[0, 2], :, 2] += 0.6           # a valley along the middle row: away from the flat state
    Vr = _qnet(T) if planar else T
    if n == 1:
        domain = (-np.pi, np.pi)
    else:
        domain = _scan_domain(lambda t: _strip_positions(Vr, t, strict=False)[1] > 0, np.pi)
    default = (max(0.8 * domain[0], -1.0), min(0.8 * domain[1], 1.0))
    ts = _parameters(t_range, n_positions, domain, default, "t")
    return _sequence("strip_2xn", lambda t: _strip_positions(Vr, t)[0], ts, grid_faces(3, n + 1),
                     (3, n + 1), velocities, domain,
                     dict(flexible=True, planar=bool(planar), parameter="t: hinge rotation between "
                          "faces (0,0) and (1,0) (rad)", reference=Vr.reshape(-1, 3), seed=seed))
