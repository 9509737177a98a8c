"""`qmm remesh` and qmm.pipelines.remesh (paper 4.1): named outcomes, bad input, an end-to-end pair."""
import json

import numpy as np
import pytest

from numeric import MeshSequence, write_npz
from numeric.remesh import catenoid_helicoid_pair, revolution_deformation_pair
from qmm.cli import main
from qmm.pipelines.remesh import DONE, RemeshRequest, certified_remesh


@pytest.fixture
def cathel_npz(tmp_path):
    p = tmp_path / "cathel.npz"
    write_npz(p, catenoid_helicoid_pair(7, 7, grid_angle=0.4).as_sequence())
    return p


@pytest.fixture(scope="module")
def sphere_pair():
    return revolution_deformation_pair(13, 13, grid_angle=0.5, grid_shear=0.3, phi_range=(0.0, 1.2))


@pytest.mark.parametrize("argv, words", [
    (["--out", "o.npz"], "one of the arguments --planar --skew is required"),
    (["--planar", "--spacing", "-1", "--out", "o.npz"], "--spacing must be positive"),
    (["--planar", "--positions", "1", "--out", "o.npz"], "--positions must be at least 2"),
    (["--planar", "--out", "o.txt"], "o.txt"),
])
def test_bad_input_is_one_line_exit_2(argv, words, cathel_npz, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(["remesh", str(cathel_npz)] + argv)
    except SystemExit as exc:           # argparse's own usage errors exit 2 directly
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and words in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.startswith("qmm: error")]) == 1
    assert not (tmp_path / "o.npz").exists()


def test_a_pair_needs_two_positions(tmp_path, capsys):
    p = revolution_deformation_pair(5, 5)
    src = tmp_path / "three.npz"
    write_npz(src, MeshSequence(np.stack([p.V0, p.V1, p.V1]), p.F, p.grid_shape))
    assert main(["remesh", str(src), "--planar", "--out", str(tmp_path / "o.npz")]) == 2
    assert "exactly 2 positions" in capsys.readouterr().err


