"""Discrete Voss nets from sector angles.

``voss_net``
    Discrete Voss net (planar faces, every interior vertex isogonal: opposite
    sector angles equal), not a Miura-ori, built by
    :func:`numeric.angle_mesh.planar_mesh_from_angles`.  At an isogonal vertex
    with sectors ``(alpha, beta, alpha, beta)`` opposite folds are equal and
    ``P = tan(psi/2) tan(phi/2)`` of a row and a column edge solves
    ``sin(alpha-beta) P^2 + 2 sin(beta) P - sin(alpha+beta) = 0`` (the vertex
    relation of :mod:`numeric.linkage` with ``a1 = a3``, ``a2 = a4``).  So the
    folds are constant along every polyline (``psi_i`` on row ``i``,
    ``phi_j`` on column ``j``) and the flexion is
    ``tan(psi_i/2) -> tau tan(psi_i/2)``, ``tan(phi_j/2) -> tan(phi_j/2)/tau``.
    Parameter ``log(tau)``, domain the whole real line (folds tend to 0 or
    pi at the ends).  The angles are marched from smooth data around the
    egg-box net (congruent parallelograms, alternately elliptic and hyperbolic
    vertices) through the face closure ``alpha + beta' + alpha'' + beta''' =
    2 pi``; sizes up to about 20 x 20 faces with the default shape amplitude.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence
from ..tolerances import CONVEXITY_MIN, SECTOR_ANGLE_MARGIN
from .common import _angle_sequence, _convexity, _int, _parameters, _positive, _random_lengths, _smooth


def _isogonal_beta(alpha, P):
    """beta in (0, pi) with sin(alpha-beta) P^2 + 2 sin(beta) P - sin(alpha+beta) = 0 (complex-step input:
    the real branch and its first-order imaginary part)."""
    num, den = np.sin(alpha) * (1 - P * P), 2 * P - np.cos(alpha) * (1 + P * P)
    if not np.iscomplexobj(num) and not np.iscomplexobj(den):
        return np.mod(np.arctan2(num, den), np.pi)
    nr, ni, dr, di = num.real, num.imag, den.real, den.imag
    return np.mod(np.arctan2(nr, dr), np.pi) + 1j * (dr * ni - nr * di) / (nr * nr + dr * dr)


def voss_sectors(al_row, al_col, x, y):
    """Sector angles (I, J, 4) ``(alpha, beta, alpha, beta)`` of the Voss net with alpha ``al_row`` (J,) on
    row 1 and ``al_col`` (I,) on column 1 (``al_col[0]`` is replaced by ``al_row[0]``) and folds x (I,),
    y (J,): alpha by the face closure, beta by the isogonal vertex relation (:func:`_isogonal_beta`).
    Leading batch axes (every input alike) give ``batch + (I, J, 4)``; complex input, complex-step
    derivatives (numeric.voss_refine's Jacobian)."""
    x, y = np.asarray(x), np.asarray(y)
    al_row, al_col = np.asarray(al_row), np.asarray(al_col)
    if all(v.ndim == 1 and v.dtype == np.float64 for v in (al_row, al_col, x, y)):
        return _voss_sectors_values(al_row, al_col, x, y)
    I, J = x.shape[-1], y.shape[-1]
    P = x[..., :, None] * y[..., None, :]
    shape = np.broadcast_shapes(al_row.shape[:-1], al_col.shape[:-1], P.shape[:-2]) + (I, J)
    dtype = np.result_type(al_row, al_col, P, np.float64)
    al = np.zeros(shape, dtype=dtype)
    be = np.zeros(shape, dtype=dtype)
    al[..., 0, :] = al_row
    al[..., 1:, 0] = al_col[..., 1:]
    P = np.broadcast_to(P, shape)
    be[..., 0, :] = _isogonal_beta(al[..., 0, :], P[..., 0, :])
    be[..., :, 0] = _isogonal_beta(al[..., :, 0], P[..., :, 0])
    for s in range(2, I + J - 1):      # by anti-diagonals a + b = s: each cell needs the two diagonals before
        a = np.arange(max(1, s - J + 1), min(I - 1, s - 1) + 1)      # (same arithmetic per cell as the
        b = s - a                                                     # cell-by-cell march: the same bits)
        al[..., a, b] = 2 * np.pi - al[..., a - 1, b - 1] - be[..., a - 1, b] - be[..., a, b - 1]
        be[..., a, b] = _isogonal_beta(al[..., a, b], P[..., a, b])
    return np.stack([al, be, al, be], axis=-1)


def _voss_sectors_values(al_row, al_col, x, y):
    """:func:`voss_sectors` of one real net: the same arithmetic per cell (the face closure ``((2 pi - alpha) -
    beta) - beta``, :func:`_isogonal_beta`'s expressions with its P-terms ``1 - P^2``, ``2 P``, ``1 + P^2`` made
    for every cell at once: elementwise, the same bits), on anti-diagonal views (numeric.angle_mesh's skewed
    storage: slices instead of gathers), ~half the numpy calls per anti-diagonal (the Voss fit's residual)."""
    from ..angle_mesh import _skewed
    I, J = x.shape[0], y.shape[0]
    P = x[:, None] * y[None, :]
    terms = (1 - P * P, 2 * P, 1 + P * P)
    al = np.zeros((I, J))
    be = np.zeros((I, J))
    al[0, :] = al_row
    al[1:, 0] = al_col[1:]
    be[0, :] = _isogonal_beta(al[0, :], P[0, :])
    be[:, 0] = _isogonal_beta(al[:, 0], P[:, 0])
    if I > 1 and J > 1:
        (As, Ag), (Bs, Bg) = _skewed((), I, J, ()), _skewed((), I, J, ())
        Ag[...], Bg[...] = al, be
        sk = []
        for v in terms:
            Ts, Tg = _skewed((), I, J, ())
            Tg[...] = v
            sk.append(Ts)
        omp, twp, opp = sk
        for t in range(2, I + J - 1):            # by anti-diagonals: cell (p, q) from (p-1, q-1), (p-1, q), (p, q-1)
            lo, hi = max(1, t - J + 1), min(I - 1, t - 1)
            if lo > hi:
                continue
            a = 2 * np.pi - As[t - 2, lo - 1:hi] - Bs[t - 1, lo - 1:hi] - Bs[t - 1, lo:hi + 1]
            As[t, lo:hi + 1] = a
            num, den = np.sin(a) * omp[t, lo:hi + 1], twp[t, lo:hi + 1] - np.cos(a) * opp[t, lo:hi + 1]
            Bs[t, lo:hi + 1] = np.mod(np.arctan2(num, den), np.pi)
        al, be = Ag, Bg
    return np.stack([al, be, al, be], axis=-1)


def _isogonal_beta_slopes(alpha, P):
    """The partial derivatives ``(d beta / d alpha, d beta / d P)`` of :func:`_isogonal_beta` (real): with
    ``num = sin(alpha) (1 - P^2)``, ``den = 2 P - cos(alpha) (1 + P^2)``, ``d atan2(num, den) = (den dnum -
    num dden) / (num^2 + den^2)``."""
    sa, ca, PP = np.sin(alpha), np.cos(alpha), P * P
    num, den = sa * (1 - PP), 2 * P - ca * (1 + PP)
    r = num * num + den * den
    return (den * ca * (1 - PP) - num * sa * (1 + PP)) / r, (-den * 2 * sa * P - num * (2 - 2 * ca * P)) / r


def voss_sectors_tangents(al_row, al_col, x, y, d_al_row, d_al_col, dx, dy, sectors=None):
    """:func:`voss_sectors` (I, J, 4) of real data and its directional derivatives (K, I, J, 4) along K
    directions ``d_al_row`` (K, J), ``d_al_col`` (K, I) (column 0 unused: replaced by row 1's), ``dx`` (K,
    I), ``dy`` (K, J): forward mode, the face closure (each cell's d alpha minus the three earlier cells'
    d alpha, d beta, d beta) and the vertex relation's slopes (:func:`_isogonal_beta_slopes`) by the same
    anti-diagonals (the Voss fit's Jacobian, numeric.voss_refine.positions_jacobian).  ``sectors``: the caller's
    ``voss_sectors(al_row, al_col, x, y)`` of these very arrays, when it has it (not computed again)."""
    S = voss_sectors(al_row, al_col, x, y) if sectors is None else sectors
    al = S[..., 0]
    I, J = al.shape
    P = x[:, None] * y[None, :]
    ga, gP = _isogonal_beta_slopes(al, P)
    dP = gP * (dx[:, :, None] * y[None, None, :] + x[None, :, None] * dy[:, None, :])      # beta's part by P
    K = dP.shape[0]
    from ..angle_mesh import _skewed             # anti-diagonal views: slices instead of gathers (the same bits)
    (dal_s, dal), (dbe_s, dbe) = _skewed((K,), I, J, ()), _skewed((K,), I, J, ())
    dal[:, 0, :] = d_al_row
    dal[:, 1:, 0] = d_al_col[:, 1:]
    dbe[:, 0, :] = ga[0] * dal[:, 0, :] + dP[:, 0, :]
    dbe[:, 1:, 0] = ga[1:, 0] * dal[:, 1:, 0] + dP[:, 1:, 0]
    if I > 1 and J > 1:
        (ga_s, ga_g), (dP_s, dP_g) = _skewed((), I, J, ()), _skewed((K,), I, J, ())
        ga_g[...], dP_g[...] = ga, dP
        for t in range(2, I + J - 1):      # by anti-diagonals, as voss_sectors
            lo, hi = max(1, t - J + 1), min(I - 1, t - 1)
            if lo > hi:
                continue
            new = -dal_s[:, t - 2, lo - 1:hi] - dbe_s[:, t - 1, lo - 1:hi] - dbe_s[:, t - 1, lo:hi + 1]
            dal_s[:, t, lo:hi + 1] = new
            dbe_s[:, t, lo:hi + 1] = ga_s[t, lo:hi + 1] * new + dP_s[:, t, lo:hi + 1]
    return S, np.stack([dal, dbe, dal, dbe], axis=-1)


def voss_angles(rows: int, cols: int, *, seed: int = 0, fold: float = 0.6,
                shape: Optional[float] = None):
    """Sector angles and folds of a discrete Voss net with ``rows x cols`` faces.

    Returns ``(sectors, x, y)``: sectors (rows-1, cols-1, 4) ``(alpha, beta,
    alpha, beta)`` at the interior vertices (order of
    :mod:`numeric.angle_mesh`), ``x`` (rows-1,) = tan(psi_i / 2) of the row
    polylines 1..rows-1 and ``y`` (cols-1,) = tan(phi_j / 2) of the column
    polylines.  The signs of x and y alternate (the egg-box pattern) with
    magnitudes ``tan(fold/2)`` times a smooth factor in ``1 +- 2 shape``;
    ``alpha`` on row 1 and column 1 is the egg-box value ``pi/2 - P`` plus a
    smooth term of amplitude ``shape`` (default ``0.1 min(1, 8 / max(rows,
    cols))``; 0.3..0.7 periods over ``max(rows, cols, 8)`` steps, so small nets
    get proportionally small changes per step); the other alphas follow from the face closure, beta from the
    vertex relation.  Raises :class:`MeshError` when an angle leaves
    ``(0.05, pi - 0.05)``.
    """
    rows, cols = _int(rows, "rows", 2), _int(cols, "cols", 2)
    fold = _positive(fold, "fold")
    if fold >= 2.0:
        raise MeshError(f"fold must lie in (0, 2), got {fold}")
    if shape is None:
        shape = 0.1 * min(1.0, 8.0 / max(rows, cols))
    shape = float(shape)
    if not np.isfinite(shape) or shape < 0 or shape > 0.5:
        raise MeshError(f"shape must lie in [0, 0.5], got {shape}")
    rng = np.random.default_rng(seed)
    I, J = rows - 1, cols - 1
    span = max(rows, cols, 8)
    X = np.tan(fold / 2) * (1 + 2 * _smooth(rng, I, shape, span=span))
    Y = np.tan(fold / 2) * (1 + 2 * _smooth(rng, J, shape, span=span))
    x = (-1.0) ** np.arange(I) * X
    y = (-1.0) ** np.arange(J) * Y
    P = x[:, None] * y[None, :]
    row = _smooth(rng, J, shape, span=span)
    col = _smooth(rng, I, shape, span=span)
    sectors = voss_sectors(np.pi / 2 - P[0, :] + row, np.pi / 2 - P[:, 0] + col - col[0] + row[0], x, y)
    al, be = sectors[..., 0], sectors[..., 1]
    lo, hi = SECTOR_ANGLE_MARGIN, np.pi - SECTOR_ANGLE_MARGIN
    if np.any(al <= lo) or np.any(al >= hi) or np.any(be <= lo) or np.any(be >= hi):
        raise MeshError(f"the Voss angles of a {rows} x {cols} net left ({lo}, pi - {lo}); "
                        f"use a smaller fold or shape")
    return sectors, x, y


def voss_net(rows: int = 4, cols: int = 4, *, seed: int = 0, fold: float = 0.6,
             shape: Optional[float] = None, n_positions: int = 20, t_range=None,
             velocities: bool = True) -> MeshSequence:
    """A non-Miura discrete Voss net with ``rows x cols`` faces (rows, cols >= 2).

    Angles from :func:`voss_angles`; edge lengths of row 1, column 1 and the
    border random in [0.85, 1.15] (``seed``); positions from
    :func:`numeric.angle_mesh.planar_mesh_from_angles`.  Parameter
    ``log(tau)`` (module docstring); default ``t_range`` keeps every fold
    within 120 degrees.  Raises :class:`MeshError` if a face comes out
    non-convex or a closure defect exceeds 1e-9 (construction failed: use a
    smaller ``shape``).
    """
    sectors, x, y = voss_angles(rows, cols, seed=seed, fold=fold, shape=shape)
    m, n = rows + 1, cols + 1
    lengths = _random_lengths(np.random.default_rng([seed, 1]), m, n)

    def folds(t):
        tau = np.exp(np.asarray(t, dtype=np.float64))[:, None]
        psi = 2 * np.arctan(x[None, :] * tau)
        phi = 2 * np.arctan(y[None, :] / tau)
        return np.repeat(psi[:, :, None], n - 1, axis=2), np.repeat(phi[:, None, :], m - 1, axis=1)

    T = 0.8 * min(np.log(np.tan(np.pi / 3) / np.max(np.abs(x))), np.log(np.tan(np.pi / 3) / np.max(np.abs(y))))
    domain = (-np.inf, np.inf)
    ts = _parameters(t_range, n_positions, domain, (-T, T), "log(tau)")
    seq = _angle_sequence("voss_net", sectors, folds, lengths, ts, domain, velocities,
                          dict(flexible=True, planar=True, parameter="log(tau): tan(psi_i/2) times tau, "
                               "tan(phi_j/2) divided by tau", x=x, y=y, seed=seed))
    if _convexity(seq.positions[0], seq.faces) <= CONVEXITY_MIN:
        raise MeshError("voss_net: a face came out non-convex; use a smaller shape or fold")
    return seq
