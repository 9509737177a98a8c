"""kern6's changes to the LM solvers against the code they replaced (issue 12 item 3).

- the multifrontal's hub update ``- sum_i L21_i,H L21_i,H^T`` by one ``dsyrk`` over the arms of a
  chunk (was: one ``dsyrk`` per arm): the same factorisation to rounding;
- the block-arrow's Schur update ``S[hc, hc] -= W^T W`` by ``dsyrk`` on the upper triangle (was:
  the full product ``WT @ WT.T``): the same to rounding;
- the Woodbury columns of ``G`` per arm remembered per pattern: bit-identical.

The replaced code is kept here verbatim (the reference) and installed in place of the new one.
What "to rounding" means is measured: a step no farther from the reference's than 10 times the
distance of SuperLU's step (of the whole matrix) from it (or 1e-11 relative), and the residual of the
normal equations at the reference's level; 4 LM iterations with F within
1e-9 relative (the final F, x and max |c| of 10 iterations at 16 / 49 / 169 vertices: notes/kern6.md).
"""
import sys
from pathlib import Path
from typing import Dict

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import numeric.sparse.blockarrow as bamod
import numeric.sparse.multifrontal as mfmod
from numeric.lm import LMOptions, _CachedNormalEquations, levenberg_marquardt
from numeric.sparse import dense_rows, make_spd_solver
from numeric.sparse.multifrontal import _blas, _invert_front, _potrf

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import lm_iteration  # noqa: E402

STEP_RTOL = 1e-11       # relative difference of a step from the reference's
F_RTOL = 1e-9           # relative difference of LM's cost history after 4 iterations


def _factor_chunk_reference(ch, data, shift, HT, invert=None) -> None:
    """numeric.sparse.multifrontal._factor_chunk of main 0920b47 (one dsyrk per arm), verbatim."""
    an, g = ch.an, ch.g
    fronts = an.fronts
    pending: Dict[int, np.ndarray] = {}
    ch.L11, ch.L21 = [], []
    for t, fr in enumerate(fronts):
        p, b, na = fr.piv.size, fr.bnd.size, fr.na
        T11 = np.zeros((g, p, p))
        v = T11.reshape(g, -1)
        v[:, fr.d11] = data[ch.S11[t]]
        v[:, np.arange(p) * (p + 1)] += shift
        T21 = np.zeros((g, p, b))
        T21.reshape(g, -1)[:, fr.d21] = data[ch.S21[t]]
        T22 = np.zeros((g, na, b)) if na else None
        for c in fr.children:
            fronts[c].add.apply(pending.pop(c), T11, T21, T22)
        direct = na < b and fr.hub_add.covers(HT.shape[0])
        W = HT.T if direct else (np.zeros((b - na, b - na), order="F") if na < b else None)
        for i in range(g):
            _potrf(T11[i])
            if b:
                L21 = _blas.dtrsm(1.0, T11[i].T, T21[i].T, side=1, lower=1, trans_a=1, overwrite_b=1)
                if not np.may_share_memory(L21, T21):
                    T21[i].T[...] = L21
                L21 = T21[i].T
                if na:
                    U = _blas.dgemm(-1.0, L21, L21[:na], beta=1.0, c=T22[i].T, trans_b=1, overwrite_c=1)
                    if not np.may_share_memory(U, T22):
                        T22[i].T[...] = U
                if W is not None:
                    Wn = _blas.dsyrk(-1.0, L21[na:], beta=1.0, c=W, lower=1, overwrite_c=1)
                    if not np.may_share_memory(Wn, W):
                        W[...] = Wn
        if na and fr.parent >= 0:
            pending[t] = T22
        if W is not None and not direct:
            fr.hub_add.apply(W.T[None], None, None, HT[None])
        if invert is None:
            ch.L11.append(T11)
            ch.L21.append(T21)
        else:
            ch.Linv.append(_invert_front(T11, invert))
            ch.L21.append(T21.astype(invert))
            del T11, T21


def _schur_update_reference(S, hc, WT) -> None:
    """The block-arrow's Schur update of main 0920b47, verbatim."""
    S[np.ix_(hc, hc)] -= WT @ WT.T


def _system(n_vertices, problem="joint", n_positions=20, seed=0):
    prob, _ = lm_iteration.build(n_vertices, n_positions, problem)
    x = prob.x0 + 1e-4 * np.random.default_rng(seed).normal(size=prob.n_free)
    r, J = prob.evaluate(x)
    A, G, g = _CachedNormalEquations()(r, J, dense_rows(J))
    return prob, A, G, g


def _residual(A, G, mu, h, b):
    GG = 0.0 if G is None else G @ (G.T @ h)
    return np.linalg.norm(A @ h + mu * h + GG - b) / np.linalg.norm(b)


def _steps(monkeypatch, prob, A, G, g, solver, name, reference):
    out = []
    for ref in (False, True):
        with monkeypatch.context() as m:
            if ref:
                m.setattr(*reference)
            for rel_mu in (1e-6, 1e-10):
                mu = rel_mu * float(A.diagonal().max())
                sol = make_spd_solver(solver, structure=prob.block_structure)
                out.append((mu, sol(A, mu, -g, lowrank=G)))
                assert sol.name == name
    return out[:2], out[2:]


@pytest.mark.parametrize("n_vertices,problem,n_positions,solver,name,reference", [
    (49, "joint", 20, "multifrontal", "multifrontal", (mfmod, "_factor_chunk", _factor_chunk_reference)),
    (16, "positions", 4, "multifrontal", "multifrontal", (mfmod, "_factor_chunk", _factor_chunk_reference)),
    (49, "positions", 20, "blockarrow", "blockarrow", (bamod, "_schur_update", _schur_update_reference)),
    (16, "joint", 20, "blockarrow", "blockarrow", (bamod, "_schur_update", _schur_update_reference)),
])
def test_solver_steps_equal_the_reference_to_rounding(monkeypatch, n_vertices, problem, n_positions,
                                                      solver, name, reference):
    prob, A, G, g = _system(n_vertices, problem, n_positions)
    new, old = _steps(monkeypatch, prob, A, G, g, solver, name, reference)
    for (mu, h1), (_, h0) in zip(new, old):
        # an independent direct solver (SuperLU of the whole matrix) says how far rounding alone
        # moves the step of these normal equations (cond ~ 1e10 at the smaller shift)
        M = (A + mu * sp.identity(A.shape[0]) + (0 if G is None else G @ G.T)).tocsc()
        h_lu = spla.splu(M).solve(-g)
        spread = np.linalg.norm(h_lu - h0)
        assert np.linalg.norm(h1 - h0) <= max(10 * spread, STEP_RTOL * np.linalg.norm(h0)), \
            (np.linalg.norm(h1 - h0), spread)
        # the new step solves the normal equations as well as the reference (a direct Cholesky's level)
        r0, r1 = _residual(A, G, mu, h0, -g), _residual(A, G, mu, h1, -g)
        assert r1 <= max(10 * r0, 1e-13), (r0, r1)


def test_lm_iterates_equal_the_reference_to_rounding(monkeypatch):
    prob, _ = lm_iteration.build(49, 20, "joint")          # multifrontal with dense rows (Woodbury)
    opts = LMOptions(max_iterations=4, eps1=0.0, eps2=0.0)
    new = levenberg_marquardt(prob, opts)
    monkeypatch.setattr(mfmod, "_factor_chunk", _factor_chunk_reference)
    old = levenberg_marquardt(prob, opts)
    assert new.linear_solver == old.linear_solver == "multifrontal"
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
