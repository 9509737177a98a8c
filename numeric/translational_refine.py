"""A refinement that stays a flexible translational net (4.2 with the class kept; Table 1 rows 16b, 16d).

A translational net ``V(i, j) = o + a_i + b_j`` flexes when its two profiles lie in orthogonal planes
through a common axis (numeric.catalog.translational_net: ``a`` in the plane of ``e1, e3``, ``b`` in the
plane of ``e2, e3``; the flexion keeps every edge length and every product ``z_i w_j`` of the axial
increments).  Catmull-Clark on a regular grid is a tensor product of one curve rule, so it keeps this
class (the refined net is again such a net; notes/refine1.md measured the mixed differences at 2e-16).

:func:`fit_translational_net` returns the flexible translational net closest to a target grid ``T``
(the Catmull-Clark refinement of M_0): for a fixed orthonormal frame ``R = (e1, e2, e3)`` the best net is
linear least squares and has a closed form (the ``e1`` coordinate of ``T`` averaged over ``j``, the
``e2`` coordinate over ``i``, the ``e3`` coordinate as the best sum ``alpha_i + beta_j``); the frame (3
parameters, a rotation vector) is found by least squares from the mean grid directions of ``T`` and a
few fixed turns of them, the four starts in one numeric.lockstep_lm run (scipy trf's trust region; before
fits9 one scipy.optimize.least_squares run per start: the same minima, 2.5-3x the CPU, notes/fits9.md).  The reported ``distance`` is the largest vertex distance to
``T`` over ``T``'s bounding-box diagonal.  :meth:`TranslationalFit.flexion` gives N exact positions of
the fitted net (numeric.catalog.translational_net's closed form, turned into the fitted frame), with
position 0 the fitted net itself (parameter ``log(lambda) = 0``).

Why a fit and not a polish: the refined strips of rows 16b, 16d are rigid to first order (0 non-trivial
infinitesimal flexions, notes/refine1.md), and the exact isometric sequences the shape-free polish
reaches there are crease mechanisms.  A class fit is a few least-squares problems of 3 unknowns.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fitted_net import FittedNet, fit_distances, grid_target
from .errors import MeshError
from .rigid_motion import rotation_from_vector
from .tolerances import is_degenerate_length

__all__ = ["TranslationalFit", "fit_translational_net", "translational_profiles", "translational_distance_lower_bound"]

#: The flexion's default stretch: from 0 towards the longer side of the parameter domain, at most this
#: fraction of it (numeric.catalog.translational_net keeps 70 % of the domain by default too) and at most
#: |log lambda| = 1, and only as far as every fold angle stays within FOLD_LIMIT (near +-pi the
#: certifier's configuration curve has a node: measured on row 16b, a 0.7-domain stretch reached folds
#: near pi and its certified stretch shrank to 0.36 rad).
FLEXION_DOMAIN_FRACTION = 0.7
#: Largest |fold angle| (rad) on the default stretch (numeric.voss_refine keeps 120 degrees too).
FOLD_LIMIT = 2.0 * np.pi / 3.0
#: Parameter values scanned for the fold limit.
FOLD_SCAN = 41


#: The frame search's starts: the mean grid directions, and turned by a quarter about each of their axes.
QUARTER = 0.5 * np.pi
#: The frame search's xtol / ftol / gtol (numeric.lockstep_lm's tests): to rounding, as the other class fits (before
#: fits9 scipy's defaults, 1e-8: an exact net then ended at 4e-16 or 1e-13 by the path taken).
FIT_TOLERANCE = 1e-8
FIT_GTOL = 1e-15
#: Subtracted from :func:`translational_distance_lower_bound` (relative to the bounding-box diagonal): it absorbs
#: the rounding of the target's centred coordinates and their four-term sums (a few ulps of the diagonal), so the
#: bound stays a bound (numeric.helical_refine's LOWER_BOUND_SLACK, the same reasoning).
LOWER_BOUND_SLACK = 1e-12
#: Rectangles :func:`translational_distance_lower_bound` looks at, at most (~10 ms): beyond, every k-th row of the
#: longer side only (a subset of the rectangles bounds as well, less tightly); Table 1's grids stay below (16b's
#: 9 x 65: 1.7e5; a 65 x 65 grid would take every third row).
BOUND_RECTANGLES = 2_000_000


def translational_profiles(G, R):
    """Least-squares translational net of a grid ``G`` (m, n, 3) in the frame ``R`` (3, 3; columns
    e1, e2, e3): ``(P (m,), Q (n,), Z (m,), W (n,), origin (3,))`` with the net
    ``origin + R @ (P_i, Q_j, Z_i + W_j)``, ``P_0 = Q_0 = Z_0 = W_0 = 0``."""
    Y = G @ R
    P = Y[..., 0].mean(axis=1)
    Q = Y[..., 1].mean(axis=0)
    Zm = Y[..., 2]
    Z = Zm.mean(axis=1)
    W = Zm.mean(axis=0) - Zm.mean()
    origin = R @ np.array([P[0], Q[0], Z[0] + W[0]])
    return P - P[0], Q - Q[0], Z - Z[0], W - W[0], origin


def _net(P, Q, Z, W, origin, R):
    m, n = len(P), len(Q)
    C = np.stack([np.broadcast_to(P[:, None], (m, n)), np.broadcast_to(Q[None, :], (m, n)),
                  Z[:, None] + W[None, :]], axis=-1)
    return C @ R.T + origin


def _initial_frame(G):
    e1 = (G[1:] - G[:-1]).reshape(-1, 3).mean(axis=0)
    e2 = (G[:, 1:] - G[:, :-1]).reshape(-1, 3).mean(axis=0)
    if np.linalg.norm(e1) == 0 or np.linalg.norm(e2) == 0:
        raise MeshError("a translational net fit needs a grid whose rows and columns advance")
    e1 = e1 / np.linalg.norm(e1)
    e2 = e2 - (e2 @ e1) * e1
    if np.linalg.norm(e2) == 0:
        raise MeshError("a translational net fit needs rows and columns in different directions")
    e2 = e2 / np.linalg.norm(e2)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=1)


@dataclass(frozen=True)
class TranslationalFit(FittedNet):
    """The fitted flexible translational net (the fields of numeric.fitted_net.FittedNet; ``evaluations``
    counts the residual evaluations of the frame search) with its frame ``R`` (3, 3), ``origin`` and
    profiles ``P, Q, Z, W`` (:func:`translational_profiles`)."""

    R: np.ndarray
    origin: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    Z: np.ndarray
    W: np.ndarray

    def flexion(self, n_positions: int, t_range=None):
        """N exact positions (numeric.MeshSequence, exact velocities) of the fitted net; position 0 is
        the fitted net itself (``log(lambda) = 0``).  ``t_range`` (lo, hi) of ``log(lambda)``; default
        from 0 over FLEXION_DOMAIN_FRACTION of the domain on its longer side, at most 1."""
        from .catalog import translational_net
        from .mesh import MeshSequence
        m, n = self.grid_shape
        pa, za, qb, wb = np.diff(self.P), np.diff(self.Z), np.diff(self.Q), np.diff(self.W)
        probe = translational_net(m - 1, n - 1, profile_a=np.stack([pa, za], 1), profile_b=np.stack([qb, wb], 1),
                                  n_positions=2, t_range=(0.0, 0.0), velocities=False)
        lo, hi = probe.meta["domain"]
        A, B = np.stack([pa, za], 1), np.stack([qb, wb], 1)
        if t_range is None:
            t_range = (0.0, self._stretch(A, B, lo, hi))
        seq = translational_net(m - 1, n - 1, profile_a=A, profile_b=B, n_positions=int(n_positions),
                                t_range=t_range)
        X = seq.positions @ self.R.T + self.origin      # the catalogue's vertex (0, 0) sits at 0
        D = None if seq.velocities is None else seq.velocities @ self.R.T
        meta = dict(seq.meta, name="translational_fit", frame=self.R, origin=self.origin)
        return MeshSequence(X, seq.faces, seq.grid_shape, velocities=D,
                            accelerations=self._accelerations(A, B, seq, t_range), meta=meta)

    def _accelerations(self, A, B, seq, t_range):
        """The exact second derivatives d^2 / d log(lambda)^2 of the positions (the closed form,
        numeric.catalog.translational; they were five-point second differences, (15) ~1e-9, which the polish
        re-solved): (15) to rounding, so the polish keeps them (numeric.polish ``keep_given``,
        notes/deriv9.md)."""
        from .catalog.translational import _translational_positions
        pa, za, qb, wb = A[:, 0], A[:, 1], B[:, 0], B[:, 1]
        return _translational_positions(pa, za, qb, wb, seq.meta["parameter_values"], deriv=2) @ self.R.T


    def _stretch(self, A, B, lo, hi):
        """The default end of the stretch (FLEXION_DOMAIN_FRACTION, FOLD_LIMIT)."""
        from .catalog import translational_net
        from .linkage import fold_angles
        m, n = self.grid_shape
        side = hi if hi >= -lo else lo
        side = float(np.clip(FLEXION_DOMAIN_FRACTION * side, -1.0, 1.0))
        scan = translational_net(m - 1, n - 1, profile_a=A, profile_b=B, n_positions=FOLD_SCAN,
                                 t_range=(0.0, side), velocities=False)
        _, psi = fold_angles(scan.positions, scan.faces)
        within = np.all(np.abs(psi) <= FOLD_LIMIT, axis=1) if psi.size else np.ones(FOLD_SCAN, bool)
        k = FOLD_SCAN - 1 if within.all() else int(np.argmin(within)) - 1
        return side * max(k, 1) / (FOLD_SCAN - 1)


def translational_distance_lower_bound(target, grid_shape) -> float:
    """A lower bound, over the target's bounding-box diagonal, on the largest vertex distance of ``target``
    (nV, 3) from **every** translational net ``V(i, j) = o + a_i + b_j`` on ``grid_shape`` after any rigid
    motion -- so on the distance of :func:`fit_translational_net`'s (flexible) net and of
    qmm.pipelines.class_refine's aligned candidate, whatever the fit finds.  Why: in a translational net every
    rectangle of the grid closes, ``V(i, j') - V(i, j) - V(i', j') + V(i', j) = 0`` for all ``i, i', j, j'``
    (the ``a``'s and ``b``'s cancel); a mesh whose vertices lie within ``d`` of the target's (moved rigidly:
    the four-term sum is only turned) changes that sum by at most ``4 d``, so ``d >= |T(i, j') - T(i, j) -
    T(i', j') + T(i', j)| / 4`` for every rectangle.  The largest over all rectangles (over those of every k-th
    row beyond BOUND_RECTANGLES), less LOWER_BOUND_SLACK (rounding), at least 0.  Measured (notes/small10.md): within 1e-3 relative of the nearest translational net
    SLSQP finds on row 18b (1.796e-2 against 1.797e-2), above the Voss net's distance on Table 1's 18b, 18c, 23r.
    Raises MeshError as :func:`fit_translational_net`."""
    m, n, T, G, diag = grid_target(target, grid_shape, "a translational net bound")
    G = G - T.mean(axis=0)                          # centred: the sums' rounding is of the diagonal's size
    if n > m:                                       # every rectangle is a pair of rows and a span of columns:
        G, m, n = G.transpose(1, 0, 2), n, m        # loop over the spans of the shorter side
    G = G[::max(1, int(np.ceil(m * n / np.sqrt(2.0 * BOUND_RECTANGLES))))]               # (BOUND_RECTANGLES)
    worst = 0.0
    for s in range(1, n):
        E = G[:, s:] - G[:, :-s]                                                        # (m, n - s, 3)
        worst = max(worst, float(np.max(np.linalg.norm(E[:, None] - E[None, :], axis=-1))))
    return max(worst / 4.0 / diag - LOWER_BOUND_SLACK, 0.0)


def _start_residuals(G, diag, R0):
    """The frame search's residuals of every start at once: ``resid(Z (B, 3), idx (B,))`` (B, m*n*3) at the
    rotation vectors ``Z`` (the starts differ in their first point only: ``idx`` unused): the net of
    :func:`translational_profiles` in the frame ``R0 R(z)`` minus the target, over ``diag``, as
    ``(P_i, Q_j, Z_i + W_j) R^T - G`` (the profiles' shifts to ``P_0 = Q_0 = Z_0 = W_0 = 0`` and the origin
    cancel; numeric.lockstep_lm's batch function, each row its own)."""
    m, n = G.shape[:2]

    def resid(Z, idx):
        R = R0 @ rotation_from_vector(Z)                                              # (B, 3, 3)
        Y = G[None] @ R[:, None]                                                      # (B, m, n, 3)
        C = np.empty_like(Y)
        C[..., 0] = Y[..., 0].mean(axis=2)[:, :, None]
        C[..., 1] = Y[..., 1].mean(axis=1)[:, None, :]
        Zm = Y[..., 2]
        C[..., 2] = Zm.mean(axis=2)[:, :, None] + (Zm.mean(axis=1) - Zm.mean(axis=(1, 2))[:, None])[:, None, :]
        return ((C @ np.swapaxes(R, 1, 2)[:, None] - G) / diag).reshape(Z.shape[0], -1)
    return resid


def fit_translational_net(target, grid_shape, max_evaluations: int = 400) -> TranslationalFit:
    """The flexible translational net closest to ``target`` (nV, 3) on a ``grid_shape`` vertex grid
    (module docstring): the frame searched from the mean grid directions and three quarter turns of them, the
    four starts in one numeric.lockstep_lm run (trust region, Gauss-Newton model), the least cost kept.  Raises
    MeshError for fewer than 2 x 2 vertices, a degenerate grid, or a fit whose profiles do not advance (a zero
    in-plane increment: no closed-form flexion)."""
    from .lockstep_lm import lockstep_least_squares
    m, n, T, G, diag = grid_target(target, grid_shape, "a translational net fit")
    R0 = _initial_frame(G)
    starts = np.array([[0.0, 0.0, 0.0], [QUARTER, 0.0, 0.0], [0.0, QUARTER, 0.0], [0.0, 0.0, QUARTER]])
    sol = lockstep_least_squares(_start_residuals(G, diag, R0), starts, max_nfev=int(max_evaluations),
                                 xtol=FIT_TOLERANCE, ftol=FIT_TOLERANCE, gtol=FIT_GTOL, secant=False,
                                 method="trust")
    R = R0 @ rotation_from_vector(sol.x[int(np.argmin(sol.cost))])
    P, Q, Z, W, origin = translational_profiles(G, R)
    if np.any(is_degenerate_length(np.abs(np.diff(P)), diag)) or np.any(is_degenerate_length(np.abs(np.diff(Q)), diag)):
        raise MeshError("the translational net fit has a profile that does not advance (no closed-form flexion)")
    X = _net(P, Q, Z, W, origin, R).reshape(-1, 3)
    return TranslationalFit((m, n), X, *fit_distances(X, T), int(sol.nfev.sum()), R=R, origin=origin, P=P, Q=Q,
                            Z=Z, W=W)
