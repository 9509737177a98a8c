"""numeric.sparse.multifrontal and numeric.sparse.ordering: the sparse Cholesky of the LM normal equations.

The step of the multifrontal solver (sparse arms, dense hub, dense c_fl,norm rows by Woodbury) must be
the step of the same normal equations solved by SuperLU and by dense LAPACK, on problems of every kind
the solver meets: handle-driven flexion, interpolation, extrapolation (M_0 fixed), a refined round with
planar faces, the positions stage and the derivatives stage.
"""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import numeric.sparse.fronts as frmod
import numeric.sparse.multifrontal as mfmod
from numeric.energies import Weights
from numeric.face_geometry import face_normals
from numeric.flexion import _build
from numeric.sparse import NotPositiveDefinite, dense_rows, make_spd_solver
from numeric.lm import LMOptions, levenberg_marquardt, normal_equations
from numeric.sparse.multifrontal import MultifrontalCholesky, factor_statistics
from numeric.sparse.ordering import nested_dissection
from numeric.starts import random_skew_grid
from numeric.subdivision import catmull_clark

EPS = np.finfo(float).eps


def _problem(kind, seed=1, n_positions=3):
    """A sequence problem of the given kind at a random point near a 5x5 skew grid (36 vertices:
    the c_fl,norm rows have 108 entries, so numeric.sparse.linsolve.dense_rows picks them)."""
    m = random_skew_grid(5, 5, seed=seed)
    V, F = m.V, m.F
    if kind == "refine":                       # a subdivided 3x3 (49 vertices), faces kept planar
        c = random_skew_grid(3, 3, seed=seed)
        sub = catmull_clark(c.F, 16, (4, 4))
        V, F = sub.apply(c.V), np.asarray(sub.F)
    rng = np.random.default_rng(seed)
    P = V[None] + 0.05 * rng.normal(size=(n_positions,) + V.shape)
    D1, D2 = rng.normal(size=P.shape), rng.normal(size=P.shape)
    kw = dict(reference=0, fixed=[], order=2, fixed_face=0, weights=Weights(), handle_s=None, D1=D1, D2=D2)
    if kind == "handle":
        kw["handle_s"] = (0, V.shape[0] - 1, np.full(n_positions, 5.0))
        kw["reference"] = 1
    elif kind == "extrapolate":
        kw["fixed"] = [0]
    elif kind == "refine":
        kw["weights"] = Weights(pl=1.0, n1=1.0)
        kw["normals"] = face_normals(P, F)
    elif kind == "positions":
        kw.update(order=0, D1=None, D2=None)
    elif kind == "derivatives":
        kw["fix_positions"] = True
    _, prob = _build(P, F, **kw)
    return prob


KINDS = ["handle", "interpolate", "extrapolate", "refine", "positions", "derivatives"]


@pytest.mark.parametrize("kind", KINDS)
def test_step_equals_superlu_and_dense_solve(kind):
    """(A + G G^T + mu I) h = -g solved by the multifrontal solver agrees with SuperLU and dense
    LAPACK on A = J^T J: residual at rounding level (as small as theirs), difference within
    eps x cond, also at a damping far below the LM's initial one."""
    prob = _problem(kind)
    r, J = prob.evaluate(prob.x0)
    dense = dense_rows(J)
    if kind not in ("positions",):
        assert dense.size > 0                   # c_fl,norm rows are treated as low rank
    A_s, G, g = normal_equations(r, J, dense)
    A = (J.T @ J).tocsr()
    n = A.shape[0]
    Ad = A.toarray()
    mf = make_spd_solver("multifrontal", structure=prob.block_structure)
    assert mf.name == "multifrontal"
    for rel in (1e-6, 1e-12):
        mu = rel * A.diagonal().max()
        M = Ad + mu * np.eye(n)
        h = mf(A_s, mu, -g, lowrank=G)
        h_lu = spla.splu(sp.csc_matrix(M), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                         options={"SymmetricMode": True}).solve(-g)
        h_d = np.linalg.solve(M, -g)
        res = np.linalg.norm(M @ h + g) / np.linalg.norm(g)
        res_ref = max(np.linalg.norm(M @ x + g) / np.linalg.norm(g) for x in (h_lu, h_d))
        assert res <= max(10 * res_ref, 1e-13)
        cond = np.linalg.cond(M)
        assert np.linalg.norm(h - h_d) <= 100 * EPS * cond * np.linalg.norm(h_d)


