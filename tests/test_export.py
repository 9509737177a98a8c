"""Exports (numeric.export): each format round-trips; glTF checked by readers it shares no code with."""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from numeric import MeshError, MeshSequence, catalog, grid_faces, read_sequence
from numeric.export import (check_sequence_path, read_fold, read_gltf, write_fold, write_gif, write_gltf,
                            write_obj_sequence, write_sequence)
from numeric.export.edges import edge_fold_angles, mesh_edges

FLOAT32_REL = 2e-7       # float32 has a 2^-23 ~ 1.2e-7 relative spacing: glTF coordinates round to it


@pytest.fixture(scope="module")
def seq():
    return catalog.get("voss_net", rows=4, cols=5, n_positions=7, seed=2)


@pytest.fixture(scope="module")
def skew():
    return catalog.get("strip_2xn", n=5, n_positions=6, seed=1)


def _scale(s):
    return float(np.abs(s.positions).max())


def test_obj_one_file_per_position_round_trip(seq, tmp_path):
    paths = write_obj_sequence(tmp_path / "flex.obj", seq)
    assert [p.name for p in paths[:2]] == ["flex_000.obj", "flex_001.obj"] and len(paths) == seq.n_positions
    back = read_sequence([str(p) for p in paths])
    np.testing.assert_array_equal(back.positions, seq.positions)     # repr() floats: exact
    np.testing.assert_array_equal(back.faces, seq.faces)
    assert back.grid_shape == seq.grid_shape
    folder = write_obj_sequence(tmp_path / "objs", seq)
    assert read_sequence(tmp_path / "objs").positions.shape == seq.positions.shape and len(folder) == 7


@pytest.mark.parametrize("suffix", [".gltf", ".glb"])
def test_gltf_round_trip(seq, skew, tmp_path, suffix):
    for s in (seq, skew):
        path = write_gltf(tmp_path / f"m{suffix}", s)
        back = read_gltf(path)
        np.testing.assert_array_equal(back.faces, s.faces)
        assert back.grid_shape == s.grid_shape
        assert np.abs(back.positions - s.positions).max() <= 4 * FLOAT32_REL * _scale(s)


def test_gltf_read_by_pygltflib(seq, tmp_path):
    pygltflib = pytest.importorskip("pygltflib")
    path = write_gltf(tmp_path / "m.glb", seq)
    g = pygltflib.GLTF2().load(str(path))
    blob = g.binary_blob()
    prim = g.meshes[0].primitives[0]
    assert len(prim.targets) == seq.n_positions            # one morph target per position
    assert g.meshes[0].extras["targetNames"][3] == "position 3"

    def acc(i):
        a = g.accessors[i]
        v = g.bufferViews[a.bufferView]
        n = {"VEC3": 3, "SCALAR": 1}[a.type]
        dt = {pygltflib.FLOAT: np.float32, pygltflib.UNSIGNED_INT: np.uint32}[a.componentType]
        return np.frombuffer(blob, dt, a.count * n, (v.byteOffset or 0) + (a.byteOffset or 0)).reshape(a.count, n)

    base = acc(prim.attributes.POSITION)
    for k in (0, 3, seq.n_positions - 1):
        Pk = base + acc(prim.targets[k]["POSITION"])
        assert np.abs(Pk - seq.positions[k]).max() <= 4 * FLOAT32_REL * _scale(seq)
        a = g.accessors[prim.targets[k]["POSITION"]]
        assert np.allclose(a.min, acc(prim.targets[k]["POSITION"]).min(0)) and a.max is not None
    tri = acc(prim.indices).reshape(-1, 3)
    assert tri.shape[0] == 2 * seq.n_faces
    anim = g.animations[0]
    assert anim.channels[0].target.path == "weights" and anim.channels[0].target.node == 0
    times = acc(anim.samplers[0].input).ravel()
    weights = acc(anim.samplers[0].output).reshape(seq.n_positions, seq.n_positions)
    assert np.all(np.diff(times) > 0)
    np.testing.assert_array_equal(weights, np.eye(seq.n_positions))   # at key k: exactly position k


def _validator_js():
    """A node + gltf-validator (npm) to run, or None."""
    node = shutil.which("node")
    if node is None:
        return None
    for root in (Path(__file__).resolve().parents[1] / ".ci" / "node_modules",):
        if (root / "gltf-validator" / "package.json").exists():
            return node, root
    try:
        out = subprocess.run([node, "-e", "console.log(require.resolve('gltf-validator'))"], capture_output=True,
                             text=True, timeout=30)
    except OSError:
        return None
    return (node, Path(out.stdout.strip()).parents[1]) if out.returncode == 0 else None


