"""algebra.creases: edge lines, their deviation from straight, and exact straight lines."""
from fractions import Fraction

import numpy as np

from algebra.creases import edge_lines, exact_straight_lines, straight_lines
from algebra.domains import QQ
from numeric.mesh import grid_faces


def _grid(rows, cols, z=None):
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    V = np.stack([j * 1.0, i * 1.0, np.zeros_like(i, dtype=float)], -1).reshape(-1, 3)
    if z is not None:
        V[:, 2] = z
    return V, grid_faces(rows, cols)


def test_edge_lines_of_a_grid_are_its_rows_and_columns():
    rows, cols = 4, 5
    V, F = _grid(rows, cols)
    lines, _ = edge_lines(F, V.shape[0])
    long = sorted(tuple(sorted(l)) for l in lines if len(l) > 2)
    want = sorted([tuple(range(i * cols, (i + 1) * cols)) for i in range(1, rows - 1)]
                  + [tuple(range(j, rows * cols, cols)) for j in range(1, cols - 1)])
    assert long == want                      # interior rows and columns, end to end
    # a flat grid folds about every one of them: all separate and are straight
    found = straight_lines(V, F)
    assert sorted(tuple(sorted(l.vertices)) for l in found) == want
    assert max(l.deviation for l in found) < 1e-15


def test_known_straight_hinge_line_in_a_random_mesh():
    rng = np.random.default_rng(5)
    n = 5
    V, F = _grid(n, n, z=0.3 * rng.standard_normal(n * n))
    V[:, :2] += 0.1 * rng.standard_normal((n * n, 2))
    row = np.arange(2 * n, 3 * n)                # vertex row 2 made straight: on the x-axis at y = 2
    V[row] = np.stack([np.arange(n) * 1.0, np.full(n, 2.0), np.zeros(n)], 1)
    found = straight_lines(V, F)
    assert tuple(found[0].vertices) in (tuple(row), tuple(row[::-1]))
    assert found[0].deviation < 1e-15
    assert all(l.deviation > 1e-3 for l in found[1:])          # the rest of the random mesh is bent
    assert straight_lines(V, F, max_deviation=1e-10) == found[:1]


def test_deviation_is_the_bend_angle():
    V, F = _grid(3, 4)
    t = 0.01
    line = [4, 5, 6, 7]                          # the middle row (vertices 4..7)
    V[7] = V[6] + np.array([np.cos(t), np.sin(t), 0.0])   # bend the row by t at vertex 6
    dev = {tuple(l.vertices): l.deviation for l in straight_lines(V, F)}
    key = tuple(line) if tuple(line) in dev else tuple(line[::-1])
    assert abs(dev[key] - t) < 1e-12


def test_a_line_that_does_not_separate_is_no_hinge():
    # an annulus (cylinder): a generator line from the bottom ring to the top one leaves it connected
    n, rows = 8, 4
    a = 2 * np.pi * np.arange(n) / n
    V = np.array([[np.cos(x), np.sin(x), h] for h in range(rows) for x in a])
    F = np.array([[h * n + j, h * n + (j + 1) % n, (h + 1) * n + (j + 1) % n, (h + 1) * n + j]
                  for h in range(rows - 1) for j in range(n)])
    lines, _ = edge_lines(F, V.shape[0])
    generators = [l for l in lines if len(l) == rows and len({l_ % n for l_ in l}) == 1]
    assert len(generators) == n              # exactly straight (vertical) lines from ring 0 to ring 3
    assert straight_lines(V, F) == []        # none separates the annulus: no hinge


def test_exact_straight_lines():
    V, F = _grid(4, 4)
    Q = [tuple(QQ(int(c)) for c in v) for v in V]
    assert len(exact_straight_lines(Q, F)) == 4          # rows 1, 2 and columns 1, 2
    Q[5] = (QQ(1), QQ(1), QQ(Fraction(1, 10**30)))                 # vertex (1, 1) lifted by 1e-30: exactly, not straight
    lines = exact_straight_lines(Q, F)
    assert len(lines) == 2 and all(5 not in l.vertices for l in lines)
