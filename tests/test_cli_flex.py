"""`qmm flex` and `qmm demo`: exit codes, outputs written only on success."""
import numpy as np
import pytest

from numeric import MeshSequence, read_sequence, write_npz
from numeric.mesh import grid_faces
from qmm.cli import main

from conftest import miura_positions


@pytest.fixture
def miura_npz(tmp_path):
    p = tmp_path / "miura.npz"
    write_npz(p, MeshSequence(miura_positions([0.5]), grid_faces(4, 4), (4, 4)))
    return p


def test_flex_handle_writes_isometric_sequence(miura_npz, tmp_path, capsys):
    out = tmp_path / "out.npz"
    rc = main(["flex", str(miura_npz), "--method", "handle", "--positions", "8", "--out", str(out), "-q"])
    assert rc == 0
    line = capsys.readouterr().out
    assert "E_max" in line and "verdict" in line and "N = " in line
    seq = read_sequence(out)
    assert seq.n_positions >= 8
    with np.load(out) as z:
        assert float(z["emax"]) <= 1e-12 and str(z["verdict"]) == "flexible"
    assert (tmp_path / "out.certificate.json").exists()


def test_flex_failure_writes_nothing(tmp_path, capsys, skew_mesh):
    src = tmp_path / "rigid.npz"
    write_npz(src, MeshSequence(skew_mesh.V[None], skew_mesh.F, (4, 4)))
    out = tmp_path / "out.npz"
    rc = main(["flex", str(src), "--method", "extrapolate", "--positions", "4", "--out", str(out),
               "--iterations", "5", "-q"])
    assert rc == 1 and not out.exists() and not (tmp_path / "out.certificate.json").exists()
    assert "FAILED" in capsys.readouterr().err


@pytest.mark.parametrize("extra", [["--handle", "0", "5"], ["--handle", "0", "99"], ["--positions", "1"]])
def test_flex_bad_handle_input_exit_2(miura_npz, tmp_path, capsys, extra):
    out = tmp_path / "o.npz"
    rc = main(["flex", str(miura_npz), "--method", "handle", "--out", str(out), "-q", *extra])
    assert rc == 2 and not out.exists()
    err = capsys.readouterr().err
    assert err.startswith("qmm: error:") and len(err.strip().splitlines()) == 1


def test_flex_interpolate_needs_two_positions(miura_npz, tmp_path, capsys):
    rc = main(["flex", str(miura_npz), "--method", "interpolate", "--out", str(tmp_path / "o.npz")])
    assert rc == 2 and "two positions" in capsys.readouterr().err


@pytest.mark.parametrize("bad", ["nan", "shape", "triangles", "degenerate", "orientation"])
def test_flex_bad_mesh_exit_2(tmp_path, capsys, bad):
    P = miura_positions([0.5, 0.6])
    F = grid_faces(4, 4)
    if bad == "nan":
        P[0, 3, 1] = np.nan
    if bad == "shape":
        P = P[:, :, :2]
    if bad == "triangles":
        F = F[:, :3]
    if bad == "degenerate":
        P[:, 1] = P[:, 0]
    if bad == "orientation":
        F = F.copy()
        F[0] = F[0][::-1]
    src = tmp_path / "bad.npz"
    np.savez(src, positions=P, faces=F)
    rc = main(["flex", str(src), "--method", "interpolate", "--out", str(tmp_path / "o.npz")])
    assert rc == 2
    assert capsys.readouterr().err.startswith("qmm: error:")


def test_demo_writes_mesh_flexion_and_picture(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "-q"]) == 0
    for name in ("mesh.npz", "flexion.npz", "flexion.png", "certificate.json", "certificate.md"):
        assert (out / name).stat().st_size > 0
    seq = read_sequence(out / "flexion.npz")
    assert len(list((out / "flexion_obj").glob("*.obj"))) == seq.n_positions >= 20
    from numeric.metrics import isometry_metrics
    assert isometry_metrics(seq.positions, seq.faces).emax <= 1e-12
