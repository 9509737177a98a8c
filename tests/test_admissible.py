"""numeric.admissible and numeric.metrics.corner_sines: the optimisations never reach a collapsed face
or a flat corner (a mesh there flexes trivially about a straight hinge)."""
import numpy as np

from numeric.admissible import non_degenerate
from numeric.tolerances import ADMISSIBLE_FRACTION
from numeric.metrics import corner_sines
from numeric.scenarios import make_flexible
from numeric.starts import random_skew_grid


def test_corner_sines_of_known_angles():
    F = np.array([[0, 1, 2, 3]])
    for deg in (30.0, 90.0, 179.0):
        a = np.radians(deg)                       # a parallelogram with corner angle `a` at vertex 0
        V = np.array([[0, 0, 0], [2, 0, 0], [2 + np.cos(a), np.sin(a), 0], [np.cos(a), np.sin(a), 0]])
        assert np.allclose(corner_sines(V, F), np.sin(a), atol=1e-14)
        assert corner_sines(np.stack([V, V]), F).shape == (2, 1, 4)


def test_non_degenerate_rejects_collapse_and_flat_corners():
    m = random_skew_grid(3, 3, seed=0)
    ok = non_degenerate(m.F, m.V[None], 0.1)
    assert ok(m.V)
    flat = m.V.copy()            # vertex 5 onto the segment 4 -> 9: face (4, 5, 9, 8) gets a 180-degree corner
    flat[5] = 0.5 * (m.V[4] + m.V[9])
    assert not ok(flat)
    collapsed = m.V.copy()
    collapsed[5] = m.V[6] + 1e-4
    assert not ok(collapsed)
    assert not ok(np.stack([m.V, flat]))          # any position outside: the sequence is outside


def test_make_flexible_keeps_corners_away_from_flat():
    """Measured before the corner test: seed 4 reached |sin| = 5e-3 (0.3 degrees from flat)."""
    m = random_skew_grid(3, 3, seed=4)
    res = make_flexible(m, order=2)
    floor = ADMISSIBLE_FRACTION * corner_sines(m.V, m.F).min()
    assert corner_sines(res.positions[0], m.F).min() >= floor
    assert max(res.max_fl[0]) < 1e-3              # and it is 2nd order flexible all the same
