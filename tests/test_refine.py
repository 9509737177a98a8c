"""The coarse-to-fine pipeline (4.2): refine_sequence and `qmm refine`."""
import numpy as np
import pytest

from numeric import MeshError, MeshSequence, read_sequence, write_npz
from numeric.catalog import miura_ori, perturb, rigid_skew, vertex_star
from numeric.lm import LMOptions
from numeric.metrics import isometry_metrics
from numeric.refine import refine_sequence
from numeric.subdivision import subdivide_sequence
from qmm.cli import main


@pytest.fixture(scope="module")
def miura4():
    """Four exact positions of a Miura-ori 2x2 (9 vertices), with velocities."""
    return miura_ori(2, 2, n_positions=4)


def test_refine_restores_isometry_of_subdivided_miura(miura4):
    res = refine_sequence(miura4, rounds=1, tol=1e-6)
    assert res.success and res.sequence is not None
    assert res.sequence.n_vertices == 25 and res.sequence.n_positions == 4
    assert res.sequence.grid_shape == (5, 5)
    r = res.rounds[0]
    assert r.start_metrics.emax > 1e-3            # subdivision destroyed isometry ...
    m = isometry_metrics(res.sequence.positions, res.sequence.faces)
    assert m.emax <= 1e-6 and m.emax == pytest.approx(res.metrics.emax)   # ... optimisation restored it
    assert res.sequence.velocities is not None and res.sequence.accelerations is not None
    assert res.start_metrics.emax < 1e-12 and not res.warnings


def test_refine_irregular_vertex_star():
    star = vertex_star(6, seed=1, n_positions=4)
    res = refine_sequence(star, rounds=1, tol=1e-5)
    assert res.success, res.reason
    assert res.sequence.n_vertices == 37 and res.sequence.grid_shape is None
    assert isometry_metrics(res.sequence.positions, res.sequence.faces).emax <= 1e-5


def test_refine_planar_keeps_faces_planar():
    seq = miura_ori(2, 2, n_positions=3)
    res = refine_sequence(seq, rounds=1, planar=True, tol=1e-5)
    assert res.success, res.reason
    assert res.rounds[0].planarity is not None and res.rounds[0].planarity < 1e-3


def test_refine_warns_on_non_isometric_input(miura4):
    noisy = perturb(miura4, 1e-3, seed=2)
    res = refine_sequence(noisy, rounds=1, tol=1e-6, iterations=2, options=LMOptions(max_iterations=3))
    assert res.warnings and "starting E_max" in res.warnings[0]
    assert res.start_metrics.emax > 1e-4


def test_refine_failure_returns_no_sequence():
    """A rigid control refined with a 1-iteration budget cannot be isometric:
    no sequence, the reason says why."""
    rigid = rigid_skew(3, 3, n_positions=3, seed=0, noise=1e-2)
    res = refine_sequence(rigid, rounds=1, tol=1e-8, iterations=1, options=LMOptions(max_iterations=1))
    assert not res.success and res.sequence is None and "E_max" in res.reason
    assert res.positions.shape == (3, 49, 3)


def test_refine_bad_input(miura4):
    with pytest.raises(MeshError):
        refine_sequence(miura4, rounds=0)
    with pytest.raises(MeshError):
        refine_sequence(MeshSequence(miura4.positions[:1], miura4.faces, miura4.grid_shape), rounds=1)
    with pytest.raises(MeshError, match="refusing"):
        refine_sequence(miura4, rounds=3, memory_limit=10_000)


def test_subdivided_derivatives_are_the_derivatives_of_the_subdivided_flexion(miura4):
    """S is linear: the subdivided velocities equal d/dt of the subdivided positions
    (what refine_sequence starts from)."""
    h = 1e-6
    psi = np.asarray(miura4.meta["parameter_values"])[1]
    a = miura_ori(2, 2, t_range=(psi - h, psi + h), n_positions=2, velocities=False)
    fd = (subdivide_sequence(a).positions[1] - subdivide_sequence(a).positions[0]) / (2 * h)
    sub = subdivide_sequence(miura4)
    assert np.allclose(sub.velocities[1], fd, atol=1e-6)


def test_cli_refine_writes_only_on_success(miura4, tmp_path, capsys):
    src = tmp_path / "m.npz"
    write_npz(src, miura4)
    out = tmp_path / "fine.npz"
    assert main(["refine", str(src), "--rounds", "1", "--out", str(out), "--tol", "1e-6", "-q"]) == 0
    assert "E_max" in capsys.readouterr().out
    fine = read_sequence(out)
    assert fine.n_vertices == 25 and isometry_metrics(fine.positions, fine.faces).emax <= 1e-6
    out2 = tmp_path / "never.npz"
    rc = main(["refine", str(src), "--rounds", "1", "--out", str(out2), "--tol", "1e-14",
               "--iterations", "1", "-q"])
    assert rc == 1 and not out2.exists()
    assert "FAILED" in capsys.readouterr().err


def test_cli_refine_bad_input_exit_2(miura4, tmp_path, capsys):
    src = tmp_path / "m.npz"
    write_npz(src, MeshSequence(miura4.positions[:1], miura4.faces, miura4.grid_shape))
    rc = main(["refine", str(src), "--out", str(tmp_path / "o.npz"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("qmm: error:") and "at least 2 positions" in err
    write_npz(src, miura4)
    rc = main(["refine", str(src), "--rounds", "0", "--out", str(tmp_path / "o.npz"), "-q"])
    assert rc == 2


def test_cli_refine_irregular_gets_the_infinitesimal_count(tmp_path, capsys):
    """No algebraic certificate for an irregular mesh (Prop. 2.2 covers regular meshes only):
    the refined star is written with the verdict 'not certified' and its infinitesimal count."""
    star = vertex_star(6, seed=1, n_positions=4)
    src = tmp_path / "star.npz"
    write_npz(src, star)
    out = tmp_path / "fine.npz"
    assert main(["refine", str(src), "--out", str(out), "--tol", "1e-5", "-q"]) == 0
    text = capsys.readouterr().out
    assert "verdict not certified" in text and "Prop. 2.2" in text and "infinitesimal" in text
    import json
    d = json.loads((tmp_path / "fine.certificate.json").read_text())
    assert d["certificate"] is None and d["infinitesimal"]["irregular_vertices"] == 1


def test_refine_refuses_non_manifold_input(tmp_path, capsys):
    """Two quads sharing only a vertex (a bowtie): no Catmull-Clark, exit 2 from the CLI."""
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.1],
                  [2, 1, 0], [2, 2, 0.1], [1, 2, 0]], dtype=float)
    F = np.array([[0, 1, 2, 3], [2, 4, 5, 6]])
    P = np.stack([V, V + [0, 0, 0.01]])
    seq = MeshSequence(P, F)
    with pytest.raises(MeshError):
        refine_sequence(seq, rounds=1)
    src = tmp_path / "bowtie.npz"
    write_npz(src, seq)
    assert main(["refine", str(src), "--out", str(tmp_path / "o.npz"), "-q"]) == 2
    assert capsys.readouterr().err.startswith("qmm: error:")
