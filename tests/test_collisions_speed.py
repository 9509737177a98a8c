"""The faster collision check reports what the old one did (algebra.collisions against the frozen
copy tests/collisions_reference.py; loop6, issue 12).

The speed-up (broadcast predicates, rounding bounds only where a crossing is found, exact gaps reused
between consecutive pieces of the motion where a pair's six vertices are bitwise the same) changes no
number: every report field but the time must be equal, on random motions (with and without meetings),
nearly coplanar flat strips (the exact confirmation of crossings), hinges folding shut or through,
Miura-ori folded flat and through flat, and a flat sheet moving in its own plane.
"""
import numpy as np
import pytest

import collisions_reference as reference
from test_collisions import _flat_strip
from record_helpers import same_collision_reports
from algebra.collisions import CollisionOptions, check_collisions, triangle_distance
from numeric.catalog import _miura_positions, miura_ori, t_net, voss_net
from numeric.mesh import grid_faces


def _same(P, F, options=None):
    return same_collision_reports(check_collisions, reference.check_collisions, P, F, options)


def _hinge_pair(theta):
    return np.array([[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0],
                     [np.cos(theta), 1, np.sin(theta)], [np.cos(theta), 0, np.sin(theta)]], float)


HINGE_F = np.array([[0, 3, 2, 1], [0, 1, 4, 5]])




def test_triangle_distance_bitwise_as_before():
    rng = np.random.default_rng(11)
    A = rng.normal(size=(400, 3, 3))
    B = rng.normal(size=(400, 3, 3)) + rng.normal(scale=1.2, size=(400, 1, 3))
    # nearly coplanar pairs too (a flat strip's triangles, rotated)
    X, _ = _flat_strip(5)
    C = np.repeat(X[None, [0, 3, 4]], 50, 0) + rng.normal(scale=1e-13, size=(50, 3, 3))
    D = np.repeat(X[None, [1, 4, 5]], 50, 0)
    for P, Q in ((A, B), (C, D)):
        assert np.array_equal(triangle_distance(P, Q), reference.triangle_distance(P, Q))


@pytest.mark.parametrize("seed", range(4))
def test_random_motions_same_report(seed):
    """Catalogue flexions with noise, and large random motions (many meetings)."""
    rng = np.random.default_rng(seed)
    meshes = [voss_net(3, 4, seed=seed, n_positions=5), t_net(3, 4, seed=seed, n_positions=4),
              miura_ori(3, 4, n_positions=4)]
    statuses = set()
    for seq in meshes:
        P, F = seq.positions, seq.faces
        statuses.add(_same(P, F).status)
        noisy = P + rng.normal(scale=0.02, size=P.shape)
        statuses.add(_same(noisy, F).status)
        wild = P[:2] + rng.normal(scale=0.5, size=P[:2].shape)
        statuses.add(_same(wild, F).status)
        statuses.add(_same(wild, F, CollisionOptions(continuous=False)).status)
        statuses.add(_same(noisy, F, CollisionOptions(contact_tol=1e-3)).status)
    assert statuses == {"collision", "collision-free"}


def test_near_degenerate_same_report():
    for seed in range(40):
        X, F = _flat_strip(seed)
        _same(X[None], F, CollisionOptions(continuous=False))
        # the strip moving rigidly a little (coplanar throughout), and bent slightly out of plane
        u = np.cross(X[1] - X[0], X[3] - X[0])
        moved = np.stack([X, X + 1e-3 * (X[1] - X[0]), X + 1e-12 * u])
        _same(moved, F)
        Y = X.copy()
        Y[[2, 5]] += 1e-9 * u
        _same(np.stack([X, Y]), F)
    for thetas in ((np.pi, 1.0, 0.2), (1.0, 0.5, 0.0), (0.6, 0.3, -0.3, -0.6), (2.0, -2.0)):
        _same(np.stack([_hinge_pair(t) for t in thetas]), HINGE_F)


def test_miura_through_flat_folded_same_report():
    """A self-intersecting flexion: Miura-ori folded flat and through; the meeting is still found."""
    gamma = np.pi / 3
    seq = miura_ori(3, 4, n_positions=5, t_range=(0.2 * gamma, 0.95 * gamma))
    flat = _miura_positions(3, 4, 1.0, 1.0, gamma, [gamma])
    assert _same(np.concatenate([seq.positions, flat]), seq.faces).status == "collision"
    mirror = seq.positions[::-1].copy()
    mirror[..., 1] *= -1
    P = np.concatenate([seq.positions, mirror])
    assert _same(P, seq.faces, CollisionOptions(continuous=False)).status == "collision-free"
    assert _same(P, seq.faces).status == "collision"


def test_flat_sheet_moving_in_its_plane_same_report():
    rows, cols = 4, 5
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    V = np.stack([j.ravel() * 1.0, i.ravel() * 1.0, np.zeros(rows * cols)], 1)
    F = grid_faces(rows, cols)
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert _same(np.stack([V, V @ R.T + [0.5, 0.1, 0.0], V + [3.0, 0, 0]]), F).status == "collision-free"


