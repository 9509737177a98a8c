"""Every pipeline ends in a certificate (issue 9 items 1, 3, 7): `qmm flex`, `qmm refine`, `qmm demo`
certify what they produce at the certifier's DEFAULT tol (1e-8 rad) and write OUT.certificate.json."""
import json

import numpy as np
import pytest

import numeric.catalog as cat
from numeric import MeshSequence, read_sequence, write_npz
from numeric.metrics import isometry_metrics
from numeric.starts import random_skew_grid, second_position
from qmm.cli import main


def _input(tmp_path, seq, name="in.npz"):
    p = tmp_path / name
    write_npz(p, seq)
    return p


def _record(out):
    path = out.with_name(out.name[:-4] + ".certificate.json")
    assert path.exists()
    return json.loads(path.read_text())


def _length_error_to(V, seq):
    P = np.concatenate([np.asarray(V)[None], seq.positions])
    return isometry_metrics(P, seq.faces, reference=0).emax


@pytest.mark.parametrize("name,kw", [("t_net", dict(rows=3, cols=4)), ("miura_ori", dict(rows=3, cols=3))])
def test_flex_handle_keeps_the_input_and_certifies(tmp_path, capsys, name, kw):
    mesh = cat.get(name, n_positions=1, velocities=False, **kw)
    src = _input(tmp_path, MeshSequence(mesh.positions[:1], mesh.faces, mesh.grid_shape))
    out = tmp_path / "out.npz"
    assert main(["flex", str(src), "--method", "handle", "-n", "8", "-o", str(out), "-q"]) == 0
    line = capsys.readouterr().out.strip()
    seq = read_sequence(out)
    d = _record(out)
    assert _length_error_to(mesh.positions[0], seq) <= 1e-12          # isometric to the input itself
    assert d["base_distance"] == 0.0 and not d["base_moved"]
    assert np.array_equal(seq.positions[d["reference"]], mesh.positions[0])
    assert d["verdict"] == "flexible" and d["certificate"]["tol"] == 1e-8
    assert d["certificate"]["verdict"] == "flexible"
    assert d["n_positions"] == seq.n_positions and d["summary"] in line
    assert f"N = {seq.n_positions}" in line and "verdict flexible" in line and "defect" in line


def _recertified(out):
    """The written sequence certified again, independently of the pipeline's record."""
    from algebra.certificate import certify_sequence
    seq = read_sequence(out)
    return certify_sequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities,
                            accelerations=seq.accelerations)


def test_flex_interpolate_exact_pair_certifies(tmp_path, capsys):
    """Two positions of an exactly flexible mesh (3.5.3, every mesh free): flexible at 1e-8."""
    ends = cat.get("translational_net", rows=3, cols=3, n_positions=2, velocities=False)
    src = _input(tmp_path, ends)
    out = tmp_path / "interp.npz"
    assert main(["flex", str(src), "--method", "interpolate", "-n", "8", "-o", str(out), "-q"]) == 0
    d = _record(out)
    assert d["verdict"] == "flexible", d["summary"]
    assert d["certificate"]["tol"] == 1e-8 and d["E_max"] <= 1e-12
    assert _recertified(out).verdict == "flexible"
    assert "verdict flexible" in capsys.readouterr().out


def test_flex_interpolate_random_skew_pair_writes_the_verdict_it_got(tmp_path):
    """A random skew 3x3 pair (made 2nd-order flexible and isometric at LM precision): the
    pipeline writes its best sequence with the certificate's own verdict, which an independent
    certificate of the written file confirms (never a flexible claim not earned)."""
    M, Mp, _ = second_position(random_skew_grid(3, 3, seed=4), t=0.6)
    src = _input(tmp_path, MeshSequence(np.stack([M.V, Mp.V]), M.F, M.grid_shape))
    out = tmp_path / "interp.npz"
    assert main(["flex", str(src), "--method", "interpolate", "-n", "12", "-o", str(out), "-q"]) == 0
    d = _record(out)
    again = _recertified(out)
    assert d["verdict"] == d["certificate"]["verdict"] == again.verdict
    assert d["base_moved"] and d["base_distance"] > 0          # 3.5.3 frees the given meshes
    if d["verdict"] != "flexible":
        assert again.flexibility_defect > 1e-8 and d["stop"].startswith("stop")


