"""Vertex relations T1-T4 (Appendix A (28), skew T~): the decisive self-check,
the planar form, invariance along flexions, and the issue's formula."""
import numpy as np
import pytest

import numeric.catalog as cat
from algebra.bricard import (evaluate_relation, stack_matrices, submesh_fold_tangents, submesh_relations,
                             vertex_relation)
from algebra.domains import FLOAT
from algebra.fold_angles import gather_points
from algebra.submeshes import find_submeshes

PAIRS = lambda w, z, v, u: ((z, w), (v, z), (u, v), (w, u))   # T1(z,w) T2(v,z) T3(u,v) T4(w,u)


def _system(seq):
    sub = find_submeshes(seq.faces, seq.n_vertices, seq.grid_shape)
    Q = gather_points(np.asarray(seq.positions), sub.index)
    return sub, submesh_relations(FLOAT, Q), submesh_fold_tangents(FLOAT, Q)


def _residuals(system, tangents):
    return np.stack([np.abs(evaluate_relation(system.T[k], *PAIRS(*tangents)[k])) for k in range(4)])


@pytest.mark.parametrize("kind,seed", [("rigid_planar", s) for s in range(4)] + [("rigid_skew", s) for s in range(4)])
def test_relations_vanish_at_every_position_of_random_meshes(kind, seed):
    # flexible or not: every vertex star is a realised linkage, so T_i = 0 at its own configuration
    seq = cat.get(kind, rows=5, cols=4, seed=seed, n_positions=6)
    _, system, tangents = _system(seq)
    res = _residuals(system, tangents)
    assert res.shape[0] == 4 and res.size > 0
    assert res.max() < 1e-12


def test_relations_vanish_on_flexible_classes_and_are_invariant_along_the_flexion():
    for name in ("miura_ori", "voss_net", "translational_net", "t_net"):
        seq = cat.get(name)
        _, system, tangents = _system(seq)
        assert _residuals(system, tangents).max() < 1e-12, name
        T = stack_matrices(system.T)          # (N, nS, 4, 3, 3)
        assert np.abs(T - T[:1]).max() < 1e-10, name
        # position 0's coefficients vanish at every position's configuration (a flexion)
        res0 = np.stack([np.abs(evaluate_relation([[T[0, :, k, i, j][None] for j in range(3)] for i in range(3)],
                                                  *PAIRS(*tangents)[k])) for k in range(4)])
        assert res0.max() < 1e-11, name


def test_planar_faces_give_form_28_skew_faces_do_not():
    seq = cat.get("rigid_planar", rows=4, cols=4, seed=3, mode="single")
    _, system, _ = _system(seq)
    T = stack_matrices(system.T)
    odd = T[..., [0, 1, 1, 2], [1, 0, 2, 1]]          # A01, A10, A12, A21
    assert np.abs(odd).max() < 1e-12
    assert np.allclose(T[..., 1, 1], 2.0)
    seq = cat.get("rigid_skew", rows=4, cols=4, seed=3, mode="single")
    _, system, _ = _system(seq)
    T = stack_matrices(system.T)
    assert np.abs(T[..., [0, 1, 1, 2], [1, 0, 2, 1]]).max() > 1e-3
    assert np.allclose(T[..., 1, 1], 2.0)


def test_vertex_relation_matches_an_independent_spherical_linkage():
    # build a spherical 4-bar with rotation matrices and check the printed relation at its folds
    rng = np.random.default_rng(7)
    for _ in range(50):
        a1, a2, a3v, a4 = rng.uniform(0.4, 2.4, 4)
        tx, ty = rng.uniform(-2.5, 2.5, 2)
        ex = np.array([1.0, 0, 0])
        ey = np.array([np.cos(a1), np.sin(a1), 0])

        def rot(axis, t):
            axis = axis / np.linalg.norm(axis)
            K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K
        e4 = rot(ex, -tx) @ np.array([np.cos(a4), -np.sin(a4), 0])     # face a4 turned about e_x
        ny = np.array([-np.sin(a1), np.cos(a1), 0])
        e3 = rot(ey, ty) @ (np.cos(a2) * ey + np.sin(a2) * ny)          # face a2 turned about e_y
        a3 = np.arccos(np.clip(e3 @ e4, -1, 1))
        M = vertex_relation(*[(np.cos(a), np.sin(a)) for a in (a1, a2, a3, a4)])
        x, y = np.tan(tx / 2), np.tan(ty / 2)
        val = sum(M[i][j] * x ** i * y ** j for i in range(3) for j in range(3))
        scale = sum(abs(M[i][j]) * abs(x) ** i * abs(y) ** j for i in range(3) for j in range(3))
        assert abs(val) < 1e-12 * scale


