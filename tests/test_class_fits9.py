"""The class fits on numeric.lockstep_lm (fits9): the trust-region variant, the helical and translational fits'
batched residuals, the T-net's orientations in one run, and scipy's rotations without the array-API dispatch.

- lockstep_least_squares(method="trust") solves its trust-region subproblems (the step inside the radius,
  ``(M + mu I) h = -g``), reaches scipy trf's minima, and a problem takes the same path alone or in a batch;
- the helical and translational fits' batched residuals are the formulas of helical_positions /
  translational_profiles (to rounding), a row in a batch has the bits of the row alone, and the fits end at
  the least-squares cost of the old searches (scipy's trf from every start, written out here) on grids they
  were not written around;
- the T-net's two orientations in one lockstep run give each orientation's own run bit for bit;
- rotation_from_vector of a stack is scipy Rotation's, bit for bit.
"""
import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from numeric import helical_refine as hr
from numeric import tnet_refine as tr
from numeric import translational_refine as trl
from numeric.catalog import perturb, t_net, translational_net, voss_net
from numeric.lockstep_lm import _trust_steps, lockstep_least_squares
from numeric.rigid_motion import rotation_from_vector
from qmm.pipelines.flexion import subdivided_reference

#: two methods' end points at the same least-squares minimum agree in cost to rounding (the cost is flat to
#: first order there; measured 1e-16 .. 5e-14 relative on the 14 inputs of benchmarks/class_fits.py)
COST_RTOL = 1e-10
#: a residual entry against the plain formula (rounding of a residual of size ~1)
RESIDUAL_ATOL = 1e-13


def _grid(seq, rounds=1):
    T = subdivided_reference(seq, rounds, 0)
    return hr.grid_target(T.V, T.grid_shape, "x")


def _exp_batch():
    t = np.linspace(0, 2, 25)
    rng = np.random.default_rng(4)
    data = np.stack([1.5 * np.exp(-0.7 * t) + 0.3, 0.8 * np.exp(0.4 * t) - 0.1, 2.0 * np.exp(-1.3 * t) + 0.05])
    data = data + 0.01 * rng.normal(size=data.shape)
    return lambda X, idx: X[:, :1] * np.exp(X[:, 1:2] * t[None]) + X[:, 2:3] - data[idx]


def test_trust_steps_solve_the_subproblem():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(6, 9, 4))
    M = np.einsum("smi,smj->sij", A, A)
    M[0] = np.outer(A[0, 0], A[0, 0])                             # singular
    w, Q = np.linalg.eigh(M)
    w = np.maximum(w, 0.0)
    g = rng.normal(size=(6, 4))
    radius = np.array([1e-3, 1e-2, 0.1, 1.0, 10.0, 1e3])
    h, mu, pred = _trust_steps(w, Q, g, radius)
    hn = np.linalg.norm(h, axis=1)
    assert np.all(hn <= radius * 1.01) and np.all(mu >= 0)
    for s in range(6):
        assert np.allclose((M[s] + mu[s] * np.eye(4)) @ h[s], -g[s], rtol=1e-9, atol=1e-12 * np.abs(g[s]).max())
        if mu[s] > 0:                                             # on the boundary
            assert abs(hn[s] - radius[s]) <= 0.01 * radius[s]
        assert pred[s] == pytest.approx(-(g[s] @ h[s] + 0.5 * h[s] @ M[s] @ h[s]), rel=1e-9)


def test_trust_lockstep_reaches_scipys_minima_and_is_batch_independent():
    batch = _exp_batch()
    x0 = np.array([[1.0, -0.5, 0.0], [1.0, 0.5, 0.0], [1.0, -1.0, 0.0], [0.5, 0.1, 1.0]])
    idx = np.array([0, 1, 2, 0])
    sol = lockstep_least_squares(lambda Z, r: batch(Z, idx[r]), x0, max_nfev=200, xtol=1e-15, ftol=1e-15,
                                 gtol=1e-15, secant=False, method="trust")
    assert np.all(sol.status > 0) and np.all(sol.nfev <= 200)
    for s in range(4):
        ref = least_squares(lambda z: batch(z[None], idx[s:s + 1])[0], x0[s], xtol=1e-15, ftol=1e-15, gtol=1e-15)
        assert sol.cost[s] == pytest.approx(ref.cost, rel=COST_RTOL)
        alone = lockstep_least_squares(lambda Z, r: batch(Z, idx[s + r]), x0[s:s + 1], max_nfev=200, xtol=1e-15,
                                       ftol=1e-15, gtol=1e-15, secant=False, method="trust")
        assert np.array_equal(alone.x[0], sol.x[s]) and alone.nfev[0] == sol.nfev[s]
    with pytest.raises(ValueError):
        lockstep_least_squares(lambda Z, r: batch(Z, idx[r]), x0, method="dogleg")


def test_rotation_from_vector_of_a_stack_is_scipys_bits():
    rng = np.random.default_rng(7)
    rv = rng.normal(size=(200, 3)) * rng.choice([1e-12, 1e-4, 1.0, 10.0], size=(200, 1))
    rv[:20, 2] = 0.0
    rv[20:25] = 0.0
    assert rotation_from_vector(rv).tobytes() == Rotation.from_rotvec(rv).as_matrix().tobytes()
    assert rotation_from_vector(rv[3]).tobytes() == Rotation.from_rotvec(rv[3]).as_matrix().tobytes()


def _helical_starts(T, G):
    return [hr._start(G, ax) for ax in np.linalg.svd(T - T.mean(0), full_matrices=False)[2]]


