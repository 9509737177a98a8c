"""numeric.trust_region.trust_region_lsq against scipy.optimize.least_squares(method="trf") without bounds:
the same algorithm, so on problems that are not chaotic the same iterates to rounding (x, cost, nfev, njev,
status); the SVD fallback on an ill-conditioned normal matrix; the cap skips the last Jacobian."""
import numpy as np
import pytest
from scipy.optimize import least_squares

from numeric.trust_region import trust_region_lsq


def _problem(m=40, n=6, seed=0, cond=1.0):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((m, n)) @ np.diag(np.logspace(0, -np.log10(cond), n))
    t = rng.standard_normal(m)

    def fun(x):
        return M @ x + 0.3 * np.sin(M @ x) + 0.1 * (M @ x) ** 2 - t

    def jac(x):
        u = M @ x
        return (1 + 0.3 * np.cos(u) + 0.2 * u)[:, None] * M
    return fun, jac, 0.1 * rng.standard_normal(n)


@pytest.mark.parametrize("x_scale", [1.0, "jac"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_same_iterates_as_scipy_trf(x_scale, seed):
    fun, jac, x0 = _problem(seed=seed)
    ref = least_squares(fun, x0, jac=jac, method="trf", x_scale=x_scale)
    got = trust_region_lsq(fun, jac, x0, x_scale=x_scale)
    assert (got.nfev, got.njev, got.status) == (ref.nfev, ref.njev, ref.status)
    assert np.allclose(got.x, ref.x, rtol=0, atol=1e-9 * max(1.0, np.abs(ref.x).max()))
    assert abs(got.cost - ref.cost) <= 1e-10 * max(ref.cost, 1e-300) + 1e-18
    assert got.svd_iterations == 0


@pytest.mark.parametrize("cap", [2, 4, 6])
def test_capped_run_same_end_point_one_jacobian_less(cap):
    fun, jac, x0 = _problem(seed=4, m=60, n=10)
    x0 = x0 * 20                                         # far from the minimum: the cap binds
    ref = least_squares(fun, x0, jac=jac, method="trf", max_nfev=cap)
    got = trust_region_lsq(fun, jac, x0, max_nfev=cap)
    assert ref.status == got.status == 0 and got.nfev == ref.nfev == cap
    assert np.allclose(got.x, ref.x, rtol=0, atol=1e-9 * np.abs(ref.x).max())
    assert got.njev == ref.njev - 1                      # the last step accepted: its Jacobian not evaluated


def test_ill_conditioned_normal_matrix_falls_back_to_the_svd():
    fun, jac, x0 = _problem(seed=3, cond=1e7)           # cond(J) ~ 1e7: cond(J^T J) ~ 1e14
    ref = least_squares(fun, x0, jac=jac, method="trf", x_scale=1.0)
    got = trust_region_lsq(fun, jac, x0, x_scale=1.0)
    assert got.svd_iterations >= 1
    assert got.cost <= ref.cost * (1 + 1e-6) + 1e-15


def test_non_finite_start_is_refused():
    with pytest.raises(ValueError):
        trust_region_lsq(lambda x: np.array([np.nan, 1.0]), lambda x: np.ones((2, 1)), np.zeros(1))
