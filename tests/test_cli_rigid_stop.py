"""`qmm refine --rigid-stop` (numeric.refine, rigid_stop): a round whose positions are proved first-order
rigid after its positions stage ends there, and the command says so (flex goal NOT reached); the flag is
refused on the class and shape-first routes, before any work, and writes nothing."""
import numpy as np

from numeric import read_sequence, write_npz
from numeric.catalog import vertex_star
from numeric.metrics import isometry_metrics
from qmm.cli import main


def test_rigid_stop_round_is_reported_and_written(tmp_path, capsys):
    src, out = tmp_path / "star.npz", tmp_path / "o.npz"
    write_npz(src, vertex_star(5, seed=4, planar=False, n_positions=4))
    assert main(["refine", str(src), "--rigid-stop", "--out", str(out), "-q"]) == 0
    err = capsys.readouterr().err
    assert "round 1 stopped: first-order rigid" in err and "flex goal NOT reached" in err
    seq = read_sequence(out)
    assert seq.n_vertices == 11 + 15 + 5              # one Catmull-Clark round: V + E + F of the 5-quad star
    assert isometry_metrics(seq.positions, seq.faces).emax < 1e-3


def test_rigid_stop_is_refused_on_other_routes(tmp_path, capsys):
    src, out = tmp_path / "star.npz", tmp_path / "o.npz"
    write_npz(src, vertex_star(5, seed=4, planar=False, n_positions=3))
    for route in (["--voss"], ["--shape-first"], ["--in-class", "tnet"]):
        assert main(["refine", str(src), "--rigid-stop", *route, "--out", str(out)]) == 2
        assert "--rigid-stop applies to the default LM route" in capsys.readouterr().err
    assert not out.exists()
