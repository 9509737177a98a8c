"""lmk7's fewer-calls-per-position changes to the LM solvers against the code they replaced
(issue 12 item 3): the same bits.

- numeric.sparse.multifrontal: the Woodbury step's per-arm products stacked over the arms of a
  chunk (``_ArmColumns``) and the G columns / hub rows of ``_forward`` at once, against the per-arm
  loop (kept for chunks whose arms have different columns of ``G``);
- numeric.sparse.blockarrow: the shift, the right-hand sides and the solution of all blocks at once
  (``_factor_blocks``), against the per-block loop of main f15ca04 written out below;
- benchmarks/lm_iteration.py ``--calls``: the phase counter counts the calls of each phase and
  restores what it wrapped.

10 LM iterations on the 12 systems of benchmarks/lm_iteration.py (joint / positions, N = 4 / 20,
16 / 49 / 169 vertices) gave the same x and cost history bit for bit as main f15ca04 (notes/lmk7.md).
"""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.linalg import blas, lapack

import numeric.sparse.multifrontal as mfmod
from numeric.lm import _CachedNormalEquations
from numeric.sparse import dense_rows, make_spd_solver

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import lm_iteration  # noqa: E402


def _normal_equations(n_vertices, problem="joint", n_positions=4, seed=0):
    prob, _ = lm_iteration.build(n_vertices, n_positions, problem)
    x = prob.x0 + 1e-4 * np.random.default_rng(seed).normal(size=prob.n_free)
    r, J = prob.evaluate(x)
    A, G, g = _CachedNormalEquations()(r, J, dense_rows(J))
    return prob, A, G, g


@pytest.mark.parametrize("rc", [1, 2, 3])
def test_stacked_arm_products_equal_the_per_arm_loop_bit_for_bit(rc):
    rng = np.random.default_rng(rc)
    g, m, k, kk = 7, 40, 1, 2
    r = g * rc + 2
    cols = [np.sort(c) for c in rng.permutation(r)[:g * rc].reshape(g, rc)]
    ca = mfmod._uniform_columns(cols)
    assert ca is not None and ca.shape == (g, rc)
    Uc = rng.normal(size=(g, m, k + rc))
    Ub = rng.normal(size=(g, m, kk + 1))[:, :, :kk]
    coef = rng.normal(size=(r, kk))
    stacked, loop = mfmod._ArmColumns(Uc, k, cols, ca), mfmod._ArmColumns(Uc, k, cols, None)
    C0 = np.eye(r) + rng.normal(size=(r, r))
    Cs, Cl = C0.copy(), C0.copy()
    stacked.add_gram(Cs)
    loop.add_gram(Cl)
    assert np.array_equal(Cs, Cl)
    R0 = rng.normal(size=(r, kk))
    Rs, Rl = R0.copy(), R0.copy()
    stacked.add_transposed_product(Rs, Ub)
    loop.add_transposed_product(Rl, Ub)
    assert np.array_equal(Rs, Rl)
    W0 = rng.normal(size=(g, m, kk))
    assert np.array_equal(stacked.subtract_product(W0.copy(), coef), loop.subtract_product(W0.copy(), coef))


def test_uniform_columns_only_for_equal_widths_and_distinct_columns():
    assert mfmod._uniform_columns([np.array([0]), np.array([1, 2])]) is None
    assert mfmod._uniform_columns([np.array([0, 1]), np.array([1, 2])]) is None
    assert mfmod._uniform_columns([np.zeros(0, np.int64), np.zeros(0, np.int64)]) is None
    assert np.array_equal(mfmod._uniform_columns([np.array([3]), np.array([1])]), [[3], [1]])


@pytest.mark.parametrize("n_positions", [4, 20])
def test_multifrontal_woodbury_step_stacked_equals_per_arm_loop(monkeypatch, n_positions):
    """The joint system at 49 vertices (one dense row of G per position): the step with the
    stacked arm products equals the step with the per-arm loop bit for bit."""
    prob, A, G, g = _normal_equations(49, "joint", n_positions)
    assert G is not None and G.shape[1] == n_positions
    mu = 1e-6 * float(A.diagonal().max())
    h_stacked = make_spd_solver("multifrontal", structure=prob.block_structure)(A, mu, -g, lowrank=G)
    monkeypatch.setattr(mfmod, "_uniform_columns", lambda cols: None)
    sol = make_spd_solver("multifrontal", structure=prob.block_structure)
    h_loop = sol(A, mu, -g, lowrank=G)
    assert all(ca is None for ca in sol._mf._garr)
    assert np.array_equal(h_stacked, h_loop)


