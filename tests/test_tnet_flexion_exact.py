"""The fitted axial T-net's exact flexion is isometric to rounding (tflex8, issue 12 item 1).

numeric.tnet_refine.AxialTNetFit.flexion used to rebuild every position, kappa = 0 included, from the
profile's radii and edge lengths by the law of cosines (``arccos``, which loses ``eps / phi`` per profile
step) in the axis frame (coordinates ~210 on row 16d, whose mesh is ~16 across): its positions were
isometric to ~1e-10 only and position 0 was not the fitted net (1e-10 off), so the certified loop's polish
ran a pivoted-QR step per position.  Now position 0 is the fit bit for bit, the positions are the fit plus
displacements computed to rounding of their own size, and the polish's positions stage stops at iteration 0
on Table 1's 16d and on T-nets not in Table 1.
"""
import os
import sys

import numpy as np

from numeric.catalog import perturb, t_net
from numeric.metrics import isometry_metrics
from numeric.polish import flex_residuals, polish_sequence
from numeric.tnet_refine import axial_tnet_flexion_displacements, fit_axial_tnet_grid
from numeric.tolerances import POLISH_EMAX_GOAL, POLISH_FLEX_GOAL
from qmm.pipelines.flexion import subdivided_reference

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))

#: Rounding level of a small catalogue T-net's flexion (coordinates ~4, edges ~0.3: a few eps / edge).
SMALL_NET_ROUNDING = 2e-14


def _fit(seq, rounds):
    target = subdivided_reference(seq, rounds, 0)
    return fit_axial_tnet_grid(target.V, target.grid_shape)


def _law_of_cosines(lam, P, mu, kappa):
    """The flexion as the module docstring writes it (the code before tflex8), in long double: the
    profile marched by ``arccos`` of the law of cosines from its first vertex, heights from the first row."""
    L = np.longdouble
    lam, P, mu, k = (np.asarray(a, dtype=L) for a in (lam, P, mu, kappa))
    r2, ell2 = np.sum(P * P, axis=1), np.sum(np.diff(P, axis=0) ** 2, axis=1)
    turn = np.sign(P[:-1, 0] * P[1:, 1] - P[:-1, 1] * P[1:, 0])
    dl, dmu = np.diff(lam), np.diff(mu)
    rk2 = r2[None] + k[:, None]
    rk = np.sqrt(rk2)
    c = (rk2[:, :-1] + rk2[:, 1:] - ell2[None]) / (2 * rk[:, :-1] * rk[:, 1:])
    t = np.arctan2(P[0, 1], P[0, 0]) + np.concatenate(
        [np.zeros((k.size, 1), dtype=L), np.cumsum(np.arccos(c) * turn[None], axis=1)], axis=1)
    step = np.sign(dmu)[None] * np.sqrt(dmu[None] ** 2 - k[:, None] * dl[None] ** 2)
    M = mu[0] + np.concatenate([np.zeros((k.size, 1), dtype=L), np.cumsum(step, axis=1)], axis=1)
    XY = lam[None, :, None, None] * np.stack([rk * np.cos(t), rk * np.sin(t)], axis=-1)[:, None]
    return np.concatenate([XY, np.broadcast_to(M[:, :, None, None], XY.shape[:3] + (1,))], axis=-1)


