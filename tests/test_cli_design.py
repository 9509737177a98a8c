"""`qmm design 3x3` and `qmm design combescure`: outputs, certificates, exit codes."""
import json

import numpy as np
import pytest

from numeric import read_sequence
from qmm.cli import main


def test_design_3x3_writes_mesh_flexion_and_certificate(tmp_path, capsys):
    out = tmp_path / "lc.npz"
    rc = main(["design", "3x3", "--type", "linear_conjugate", "--seed", "7", "--positions", "9", "--out", str(out),
               "-q"])
    assert rc == 0
    line = capsys.readouterr().out
    assert "verdict flexible" in line and "N 9" in line and "defect" in line
    seq = read_sequence(out)
    assert seq.n_positions == 9 and seq.grid_shape == (4, 4)
    cert = json.loads((tmp_path / "lc.certificate.json").read_text())
    assert cert["verdict"] == "flexible"
    with np.load(out) as z:
        sectors = z["sectors"]
    # the designed angles, given back as an initial guess (degrees), give the same design
    src = tmp_path / "angles.json"
    src.write_text(json.dumps({"sectors_deg": np.degrees(sectors).ravel().tolist()}))
    out2 = tmp_path / "again.npz"
    assert main(["design", "3x3", "--type", "linear_conjugate", "--angles", str(src), "--positions", "5",
                 "--out", str(out2), "-q"]) == 0
    with np.load(out2) as z:
        assert np.max(np.abs(z["sectors"] - sectors)) < 1e-9


@pytest.mark.parametrize("argv, msg", [
    (["--type", "voss", "--positions", "1"], "--positions"),
    (["--type", "voss", "--out", "x.txt"], ".npz"),
    (["--type", "nonsense"], "unknown 3x3 design type"),
])
def test_design_3x3_bad_input(tmp_path, capsys, argv, msg):
    if "--out" not in argv:
        argv = argv + ["--out", str(tmp_path / "o.npz")]
    try:
        rc = main(["design", "3x3"] + argv)
    except SystemExit as exc:          # argparse's own errors exit through the same one-line path
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.npz").exists()


def test_design_3x3_bad_angles_file(tmp_path, capsys):
    src = tmp_path / "a.json"
    src.write_text(json.dumps({"sectors": [1.0] * 15}))
    rc = main(["design", "3x3", "--type", "voss", "--angles", str(src), "--out", str(tmp_path / "o.npz")])
    assert rc == 2 and "16 numbers" in capsys.readouterr().err
    binary = tmp_path / "b.json"
    binary.write_bytes(b"PK\x03\x04\xf9\xfa")
    rc = main(["design", "3x3", "--type", "voss", "--angles", str(binary), "--out", str(tmp_path / "o.npz")])
    assert rc == 2 and "not a JSON" in capsys.readouterr().err


def test_design_combescure(tmp_path, capsys):
    src = tmp_path / "v.npz"
    assert main(["design", "3x3", "--type", "voss", "--seed", "3", "--positions", "6", "--out", str(src), "-q"]) == 0
    out = tmp_path / "p.npz"
    assert main(["design", "combescure", str(src), "--scale", "1.2,0.9,1", "1", "--out", str(out), "-q"]) == 0
    assert "verdict flexible" in capsys.readouterr().out
    a, b = read_sequence(src), read_sequence(out)
    assert a.n_positions == b.n_positions and not np.allclose(a.positions, b.positions)
    bad = tmp_path / "bad.npz"
    rc = main(["design", "combescure", str(src), "--scale", "1", "1,8,1", "--polylines", "1", "1",
               "--out", str(bad), "-q"])
    assert rc == 2 and "turn face" in capsys.readouterr().err and not bad.exists()
    rc = main(["design", "combescure", str(src), "--scale", "1", "x", "--out", str(bad)])
    assert rc == 2 and not bad.exists()
