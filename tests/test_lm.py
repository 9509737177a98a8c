"""Levenberg-Marquardt (Madsen et al. 2004, Algorithm 3.16) and the SPD solvers."""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.sparse import NotPositiveDefinite, available_solvers, make_spd_solver
from numeric.lm import LMOptions, Termination, levenberg_marquardt
from numeric.problem import Problem, VariableLayout
from numeric.residuals import ResidualBlock


class Rosenbrock(ResidualBlock):
    """r = (10 (y - x^2), 1 - x) on the first two entries of a 3-vector group."""
    name = "rosenbrock"

    def __init__(self, idx):
        self.weight = 1.0
        self.idx = idx[0]
        self.n_residuals = 2
        self.rows = np.array([0, 0, 1])
        self.cols = np.array([self.idx[0], self.idx[1], self.idx[0]])

    def evaluate(self, z, jacobian=False):
        x, y = z[self.idx[0]], z[self.idx[1]]
        c = np.array([10 * (y - x * x), 1 - x])
        return c, (np.array([-20 * x, 10.0, -1.0]) if jacobian else None)


def _rosenbrock_problem(start=(-1.2, 1.0)):
    lay = VariableLayout()
    idx = lay.add("p", [[start[0], start[1], 0.0]])
    lay.add("q", [[5.0, 6.0, 7.0]])
    lay.fix("q")
    return Problem(lay, [Rosenbrock(idx)])   # the third entry of p is free but unused


def test_lm_solves_rosenbrock():
    prob = _rosenbrock_problem()
    res = levenberg_marquardt(prob, LMOptions(linear_solver="splu"))
    assert res.converged and res.termination in (Termination.GRADIENT, Termination.STEP)
    assert np.allclose(res.x[:2], [1.0, 1.0], atol=1e-8) and res.x.size == 3
    assert np.array_equal(res.z[3:], [5.0, 6.0, 7.0])
    assert res.cost < 1e-20 and res.initial_cost == pytest.approx(0.5 * (4.4 ** 2 + 2.2 ** 2))
    assert len(res.cost_history) == res.iterations + 1
    assert np.all(np.diff(res.cost_history) <= 0)      # F never increases (rejected steps keep x)
    assert "rosenbrock" in res.full_report()


def test_lm_reports_iteration_limit_as_failure():
    res = levenberg_marquardt(_rosenbrock_problem(), LMOptions(max_iterations=3))
    assert res.termination is Termination.MAX_ITERATIONS
    assert not res.converged and res.iterations == 3
    assert res.cost > 1e-3


def test_lm_damping_follows_algorithm_3_16():
    prob = _rosenbrock_problem()
    trace = []
    levenberg_marquardt(prob, LMOptions(linear_solver="dense", max_iterations=30), trace=trace)
    J = prob.jacobian(prob.x0)
    mu0 = 1e-6 * (J.T @ J).diagonal().max()
    assert trace[0][2] == pytest.approx(mu0)
    for (k, F, mu, rho), nxt in zip(trace, trace[1:]):
        if rho > 0:
            assert nxt[2] == pytest.approx(mu * max(1 / 3, 1 - (2 * rho - 1) ** 3))
        else:
            assert nxt[2] > mu         # mu *= nu (nu doubles on repeated failure)


def test_lm_goal_stops_early():
    res = levenberg_marquardt(_rosenbrock_problem(), goal=lambda x: abs(x[0] - 1) < 1e-2)
    assert res.termination is Termination.GOAL and abs(res.x[0] - 1) < 1e-2


@pytest.mark.parametrize("name", available_solvers())
def test_spd_solvers_agree(name):
    rng = np.random.default_rng(0)
    J = sp.random(300, 120, density=0.05, random_state=1, format="csr")
    A = (J.T @ J).tocsr()
    b = rng.normal(size=120)
    s = make_spd_solver(name)
    for shift in (1e-3, 1.0):       # the same pattern twice (symbolic analysis reused)
        x = s(A, shift, b)
        assert np.linalg.norm(A @ x + shift * x - b) <= 1e-9 * np.linalg.norm(b)


@pytest.mark.parametrize("name", [n for n in available_solvers() if n in ("splu", "dense", "cholmod", "pardiso")])
def test_spd_solvers_refuse_indefinite(name):
    A = sp.csr_matrix(np.diag([1.0, -2.0, 3.0]))
    with pytest.raises(NotPositiveDefinite):
        make_spd_solver(name)(A, 0.0, np.ones(3))


def _sequence_problem(order, fixed_base=False, n_positions=6, seed=3):
    """A sequence problem of 3.5 (E_iso against M_0 + E_flex,k) at a random point."""
    from numeric.energies import Weights
    from numeric.flexion import _build
    from numeric.starts import random_skew_grid
    m = random_skew_grid(3, 3, seed=seed)
    rng = np.random.default_rng(seed)
    P = m.V[None] + 0.05 * rng.normal(size=(n_positions,) + m.V.shape)
    D1, D2 = rng.normal(size=P.shape), rng.normal(size=P.shape)
    _, prob = _build(P, m.F, reference=1, fixed=[1] if fixed_base else [], order=order, fixed_face=0,
                     weights=Weights(), handle_s=(0, 15, np.full(n_positions, 3.0)), D1=D1, D2=D2)
    return prob


