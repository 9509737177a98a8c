"""numeric.densify's midpoints in the frame of the derivatives' fixed face (dens9).

numeric.polish solves the derivatives with face f_0 fixed (c_fix (18)) while the positions keep their
solver's frames (17a's interpolation turns f_0 by about the chord): the midpoint is then the Hermite
interpolant seen from f_0 (quintic with accelerations), put half-way between the two frames.  Checked
here: exactness on a quartic curve (the chord fit of h and the quintic reproduce it), the derivatives'
fixed face found and the plain formula kept bit for bit where there is none, a polished catalogue flexion
(not a Table 1 input) moved by rigid motions: midpoints near the exact flexion, the polish from them in
fewer steps to the same goals, and row 17a's count-first loop (verdict, N, premises; E_max not worse).
"""
from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from numeric import MeshSequence
from numeric.catalog import translational_net
from numeric.densify import _half_rotation, densify, fixed_face, insert_between
from numeric.metrics import isometry_metrics
from numeric.rigid_motion import proper_rigid_motion
from qmm.pipelines.polishing import polish

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))

_RNG_SEED = 5


def _rotation(rng, angle):
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _emax(P, F, ref=0):
    return float(isometry_metrics(P, F, reference=ref).emax)


def _plain_mid(P0, P1, v0, v1, a0, a1):
    """main a67c3fe's midpoint (the cubic Hermite of the chord, no frame), written out."""
    chord = P1 - P0
    v0 = -v0 if np.sum(v0 * chord) < 0 else v0
    v1 = -v1 if np.sum(v1 * chord) < 0 else v1
    vbar = 0.5 * (v0 + v1)
    h = float(np.sum(chord * vbar)) / float(np.sum(vbar * vbar))
    return 0.5 * (P0 + P1) + h / 8.0 * (v0 - v1), 1.5 / h * chord - 0.25 * (v0 + v1), 0.5 * (a0 + a1)


def _quartic_curve(seed=_RNG_SEED, nV=9):
    """p(t) = sum c_k t^k (k <= 4), vertices 0..3 (face 0 of the faces below) held: exact derivatives."""
    rng = np.random.default_rng(seed)
    C = rng.standard_normal((5, nV, 3)) * np.array([1.0, 1.0, 0.5, 0.3, 0.2])[:, None, None]
    C[1:, :4] = 0.0
    p = lambda t: sum(C[k] * t ** k for k in range(5))
    dp = lambda t: sum(k * C[k] * t ** (k - 1) for k in range(1, 5))
    d2p = lambda t: sum(k * (k - 1) * C[k] * t ** (k - 2) for k in range(2, 5))
    F = np.array([[0, 1, 2, 3], [4, 5, 6, 7], [1, 8, 6, 5]])
    return p, dp, d2p, F


def test_half_rotation_squares_to_the_rotation():
    rng = np.random.default_rng(1)
    for angle in (1e-9, 0.3, 2.0, 3.1):
        Q = _rotation(rng, angle)
        H = _half_rotation(Q)
        assert np.allclose(H @ H, Q, atol=1e-14) and np.isclose(np.linalg.det(H), 1.0)
        assert np.isclose(np.arccos(np.clip((np.trace(H) - 1) / 2, -1, 1)), angle / 2)


def test_quintic_midpoint_exact_on_a_quartic_curve_in_a_moved_frame():
    """Two samples of a quartic curve (face 0 fixed along it), the second moved by a rigid motion with
    its derivatives turned: the midpoint seen from face 0 is p(h/2) to rounding, its velocity and
    acceleration p'(h/2), p''(h/2) turned into the midpoint's frame, zero on face 0."""
    p, dp, d2p, F = _quartic_curve()
    h = 0.7
    rng = np.random.default_rng(2)
    R, t = _rotation(rng, 1.1), rng.standard_normal(3)
    P = np.stack([p(0.0), p(h) @ R.T + t])
    V = np.stack([dp(0.0), dp(h) @ R.T])
    A = np.stack([d2p(0.0), d2p(h) @ R.T])
    seq = MeshSequence(P, F, None, velocities=V, accelerations=A)
    assert fixed_face(F, V, A) == 0
    out = insert_between(seq, [0])
    M, vM, aM = out.positions[1], out.velocities[1], out.accelerations[1]
    Rm, tm = proper_rigid_motion(M[:4], P[0][:4])          # the midpoint's face 0 back onto p's
    scale = np.abs(p(h / 2)).max()
    assert np.abs(M @ Rm.T + tm - p(h / 2)).max() <= 1e-13 * scale
    assert np.abs(vM @ Rm.T - dp(h / 2)).max() <= 1e-13 * np.abs(dp(h / 2)).max()
    assert np.abs(aM @ Rm.T - d2p(h / 2)).max() <= 1e-12 * np.abs(d2p(h / 2)).max()
    assert np.abs(vM[:4]).max() <= 1e-13 and np.abs(aM[:4]).max() <= 1e-12
    # half-way between the frames: the midpoint's face 0 is turned by half of P1's rotation
    ang = lambda Q: np.arccos(np.clip((np.trace(Q) - 1) / 2, -1, 1))
    assert np.isclose(ang(Rm.T), ang(R) / 2, atol=1e-12)
    assert np.array_equal(out.positions[0], P[0]) and np.array_equal(out.positions[2], P[1])


