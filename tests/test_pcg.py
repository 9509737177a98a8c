"""numeric.sparse.pcg: inexact LM steps by block-Jacobi PCG on the normal equations."""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.lm import LMOptions, levenberg_marquardt, normal_equations
from numeric.sparse import NotPositiveDefinite, dense_rows, make_spd_solver
from numeric.sparse.pcg import BlockJacobiPCG, PCGOptions


def _sequence_problem(order=2, n_positions=4, seed=3, noise=0.05, size=4):
    """A sequence problem of 3.5 (E_iso against M_0 + E_flex,k, c_fl,norm (17)
    dense rows included) at a random point near a skew 3x3 grid."""
    from numeric.energies import Weights
    from numeric.flexion import _build
    from numeric.starts import random_skew_grid
    m = random_skew_grid(size, size, seed=seed)
    rng = np.random.default_rng(seed)
    P = m.V[None] + noise * rng.normal(size=(n_positions,) + m.V.shape)
    D1, D2 = rng.normal(size=P.shape), rng.normal(size=P.shape)
    _, prob = _build(P, m.F, reference=0, fixed=[], order=order, fixed_face=0, weights=Weights(),
                     handle_s=None, D1=D1, D2=D2)
    return prob


def _system(prob):
    r, J = prob.evaluate(prob.x0)
    d = dense_rows(J)
    A, G, g = normal_equations(r, J, d)
    M = (A + G @ G.T).toarray() if G is not None else A.toarray()
    return r, J, d, A, G, g, M


def test_pcg_solves_the_normal_equations_to_its_tolerance():
    """Run to a tight tolerance, PCG's step is the direct solver's (residual of
    (J^T J + mu I) h = -g at the tolerance, on the full-matrix call and on the
    matrix-free call that LM makes through normal_equations)."""
    prob = _sequence_problem()
    r, J, d, A, G, g, M = _system(prob)
    assert G is not None and G.shape[1] == 4       # one c_fl,norm row per position
    mu = 1e-6 * float(M.diagonal().max())
    h_ref = make_spd_solver("splu")(A, mu, -g, lowrank=G)
    opts = PCGOptions(rtol=1e-12, max_iterations=5000)
    s = BlockJacobiPCG(prob.block_structure, opts)
    h = s(A, mu, -g, lowrank=G)
    Mmu = M + mu * np.eye(M.shape[0])
    assert np.linalg.norm(Mmu @ h + g) <= 1e-11 * np.linalg.norm(g)
    assert s.stats.relative_residual <= 1e-12
    # matrix-free: the LM hook returns the diagonal blocks only, products go through J
    t = BlockJacobiPCG(prob.block_structure, opts)
    A_bd, G2, g2 = t.normal_equations(r, J, d)
    assert np.allclose(g2, g) and A_bd.nnz < A.nnz
    h2 = t(A_bd, mu, -g2, lowrank=G2)
    assert np.linalg.norm(Mmu @ h2 + g) <= 1e-11 * np.linalg.norm(g)
    ev = np.linalg.eigvalsh(Mmu)
    cond = ev[-1] / ev[0]
    assert np.linalg.norm(h2 - h_ref) <= 1e-11 * cond * np.linalg.norm(h_ref)


def test_truncated_step_keeps_lm_predicted_decrease_exact():
    """A truncated PCG step from 0 (double-precision preconditioner) satisfies
    h^T (J^T J + mu I) h = -h^T g, so the model decrease -g^T h - ||J h||^2 / 2
    that LM uses for an inexact step equals h^T (mu h - g) / 2 of the exact
    step's formula; with the single-precision preconditioner they agree to its
    rounding, and the model decrease is positive."""
    prob = _sequence_problem()
    r, J, d, A, G, g, M = _system(prob)
    mu = 1e-6 * float(M.diagonal().max())
    for precision, tol in (("double", 1e-10), ("single", 1e-4)):
        for k in (1, 2, 5):
            s = BlockJacobiPCG(prob.block_structure, PCGOptions(rtol=0.0, max_iterations=k,
                                                                precision=precision))
            A_bd, G2, g2 = s.normal_equations(r, J, d)
            h = s(A_bd, mu, -g2, lowrank=G2)
            assert s.stats.iterations == k and s.stats.relative_residual > 1e-8   # truly truncated
            lm_pred = 0.5 * float(h @ (mu * h - g))
            Jh = J @ h
            model = -float(g @ h) - 0.5 * float(Jh @ Jh)
            assert model > 0 and abs(lm_pred - model) <= tol * abs(model)


