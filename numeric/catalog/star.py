"""A vertex star of n quads: exact spherical n-bar flexion.

``vertex_star``
    One interior vertex of valence ``n`` (4..8) with ``n`` quads (planar or
    skew): not a grid (``grid_shape`` None).  A spherical n-bar has
    ``n - 3`` degrees of freedom; the flexion turns ``n - 3`` hinges by
    ``t * drive`` and closes the last one by a circle intersection.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..linkage import frame_motions, rotation_matrices, sphere_circle_intersection
from ..mesh import MeshSequence
from .common import _int, _parameters, _scan_domain, _sequence


def _star_reference(n, rng, planar):
    phi = 2 * np.pi * (np.arange(n) + rng.uniform(-0.15, 0.15, n)) / n
    elev = 0.35 * np.cos(2 * phi + rng.uniform(0, 2 * np.pi)) + rng.uniform(-0.2, 0.2) \
        + rng.uniform(-0.08, 0.08, n)
    e = np.stack([np.cos(elev) * np.cos(phi), np.cos(elev) * np.sin(phi), np.sin(elev)], axis=1)
    lengths = rng.uniform(0.8, 1.2, n)
    en = np.roll(e, -1, axis=0)
    q = rng.uniform(0.8, 1.05, n)[:, None] * (lengths[:, None] * e + np.roll(lengths, -1)[:, None] * en)
    if not planar:
        nrm = np.cross(e, en)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        q = q + rng.uniform(-0.2, 0.2, n)[:, None] * nrm
    return e, lengths, q


def _star_positions(e, lengths, q, drive, t, *, strict=True):
    """Exact flexion of a vertex star (centre at the origin): ((N, 2n+1, 3), min disc (N,))."""
    t = np.asarray(t, dtype=np.float64)
    N, n = t.shape[0], e.shape[0]
    sect = np.arccos(np.clip(np.sum(e * np.roll(e, -1, axis=0), axis=1), -1, 1))
    R = np.zeros((N, n, 3, 3))
    R[:, 0] = np.eye(3)
    R[:, n - 1] = rotation_matrices(e[0], drive[0] * t)           # face F_0 traverses c -> p_0
    for k in range(1, n - 3):                                      # F_k turns about -e_k from F_{k-1}
        R[:, k] = R[:, k - 1] @ rotation_matrices(-e[k], drive[k] * t)
    E = np.zeros((N, n, 3))
    E[:, 0], E[:, 1] = e[0], e[1]
    for k in range(2, n - 2):
        E[:, k] = np.einsum("nij,j->ni", R[:, k - 1], e[k])
    E[:, n - 1] = np.einsum("nij,j->ni", R[:, n - 1], e[n - 1])
    sgn = np.sign(np.dot(e[n - 2], np.cross(e[n - 3], e[n - 1])))
    u, disc = sphere_circle_intersection(E[:, n - 3], np.full(N, np.cos(sect[n - 3])), E[:, n - 1],
                                         np.full(N, np.cos(sect[n - 2])), np.full(N, sgn))
    if strict and np.any(~(disc > 0)):
        raise MeshError("vertex_star: the flexion does not exist at some parameter (circle intersection lost)")
    E[:, n - 2] = u
    zero = np.zeros(3)
    for k in (n - 3, n - 2):
        ref = np.stack([zero, e[k], e[k + 1]])
        cur = np.stack([np.zeros((N, 3)), E[:, k], E[:, k + 1]], axis=1)
        R[:, k], _ = frame_motions(np.broadcast_to(ref, (N, 3, 3)), cur)
    P = np.zeros((N, 2 * n + 1, 3))
    P[:, 1:n + 1] = lengths[None, :, None] * E
    P[:, n + 1:] = np.einsum("nkij,kj->nki", R, q)
    return P, np.where(np.isnan(disc), -np.inf, disc)


def vertex_star(n: int = 5, *, seed: int = 0, planar: bool = True, drive=None,
                n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """A vertex star of ``n`` quads (4 <= n <= 8) around one interior vertex, exact flexion.

    Vertices: 0 the centre, ``1 + k`` the far end ``p_k`` of radial edge k,
    ``1 + n + k`` the corner ``q_k`` of face k = ``(0, p_k, q_k, p_{k+1})``.
    Random geometry (``seed``): edge directions around a saddle/cone, faces
    planar (``planar=True``) or skew.  ``drive`` (n-3,) weights: the hinges
    at edges ``0, 1, ..., n-4`` turn by ``t * drive`` (default random in
    [0.6, 1.0]); edge ``n-2`` closes the linkage.  A random reference whose
    domain does not reach 0.2 on both sides of 0 (close to a singular
    position) is redrawn.  Parameter ``t`` (rad); default ``t_range``: 80 % of
    the domain, capped at +-0.8.
    """
    n = _int(n, "n", 4)
    if n > 8:
        raise MeshError(f"n must lie in 4..8, got {n}")
    rng = np.random.default_rng(seed)
    given = drive
    if given is not None:
        given = np.asarray(given, dtype=np.float64).ravel()
        if given.shape != (n - 3,) or not np.all(np.isfinite(given)) or not np.any(given != 0):
            raise MeshError(f"drive must be {n - 3} finite weights, not all zero")
    for _ in range(50):   # redraw a reference that sits too close to a singular configuration
        e, lengths, q = _star_reference(n, rng, planar)
        drive = rng.uniform(0.6, 1.0, n - 3) if given is None else given
        domain = _scan_domain(lambda t: _star_positions(e, lengths, q, drive, t, strict=False)[1] > 0, np.pi)
        if min(-domain[0], domain[1]) > 0.2:
            break
    else:
        raise MeshError(f"vertex_star: no reference star away from singular positions for seed {seed}")
    default = (max(0.8 * domain[0], -0.8), min(0.8 * domain[1], 0.8))
    ts = _parameters(t_range, n_positions, domain, default, "t")
    F = np.stack([np.zeros(n, dtype=np.int64), 1 + np.arange(n), 1 + n + np.arange(n),
                  1 + (np.arange(n) + 1) % n], axis=1)
    return _sequence("vertex_star", lambda t: _star_positions(e, lengths, q, drive, t)[0], ts, F, None,
                     velocities, domain,
                     dict(flexible=True, planar=bool(planar), parameter="t: hinges 0..n-4 turn by "
                          "t * drive (rad)", drive=drive, seed=seed))
