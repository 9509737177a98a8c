"""Grid structure from connectivity alone (algebra.submeshes.infer_grid; issue 10)."""
import subprocess
import sys

import numpy as np
import pytest

from algebra.certificate import certify_sequence
from algebra.submeshes import find_submeshes, infer_grid
from numeric import MeshSequence, write_obj_folder
from numeric.catalog import miura_ori, vertex_star
from numeric.mesh import grid_faces


def _symmetries(rows, cols):
    A = np.arange(rows * cols).reshape(rows, cols)
    out = []
    for B in (A, A.T):
        for k in range(4):
            out.append(np.rot90(B, k))
    return out


def _is_grid_symmetry(G, rows, cols):
    return any(G.shape == S.shape and np.array_equal(G, S) for S in _symmetries(rows, cols))


def _shuffle(F, nV, rng, flip=False):
    """Relabel vertices, reorder faces, start each face at another corner,
    optionally reverse every face's orientation.  Returns (F', perm) with new
    vertex q = old vertex perm[q]."""
    perm = rng.permutation(nV)
    inv = np.argsort(perm)
    F2 = inv[F][rng.permutation(F.shape[0])]
    F2 = np.array([np.roll(f, int(rng.integers(4))) for f in F2])
    if flip:
        F2 = F2[:, ::-1]
    return F2, perm


@pytest.mark.parametrize("rows, cols", [(2, 2), (2, 5), (3, 3), (4, 4), (5, 7), (8, 3)])
def test_grid_recovered_as_given(rows, cols):
    G = infer_grid(grid_faces(rows, cols), rows * cols)
    assert G is not None and _is_grid_symmetry(G, rows, cols)


@pytest.mark.parametrize("seed", range(6))
def test_grid_recovered_from_shuffled_orders(seed):
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(2, 8)), int(rng.integers(2, 8))
    F2, perm = _shuffle(grid_faces(rows, cols), rows * cols, rng, flip=bool(seed % 2))
    G = infer_grid(F2, rows * cols)
    assert G is not None and _is_grid_symmetry(perm[G], rows, cols)


@pytest.mark.parametrize("k, transpose", [(1, False), (2, False), (3, True), (0, True)])
def test_rotated_and_flipped_grids(k, transpose):
    rows, cols = 4, 6
    A = np.arange(rows * cols).reshape(rows, cols)
    B = np.rot90(A.T if transpose else A, k)        # the grid numbered another way round
    relabel = np.empty(rows * cols, np.int64)
    relabel[B.ravel()] = np.arange(rows * cols)     # old vertex -> new index
    F = relabel[grid_faces(rows, cols)]
    G = infer_grid(F, rows * cols)
    assert G is not None and sorted(G.shape) == sorted((rows, cols))
    # G is a grid of the new labels: its faces are exactly F's
    quads = {frozenset(q) for q in np.stack([G[:-1, :-1], G[:-1, 1:], G[1:, 1:], G[1:, :-1]], -1)
             .reshape(-1, 4).tolist()}
    assert quads == {frozenset(f) for f in F.tolist()}


def test_non_grids_are_not_grids():
    for n in (4, 5, 6):
        star = vertex_star(n, n_positions=1)
        G = infer_grid(star.faces, star.n_vertices)
        if n == 4:       # a star of four quads is the 2x2-face grid
            assert G is not None and G.shape == (3, 3)
        else:
            assert G is None, n
    # a 4 x 4-face grid with a hole (the central face removed): four corners, not a rectangle of faces
    F = grid_faces(5, 5)
    holed = np.delete(F, 12, axis=0)
    assert infer_grid(holed, 25) is None
    # two grids side by side (disconnected), an L shape, a cylinder, unused vertices
    two = np.vstack([grid_faces(3, 3), grid_faces(3, 3) + 9])
    assert infer_grid(two, 18) is None
    L = np.delete(grid_faces(4, 4), [7, 8], axis=0)
    assert infer_grid(L, 16) is None
    F = grid_faces(3, 5)
    cyl = (F // 5) * 4 + (F % 5) % 4                    # glue column 4 onto column 0: 12 vertices
    assert infer_grid(cyl, 12) is None
    assert infer_grid(grid_faces(3, 3), 10) is None


def test_submeshes_of_a_shuffled_grid_have_grid_origins():
    rng = np.random.default_rng(7)
    F2, perm = _shuffle(grid_faces(5, 5), 25, rng)
    sub = find_submeshes(F2, 25)
    assert sub.grid_shape == (5, 5)
    assert sorted(map(tuple, sub.origin.tolist())) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    ref = find_submeshes(grid_faces(5, 5), 25, (5, 5))
    assert {frozenset(perm[r].tolist()) for r in sub.index} == {frozenset(r.tolist()) for r in ref.index}


def test_certificate_of_a_shuffled_miura_matches_the_original():
    seq = miura_ori(4, 4, n_positions=4)
    rng = np.random.default_rng(1)
    F2, perm = _shuffle(seq.faces, seq.n_vertices, rng)
    inv = np.argsort(perm)
    P2 = np.empty_like(seq.positions)
    P2[:, inv] = seq.positions                       # new vertex inv[v] holds old vertex v
    a = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=1e-6)
    b = certify_sequence(P2, F2, None, tol=1e-6)
    assert a.verdict == b.verdict == "flexible"
    assert b.grid_shape == (5, 5)
    assert sorted(s.origin for s in b.submeshes) == sorted(s.origin for s in a.submeshes)
    assert b.flexibility_defect == pytest.approx(a.flexibility_defect, rel=0.5, abs=1e-12)


def test_cli_certify_obj_without_grid_comment(tmp_path):
    seq = miura_ori(4, 4, n_positions=3)
    write_obj_folder(tmp_path / "objs", MeshSequence(seq.positions, seq.faces, None))
    assert "grid_shape" not in (tmp_path / "objs" / "position_000.obj").read_text()
    p = subprocess.run([sys.executable, "-m", "qmm", "certify", str(tmp_path / "objs"), "--quiet", "--tol", "1e-6",
                        "--report", str(tmp_path / "c.md")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    md = (tmp_path / "c.md").read_text()
    assert "| grid | (5, 5) |" in md
    assert "| (0, 0) |" in md and "| (1, 1) |" in md and "-1)" not in md