def _blockarrow_f15ca04(sol, A, shift, b):
    """main f15ca04's block-arrow factor_solve after its analysis (the per-block loop), on the
    analysis of ``sol``."""
    m, hr = sol._m, sol._n_hub_rows
    m0 = int(m[0])
    buf = np.zeros(int(sol._boff[-1]))
    buf[sol._diag_pos] = A.data[sol._diag_sel]
    cbuf = np.zeros(int(sol._coff[-1]))
    cbuf[sol._cpl_pos] = A.data[sol._cpl_sel]
    h = np.empty_like(b)
    S = buf[:m0 * m0].reshape(m0, m0).T
    S[np.diag_indices(m0)] += shift
    rhs0 = b[sol._order[0]].copy()
    hc, factors, WTs, ys = sol._hub_cpl, [], [], []
    for k in range(1, len(m)):
        mk, hk = int(m[k]), int(hr[k])
        Bk = buf[sol._boff[k]:sol._boff[k + 1]].reshape(mk, mk).T
        Bk[np.diag_indices(mk)] += shift
        U = lapack.dpotrf(Bk, lower=0, clean=0, overwrite_a=1)[0]
        y = lapack.dtrtrs(U, b[sol._order[k]], lower=0, trans=1)[0]
        WT = None
        if hk:
            Ck_T = cbuf[sol._coff[k]:sol._coff[k + 1]].reshape(hk, hc.size).T
            WT = blas.dtrsm(1.0, np.asfortranarray(U[mk - hk:, mk - hk:]), Ck_T, side=1, lower=0, trans_a=0,
                            overwrite_b=1)
            WTs.append(WT)
            ys.append(y[mk - hk:])
        factors.append((U, y, WT))
    if WTs:
        WTall = np.hstack(WTs)
        S[np.ix_(hc, hc)] -= WTall @ WTall.T
        rhs0[hc] -= WTall @ np.concatenate(ys)
    U0 = lapack.dpotrf(S, lower=0, clean=0, overwrite_a=1)[0]
    h0 = lapack.dtrtrs(U0, lapack.dtrtrs(U0, rhs0, lower=0, trans=1)[0], lower=0, trans=0)[0]
    h[sol._order[0]] = h0
    for k, (U, y, WT) in zip(range(1, len(m)), factors):
        if WT is not None:
            y[int(m[k]) - int(hr[k]):] -= WT.T @ h0[hc]
        h[sol._order[k]] = lapack.dtrtrs(U, y, lower=0, trans=0)[0]
    return h


@pytest.mark.parametrize("problem,n_positions", [("joint", 4), ("joint", 20), ("positions", 20)])
def test_blockarrow_equals_the_per_block_loop_of_main(problem, n_positions):
    prob, A, G, g = _normal_equations(16, problem, n_positions)
    if G is not None:                       # the block-arrow adds G G^T to its dense blocks
        A = (A + G @ G.T).tocsr()
    for rel_mu in (1e-6, 1e-10):
        mu = rel_mu * float(A.diagonal().max())
        sol = make_spd_solver("blockarrow", structure=prob.block_structure)
        h = sol.factor_solve(A, mu, -g)
        assert np.array_equal(h, _blockarrow_f15ca04(sol, sp.csr_matrix(A), mu, -g))


class _Toy:
    def inner(self, n):
        t = 0
        for i in range(n):
            t += abs(i)
        return t

    def outer(self, n):
        return self.inner(n) + len("ab")


def test_phase_counter_counts_each_phase_and_restores():
    toy = _Toy()
    entries = {(_Toy, "outer"): "J^T J", (_Toy, "inner"): "evaluation"}
    counts = lm_iteration._count_calls(lambda: toy.outer(5), entries)
    # (calling a type, range, is no profiler event; a builtin function is)
    assert counts["evaluation"] == 1 + 5                # inner itself and 5 abs
    assert counts["J^T J"] == 1 + 1                     # outer itself and len
    assert counts["bookkeeping"] == 2                   # the lambda and sys.setprofile(None) itself
    original = _Toy.__dict__["outer"]
    ms = lm_iteration._time_phases(lambda: toy.outer(10 ** 5), entries)
    assert _Toy.__dict__["outer"] is original and "inner" in _Toy.__dict__
    assert ms["evaluation"] > 0 and ms["total"] >= ms["evaluation"]
