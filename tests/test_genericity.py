"""algebra.genericity: three-valued reductions, the conditions (29), (30), (32)-(34) and property (A)."""
import itertools
from pathlib import Path

import numpy as np

import numeric.catalog as cat
from algebra.ball64 import Ball
from algebra.bricard import submesh_fold_tangents, submesh_relations
from algebra.domains import BALL64, FLOAT, QQ
from algebra.exact import exact_submesh_system, read_exact
from algebra.fold_angles import gather_points
from algebra.genericity import (FALSE, TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri,
                                tri_all, tri_any, tri_every, tri_name)
from algebra.resultants import res_F, res_G
from algebra.submeshes import find_submeshes

CODES = (TRUE, FALSE, UNDECIDED)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_three_valued_truth_tables():
    for a, b in itertools.product(CODES, CODES):
        conj = tri_all(np.array([a], np.int8), np.array([b], np.int8))[0]
        disj = tri_any(np.array([[a], [b]], np.int8))[0]
        # Kleene's strong logic: false dominates a conjunction, true a disjunction
        assert conj == (FALSE if FALSE in (a, b) else TRUE if a == b == TRUE else UNDECIDED)
        assert disj == (TRUE if TRUE in (a, b) else FALSE if a == b == FALSE else UNDECIDED)
        assert tri_every(np.array([a, b])) == conj
    assert tri_every(np.array([], np.int8)) == TRUE          # vacuous
    assert [tri_name(c) for c in CODES] == ["certified", "violated", "undecided"]
    # undecided is one code for nonzero and sign (no sign is 2)
    assert UNDECIDED not in (-1, 0, 1)


def test_tri_over_domains():
    assert tri(QQ, QQ(0))[0] == FALSE and tri(QQ, QQ(3))[0] == TRUE
    b = Ball(np.array([1.0, 0.0, 1e-3]), np.array([0.1, 0.0, 1e-2]))
    assert tri(BALL64, b).tolist() == [TRUE, FALSE, UNDECIDED]
    assert tri(FLOAT, np.array([2.0, 0.0])).tolist() == [TRUE, FALSE]


def _ball_relations(seq):
    """T1..T4 (binary64 balls) of every submesh at position 0, and the fold tangents of every position."""
    sub = find_submeshes(seq.faces, seq.positions.shape[1], seq.grid_shape)
    Qb = [tuple(Ball(c) for c in q) for q in gather_points(seq.positions, sub.index)]
    sysb = submesh_relations(BALL64, [tuple(Ball(c.mid[0], c.rad[0]) for c in q) for q in Qb])
    return sysb, submesh_fold_tangents(BALL64, Qb)


def _exact_relations(name):
    mesh = read_exact(EXAMPLES / name)
    sub = find_submeshes(mesh.faces, mesh.grid_shape[0] * mesh.grid_shape[1], mesh.grid_shape)
    return exact_submesh_system(mesh, sub, 0, QQ)


def _conditions(dom, T):
    return mesh_conditions(dom, T, res_F(T[0], T[1]), res_G(T[2], T[3]))


def test_mesh_conditions_generic_certified_miura_violated():
    # exact: the generic example certifies every shape condition; Miura-ori has A22 = A20 = 0 exactly
    mc = _conditions(QQ, _exact_relations("generic_3x3_angles.json").T)
    assert all(v.tolist() == [TRUE] for v in mc.values()), mc
    mc = _conditions(QQ, _exact_relations("miura_3x3_angles.json").T)
    assert mc["(29) A22,B22,C22,D22 != 0"].tolist() == [FALSE]
    # balls: a random mesh certifies them for every submesh at once (one int8 entry per submesh; 5 x 4 faces)
    sysr, _ = _ball_relations(cat.get("rigid_skew", rows=5, cols=4, seed=1, mode="single"))
    mc = _conditions(BALL64, sysr.T)
    assert all(v.dtype == np.int8 and v.shape == (6,) and (v == TRUE).all() for v in mc.values()), mc
    # Miura-ori from binary64 data: A22 vanishes to rounding, so with balls of the data's precision
    # (1e-9 here) condition (29) is never certified
    sysm, _ = _ball_relations(cat.get("miura_ori", rows=4, cols=4, n_positions=2))
    assert np.abs(sysm.T[0][2][2].mid).max() < 1e-12
    wide = [[[Ball(c.mid, c.rad + 1e-9) for c in row] for row in M] for M in sysm.T]
    assert (_conditions(BALL64, wide)["(29) A22,B22,C22,D22 != 0"] != TRUE).all()


