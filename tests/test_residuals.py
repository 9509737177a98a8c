"""Every residual block's analytic Jacobian against central finite differences."""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.mesh import grid_faces
from numeric.problem import Problem, VariableLayout
from numeric.residuals import (CClose, CFix, CFl1, CFl2, CFlNorm, CHandle, CLen, CNorm,
                               CPlanar, CVol, closest_points)
from numeric.face_geometry import face_pairs

RNG = np.random.default_rng(7)
F = grid_faces(3, 4)          # 6 faces, 12 vertices
NV, NF, NB = 12, 6, 2


def _layout():
    lay = VariableLayout()
    idx = {}
    for name, n in [("X", NV), ("Y", NV), ("D1", NV), ("D2", NV), ("N", NF)]:
        idx[name] = np.stack([lay.add(f"{name}{b}", RNG.normal(size=(n, 3))) for b in range(NB)])
    return lay, idx


def _blocks(idx):
    X, Y, D1, D2, N = (idx[k] for k in ("X", "Y", "D1", "D2", "N"))
    refV = RNG.normal(size=(NV, 3))
    return [CLen(F, X, Y), CVol(F, X, Y), CFl1(F, X, D1), CFl2(F, X, D1, D2), CFlNorm(D1),
            CFix(F[2], D1), CFix(F[0], D2, order=2), CPlanar(F, X, N), CNorm(N),
            CHandle(0, 11, X, [1.5, 2.5]), CClose(X, refV, F)]


def _fd_jacobian(block, z, h=1e-6):
    J = np.zeros((block.n_residuals, z.size))
    for k in range(z.size):
        zp, zm = z.copy(), z.copy()
        zp[k] += h
        zm[k] -= h
        J[:, k] = (block.residuals(zp) - block.residuals(zm)) / (2 * h)
    return J


@pytest.mark.parametrize("k", range(11))
def test_block_jacobian_matches_finite_differences(k):
    lay, idx = _layout()
    block = _blocks(idx)[k]
    z = lay.initial()
    block.update(z)               # c_close: closest points held fixed, as within one LM iteration
    c, vals = block.evaluate(z, jacobian=True)
    assert c.shape == (block.n_residuals,)
    J = sp.coo_matrix((vals, (block.rows, block.cols)), shape=(block.n_residuals, z.size)).toarray()
    Jfd = _fd_jacobian(block, z)
    scale = max(1.0, np.abs(Jfd).max())
    assert np.abs(J - Jfd).max() <= 1e-7 * scale, block.name
    assert np.abs(Jfd).max() > 0


def test_problem_jacobian_drops_fixed_columns_and_weights():
    lay, idx = _layout()
    lay.fix("Y0")
    lay.fix("X1", rows=[0, 3])
    blocks = _blocks(idx)
    for b, w in zip(blocks, [1.0, 2.0, 0.5, 3.0, 1.0, 1.0, 1.0, 0.25, 1.0, 4.0, 0.01]):
        b.weight = w
    prob = Problem(lay, blocks)
    x = prob.x0
    prob.update(x)
    r, J = prob.evaluate(x)
    assert J.shape == (prob.n_residuals, prob.n_free)
    assert prob.n_free == lay.size - NV * 3 - 6
    Jfd = np.zeros(J.shape)
    for k in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[k] += 1e-6
        xm[k] -= 1e-6
        Jfd[:, k] = (prob.residuals(xp) - prob.residuals(xm)) / 2e-6
    assert np.abs(J.toarray() - Jfd).max() <= 1e-6 * max(1, np.abs(Jfd).max())
    E = prob.energies(x)
    assert np.isclose(sum(E.values()), r @ r)


def test_residuals_vanish_on_congruent_meshes():
    # a rigid motion of M: c_len and c_vol are zero; a reflection makes c_vol non-zero (Fig. 4)
    lay = VariableLayout()
    V = RNG.normal(size=(NV, 3))
    Q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    X = lay.add("X", V)
    Y = lay.add("Y", V @ Q.T + 1.0)
    Z = lay.add("Z", V * np.array([1, 1, -1]))
    z = lay.initial()
    assert np.abs(CLen(F, X, Y).residuals(z)).max() < 1e-12
    assert np.abs(CVol(F, X, Y).residuals(z)).max() < 1e-12
    assert np.abs(CLen(F, X, Z).residuals(z)).max() < 1e-12
    assert np.abs(CVol(F, X, Z).residuals(z)).min() > 1e-6


def test_face_pairs_are_the_six_pairs():
    pairs, face = face_pairs(np.array([[4, 5, 6, 7]]))
    assert sorted(map(tuple, np.sort(pairs, 1))) == [(4, 5), (4, 6), (4, 7), (5, 6), (5, 7), (6, 7)]
    assert (face == 0).all()


def test_closest_points_against_dense_sampling():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.3]], float)
    T = np.array([[0, 1, 2]])
    P = RNG.normal(size=(200, 3))
    foot, _ = closest_points(P, V, T)
    s, t = np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301))
    m = s + t <= 1
    S = V[0] + s[m, None] * (V[1] - V[0]) + t[m, None] * (V[2] - V[0])
    dmin = np.min(np.linalg.norm(P[:, None] - S[None], axis=2), axis=1)
    d = np.linalg.norm(P - foot, axis=1)
    assert np.all(d <= dmin + 1e-12)
    assert np.all(d >= dmin - 5e-3)


def test_closest_points_by_tree_equal_the_brute_force(monkeypatch):
    """Above TREE_PAIRS the candidates come from a KD-tree of the centroids: the same feet and
    triangles as the brute force, for points near, on and far from a curved mesh."""
    import numeric.residuals as R
    from numeric.mesh import grid_faces
    u, v = np.meshgrid(np.linspace(-1, 1, 25), np.linspace(-1, 1, 25), indexing="ij")
    V = np.stack([u, v, 0.5 * np.sin(2 * u) * np.cos(v)], -1).reshape(-1, 3)
    F = grid_faces(25, 25)
    tris = np.concatenate([F[:, [0, 1, 2]], F[:, [0, 2, 3]]])
    rng = np.random.default_rng(1)
    P = np.concatenate([V[rng.choice(len(V), 300)] + 0.03 * rng.normal(size=(300, 3)), V[:40],
                        3 * rng.normal(size=(20, 3))])
    assert P.shape[0] * tris.shape[0] > R.TREE_PAIRS
    f_tree, t_tree = R.closest_points(P, V, tris)
    monkeypatch.setattr(R, "TREE_PAIRS", 10 ** 18)
    f_brute, t_brute = R.closest_points(P, V, tris)
    assert np.array_equal(t_tree, t_brute) and np.array_equal(f_tree, f_brute)
