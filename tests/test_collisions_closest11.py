"""algebra.collisions' closest approach says what it proved (the lead, session 11; coll11 noticed): the broad phase
keeps the face pairs whose boxes, padded by the contact tolerance, overlap, so the smallest gap over the kept pairs
is the closest approach over all pairs only up to ``reach`` (about 2 x contact_tol); beyond it the report gives
the proved lower bound ``at_least`` and says so (before, two faces 3 x contact_tol apart were not kept and the
report named another pair, 0.45 apart, as the closest approach).  The true distances here are known in closed
form: a quad held parallel above another, inside its footprint."""
import numpy as np
import pytest

from algebra import collisions as C
from algebra.collisions import CollisionOptions, check_collisions
from algebra.report import _collision_lines


def _parallel(heights):
    """Quad 0 in z = 0; quad 1 (0.6 x 0.6, inside quad 0's footprint) at height h, one per position; quad 2
    shares an edge with quad 0 (a hinge, excluded from the closest approach); quad 3 a vertex."""
    base = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0.3], [2, 1, 0.3], [2, 2, 0.1]], float)
    P = [np.concatenate([base, [[0.2, 0.2, h], [0.8, 0.2, h], [0.8, 0.8, h], [0.2, 0.8, h]]]) for h in heights]
    return np.array(P), np.array([[0, 1, 2, 3], [7, 8, 9, 10], [1, 4, 5, 2], [2, 5, 6, 3]])


def _mean_edge(P, F):
    E = P[0][F] - P[0][np.roll(F, -1, axis=1)]
    return float(np.linalg.norm(E, axis=2).mean())


@pytest.mark.parametrize("continuous", [True, False])
def test_a_gap_within_reach_is_the_closest_approach(continuous):
    P, F = _parallel([0.4, 0.2, 0.0, 0.2, 0.4])
    s = _mean_edge(P, F)
    P[2, 7:, 2] = 1.5 * C.CONTACT_TOL * s                  # 1.5 x contact_tol: no contact, within the reach
    rep = check_collisions(P, F, CollisionOptions(continuous=continuous))
    ca = rep.closest_approach
    assert rep.status == "collision-free"
    assert ca["exact"] and ca["position"] == 2 and ca["faces"] == (0, 1)
    assert abs(ca["gap"] - 1.5 * C.CONTACT_TOL) < 1e-6 * C.CONTACT_TOL
    assert ca["at_least"] == ca["gap"] and 1.9 * C.CONTACT_TOL < ca["reach"] <= 2 * C.CONTACT_TOL
    line = next(x for x in _collision_lines(rep.to_dict()) if "closest approach" in x)
    assert "at least" not in line and "faces 0, 1 at position 2" in line


@pytest.mark.parametrize("continuous", [True, False])
def test_a_gap_beyond_reach_is_reported_as_a_lower_bound(continuous):
    P, F = _parallel([0.4, 0.2, 0.0, 0.2, 0.4])
    s = _mean_edge(P, F)
    P[2, 7:, 2] = 3 * C.CONTACT_TOL * s                    # 3 x contact_tol: the pair is not kept
    rep = check_collisions(P, F, CollisionOptions(continuous=continuous))
    ca = rep.closest_approach
    true = 3 * C.CONTACT_TOL                               # quads 0 and 1 at position 2 (closed form)
    assert rep.status == "collision-free" and not ca["exact"]
    assert ca["at_least"] <= true < ca["gap"]              # the bound holds; the kept pairs' gap is not the closest
    line = next(x for x in _collision_lines(rep.to_dict()) if "closest approach" in x)
    assert "at least" in line and "no two faces come nearer" in line and "not measured" in line


def test_far_apart_faces_are_exact_only_where_kept():
    P, F = _parallel([0.4, 0.3])
    rep = check_collisions(P, F)
    ca = rep.closest_approach
    assert not ca["exact"] and ca["at_least"] == ca["reach"] and ca["gap"] > ca["reach"]


def test_the_reach_shrinks_with_the_coordinates_rounding():
    P, F = _parallel([0.4, 0.2, 0.0, 0.2, 0.4])
    P[2, 7:, 2] = 1.5 * C.CONTACT_TOL * _mean_edge(P, F)
    near = check_collisions(P, F).closest_approach["reach"]
    far = check_collisions(P + 1e8, F).closest_approach["reach"]   # 1e8 x 2.2e-16 x 4 ~ 9e-8 > 2 tol: no reach
    assert far < near and far == 0.0