def test_without_a_fixed_face_the_plain_formula_bit_for_bit():
    """Catalogue velocities (no face held) and derivatives off a fixed face by more than rounding: the
    midpoint is the plain cubic Hermite of main a67c3fe, every bit."""
    s = translational_net(3, 3, seed=3, n_positions=4)
    assert fixed_face(s.faces, s.velocities) is None
    acc = np.ones_like(s.velocities)
    seq = MeshSequence(s.positions, s.faces, s.grid_shape, velocities=s.velocities, accelerations=acc)
    out = insert_between(seq, [1])
    m, v, a = _plain_mid(s.positions[1], s.positions[2], s.velocities[1], s.velocities[2], acc[1], acc[2])
    assert np.array_equal(out.positions[2], m) and np.array_equal(out.velocities[2], v)
    assert np.array_equal(out.accelerations[2], a)
    # a fixed face in the velocities but not in the accelerations: not a fixed face
    p, dp, d2p, F = _quartic_curve()
    V = np.stack([dp(0.0), dp(0.5)])
    A = np.stack([d2p(0.0), d2p(0.5)])
    A[1, 2, 0] += 1e-6
    assert fixed_face(F, V) == 0 and fixed_face(F, V, A) is None


@pytest.fixture(scope="module")
def moved_polished():
    """translational_net(3, 3, seed=7) (not a Table 1 input), 7 exact positions; positions 0, 2, 4, 6
    polished (face 0 fixed in the derivatives), then positions 1..3 of that moved by rigid motions (as a
    held solver leaves them): the exact positions 1, 3, 5 are the truth for the midpoints."""
    ex = translational_net(3, 3, seed=7, n_positions=7)
    sub = MeshSequence(ex.positions[::2], ex.faces, ex.grid_shape, velocities=ex.velocities[::2])
    pol = polish(sub, 0).sequence
    rng = np.random.default_rng(3)
    P, V, A = (np.array(x) for x in (pol.positions, pol.velocities, pol.accelerations))
    for k in range(1, 4):
        R, t = _rotation(rng, 0.4 * k), rng.standard_normal(3)
        P[k], V[k], A[k] = P[k] @ R.T + t, V[k] @ R.T, A[k] @ R.T
    return ex, MeshSequence(P, ex.faces, ex.grid_shape, velocities=V, accelerations=A)


def test_polished_flexion_in_moved_frames(moved_polished):
    ex, seq = moved_polished
    F = seq.faces
    assert fixed_face(F, seq.velocities, seq.accelerations) == 0
    new = densify(seq, 7, reference=0)
    assert new.meta["densified"] == "inserted into gaps [0, 1, 2]"
    assert np.array_equal(new.positions[0], seq.positions[0])
    # the plain formula of main (the same gaps): midpoints of rigid motions
    plain = [_plain_mid(seq.positions[k], seq.positions[k + 1], seq.velocities[k], seq.velocities[k + 1],
                        seq.accelerations[k], seq.accelerations[k + 1])[0] for k in range(3)]
    for k in range(3):
        M = new.positions[2 * k + 1]
        e_new = _emax(np.stack([seq.positions[0], M]), F)
        e_plain = _emax(np.stack([seq.positions[0], plain[k]]), F)
        assert e_new < 1e-3 * e_plain and e_new < 1e-4
        # between its neighbours seen from face 0 (the midpoint is at the polish's parameter -- arclength
        # of (17) -- not at the catalogue's, so it is not ex.positions[2k + 1] itself)
        d = lambda X, Y: np.abs(X @ proper_rigid_motion(X[F[0]], Y[F[0]])[0].T
                                + proper_rigid_motion(X[F[0]], Y[F[0]])[1] - Y).max()
        gap = d(seq.positions[k + 1], seq.positions[k])
        assert d(M, seq.positions[k]) < 0.75 * gap and d(M, seq.positions[k + 1]) < 0.75 * gap
        assert np.abs(new.velocities[2 * k + 1][F[0]]).max() <= 1e-12 * np.abs(new.velocities[2 * k + 1]).max()
    # the polish from these starts reaches its goals, in fewer steps than from the plain ones
    out = polish(new, 0)
    P_plain = np.array(new.positions)
    for k in range(3):
        P_plain[2 * k + 1] = plain[k]
    V_plain = np.array(new.velocities)
    out_plain = polish(MeshSequence(P_plain, F, seq.grid_shape, velocities=V_plain,
                                    accelerations=new.accelerations), 0)
    assert out.ok and out_plain.ok
    assert out.iterations < out_plain.iterations
    assert _emax(out.sequence.positions, F) <= 1e-13


def test_count_first_17a_same_conclusions_fewer_polish_steps():
    """Row 17a's certified loop (count first, N = 4 -> 11): flexible, N = 11, Theorem 3.2's premises hold,
    collision-free, E_max not above main a67c3fe's 6.6e-15 and the defect not above its 1.0e-11; the
    polish of the densified sequence in fewer than main's 34 steps; the row's own sequence untouched."""
    import table1
    row = table1.build_rows(["17a"])[0]
    before = row.seq.positions.copy()
    pr, _ = table1.certify(row)
    assert pr.verdict == "flexible" and pr.n_positions == 11 and pr.premises_hold
    assert pr.certificate.collisions["status"] == "collision-free"
    assert pr.e_max <= 6.6e-15 and pr.defect <= 1.02e-11
    assert pr.stages["polish"].iterations < 34
    assert np.array_equal(row.seq.positions, before)