def test_refine_one_round_writes_the_certificate_it_got(tmp_path, capsys):
    """One round of refinement of a catalogue mesh, polished with the shape free and certified
    at the default tol; the record's verdict is the written file's own."""
    src = _input(tmp_path, cat.miura_ori(2, 2, n_positions=4))
    out = tmp_path / "fine.npz"
    assert main(["refine", str(src), "--rounds", "1", "-o", str(out), "--tol", "1e-6", "-q"]) == 0
    d = _record(out)
    fine = read_sequence(out)
    assert fine.n_vertices == 25 and d["n_positions"] == fine.n_positions
    assert d["certificate"]["tol"] == 1e-8 and d["base_distance"] is None
    assert d["verdict"] == _recertified(out).verdict
    assert d["summary"] in capsys.readouterr().out


def test_no_certify_skips_and_says_so(tmp_path, capsys):
    src = _input(tmp_path, cat.miura_ori(2, 2, n_positions=4))
    out = tmp_path / "fine.npz"
    assert main(["refine", str(src), "-o", str(out), "--tol", "1e-6", "--no-certify", "-q"]) == 0
    d = _record(out)
    assert d["verdict"] == "not certified" and d["certificate"] is None and d["rounds"] == []
    assert "verdict not certified" in capsys.readouterr().out


def test_output_over_the_input_is_refused(tmp_path, capsys):
    src = _input(tmp_path, cat.miura_ori(2, 2, n_positions=4), "same.npz")
    before = src.read_bytes()
    assert main(["refine", str(src), "-o", str(src), "-q"]) == 2
    assert capsys.readouterr().err.startswith("qmm: error:") and src.read_bytes() == before


def test_demo_flexes_its_own_mesh_and_certifies(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-q"]) == 0
    d = json.loads((out / "certificate.json").read_text())
    given = read_sequence(out / "mesh.npz").positions[0]
    seq = read_sequence(out / "flexion.npz")
    assert d["verdict"] == "flexible" and not d["base_moved"]
    assert np.array_equal(seq.positions[d["reference"]], given)
    assert _length_error_to(given, seq) <= 1e-12
    assert (out / "flexion.png").stat().st_size > 0 and (out / "certificate.md").exists()
    assert "verdict flexible" in capsys.readouterr().out


def test_flex_writes_by_suffix_with_html_report_and_collision_check(tmp_path, capsys):
    """`--out` by suffix (a GLB here), the HTML report beside it, and the collision check of the
    certified sequence in the certificate JSON and the summary line (on by default)."""
    from numeric.export import read_any
    mesh = cat.get("miura_ori", rows=3, cols=3, n_positions=1, velocities=False)
    src = _input(tmp_path, MeshSequence(mesh.positions[:1], mesh.faces, mesh.grid_shape))
    out = tmp_path / "out.glb"
    assert main(["flex", str(src), "--method", "handle", "-n", "6", "-o", str(out), "-q"]) == 0
    line = capsys.readouterr().out
    assert out.exists() and (tmp_path / "out.report.html").exists()
    d = json.loads((tmp_path / "out.certificate.json").read_text())
    assert d["certificate"]["collisions"]["status"] == "collision-free" and "collision-free" in line
    back = read_any(out)
    assert back.positions.shape == (d["n_positions"], mesh.positions.shape[1], 3)
    html = (tmp_path / "out.report.html").read_text()
    assert "plotly" in html.lower() and "<script src=\"http" not in html     # self-contained


def test_flex_unknown_output_suffix_is_refused_before_work(tmp_path, capsys):
    mesh = cat.get("miura_ori", rows=3, cols=3, n_positions=1, velocities=False)
    src = _input(tmp_path, MeshSequence(mesh.positions[:1], mesh.faces, mesh.grid_shape))
    assert main(["flex", str(src), "--method", "handle", "-o", str(tmp_path / "out.xyz"), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qmm: error:") and "unknown output format" in err and len(err.strip().splitlines()) == 1
    assert not any(p.name.startswith("out") for p in tmp_path.iterdir())