@pytest.mark.parametrize("suffix", [".gltf", ".glb"])
def test_khronos_gltf_validator(seq, skew, tmp_path, suffix):
    found = _validator_js()
    if found is None:
        pytest.skip("no node + gltf-validator (npm install gltf-validator; .ci/run installs it when npm exists)")
    node, modules = found
    script = ("const v = require(process.argv[1]); const fs = require('fs');"
              "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])))"
              ".then(r => console.log(JSON.stringify(r.issues))).catch(e => {console.error(e); process.exit(3);});")
    for s in (seq, skew):
        path = write_gltf(tmp_path / f"m{suffix}", s)
        out = subprocess.run([node, "-e", script, str(modules / "gltf-validator"), str(path)], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        issues = json.loads(out.stdout)
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]


def test_fold_round_trip_and_fields(seq, tmp_path):
    path = write_fold(tmp_path / "m.fold", seq)
    d = json.loads(path.read_text())
    for key in ("vertices_coords", "faces_vertices", "edges_vertices", "edges_assignment", "edges_foldAngle",
                "file_frames"):
        assert key in d
    assert len(d["file_frames"]) == seq.n_positions - 1
    assert all(f["frame_parent"] == 0 and f["frame_inherit"] for f in d["file_frames"])
    E, EF = mesh_edges(seq.faces)
    assert len(d["edges_vertices"]) == E.shape[0]
    assert {a for a, f in zip(d["edges_assignment"], EF[:, 1]) if f < 0} == {"B"}
    back = read_fold(path)
    np.testing.assert_array_equal(back.positions, seq.positions)      # JSON keeps float64 exactly
    np.testing.assert_array_equal(back.faces, seq.faces)
    assert back.grid_shape == seq.grid_shape
    for fr in [d] + d["file_frames"]:      # sign of the angle and the M/V letter agree (FOLD spec)
        for a, ang in zip(fr["edges_assignment"], fr["edges_foldAngle"]):
            assert (a == "V") == (ang > 0) and (a == "M") == (ang < 0)


def test_fold_angle_convention_valley_is_positive():
    # two unit squares in z = 0 with normals +z; lifting the far edge folds them towards the normals
    F = grid_faces(2, 3)
    V = np.array([[x, y, 0.0] for y in (0, 1) for x in (0, 1, 2)])
    E, EF = mesh_edges(F)
    inner = np.flatnonzero(EF[:, 1] >= 0)
    assert inner.size == 1
    assert edge_fold_angles(V, F)[inner[0]] == pytest.approx(0.0, abs=1e-12)
    t = 0.3
    Vv = V.copy()
    Vv[[2, 5], 0], Vv[[2, 5], 2] = 1 + np.cos(t), np.sin(t)          # up: valley
    assert edge_fold_angles(Vv, F)[inner[0]] == pytest.approx(np.degrees(t))
    Vv[[2, 5], 2] = -np.sin(t)                                        # down: mountain
    assert edge_fold_angles(Vv, F)[inner[0]] == pytest.approx(-np.degrees(t))


def test_fold_reader_rejects_bad_files(tmp_path):
    p = tmp_path / "bad.fold"
    p.write_text(json.dumps({"vertices_coords": [[0, 0, 0]] * 3, "faces_vertices": [[0, 1, 2]]}))
    with pytest.raises(MeshError, match="quads"):
        read_fold(p)
    p.write_text("{not json")
    with pytest.raises(MeshError, match="JSON"):
        read_fold(p)


def test_gif_frames(seq, tmp_path):
    from PIL import Image, ImageChops
    path = write_gif(tmp_path / "m.gif", seq)
    with Image.open(path) as im:
        assert im.n_frames == seq.n_positions
        frames = []
        for k in (0, im.n_frames - 1):
            im.seek(k)
            frames.append(im.convert("L").copy())
    assert ImageChops.difference(*frames).getbbox() is not None      # the mesh moved between first and last


def test_write_sequence_dispatch(seq, tmp_path):
    for suf in (".npz", ".gltf", ".glb", ".fold", ".gif"):
        paths = write_sequence(tmp_path / f"x{suf}", seq)
        assert paths == [tmp_path / f"x{suf}"] and paths[0].stat().st_size > 0
    assert read_sequence(tmp_path / "x.npz").positions.shape == seq.positions.shape
    assert len(write_sequence(tmp_path / "x.obj", seq)) == seq.n_positions
    one = MeshSequence(seq.positions[:1], seq.faces, seq.grid_shape)
    assert write_sequence(tmp_path / "one.obj", one) == [tmp_path / "one.obj"]
    with pytest.raises(MeshError, match="unknown output format"):
        check_sequence_path(tmp_path / "x.txt")
    with pytest.raises(MeshError, match="does not exist"):
        check_sequence_path(tmp_path / "nowhere" / "x.npz")
    assert not (tmp_path / "x.txt").exists()
