"""kern6's changes to the LM solvers against the code they replaced (issue 12 item 3).

- ``"auto"`` takes the multifrontal instead of the block-arrow for blocks coupled to the hub
  throughout (the positions stage, order 0) from BLOCKARROW_MAX_COUPLED coupled variables on: the
  same steps to rounding (another Cholesky of the same matrix);
- the Woodbury columns of ``G`` per arm remembered per pattern: bit-identical.

What "to rounding" means is measured: a step no farther from the old solver's than 10 times the
distance of SuperLU's step (of the whole matrix) from it (or 1e-11 relative), the residual of the
normal equations at the old solver's level; 4 LM iterations with F within 1e-9 relative, x within
1e-10 (10 iterations at 16 / 49 / 169 vertices: notes/kern6.md).
"""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import numeric.sparse.multifrontal as mfmod
from numeric.lm import LMOptions, _CachedNormalEquations, levenberg_marquardt
from numeric.sparse import dense_rows, make_spd_solver

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import lm_iteration  # noqa: E402

STEP_RTOL = 1e-11       # relative difference of a step from the reference's
F_RTOL = 1e-9           # relative difference of LM's cost history after 4 iterations


def _system(n_vertices, problem="joint", n_positions=20, seed=0):
    prob, _ = lm_iteration.build(n_vertices, n_positions, problem)
    x = prob.x0 + 1e-4 * np.random.default_rng(seed).normal(size=prob.n_free)
    r, J = prob.evaluate(x)
    A, G, g = _CachedNormalEquations()(r, J, dense_rows(J))
    return prob, A, G, g


def _residual(A, G, mu, h, b):
    GG = 0.0 if G is None else G @ (G.T @ h)
    return np.linalg.norm(A @ h + mu * h + GG - b) / np.linalg.norm(b)


@pytest.mark.parametrize("n_vertices,n_positions", [(49, 20), (49, 4), (16, 20)])
def test_positions_stage_steps_of_the_new_choice_equal_the_old_to_rounding(n_vertices, n_positions):
    """The positions stage's step by the multifrontal (the new choice of "auto") against the
    block-arrow's (the old): no farther apart than 10x SuperLU's step (of the whole matrix) is from
    the block-arrow's, or 1e-11 relative; the residual of the normal equations at the block-arrow's level."""
    prob, A, G, g = _system(n_vertices, "positions", n_positions)
    assert G is None and make_spd_solver("auto", structure=prob.block_structure).name == "multifrontal"
    for rel_mu in (1e-6, 1e-10):
        mu = rel_mu * float(A.diagonal().max())
        h0 = make_spd_solver("blockarrow", structure=prob.block_structure)(A, mu, -g)
        h1 = make_spd_solver("auto", structure=prob.block_structure)(A, mu, -g)
        h_lu = spla.splu((A + mu * sp.identity(A.shape[0])).tocsc()).solve(-g)
        spread = np.linalg.norm(h_lu - h0)
        assert np.linalg.norm(h1 - h0) <= max(10 * spread, STEP_RTOL * np.linalg.norm(h0)), \
            (np.linalg.norm(h1 - h0), spread)
        r0, r1 = _residual(A, G, mu, h0, -g), _residual(A, G, mu, h1, -g)
        assert r1 <= max(10 * r0, 1e-13), (r0, r1)


def test_positions_stage_lm_iterates_of_the_new_choice_equal_the_old_to_rounding():
    prob, _ = lm_iteration.build(49, 20, "positions")
    new = levenberg_marquardt(prob, LMOptions(max_iterations=4, eps1=0.0, eps2=0.0))
    old = levenberg_marquardt(prob, LMOptions(max_iterations=4, eps1=0.0, eps2=0.0, linear_solver="blockarrow"))
    assert new.linear_solver == "multifrontal" and old.linear_solver == "blockarrow"
    assert new.accepted == old.accepted
    assert np.all(np.abs(new.cost_history - old.cost_history) <= F_RTOL * np.abs(old.cost_history))
    assert np.max(np.abs(new.x - old.x)) <= 1e-10 * np.max(np.abs(old.x))


def test_woodbury_columns_remembered_per_pattern_change_nothing():
    prob, A, G, g = _system(49)
    assert G is not None and G.shape[1] == 20
    mu = 1e-6 * float(A.diagonal().max())
    sol = mfmod.MultifrontalCholesky(prob.block_structure.blocks)
    h1 = sol(A, mu, -g, lowrank=G)
    cols = sol._gcols
    h2 = sol(A, mu, -g, lowrank=G)                 # the remembered columns
    assert sol._gcols is cols
    sol._gkey = None                               # computed afresh
    h3 = sol(A, mu, -g, lowrank=G)
    assert sol._gcols is not cols
    assert np.array_equal(h1, h2) and np.array_equal(h2, h3)
    # another pattern of G (one column fewer): recomputed, and the step is that of a fresh solver
    G2 = G[:, 1:]
    h4 = sol(A, mu, -g, lowrank=G2)
    h5 = mfmod.MultifrontalCholesky(prob.block_structure.blocks)(A, mu, -g, lowrank=G2)
    assert np.array_equal(h4, h5)


def test_auto_takes_the_multifrontal_for_blocks_coupled_throughout():
    """The positions stage (order 0: every variable of a block is coupled to the hub) goes to the
    multifrontal from 512 coupled variables on; the joint problem at 16 vertices stays block-arrow."""
    from numeric.sparse.linsolve import BLOCKARROW_MAX_COUPLED, auto_backend
    big = 10 ** 12
    assert auto_backend(147, 1000, available=big) == "blockarrow"            # callers without coupling
    assert auto_backend(147, 1000, available=big, coupled=(147,) * 4, sizes=(147,) * 4) == "multifrontal"
    assert auto_backend(48, 1000, available=big, coupled=(48,) * 4, sizes=(48,) * 4) == "blockarrow"
    assert auto_backend(144, 1000, available=big, coupled=(48,) * 20, sizes=(144,) * 20) == "blockarrow"
    n = BLOCKARROW_MAX_COUPLED // 64
    assert auto_backend(64, 1000, available=big, coupled=(64,) * n, sizes=(64,) * n) == "multifrontal"
    assert auto_backend(64, 1000, available=big, coupled=(64,) * (n - 1), sizes=(64,) * (n - 1)) == "blockarrow"
    for problem, n_vertices, n_positions, name in [("positions", 49, 20, "multifrontal"),
                                                   ("positions", 49, 4, "multifrontal"),
                                                   ("positions", 16, 4, "blockarrow"),
                                                   ("joint", 16, 20, "blockarrow"),
                                                   ("joint", 16, 4, "blockarrow")]:
        prob, _ = lm_iteration.build(n_vertices, n_positions, problem)
        assert make_spd_solver("auto", structure=prob.block_structure).name == name
