"""numeric.translational_refine and qmm.pipelines.class_refine.class_refinement: a refinement that stays in a
flexible class (Table 1 rows 16b, 16d) certifies flexible at the certifier's default tol; class membership
and the distance to the Catmull-Clark refinement are checked here, independently of the fit."""
import numpy as np
import pytest

from algebra.certificate import DEFAULT_TOL, certify_sequence
from algebra.isometry import isometry_errors
from numeric.catalog import strip_2xn, translational_net
from numeric.errors import MeshError
from numeric.linkage import fold_angles
from numeric.motion import partial_motion
from numeric.translational_refine import fit_translational_net
from qmm.pipelines.class_refine import class_refinement
from qmm.pipelines.flexion import subdivided_reference


def _mixed_difference(X, grid_shape):
    """Largest |X(i+1,j+1) - X(i+1,j) - X(i,j+1) + X(i,j)| over the bbox diagonal (0: a translational net)."""
    G = X.reshape(*grid_shape, 3)
    d = G[1:, 1:] - G[1:, :-1] - G[:-1, 1:] + G[:-1, :-1]
    return float(np.linalg.norm(d, axis=-1).max() / np.linalg.norm(X.max(0) - X.min(0)))


def _profile_planes(X, grid_shape):
    """(smallest singular value / largest of the column increments, of the row increments, |n_a . n_b|):
    both profiles planar and their planes orthogonal for a flexible translational net."""
    G = X.reshape(*grid_shape, 3)
    out = []
    normals = []
    for D in (G[1:, 0] - G[:-1, 0], G[0, 1:] - G[0, :-1]):
        _, s, Vt = np.linalg.svd(D)
        out.append(s[-1] / s[0])
        normals.append(Vt[-1])
    return out[0], out[1], abs(float(normals[0] @ normals[1]))


def _kabsch_distance(X, T):
    A = X - X.mean(0)
    U, _, Vt = np.linalg.svd(A.T @ (T - T.mean(0)))
    R = Vt.T @ np.diag([1, 1, np.sign(np.linalg.det(Vt.T @ U.T))]) @ U.T
    return float(np.linalg.norm(A @ R.T + T.mean(0) - T, axis=1).max() / np.linalg.norm(T.max(0) - T.min(0)))


def test_a_translational_net_fits_itself():
    s = translational_net(3, 4, seed=2, n_positions=3)
    f = fit_translational_net(s.positions[1], s.grid_shape)
    assert f.distance < 1e-10
    fl = f.flexion(3)
    assert np.abs(fl.positions[0] - f.positions).max() < 1e-12


def test_refined_planar_strip_in_the_translational_class_certifies_flexible():
    coarse = strip_2xn(6, seed=3, planar=True, n_positions=5)       # a small row 16c
    run = class_refinement(coarse, 1, classes=("translational",))
    pr = run.pipeline
    assert run.solver.chosen.name == "translational"
    assert pr.verdict == "flexible" and pr.certificate.tol == DEFAULT_TOL and pr.e_max <= 1e-12
    P, F, gs = pr.sequence.positions, pr.sequence.faces, pr.sequence.grid_shape
    assert gs == (5, 13) and pr.base_distance == 0.0
    T = subdivided_reference(coarse, 1).V
    assert _mixed_difference(T, gs) > 1e-3                           # CC(M_0) itself is not in the class
    for X in P:                                                      # every position is in the class
        assert _mixed_difference(X, gs) < 1e-12
        sa, sb, cos_ab = _profile_planes(X, gs)
        assert sa < 1e-12 and sb < 1e-12 and cos_ab < 1e-9
    assert isometry_errors(P, F).E_max < 1e-12
    _, psi = fold_angles(P, F)
    assert np.ptp(psi, axis=0).max() > 0.1                           # a real flexion: the folds change
    assert not partial_motion(P, gs).partial                          # of the whole mesh, not of blocks
    d = _kabsch_distance(P[0], T)                                    # distance to CC(M_0), recomputed
    assert d < 5e-2 and abs(d - run.solver.chosen.distance) < 1e-9
    c = certify_sequence(P, F, gs)                                   # the positions alone, certified again
    assert c.verdict == "flexible" and c.flexibility_defect < DEFAULT_TOL


def test_bad_input():
    seq = strip_2xn(3, seed=0, n_positions=3)
    with pytest.raises(MeshError):
        class_refinement(seq, 0)
    with pytest.raises(MeshError, match="classes"):
        class_refinement(seq, 1, classes=("moebius",))
    with pytest.raises(MeshError):
        fit_translational_net(np.zeros((4, 3)), (2, 2))


