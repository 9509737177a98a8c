"""Type-free exploration (numeric.design.free), the conjugate type it found, and the classification
against every implemented type (numeric.design.classify).  Fixed seeds, measured outcomes."""
import numpy as np
import pytest

from algebra.certificate import certify_sequence
from numeric.design import design_3x3
from numeric.design.classify import classify_angles, cover_agreement, mobius_residual, type_residuals
from numeric.design.free import free_residuals, reject_free


@pytest.mark.parametrize("type_name,seed", [("voss", 1), ("chimera", 2), ("equimodular", 2)])
def test_the_free_system_holds_on_known_flexible_meshes(type_name, seed):
    """The 1 + 4K equations vanish at a designed mesh's own configurations (folds followed by the curve
    code), and a sector moved by 1e-4 breaks them: the formulation is a closure condition."""
    d = design_3x3(type_name, seed=seed, n_positions=10)
    w, z, v, u = (2 * np.arctan(t) for t in d.central.T)
    Y = np.concatenate([d.sectors.ravel(), w, v, u])
    assert np.max(np.abs(free_residuals(Y, d.psi))) < 1e-12
    Y[14] += 1e-4                               # s_lu of vertex (2,2): its relation and planarity move
    assert np.max(np.abs(free_residuals(Y, d.psi))) > 1e-6


def test_a_free_design_is_of_the_conjugate_type_and_certifies():
    """Seed 0 (measured, benchmarks/design_free.py): all four couplings elliptic, the covers over z and
    u agree, w and v related by one Moebius map along the flexion; no other type holds."""
    d = design_3x3("free", seed=0, n_positions=12)
    c = certify_sequence(d.sequence.positions, d.sequence.faces, (4, 4))
    assert c.verdict == "flexible"
    cl = classify_angles(d.sectors.ravel(), central=d.central)
    assert cl.holds == ("conjugate",)
    assert cl.covers["z"] < 1e-10 and cl.covers["u"] < 1e-10 and min(cl.covers["w"], cl.covers["v"]) > 1e-2
    assert cl.mobius["w-v"] < 1e-10 and cl.mobius["z-u"] > 1e-6
    assert all(k[0][0] == "elliptic" for k in cl.kinds)
    assert min(r for n, (r, _) in cl.types.items() if n != "conjugate") > 1e-2


def test_an_orthodiagonal_free_design_is_recognised_by_its_angle_distance():
    """Seed 4 (measured): the orthodiagonal system is 3.5e-8 at the free solution, but Newton moves the
    angles by < 1e-8 rad onto it: classified orthodiagonal."""
    d = design_3x3("free", seed=4, n_positions=8)
    cl = classify_angles(d.sectors.ravel())
    assert "orthodiagonal" in cl.holds and cl.distances["orthodiagonal"] < 1e-8


@pytest.mark.parametrize("seed", [3, pytest.param(5, marks=pytest.mark.slow)])   # seed 5: 2.4 s CPU
def test_conjugate_designs_have_a_moebius_pair_and_are_no_other_type(seed):
    d = design_3x3("conjugate", seed=seed, n_positions=12)
    a, b = d.params["covers"]
    cov = cover_agreement(d.sectors.ravel())
    assert max(cov[a], cov[b]) < 1e-10
    other = "w-v" if (a, b) == ("z", "u") else "z-u"
    assert mobius_residual(d.central)[other] < 1e-10
    res = type_residuals(d.sectors.ravel())
    assert res["conjugate"][0] < 1e-10
    assert min(r for n, (r, _) in res.items() if n != "conjugate") > 1e-3
    assert certify_sequence(d.sequence.positions, d.sequence.faces, (4, 4)).verdict == "flexible"


@pytest.mark.parametrize("type_name,seed", [("voss", 0), ("isogonal", 0), ("orthodiagonal", 0),
                                            ("linear_conjugate", 0), ("chimera", 0), ("linear_compound", 0)])
def test_designed_types_classify_as_themselves(type_name, seed):
    d = design_3x3(type_name, seed=seed, n_positions=4)
    assert type_name in classify_angles(d.sectors.ravel()).holds


def test_degenerate_vertices_are_refused():
    X = np.full(16, np.pi / 2)
    assert "degenerate" in reject_free(X)
    assert reject_free(design_3x3("voss", seed=0, n_positions=4).sectors.ravel()) is None


@pytest.mark.parametrize("seed", [pytest.param(0, marks=pytest.mark.slow), 4])   # seed 0: 2.3 s CPU
def test_anti_involutive_designs_are_orthodiagonal_with_opposite_involutions(seed):
    """Every vertex orthodiagonal, the two involution constants at every central fold opposite (so not
    the involutive type: its system is far from 0), a real flexion, certified."""
    from numeric.design.free import angle_conditions
    from numeric.design.stars import pair_coefficients
    d = design_3x3("orthodiagonal_anti", seed=seed, n_positions=8)
    X = d.sectors.ravel()
    assert np.max(np.abs(angle_conditions(X, involution="anti"))) < 1e-10
    S = X.reshape(4, 4)
    c = [pair_coefficients(S[b], k) for b, k in ((0, 0), (2, 3), (3, 2), (1, 1))]
    # z: x-constant (k02/k22) of (1,1) and y-constant (k20/k22) of (1,2)
    a, b = c[0][2] / c[0][0], c[3][1] / c[3][0]
    assert abs(a + b) < 1e-9 * abs(a) and abs(a) > 1e-3
    res = type_residuals(X)
    assert res["orthodiagonal"][0] > 1e-3 and res["orthodiagonal_anti"][0] < 1e-10
    assert np.ptp(d.psi) > 0.3
    assert certify_sequence(d.sequence.positions, d.sequence.faces, (4, 4)).verdict == "flexible"


def test_cli_free_design_names_the_types_that_hold(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), OPENBLAS_NUM_THREADS="1")
    out = tmp_path / "f.npz"
    r = subprocess.run([sys.executable, "-m", "qmm", "design", "3x3", "--type", "free", "--seed", "0", "-n", "6",
                        "--out", str(out), "-q"], capture_output=True, text=True, cwd=str(tmp_path), env=env)
    assert r.returncode == 0, r.stderr
    assert "of the implemented types: conjugate" in r.stdout and out.exists()
