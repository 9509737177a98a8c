"""A refinement that stays a discrete Voss net (4.2 with the class kept; Table 1 rows 18b, 18c).

Catmull-Clark does not keep a Voss net a Voss net: the subdivided 3x3 net of Table 1 row 18a is rigid to
first order (0 non-trivial infinitesimal flexions, measured; notes/refine1.md), and the LM / polish route
of numeric.refine ends rigid at the certifier's tol.  Here the refined mesh is chosen *in* the class: the
discrete Voss net (planar faces, every interior vertex isogonal) closest to the Catmull-Clark refinement
``T`` of M_0, among the nets numeric.angle_mesh builds from Voss data (as numeric.catalog.voss_net does):
the sector angle alpha on row 1 and column 1, the folds ``x_i = tan(psi_i/2)`` of the row polylines and
``y_j`` of the column polylines, and the free edge lengths.  The other angles follow from the face closure
and the isogonal vertex relation, so every such net flexes exactly: ``x -> tau x, y -> y / tau``.

:func:`fit_voss_net` starts from the angles, folds and lengths measured on ``T`` (where the net marched
from row 1 and column 1 does not close, from the Voss angles closest to all of ``T``'s sector angles
instead) and minimises the vertex distances after the best rigid alignment plus an **edge barrier**
(:data:`BARRIER_WEIGHT`: residuals that grow without bound as a grid edge shrinks towards the hard cut
:data:`MIN_EDGE_FRACTION`), by the trust-region reflective algorithm (:data:`FIT_SOLVER`: scipy's trf with its
subproblem on the normal matrix, numeric.trust_region), ``x_scale`` 1 and then, unless that run stopped at a
stationary point, "jac", the nearer kept (:data:`FIT_SCALINGS`), and reports the distance reached.  Why the
barrier (notes/voss9.md): without it the nearest Voss net of Table 1 rows 16b, 17c, 23r lies beyond the nets
that close (an edge through zero length: 11-12 of the 20 trial nets of 23r's round 2 did not close), the runs
creep along that boundary until the evaluation cap or trf's xtol stop, and the end point was a draw of
rounding (a relative 1e-15 change of the Jacobian moved 23r's distance over 5.4e-2 .. 1.2e-1); with it every
round of Table 1 converges (ftol) to an interior stationary point, the same to ~1e-6 under such changes
(tests/test_voss_stable9.py).  The Jacobian is exact: forward mode through the march
(:func:`positions_jacobian`, :data:`JACOBIAN_METHOD`; the complex step kept as the reference) and the chain
rule through the alignment (numeric.rigid_motion.aligned_onto_derivative).  Finite differences (one march of
the whole net per parameter) were replaced in session 5 (notes/voss5.md: 0.08 s against 0.8 s per Jacobian at
189 vertices).  Hand-written rather than
jax / autograd (not dependencies of the project; the march is numpy loops over the grid).
:meth:`VossFit.flexion` gives N exact positions (MeshSequence) of the fitted net, with M_0 the fitted net
itself (parameter 0).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .angle_mesh import planar_mesh_from_angles, planar_mesh_positions, planar_mesh_tangents
from .catalog.common import _angle_sequence
from .catalog.voss import voss_sectors, voss_sectors_tangents
from .fitted_net import FittedNet, fit_distances
from .errors import MeshError
from .fd_jacobian import batched_least_squares_jac
from .mesh import MeshSequence, grid_faces
from .rigid_motion import aligned_onto, aligned_onto_derivative
from .trust_region import trust_region_lsq

__all__ = ["VossFit", "fit_voss_net", "voss_sectors"]

_LENGTH_KEYS = ("row_lengths", "col_lengths", "top", "bottom", "left", "right")


def _folds(x, y, m, n, t):
    tau = np.exp(np.atleast_1d(np.asarray(t, dtype=np.float64)))[:, None]
    psi = 2 * np.arctan(x[None, :] * tau)
    phi = 2 * np.arctan(y[None, :] / tau)
    return np.repeat(psi[:, :, None], n - 1, axis=2), np.repeat(phi[:, None, :], m - 1, axis=1)


@dataclass(frozen=True)
class VossFit(FittedNet):
    """The fitted Voss net (the fields of numeric.fitted_net.FittedNet; ``positions`` aligned onto the
    target) with its data: ``al_row``, ``al_col``, ``x``, ``y``, ``lengths``; ``alternatives`` the nets of
    the other runs (:data:`FIT_SCALINGS`), farther from this target (a caller measuring against another
    reference may prefer one: qmm.pipelines.class_refine's last round against CC^r(M_0)); ``status`` the
    least-squares status of the run that gave this net (0 the evaluation cap, 1 gtol, 2 ftol, 3 xtol)."""

    al_row: np.ndarray
    al_col: np.ndarray
    x: np.ndarray
    y: np.ndarray
    lengths: dict
    alternatives: tuple = ()
    status: int = -1

    def flexion(self, n_positions: int, t_range=None):
        """N exact positions of the fitted net (numeric.MeshSequence; position 0 is the fitted net
        itself up to a rigid motion, parameter log(tau) = 0); ``t_range`` (lo, hi) of log(tau), default
        from 0 towards the side that reaches farther, 80 % of the way to a fold of 120 degrees."""
        m, n = self.grid_shape
        sec = voss_sectors(self.al_row, self.al_col, self.x, self.y)
        if t_range is None:        # tau > 1 grows the row folds x only, tau < 1 the column folds y only:
            up = np.log(np.tan(np.pi / 3) / np.max(np.abs(self.x)))       # the side that reaches farther
            down = np.log(np.tan(np.pi / 3) / np.max(np.abs(self.y)))     # (was min(up, down) towards tau > 1:
            t_range = (0.0, 0.8 * (up if up >= down else -down))          # row 17b certified 0.6 rad only)
        ts = np.linspace(t_range[0], t_range[1], int(n_positions))
        seq = _angle_sequence("voss_fit", sec, lambda t: _folds(self.x, self.y, m, n, t), self.lengths, ts,
                              (-np.inf, np.inf), False, dict(flexible=True, planar=True,
                                                            parameter="log(tau) of the fitted Voss net"))
        # five-point second differences (error ~ h^4 + 1e-16 / h^2, ~5e-9): the check of the exact
        # accelerations below, and what is kept where they cannot be had
        def pos(t):
            return planar_mesh_from_angles(sec, *_folds(self.x, self.y, m, n, t), **self.lengths).positions
        h = ACCELERATION_STEP
        A = (16 * (pos(ts + h) + pos(ts - h)) - pos(ts + 2 * h) - pos(ts - 2 * h) - 30 * seq.positions) / (12 * h * h)
        D, A = self._exact_derivatives(sec, ts, A)
        return MeshSequence(seq.positions, seq.faces, seq.grid_shape, velocities=D, accelerations=A,
                            meta=seq.meta)

    def _exact_derivatives(self, sec, ts, A_diff):
        """``(velocities, accelerations)`` d/dt, d^2/dt^2 (t = log tau) of the flexion's positions at ``ts``, to
        rounding: the march (numeric.angle_mesh.planar_mesh_positions) continued to complex t -- the velocities
        by the complex step ``Im X(t + ih) / h``, the accelerations by Cauchy's integral formula on the circle
        ``|z - t| = CAUCHY_RADIUS`` (``CAUCHY_POINTS`` points, the trapezoid rule: error ~ (r / R)^K, R >= pi/2
        the distance to the folds' branch points ``x tau = +-i``).  Row 18c: (13) 2.4e-12 -> 2e-15, (15)
        6.3e-10 (the differences) -> 2e-15, so the polish keeps them (numeric.polish ``keep_given``:
        notes/deriv9.md).  Where the circle's march fails or its result and the differences ``A_diff``
        disagree beyond the differences' error (``CAUCHY_AGREEMENT`` relative), the differences are kept."""
        m, n = self.grid_shape
        Ls = tuple(np.asarray(self.lengths[k], dtype=np.float64) for k in _LENGTH_KEYS)

        def pos(z):
            tau = np.exp(np.asarray(z, dtype=np.complex128))[:, None]
            psi = np.repeat((2 * np.arctan(self.x[None, :] * tau))[:, :, None], n - 1, axis=2)
            phi = np.repeat((2 * np.arctan(self.y[None, :] / tau))[:, None, :], m - 1, axis=1)
            return planar_mesh_positions(sec, psi, phi, Ls)
        D = np.imag(pos(ts + 1j * COMPLEX_STEP)) / COMPLEX_STEP
        K, r = CAUCHY_POINTS, CAUCHY_RADIUS
        w = np.exp(2j * np.pi * np.arange(K) / K)
        try:
            Z = pos((ts[:, None] + r * w[None]).ravel()).reshape(ts.size, K, m * n, 3)
        except MeshError:
            return D, A_diff
        C = np.real(2.0 * np.einsum("q,kq...->k...", w ** -2, Z) / (K * r * r))
        size = np.abs(C).max(axis=(1, 2))
        agree = np.abs(C - A_diff).max(axis=(1, 2)) <= CAUCHY_AGREEMENT * np.maximum(size, np.finfo(float).tiny)
        return D, np.where(agree[:, None, None], C, A_diff)


#: Step (in log tau) of the flexion's accelerations (five-point second differences).
ACCELERATION_STEP = 1e-3

#: Cauchy's integral formula for the flexion's accelerations (:meth:`VossFit._exact_derivatives`): the circle's
#: radius in log tau and its points.  Measured on rows 18c / 23r / 17b (notes/deriv9.md): radius 0.25 with 24
#: points (15) 2.4e-15 / 4.4e-15 / 4.0e-15; 0.5 with 24: 4.6e-12 (truncation); 0.1: 1.2e-14 .. 2.9e-14 (rounding).
CAUCHY_RADIUS = 0.25
CAUCHY_POINTS = 24
#: The circle's accelerations are kept where they agree with the differences to this (relative to their size;
#: the differences' error is ~1e-8 relative).
CAUCHY_AGREEMENT = 1e-5

#: Complex step of the Voss fit's Jacobian (:func:`positions_jacobian`): derivatives ``Im f(z + ih) / h``
#: carry no subtraction, so any step far below the rounding of ``z`` gives them to rounding.
COMPLEX_STEP = 1e-30


def _unpack(z, cut):
    """Voss data ``(al_row, al_col, x, y, lengths)`` of parameter vectors ``z`` (..., k) (leading batch
    axes kept): alpha on row 1, alpha on column 1 below row 1, x, y, the logs of the free lengths."""
    p = np.split(z, cut, axis=-1)
    return (p[0], np.concatenate([p[0][..., :1], p[1]], axis=-1), p[2], p[3],
            {k: np.exp(v) for k, v in zip(_LENGTH_KEYS, p[4:])})


#: How :func:`positions_jacobian` differentiates by default: "tangent" (forward mode, ~3.5x less CPU than the
#: complex step at 9 x 65 vertices, the same derivatives to ~1e-14 relative: notes/vjac8.md) or "complex" (the
#: complex step, the sessions-5-to-8 default).  "tangent" is the default since the fit converges (the edge
#: barrier, notes/voss9.md): a converged fit does not depend on the Jacobian's rounding, so the choice no longer
#: re-rolls the answer as it did for the capped fits (benchmarks/class_fits.py --voss-jacobian).
JACOBIAN_METHOD = "tangent"
#: The methods of :func:`positions_jacobian`.
JACOBIAN_METHODS = ("complex", "tangent")


_LAST_SECTORS: dict = {}        # :func:`_net_sectors`' one entry


def _net_sectors(z, cut) -> np.ndarray:
    """``voss_sectors`` of :func:`_unpack` ``(z, cut)``, the last one kept (one entry, keyed by the bytes of ``z``,
    ``cut`` and the function): the fit's residual marches the net at ``z`` and least_squares then asks for the
    Jacobian at the same ``z``, which needs the same sectors (the same array: not computed twice)."""
    z = np.asarray(z, dtype=np.float64)
    key = (voss_sectors, z.tobytes(), tuple(int(c) for c in cut))
    if _LAST_SECTORS.get("key") != key:
        ar, ac, xx, yy, _ = _unpack(z, cut)
        _LAST_SECTORS.update(key=key, S=voss_sectors(ar, ac, xx, yy))
    return _LAST_SECTORS["S"]


def positions_jacobian(z, cut, grid_shape, method: str | None = None) -> np.ndarray:
    """Derivatives ``(k, m*n, 3)`` of the Voss net's positions (numeric.angle_mesh's march of the data
    :func:`_unpack` ``(z, cut)``, folds at parameter 0) by the ``k`` parameters, exact to rounding.
    ``method`` (default :data:`JACOBIAN_METHOD`): "complex", the complex step through one batched march
    (numeric.angle_mesh.planar_mesh_positions; notes/voss7.md); "tangent", forward mode: the net marched once
    and the ``k`` directions propagated in real arithmetic (numeric.catalog.voss.voss_sectors_tangents,
    numeric.angle_mesh.planar_mesh_tangents; the angle parameters move the sectors and folds, the logs of the
    lengths the lengths), ~3.5x less CPU at 9 x 65 vertices; the two agree to ~1e-14 relative per column
    (tests/test_voss_tangents8.py), not bit for bit."""
    method = JACOBIAN_METHOD if method is None else method
    if method not in JACOBIAN_METHODS:
        raise ValueError(f"positions_jacobian: method must be one of {JACOBIAN_METHODS}, got {method!r}")
    if method == "complex":
        return _complex_step_jacobian(z, cut, grid_shape)
    m, n = grid_shape
    z = np.asarray(z, dtype=np.float64)
    na = int(cut[3])                 # the angle parameters (alphas, folds); then the logs of the lengths
    ar, ac, x, y, L = _unpack(z, cut)
    dar, dac, dx, dy = np.split(np.eye(na), cut[:3], axis=1)
    dac = np.concatenate([dar[:, :1], dac], axis=1)                  # as _unpack: column 1 starts on row 1
    S, dS = voss_sectors_tangents(ar, ac, x, y, dar, dac, dx, dy, sectors=_net_sectors(z, cut))
    rf, cf = _folds(x, y, m, n, 0.0)
    g = 2 / (1 + x * x), 2 / (1 + y * y)                             # d (2 arctan x)
    drf = np.repeat((dx * g[0])[:, :, None], n - 1, axis=2)
    dcf = np.repeat((dy * g[1])[:, None, :], m - 1, axis=1)
    lengths = [L[k] for k in _LENGTH_KEYS]
    sizes = [v.size for v in lengths]
    dL = np.split(np.diag(np.concatenate(lengths)), np.cumsum(sizes)[:-1], axis=1)   # d exp(log l) = l
    return planar_mesh_tangents(S, rf[0], cf[0], lengths, dS, drf, dcf, dL)


def _complex_step_jacobian(z, cut, grid_shape) -> np.ndarray:
    """:func:`positions_jacobian` by complex step (the sessions-5-to-7 path, kept as the tests' reference)."""
    m, n = grid_shape
    z = np.asarray(z, dtype=np.float64)
    Z = z[None, :] + 1j * COMPLEX_STEP * np.eye(z.size)
    na = int(cut[3])                 # the angle parameters (alphas, folds); then the logs of the lengths
    # the length columns change no angle: their edge directions are those of z itself (the last of na + 1
    # marches), placed with the shifted lengths (numeric.angle_mesh.planar_mesh_positions' shared_lengths):
    # each column the same arithmetic as its own march (the same bits), the stars and gluing done once
    ar, ac, xx, yy, L = _unpack(np.concatenate([Z[:na], (z + 0j)[None]]), cut)
    shifted = _unpack(Z[na:], cut)[4]
    rf = np.repeat(2 * np.arctan(xx)[..., :, None], n - 1, axis=-1)
    cf = np.repeat(2 * np.arctan(yy)[..., None, :], m - 1, axis=-2)
    X = planar_mesh_positions(voss_sectors(ar, ac, xx, yy), rf, cf, [L[k] for k in _LENGTH_KEYS],
                              shared_lengths=[shifted[k] for k in _LENGTH_KEYS], like_last=True)
    return np.delete(X.imag, na, axis=0) / COMPLEX_STEP      # z's own march (element na) dropped


#: least_squares ``x_scale`` of the Voss fit's runs, the nearer result kept: the fit is not convex, and with
#: an exact Jacobian neither scaling alone was at least as near as the finite-difference fit on every
#: Table 1 row (measured, notes/voss5.md: "jac" 17c 1.20e-1 against 1.05e-1, 1.0 23r 9.1e-2 against 7.6e-2).
#: The second runs only when the first did not stop at a stationary point (:data:`STATIONARY_STATUS`), nor --
#: where :func:`fit_voss_net` is asked ``stop_stalled=True`` (the class route's scored last round of a capped
#: fit: qmm.pipelines.class_refine.VOSS_STOP_STALLED) -- at its stall or its cap with its cost stalled
#: (:data:`STALL_DROP`).
FIT_SCALINGS = (1.0, "jac")
#: scipy least_squares statuses of a run that stopped at a stationary point (gtol, ftol); the others (0: the
#: evaluation cap, 3: xtol, the trust region collapsed against nets that do not close, optimality ~1) leave
#: the second scaling to run.  Measured (notes/fit6.md): of 13 first runs (x_scale 1) that stopped so, on
#: Table 1's rounds and 7 other inputs, the second scaling was never nearer (a tie to 7 digits in 12, farther
#: in 1: row 17b, 1.01e-1 against 9.5e-2); with "jac" first, 17b's second run would have been the nearer.
STATIONARY_STATUS = (1, 2)
#: The least-squares status of a run stopped by its evaluation cap (scipy's and numeric.trust_region's).
CAP_STATUS = 0
#: A run's cost has stalled when its least cost fell by less than a fraction (relative) over its last
#: STALL_WINDOW evaluations (:func:`_stalled`).  With ``stop_stalled`` (:func:`fit_voss_net`) a run stops at
#: the first evaluation where it fell by less than STOP_DROP and no net nearer the reference was found in those
#: evaluations (:func:`_stop_here`; status :data:`CAP_STATUS`: a budget, not a stationary point; its end point
#: the run's iterate, the least cost evaluated), and a run that stopped so, or at the cap with a fall below
#: STALL_DROP, is not followed by the second scaling.  Measured (notes/voss10.md; the class route's scored last
#: rounds above 100 vertices, cap 60): the fall over the last 10 evaluations at the cap was 16d 6.9e-7 and 23r
#: round 2 1.8e-3, whose second scaling was never nearer CC^r(M_0) (1.4457e-2 a tie, 3.529e-2 against the first
#: run's 3.398e-2), against 2.0e-1 on perturb(t_net(4,6,seed=1), 0.02) (class_fits.py --inputs), whose first run
#: still descends at the cap and whose second gives the nearer net (5.006e-2 against 1.187e-1).  Stopped: 16d
#: at its 27th evaluation (the route's net its 5th), 16b round 2 at its 39th (the route's net its 29th; it
#: stopped on ftol at 47); 23r round 2 never before its cap (3e-2 at the 59th).  Without the "no nearer net"
#: condition benchmarks/fig23.py's 20 x 20 bending surface stopped at 18 of its 20 evaluations, 5.7e-5
#: relative farther (its cost stalled while the route's score still fell).
STALL_WINDOW = 10
STALL_DROP = 1e-2
STOP_DROP = 1e-3
#: least_squares' gtol in the Voss fit (scipy's default, passed explicitly: :func:`_gradient_exceeds_gtol`
#: proves a gradient above it).
FIT_GTOL = 1e-8
#: least_squares' ftol in the Voss fit (scipy's default, passed explicitly): every round of Table 1 stops on it
#: (status 2) with the edge barrier, and the route's distance of the net reached is then the same to ~1e-6
#: relative under a 1e-15 relative change of the Jacobian (measured, notes/voss9.md).
FIT_FTOL = 1e-8
#: Factor over FIT_GTOL by which the directional lower bound of ``||J^T f||_inf`` must exceed it before the
#: last Jacobian of a capped run is skipped: the bound and scipy's ``J^T f`` differ by rounding, about
#: ``k eps ||J|| ||f||`` (~1e-12 on Table 1's fits), far below ``FIT_GTOL``.
GRADIENT_PROOF_MARGIN = 2.0
#: Skip the last Jacobian of a run that reaches the evaluation cap where the gradient provably fails the gtol
#: test (scipy's trf evaluates it only for that test and stops): the same iterates, end point and status.
#: Measured (notes/vsolve8.md): 4 of 65 Jacobians of row 16b's fit (0.37 s CPU), 4 of 54 of 23r's (0.16 s).
SKIP_FINAL_JACOBIAN = True
#: The trust-region solvers of the fit's runs: "scipy" (scipy.optimize.least_squares, method trf, one SVD of
#: the Jacobian per iteration) and "normal" (numeric.trust_region.trust_region_lsq: the same algorithm, its
#: subproblem on Cholesky factors of the normal matrix; ~15x cheaper per subproblem at 1755 x 347).  At the old
#: evaluation cap the two ended elsewhere (notes/vsolve8.md: the capped fits were chaotic in rounding).
FIT_SOLVERS = ("scipy", "normal")
#: The default of :data:`FIT_SOLVERS`: "normal" since the fit converges (the edge barrier): a converged run ends
#: at the same stationary point with either solver (to rounding amplified by the stop: notes/voss9.md), so
#: the cheaper subproblem no longer changes the answer as it did at the cap (notes/vsolve8.md).
FIT_SOLVER = "normal"


#: Shortest edge of an accepted net, as a fraction of the target's shortest edge: a fitted net whose edge
#: collapses has no flexion (measured on table1 rows 17b, 17c: the nearest net had a zero-length edge).
MIN_EDGE_FRACTION = 0.1


#: The edge barrier of the fit (notes/voss9.md): a residual ``BARRIER_WEIGHT * (e_b - e) / (e - e_c)`` per grid
#: edge of length ``e`` below ``e_b = BARRIER_FRACTION * e_min`` (0 at ``e_b``, unbounded at the hard cut
#: ``e_c = MIN_EDGE_FRACTION * e_min``; ``e_min`` the target's shortest edge), 0 on longer edges.  The nearest
#: Voss net of the capped rounds (rows 16b, 17c, 23r) lies beyond the nets that close (an edge through zero
#: length or below the cut: measured, 11-12 of 20 trial nets of 23r's round 2 did not close, half of them
#: "face does not close with positive edge lengths", half the cut), so without it the fit creeps along that
#: boundary (trf's xtol stop or the cap) and its end point is a draw of rounding; with it the fit has an
#: interior stationary point and stops on ftol.  Measured (notes/voss9.md): a barrier that is finite at the cut
#: (``w (e_b / e - 1)``, w 0.01, e_b 0.15 e_min) still left 23r's round 2 at an xtol stop, 1.2e-1; this one at
#: w 0.01 / 0.001, e_b 0.2 / 0.3 e_min gave 23r 3.4236e-2 .. 3.4241e-2 and 17c 9.36e-2 .. 9.61e-2 (the weight
#: and fraction matter little: chosen once, not per row).  The residuals are distances over the bbox diagonal
#: (~1e-2), so w = 0.01 makes the barrier comparable to them where an edge is halfway down to the cut.
#: 0 turns it off (the old objective).
BARRIER_WEIGHT = 0.01
BARRIER_FRACTION = 0.2


def _grid_edges(m, n):
    """Vertex index pairs (nE, 2) of the grid edges of an m x n vertex grid (rows, then columns)."""
    idx = np.arange(m * n).reshape(m, n)
    return np.concatenate([np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
                           np.stack([idx[:-1, :].ravel(), idx[1:, :].ravel()], 1)])


def _barrier(X, E, e_b, e_c):
    """The barrier residuals (nE,) of the net X: ``w (e_b - e) / (e - e_c)`` on the edges shorter than e_b (0 at
    e_b, infinite at the hard cut e_c), 0 on the others; and the edges' lengths and vectors."""
    d = X[E[:, 1]] - X[E[:, 0]]
    e = np.sqrt(np.sum(d * d, axis=1))
    act = e < e_b
    r = np.zeros(e.shape)
    r[act] = BARRIER_WEIGHT * (e_b - e[act]) / (e[act] - e_c)
    return r, e, d


def _barrier_jacobian(X, P, E, e_b, e_c, out=None):
    """Rows (nE, k) of the barrier's Jacobian from the positions' derivatives P (k, nV, 3) (written into ``out``
    when given)."""
    r, e, d = _barrier(X, E, e_b, e_c)
    if out is None:
        out = np.zeros((E.shape[0], P.shape[0]))
    else:
        out[...] = 0.0
    act = np.nonzero(e < e_b)[0]
    if act.size:
        u = d[act] / e[act, None]
        de = np.einsum("kai,ai->ak", P[:, E[act, 1]] - P[:, E[act, 0]], u)
        out[act] = (-BARRIER_WEIGHT * (e_b - e_c) / (e[act] - e_c) ** 2)[:, None] * de
    return out


def _edges(X, F):
    """Lengths of every face side (nF * 4,) of X (nV, 3)."""
    P = X[F]
    return np.linalg.norm(np.roll(P, -1, axis=1) - P, axis=-1).ravel()


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _angle(u, v):
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def _normals(G):
    """Face normals (m-1, n-1, 3) of a vertex grid G (m, n, 3), from the diagonals."""
    return _unit(np.cross(G[1:, 1:] - G[:-1, :-1], G[:-1, 1:] - G[1:, :-1]))


def _measured(G, sign_row: float, sign_col: float):
    """Voss data read off a grid G (m, n, 3): alpha (s_rd) on row 1 and column 1, the mean fold of each
    interior row / column polyline (signs per numeric.angle_mesh, calibrated by the caller), lengths."""
    m, n = G.shape[:2]
    s_rd = _angle(G[1:-1, 2:] - G[1:-1, 1:-1], G[2:, 1:-1] - G[1:-1, 1:-1])          # (m-2, n-2)
    N = _normals(G)
    er = _unit(G[1:-1, 1:] - G[1:-1, :-1])                                           # row edges (m-2, n-1)
    fr = np.arctan2(np.sum(np.cross(N[:-1], N[1:]) * er, -1), np.sum(N[:-1] * N[1:], -1))
    ec = _unit(G[1:, 1:-1] - G[:-1, 1:-1])                                           # column edges (m-1, n-2)
    fc = np.arctan2(np.sum(np.cross(N[:, :-1], N[:, 1:]) * ec, -1), np.sum(N[:, :-1] * N[:, 1:], -1))
    x = np.tan(0.5 * sign_row * fr.mean(axis=1))
    y = np.tan(0.5 * sign_col * fc.mean(axis=0))
    L = lambda a, b: np.linalg.norm(a - b, axis=-1)
    lengths = dict(row_lengths=L(G[1, 2:n - 1], G[1, 1:n - 2]), col_lengths=L(G[2:m - 1, 1], G[1:m - 2, 1]),
                   top=L(G[1, 1:n - 1], G[0, 1:n - 1]), bottom=L(G[m - 1, 1:n - 1], G[m - 2, 1:n - 1]),
                   left=L(G[1:m - 1, 1], G[1:m - 1, 0]), right=L(G[1:m - 1, n - 1], G[1:m - 1, n - 2]))
    return s_rd[0, :], s_rd[:, 0], x, y, lengths


def _grid_sectors(G):
    """Sector angles (m-2, n-2, 4) ``(s_rd, s_dl, s_lu, s_ur)`` of a vertex grid G (m, n, 3)
    (numeric.angle_mesh's order)."""
    c = G[1:-1, 1:-1]
    r, d, l, u = G[1:-1, 2:] - c, G[2:, 1:-1] - c, G[1:-1, :-2] - c, G[:-2, 1:-1] - c
    return np.stack([_angle(r, d), _angle(d, l), _angle(l, u), _angle(u, r)], axis=-1)


#: Weight of the angle start's pull towards the data measured on row 1 and column 1 (:func:`_angle_start`), in
#: radians of sector per unit of parameter.  Measured (notes/voss9.md): without it the sector fit is flat along
#: some directions (it stopped on ftol at optimality 3e-3 .. 4e-4 on row 16b's round 2, its folds wandering far
#: from the measured ones), so a 1e-6 change of its target moved the start along the valley and the position
#: fit into another basin (16b 2.070e-2 or 2.022e-2); with the pull the start is the same to rounding and
#: 16b's fit the same to 2e-13 under a relative 1e-15 change of the Jacobian.
#: 0: the sessions-6-to-8 start (no pull, scipy's finite differences: their bits).
ANGLE_START_PULL = 1e-3


def _angle_start(G, al_row, al_col, x, y):
    """Voss data whose sectors are closest (least squares) to every sector angle measured on G, from
    the data measured on row 1 and column 1 (a better start than those alone when G is far from a Voss
    net: marching the closure from one row and one column amplifies the error, and the nets it gives
    need not close with positive lengths; measured on Catmull-Clark refinements of designed Voss
    3x3 nets, notes/design3.md), pulled towards that measured data (:data:`ANGLE_START_PULL`) so that the
    minimiser is unique; exact Jacobian (numeric.catalog.voss.voss_sectors_tangents)."""
    from scipy.optimize import least_squares
    meas = _grid_sectors(G)
    I, J = len(x), len(y)
    cut = np.cumsum([J, I - 1, I])
    z_meas = np.concatenate([al_row, al_col[1:], x, y])
    D = np.split(np.eye(z_meas.size), cut, axis=1)
    dac = np.concatenate([D[0][:, :1], D[1]], axis=1)

    def data(z):
        p = np.split(z, cut, axis=-1)
        return p[0], np.concatenate([p[0][..., :1], p[1]], axis=-1), p[2], p[3]

    if ANGLE_START_PULL == 0:            # sessions 6-8: scipy's two-point differences, their columns in one
        fun, jac = batched_least_squares_jac(    # batched voss_sectors (numeric.fd_jacobian)
            lambda Z: (voss_sectors(*data(Z)) - meas).reshape(Z.shape[0], -1))
        return data(least_squares(fun, z_meas, jac=jac).x)

    last = {}

    def fun(z):
        S = voss_sectors(*data(z))
        last.update(key=z.tobytes(), S=S)        # least_squares asks the Jacobian where it just evaluated
        return np.concatenate([(S - meas).ravel(), ANGLE_START_PULL * (z - z_meas)])

    def jac(z):
        S = last["S"] if last.get("key") == z.tobytes() else None
        _, dS = voss_sectors_tangents(*data(z), D[0], dac, D[2], D[3], sectors=S)
        return np.concatenate([dS.reshape(z.size, -1).T, ANGLE_START_PULL * np.eye(z.size)])

    sol = least_squares(fun, z_meas, jac=jac)
    return data(sol.x)


#: ``(sign_row, sign_col)`` of :func:`_calibrated_signs`: a constant of the two modules' fold conventions (not
#: of the target), read off once here instead of per fit (its catalogue net and fit cost 6.5 ms CPU of every
#: fit_voss_net call, 3 % of row 18b's class route; notes/small10.md); tests/test_voss_signs10.py checks that
#: the calibration still gives it.
FOLD_SIGNS = (-1.0, 1.0)


def _calibrated_signs():
    """(sign_row, sign_col) relating :func:`_measured`'s folds to numeric.angle_mesh's, read off a
    catalogue Voss net with known folds."""
    from .catalog import voss_net
    s = voss_net(3, 3, n_positions=3)
    G = s.positions[1].reshape(*s.grid_shape, 3)          # parameter 0: folds 2 atan(x), 2 atan(y)
    _, _, x, y, _ = _measured(G, 1.0, 1.0)
    return float(np.sign(x[0] * s.meta["x"][0])), float(np.sign(y[0] * s.meta["y"][0]))


def _positions_along(z, v, cut, grid_shape) -> np.ndarray:
    """The derivative ``(m*n, 3)`` of the Voss net's positions at ``z`` along the direction ``v`` (complex
    step through one march of one batch element: ``positions_jacobian(z).T @ v`` to rounding)."""
    m, n = grid_shape
    ar, ac, xx, yy, L = _unpack((np.asarray(z, dtype=np.float64) + 1j * COMPLEX_STEP * np.asarray(v))[None], cut)
    rf = np.repeat(2 * np.arctan(xx)[..., :, None], n - 1, axis=-1)
    cf = np.repeat(2 * np.arctan(yy)[..., None, :], m - 1, axis=-2)
    X = planar_mesh_positions(voss_sectors(ar, ac, xx, yy), rf, cf, [L[k] for k in _LENGTH_KEYS])
    return X.imag[0] / COMPLEX_STEP


def _gradient_exceeds_gtol(z, z_before, f, X, T, cut, grid_shape, diag) -> bool:
    """True when the fit's gradient ``g = J^T f`` at ``z`` provably has ``||g||_inf >= GRADIENT_PROOF_MARGIN
    * FIT_GTOL``: with ``v`` the unit step from ``z_before``, ``||g||_inf >= ||g||_2 / sqrt(k) >= |f . J v| /
    sqrt(k)``, and ``J v`` is one directional derivative (:func:`_positions_along` through the alignment,
    numeric.rigid_motion.aligned_onto_derivative, which is linear in its directions).  False: undecided."""
    v = np.asarray(z, dtype=np.float64) - np.asarray(z_before, dtype=np.float64)
    nv = float(np.linalg.norm(v))
    if not nv > 0:
        return False
    Jv = aligned_onto_derivative(X, _positions_along(z, v / nv, cut, grid_shape)[None], T).ravel() / diag
    return bool(abs(np.dot(f, Jv)) / np.sqrt(z.size) >= GRADIENT_PROOF_MARGIN * FIT_GTOL)


def _final_placeholder(f, k) -> np.ndarray:
    """A Jacobian (f.size, k) whose gradient ``J^T f`` is ``(1, 0, ..., 0)`` (to rounding): what scipy's trf
    reads from its last Jacobian of a capped run (the gtol test, then it stops), where
    :func:`_gradient_exceeds_gtol` proved the real one fails the gtol test as well."""
    J = np.zeros((f.size, k))
    J[:, 0] = f / np.dot(f, f)
    return J


def _stalled(costs, drop) -> bool:
    """Whether the least of ``costs`` (a run's residual costs, in evaluation order) fell by less than ``drop``
    relative over the last :data:`STALL_WINDOW` evaluations."""
    if len(costs) <= STALL_WINDOW:
        return False
    return bool(min(costs) >= (1.0 - drop) * min(costs[:-STALL_WINDOW]))


def _stop_here(costs, nearer_at) -> bool:
    """Whether a ``stop_stalled`` run stops at its last evaluation: its cost stalled (:data:`STOP_DROP`) and no
    net nearer the reference found in the last :data:`STALL_WINDOW` evaluations (the last at evaluation
    ``nearer_at``, 1-based; 0: none in this run)."""
    return len(costs) - int(nearer_at) >= STALL_WINDOW and _stalled(costs, STOP_DROP)


class _Stalled(Exception):
    """Raised by the residual of a run that stops at its stall (:data:`STOP_DROP`)."""


def _scaled_runs(resid, jac, build, z0, T, max_evaluations, run, solver=FIT_SOLVER, stop_stalled=False,
                 nearest=None):
    """The runs of :data:`FIT_SCALINGS` from ``z0`` (the next only when the last did not stop at a stationary
    point, :data:`STATIONARY_STATUS`, nor -- ``stop_stalled`` -- at its stall, :func:`_stop_here`, where it then
    stops, or at the cap with its cost stalled, :data:`STALL_DROP`): ``([(distances, z, aligned net, nfev,
    status)], evaluations)``, the runs whose end point is a net that closes.  ``run`` (the residual's evaluation
    count, the last Jacobian's point) is reset before each run; ``nearest`` (fit_voss_net's record of the net
    nearest its reference, which ``resid`` updates) tells :func:`_stop_here` when one was found.  ``solver``
    :data:`FIT_SOLVERS`."""
    from scipy.optimize import least_squares
    runs, evals, last, costs, best, stopped = [], 0, None, [], {}, False
    nearest = {} if nearest is None else nearest

    def fun(z):                                  # resid, its costs recorded (for _stalled)
        score = nearest.get("score")
        f = resid(z)
        c = float(np.dot(f, f))
        if c < best.get("cost", np.inf):         # the run's iterate: trf takes every step that lowers the cost
            best.update(cost=c, z=np.copy(z))
        costs.append(c)
        if nearest.get("score") != score:        # resid found a net nearer the reference
            best["nearer"] = len(costs)
        if stop_stalled and _stop_here(costs, best.get("nearer", 0)):
            raise _Stalled
        return f

    for scale in FIT_SCALINGS:                   # the nearer of the runs (the fit is not convex)
        if stopped or (last is not None and (last in STATIONARY_STATUS or (
                stop_stalled and last == CAP_STATUS and _stalled(costs, STALL_DROP)))):
            break
        run.clear()
        run.update(evaluations=0, z=z0)
        costs.clear()
        best.clear()
        try:
            if solver == "normal":
                sol = trust_region_lsq(fun, jac, z0, x_scale=scale, max_nfev=int(max_evaluations), gtol=FIT_GTOL,
                                       ftol=FIT_FTOL)
            else:
                sol = least_squares(fun, z0, jac=jac, method="trf", x_scale=scale, max_nfev=int(max_evaluations),
                                    gtol=FIT_GTOL, ftol=FIT_FTOL)
            x, nfev, status = sol.x, int(sol.nfev), int(sol.status)
        except _Stalled:
            x, nfev, status, stopped = best["z"], len(costs), CAP_STATUS, True
        evals += nfev
        X = build(x)
        if X is not None:
            A = aligned_onto(X, T)
            runs.append((fit_distances(A, T), x, A, nfev, status))
            last = status
    return runs, evals


def fit_voss_net(target, grid_shape, max_evaluations: int = 4000, solver: str | None = None,
                 reference=None, stop_stalled: bool = False) -> VossFit:
    """The Voss net closest to ``target`` (nV, 3) on a ``grid_shape`` vertex grid (module docstring);
    ``solver`` one of :data:`FIT_SOLVERS` (default :data:`FIT_SOLVER`).  ``reference`` (nV, 3), when given: of
    every net the runs evaluated whose edges all stay outside the barrier (none shorter than
    ``BARRIER_FRACTION * e_min``), the one with the least largest vertex distance to ``reference`` after the best
    rigid motion is added to ``alternatives`` (the class route's own score when ``reference`` is CC^r(M_0), so
    that more evaluations can only bring the route nearer).  ``stop_stalled``: a run stops where its cost
    stalls with no net nearer ``reference`` found meanwhile (:func:`_stop_here`), and one that stopped so or at
    ``max_evaluations`` with its cost stalled (:data:`STALL_DROP`) is not followed by the next scaling of
    :data:`FIT_SCALINGS` (:func:`_scaled_runs`).
    Raises MeshError when the target is too small (fewer than 4 x 4 vertices) or no net closes near it."""
    solver = FIT_SOLVER if solver is None else solver
    if solver not in FIT_SOLVERS:
        raise MeshError(f"unknown Voss fit solver {solver!r}; choose from {', '.join(FIT_SOLVERS)}")
    m, n = (int(v) for v in grid_shape)
    if m < 4 or n < 4:
        raise MeshError(f"a Voss net fit needs at least 4 x 4 vertices, got {m} x {n}")
    T = np.asarray(target, dtype=np.float64)
    G = T.reshape(m, n, 3)
    sr, sc = FOLD_SIGNS
    al_row, al_col, x, y, lengths = _measured(G, sr, sc)
    sizes = [len(al_row), len(al_col) - 1, len(x), len(y)] + [len(lengths[k]) for k in _LENGTH_KEYS]
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = [np.log(lengths[k]) for k in _LENGTH_KEYS]
    z0 = np.concatenate([al_row, al_col[1:], x, y] + logs)
    if not np.all(np.isfinite(z0)):
        raise MeshError("the target has zero-length edges or undefined angles: no Voss net data to start from")
    cut = np.cumsum(sizes)[:-1]
    diag = float(np.linalg.norm(T.max(0) - T.min(0)))
    F = grid_faces(m, n)
    e_min = float(_edges(T, F).min())
    E, e_b, e_c = _grid_edges(m, n), BARRIER_FRACTION * e_min, MIN_EDGE_FRACTION * e_min
    nE = E.shape[0] if BARRIER_WEIGHT > 0 else 0

    last = {}

    def build(z):                # the last net remembered: least_squares asks the Jacobian where it just
        key = z.tobytes()        # evaluated the residual (one real march less per Jacobian)
        if last.get("key") != key:
            last["key"], last["X"] = key, _build(z)
        return last["X"]

    def _build(z):
        ar, ac, xx, yy, L = _unpack(z, cut)
        sec = _net_sectors(z, cut)               # kept for the Jacobian at z
        if np.any(sec <= 0) or np.any(sec >= np.pi):
            return None
        rf, cf = _folds(xx, yy, m, n, 0.0)
        try:
            res = planar_mesh_from_angles(sec, rf[0], cf[0], **L)
        except MeshError:
            return None
        if max(res.vertex_closure, res.frame_closure, res.ray_gap) > 1e-9:
            return None
        if _edges(res.positions, F).min() < MIN_EDGE_FRACTION * e_min:
            return None                          # a collapsing edge: no flexion (table1 rows 17b, 17c)
        return res.positions

    run = {}                     # per least_squares run: evaluations, the last residual, the last Jacobian's z
    ref = None if reference is None else np.asarray(reference, dtype=np.float64)
    nearest = {}                 # the evaluated net nearest to ref (the route's score): score, z

    def resid(z):
        run["evaluations"] += 1
        X = build(z)
        if X is None or not np.all(np.isfinite(X)):
            f = np.full(T.size + nE, 10.0)
        else:
            f = ((aligned_onto(X, T) - T) / diag).ravel()
            if nE:
                f = np.concatenate([f, _barrier(X, E, e_b, e_c)[0]])
            if ref is not None and not np.any(f[T.size:]):
                score = float(np.max(np.linalg.norm(aligned_onto(X, ref) - ref, axis=1)))
                if score < nearest.get("score", np.inf):
                    nearest.update(score=score, z=np.copy(z))
        run["f"] = (z.tobytes(), f)
        return f

    start = {}

    def jac(z):                  # at the points least_squares accepts, where build(z) succeeded
        if start.get("key") == z.tobytes():      # the second run starts where the first did: its first Jacobian
            return np.copy(start["J"])           # is the first run's (np.copy keeps the F order: the same bits)
        X = build(z)
        z_before, run["z"] = run["z"], z.copy()
        if (SKIP_FINAL_JACOBIAN and not nE and run["evaluations"] >= int(max_evaluations) and run["f"][0] == z.tobytes()
                and _gradient_exceeds_gtol(z, z_before, run["f"][1], X, T, cut, (m, n), diag)):
            return _final_placeholder(run["f"][1], z.size)   # the cap: scipy stops after its gtol test
        P = positions_jacobian(z, cut, (m, n))
        dA = aligned_onto_derivative(X, P, T)
        if nE:                   # the rows written in place: the values and (C) order of the concatenation
            J = np.empty((T.size + nE, z.size))
            np.divide(dA.reshape(z.size, -1).T, diag, out=J[:T.size])
            _barrier_jacobian(X, P, E, e_b, e_c, out=J[T.size:])
        else:
            J = dA.reshape(z.size, -1).T / diag
        if not start:
            start["key"], start["J"] = z.tobytes(), np.copy(J)
        return J

    if build(z0) is None:
        ar, ac, xx, yy = _angle_start(G, al_row, al_col, x, y)
        z0 = np.concatenate([ar, ac[1:], xx, yy] + logs)
    if build(z0) is None:
        raise MeshError("no Voss net closes at the angles measured on the target (nor at the Voss angles "
                        "closest to them)")
    runs, evals = _scaled_runs(resid, jac, build, z0, T, max_evaluations, run, solver, stop_stalled, nearest)
    if not runs:
        raise MeshError("the Voss net fit left the nets that close")
    if nearest and not any(np.array_equal(nearest["z"], r[1]) for r in runs):
        A = aligned_onto(_build(nearest["z"]), T)
        runs.append((fit_distances(A, T), nearest["z"], A, evals, -1))
    return _voss_fits(runs, cut, (m, n), evals)


def _voss_fits(runs, cut, grid_shape, evals) -> VossFit:
    """The fit of :func:`fit_voss_net` from its runs ``(distances, z, aligned net, nfev, status)``: the nearest
    to the target, the others its ``alternatives``."""
    fits = []
    for dist, z, A, nfev, status in sorted(runs, key=lambda r: r[0][0]):
        ar, ac, xx, yy, L = _unpack(z, cut)
        fits.append(VossFit(tuple(grid_shape), A, *dist, nfev, al_row=ar, al_col=ac, x=xx, y=yy, lengths=L,
                            status=status))
    return replace(fits[0], evaluations=evals, alternatives=tuple(fits[1:]))