def test_one_relation_evaluator_agrees_over_every_domain():
    """``evaluate_relation`` (value and partials) over QQ, arb, binary64 balls and float arrays, nested or
    stacked coefficients, and its trigonometric form: exact values lie in the balls, floats near them, and
    R(a, b) = T(tan a/2, tan b/2) cos^2(a/2) cos^2(b/2) with the chain rule for the partials."""
    from fractions import Fraction

    import flint

    from algebra.ball64 import Ball
    from algebra.bricard import evaluate_relation_trig
    from algebra.domains import BALL64, QQ, arb_domain
    rng = np.random.default_rng(5)
    Mq = [[QQ(Fraction(int(rng.integers(-30, 31)), int(rng.integers(1, 9)))) for _ in range(3)] for _ in range(3)]
    x, y = QQ(Fraction(3, 7)), QQ(Fraction(-5, 11))
    exact = evaluate_relation(Mq, x, y, partials=True)
    # the definition, term by term
    assert exact[0] == sum(Mq[i][j] * x ** i * y ** j for i in range(3) for j in range(3))
    assert exact[1] == sum(i * Mq[i][j] * x ** (i - 1) * y ** j for i in range(1, 3) for j in range(3))
    assert exact[2] == sum(j * Mq[i][j] * x ** i * y ** (j - 1) for i in range(3) for j in range(1, 3))
    Mf = np.array([[float(c.p) / float(c.q) for c in row] for row in Mq])
    xf, yf = 3 / 7, -5 / 11
    arb = arb_domain(128)
    with arb.context():
        Ma = [[arb(c) for c in row] for row in Mq]
        va = evaluate_relation(Ma, arb(x), arb(y), partials=True)
    stacked = np.broadcast_to(Mf, (2, 3, 3))
    vb = evaluate_relation(Ball(stacked), np.full(2, xf), np.full(2, yf), partials=True, dom=BALL64)
    vf = evaluate_relation(stacked, np.full(2, xf), np.full(2, yf), partials=True)
    for e, a_, b_, f_ in zip(exact, va, vb, vf):
        ev = float(e.p) / float(e.q)
        assert flint.arb(e) in a_ or abs(float(a_.mid()) - ev) < 1e-30
        assert abs(ev - f_[0]) < 1e-12 * (1 + abs(ev)) and np.allclose(f_, f_[0])
    # balls around the float coefficients contain the float evaluation
    assert all(b_.contains(f_).all() for b_, f_ in zip(vb, vf))
    a, b = 0.7, -1.9
    R, Ra, Rb = evaluate_relation_trig(stacked, np.full(2, a), np.full(2, b))
    T, Tx, Ty = evaluate_relation(Mf, np.tan(a / 2), np.tan(b / 2), partials=True)
    ca2, cb2 = np.cos(a / 2) ** 2, np.cos(b / 2) ** 2
    assert np.allclose(R, T * ca2 * cb2)
    h = 1e-6
    num_a = (evaluate_relation_trig(Mf, a + h, b)[0] - evaluate_relation_trig(Mf, a - h, b)[0]) / (2 * h)
    num_b = (evaluate_relation_trig(Mf, a, b + h)[0] - evaluate_relation_trig(Mf, a, b - h)[0]) / (2 * h)
    assert np.allclose(Ra, num_a, atol=1e-8) and np.allclose(Rb, num_b, atol=1e-8)
    assert np.isfinite(Tx) and np.isfinite(Ty)
