"""numeric.helical_refine.fit_helical_lattice on a target far from the origin (user11): fitted about its centroid
and placed back (FAR_FROM_ORIGIN), so a lattice shifted by 1e8 fits as near as unshifted (before: 6.8e-2 instead of
1.5e-4, and qmm.pipelines.class_refine chose a Voss net at 3.9e-2 over it); targets near the origin take the old
path (the same bits: the branch is not entered)."""
import numpy as np

from numeric import QuadMesh
from numeric.catalog import perturb
from numeric.helical_refine import FAR_FROM_ORIGIN, fit_helical_lattice, helical_positions
from numeric.mesh import grid_faces


def _target(shape=(6, 6)):
    V = helical_positions(1.0, 0.35, 0.12, 0.08, 0.3, 0.1, 0.0, shape)
    V = V @ np.linalg.qr(np.random.default_rng(10).normal(size=(3, 3)))[0].T
    return np.asarray(perturb(QuadMesh(V, grid_faces(*shape), shape), 1e-3, seed=10).V)


def test_a_lattice_far_from_the_origin_fits_as_near_as_at_the_origin():
    T = _target()
    near = fit_helical_lattice(T, (6, 6))
    far = fit_helical_lattice(T + 1e8, (6, 6))
    assert 1e-4 < near.distance < 2e-4
    assert abs(far.distance - near.distance) < 1e-6 * near.distance + 1e-7    # the coordinates' rounding ~7e-9
    assert np.abs((far.positions - 1e8) - near.positions).max() < 1e-6
    seq = far.flexion(4)
    assert np.abs(seq.positions[0] - far.positions).max() == 0.0
    assert np.abs(np.asarray(seq.meta["origin"]) - 1e8).max() < 10               # the axis placed back near T


def test_a_target_near_the_origin_takes_the_old_path(monkeypatch):
    import numeric.helical_refine as hr
    T = _target() + 1e3
    assert np.abs(T.mean(0)).max() <= FAR_FROM_ORIGIN * np.linalg.norm(T.max(0) - T.min(0))
    a = fit_helical_lattice(T, (6, 6))
    monkeypatch.setattr(hr, "FAR_FROM_ORIGIN", np.inf)                          # the branch never entered
    b = fit_helical_lattice(T, (6, 6))
    assert np.array_equal(a.positions, b.positions) and a.distance == b.distance
    assert a.evaluations == b.evaluations and a.params == b.params
