"""Time-discrete flexions of 3.5 and the end-to-end claims of issue 3 item 7."""
import numpy as np
import pytest

from numeric import MeshError, MeshSequence, QuadMesh
from numeric.flexion import (MIN_MOTION, default_handle, extrapolate, handle_distances,
                             handle_flexion, interpolate)
from numeric.metrics import isometry_metrics, rigid_deviation
from numeric.starts import random_skew_grid, second_position


def _check_isometric(res, tol=1e-6):
    P, F = res.sequence.positions, res.sequence.faces
    m = isometry_metrics(P, F, reference=res.reference)     # recomputed, not trusted
    assert m.emax <= tol and m.emax == pytest.approx(res.metrics.emax)
    assert rigid_deviation(P, res.reference).max() >= MIN_MOTION


def test_7a_interpolation_of_a_random_skew_3x3():
    """Random 3x3 skew mesh -> 2nd order flexible (3.1) -> extrapolated second position
    optimised for isometry (3.5.1) -> interpolation (3.5.3): N = 20, E_max <= 1e-6."""
    M, Mp, info = second_position(random_skew_grid(3, 3, seed=4), t=0.6)
    mid = isometry_metrics(np.stack([M.V, 0.5 * (M.V + Mp.V)]), M.F).emax
    assert mid > 1e-3                               # the straight path M -> M' is far from isometric
    res = interpolate(M, Mp, n_positions=20)
    assert res.success, res.summary()
    assert res.sequence.n_positions == 20 and res.sequence.n_vertices == 16
    _check_isometric(res)
    assert res.motion.max() > 1e-2                   # a real motion, not a wobble
    assert res.sequence.velocities.shape == (20, 16, 3)


def test_7b_handle_driven_flexion_of_miura(miura):
    res = handle_flexion(miura, n_positions=20, rel_range=0.05)
    assert res.success, res.summary()
    _check_isometric(res)
    i, j = res.meta["handle"]
    d = np.linalg.norm(res.sequence.positions[:, i] - res.sequence.positions[:, j], axis=1)
    assert np.allclose(d, res.meta["distances"], rtol=1e-6)
    assert d.max() / d.min() > 1.09                 # the swept +-5 %
    assert res.sequence.accelerations.shape == (20, 16, 3)


def test_7b_handle_keeps_the_given_mesh_by_default(miura):
    # issue 9 item 1: the given mesh is the one that flexes (M_0 held exactly)
    res = handle_flexion(miura, n_positions=8, rel_range=0.05)
    assert res.success, res.summary()
    assert np.array_equal(res.sequence.positions[res.reference], miura.V)
    assert res.meta["input_position"] == res.reference
    assert res.meta["input_length_error"] <= 1e-12


def test_7b_handle_with_free_base_records_the_moved_base(miura):
    res = handle_flexion(miura, n_positions=8, rel_range=0.05, free_base=True)
    assert res.success, res.summary()
    moved = not np.array_equal(res.sequence.positions[res.reference], miura.V)
    assert (res.meta["input_position"] is None) == moved
    assert res.meta["base_change"] >= 0 and np.isfinite(res.meta["input_length_error"])


def test_7c_rigid_control_does_not_flex():
    rigid = random_skew_grid(3, 3, seed=11)
    res = handle_flexion(rigid, n_positions=6, rel_range=0.05)
    assert not res.success
    assert "not reached" in res.reason and "rigid" in res.reason


def test_extrapolation_of_a_flexible_mesh(miura_sequence):
    from numeric.scenarios import flexion_derivatives
    m = miura_sequence.mesh(2)
    der = flexion_derivatives(m, order=2, init="first_order")
    res = extrapolate(m, [0.05, 0.1, 0.15], der.velocities, der.accelerations)
    assert res.success, res.summary()
    assert np.array_equal(res.sequence.positions[0], m.V)        # M_0 held fixed
    _check_isometric(res)


def test_interpolation_result_is_reported_failed_when_not_reached(skew_mesh):
    # two unrelated positions of a rigid mesh, 2 iterations of the anchored LM: E_max stays large
    # (the default two-phase start of a 3x3 uses no LM iterations: its isogonal start makes this
    # mesh exactly flexible, so it is not the way to a failed solve)
    from numeric.lm import LMOptions
    other = QuadMesh(skew_mesh.V + 0.2 * np.sin(skew_mesh.V[:, [1, 2, 0]]), skew_mesh.F, (4, 4))
    res = interpolate(skew_mesh, other, 5, options=LMOptions(max_iterations=2), start="anchored")
    assert not res.success and res.reason
    assert "FAILED" in res.summary()


def test_handle_distances_contain_the_input():
    d, k = handle_distances(2.0, 20, 0.05)
    assert d.size == 20 and d[k] == 2.0 and np.all(np.diff(d) > 0)
    assert d[0] == pytest.approx(1.9) and d[-1] == pytest.approx(2.1)


def test_default_handle_shares_no_face(miura):
    i, j = default_handle(miura.F, miura.V)
    assert not any(i in f and j in f for f in miura.F.tolist())


@pytest.mark.parametrize("kw", [dict(handle=(0, 5)), dict(handle=(0, 0)), dict(handle=(0, 99)),
                                dict(n_positions=1), dict(rel_range=1.5)])
def test_bad_handle_input(miura, kw):
    with pytest.raises(MeshError):
        handle_flexion(miura, **kw)


def test_bad_interpolation_input(miura):
    with pytest.raises(MeshError):
        interpolate(MeshSequence(miura.V[None], miura.F), n_positions=5)
    with pytest.raises(MeshError):
        interpolate(miura, miura, n_positions=1)


def test_extrapolate_needs_derivatives(miura):
    with pytest.raises(MeshError):
        extrapolate(miura, [0.1])
    with pytest.raises(MeshError):
        extrapolate(miura, [0.0], np.zeros_like(miura.V))


def test_normalised_derivatives_fulfil_the_normalisation_and_keep_flexions():
    """(l d1, l^2 d2) with mean |l d1|^2 = 1 (17); (15) is homogeneous, so the residuals scale."""
    from numeric.flexion import normalised_derivatives
    from numeric.residuals import CFl2
    from numeric.problem import VariableLayout
    rng = np.random.default_rng(0)
    X = rng.normal(size=(2, 9, 3))
    d1, d2 = 3.0 * rng.normal(size=X.shape), rng.normal(size=X.shape)
    n1, n2 = normalised_derivatives(d1, d2)
    assert np.allclose(np.mean(np.sum(n1 * n1, axis=2), axis=1), 1.0)
    lam = np.sqrt(np.mean(np.sum(d1 * d1, axis=2), axis=1))[:, None, None]
    assert np.allclose(n1 * lam, d1) and np.allclose(n2 * lam ** 2, d2)
    F = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])
    lay = VariableLayout()
    xi = lay.add("X", X.reshape(-1, 3)).reshape(2, 9, 3)
    a = lay.add("A", d1.reshape(-1, 3)).reshape(2, 9, 3)
    b = lay.add("B", d2.reshape(-1, 3)).reshape(2, 9, 3)
    z = lay.initial()
    c2 = CFl2(F, xi, a, b).residuals(z)
    z[a.ravel()], z[b.ravel()] = n1.ravel(), n2.ravel()
    c2n = CFl2(F, xi, a, b).residuals(z)
    assert np.allclose(c2n.reshape(2, -1) * lam[:, 0] ** 2, c2.reshape(2, -1))
    zero = normalised_derivatives(np.zeros_like(d1), d2)
    assert np.array_equal(zero[0], np.zeros_like(d1)) and np.array_equal(zero[1], d2)
