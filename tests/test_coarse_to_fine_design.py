"""Coarse-to-fine from a design (issue 14 item 4, Fig. 18): a designed planar 3x3 goes through
`qmm refine` and the refined sequence certifies flexible at the certifier's default tol (1e-8 rad).

Two in-class routes (notes/design3.md says which types can go coarse-to-fine and why):
- a designed trapezoidal 3x3 realised as an axial T-net (`qmm design 3x3 --type trapezoidal --tnet`,
  numeric.design.tnet) through `qmm refine --shape-first` (Catmull-Clark keeps axial T-nets);
- a designed Voss 3x3 on the branch with equal opposite folds (`--params '{"branches": [1, 1, 1, 1]}'`)
  through `qmm refine --voss` (the Voss net closest to the Catmull-Clark refinement, its exact flexion).
Every file written is certified again here from the file alone.
"""
import json

import numpy as np
import pytest

from algebra.certificate import DEFAULT_TOL, certify_sequence
from algebra.isometry import isometry_errors
from numeric import read_sequence
from numeric.design import design_3x3
from numeric.design.partial import grid_sector_angles, tnet_conditions
from numeric.design.tnet import fit_axial_tnet, realise_tnet
from numeric.infinitesimal import infinitesimal_flexibility
from qmm.cli import main
from qmm.pipelines.flexion import subdivided_reference


def _axial_defects(X, grid_shape):
    """How far a grid is from an axial T-net, measured independently of numeric.design.tnet: the row
    polylines in parallel planes (largest |n_i x n| over the unit normals of the rows' best planes) and
    the column polylines in planes through one line (the column planes' normals all orthogonal to one
    direction: smallest singular value of the stacked normals)."""
    G = X.reshape(*grid_shape, 3)

    def plane(P):
        c = P.mean(0)
        _, s, Vt = np.linalg.svd(P - c)
        return Vt[-1], s[-1] / max(s[0], 1e-300), c

    rows = [plane(G[i]) for i in range(G.shape[0])]
    n0 = rows[0][0]
    row_par = max(float(np.linalg.norm(np.cross(r[0], n0))) for r in rows)
    row_flat = max(r[1] for r in rows)
    cols = [plane(G[:, j]) for j in range(G.shape[1])]
    N = np.array([c[0] for c in cols])
    axis_sv = float(np.linalg.svd(N, compute_uv=False)[-1])
    col_flat = max(c[1] for c in cols)
    return row_par, row_flat, col_flat, axis_sv


def test_designed_trapezoidal_is_realised_as_an_axial_t_net_with_its_angles():
    d = design_3x3("trapezoidal", seed=3, n_positions=6)
    t, fit = realise_tnet(d)
    P, F = t.sequence.positions, t.sequence.faces
    assert fit.residual < 1e-11
    for X in P:                                          # the designed angles, every position
        assert np.abs(grid_sector_angles(X) - d.sectors.ravel()).max() < 1e-10
    assert isometry_errors(P, F).E_max < 1e-12           # one mesh flexing
    for X in P:
        assert tnet_conditions(X, (4, 4)).is_tnet        # trapezoids, planar faces
        assert max(_axial_defects(X, (4, 4))) < 1e-9     # rows in parallel planes, columns through one axis
    c = certify_sequence(P, F, (4, 4))
    assert c.verdict == "flexible" and c.flexibility_defect < DEFAULT_TOL
    # the same angles with the design's unit lengths: the Catmull-Clark refinement is rigid to first
    # order; realised as an axial T-net it keeps one non-trivial infinitesimal flexion
    assert infinitesimal_flexibility(*_vf(subdivided_reference(d.sequence, 1))).n_nontrivial == 0
    fine = subdivided_reference(t.sequence, 1)
    assert infinitesimal_flexibility(*_vf(fine)).n_nontrivial == 1
    assert max(_axial_defects(fine.V, fine.grid_shape)) < 1e-9     # Catmull-Clark kept the form


def _vf(mesh):
    return mesh.V, mesh.F


