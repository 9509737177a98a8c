"""numeric.infinitesimal.first_order_rigidity and numeric.refine's ``rigid_stop`` (notes/r20b7.md).

The proof: the 7th smallest singular value of (13) against a stated rounding bound, checked here
against an independent 30-digit SVD of the exactly formed matrix (mpmath) and against the counts of
infinitesimal_flexibility on the catalogue.  The stop: reported, never claims the flex goal, and the
default (and every round the proof does not cover) is the previous solve bit for bit.
"""
import numpy as np
import pytest

from numeric import catalog
from numeric.catalog import vertex_star
from numeric.energies import Weights
from numeric.flexion import _solve_sequence
from numeric.infinitesimal import (RIGIDITY_DENSE_COLUMNS, first_order_rigidity, infinitesimal_flexibility,
                                   rigidity_matrix)
import numeric.sequence.solve as solve_mod
from numeric.refine import REFINE_OPTIONS, refine_sequence
from numeric.scenarios import initial_derivatives, mesh_scale
from numeric.subdivision import catmull_clark
from numeric.tolerances import FLEX_GOAL


@pytest.mark.parametrize("name,kw", [
    ("rigid_skew", dict(mode="single")),                  # 0 non-trivial flexions, skew faces
    ("rigid_skew", dict(mode="single", rows=4, cols=5)),
    ("vertex_star", dict(n=6, planar=False)),             # 3
    ("strip_2xn", dict(n=4)),                             # 1
    ("miura_ori", dict(rows=3, cols=3)),                  # 1 (planar faces)
    ("rigid_planar", dict(mode="single")),                # 0 with the volume rows, planar twists without
])
def test_rigid_only_where_the_count_is_zero(name, kw):
    seq = catalog.get(name, n_positions=2, **kw)
    V, F = seq.positions[0], seq.faces
    proof = first_order_rigidity(V, F)
    pairs_only = infinitesimal_flexibility(V, F, rigid_faces=False)
    assert proof.checked
    assert proof.rigid == (pairs_only.n_nontrivial == 0)
    if proof.rigid:
        assert infinitesimal_flexibility(V, F).n_nontrivial == 0
        assert proof.sigma > 1e6 * proof.bound                  # these catalogue meshes: decisively
    else:
        assert proof.sigma <= 10 * proof.bound                  # a flexion: sigma_7 at rounding level
    if name == "rigid_planar":
        assert not proof.rigid and infinitesimal_flexibility(V, F).n_nontrivial == 0   # conservative


def test_rounding_bound_holds_against_a_30_digit_svd():
    """sigma_7 of the float computation within ``bound`` of the exact matrix's (R formed from the
    float coordinates in 30-digit arithmetic, its SVD by mpmath)."""
    mpmath = pytest.importorskip("mpmath")
    seq = catalog.get("rigid_skew", n_positions=2, mode="single")
    V, F = seq.positions[0], seq.faces
    proof = first_order_rigidity(V, F)
    R = rigidity_matrix(V, F, rigid_faces=False).tocoo()
    with mpmath.workdps(30):
        Vm = [[mpmath.mpf(float(x)) for x in row] for row in V]
        A = mpmath.zeros(*R.shape)
        # the entries of row (f, pair (i, j)) are +-(v_i - v_j): rebuild each from the exact coordinates
        from numeric.face_geometry import FACE_PAIRS
        for f, face in enumerate(F):
            for k, (a, b) in enumerate(FACE_PAIRS):
                i, j = int(face[a]), int(face[b])
                for c in range(3):
                    d = Vm[i][c] - Vm[j][c]
                    A[6 * f + k, 3 * i + c] += d
                    A[6 * f + k, 3 * j + c] -= d
        s = sorted(mpmath.svd_r(A, compute_uv=False))
        exact = float(s[6])
        assert float(s[5]) < 1e-25                             # the six trivial flexions
    assert abs(proof.sigma - exact) <= proof.bound
    assert proof.rigid and exact > 0


