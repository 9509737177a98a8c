"""Shape first, positions second: a refined catalogue mesh certifies flexible at the default tol (issue 9 item 7).

qmm.pipelines.flexion.shape_first_refinement refines M_0 alone by Catmull-Clark and flexes the refined mesh
with it held (continuation); the certificate is algebra.certificate's at its DEFAULT tol (1e-8 rad).
Catmull-Clark on a grid is a tensor product of one curve rule, so a translational net refines to a
translational net (checked here independently: its mixed differences vanish), which flexes.
"""
import numpy as np
import pytest

from algebra.certificate import DEFAULT_TOL, certify_sequence
from algebra.isometry import isometry_errors
from numeric.catalog import t_net, translational_net, voss_net
from numeric.errors import MeshError
from qmm.pipelines.flexion import shape_first_refinement, subdivided_reference


def _mixed_difference(X, grid_shape):
    G = X.reshape(*grid_shape, 3)
    return float(np.abs(G - G[:, :1] - G[:1, :] + G[:1, :1]).max())


def test_refined_translational_net_certifies_flexible_at_default_tol():
    seq = translational_net(3, 3, seed=1, n_positions=5)
    run = shape_first_refinement(seq, 1)
    assert run.success
    pr = run.pipeline
    fine = subdivided_reference(seq, 1)
    assert fine.V.shape[0] == 49 and _mixed_difference(fine.V, fine.grid_shape) < 1e-14   # still translational
    P = pr.sequence.positions
    assert np.array_equal(P[pr.reference], fine.V)                    # the refined mesh itself is what flexes
    assert pr.base_distance == 0.0 and pr.input_length_error <= 1e-12
    assert isometry_errors(np.concatenate([fine.V[None], P]), pr.sequence.faces).E_max <= 1e-12
    assert float(np.abs(P - P[pr.reference]).max()) > 1e-2             # it moves
    assert pr.verdict == "flexible" and pr.certificate.tol == DEFAULT_TOL
    assert not pr.partial_motion
    # an independent certificate of the written positions agrees
    c = certify_sequence(P, pr.sequence.faces, pr.sequence.grid_shape, velocities=pr.sequence.velocities,
                         accelerations=pr.sequence.accelerations)
    assert c.verdict == "flexible" and c.flexibility_defect < DEFAULT_TOL


def test_refined_t_net_certifies_flexible():
    run = shape_first_refinement(t_net(3, 4, n_positions=5), 1)
    assert run.success and run.pipeline.verdict == "flexible" and run.pipeline.e_max <= 1e-12
    assert run.pipeline.base_distance == 0.0


def test_refined_voss_net_is_rigid_and_nothing_is_claimed():
    """Catmull-Clark does not keep a Voss net a Voss net: the refined 3x3 net is rigid to first order, the
    continuation cannot start, and there is no pipeline result (nothing certified, nothing written)."""
    run = shape_first_refinement(voss_net(3, 3, n_positions=4), 1)
    assert not run.success and run.pipeline is None
    assert "rigid to first order" in run.solver.reason


def test_bad_arguments():
    seq = translational_net(3, 3, seed=1, n_positions=3)
    for kw in ({"rounds": 0}, {"reference": 5}, {"n_positions": 1}):
        with pytest.raises(MeshError):
            shape_first_refinement(seq, **kw)


def test_cli_refine_shape_first_writes_a_flexible_refined_mesh(tmp_path, capsys):
    """`qmm refine --shape-first` on a translational net (the user's path): the written file is the refined
    mesh's flexion, an independent certificate of the file says flexible at the default tol."""
    import json
    from numeric import read_sequence, write_npz
    from qmm.cli import main
    src, out = tmp_path / "in.npz", tmp_path / "fine.npz"
    write_npz(src, translational_net(3, 3, seed=1, n_positions=5))
    assert main(["refine", str(src), "--shape-first", "-o", str(out), "-q"]) == 0
    rec = json.loads((tmp_path / "fine.certificate.json").read_text())
    fine = read_sequence(out)
    assert fine.n_vertices == 49 and rec["verdict"] == "flexible" and rec["base_distance"] == 0.0
    c = certify_sequence(fine.positions, fine.faces, fine.grid_shape)
    assert c.verdict == "flexible"
    assert rec["summary"] in capsys.readouterr().out
    write_npz(src, voss_net(3, 3, n_positions=4))                      # refined Voss net: rigid, exit 1
    out2 = tmp_path / "fine2.npz"
    assert main(["refine", str(src), "--shape-first", "-o", str(out2), "-q"]) == 1
    assert not out2.exists() and "does not flex" in capsys.readouterr().err