def test_lm_with_exact_pcg_follows_the_direct_iterates():
    """LM with PCG run to rounding takes the direct solver's steps: the same
    cost history (to 1e-6 relative), the same acceptances."""
    prob = _sequence_problem()
    a = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="pcg",
                                            pcg=PCGOptions(rtol=1e-13, max_iterations=5000)))
    b = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="splu"))
    assert a.linear_solver == "pcg" and a.linear_iterations > 0
    assert a.iterations == b.iterations and a.accepted == b.accepted
    assert np.allclose(a.cost_history, b.cost_history, rtol=1e-6, atol=0)


def test_lm_with_truncated_pcg_converges_on_a_flexible_sequence():
    """Default (truncated) PCG steps: LM still brings a perturbed flexible
    sequence back down (F falls by orders of magnitude; every accepted step
    lowers F, the acceptance test is Algorithm 3.16's)."""
    prob = _sequence_problem(noise=0.02, seed=5)
    res = levenberg_marquardt(prob, LMOptions(max_iterations=30, linear_solver="pcg"))
    ref = levenberg_marquardt(prob, LMOptions(max_iterations=30, linear_solver="splu"))
    assert res.linear_iterations > 0
    assert np.all(np.diff(res.cost_history) <= 0)
    assert res.cost <= 1e-3 * res.initial_cost
    assert ref.cost <= 1e-3 * ref.initial_cost


def test_pcg_refuses_indefinite_and_needs_a_partition():
    from numeric.sparse import BlockArrow
    st = BlockArrow((np.array([0]), np.array([1]), np.array([2])))
    A = sp.csr_matrix(np.diag([1.0, -2.0, 3.0]))
    with pytest.raises(NotPositiveDefinite):
        make_spd_solver("pcg", structure=st)(A, 0.0, np.ones(3))
    with pytest.raises(ValueError):
        make_spd_solver("pcg")


def test_inverted_pivot_solves_equal_the_factor_solves():
    """MultifrontalCholesky.solve_inverted (batched products with the inverted
    pivot blocks, the preconditioner's solves) solves the block-diagonal
    system like the factor's own substitutions (to rounding)."""
    from numeric.sparse import MultifrontalCholesky
    prob = _sequence_problem()
    r, J, d, A, G, g, M = _system(prob)
    s = BlockJacobiPCG(prob.block_structure)
    A_perm, _, _ = s.normal_equations(r, J, d)
    blocks = [np.arange(s._offsets[k], s._offsets[k + 1]) for k in range(len(prob.block_structure.blocks))]
    mu = 1e-3 * float(A_perm.diagonal().max())
    rng = np.random.default_rng(1)
    B = rng.normal(size=(A_perm.shape[0], 3))
    ref = MultifrontalCholesky(blocks)
    X_ref = ref(A_perm, mu, B)
    mf = MultifrontalCholesky(blocks)
    mf.factor(A_perm, mu)
    mf.invert_pivots(np.float64)
    X = mf.solve_inverted(B)
    Md = A_perm.toarray() + mu * np.eye(A_perm.shape[0])
    assert np.linalg.norm(Md @ X - B) <= 1e-10 * np.linalg.norm(B)
    assert np.allclose(X[:, 0], mf.solve_inverted(B[:, 0]))
    assert np.linalg.norm(X - X_ref) <= 1e-8 * np.linalg.norm(X_ref)
    # the default: single precision (a preconditioner), accurate to single precision
    mf.factor(A_perm, mu)
    mf.invert_pivots()
    X32 = mf.solve_inverted(B)
    assert X32.dtype == np.float64 and mf._chunks[0].L21[0].dtype == np.float32
    err = np.linalg.norm(X32 - X_ref) / np.linalg.norm(X_ref)
    assert 0 < err <= 1e-4


def test_auto_takes_pcg_only_for_a_large_hub():
    """The direct path stays where it wins: "auto" takes the inexact step only
    when the hub (position 0's coupled variables) has PCG_MIN_HUB of them."""
    from numeric.sparse import BlockArrow
    from numeric.sparse.linsolve import PCG_MIN_HUB, auto_backend
    big = 10 ** 12
    assert auto_backend(10 ** 4, 10 ** 6, available=big, hub=PCG_MIN_HUB) == "pcg"
    assert auto_backend(10 ** 4, 10 ** 6, available=big, hub=PCG_MIN_HUB - 1) == "multifrontal"
    prob = _sequence_problem()
    assert prob.block_structure.coupled[0] < PCG_MIN_HUB
    assert make_spd_solver("auto", structure=prob.block_structure).name in ("blockarrow", "multifrontal")
    b = [np.arange(PCG_MIN_HUB + 10), np.arange(PCG_MIN_HUB + 10, 2 * PCG_MIN_HUB + 20)]
    st = BlockArrow(tuple(b), coupled=(PCG_MIN_HUB, PCG_MIN_HUB))
    assert make_spd_solver("auto", structure=st).name == "pcg"
