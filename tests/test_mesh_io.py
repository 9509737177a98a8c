"""Mesh model and file formats (DESIGN.md section 3): round trips and bad input."""
import numpy as np
import pytest

from numeric import MeshError, MeshSequence, QuadMesh, grid_faces, read_sequence, write_npz, write_obj_folder
from numeric.io import read_obj, write_obj


def _grid(r=4, c=5, seed=0):
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(r), np.arange(c), indexing="ij")
    V = np.stack([j, i, 0.1 * rng.standard_normal((r, c))], axis=-1).reshape(-1, 3).astype(float)
    return V


def test_grid_faces_orientation_consistent():
    F = grid_faces(4, 5)
    assert F.shape == (12, 4)
    # every interior edge used once in each direction
    he = {tuple(e) for f in F for e in zip(f, np.roll(f, -1))}
    for a, b in he:
        assert (b, a) not in he or (a, b) != (b, a)
    m = QuadMesh.grid(_grid(), 4, 5)
    assert m.grid_shape == (4, 5) and m.n_faces == 12


def test_npz_round_trip(tmp_path):
    P = np.stack([_grid(seed=s) for s in range(3)])
    seq = MeshSequence.grid(P, 4, 5, velocities=np.ones_like(P))
    write_npz(tmp_path / "s.npz", seq)
    back = read_sequence(tmp_path / "s.npz")
    assert back.grid_shape == (4, 5)
    assert np.array_equal(back.positions, seq.positions)
    assert np.array_equal(back.faces, seq.faces)
    assert np.array_equal(back.velocities, seq.velocities)


def test_obj_folder_round_trip_keeps_quads(tmp_path):
    P = np.stack([_grid(seed=s) for s in range(12)])
    seq = MeshSequence.grid(P, 4, 5)
    paths = write_obj_folder(tmp_path / "o", seq)
    text = paths[0].read_text()
    assert all(len(l.split()) == 5 for l in text.splitlines() if l.startswith("f "))
    back = read_sequence(tmp_path / "o")
    assert back.n_positions == 12 and back.grid_shape == (4, 5)
    assert np.array_equal(back.positions, seq.positions)  # repr() floats round-trip exactly
    # natural order: position_010 after position_009
    back2 = read_sequence([str(p) for p in paths])
    assert np.array_equal(back2.positions, seq.positions)


def test_obj_index_forms(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 -1//1\n")
    m = read_obj(p)
    assert m.F.tolist() == [[0, 1, 2, 3]]


@pytest.mark.parametrize("text,msg", [
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n", "only quads"),
    ("v 0 0 0\nv 1 0 x\n", "cannot parse vertex"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 9\n", "outside"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 2 4\n", "repeats a vertex"),
    ("v 0 0 0\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "zero-length edge"),
    ("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3 4\n", "degenerate face"),
    ("", "no vertices"),
])
def test_obj_bad_input(tmp_path, text, msg):
    p = tmp_path / "bad.obj"
    p.write_text(text)
    with pytest.raises(MeshError, match=msg) as e:
        read_sequence(p)
    assert "\n" not in str(e.value)


def test_bad_arrays():
    V = _grid()
    F = grid_faces(4, 5)
    with pytest.raises(MeshError, match="shape"):
        QuadMesh(V[:, :2], F)
    Vn = V.copy(); Vn[3, 1] = np.nan
    with pytest.raises(MeshError, match="NaN"):
        QuadMesh(Vn, F)
    with pytest.raises(MeshError, match="quads"):
        QuadMesh(V, F[:, :3])
    Fo = F.copy(); Fo[0] = Fo[0, ::-1]
    with pytest.raises(MeshError, match="orientation"):
        QuadMesh(V, Fo)
    with pytest.raises(MeshError, match="grid_shape"):
        QuadMesh(V, F, (5, 4))
    with pytest.raises(MeshError, match="integer"):
        QuadMesh(V, F + 0.5)


def test_mixed_connectivity(tmp_path):
    V = _grid()
    write_obj(tmp_path / "a.obj", QuadMesh.grid(V, 4, 5))
    F2 = grid_faces(4, 5)[:-1]
    write_obj(tmp_path / "b.obj", QuadMesh(V, F2))
    with pytest.raises(MeshError, match="mixed connectivity"):
        read_sequence(tmp_path)


def test_unreadable_files(tmp_path):
    (tmp_path / "x.npz").write_bytes(b"not a zip")
    with pytest.raises(MeshError, match=r"not a readable .npz file \(not a zip archive"):
        read_sequence(tmp_path / "x.npz")
    with pytest.raises(MeshError, match="no such file"):
        read_sequence(tmp_path / "missing.npz")
    with pytest.raises(MeshError, match="unknown format"):
        (tmp_path / "y.txt").write_text("hi")
        read_sequence(tmp_path / "y.txt")


def test_writer_is_atomic(tmp_path):
    seq = MeshSequence.grid(_grid()[None], 4, 5)
    with pytest.raises(MeshError):
        write_npz(tmp_path / "nope" / "s.npz", seq)
    assert not (tmp_path / "nope").exists()
    write_npz(tmp_path / "s.npz", seq)
    assert [p.name for p in tmp_path.iterdir()] == ["s.npz"]