def test_large_mesh_is_not_decided():
    seq = catalog.get("rigid_skew", n_positions=2, mode="single", rows=18, cols=18)
    assert 3 * seq.n_vertices > RIGIDITY_DENSE_COLUMNS
    proof = first_order_rigidity(seq.positions[0], seq.faces)
    assert not proof.checked and not proof.rigid and "not checked" in proof.summary()


@pytest.fixture(scope="module")
def star():
    return vertex_star(6, seed=1, planar=False, n_positions=6)


def test_rigid_stop_on_the_refined_vertex_star(star):
    """Row 20b's first round: stopped after the positions stage, reported, the goal not claimed."""
    res = refine_sequence(star, 1, tol=1.2e-4, rigid_stop=True)
    assert res.success, res.reason
    rnd = res.rounds[0]
    assert rnd.stopped.startswith("first-order rigid: ") and "NOT reached" in rnd.stopped
    assert [s.split(":")[0] for s in rnd.stages] == ["positions", "joint"]
    assert rnd.stages[1].startswith("joint: stopped: first-order rigid after 0 iterations")
    assert rnd.iterations == int(rnd.stages[0].split("after ")[1].split()[0])      # the positions stage only
    assert rnd.metrics.emax <= 0.99 * 1.2e-4
    assert max(rnd.max_fl) > FLEX_GOAL                                             # the goal is not reached
    assert all(first_order_rigidity(X, res.faces).rigid for X in res.sequence.positions)
    assert "stopped: first-order rigid" in rnd.summary()


def test_default_is_the_previous_round_bit_for_bit(star):
    """rigid_stop off: the round is numeric.flexion's staged solve with the arguments numeric.refine
    passed before the option existed (written out here)."""
    res = refine_sequence(star, 1, tol=1.2e-4)
    sub = catmull_clark(star.faces, star.n_vertices, star.grid_shape)
    assert star.accelerations is None         # so refine_sequence initialises both on the coarse input:
    sc = mesh_scale(star.positions[0], star.faces)
    d1, d2 = initial_derivatives(star.positions / sc, star.faces, 2, 0, Weights())
    P, D1, D2 = sub.apply(star.positions), sub.apply(d1 * sc), sub.apply(d2 * sc)
    old = _solve_sequence(P, np.array(sub.F), sub.grid_shape, reference=0, fixed=[], order=2, fixed_face=0,
                          weights=Weights(), options=REFINE_OPTIONS, handle=None, derivatives=(D1, D2),
                          callback=None, method="refine", tol=1.2e-4, meta={}, goal_margin=0.99,
                          planar=False, joint_iterations=10, normalise_derivatives=True,
                          derivative_start="fitted", derivative_iterations=0)
    assert np.array_equal(res.positions, old.positions)
    assert np.array_equal(res.sequence.velocities, old.sequence.velocities)
    assert np.array_equal(res.sequence.accelerations, old.sequence.accelerations)
    assert res.rounds[0].stopped == "" and res.iterations == old.iterations


def test_unproved_round_is_solved_as_without_the_option(star, monkeypatch):
    """Where a position is not proved rigid, the round is the default round, bit for bit."""
    plain = refine_sequence(star, 1, tol=1.2e-4)
    real = solve_mod.first_order_rigidity

    def not_proved(V, F):
        p = real(V, F)
        return type(p)(False, p.sigma, p.sigma_max, p.bound)
    monkeypatch.setattr(solve_mod, "first_order_rigidity", not_proved)      # where the proof is made (loop8)
    res = refine_sequence(star, 1, tol=1.2e-4, rigid_stop=True)
    assert res.rounds[0].stopped == ""
    assert np.array_equal(res.positions, plain.positions)
    assert np.array_equal(res.sequence.velocities, plain.sequence.velocities)
    assert np.array_equal(res.sequence.accelerations, plain.sequence.accelerations)
    assert [s.rsplit(", ", 1)[0] for s in res.rounds[0].stages] == \
        [s.rsplit(", ", 1)[0] for s in plain.rounds[0].stages]              # the same reports but the time
