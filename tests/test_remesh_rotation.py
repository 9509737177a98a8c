"""The rotation diagram (16) of a surface pair and Prop. 2.8's condition (paper 2.2.1, Fig. 7)."""
import numpy as np
import pytest

from numeric.errors import MeshError
from numeric.remesh import catenoid_helicoid_pair, cylinder_bending_pair, revolution_deformation_pair
from numeric.remesh.rotation import prop28_check, rotation_diagram

_CATENOID_MERIDIAN = (lambda s: np.sqrt(1 + s * s), lambda s: s / np.sqrt(1 + s * s))


def test_rotation_diagram_is_exact_for_a_rigid_motion():
    """A rigid motion of M is checkerboard-isometric: one c_f for every face, the rotation's axis
    vector 2 tan(theta/2) k (Rodrigues), residual 0."""
    p = revolution_deformation_pair(7, 7, grid_angle=0.5, grid_shear=0.3)
    th = 0.3
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    from numeric.remesh import SurfacePair
    q = SurfacePair(p.V0, p.V0 @ R.T + [0.1, 0.2, 0.3], p.F, p.grid_shape)
    dg = rotation_diagram(q)
    assert dg.residual.max() < 1e-12
    assert np.allclose(dg.c, [0, 0, 2 * np.tan(th / 2)], atol=1e-12)


@pytest.mark.parametrize("meridian, stretch", [(None, 1.2), (None, 0.8), (_CATENOID_MERIDIAN, 0.8)])
def test_rotational_pairs_meet_prop28(meridian, stretch):
    """Rotational deformations admit planar-quad remeshing (meridians and parallels): the rotation
    diagram has K < 0 everywhere."""
    p = revolution_deformation_pair(13, 13, meridian=meridian, stretch=stretch, grid_angle=0.5, grid_shear=0.3)
    ch = prop28_check(p)
    assert ch.holds is True and ch.n_positive == 0 and ch.n_negative == ch.curvature.size
    assert "negative curvature" in ch.message()


@pytest.mark.parametrize("t1", [0.3, np.pi / 2])
def test_catenoid_helicoid_fails_prop28(t1):
    """The associated family: rotation diagram of positive curvature, so no isometric planar-quad
    pair approximates it (the pencil of 3.2.2 is complex on every face, test_remesh_cross_field)."""
    ch = prop28_check(catenoid_helicoid_pair(9, 9, grid_angle=0.4, t1=t1))
    assert ch.holds is False and ch.n_positive == ch.curvature.size
    assert "positive curvature at 36 of 36" in ch.message() and "faces 9-14" in ch.message()


def test_developable_bending_is_undecided():
    """Plane -> cylinder: every c_f is parallel to the rulings, the diagram is a curve: no sign."""
    ch = prop28_check(cylinder_bending_pair(13, 13, grid_angle=0.5))
    assert ch.holds is None and ch.n_positive == 0


def test_prop28_needs_a_grid():
    p = revolution_deformation_pair(3, 3)
    with pytest.raises(MeshError, match="at least 3 x 3 faces"):
        prop28_check(p)
