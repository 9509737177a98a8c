"""numeric.lockstep_lm (many small least-squares problems in lockstep) and the T-net axis search on it.

- two_point_jacobians is numeric.fd_jacobian's (scipy's) two-point Jacobian, problem by problem, bit for bit;
- lockstep_least_squares reaches the minima scipy's least_squares (trf) reaches on the same problems, and
  keeps to max_nfev;
- the T-net fit's batched residual is the SVD formula of axial_profiles / _net (entries reordered), a row
  computed in a batch has the bits of the row alone, and the fit on it ends at the least-squares cost of
  the old search (scipy's trf from every start, one by one) to rounding on grids it was not written around.
"""
import numpy as np
import pytest
from scipy.optimize import least_squares

from numeric import tnet_refine as tr
from numeric.catalog import perturb, t_net, voss_net
from numeric.fd_jacobian import two_point_jacobian
from numeric.lockstep_lm import lockstep_least_squares, two_point_jacobians
from numeric.rigid_motion import rotation_from_vector
from qmm.pipelines.flexion import subdivided_reference

#: the least-squares minimum's cost is flat to first order: two methods' end points at the same minimum
#: agree in cost to rounding (measured: 1e-15 .. 1e-13 relative on Table 1's class rows, notes/tfit8.md)
COST_RTOL = 1e-10
#: a residual entry of the rank-1 formula against the SVD's (rounding of a 1e-1 .. 1 sized residual)
RESIDUAL_ATOL = 1e-12


def _exp_problems():
    """Three exponential-fit problems (a e^{b t} + c), a residual that batches row by row."""
    t = np.linspace(0, 2, 25)
    rng = np.random.default_rng(4)
    data = np.stack([1.5 * np.exp(-0.7 * t) + 0.3, 0.8 * np.exp(0.4 * t) - 0.1, 2.0 * np.exp(-1.3 * t) + 0.05])
    data = data + 0.01 * rng.normal(size=data.shape)

    def batch(X, idx):
        return X[:, :1] * np.exp(X[:, 1:2] * t[None]) + X[:, 2:3] - data[idx]
    return batch, data


def test_two_point_jacobians_are_scipys_per_problem():
    batch, _ = _exp_problems()
    rng = np.random.default_rng(5)
    X = rng.normal(size=(3, 3))
    X[1, 0] = 0.0                                          # scipy's sign(0) = +1 step
    idx = np.array([2, 0, 1])
    F0 = batch(X, idx)
    J = two_point_jacobians(batch, X, F0, idx)
    for s in range(3):
        ref = two_point_jacobian(lambda Z, s=s: batch(Z, np.full(len(Z), idx[s])), X[s], F0[s])
        assert np.array_equal(J[s], ref)


@pytest.mark.parametrize("secant", [True, False])
def test_lockstep_reaches_scipys_minima(secant):
    batch, _ = _exp_problems()
    x0 = np.array([[1.0, -0.5, 0.0], [1.0, 0.5, 0.0], [1.0, -1.0, 0.0], [0.5, 0.1, 1.0]])
    idx = np.array([0, 1, 2, 0])

    def per_problem(Z, rows):
        return batch(Z, idx[rows])
    sol = lockstep_least_squares(per_problem, x0, max_nfev=200, xtol=1e-15, ftol=1e-15, gtol=1e-15, secant=secant)
    assert np.all(sol.status > 0) and np.all(sol.nfev <= 200)
    for s in range(4):
        ref = least_squares(lambda z: batch(z[None], idx[s:s + 1])[0], x0[s], xtol=1e-15, ftol=1e-15, gtol=1e-15)
        assert sol.cost[s] == pytest.approx(ref.cost, rel=COST_RTOL)
        assert np.allclose(sol.x[s], ref.x, rtol=1e-6, atol=1e-8)
        assert np.array_equal(sol.fun[s], batch(sol.x[s:s + 1], idx[s:s + 1])[0])


def test_lockstep_keeps_to_max_nfev():
    batch, _ = _exp_problems()
    sol = lockstep_least_squares(lambda Z, r: batch(Z, r % 3), np.zeros((3, 3)), max_nfev=4,
                                 xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.all(sol.nfev <= 4) and np.all(sol.status == 0)


def _grid(seq, rounds=1):
    T = subdivided_reference(seq, rounds, 0)
    return tr.grid_target(T.V, T.grid_shape, "x")


def test_tnet_batched_residual_is_the_svd_formula_and_batch_independent():
    rng = np.random.default_rng(6)
    for seq in (voss_net(3, 3, n_positions=3), t_net(3, 5, seed=1, n_positions=3)):
        m, n, _, G, diag = _grid(seq)
        for Gt in (G, G.transpose(1, 0, 2)):
            starts = tr._starts(Gt)
            R0s, p0s = np.stack([R for R, _ in starts]), np.stack([p for _, p in starts])
            resid = tr._start_residuals(Gt, diag, R0s, p0s)
            Z = 0.05 * rng.normal(size=(6, 4)) * np.array([1, 1, diag, diag])
            idx = rng.integers(0, len(starts), size=6)
            F = resid(Z, idx)
            for b in range(6):
                R = R0s[idx[b]] @ rotation_from_vector(np.array([Z[b, 0], Z[b, 1], 0.0]))
                o = p0s[idx[b]] + R[:, :2] @ Z[b, 2:]
                ref = (tr._net(*tr.axial_profiles(Gt, R, o), R, o) - Gt) / diag         # (m, n, 3)
                got = F[b].reshape(3, *Gt.shape[:2]).transpose(1, 2, 0)
                assert np.max(np.abs(got - ref)) < RESIDUAL_ATOL
                assert np.array_equal(resid(Z[b:b + 1], idx[b:b + 1])[0], F[b])


def _old_search_cost(Gt, diag):
    """The pre-tfit8 axis search: scipy's trf from every start, one by one, on the SVD residual."""
    best = np.inf
    for R0, p0 in tr._starts(Gt):
        def single(z, R0=R0, p0=p0):
            R = R0 @ rotation_from_vector(np.array([z[0], z[1], 0.0]))
            o = p0 + R[:, :2] @ z[2:]
            return ((tr._net(*tr.axial_profiles(Gt, R, o), R, o) - Gt) / diag).ravel()
        sol = least_squares(single, np.zeros(4), max_nfev=tr.MAX_EVALUATIONS, x_scale=np.array([1, 1, diag, diag]),
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        best = min(best, sol.cost)
    return best


@pytest.mark.parametrize("seq", [voss_net(3, 4, seed=7, n_positions=3),
                                 perturb(t_net(3, 4, seed=3, n_positions=3), 0.03, seed=2)],
                         ids=["voss_net(3,4,seed=7)", "perturbed t_net(3,4,seed=3)"])
def test_tnet_search_ends_at_the_old_searchs_cost(seq):
    m, n, _, G, diag = _grid(seq)
    for Gt in (G, G.transpose(1, 0, 2)):
        cost, R, o, evals = tr._fit_oriented(Gt, diag, tr.MAX_EVALUATIONS)
        assert cost == pytest.approx(_old_search_cost(Gt, diag), rel=COST_RTOL)
        assert 0 < evals <= len(tr._starts(Gt)) * tr.MAX_EVALUATIONS


def test_tnet_fit_recovers_an_exact_tnet():
    a = t_net(4, 6, seed=5, n_positions=3)
    fit = tr.fit_axial_tnet_grid(a.positions[1], a.grid_shape)
    assert fit.distance < 1e-12