def test_impossible_pair_is_a_named_outcome(cathel_npz, tmp_path, capsys):
    """Catenoid / helicoid (Prop. 2.8 fails): 'remeshing impossible', the faces named, exit 1,
    nothing written."""
    out = tmp_path / "o.npz"
    rc = main(["remesh", str(cathel_npz), "--planar", "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and not out.exists() and not (tmp_path / "o.certificate.json").exists()
    assert "qmm remesh: remeshing impossible:" in err and "of 36 faces" in err
    assert "positive curvature" in err and "Traceback" not in err


@pytest.mark.parametrize("mode", ["--skew", "--planar"])
def test_end_to_end_small_pair_certifies_flexible_through_qmm_remesh(sphere_pair, mode, tmp_path, capsys):
    """Issue 15 item 6: a sphere patch and its rotational deformation (Fig. 7) through `qmm remesh`
    at the default tol: remeshed along meridians and parallels, interpolated close to Phi, then the
    discrete surface of revolution nearest M_0 flexed exactly to the one nearest M_n; the
    certificate says flexible, with both ends within 2e-3 of Phi / Phi' (measured 1.0e-3 .. 1.2e-3)."""
    from qmm.pipelines.remesh import IN_CLASSES, REVOLUTION
    src, out = tmp_path / "sphere.npz", tmp_path / "o.npz"
    write_npz(src, sphere_pair.as_sequence())
    rc = main(["remesh", str(src), mode, "--spacing", "0.15", "--positions", "8", "--out", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    cert = json.loads((tmp_path / "o.certificate.json").read_text())
    assert cert["certificate"]["verdict"] == "flexible"
    m = cert["context"]["remesh"]
    assert m["flexible_mesh"] == REVOLUTION
    c = m["certified"]
    assert c["verdict"] == "flexible" and c["E_max"] < 1e-12
    assert c["closeness_phi"]["max"] < 2e-3 and c["closeness_phi_prime"]["max"] < 2e-3
    assert c["planarity"]["max"] < 1e-12          # isosceles trapezoids, planar also for --skew
    assert m["interpolation"]["E_max"] <= 1e-4
    # notes/remesh4.md: the flexion is carried on beyond Phi (theta' < theta here) along the same exact
    # flexion; the closeness above is measured at the positions near Phi and Phi', which it names
    rev = m["revolution_fit"]
    assert rev["theta_extended_to"] is not None and abs(rev["theta_extended_to"]) > abs(rev["theta"][0])
    assert c["phi_index"] == rev["phi_index"] > 0 and c["phi_prime_index"] == rev["phi_prime_index"]
    cands = {k["class"]: k for k in m["in_class_candidates"]}
    assert set(cands) == set(IN_CLASSES)
    assert cands["revolution"]["verdict"] == "flexible"
    for k in set(IN_CLASSES) - {"revolution"}:  # measured (their cost) or the reason they do not fit
        assert "closeness_phi_max" in cands[k] or cands[k]["note"].startswith("no fit")
    assert "flexible" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("skew", [False, True])
def test_end_to_end_small_pair_with_the_shape_free_polish(sphere_pair, skew):
    """in_class='never' (the step 4 of notes/remesh2.md): remeshed, interpolated to E_max <= 1e-4
    close to Phi, polished with the shape free and certified; the verdict is whatever the
    certificate says (measured: rigid (interval) for both)."""
    run = certified_remesh(sphere_pair, RemeshRequest(skew=skew, spacing=0.15, n_positions=8, in_class="never"))
    assert run.outcome == DONE, run.reason
    m = run.metrics
    assert m["interpolation"]["E_max"] <= 1e-4
    assert m["interpolation"]["closeness_phi"]["max"] < 1e-3
    if not skew:
        assert m["interpolation"]["planarity"]["max"] < 1e-5
    assert run.pipeline.verdict in ("flexible", "rigid", "inconclusive")
    assert m["certified"]["verdict"] == run.pipeline.verdict
    assert m["flexible_mesh"] == "shape-free polish"
    assert json.dumps(m)      # the record is JSON-ready


@pytest.fixture(scope="module")
def small_sphere_pair():
    """The sphere pair on a 9 x 9 input grid (the obj_pair below): the fast suite's named outcomes."""
    return revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3, phi_range=(0.0, 1.2))


@pytest.mark.slow          # 4.8 s CPU; fast: the same on the 9 x 9 pair (1.8 s), below
def test_interpolation_not_converging_is_a_named_outcome(sphere_pair):
    """Without E_iso (lambda_len = lambda_vol = 0, Table 2's first row) the interpolated meshes
    are not isometric: 'interpolation not converging', with the E_max reached; no certificate."""
    from numeric.remesh.flexion import PLANAR_WEIGHTS
    from qmm.pipelines.remesh import NOT_CONVERGING
    run = certified_remesh(sphere_pair, RemeshRequest(spacing=0.15, n_positions=4,
                                                      weights=PLANAR_WEIGHTS.but(len=0.0, vol=0.0)))
    assert run.outcome == NOT_CONVERGING and run.pipeline is None
    assert "reached E_max" in run.reason and run.metrics["interpolation"]["E_max"] > 1e-4


def test_interpolation_not_converging_on_a_small_pair_is_a_named_outcome(small_sphere_pair):
    """test_interpolation_not_converging_is_a_named_outcome on the 9 x 9 pair (measured E_max 0.97)."""
    test_interpolation_not_converging_is_a_named_outcome(small_sphere_pair)


@pytest.mark.slow          # 7.8 s CPU; fast: the same on the 9 x 9 pair (4.5 s), below
def test_far_from_phi_is_a_named_outcome(sphere_pair):
    """A max_distance below what closeness (19) reaches (measured ~2e-5 of the diagonal before
    the polish) gives 'far from Phi' with the distance (certificate skipped to keep this fast)."""
    from qmm.pipelines import PipelineOptions
    from qmm.pipelines.remesh import FAR_FROM_PHI
    run = certified_remesh(sphere_pair, RemeshRequest(spacing=0.15, n_positions=4, max_distance=1e-9),
                           PipelineOptions(certify=False, polish=False))
    assert run.outcome == FAR_FROM_PHI and "from Phi" in run.reason
    assert run.metrics["certified"]["closeness_phi"]["max"] > 1e-9


def test_far_from_phi_on_a_small_pair_is_a_named_outcome(small_sphere_pair):
    """test_far_from_phi_is_a_named_outcome on the 9 x 9 pair (measured closeness 1.9e-4 > 1e-9)."""
    test_far_from_phi_is_a_named_outcome(small_sphere_pair)


def _write_obj(path, V, F, triangles=False):
    with open(path, "w") as f:
        for v in V:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for q in np.asarray(F) + 1:
            if triangles:
                f.write(f"f {q[0]} {q[1]} {q[2]}\nf {q[0]} {q[2]} {q[3]}\n")
            else:
                f.write(f"f {q[0]} {q[1]} {q[2]} {q[3]}\n")


@pytest.fixture
def obj_pair(tmp_path):
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3, phi_range=(0.0, 1.2))
    _write_obj(tmp_path / "a.obj", p.V0, p.F)
    _write_obj(tmp_path / "b.obj", p.V1, p.F)
    return p, tmp_path


@pytest.mark.parametrize("case, words", [
    ("fewer", "faces differ"),
    ("nan", "NaN"),
    ("triangles", "only quads"),
    ("three", "two .obj files, got 3"),
    ("one", "exactly 2 positions"),
])
def test_bad_obj_pairs_are_one_line_exit_2(case, words, obj_pair, capsys):
    """A new user's OBJ pair (notes/remesh4.md): mismatched connectivity, a NaN, triangles, three
    files, one file: `qmm: error: ...` (one line, exit 2) before any work, nothing written."""
    p, d = obj_pair
    b = d / "b_bad.obj"
    if case == "fewer":
        _write_obj(b, p.V1[:-9], p.F[:-8])
    elif case == "nan":
        V = p.V1.copy()
        V[3, 1] = np.nan
        _write_obj(b, V, p.F)
    elif case == "triangles":
        _write_obj(b, p.V1, p.F, triangles=True)
    paths = {"three": ["a.obj", "b.obj", "a.obj"], "one": ["a.obj"]}.get(case, ["a.obj", "b_bad.obj"])
    rc = main(["remesh", *[str(d / q) for q in paths], "--planar", "--out", str(d / "o.npz"), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and words in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.startswith("qmm: error")]) == 1
    assert not (d / "o.npz").exists() and not (d / "o.certificate.json").exists()


@pytest.mark.skipif(not __import__("os").path.isdir("/proc/self"), reason="needs Linux /proc")
def test_an_unwritable_out_folder_is_refused_before_any_work(obj_pair, capsys):
    """--out in /proc: os.access says yes to root there, the write fails (measured: after the whole
    pipeline); the probe refuses it first: without -q, the error is the only line (no stage's progress)."""
    _, d = obj_pair
    rc = main(["remesh", str(d / "a.obj"), str(d / "b.obj"), "--planar", "--out", "/proc/o.npz"])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot write in folder /proc" in err and "Traceback" not in err
    assert err.strip().splitlines() == [err.strip()]          # no pipeline stage started


def test_two_obj_files_are_a_pair(obj_pair, capsys):
    """`qmm remesh a.obj b.obj` (the help's 'two .obj files'; the parser took one path only):
    remeshed, the in-class flexion certified flexible, the input named in the certificate."""
    _, d = obj_pair
    out = d / "o.npz"
    rc = main(["remesh", str(d / "a.obj"), str(d / "b.obj"), "--skew", "--positions", "4", "--out", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    cert = json.loads((d / "o.certificate.json").read_text())
    assert cert["certificate"]["verdict"] == "flexible"
    assert cert["context"]["input"] == f"{d / 'a.obj'} {d / 'b.obj'}"
    m = cert["context"]["remesh"]["certified"]
    assert m["closeness_phi"]["max"] < 2e-3 and m["closeness_phi_prime"]["max"] < 2e-3


def test_a_translational_pair_certifies_flexible_in_the_translational_class():
    """Issue 15 item 5 with another class (notes/remesh4.md): a translational surface and its isometric
    deformation, remeshed along its conjugate (u, v) lines, then the translational net nearest M_0 flexed
    exactly to the one nearest M_n: flexible at the default tol, both ends within 2e-3 of Phi / Phi'
    (measured 1.1e-3 / 8.6e-4: the class's cost, nothing moved onto the surfaces)."""
    from numeric.remesh import translational_deformation_pair
    pair = translational_deformation_pair(13, 13, grid_angle=0.5, grid_shear=0.3)
    run = certified_remesh(pair, RemeshRequest(n_positions=8, in_class="translational"))
    assert run.outcome == DONE, run.reason
    m = run.metrics
    assert m["flexible_mesh"] == "translational net (in class)"
    assert [c["class"] for c in m["in_class_candidates"]] == ["translational"]
    assert run.pipeline.verdict == "flexible" and m["certified"]["E_max"] < 1e-12
    assert m["certified"]["closeness_phi"]["max"] < 2e-3 and m["certified"]["closeness_phi_prime"]["max"] < 2e-3