def test_table1_final_sequences_same_report():
    """The final sequences of Table 1 rows' certified loops (captured with main 0920b47: flex rows 17a and
    5/23l at N = 20, table1's 17a at N = 11, 18c's Voss net, 23r's Voss net at 441 vertices, where faces
    meet): the same reports, the meeting of 23r included."""
    from pathlib import Path
    d = np.load(Path(__file__).parent / "data" / "loop6_table1_final_sequences.npz")
    statuses = {}
    for name in ("f17a", "f5_23l", "t17a", "r23r", "c18c"):
        statuses[name] = _same(d[name + "_P"], d[name + "_F"]).status
    assert statuses["r23r"] == "collision" and statuses["f17a"] == "collision-free"


# ----------------------------------------------------------------------------- loop7: sharper lower bounds

def _pairs_of(n, rng, shared):
    """n random pairs, all of piece 0 of a group (coll9: the helpers take a group's configurations (G, nV, 3))."""
    from algebra.collisions import _Pairs
    vi = rng.permutation(6 * n).reshape(n, 6)
    if shared:
        vi[:, 3] = vi[:, 0]                       # triangle j starts with the shared vertex of i
    return _Pairs(np.arange(n), np.arange(n) + n, vi[:, :3], vi[:, 3:], np.zeros(n, dtype=np.int64))


@pytest.mark.parametrize("shared", [False, True])
def test_lower_bounds_never_exceed_the_exact_gaps(shared):
    """The centroid-axis bound (loop7) beside the balls and planes: below the exact gap on random,
    thin, nearly coplanar and nearly touching triangle pairs (the decisions rest on it)."""
    from algebra.collisions import _end_lower_gaps, _gaps, _lower_gaps, _triangle_frames
    rng = np.random.default_rng(7 + shared)
    n = 600
    pairs = _pairs_of(n, rng, shared)
    X = rng.normal(size=(6 * n, 3))
    cases = [X, X * [1.0, 1.0, 1e-9],                                      # nearly coplanar
             X * [1.0, 1e-3, 1.0] + rng.normal(scale=3.0, size=(1, 3))]  # thin triangles
    # nearly touching: triangle j moved towards i by its gap, again and again (a move by the gap never
    # makes them cross: the gap is 1-Lipschitz in the move), until they nearly touch
    Y = X.copy()
    ci, cj = X[pairs.vi].mean(1), X[pairs.vj].mean(1)
    u = (ci - cj) / np.linalg.norm(ci - cj, axis=1, keepdims=True)
    if not shared:
        for _ in range(25):
            g = _gaps(pairs, Y[None], Y[None], np.zeros(n), shared)
            Y[pairs.vj.ravel()] += np.repeat(g[:, None] * u, 3, 0)
    cases.append(Y)
    for Z in cases:
        Z1 = Z + rng.normal(scale=0.3, size=Z.shape)
        for s in (rng.uniform(size=n), np.zeros(n)):          # along a motion, and at the position
            lb = _lower_gaps(pairs, Z[None], Z1[None], s, shared)
            ex = _gaps(pairs, Z[None], Z1[None], s, shared)
            assert np.all(lb <= ex + 1e-12 * (1 + np.abs(ex))), float((lb - ex).max())
        # at a piece's end, from the triangles' frames
        T = np.concatenate([pairs.vi, pairs.vj])
        lb = _end_lower_gaps(pairs, Z[None], shared, _triangle_frames(Z[None], T))
        ex = _gaps(pairs, Z[None], Z[None], np.zeros(n), shared)
        assert np.all(lb <= ex + 1e-12 * (1 + np.abs(ex))), float((lb - ex).max())
        assert np.any(lb > 0)                                     # the bound decides something
    ex = _gaps(pairs, Y[None], Y[None], np.zeros(n), shared)
    assert shared or np.median(ex) < 1e-6                    # the touching case does touch


def test_large_motions_many_pieces_same_report():
    """Motions of several mean edge lengths per step (many broad-phase pieces, the pieces' inner ends
    unsettled), with and without meetings, and a fine net folding until its faces nearly touch."""
    rng = np.random.default_rng(21)
    statuses = set()
    for seq in (t_net(4, 6, seed=5, n_positions=5, t_range=(0.25, 3.0)),
                voss_net(5, 5, seed=4, n_positions=5, fold=1.2)):
        P, F = seq.positions, seq.faces
        statuses.add(_same(P, F).status)
        statuses.add(_same(P + rng.normal(scale=1e-3, size=P.shape), F).status)
        far = np.stack([P[0], P[0] + rng.normal(scale=2.0, size=P[0].shape)])
        statuses.add(_same(far, F).status)
        statuses.add(_same(P[::-1], F, CollisionOptions(contact_tol=1e-2)).status)
    gamma = np.pi / 3
    tight = miura_ori(4, 4, n_positions=6, t_range=(0.6 * gamma, (1 - 1e-7) * gamma))
    statuses.add(_same(tight.positions, tight.faces).status)
    assert statuses == {"collision", "collision-free"}
