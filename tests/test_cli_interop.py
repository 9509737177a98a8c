"""CLI: qmm catalog, qmm export, qmm certify --html, -q everywhere, progress names its stage."""
from __future__ import annotations

import argparse

import numpy as np
import pytest

from numeric import catalog, read_sequence
from numeric.export import read_fold, read_gltf
from qmm.cli import COMMANDS, build_parser, main
from slow_marks import SLOW_CATALOGUE, slow_if


def test_catalog_lists_every_class(capsys):
    assert main(["catalog"]) == 0
    out = capsys.readouterr().out
    for name in catalog.names():
        assert name in out
    assert "rigid control" in out and "parameters:" in out


@pytest.mark.parametrize("name", slow_if(catalog.names(), SLOW_CATALOGUE))
def test_catalog_writes_each_class_with_its_flexion(name, tmp_path, capsys):
    out = tmp_path / f"{name}.npz"
    assert main(["catalog", name, "--out", str(out), "-n", "5"]) == 0
    seq = read_sequence(out)
    ref = catalog.get(name, n_positions=5)
    np.testing.assert_array_equal(seq.positions, ref.positions)
    np.testing.assert_array_equal(seq.faces, ref.faces)
    assert name in capsys.readouterr().out


def test_catalog_parameters_and_errors(tmp_path, capsys):
    out = tmp_path / "m.fold"
    assert main(["catalog", "miura_ori", "--out", str(out), "--set", "rows=5", "--set", "cols=6", "-n", "4"]) == 0
    assert read_fold(out).grid_shape == (6, 7)          # rows, cols of faces; grid_shape counts vertices
    assert main(["catalog", "nope", "--out", str(tmp_path / "x.npz")]) == 2
    assert main(["catalog", "miura_ori", "--out", str(tmp_path / "x.txt")]) == 2
    assert main(["catalog", "miura_ori", "--out", str(tmp_path / "x.npz"), "--set", "bogus=1"]) == 2
    assert main(["catalog", "miura_ori", "--out", str(tmp_path / "x.npz"), "--set", "rows"]) == 2
    err = capsys.readouterr().err
    assert err.count("qmm: error:") == 4 and "Traceback" not in err
    assert not any(p.name.startswith("x.") for p in tmp_path.iterdir())


def test_export_between_formats(tmp_path, capsys):
    src = tmp_path / "t.npz"
    assert main(["catalog", "t_net", "--out", str(src), "-n", "6", "-q"]) == 0
    ref = read_sequence(src)
    assert main(["export", str(src), "--to", "glb", "--out", str(tmp_path / "t.glb")]) == 0
    assert main(["export", str(tmp_path / "t.glb"), "--to", "fold", "--out", str(tmp_path / "t.fold")]) == 0
    assert main(["export", str(tmp_path / "t.fold"), "--to", "obj", "--out", str(tmp_path / "objs")]) == 0
    back = read_sequence(tmp_path / "objs")
    assert np.abs(back.positions - ref.positions).max() < 1e-6 * np.abs(ref.positions).max()
    np.testing.assert_array_equal(back.faces, ref.faces)
    assert main(["export", str(src), "--to", "gif", "--out", str(tmp_path / "t.gif"), "-q"]) == 0
    assert (tmp_path / "t.gif").stat().st_size > 0
    assert read_gltf(tmp_path / "t.glb").positions.shape == ref.positions.shape
    assert "-> glb" in capsys.readouterr().out


def test_export_refuses_bad_output_before_reading(tmp_path, capsys):
    src = tmp_path / "t.npz"
    main(["catalog", "miura_ori", "--out", str(src), "-n", "3", "-q"])
    before = src.read_bytes()
    assert main(["export", str(src), "--to", "npz", "--out", str(src)]) == 2          # never the input
    assert main(["export", str(src), "--to", "gltf", "--out", str(tmp_path / "t.glb")]) == 2
    assert main(["export", str(src), "--to", "fold", "--out", str(tmp_path / "no" / "t.fold")]) == 2
    assert main(["export", str(tmp_path / "missing.npz"), "--to", "fold", "--out", str(tmp_path / "t.fold")]) == 2
    assert src.read_bytes() == before and not (tmp_path / "t.fold").exists()
    assert capsys.readouterr().err.count("qmm: error:") == 4


def test_certify_html(tmp_path, capsys):
    src = tmp_path / "m.npz"
    main(["catalog", "miura_ori", "--out", str(src), "-n", "6", "-q"])
    html = tmp_path / "r.html"
    assert main(["certify", str(src), "--html", str(html), "-q"]) == 0
    text = html.read_text(encoding="utf-8")
    assert "qmm-flexion" in text and "<h2>Theorem 3.2</h2>" in text and "qmm-verdict qmm-flexible" in text
    assert main(["certify", str(src), "--html", str(tmp_path / "no" / "r.html")]) == 2


def test_every_command_has_quiet():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    def leaves(name, p):          # a command with sub-commands (qmm design 3x3 / combescure): each of them
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            yield name, p
        for a in subs:
            for n, q in a.choices.items():
                yield from leaves(f"{name} {n}", q)
    for top, tp in sub.choices.items():
        for name, p in leaves(top, tp):
            opts = {o for a in p._actions for o in a.option_strings}
            assert {"-q", "--quiet"} <= opts, f"qmm {name} has no -q/--quiet"
    assert set(sub.choices) >= {"catalog", "export", "certify", "demo", "flex", "refine", "proofs"} & set(COMMANDS)


def test_progress_names_its_stage():
    import io
    from numeric.sequence.solve import _stage_callback
    from qmm.progress import Progress
    stream = io.StringIO()
    p = Progress("demo", stream=stream, every=0.0)
    for name in ("positions", "joint"):
        cb = _stage_callback(p, name)          # what the LM stages of numeric.sequence receive
        for k in (1, 2, 3):
            cb(k, 3, f"F={10.0 ** -k:.1e}")
    lines = stream.getvalue().splitlines()
    assert len(lines) == 6 and all(", stage " in ln and "iteration " in ln for ln in lines)
    assert {ln.split(", stage ")[1].split(":")[0] for ln in lines} == {"positions", "joint"}
    plain = []
    assert _stage_callback(lambda k, n, note="": plain.append(k), "joint") is not None
    quiet = io.StringIO()
    _stage_callback(Progress("demo", stream=quiet, quiet=True), "joint")(1, 3, "x")
    assert quiet.getvalue() == ""


@pytest.mark.parametrize("text,want", [
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 2 4\n", "face 1 repeats a vertex: [1, 2, 2, 4]"),
    ("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 9\n", "face 1 has a vertex index outside 1..4: [1, 2, 3, 9]"),
    ("v 0 0 0\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", "zero-length edge (1, 2) in face 1"),
])
def test_obj_messages_number_as_the_file(text, want, tmp_path, capsys):
    p = tmp_path / "bad.obj"
    p.write_text(text)
    assert main(["certify", str(p)]) == 2
    err = capsys.readouterr().err
    assert want in err and "1-based" in err


def test_array_messages_say_zero_based():
    from numeric import MeshError, QuadMesh
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    with pytest.raises(MeshError, match=r"face 0 repeats a vertex: \[0, 1, 1, 3\] \(numbers 0-based\)"):
        QuadMesh(V, np.array([[0, 1, 1, 3]]))


def test_demo_writes_the_html_report(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-q"]) == 0
    text = (out / "report.html").read_text(encoding="utf-8")
    assert "qmm-flexion" in text and "<h2>Levenberg-Marquardt cost history</h2>" in text
    assert "report.html" in capsys.readouterr().out
