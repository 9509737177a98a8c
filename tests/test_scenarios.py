"""The scenarios of 3.1."""
import numpy as np
import pytest

from numeric import MeshError
from numeric.face_geometry import face_pairs
from numeric.scenarios import (flexion_derivatives, isometric_flexible_pair, make_flexible,
                               vertex_normals)

from conftest import miura_positions, random_skew_3x3


def _c_fl(V, D1, D2, F):
    p, _ = face_pairs(F)
    e, de = V[p[:, 0]] - V[p[:, 1]], D1[p[:, 0]] - D1[p[:, 1]]
    c1 = np.einsum("pk,pk->p", e, de)
    if D2 is None:
        return c1, None
    dde = D2[p[:, 0]] - D2[p[:, 1]]
    return c1, np.einsum("pk,pk->p", e, dde) + np.einsum("pk,pk->p", de, de)


def test_first_order_derivatives_of_a_flexible_mesh(miura, miura_sequence):
    r = flexion_derivatives(miura, order=1, fixed_face=0)
    c1, _ = _c_fl(miura.V, r.velocities, None, miura.F)
    s = np.mean(np.linalg.norm(miura.V[1] - miura.V[0]))
    assert np.abs(c1).max() < 1e-10 * s * s
    assert np.allclose(r.velocities[miura.F[0]], 0, atol=1e-10)          # (18)
    assert r.singular_values[0] < 1e-10


def test_first_order_is_the_exact_minimiser_for_a_rigid_mesh(skew_mesh):
    r = flexion_derivatives(skew_mesh, order=1)
    assert r.singular_values[0] > 1e-6         # a random skew mesh is infinitesimally rigid
    # no random perturbation of the solution lowers E_flex,1 (it is the global minimiser)
    from numeric.energies import Weights, e_flex
    from numeric.problem import Problem, VariableLayout
    from numeric.scenarios import mesh_scale
    s = mesh_scale(skew_mesh.V, skew_mesh.F)
    rng = np.random.default_rng(0)
    for _ in range(5):
        lay = VariableLayout()
        xi = lay.add("X", skew_mesh.V / s)
        di = lay.add("D1", r.velocities / s + 1e-3 * rng.normal(size=skew_mesh.V.shape))
        E = float(np.sum(Problem(lay, e_flex(skew_mesh.F, xi, di, None, 1, 0, Weights())).residuals(
            lay.initial()) ** 2))
        assert E > r.energy


def test_second_order_derivatives_of_a_skew_flexible_mesh():
    # a mesh made 2nd order flexible first, then its derivatives recomputed from scratch
    m = random_skew_3x3(0)
    mf = make_flexible(m, order=2)
    V = mf.positions[0]
    r = flexion_derivatives(V, m.F, order=2, init="first_order")
    assert r.lm.converged
    c1, c2 = _c_fl(V, r.velocities, r.accelerations, m.F)
    assert max(np.abs(c1).max(), np.abs(c2).max()) < 1e-8
    from numeric.scenarios import mesh_scale
    s = mesh_scale(V, m.F)
    assert np.mean(np.sum((r.velocities / s) ** 2, axis=1)) == pytest.approx(1, abs=1e-6)   # (17)
    assert np.allclose(r.accelerations[m.F[0]], 0, atol=1e-8)


def test_second_order_from_vertex_normals_lowers_the_energy():
    # the paper's initialisation; from it LM finds a (local) minimiser, reported honestly
    m = random_skew_3x3(0)
    V = make_flexible(m, order=2).positions[0]
    r = flexion_derivatives(V, m.F, order=2, init="normals")
    assert r.lm.cost < r.lm.initial_cost
    assert r.lm.converged == r.lm.termination.converged
    assert r.energy == pytest.approx(2 * r.lm.cost)