def test_lm_runs_agree_with_superlu():
    """Whole LM runs with the multifrontal solver follow the iterates of SuperLU (to rounding)."""
    prob = _problem("interpolate", seed=2)
    a = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="multifrontal"))
    b = levenberg_marquardt(prob, LMOptions(max_iterations=8, linear_solver="splu"))
    assert a.linear_solver == "multifrontal" and a.iterations == b.iterations
    assert np.allclose(a.cost_history, b.cost_history, rtol=1e-6, atol=0)
    assert np.allclose(a.x, b.x, rtol=0, atol=1e-8 * np.abs(b.x).max())


def test_chunks_and_shared_analysis(monkeypatch):
    """Arms with the same sparsity share one analysis; factoring them in chunks of one arm or all
    at once gives the same solution."""
    prob = _problem("handle", n_positions=4)
    r, J = prob.evaluate(prob.x0)
    A_s, G, g = normal_equations(r, J, dense_rows(J))
    mu = 1e-6 * A_s.diagonal().max()
    big = MultifrontalCholesky(prob.block_structure.blocks)
    h_big = big(A_s, mu, -g, lowrank=G)
    st = factor_statistics(big)
    assert st["arms"] == 4 and st["groups"] == 2 and st["chunks"] == 2   # position 0's derivatives + 3 positions
    monkeypatch.setattr(mfmod, "CHUNK_BYTES", 1)
    small = MultifrontalCholesky(prob.block_structure.blocks)
    h_small = small(A_s, mu, -g, lowrank=G)
    assert factor_statistics(small)["chunks"] == 4
    assert np.allclose(h_small, h_big, rtol=0, atol=1e-10 * np.abs(h_big).max())


def test_scattered_extend_add_equals_contiguous_runs(monkeypatch):
    """Updates with many runs of destinations are added by fancy indexing instead of block runs
    (numeric.sparse.fronts.MAX_RUNS; large meshes, e.g. the 2401-vertex refine, take that path for
    the hub): with every update forced onto it the step is the same."""
    prob = _problem("refine", n_positions=3)
    r, J = prob.evaluate(prob.x0)
    A_s, G, g = normal_equations(r, J, dense_rows(J))
    mu = 1e-6 * A_s.diagonal().max()
    h_runs = MultifrontalCholesky(prob.block_structure.blocks)(A_s, mu, -g, lowrank=G)
    monkeypatch.setattr(frmod, "MAX_RUNS", 0)
    h_scat = MultifrontalCholesky(prob.block_structure.blocks)(A_s, mu, -g, lowrank=G)
    assert np.allclose(h_scat, h_runs, rtol=0, atol=1e-10 * np.abs(h_runs).max())


def test_single_arm_and_several_right_hand_sides():
    """Without a partition the whole matrix is one arm (no hub); several right-hand sides at once."""
    rng = np.random.default_rng(0)
    J = sp.random(400, 150, density=0.03, random_state=3, format="csr")
    A = (J.T @ J).tocsr()
    B = rng.normal(size=(150, 3))
    x = MultifrontalCholesky()(A, 1e-3, B)
    assert x.shape == (150, 3)
    assert np.linalg.norm(A @ x + 1e-3 * x - B) <= 1e-10 * np.linalg.norm(B)
    x1 = make_spd_solver("multifrontal")(A, 1e-3, B[:, 0])
    assert x1.shape == (150,) and np.allclose(x1, x[:, 0], atol=1e-12 * np.abs(x).max())


