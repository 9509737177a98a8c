"""The class route's sound lower bounds (fits9): numeric.helical_refine.helical_distance_lower_bound is below
the distance of every helical lattice (checked on perturbed lattices, whose distance is known from above, and
against the fit), and a class deferred by its bound changes nothing the route chooses, also when the nearer
classes fail and the deferred one has to be fitted after all."""
import numpy as np
import pytest

from numeric.catalog import translational_net, voss_net
from numeric.errors import MeshError
from numeric.helical_refine import fit_helical_lattice, helical_distance_lower_bound, helical_positions
from numeric.mesh import QuadMesh, grid_faces
from numeric.rigid_motion import rotation_from_vector
from qmm.pipelines import class_refine as cr


def _diag(X):
    return float(np.linalg.norm(X.max(0) - X.min(0)))


@pytest.mark.parametrize("seed", range(6))
def test_the_bound_is_below_the_distance_of_a_perturbed_lattice(seed):
    """A helical lattice moved rigidly and perturbed by at most eps per vertex is within eps of a helical lattice,
    so the bound must not exceed eps over the bbox diagonal; the lattice itself bounds at rounding."""
    rng = np.random.default_rng(seed)
    m, n = (int(v) for v in rng.integers(3, 9, size=2))
    r, a, b, h, k = 0.5 + rng.random(), *(rng.uniform(-0.5, 0.5, size=4))
    X = helical_positions(r, a, b, h, k, rng.uniform(0, 6), 0.0, (m, n))
    X = X @ rotation_from_vector(rng.normal(size=3)).T + rng.normal(size=3) * 10
    assert helical_distance_lower_bound(X, (m, n)) <= 1e-12
    for scale in (1e-6, 1e-3, 3e-2):
        d = rng.normal(size=X.shape)
        d *= (scale * _diag(X) * rng.random(X.shape[0]) / np.linalg.norm(d, axis=1))[:, None]
        eps = float(np.linalg.norm(d, axis=1).max())
        T = X + d
        assert helical_distance_lower_bound(T, (m, n)) <= eps / _diag(T)


@pytest.mark.parametrize("make", [lambda: (voss_net(3, 4, seed=5).positions[0], (4, 5)),
                                  lambda: (translational_net(3, 3, seed=1).positions[0], (4, 4)),
                                  lambda: (np.random.default_rng(3).normal(size=(30, 3)), (5, 6)),
                                  lambda: (np.random.default_rng(4).normal(size=(12, 3)), (2, 6))])
def test_the_bound_is_below_the_fitted_lattice(make):
    T, gs = make()
    b = helical_distance_lower_bound(T, gs)
    fit = fit_helical_lattice(T, gs)
    assert 0.0 <= b <= fit.distance and b <= cr.aligned_distance(fit.positions, T)[0]
    assert helical_distance_lower_bound(T.reshape(*gs, 3).transpose(1, 0, 2).reshape(-1, 3), gs[::-1]) == b


def test_the_bound_refuses_bad_input():
    with pytest.raises(MeshError):
        helical_distance_lower_bound(np.full((4, 3), np.nan), (2, 2))


def _mesh():
    s = translational_net(3, 3, seed=2, n_positions=2)
    return QuadMesh(s.positions[0], grid_faces(4, 4), (4, 4))


def test_a_deferred_class_changes_nothing_chosen(monkeypatch):
    """A translational net: the translational fit is exact, the helical bound beyond it, so the helical fit
    is deferred and never made; the route fitting every class (no bounds) chooses the same."""
    run = cr.class_fit(_mesh(), classes=("translational", "helical"), n_positions=4)
    monkeypatch.setattr(cr, "_LOWER_BOUNDS", {})
    full = cr.class_fit(_mesh(), classes=("translational", "helical"), n_positions=4)
    hel, hel_full = run.solver.candidates[1], full.solver.candidates[1]
    assert hel.distance is None and hel.fit is None and hel.lower_bound > run.solver.chosen.distance
    assert hel_full.distance is not None and hel.lower_bound <= hel_full.distance
    assert "lower_bound" in hel.to_dict() and "lower_bound" not in run.solver.candidates[0].to_dict()
    assert run.solver.chosen.name == full.solver.chosen.name == "translational"
    assert run.solver.chosen.distance == full.solver.chosen.distance
    assert (run.pipeline.verdict, run.pipeline.n_positions) == (full.pipeline.verdict, full.pipeline.n_positions)
    assert any("helical (not fitted: at least" in x for x in run.notes)


def test_a_deferred_class_is_fitted_when_the_nearer_ones_fail(monkeypatch):
    """Every certification made to fail (the flexion 'degenerates'): the deferred helical class is reached
    and fitted after all, so the candidates are those of fitting every class."""
    def fail(fit, *a, **k):
        raise MeshError("made to fail by the test")
    monkeypatch.setattr(cr, "_certified_with_count", fail)
    run = cr.class_fit(_mesh(), classes=("translational", "helical"), n_positions=4)
    monkeypatch.setattr(cr, "_LOWER_BOUNDS", {})
    full = cr.class_fit(_mesh(), classes=("translational", "helical"), n_positions=4)
    assert run.pipeline is None and full.pipeline is None
    assert [c.distance for c in run.solver.candidates] == [c.distance for c in full.solver.candidates]
    assert_fitted_late(run, full, "helical")


def assert_fitted_late(run, full, name):
    """``run`` (bounds on, every certification failed) has the candidates of ``full`` (no bounds): the same
    distances and notes of the route, and the record of the class ``name`` fitted late keeps its deferral (its
    bound, at most its distance, and a note); no other candidate has one."""
    assert all(c.distance is not None for c in run.solver.candidates)
    assert run.notes == full.notes and len(run.notes) == 2
    late, = [c for c in run.solver.candidates if c.lower_bound is not None]
    assert late.name == name and late.lower_bound <= late.distance and "fitted late" in late.note
    assert late.to_dict()["lower_bound"] == late.lower_bound
    assert all(c.note == "" for c in run.solver.candidates if c is not late)
    assert all(c.lower_bound is None and c.note == "" for c in full.solver.candidates)