def test_make_flexible_reaches_second_order_flexibility_and_stays_close():
    m = random_skew_3x3(0)
    r = make_flexible(m, order=2)
    assert r.lm.converged and max(r.max_fl[0]) < 1e-10
    assert r.closeness[1] < 1e-6            # vertices glide along the reference (19)
    assert r.meta["shortest_pair"] > 0.1
    # and it was not flexible before: E_flex,1 of the input is clearly positive
    assert flexion_derivatives(m, order=1).energy > 1e-8


def test_isometric_flexible_pair():
    m = random_skew_3x3(0)
    mf = make_flexible(m, order=2)
    V0, D1 = mf.positions[0], mf.velocities[0]
    r = isometric_flexible_pair(V0, V0 + 0.5 * D1, m.F, order=2)
    # near such pairs LM converges linearly (singular solution set): it may stop at kmax
    assert r.isometry.emax < 1e-6
    assert max(max(f) for f in r.max_fl) < 1e-5
    assert r.meta["shortest_pair"] > 0.1                             # not degenerate
    assert np.abs(r.positions[1] - r.positions[0]).max() > 1e-1    # a different position


def test_vertex_normals_of_a_plane():
    V = miura_positions(1e-9)[0]
    n = vertex_normals(V, random_skew_3x3().F)
    assert np.allclose(np.abs(n[:, 2]), 1.0)


def test_bad_order_and_face_raise(skew_mesh):
    with pytest.raises(MeshError):
        flexion_derivatives(skew_mesh, order=3)
    with pytest.raises(MeshError):
        flexion_derivatives(skew_mesh, order=1, fixed_face=99)


def test_lsqr_batch_follows_scipy_lsqr():
    """The batched LSQR of the acceleration initialisation gives, mesh by mesh,
    what scipy's lsqr gives (same recurrences and stopping tests)."""
    import scipy.sparse.linalg as spla
    from numeric.energies import Weights
    from numeric.problem import Problem, VariableLayout
    from numeric.residuals import CFix, CFl2
    from numeric.scenarios import _first_order, _second_order_given_first, mesh_scale
    from numeric.starts import random_skew_grid
    Xs, D1s = [], []
    for seed in range(4):
        m = random_skew_grid(4, 4, seed=seed)
        X = m.V / mesh_scale(m.V, m.F)
        Xs.append(X)
        D1s.append(_first_order(X, m.F, 0, Weights())[0])
    B = _second_order_given_first(np.stack(Xs), np.stack(D1s), m.F, 0, Weights())
    for k in range(4):
        lay = VariableLayout()
        xi, d1 = lay.add("X", Xs[k]), lay.add("D1", D1s[k])
        d2 = lay.add("D2", np.zeros_like(Xs[k]))
        lay.fix("X")
        lay.fix("D1")
        prob = Problem(lay, [CFl2(m.F, xi, d1, d2), CFix(m.F[0], d2, 1.0, 2)])
        r, J = prob.evaluate(prob.x0)
        ref = spla.lsqr(J, -r, atol=1e-14, btol=1e-14, iter_lim=20 * J.shape[1])[0]
        assert np.linalg.norm(B[k].ravel() - ref) <= 1e-9 * np.linalg.norm(ref)
        single = _second_order_given_first(Xs[k], D1s[k], m.F, 0, Weights())
        assert np.allclose(single, B[k], rtol=0, atol=1e-9 * np.abs(ref).max())


def test_first_order_by_eigsh_matches_the_dense_svd():
    """initial_derivatives(dense_limit=0) (shift-invert eigsh of A^T A, what large meshes get) gives
    the dense SVD's D1 up to its sign, on a rigid skew mesh (a unique smallest singular vector)."""
    from numeric.scenarios import initial_derivatives, mesh_scale
    m = random_skew_3x3(3)
    V, F = m.V, m.F
    X = V / mesh_scale(V, F)
    D_dense, _ = initial_derivatives(X, F, 1)
    D_eig, _ = initial_derivatives(X, F, 1, dense_limit=0)
    s = np.sign(np.sum(D_dense * D_eig))
    assert np.allclose(D_eig * s, D_dense, atol=1e-6 * np.abs(D_dense).max())