def _check(fit, n, bound):
    seq = fit.flexion(n)
    assert np.array_equal(seq.positions[0], fit.positions)               # position 0 is the fit, bit for bit
    emax = isometry_metrics(seq.positions, seq.faces).emax
    assert emax <= bound
    # the same flexion as the law of cosines (long double), up to the translation that keeps the middle vertex
    ks = seq.meta["parameter_values"]
    m, n_ = len(fit.scales), len(fit.profile)
    old = _law_of_cosines(fit.scales, fit.profile, fit.heights, ks)
    old = old - old[:, m // 2:m // 2 + 1, n_ // 2:n_ // 2 + 1] + old[:1, m // 2:m // 2 + 1, n_ // 2:n_ // 2 + 1]
    old = (old.astype(float) @ fit.R.T + fit.origin)
    if fit.transposed:
        old = old.transpose(0, 2, 1, 3)
    size = np.ptp(fit.positions, axis=0).max()
    assert np.abs(old.reshape(seq.positions.shape) - seq.positions).max() <= 1e-11 * size
    # the polish's positions stage is at its goal before any step
    pol = polish_sequence(seq.positions, seq.faces, velocities=seq.velocities, accelerations=seq.accelerations)
    steps = [s.iterations for s in pol.stages if s.name.startswith("position")]
    assert steps and all(s == 0 for s in steps), steps
    # the exact velocities: the complex-step derivative of the same displacements (central differences)
    h = 1e-4 * float(np.max(np.sum(fit.profile ** 2, axis=1)))
    k1 = float(ks[1])
    Dp, Dm = (axial_tnet_flexion_displacements(fit.scales, fit.profile, fit.heights, np.array([k1 + s * h]))
              for s in (1.0, -1.0))
    fd = ((Dp - Dm)[0] / (2 * h)) @ fit.R.T
    if fit.transposed:
        fd = fd.transpose(1, 0, 2)
    vel = seq.velocities[1]
    assert np.abs(fd.reshape(vel.shape) - vel).max() <= 1e-6 * np.abs(vel).max()
    # the accelerations (Cauchy's integral on a circle): (13) and (15) at the polish's derivatives goal, and
    # the second derivative of the displacements (central differences of them, truncation ~h^2)
    for k in range(len(ks)):
        r13, r15 = flex_residuals(seq.positions[k:k + 1], seq.faces, seq.velocities[k:k + 1],
                                  seq.accelerations[k:k + 1])
        assert r13 <= POLISH_FLEX_GOAL and r15 <= POLISH_FLEX_GOAL, (k, r13, r15)
    h2 = 1e-3 * float(ks[1] - ks[0])
    D3 = axial_tnet_flexion_displacements(fit.scales, fit.profile, fit.heights, k1 + h2 * np.array([-1.0, 0.0, 1.0]))
    fd2 = ((D3[2] - 2 * D3[1] + D3[0]) / h2 ** 2) @ fit.R.T
    if fit.transposed:
        fd2 = fd2.transpose(1, 0, 2)
    acc = seq.accelerations[1]
    assert np.abs(fd2.reshape(acc.shape) - acc).max() <= 1e-4 * np.abs(acc).max()
    return emax


def test_displacements_vanish_at_zero():
    fit = _fit(t_net(3, 4, seed=2, n_positions=4), 1)
    for k in (np.array([0.0]), np.array([0.0 + 0j])):
        assert not np.any(axial_tnet_flexion_displacements(fit.scales, fit.profile, fit.heights, k))


def test_catalogue_tnet_rounding():
    """Not in Table 1: a refined catalogue T-net and a perturbed one (the class_fits.py inputs)."""
    for seq in (t_net(3, 4, seed=2, n_positions=4), perturb(t_net(4, 6, seed=1, n_positions=4), 0.02, seed=4)):
        _check(_fit(seq, 1), 4, SMALL_NET_ROUNDING)


def test_catalogue_tnet_seed3_rounding():
    """`qmm catalog t_net --set seed=3`'s mesh (the new-user check), refined once."""
    _check(_fit(t_net(seed=3, n_positions=4), 1), 6, SMALL_NET_ROUNDING)


def test_row_16d_rounding():
    """Table 1's 16d (the refined planar strip): its T-net's profile takes 32 steps of 0.002 rad at radius
    ~210 in the axis frame; the positions are at the polish's goal (POLISH_EMAX_GOAL, 1e-13) before it."""
    import class_fits
    seq, rounds, ref, n = class_fits.table_rows({"16d"})["16d"]
    target = subdivided_reference(seq, rounds, ref)
    fit = fit_axial_tnet_grid(target.V, target.grid_shape)
    _check(fit, n, POLISH_EMAX_GOAL)
