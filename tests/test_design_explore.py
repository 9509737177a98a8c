"""Optimisation-driven exploration (paper 4.3.3): partial-class constraints as LM energies, the
T-net conditions, and `qmm design explore` (Fig. 19 at 3x3 size)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from numeric.design.partial import (CVerticalPolylines, PartialConstraints, constrain_mesh, grid_polylines,
                                    grid_sector_angles, tnet_conditions)
from numeric.mesh import MeshSequence, grid_faces


def bumpy_grid(n, m, seed=0):
    u, v = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, m), indexing="ij")
    rng = np.random.default_rng(seed)
    z = 0.35 * np.exp(-(u ** 2 + v ** 2)) + 0.1 * u * v + 0.03 * rng.standard_normal(u.shape)
    return np.stack([u + 0.1 * v ** 2, v + 0.08 * u ** 2, z], -1).reshape(-1, 3)


def test_vertical_polylines_jacobian_matches_differences():
    rng = np.random.default_rng(1)
    X = np.arange(20 * 3).reshape(20, 3)
    blk = CVerticalPolylines(grid_polylines((4, 5), "cols"), X)
    z = rng.standard_normal(60)
    c, vals = blk.evaluate(z, True)
    J = np.zeros((blk.n_residuals, 60))
    np.add.at(J, (blk.rows, blk.cols), vals)
    h = 1e-6
    Jn = np.stack([(blk.residuals(z + h * e) - blk.residuals(z - h * e)) / (2 * h) for e in np.eye(60)], 1)
    assert np.max(np.abs(J - Jn)) < 1e-8


@pytest.mark.parametrize("family", ["rows", "cols"])
def test_constrain_mesh_reaches_planar_faces_and_vertical_polylines(family):
    V = bumpy_grid(4, 5, seed=2)
    F = grid_faces(4, 5)
    r = constrain_mesh(V, F, (4, 5), PartialConstraints(planar=True, vertical=family))
    assert r.max_constraints["c_planar"] < 1e-10 and r.max_constraints["c_vertical"] < 1e-10
    assert 0 < r.moved < 0.2                                   # a near-projection, not a drift
    rep = tnet_conditions(r.V, (4, 5))
    assert rep.planarity < 1e-9
    assert (rep.vertical_rows if family == "rows" else rep.vertical_cols) < 1e-9
    # not imposed: the other family and the trapezoids
    assert (rep.vertical_cols if family == "rows" else rep.vertical_rows) > 1e-3 and not rep.is_tnet


def test_tnet_conditions_on_known_classes():
    from numeric import catalog
    from numeric.design import design_3x3
    s = catalog.t_net(3, 3, seed=0, n_positions=2, velocities=False)
    assert tnet_conditions(s.positions[0], s.grid_shape).is_tnet          # a surface of revolution is a T-net
    d = design_3x3("voss", seed=0, n_positions=3)
    rep = tnet_conditions(d.sequence.positions[0], (4, 4))
    assert not rep.is_tnet and any("trapezoidal" in f for f in rep.failed)


def test_explore_restore_by_type_gives_a_certified_mechanism_that_is_not_a_tnet():
    """Fig. 19 at 3x3 size: planar faces + vertical column polylines (about half of a T-net), then
    flexibility restored in the angles (orthodiagonal, the type of T-nets): flexible, not a T-net,
    the failing condition named."""
    from qmm.design_explore import ExploreRequest, explore_design
    V = bumpy_grid(4, 4)
    seq = MeshSequence(V[None], grid_faces(4, 4), (4, 4))
    cons = PartialConstraints(planar=True, vertical="cols")
    run = explore_design(seq, ExploreRequest(cons, n_positions=8, restore="orthodiagonal"))
    assert run.constrained_tnet.planarity < 1e-9 and run.constrained_tnet.vertical_cols < 1e-9
    assert run.pipeline.verdict == "flexible"
    assert not run.tnet.is_tnet and any("trapezoidal" in f for f in run.tnet.failed)
    X = grid_sector_angles(run.partial.V)
    Y = grid_sector_angles(run.pipeline.sequence.positions[0])
    assert np.max(np.abs(X - Y)) < 0.5                         # the nearest design, not an unrelated one


def _qmm(*args, cwd):
    return subprocess.run([sys.executable, "-m", "qmm", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_design_explore(tmp_path):
    """Bad constraints: one line, exit 2, nothing written; a restore that works (seed 0) writes the
    mesh and the record with the T-net conditions."""
    import os
    from numeric.io import write_npz
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    seq = MeshSequence(bumpy_grid(4, 4, seed=0)[None], grid_faces(4, 4), (4, 4))
    write_npz(tmp_path / "in.npz", seq)
    p = _qmm("design", "explore", str(tmp_path / "in.npz"), "--constraints", "planar,nonsense", "--out",
             str(tmp_path / "o.npz"), cwd=root)
    assert p.returncode == 2 and p.stderr.startswith("qmm: error:") and "nonsense" in p.stderr
    assert not (tmp_path / "o.npz").exists()
    p = _qmm("design", "explore", str(tmp_path / "in.npz"), "--constraints", "planar,vertical-cols",
             "--restore", "orthodiagonal", "-n", "8", "-q", "--out", str(tmp_path / "o.npz"), cwd=root)
    assert p.returncode == 0, p.stderr
    assert "verdict flexible" in p.stdout and "not a T-net" in p.stdout
    rec = json.loads((tmp_path / "o.certificate.json").read_text())
    assert rec["context"]["explore"]["certified_tnet"]["is_tnet"] is False


def test_cli_design_explore_refuses_bad_restore_before_work(tmp_path):
    import os
    from numeric.io import write_npz
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    write_npz(tmp_path / "in.npz", MeshSequence(bumpy_grid(4, 5)[None], grid_faces(4, 5), (4, 5)))
    for cons, restore, msg in (("vertical-cols", "voss", "planar faces"), ("planar", "voss", "4x4 vertex grid"),
                               ("planar", "nope", "unknown 3x3 design type")):
        p = _qmm("design", "explore", str(tmp_path / "in.npz"), "--constraints", cons, "--restore", restore,
                 "--out", str(tmp_path / "o.npz"), cwd=root)
        assert p.returncode == 2 and msg in p.stderr and "partial-class" not in p.stderr   # no LM ran
    assert not (tmp_path / "o.npz").exists()


def test_explore_handle_route_keeps_a_flexible_t_net_flexible():
    """4.3.3's handle route on a mesh that already flexes (a 4x4-face discrete surface of revolution,
    planar constraint): the held continuation certifies it as it is (notes/design2.md measured the
    free-base route moving such a T-net off the flexible set: inconclusive, planarity 2.3e-4)."""
    from numeric import catalog
    from qmm.design_explore import ExploreRequest, explore_design
    s = catalog.t_net(4, 4, seed=1, n_positions=2, velocities=False)
    seq = MeshSequence(s.positions[:1], s.faces, s.grid_shape)
    run = explore_design(seq, ExploreRequest(PartialConstraints(planar=True), n_positions=6))
    pr = run.pipeline
    assert pr is not None and pr.verdict == "flexible" and pr.certificate.tol == 1e-8
    assert pr.base_distance == 0.0 and run.tnet.is_tnet                        # held: still the T-net
    assert np.abs(run.partial.V - s.positions[0]).max() < 1e-9                 # the constraints held already
    assert any("flexes with it held" in n for n in run.notes)


def test_explore_handle_route_frees_a_rigid_constrained_mesh():
    """A constrained bumpy grid is rigid: the held continuation stops, the free route runs (and says so)."""
    from qmm.design_explore import HELD_RIGID_NOTE, ExploreRequest, explore_design
    seq = MeshSequence(bumpy_grid(4, 4, seed=1)[None], grid_faces(4, 4), (4, 4))
    run = explore_design(seq, ExploreRequest(PartialConstraints(planar=True, vertical="cols"), n_positions=4,
                                             iterations=20))
    assert HELD_RIGID_NOTE in run.notes
    assert run.pipeline is None or run.pipeline.base_distance > 0.0
