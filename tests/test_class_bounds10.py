"""small10: numeric.translational_refine.translational_distance_lower_bound is below the distance of every
translational net (perturbed nets, whose distance is known from above, and the fit), and the class route, which
now fits the classes with a bound after the others, defers the translational fit without changing what it
chooses, and fits it after all when the nearer classes fail."""
import numpy as np
import pytest

from numeric.catalog import t_net, voss_net
from numeric.errors import MeshError
from numeric.mesh import QuadMesh, grid_faces
from numeric.rigid_motion import rotation_from_vector
from numeric.translational_refine import fit_translational_net, translational_distance_lower_bound
from qmm.pipelines import class_refine as cr
from test_class_bounds9 import assert_fitted_late


def _diag(X):
    return float(np.linalg.norm(X.max(0) - X.min(0)))


@pytest.mark.parametrize("seed", range(6))
def test_the_bound_is_below_the_distance_of_a_perturbed_translational_net(seed):
    """``o + a_i + b_j`` (any profiles) moved rigidly and perturbed by at most eps per vertex is within eps of a
    translational net, so the bound must not exceed eps over the bbox diagonal; the net itself bounds at 0."""
    rng = np.random.default_rng(seed)
    m, n = (int(v) for v in rng.integers(2, 10, size=2))
    a, b = rng.normal(size=(m, 3)), rng.normal(size=(n, 3))
    X = (a[:, None] + b[None]).reshape(-1, 3)
    X = X @ rotation_from_vector(rng.normal(size=3)).T + rng.normal(size=3) * 1e3
    assert translational_distance_lower_bound(X, (m, n)) == 0.0
    for scale in (1e-6, 1e-3, 3e-2):
        d = rng.normal(size=X.shape)
        d *= (scale * _diag(X) * rng.random(X.shape[0]) / np.linalg.norm(d, axis=1))[:, None]
        eps = float(np.linalg.norm(d, axis=1).max())
        T = X + d
        assert translational_distance_lower_bound(T, (m, n)) <= eps / _diag(T)


@pytest.mark.parametrize("make", [lambda: (voss_net(3, 4, seed=5).positions[0], (4, 5)),
                                  lambda: (t_net(3, 3, seed=1).positions[0], (4, 4)),
                                  lambda: (np.random.default_rng(3).normal(size=(30, 3)), (5, 6)),
                                  lambda: (np.random.default_rng(4).normal(size=(12, 3)), (2, 6))])
def test_the_bound_is_below_the_fitted_net(make):
    T, gs = make()
    b = translational_distance_lower_bound(T, gs)
    fit = fit_translational_net(T, gs)
    assert 0.0 < b <= fit.distance and b <= cr.aligned_distance(fit.positions, T)[0]
    Tt = T.reshape(*gs, 3).transpose(1, 0, 2).reshape(-1, 3)
    assert translational_distance_lower_bound(Tt, gs[::-1]) == pytest.approx(b, rel=1e-12)


def test_the_bound_refuses_bad_input():
    with pytest.raises(MeshError):
        translational_distance_lower_bound(np.full((4, 3), np.nan), (2, 2))


def _mesh():
    s = t_net(3, 3, seed=2, n_positions=2)
    return QuadMesh(s.positions[0], grid_faces(4, 4), (4, 4))


def test_the_classes_with_a_bound_are_fitted_last_and_a_deferred_one_changes_nothing(monkeypatch):
    """A T-net: the T-net fit is exact and comes first although named last; the translational bound is beyond
    it, so the translational fit is deferred; the route fitting every class (no bounds) chooses the same."""
    classes = ("translational", "tnet")
    run = cr.class_fit(_mesh(), classes=classes, n_positions=4)
    monkeypatch.setattr(cr, "_LOWER_BOUNDS", {})
    full = cr.class_fit(_mesh(), classes=classes, n_positions=4)
    tl, tl_full = run.solver.candidates[0], full.solver.candidates[0]
    assert [c.name for c in run.solver.candidates] == list(classes)
    assert tl.distance is None and tl.fit is None and tl.lower_bound > run.solver.chosen.distance
    assert tl_full.distance is not None and tl.lower_bound <= tl_full.distance
    assert run.solver.chosen.name == full.solver.chosen.name == "tnet"
    assert run.solver.chosen.distance == full.solver.chosen.distance
    assert (run.pipeline.verdict, run.pipeline.n_positions) == (full.pipeline.verdict, full.pipeline.n_positions)
    assert any("translational (not fitted: at least" in x for x in run.notes)


def test_a_deferred_translational_fit_is_made_when_the_nearer_ones_fail(monkeypatch):
    def fail(fit, *a, **k):
        raise MeshError("made to fail by the test")
    monkeypatch.setattr(cr, "_certified_with_count", fail)
    classes = ("translational", "tnet")
    run = cr.class_fit(_mesh(), classes=classes, n_positions=4)
    monkeypatch.setattr(cr, "_LOWER_BOUNDS", {})
    full = cr.class_fit(_mesh(), classes=classes, n_positions=4)
    assert run.pipeline is None and full.pipeline is None
    assert [c.distance for c in run.solver.candidates] == [c.distance for c in full.solver.candidates]
    assert_fitted_late(run, full, "translational")


def test_the_bound_of_a_large_grid_looks_at_fewer_rectangles_and_stays_a_bound():
    """Beyond BOUND_RECTANGLES the rows of the longer side are thinned: still below eps for a net perturbed by
    eps, and no larger than the bound over every rectangle."""
    import numeric.translational_refine as trl
    rng = np.random.default_rng(9)
    m, n = 70, 40
    X = (rng.normal(size=(m, 1, 3)) + rng.normal(size=(1, n, 3))).reshape(-1, 3)
    d = rng.normal(size=X.shape)
    d *= (1e-3 * _diag(X) * rng.random(X.shape[0]) / np.linalg.norm(d, axis=1))[:, None]
    T = X + d
    thin = translational_distance_lower_bound(T, (m, n))
    assert 0.0 < thin <= float(np.linalg.norm(d, axis=1).max()) / _diag(T)
    old, trl.BOUND_RECTANGLES = trl.BOUND_RECTANGLES, 10 ** 12
    try:
        full = translational_distance_lower_bound(T, (m, n))
    finally:
        trl.BOUND_RECTANGLES = old
    assert thin <= full