def test_hub_order_when_blocks_differ_in_size():
    """Block-arrow matrices whose blocks do not correspond (the hub order falls back to the first
    touch): random arms, random couplings to the hub, against a dense solve."""
    rng = np.random.default_rng(5)
    sizes = [30, 44, 44, 25]
    off = np.concatenate([[0], np.cumsum(sizes)])
    n = off[-1]
    blocks = [np.arange(off[k], off[k + 1]) for k in range(len(sizes))]
    hub = blocks[0][:12]
    rows, cols = [], []
    for k, b in enumerate(blocks):             # rows of block k touch block k (and the hub)
        R = sp.random(b.size, b.size, density=0.08, random_state=10 + k, format="coo")
        rows.append(b[R.row])
        cols.append(b[R.col])
        if k:
            C = sp.random(b.size, hub.size, density=0.1, random_state=20 + k, format="coo")
            rows.append(b[C.row])
            cols.append(hub[C.col])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    M = sp.coo_matrix((rng.normal(size=r.size), (r, c)), shape=(n, n)).tocsr()
    A = (M.T @ M).tocsr()                        # SPD + shift, block-arrow with the hub in block 0
    assert not np.any(A[blocks[1]][:, blocks[2]].toarray())
    b = rng.normal(size=n)
    x = MultifrontalCholesky(blocks)(A, 1e-2, b)
    xd = np.linalg.solve(A.toarray() + 1e-2 * np.eye(n), b)
    assert np.allclose(x, xd, rtol=0, atol=1e-9 * np.abs(xd).max())


def test_refuses_indefinite_and_non_arrow():
    blocks = (np.array([0]), np.array([1]), np.array([2]))
    A = sp.csr_matrix(np.diag([1.0, -2.0, 3.0]))
    with pytest.raises(NotPositiveDefinite):
        MultifrontalCholesky(blocks)(A, 0.0, np.ones(3))
    with pytest.raises(NotPositiveDefinite):
        make_spd_solver("multifrontal")(A, 0.0, np.ones(3))
    B = sp.csr_matrix(np.array([[2.0, 0, 0], [0, 2.0, 1.0], [0, 1.0, 2.0]]))   # couples blocks 1 and 2
    with pytest.raises(ValueError):
        MultifrontalCholesky(blocks)(B, 0.0, np.ones(3))


def test_nested_dissection_covers_every_node_once():
    """Supernodes partition the nodes, every supernode comes after its children, and a separator
    separates: no edge joins two different children's subtrees."""
    c = random_skew_grid(7, 9, seed=0)
    n = c.V.shape[0]
    F = c.F
    r = np.repeat(F, 4, axis=1).ravel()
    cc = np.tile(F, (1, 4)).ravel()
    G = sp.coo_matrix((np.ones(r.size), (r, cc)), shape=(n + 5, n + 5)).tocsr()   # + 5 isolated nodes
    tree = nested_dissection(G, leaf_weight=8)
    allnodes = np.sort(tree.order)
    assert np.array_equal(allnodes, np.arange(n + 5))
    assert all(p == -1 or p > t for t, p in enumerate(tree.parent))
    owner = np.empty(n + 5, dtype=np.int64)
    for t, sn in enumerate(tree.supernodes):
        owner[sn] = t
    anc = []                                    # ancestors (inclusive) of every supernode
    for t, p in enumerate(tree.parent):
        a = {t}
        while p >= 0:
            a.add(int(p))
            p = tree.parent[p]
        anc.append(a)
    Gc = G.tocoo()
    for i, j in zip(owner[Gc.row], owner[Gc.col]):   # an edge joins a supernode and one of its ancestors
        assert i in anc[j] or j in anc[i]
    assert max(len(s) for s in tree.supernodes) < n // 2


def test_dense_rows_are_the_normalisation_rows():
    prob = _problem("interpolate")
    _, J = prob.evaluate(prob.x0)
    d = dense_rows(J)
    names = np.concatenate([[b.name] * b.n_residuals for b in prob.blocks])
    assert d.size == 3 and set(names[d]) == {"c_fl,norm"}
