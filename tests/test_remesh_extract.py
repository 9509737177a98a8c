"""Quad mesh extraction for disk patches: least-squares parametrisation, integer grid, transfer."""
import numpy as np
import pytest

from numeric.errors import MeshError
from numeric.metrics import isometry_metrics, planarity
from numeric.remesh import cylinder_bending_pair, revolution_deformation_pair
from numeric.remesh.extract import extract_grid, fold_count, parametrise
from numeric.remesh.remesh import REMESH_IMPOSSIBLE, REMESHED, RemeshOptions, remesh_pair


def _plane_field(p):
    n = p.F.shape[0]
    return np.tile([1.0, 0.0, 0.0], (n, 1)), np.tile([0.0, 1.0, 0.0], (n, 1))


def test_constant_field_on_a_plane_integrates_exactly():
    """A constant cross on the plane patch: u = x / H, v = y / H up to a shift (exact least squares)."""
    p = cylinder_bending_pair(9, 9, grid_angle=0.5)
    t, tb = _plane_field(p)
    H = 0.2
    uv = parametrise(p.V0, p.F, t, tb, H)
    d = uv - p.V0[:, :2] / H
    assert np.ptp(d, axis=0).max() < 1e-10


def test_extracted_grid_follows_the_field_and_transfers_to_the_cylinder():
    p = cylinder_bending_pair(17, 17, grid_angle=0.5, radius=1.0)
    t, tb = _plane_field(p)
    H = 0.15
    g = extract_grid(parametrise(p.V0, p.F, t, tb, H), p.V0, p.V1, p.F)
    rows, cols = g.grid_shape
    assert min(rows, cols) >= 4
    X = g.V0.reshape(rows, cols, 3)
    assert np.allclose(np.diff(X[:, :, 0], axis=0), H, atol=1e-10)   # edges along t, H apart
    assert np.allclose(np.diff(X[:, :, 1], axis=1), H, atol=1e-10)
    assert np.abs(g.V0[:, 2]).max() < 1e-14
    # M' lies on the bent patch: distance to the cylinder axis (x = 0, z = R) is R up to the chord error
    r = np.hypot(g.V1[:, 0], g.V1[:, 2] - 1.0)
    assert np.abs(r - 1.0).max() < 2e-3
    # and is isometric to M to the transfer's accuracy (a developable bending keeps lengths)
    assert isometry_metrics(np.stack([g.V0, g.V1]), g.F).emax < 5e-3


def test_folded_parametrisation_is_refused():
    p = cylinder_bending_pair(6, 6)
    uv = p.V0[:, :2].copy()
    uv[14] += [0.6, 0.0]        # an interior vertex pushed past its neighbours
    assert fold_count(uv, p.F) > 0
    with pytest.raises(MeshError, match="folds"):
        extract_grid(uv, p.V0, p.V1, p.F)


def test_too_large_a_spacing_is_named():
    p = cylinder_bending_pair(6, 6)
    t, tb = _plane_field(p)
    with pytest.raises(MeshError, match="spacing is too large"):
        extract_grid(parametrise(p.V0, p.F, t, tb, 5.0), p.V0, p.V1, p.F)


def test_rotational_pair_remeshes_to_nearly_planar_isometric_meshes():
    """3.2 on a sphere and its rotational deformation: M, M' follow meridians and parallels,
    so their faces are nearly planar and M, M' nearly isometric with rigid faces."""
    p = revolution_deformation_pair(17, 17, grid_angle=0.5, grid_shear=0.3, phi_range=(0.0, 1.2))
    r = remesh_pair(p, RemeshOptions(spacing=0.15, optimise="never"))
    assert r.outcome == REMESHED and r.field_source == "pencil" and "negative curvature" in r.prop28
    g = r.grid
    assert min(g.grid_shape) >= 4
    assert planarity(g.V0, g.F)[1] < 1e-2 and planarity(g.V1, g.F)[1] < 1e-2
    assert isometry_metrics(np.stack([g.V0, g.V1]), g.F).emax < 1e-3


def test_remeshing_too_coarse_is_a_named_outcome():
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3)
    r = remesh_pair(p, RemeshOptions(spacing=0.5, optimise="never"))
    assert r.outcome == REMESH_IMPOSSIBLE and ("fewer than 4 a side" in r.reason or "too large" in r.reason)


def test_noisy_pencil_goes_to_the_optimisation():
    """'auto': a planar pair with ill-conditioned faces (the grid nearly conjugate there) gets
    the field of 3.2.2's optimisation, and M, M' come from its surfaces."""
    from numeric.remesh import conjugate_cross_field
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3, phi_range=(0.0, 1.2))
    assert conjugate_cross_field(p).ill_conditioned.any()
    r = remesh_pair(p, RemeshOptions(spacing=0.2))
    assert r.outcome == REMESHED and r.field_source == "optimisation" and r.field_residual < 1e-10
    g = r.grid
    assert min(g.grid_shape) >= 4 and planarity(g.V0, g.F)[1] < 2e-2
    # rigid-face isometry of M, M' up to the barycentric transfer's chord error on this coarse
    # 9 x 9 sampling (as the cylinder test above: measured 2.2e-3)
    assert isometry_metrics(np.stack([g.V0, g.V1]), g.F).emax < 5e-3
