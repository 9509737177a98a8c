"""algebra.report's collision section (user11): the check stops at the first contact, so where there is one the
closest approach and the tightest hinge are said to be over the positions checked, up to it (before: "at the
positions" while a later position had crossing faces, distance 0: a random 4 x 5 grid, notes/user11.md)."""
import numpy as np

from algebra.collisions import check_collisions
from algebra.report import _collision_lines

F = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
SQ = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)


def _lines(z1):
    P = np.stack([np.concatenate([SQ, SQ + [0.2, 0.1, z]]) for z in (0.5, z1)])
    return check_collisions(P, F), [l for l in _collision_lines(check_collisions(P, F).to_dict())
                                    if l.startswith("| closest approach")]


def test_a_contact_limits_the_closest_approach_to_the_positions_checked():
    rep, lines = _lines(-0.5)                                   # the second square passes through the first
    assert rep.first is not None
    assert lines and all("checked (up to the first contact)" in l for l in lines)


def test_without_a_contact_the_line_is_over_the_positions():
    rep, lines = _lines(0.3)
    assert rep.first is None
    assert lines and all(l.startswith("| closest approach at the positions |") for l in lines)