def test_cli_refine_in_class_writes_a_flexible_refined_mesh(tmp_path, capsys):
    """`qmm refine --in-class` on a skew strip the class does not contain (the user's path): the written
    file is the fitted net's flexion, an independent certificate of the file says flexible at the default
    tol; a class that does not fit (a Voss net needs 4 x 4 vertices) exits 1, writing nothing."""
    import json
    from numeric import MeshSequence, read_sequence, write_npz
    from numeric.mesh import grid_faces
    from qmm.cli import main
    src, out = tmp_path / "in.npz", tmp_path / "fine.npz"
    write_npz(src, strip_2xn(5, seed=7, n_positions=4))
    assert main(["refine", str(src), "--in-class", "-o", str(out), "-q"]) == 0
    rec = json.loads((tmp_path / "fine.certificate.json").read_text())
    fine = read_sequence(out)
    assert fine.n_vertices == 5 * 11 and rec["verdict"] == "flexible"
    chosen = rec["context"]["in_class"]         # the nearest of every class fitted (tnet for this strip)
    dists = {c["name"]: c["distance"] for c in rec["context"]["candidates"] if c["distance"] is not None}
    assert "translational" in dists and dists[chosen] == min(dists.values())
    d = dists[chosen]
    T = subdivided_reference(read_sequence(src), 1).V
    assert abs(_kabsch_distance(fine.positions[0], T) - d) < 1e-9
    c = certify_sequence(fine.positions, fine.faces, fine.grid_shape)
    assert c.verdict == "flexible"
    assert f"{chosen} net (planar faces) at distance" in capsys.readouterr().out
    one = read_sequence(src)                   # one row of faces: refined, too small for a Voss net
    write_npz(src, MeshSequence(one.positions[:, :12], grid_faces(2, 6), (2, 6)))
    out2 = tmp_path / "fine2.npz"
    assert main(["refine", str(src), "--in-class", "voss", "-o", str(out2), "-q"]) == 1
    assert not out2.exists() and "no flexible class fits" in capsys.readouterr().err
    assert main(["refine", str(src), "--in-class", "moebius", "-o", str(out2), "-q"]) == 2
    assert not out2.exists()


def test_a_candidate_whose_flexion_degenerates_is_a_named_outcome(monkeypatch):
    """Measured on table1 row 17b (an isogonal coarse 3x3): the nearest Voss net's flexion reaches a
    zero-length edge.  The nearest candidate that degenerates is skipped with a note, the next one is
    certified; when every candidate degenerates nothing is claimed (no traceback)."""
    import qmm.pipelines.class_refine as cr
    coarse = strip_2xn(6, seed=3, planar=True, n_positions=5)
    real = cr._FITTERS["translational"]

    def degenerate(*args):
        fit, per_round, evals = real(*args)

        class Broken:
            positions = fit.positions

            def flexion(self, n):
                raise MeshError("zero-length edge (1, 2) in face 0 (position 3)")
        return Broken(), per_round, evals

    monkeypatch.setitem(cr._FITTERS, "translational", degenerate)
    run = class_refinement(coarse, 1, classes=("translational",))
    assert run.pipeline is None and not run.success
    assert any("degenerates" in n and "zero-length edge" in n for n in run.notes)


def test_a_nearest_candidate_short_of_flexible_passes_to_the_next_class(monkeypatch):
    """Measured on table1 row 23r: the nearest net (a Voss net) is inconclusive (faces meeting at
    position 0).  The next class is then certified; a verdict is the certificate's either way."""
    import qmm.pipelines.class_refine as cr
    coarse = strip_2xn(6, seed=3, planar=True, n_positions=5)
    real_fit, real_cert = cr._FITTERS["translational"], cr._certified
    marked = []

    def nearest(*args):                    # the translational fit, claimed nearer than any other
        fit, per_round, evals = real_fit(*args)
        marked.append(fit)
        return fit, per_round, evals

    def certified(fit, n, options, solve, progress):
        out = real_cert(fit, n, options, solve, progress)
        if fit is marked[0]:
            from dataclasses import replace as _replace
            return _replace(out, verdict="inconclusive")
        return out

    monkeypatch.setitem(cr._FITTERS, "translational", nearest)
    monkeypatch.setitem(cr._FITTERS, "second", real_fit)
    monkeypatch.setattr(cr, "_certified", certified)
    monkeypatch.setattr(cr, "aligned_distance", lambda X, T: (0.0 if marked and X is marked[0].positions else 1.0, 0.0))
    run = class_refinement(coarse, 1, classes=("translational", "second"))     # ("second" is fitted first since
    #                                  small10: "translational" has a lower bound, the bounded classes come last)
    assert run.solver.chosen.name == "second" and run.pipeline.verdict == "flexible"
    assert any("translational net" in n and "inconclusive" in n and "next class" in n for n in run.notes)