def test_helical_batched_residual_is_the_formula_and_batch_independent():
    rng = np.random.default_rng(2)
    m, n, T, G, diag = _grid(t_net(3, 4, seed=2, n_positions=3))
    starts = _helical_starts(T, G)
    R0s, o0s = np.stack([s[0] for s in starts]), np.stack([s[1] for s in starts])
    resid = hr._start_residuals(T, diag, R0s, o0s, (m, n))
    idx = rng.integers(0, 3, size=6)
    Z = np.stack([np.concatenate([np.zeros(4), starts[i][2]]) for i in idx]) + 0.05 * rng.normal(size=(6, 11))
    F = resid(Z, idx)
    for b in range(6):
        z = Z[b]
        R = R0s[idx[b]] @ Rotation.from_rotvec([z[0], z[1], 0.0]).as_matrix()
        o = o0s[idx[b]] + R[:, :2] @ z[2:4]
        ref = (hr.helical_positions(z[4], z[7], z[8], z[9], z[10], z[5], z[6], (m, n)) @ R.T + o - T) / diag
        assert np.max(np.abs(F[b] - ref.ravel())) < RESIDUAL_ATOL
        assert np.array_equal(resid(Z[b:b + 1], idx[b:b + 1])[0], F[b])


def _old_helical_cost(T, G, diag, m, n):
    """The pre-fits9 helical fit: scipy's trf from each start, one by one."""
    best = np.inf
    for R0, o0, x0 in _helical_starts(T, G):
        def single(z, R0=R0, o0=o0):
            R = R0 @ Rotation.from_rotvec([z[0], z[1], 0.0]).as_matrix()
            o = o0 + R[:, :2] @ z[2:4]
            return ((hr.helical_positions(z[4], z[7], z[8], z[9], z[10], z[5], z[6], (m, n)) @ R.T + o - T)
                    / diag).ravel()
        sol = least_squares(single, np.concatenate([np.zeros(4), x0]), max_nfev=hr.MAX_EVALUATIONS, xtol=1e-15,
                            ftol=1e-15, gtol=1e-15)
        best = min(best, sol.cost)
    return best


@pytest.mark.parametrize("seq", [voss_net(3, 3, seed=4, n_positions=3),
                                 perturb(t_net(3, 5, seed=6, n_positions=3), 0.02, seed=3)],
                         ids=["voss_net(3,3,seed=4)", "perturbed t_net(3,5,seed=6)"])
def test_helical_fit_ends_at_the_old_fits_cost(seq):
    m, n, T, G, diag = _grid(seq)
    fit = hr.fit_helical_lattice(T, (m, n))
    assert 0.5 * m * n * fit.rms ** 2 == pytest.approx(_old_helical_cost(T, G, diag, m, n), rel=COST_RTOL)


def test_translational_batched_residual_is_the_formula():
    rng = np.random.default_rng(3)
    m, n, T, G, diag = _grid(voss_net(3, 4, seed=5, n_positions=3))
    R0 = trl._initial_frame(G)
    resid = trl._start_residuals(G, diag, R0)
    Z = 0.5 * rng.normal(size=(5, 3))
    F = resid(Z, np.arange(5))
    for b in range(5):
        R = R0 @ Rotation.from_rotvec(Z[b]).as_matrix()
        ref = (trl._net(*trl.translational_profiles(G, R), R) - G) / diag
        assert np.max(np.abs(F[b] - ref.ravel())) < RESIDUAL_ATOL
        assert np.array_equal(resid(Z[b:b + 1], np.arange(1))[0], F[b])


@pytest.mark.parametrize("seq", [voss_net(3, 3, seed=4, n_positions=3), translational_net(3, 5, seed=6, n_positions=3),
                                 perturb(t_net(3, 5, seed=6, n_positions=3), 0.02, seed=3)],
                         ids=["voss_net(3,3,seed=4)", "translational_net(3,5,seed=6)", "perturbed t_net"])
def test_translational_fit_ends_at_the_old_fits_cost(seq):
    m, n, T, G, diag = _grid(seq)
    R0 = trl._initial_frame(G)
    best = np.inf
    for s in ([0, 0, 0], [trl.QUARTER, 0, 0], [0, trl.QUARTER, 0], [0, 0, trl.QUARTER]):
        def single(r):
            R = R0 @ Rotation.from_rotvec(r).as_matrix()
            return ((trl._net(*trl.translational_profiles(G, R), R) - G) / diag).ravel()
        best = min(best, least_squares(single, np.array(s, dtype=float), max_nfev=400).cost)
    fit = trl.fit_translational_net(T, (m, n))
    cost = 0.5 * m * n * fit.rms ** 2
    assert cost <= best * (1 + COST_RTOL) + 1e-28
    assert cost == pytest.approx(best, rel=1e-6, abs=1e-26)


def test_tnet_orientations_in_one_run_are_their_own_runs():
    for seq in (voss_net(3, 4, seed=7, n_positions=3), perturb(t_net(3, 4, seed=3, n_positions=3), 0.03, seed=2)):
        m, n, T, G, diag = _grid(seq)
        grids = (G, G.transpose(1, 0, 2))
        both = tr._search(grids, diag, tr.MAX_EVALUATIONS)
        for Gt, got in zip(grids, both):
            alone = tr._fit_oriented(Gt, diag, tr.MAX_EVALUATIONS)
            assert got[0] == alone[0] and got[3] == alone[3]
            assert got[1].tobytes() == alone[1].tobytes() and got[2].tobytes() == alone[2].tobytes()