@pytest.mark.parametrize("order,fixed_base", [(0, False), (1, False), (2, False), (2, True)])
def test_blockarrow_step_equals_sparse_solve(order, fixed_base):
    """The block-arrow solver solves the same normal equations as the sparse
    Cholesky: the LM step agrees to rounding (residual of (A + mu I) h = -g at
    rounding level, and the steps agree relative to the conditioning)."""
    prob = _sequence_problem(order, fixed_base)
    assert prob.block_structure is not None
    r, J = prob.evaluate(prob.x0)
    A = (J.T @ J).tocsr()
    g = J.T @ r
    fast = make_spd_solver("blockarrow", structure=prob.block_structure)
    ref = make_spd_solver("splu")
    for mu in (1e-6 * A.diagonal().max(), 1e-2 * A.diagonal().max()):
        h = fast(A, mu, -g)
        h_ref = ref(A, mu, -g)
        res = np.linalg.norm(A @ h + mu * h + g) / np.linalg.norm(g)
        res_ref = np.linalg.norm(A @ h_ref + mu * h_ref + g) / np.linalg.norm(g)
        assert res <= max(10 * res_ref, 1e-13)
        cond = np.linalg.cond(A.toarray() + mu * np.eye(A.shape[0]))
        assert np.linalg.norm(h - h_ref) <= 100 * np.finfo(float).eps * cond * np.linalg.norm(h_ref)
    assert make_spd_solver("auto", structure=prob.block_structure).name == "blockarrow"


def test_blockarrow_refuses_indefinite_and_non_arrow():
    from numeric.sparse import BlockArrow
    st = BlockArrow((np.array([0]), np.array([1]), np.array([2])))
    A = sp.csr_matrix(np.diag([1.0, -2.0, 3.0]))
    with pytest.raises(NotPositiveDefinite):
        make_spd_solver("blockarrow", structure=st)(A, 0.0, np.ones(3))
    B = sp.csr_matrix(np.array([[2.0, 0, 0], [0, 2.0, 1.0], [0, 1.0, 2.0]]))   # couples blocks 1 and 2
    with pytest.raises(ValueError):
        make_spd_solver("blockarrow", structure=st)(B, 0.0, np.ones(3))


def test_lm_blockarrow_matches_sparse_run():
    """Whole LM runs with the two solvers follow the same iterates (to rounding)."""
    prob = _sequence_problem(2)
    a = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="blockarrow"))
    b = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="splu"))
    assert a.linear_solver == "blockarrow" and a.iterations == b.iterations
    assert np.allclose(a.cost_history, b.cost_history, rtol=1e-6, atol=0)


def test_block_structure_counts_hub_coupled_variables():
    """The partition of a sequence problem knows which variables E_iso couples
    (the positions X_k): the dense-memory estimate uses it."""
    prob = _sequence_problem(2)
    st = prob.block_structure
    assert [b.size for b in st.blocks] == [144] * 6 and st.coupled == (48,) * 6
    assert st.dense_bytes() == 8 * (6 * 144 ** 2 + 5 * 48 * 48)


def test_lm_rejects_steps_outside_the_admissible_set():
    """A trial point outside the caller's admissible set counts as a rejected step."""
    seen = []

    def ok(x):
        seen.append(x[0])
        return x[0] <= 0.5
    res = levenberg_marquardt(_rosenbrock_problem(), LMOptions(max_iterations=60), admissible=ok)
    assert res.x[0] <= 0.5 and res.cost > 1e-3          # the minimum (1, 1) is not admissible
    assert any(v > 0.5 for v in seen)                   # such steps were tried and refused
    free = levenberg_marquardt(_rosenbrock_problem(), LMOptions(max_iterations=60))
    assert free.cost < 1e-20


def test_lm_stall_test_stops_without_claiming_convergence():
    res = levenberg_marquardt(_rosenbrock_problem(), LMOptions(max_iterations=200, stall_iterations=3,
                                                             stall_decrease=0.9),
                              admissible=lambda x: x[0] <= 0.5)
    assert res.termination is Termination.STALLED and not res.converged
    h = res.cost_history
    assert h[-1] > 0.1 * h[-4]


def test_lm_fast_damping_decrease():
    """fast_decrease: mu /= 3 after an accepted step with rho >= 1/2, Nielsen's rule otherwise."""
    trace = []
    levenberg_marquardt(_rosenbrock_problem(), LMOptions(linear_solver="dense", max_iterations=30,
                                                         fast_decrease=True), trace=trace)
    seen_fast = False
    for (k, F, mu, rho), nxt in zip(trace, trace[1:]):
        if rho >= 0.5:
            assert nxt[2] == pytest.approx(mu / 3)
            seen_fast = True
        elif rho > 0:
            assert nxt[2] == pytest.approx(mu * max(1 / 3, 1 - (2 * rho - 1) ** 3))
    assert seen_fast