def _synthetic(lead_z1):
    """T1..T4 (FLOAT, one item) whose T1 has z^2-coefficient ``lead_z1[0] + lead_z1[1] w + lead_z1[2] w^2``."""
    one = lambda x: np.array([float(x)])
    M = [[one(1), one(0), one(1)], [one(0), one(2), one(0)], [one(1), one(0), one(1)]]
    T1 = [row[:] for row in M]
    T1[2] = [one(c) for c in lead_z1]
    F = [[one(1)] * 5 for _ in range(5)]
    G = [[one(1)] * 5 for _ in range(5)]
    return (T1, M, M, M), F, G


def test_sample_conditions_see_a_vanishing_leading_coefficient():
    T, F, G = _synthetic([1.0, 0.0, -1.0])             # z^2-coefficient of T1 is 1 - w^2: zero at w = 1
    at = lambda w: sample_conditions(FLOAT, T, F, G, tuple(np.array([x]) for x in (w, 0.3, 0.5, 0.7)))
    assert at(1.0)["(30)"][0] == FALSE
    assert at(0.5)["(30)"][0] == TRUE
    assert at(1.0)["(33)"][0] == TRUE                   # T3, T4 untouched
    # (34): C4(v) = 1 + v + v^2 + v^3 + v^4 has no real zero, D4 likewise
    assert at(0.5)["(34)"][0] == TRUE
    # in balls, a sample whose ball contains the zero is undecided, never "certified"
    Tb = [[[Ball(c) for c in row] for row in Mx] for Mx in T]
    Fb = [[Ball(c) for c in row] for row in F]
    s = (Ball(np.array([1.0]), np.array([1e-6])),) + tuple(Ball(np.array([x])) for x in (0.3, 0.5, 0.7))
    assert sample_conditions(BALL64, Tb, Fb, Fb, s)["(30)"][0] == UNDECIDED


def _samples(values, rad=0.0):
    """Samples (w, z, v, u) as Balls over one item, w taking ``values``, the others fixed distinct ones."""
    out = []
    for k, x in enumerate(values):
        out.append(tuple(Ball(np.array([y]), np.array([rad])) for y in (x, 0.1 * (k + 1), 0.2 * (k + 1), 0.3 * (k + 1))))
    return out


def test_property_A():
    assert property_A(BALL64, _samples([0.1, 0.2, 0.3]))[0] == TRUE
    assert property_A(BALL64, _samples([-0.1, 0.2, 0.3]))[0] == FALSE      # psi_1 changes sign
    assert property_A(BALL64, _samples([0.1, 0.2, 0.3], rad=0.07))[0] == UNDECIDED   # balls overlap
    assert property_A(BALL64, [])[0] == FALSE
    # scalar exact domain: the same answers
    q = lambda vals: [tuple(QQ(y) for y in (x, k + 1, 2 * k + 2, 3 * k + 3)) for k, x in enumerate(vals)]
    assert property_A(QQ, q([1, 2, 3]))[0] == TRUE and property_A(QQ, q([1, 1, 3]))[0] == FALSE
    # point balls of the same value are certainly equal
    assert property_A(BALL64, _samples([0.1, 0.1, 0.3]))[0] == FALSE
    # the fold tangents of a flexion's positions: N distinct values of one sign per angle
    _, tb = _ball_relations(cat.get("translational_net", n_positions=6))
    samples = [tuple(Ball(t.mid[k], t.rad[k]) for t in tb) for k in range(6)]
    assert (property_A(BALL64, samples) == TRUE).all()
    assert (property_A(BALL64, samples[:1] + samples[:1]) != TRUE).all()   # a position repeated
