"""numeric.helical_refine's continuation in log(r / r_0) (the flexion of a fitted helical lattice, module
docstring (*)): where the square root of a screw shift (*) leaves its domain along the way (a shift near 0), the
step is solved by Newton in all four unknowns instead of ending the family (before, user10's lattice flexed with
21 samples and "left its domain" with 4, so qmm.pipelines.class_refine passed a helical fit at 8.8e-4 over for a
Voss net at 3.6e-2: notes/user10.md), and a family that ends on both sides within FLEXION_STRETCH (turning points
of r) flexes over the part it reaches.  Paths that never left the domain keep their bits (an oracle copy of the
old loop).  Checked from the positions (every face's six vertex distances), independently of the closed forms."""
import numpy as np
import pytest

from numeric import QuadMesh
from numeric.catalog import perturb, t_net
from numeric.errors import MeshError
from numeric.helical_refine import (FLEXION_STRETCH, HelicalFit, _invariants, _newton, _tangent, fit_distances,
                                    helical_family, helical_positions)
from numeric.mesh import grid_faces

#: The helical fit of user10's nearly helical 10 x 10 lattice (perturbed 1e-2): its family nears a turning point
#: of r at log r = 0.3, where a continuation step of 0.1 / 21 left the domain.
NEAR_TURN = (1.0004235038222773, -0.3498336840753432, -0.12007963783789916, -0.07996204384057673,
             -0.2998941358022864)
#: A lattice whose family ends within FLEXION_STRETCH on both sides: r has a maximum and a minimum there (found by
#: a random search).
BOTH_END = (1.0, -1.905842145598095, 0.3493474104452475, 0.6775780987982372, 0.49317766658113216)
#: Helical fits of perturbed T-nets (seeds 0 and 1 at 1e-2): a screw shift near 0, where the shift's square root
#: left the domain along the family (before: "no stretch within the fold limit", or 4 samples flexed, 6 did not).
CROSSING = [(3.19633064501539, -0.0002842822628950954, 0.3893015524471169, 0.7760178449418258, 0.0011904244473945457),
            (3.4698427135234264, 0.00037808522186548845, -0.3859968505111425, -0.7001478930974471,
             0.00046835920494631324)]


def _old_family(r0, a, b, h, k, log_r):
    """helical_family before this change (verbatim loop): the oracle for paths that never left the domain."""
    c = _invariants(r0, a, b, h, k)
    sh, sk = (1.0 if h >= 0 else -1.0), (1.0 if k >= 0 else -1.0)
    log_r = np.asarray(log_r, dtype=np.float64)
    order = np.argsort(np.abs(log_r))
    out, der = np.zeros((log_r.size, 5)), np.zeros((log_r.size, 5))
    for side in (-1.0, 1.0):
        x, t_prev = np.array([a, b]), 0.0
        for idx in order:
            t = float(log_r[idx])
            if (t < 0) != (side < 0):
                continue
            steps = max(1, int(np.ceil(abs(t - t_prev) / 0.005)))
            for s in np.linspace(t_prev, t, steps + 1)[1:]:
                y = _newton(r0 * np.exp(s), x, c, sh, sk)
                x = y[:2]
            t_prev = t
            r = r0 * np.exp(t)
            sol = _newton(r, x, c, sh, sk) if t != 0 else np.array([a, b, h, k])
            out[idx] = np.concatenate([[r], sol])
            der[idx] = _tangent(r, sol)
    return out, der


def _fit(params, shape):
    X = helical_positions(*params, 0.2, 0.0, shape)
    return HelicalFit(shape, X, *fit_distances(X, X), 0, R=np.eye(3), origin=np.zeros(3),
                      params=(*params, 0.2, 0.0), skew=0.0)


def _face_distances(X, F):
    P = X[F]
    return np.stack([np.linalg.norm(P[:, a] - P[:, b], axis=1)
                     for a, b in ((0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3))], axis=1)


