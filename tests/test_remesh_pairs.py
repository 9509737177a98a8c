"""Isometric surface pairs (paper 2.2.1): generators, readers, the residual of (8)."""
import numpy as np
import pytest

from numeric import MeshError, MeshSequence
from numeric.io import write_npz, write_obj, write_obj_folder
from numeric.remesh import (catenoid_helicoid_pair, checkerboard_residual, cylinder_bending_pair, read_pair,
                            revolution_deformation_pair, sphere_cap_plane_pair)

_CATENOID_MERIDIAN = (lambda s: np.sqrt(1 + s * s), lambda s: s / np.sqrt(1 + s * s))

ISOMETRIC = {
    "catenoid/helicoid": lambda n: catenoid_helicoid_pair(n, n),
    "catenoid/helicoid turned": lambda n: catenoid_helicoid_pair(n, n, grid_angle=0.4, t1=1.0),
    "plane/cylinder": lambda n: cylinder_bending_pair(n, n),
    "plane/cylinder turned": lambda n: cylinder_bending_pair(n, n, grid_angle=0.7, radius=0.8),
    "sphere revolution": lambda n: revolution_deformation_pair(n, n),
    "catenoid revolution turned": lambda n: revolution_deformation_pair(n, n, stretch=0.8, grid_angle=0.3,
                                                                        meridian=_CATENOID_MERIDIAN),
}

# relative residual of (8) is O(h^2): halving h divides it by ~4 (observed order ~2)
ORDER_MIN = 1.8


@pytest.mark.parametrize("name", sorted(ISOMETRIC))
def test_residual_converges_at_second_order(name):
    sizes = (9, 17, 33)  # h halves each time
    res = [checkerboard_residual(ISOMETRIC[name](n)).max_relative for n in sizes]
    orders = np.log2(np.array(res[:-1]) / np.array(res[1:]))
    assert np.all(orders > ORDER_MIN), (res, orders)
    assert res[-1] < 1e-3


def test_non_isometric_pair_does_not_converge():
    res = [checkerboard_residual(sphere_cap_plane_pair(n, n)).max_relative for n in (9, 17, 33, 65)]
    assert min(res) > 0.5  # the plane and the cap differ in Gaussian curvature: no refinement helps


def test_residual_is_zero_for_a_rigid_motion():
    p = catenoid_helicoid_pair(7, 6, t1=0.0)
    rot = np.linalg.qr(np.random.default_rng(1).standard_normal((3, 3)))[0]
    q = type(p)(p.V0, p.V0 @ rot.T + [1.0, -2.0, 0.5], p.F, p.grid_shape)
    assert checkerboard_residual(q).max_relative < 1e-13


def test_read_pair_npz_and_obj(tmp_path):
    p = revolution_deformation_pair(5, 6)
    write_npz(tmp_path / "pair.npz", p.as_sequence())
    q = read_pair(tmp_path / "pair.npz")
    assert np.array_equal(q.V0, p.V0) and np.array_equal(q.V1, p.V1) and q.grid_shape == (5, 6)
    write_obj_folder(tmp_path / "objs", p.as_sequence())
    r = read_pair(tmp_path / "objs")
    assert np.allclose(r.V1, p.V1, atol=1e-12) and np.array_equal(r.F, p.F)
    assert checkerboard_residual(r).max_relative == pytest.approx(checkerboard_residual(p).max_relative, rel=1e-6)


def test_read_pair_rejects_other_counts(tmp_path):
    p = cylinder_bending_pair(4, 4)
    three = MeshSequence(np.stack([p.V0, p.V1, p.V1]), p.F)
    write_npz(tmp_path / "three.npz", three)
    with pytest.raises(MeshError, match="exactly 2 positions"):
        read_pair(tmp_path / "three.npz")
    write_obj(tmp_path / "one.obj", three.mesh(0))
    with pytest.raises(MeshError, match="exactly 2 positions"):
        read_pair(tmp_path / "one.obj")


def test_generators_reject_bad_parameters():
    with pytest.raises(MeshError, match="r'"):
        revolution_deformation_pair(stretch=2.0)  # 2 sin(0.6) > 1: no real deformed meridian
    with pytest.raises(MeshError, match="radius"):
        cylinder_bending_pair(radius=-1.0)
    with pytest.raises(MeshError, match="rows"):
        catenoid_helicoid_pair(1, 5)
    with pytest.raises(MeshError):
        sphere_cap_plane_pair(half_width=2.0)
