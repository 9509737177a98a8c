"""numeric.face_geometry: the six pairs of a face, face normals, mean edge length."""
import numpy as np

from numeric.face_geometry import FACE_PAIRS, face_normals, face_pairs, mean_edge_length
from numeric.mesh import edge_list, grid_faces


def test_the_six_pairs_are_the_edges_then_the_diagonals():
    assert FACE_PAIRS.tolist() == [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2], [1, 3]]
    pairs, face = face_pairs(grid_faces(2, 3))
    assert pairs.shape == (12, 2) and face.tolist() == [0] * 6 + [1] * 6
    assert {frozenset(p) for p in pairs[:6].tolist()} == {frozenset(p) for p in
                                                          [(0, 1), (1, 4), (4, 3), (3, 0), (0, 4), (1, 3)]}


def test_face_normals_are_unit_diagonal_normals_and_zero_for_parallel_diagonals():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0]], dtype=float)
    F = np.array([[0, 1, 2, 3], [0, 1, 4, 5]])
    n = face_normals(V, F)
    assert np.allclose(n[0], [0, 0, 1]) and np.array_equal(n[1], [0.0, 0.0, 0.0])
    P = np.stack([V, 2 * V + 1])                                    # a stack of positions
    assert face_normals(P, F).shape == (2, 2, 3) and np.allclose(face_normals(P, F)[1, 0], [0, 0, 1])


def test_mean_edge_length_counts_every_edge_once():
    i, j = np.meshgrid(np.arange(3), np.arange(4), indexing="ij")
    V = np.stack([2.0 * j, 3.0 * i, 0 * i], -1).reshape(-1, 3)       # row edges 2, column edges 3
    F = grid_faces(3, 4)
    E, _ = edge_list(F)
    n_row, n_col = 3 * 3, 2 * 4
    assert len(E) == n_row + n_col
    assert mean_edge_length(V, F) == (2.0 * n_row + 3.0 * n_col) / (n_row + n_col)
    both = mean_edge_length(np.stack([V, 0.5 * V]), F)
    assert both.shape == (2,) and np.allclose(both, [1.0, 0.5] * np.array(mean_edge_length(V, F)))