def test_axial_t_net_fit_refuses_angles_of_another_type():
    d = design_3x3("voss", seed=0, n_positions=3)
    from numeric.errors import MeshError
    with pytest.raises(MeshError, match="no axial T-net"):
        fit_axial_tnet(d.sectors.ravel(), starts=3)


def _recertified(path):
    s = read_sequence(str(path))
    c = certify_sequence(s.positions, s.faces, s.grid_shape)
    return s, c


def test_designed_t_net_refines_shape_first_to_a_flexible_mesh(tmp_path, capsys):
    coarse, fine = tmp_path / "t.npz", tmp_path / "t_fine.npz"
    assert main(["design", "3x3", "--type", "trapezoidal", "--tnet", "--seed", "3", "--positions", "6",
                 "--out", str(coarse), "-q"]) == 0
    assert main(["refine", "--shape-first", str(coarse), "--out", str(fine), "-q"]) == 0
    out = capsys.readouterr().out
    assert "verdict flexible" in out
    s, c = _recertified(fine)
    assert s.positions.shape[1] == 49 and s.grid_shape == (7, 7)
    assert c.verdict == "flexible" and c.tol == DEFAULT_TOL and c.flexibility_defect < DEFAULT_TOL
    assert isometry_errors(s.positions, s.faces).E_max < 1e-10
    # the Catmull-Clark refinement of the designed T-net is the mesh that flexes (held: one position is it)
    M0 = subdivided_reference(read_sequence(str(coarse)), 1).V
    assert min(np.abs(X - M0).max() for X in s.positions) < 1e-12
    assert json.loads((tmp_path / "t_fine.certificate.json").read_text())


def test_designed_voss_net_refines_in_its_class_to_a_flexible_mesh(tmp_path, capsys):
    coarse, fine = tmp_path / "v.npz", tmp_path / "v_fine.npz"
    assert main(["design", "3x3", "--type", "voss", "--seed", "2", "--params", '{"branches": [1, 1, 1, 1]}',
                 "--positions", "4", "--out", str(coarse), "-q"]) == 0
    assert main(["refine", "--voss", str(coarse), "--out", str(fine), "-q"]) == 0
    assert "verdict flexible" in capsys.readouterr().out
    s, c = _recertified(fine)
    assert s.positions.shape[1] == 49
    assert c.verdict == "flexible" and c.tol == DEFAULT_TOL and c.flexibility_defect < DEFAULT_TOL
    G = s.positions[0].reshape(7, 7, 3)                  # still a Voss net: isogonal interior vertices
    cc = G[1:-1, 1:-1]
    e = [G[1:-1, 2:] - cc, G[2:, 1:-1] - cc, G[1:-1, :-2] - cc, G[:-2, 1:-1] - cc]
    ang = lambda a, b: np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))  # noqa: E731
    assert np.abs(ang(e[0], e[1]) - ang(e[2], e[3])).max() < 1e-10
    assert np.abs(ang(e[1], e[2]) - ang(e[3], e[0])).max() < 1e-10


@pytest.mark.parametrize("argv, msg", [
    (["design", "3x3", "--type", "voss", "--tnet"], "--tnet realises trapezoidal designs only"),
    (["design", "3x3", "--type", "voss", "--params", '{"branches": [2, 1, 1, 1]}'], "--params: branches"),
    (["design", "3x3", "--type", "voss", "--params", "[1]"], "--params must be a JSON object"),
])
def test_design_options_refused_before_work(tmp_path, capsys, argv, msg):
    out = tmp_path / "o.npz"
    assert main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert msg in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_refine_voss_and_shape_first_are_exclusive(tmp_path, capsys):
    src, out = tmp_path / "v.npz", tmp_path / "o.npz"
    assert main(["design", "3x3", "--type", "voss", "--seed", "1", "--positions", "3", "--out", str(src), "-q"]) == 0
    capsys.readouterr()
    assert main(["refine", "--voss", "--shape-first", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "give one" in err and len(err.strip().splitlines()) == 1 and not out.exists()