def _isometric(seq):
    d0 = _face_distances(seq.positions[0], seq.faces)
    return max(np.abs(_face_distances(X, seq.faces) - d0).max() for X in seq.positions)


@pytest.mark.parametrize("params", [(1.0, 0.35, 0.1, 0.05, 0.38), (1.3, 0.12, 0.3, 0.4, 0.06), NEAR_TURN])
def test_a_path_inside_the_domain_is_the_old_paths_bits(params):
    compared = 0
    for side in (FLEXION_STRETCH, -FLEXION_STRETCH):
        ts = np.linspace(0.0, side, 21)
        try:
            old = _old_family(*params, ts)
        except MeshError:                       # the old path left the domain on this side
            continue
        new = helical_family(*params, ts)
        assert np.array_equal(new[0], old[0]) and np.array_equal(new[1], old[1])
        compared += 1
    assert compared


def test_the_family_reaches_the_same_end_with_any_sample_count():
    with pytest.raises(MeshError):
        _old_family(*NEAR_TURN, np.linspace(0.0, 0.3, 4))                  # the bug: 4 samples "left the domain"
    fine, _ = helical_family(*NEAR_TURN, np.linspace(0.0, 0.3, 21))
    coarse, _ = helical_family(*NEAR_TURN, np.linspace(0.0, 0.3, 4))
    assert np.abs(coarse[-1] - fine[-1]).max() < 1e-12                      # the same lattice at log r = 0.3
    c0 = _invariants(*NEAR_TURN)
    for r, a, b, h, k in coarse:
        assert np.abs(_invariants(r, a, b, h, k) - c0).max() < 1e-13


@pytest.mark.parametrize("params", CROSSING)
def test_a_shift_near_zero_does_not_end_the_family(params):
    fit = _fit(params, (5, 6))
    for n in (4, 6, 11):
        seq = fit.flexion(n)
        assert _isometric(seq) < 1e-12
        assert np.abs(seq.positions[-1] - seq.positions[0]).max() > 1e-3
    ts = np.linspace(0.0, fit._stretch(), 11)
    with pytest.raises(MeshError):                                          # the old continuation ended here
        _old_family(*params, ts)
    fam, _ = helical_family(*params, ts)
    c0 = _invariants(*params)
    assert max(np.abs(_invariants(*p) - c0).max() for p in fam) < 1e-12 * np.abs(c0).max()   # Newton's acceptance


def test_a_family_that_ends_on_both_sides_flexes_over_the_part_it_reaches():
    fit = _fit(BOTH_END, (5, 6))
    for side in (FLEXION_STRETCH, -FLEXION_STRETCH):                        # it does end on both sides
        with pytest.raises(MeshError):
            helical_family(*BOTH_END, np.linspace(0.0, side, 21))
    stretch = fit._stretch()
    assert 0.0 < abs(stretch) < FLEXION_STRETCH
    seq = fit.flexion(6)
    assert seq.meta["parameter_values"][-1] == stretch
    assert _isometric(seq) < 1e-12
    assert np.abs(seq.positions[-1] - seq.positions[0]).max() > 1e-3       # it moves


def test_class_fit_keeps_a_nearly_helical_lattice_in_its_class():
    from qmm.pipelines.class_refine import class_fit
    base = t_net(10, 10, seed=0, n_positions=1)
    mesh = perturb(QuadMesh(helical_positions(1.0, 0.35, 0.12, 0.08, 0.3, 0.1, 0.0, base.grid_shape), base.faces,
                            base.grid_shape), 1e-2, seed=5)
    run = class_fit(mesh, classes=("voss", "helical"), n_positions=4)
    helical = next(c for c in run.solver.candidates if c.name == "helical")
    voss = next(c for c in run.solver.candidates if c.name == "voss")
    assert helical.distance < 1e-3 < 3e-2 < voss.distance                   # measured 8.8e-4 and 3.6e-2
    assert run.solver.chosen.name == "helical" and run.pipeline.verdict == "flexible"
    assert _isometric(run.pipeline.sequence) < 1e-12
