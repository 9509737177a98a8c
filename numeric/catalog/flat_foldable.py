"""A flexible planar 3 x 3 with flat-foldable vertices, from sector angles.

``flat_foldable_3x3``
    A flexible planar 3 x 3 of another type, from sector angles: every inner
    vertex flat-foldable (``alpha, beta, pi - alpha, pi - beta``), so the
    vertex relations are linear in the tan-half folds and the flexion is
    ``tan(psi_e / 2) = kappa_e t`` on every edge; one angle is solved so that
    the factors close around the central face.  Parameter ``t``, domain the
    real line (flat at 0).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..angle_mesh import planar_mesh_from_angles, vertex_stars
from ..errors import MeshError
from ..linkage import vertex_relation_coefficients
from ..mesh import MeshSequence, grid_faces
from ..tolerances import CANDIDATE_CONVEXITY_MIN, ROOT_RESIDUAL_MAX, ROOT_XTOL
from .common import _angle_sequence, _convexity, _parameters, _random_lengths


def _star_ratios(S, sign):
    """Flat-foldable vertex stars: tan-half folds (right, down, left, up) = right * (1, rd, rl, ru).

    S : (..., 4) sectors with s_rd + s_lu = s_dl + s_ur = pi, so the vertex relation is the
    quadratic form k20 x^2 + k11 x y + k02 y^2 = 0: two lines, the branch
    ``rd = (-k11 + sign sqrt(k11^2 - 4 k02 k20)) / (2 k02)``; rl, ru from the star.
    """
    k = vertex_relation_coefficients(S[..., 0], S[..., 1], S[..., 2], S[..., 3])
    disc = np.sqrt(np.maximum(k[..., 3] ** 2 - 4 * k[..., 2] * k[..., 1], 0.0))
    rd = (-k[..., 3] + sign * disc) / (2 * k[..., 2])
    tau = 0.3
    st = vertex_stars(S, np.full(rd.shape, 2 * np.arctan(tau)), 2 * np.arctan(rd * tau))
    return rd, np.tan(st["fold_left"] / 2) / tau, np.tan(st["fold_up"] / 2) / tau


_INNER = ((0, 0), (0, 1), (1, 0), (1, 1))


def _flat_foldable_candidates(rng, attempts=200):
    """Sectors (2, 2, 4) of flexible flat-foldable 3 x 3 meshes and their fold ratios.

    Starts from Miura-ori angles (alpha = beta = g or pi - g by column) moved by up
    to 0.2 rad, picks at each vertex the branch continuous with Miura's (the one
    with |rd| nearer 1), and solves the central closure for beta at (2, 2).
    """
    for _ in range(attempts):
        g = rng.uniform(0.9, 1.2)
        base = np.array([[g, np.pi - g], [g, np.pi - g]])
        al = base + rng.uniform(-0.2, 0.2, (2, 2))
        be = base + rng.uniform(-0.2, 0.2, (2, 2))
        al[1, 1] = al[0, 0] + be[0, 1] - be[1, 0]           # central face angles sum to 2 pi

        def sectors(b22):
            b = np.broadcast_to(be, np.shape(b22) + (2, 2)).copy()
            b[..., 1, 1] = b22
            a = np.broadcast_to(al, b.shape)
            return np.stack([a, b, np.pi - a, np.pi - b], axis=-1)

        S0 = sectors(be[1, 1])
        sg = np.ones((2, 2))
        for v in _INNER:
            rp = _star_ratios(S0[v[0], v[1]], 1.0)[0]
            rm = _star_ratios(S0[v[0], v[1]], -1.0)[0]
            sg[v] = 1.0 if abs(np.log(abs(rp))) <= abs(np.log(abs(rm))) else -1.0

        def closure(b22):
            S = sectors(b22)
            r = {v: _star_ratios(S[..., v[0], v[1], :], sg[v]) for v in _INNER}
            # T = 1 on the top central edge; Lc = rd(11), Rc = rd(12)/rl(12), B = Lc/ru(21)
            B = r[0, 0][0] / r[1, 0][2]
            return r[1, 1][2] / r[1, 1][1] * B - r[0, 1][0] / r[0, 1][1]

        grid = be[1, 1] + np.linspace(-0.35, 0.35, 41)
        with np.errstate(divide="ignore", invalid="ignore"):
            vals = closure(grid)
        for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
            b22 = brentq(lambda b: float(closure(np.array(b))), grid[k], grid[k + 1],
                         xtol=ROOT_XTOL, rtol=ROOT_XTOL, maxiter=200)
            if abs(closure(np.array(b22))) > ROOT_RESIDUAL_MAX:      # a pole, not a root
                continue
            S = sectors(np.array(b22))
            ratios = {v: _star_ratios(S[v[0], v[1]], sg[v]) for v in _INNER}
            mags = np.abs(np.array([r for r in ratios.values()], dtype=float))
            if mags.min() > 0.2 and mags.max() < 5:    # keep away from degenerate stars
                yield S, ratios


def _flat_foldable_folds(ratios, t):
    """Row (N, 2, 3) and column (N, 3, 2) folds of the 3 x 3 at tan-half t of the top central edge."""
    t = np.asarray(t, dtype=np.float64)
    r11, r12, r21, r22 = ratios[0, 0], ratios[0, 1], ratios[1, 0], ratios[1, 1]
    T = t
    Lc = r11[0] * T
    R12 = T / r12[1]                      # right (spoke) of (1, 2): its left edge is T
    Rc = r12[0] * R12
    B = Lc / r21[2]                       # (2, 1): its up edge is Lc, right edge B
    R22 = B / r22[1]                      # (2, 2): its left edge is B
    rows = np.stack([np.stack([r11[1] * T, T, R12], -1), np.stack([r21[1] * B, B, R22], -1)], -2)
    cols = np.stack([np.stack([r11[2] * T, r12[2] * R12], -1), np.stack([Lc, Rc], -1),
                     np.stack([r21[0] * B, r22[0] * R22], -1)], -2)
    return 2 * np.arctan(rows), 2 * np.arctan(cols)


def flat_foldable_3x3(*, seed: int = 0, n_positions: int = 20, t_range=None,
                      velocities: bool = True) -> MeshSequence:
    """A flexible planar 3 x 3 with flat-foldable vertices, from sector angles (4.3.2).

    Every inner vertex has sectors ``(alpha, beta, pi - alpha, pi - beta)``
    (developable and flat-foldable), so its vertex relation degenerates to two
    lines: on a branch all tan-half folds are proportional.  Around the central
    face the four proportionality factors must multiply to one: one angle (beta
    at vertex (2, 2)) is solved for by Brent's method to rounding, the others are
    Miura-ori angles moved at random by up to 0.2 rad (``seed``), so the mesh is
    a non-Miura perturbation of a Miura 3 x 3 (faces not parallelograms);
    candidates with a degenerate star or a non-convex face are skipped.  Then every fold is
    ``2 atan(kappa_e t)`` with ``t = tan(psi/2)`` of the top central edge, and
    positions come from :func:`numeric.angle_mesh.planar_mesh_from_angles`.
    Parameter ``t``; domain the real line (flat at t = 0, a bifurcation point);
    default ``t_range`` from 0.2 times to 1 times the value where the largest
    fold reaches 120 degrees.  Like Miura-ori its vertices violate the genericity (29)
    (no x^2 y^2 and constant terms).
    """
    rng = np.random.default_rng(seed)
    F = grid_faces(4, 4)
    for S, ratios in _flat_foldable_candidates(rng):
        lengths = _random_lengths(rng, 4, 4)
        try:
            P = planar_mesh_from_angles(S, *_flat_foldable_folds(ratios, np.array([0.3])), **lengths).positions
        except MeshError:
            continue
        if _convexity(P[0], F) > CANDIDATE_CONVEXITY_MIN:
            break
    else:
        raise MeshError(f"flat_foldable_3x3: no flexible convex angle data found for seed {seed}")
    RF1, CF1 = _flat_foldable_folds(ratios, np.array([1.0]))
    kmax = max(np.max(np.abs(np.tan(RF1 / 2))), np.max(np.abs(np.tan(CF1 / 2))))
    hi = np.tan(np.pi / 3) / kmax
    domain = (-np.inf, np.inf)
    ts = _parameters(t_range, n_positions, domain, (0.2 * hi, hi), "t")
    return _angle_sequence("flat_foldable_3x3", S, lambda t: _flat_foldable_folds(ratios, t), lengths, ts,
                           domain, velocities, dict(flexible=True, planar=True,
                                                    parameter="t: tan(psi/2) of the top central edge",
                                                    seed=seed))
