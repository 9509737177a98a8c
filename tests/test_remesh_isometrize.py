"""Making a pair checkerboard-isometric: the energy of (8) on LM (paper 3.2 step 1)."""
import numpy as np
import pytest

from numeric import MeshError
from numeric.problem import VariableLayout
from numeric.remesh import (SurfacePair, catenoid_helicoid_pair, checkerboard_residual, cylinder_bending_pair,
                            sphere_cap_plane_pair)
from numeric.remesh.isometrize import CCheckerboard, IsometrizeOptions, make_checkerboard_isometric

_TARGET = IsometrizeOptions().target


def test_jacobian_matches_finite_differences():
    p = catenoid_helicoid_pair(4, 5, grid_angle=0.3)
    layout = VariableLayout()
    X, Y = layout.add("X", p.V0), layout.add("Y", p.V1 + 0.05)
    block = CCheckerboard(p.F, X, Y, scale2=0.7)
    z = layout.initial()
    c, vals = block.evaluate(z, True)
    J = np.zeros((c.size, z.size))
    np.add.at(J, (block.rows, block.cols), vals)
    h = 1e-6
    for k in range(z.size):
        dz = np.zeros_like(z)
        dz[k] = h
        fd = (block.residuals(z + dz) - block.residuals(z - dz)) / (2 * h)
        assert np.allclose(J[:, k], fd, atol=1e-8)
    assert np.allclose(c.reshape(-1, 3) * 0.7, checkerboard_residual(SurfacePair(p.V0, p.V1 + 0.05, p.F)).absolute)


def test_noisy_bending_is_repaired_nearby():
    p = cylinder_bending_pair(9, 9, grid_angle=0.3)
    noisy = SurfacePair(p.V0, p.V1 + 0.01 * np.random.default_rng(0).standard_normal(p.V1.shape), p.F)
    r = make_checkerboard_isometric(noisy)
    assert r.before.max_relative > 0.1
    assert r.reached and r.after.max_relative <= _TARGET
    assert r.after.max_relative == checkerboard_residual(r.pair).max_relative
    assert np.array_equal(r.pair.V0, p.V0)  # M is held fixed
    assert r.displacement < 0.2  # of a face diagonal; the noise was 0.01 per coordinate


def test_sampled_isometry_moves_by_its_sampling_error_only():
    p = catenoid_helicoid_pair(17, 17)
    r = make_checkerboard_isometric(p)
    assert r.reached and r.displacement < 10 * r.before.max_relative


def test_non_isometric_pair_is_met_only_far_away():
    """A sphere cap cannot stay a cap and be isometric to the plane: (8) is met, but M'
    had to move by a third of a face diagonal (the displacement says so)."""
    r = make_checkerboard_isometric(sphere_cap_plane_pair(9, 9))
    assert r.reached and r.displacement > 0.2


def test_bad_options():
    with pytest.raises(MeshError, match="proximity"):
        make_checkerboard_isometric(cylinder_bending_pair(4, 4), IsometrizeOptions(proximity=-1.0))


def test_proximity_stage_then_polish():
    p = cylinder_bending_pair(7, 7, grid_angle=0.3)
    noisy = SurfacePair(p.V0, p.V1 + 0.005 * np.random.default_rng(2).standard_normal(p.V1.shape), p.F)
    r = make_checkerboard_isometric(noisy, IsometrizeOptions(proximity=0.1))
    assert r.polish_lm is not None and r.reached


def test_polyline_triples_of_a_grid():
    """Each interior vertex of a 4 x 5 grid gives its row and its column triple; no other vertex."""
    from numeric.mesh import grid_faces
    from numeric.remesh.isometrize import polyline_triples
    T = polyline_triples(grid_faces(4, 5), 20)
    want = {(i * 5 + j - 1, i * 5 + j, i * 5 + j + 1) for i in (1, 2) for j in (1, 2, 3)}
    want |= {((i - 1) * 5 + j, i * 5 + j, (i + 1) * 5 + j) for i in (1, 2) for j in (1, 2, 3)}
    got = {tuple(t) if t[0] < t[2] else tuple(t[::-1]) for t in T.tolist()}
    assert got == want and T.shape == (12, 3)


def test_fairness_jacobian_matches_finite_differences():
    from numeric.remesh.isometrize import CFair, polyline_triples
    p = catenoid_helicoid_pair(4, 4, grid_angle=0.3)
    layout = VariableLayout()
    X = layout.add("X", p.V0)
    block = CFair(X, polyline_triples(p.F, p.V0.shape[0]), scale=0.3)
    z = layout.initial()
    c, vals = block.evaluate(z, True)
    J = np.zeros((c.size, z.size))
    np.add.at(J, (block.rows, block.cols), vals)
    for k in range(z.size):
        dz = np.zeros_like(z)
        dz[k] = 1e-6
        assert np.allclose(J[:, k], (block.residuals(z + dz) - block.residuals(z - dz)) / 2e-6, atol=1e-8)


def test_closeness_with_both_meshes_free_keeps_them_on_their_surfaces():
    """Jiang et al.'s closeness, both meshes free (fairness 0): a sampled sphere / rotational pair is
    made checkerboard-isometric with both meshes on the given surfaces (measured closeness 3e-13,
    where holding M moves M' 2e-4 of the diagonal off Phi')."""
    from numeric.remesh import revolution_deformation_pair
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3)
    plain = make_checkerboard_isometric(p)
    r = make_checkerboard_isometric(p, IsometrizeOptions(closeness=1.0, move_both=True))
    assert r.reached and r.after.max_relative <= _TARGET and not r.note
    assert max(r.closeness) < 1e-9 < plain.closeness[1]


def test_a_degenerating_regularised_solve_returns_the_given_pair_with_a_note():
    """Fairness with both meshes free lets vertices glide along the surfaces (measured: 1000 LM
    iterations without converging on a noisy plane / cylinder pair, then a flat face): the result
    says so and keeps the given pair rather than raising."""
    from numeric.lm import LMOptions
    p = cylinder_bending_pair(9, 9, grid_angle=0.3)
    noisy = SurfacePair(p.V0, p.V1 + 0.01 * np.random.default_rng(0).standard_normal(p.V1.shape), p.F, p.grid_shape)
    r = make_checkerboard_isometric(noisy, IsometrizeOptions(closeness=10.0, fairness=1e-5, move_both=True,
                                                             lm=LMOptions(max_iterations=1000)))
    assert r.note and "degenerate" in r.note
    assert not r.reached and r.pair is noisy
