"""numeric.remesh.revolution_fit: the discrete surface of revolution nearest a grid mesh and its
exact flexion (the in-class step of the remeshing pipeline, paper 4.1, Fig. 7)."""
import numpy as np
import pytest

from numeric.catalog import t_net
from numeric.errors import MeshError
from numeric.metrics import isometry_metrics, planarity
from numeric.remesh.revolution_fit import fit_revolution_net


def _moved(X, seed):
    """X (nV, 3) under a random proper rigid motion."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    return X @ Q.T + rng.normal(size=3)


@pytest.mark.parametrize("transpose", [False, True])
def test_a_t_net_is_fitted_exactly_and_its_flexion_recovers_theta(transpose):
    """A catalogue T-net, rigidly moved (and with its grid transposed), is its own nearest net; the
    flexion to another position of the same T-net ends there (theta found by the search)."""
    s = t_net(4, 5, seed=3, n_positions=5)
    m, n = s.grid_shape
    P = np.stack([_moved(X, 7) for X in s.positions])
    if transpose:
        P = P.reshape(-1, m, n, 3).swapaxes(1, 2).reshape(P.shape[0], -1, 3)
        m, n = n, m
    fit = fit_revolution_net(P[1], (m, n))
    assert fit.distance < 1e-9 and fit.transposed == transpose
    seq, d_end, th1 = fit.flexion_to(P[4], 6)
    assert d_end < 1e-7
    assert np.sign(th1) == np.sign(fit.theta)
    assert np.allclose(seq.positions[0], fit.positions, atol=1e-12)
    assert isometry_metrics(seq.positions, seq.faces).emax < 1e-12
    assert max(planarity(X, seq.faces)[1] for X in seq.positions) < 1e-12


def test_velocities_are_the_derivative_of_the_positions():
    s = t_net(3, 4, seed=1, n_positions=3)
    fit = fit_revolution_net(_moved(s.positions[0], 2), s.grid_shape)
    seq, _, _ = fit.flexion_to(_moved(s.positions[2], 5), 401)
    P, Vd = seq.positions, seq.velocities
    fd = (P[2:] - P[:-2]) * (400 / 2)          # central differences, step 1/400: error O(1e-5) relative
    assert np.max(np.abs(fd - Vd[1:-1])) < 1e-4 * np.max(np.abs(Vd))


def test_a_mesh_far_from_any_surface_of_revolution_gets_a_large_distance():
    """A random bumpy grid: the fit reports its distance (not raised, not small)."""
    rng = np.random.default_rng(0)
    u, v = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    X = np.stack([u, v, 0.3 * np.sin(5 * u) * np.cos(4 * v) + 0.05 * rng.normal(size=u.shape)], -1).reshape(-1, 3)
    fit = fit_revolution_net(X, (6, 6))
    assert fit.distance > 1e-2


def test_too_small_a_grid_is_refused():
    with pytest.raises(MeshError, match="at least 3 x 3"):
        fit_revolution_net(np.zeros((4, 3)), (2, 2))


def test_fit_to_surfaces_moves_both_ends_onto_them():
    """Targets off a T-net by noise, the surfaces the T-net's own positions 0 and 4: the refined
    flexion lies nearer both than the vertex fit, and is still an exact flexion."""
    from numeric.metrics import closeness
    from numeric.remesh.revolution_fit import fit_to_surfaces
    s = t_net(4, 5, seed=2, n_positions=5)
    rng = np.random.default_rng(4)
    T0, T1 = (s.positions[k] + 0.01 * rng.normal(size=s.positions[k].shape) for k in (0, 4))
    surf = ((s.positions[0], s.faces), (s.positions[4], s.faces))
    fit = fit_revolution_net(T0, s.grid_shape)
    end = fit.end_nearest(T1)
    before = fit.flexion(3, end)
    f2, e2 = fit_to_surfaces(fit, end, (T0, T1), surf)
    after = f2.flexion(3, e2)
    for k, j in ((0, 0), (-1, 1)):
        c_before = closeness(before.positions[k], *surf[j])[1]
        c_after = closeness(after.positions[k], *surf[j])[1]
        assert c_after < 0.5 * c_before
    assert isometry_metrics(after.positions, after.faces).emax < 1e-12
