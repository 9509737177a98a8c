"""Conjugate cross fields (paper 3.2.2, (26)) by the per-face pencil det(lambda Lambda_f + mu Lambda_f') = 0."""
import numpy as np
import pytest

from numeric.remesh import (catenoid_helicoid_pair, conjugate_cross_field, cylinder_bending_pair,
                            revolution_deformation_pair)
from numeric.remesh.cross_field import COMPLEX, DEGENERATE, OK

_CATENOID_MERIDIAN = (lambda s: np.sqrt(1 + s * s), lambda s: s / np.sqrt(1 + s * s))
MERIDIANS = {"sphere (K > 0)": None, "catenoid (K < 0)": _CATENOID_MERIDIAN}
_RESIDUAL_TOL = 1e-12  # (26) holds to rounding where the pencil has real roots


def test_catenoid_helicoid_has_no_real_conjugate_field():
    """The associated family's forms span a pencil with no singular real member:
    det(l L_cat + m L_hel) ~ -(l^2 + m^2) on every face."""
    cf = conjugate_cross_field(catenoid_helicoid_pair(9, 9, grid_angle=0.4))
    assert not cf.solvable
    assert np.all(cf.status == COMPLEX) and np.all(cf.discriminant < -0.1)
    msg = cf.message()
    assert "64 of 64 faces" in msg and "no real solution" in msg and "faces 0-63" in msg
    assert np.all(np.isnan(cf.t)) and np.all(np.isnan(cf.vectors_bar))


@pytest.mark.parametrize("t1", [0.3, 1.0, 2.5])
def test_every_member_of_the_associated_family_fails(t1):
    cf = conjugate_cross_field(catenoid_helicoid_pair(7, 7, grid_angle=0.4, t1=t1))
    assert np.all(cf.status == COMPLEX)


def test_message_names_only_the_failing_faces():
    cf = conjugate_cross_field(catenoid_helicoid_pair(5, 5, grid_angle=0.0))
    # the catenoid's (u, v) grid is a conjugate net: (25) collapses on the interior faces
    inner = cf.faces_with(DEGENERATE)
    assert inner.size > 0 and "not determined" in cf.message()
    assert set(cf.faces_with(COMPLEX)) | set(inner) | set(cf.faces_with(OK)) == set(range(16))


def test_flat_plane_is_degenerate_not_ok():
    cf = conjugate_cross_field(cylinder_bending_pair(6, 6, grid_angle=0.5))
    assert np.all(cf.status == DEGENERATE) and "25 of 25 faces" in cf.message()


def _tangents(s, phi, dr, c):
    """Meridian and parallel unit tangents of the rotational surface with stretch c."""
    rp = c * dr(s)
    mer = np.stack([rp * np.cos(phi / c), rp * np.sin(phi / c), np.sqrt(1 - rp * rp)], axis=1)
    par = np.stack([-np.sin(phi / c), np.cos(phi / c), np.zeros_like(s)], axis=1)
    return mer, par


def _alignment_error(vec, mer, par):
    """sin of the angle between each vector and the nearer of meridian / parallel."""
    cm = np.abs(np.einsum("fi,fi->f", vec, mer))
    cp = np.abs(np.einsum("fi,fi->f", vec, par))
    return np.sqrt(np.maximum(0.0, 1 - np.maximum(cm, cp) ** 2))


@pytest.mark.parametrize("name", sorted(MERIDIANS))
def test_rotational_pair_solved_by_meridians_and_parallels(name):
    """A rotational surface and its isometric deformation share the conjugate net of
    meridians and parallels (both are lines of curvature), whatever the sign of K."""
    meridian = MERIDIANS[name]
    dr = meridian[1] if meridian else (lambda s: -np.sin(s))
    errors = []
    for n in (9, 17, 33):
        p = revolution_deformation_pair(n, n, grid_angle=0.5, grid_shear=0.6, meridian=meridian)
        cf = conjugate_cross_field(p)
        assert cf.solvable and cf.message() == "", cf.message()
        assert np.max(cf.conjugacy_residual()) < _RESIDUAL_TOL
        centre = p.params[p.F].mean(axis=1)
        worst = 0.0
        for V, form, c in ((p.V0, cf.form, 1.0), (p.V1, cf.form_prime, 1.2)):
            mer, par = _tangents(centre[:, 0], centre[:, 1], dr, c)
            for coords in (cf.t, cf.tbar):
                vec = np.einsum("fi,fik->fk", coords, form.basis)
                vec /= np.linalg.norm(vec, axis=1)[:, None]
                worst = max(worst, float(_alignment_error(vec, mer, par)[~form.one_sided.any(axis=1)].max()))
        errors.append(worst)
    assert errors[-1] < 1e-3 and errors[2] < errors[0] / 8, errors  # second order in h


def test_nearly_conjugate_sampling_grid_is_named():
    """On the sphere every orthogonal grid is conjugate, so (25) is ill-conditioned there."""
    cf = conjugate_cross_field(revolution_deformation_pair(9, 9, grid_angle=0.5))
    assert cf.ill_conditioned.sum() > 32 and "ill-conditioned" in cf.message()


def test_t_and_tbar_are_distinct_unit_vectors():
    cf = conjugate_cross_field(revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.6))
    assert np.allclose(np.linalg.norm(cf.vectors, axis=1), 1) and np.allclose(np.linalg.norm(cf.vectors_bar, axis=1), 1)
    cos = np.abs(np.einsum("fi,fi->f", cf.vectors, cf.vectors_bar))
    assert np.max(cos) < 0.1  # meridian and parallel are orthogonal on the sphere


def test_t_net_positions_are_checkerboard_isometric_and_their_grid_conjugate():
    """Two positions of a flexing T-net (numeric.catalog): rigid faces keep (8) exactly, and its
    planar-quad grid is a conjugate net, so (25) determines no form on any face (named, not OK)."""
    from numeric.catalog.revolution import t_net
    from numeric.remesh import SurfacePair, checkerboard_residual

    seq = t_net(5, 6, seed=3)
    p = SurfacePair(seq.positions[0], seq.positions[-1], seq.faces, seq.grid_shape)
    assert checkerboard_residual(p).max_relative < 1e-13
    cf = conjugate_cross_field(p)
    assert np.all(cf.status == DEGENERATE) and "30 of 30 faces" in cf.message()
