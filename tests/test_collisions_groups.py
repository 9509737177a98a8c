"""The collision check in groups of pieces (coll9, issue 12) reports what main fd58708's did.

algebra.collisions now checks consecutive pieces of the motion together (one numpy call per stage for a
group instead of one per piece), each piece keeping its own bisection, settling and first contact, and
drops from the bisection the pairs that one fixed axis separates by more than the contact needs over the
whole piece (``_swept_apart``).  tests/collisions_main9.py is the module of main fd58708 verbatim; every
report field but the time must be equal: on 16 captured final sequences of the rows' certified loops
(Table 1, the flex rows, inputs not in Table 1; 16b's and 23r's contacts among them), a strip rolled until
its ends pass through each other between positions, the same strip passing its start 1e-6 edge lengths
apart (a near miss), catalogue flexions with noise and large motions, other contact tolerances, static
checks.  And the swept bound itself: below the exact gaps all along random linear motions.
"""
import os

import numpy as np
import pytest

import collisions_main9 as main9
from record_helpers import same_collision_reports
from algebra.collisions import CollisionOptions, check_collisions
from numeric.catalog import miura_ori, t_net, voss_net

DATA = os.path.join(os.path.dirname(__file__), "data")


def _same(P, F, options=None):
    return same_collision_reports(check_collisions, main9.check_collisions, P, F, options)


def _captured():
    out = {}
    for name in ("loop6_table1_final_sequences.npz", "coll9_final_sequences.npz"):
        d = np.load(os.path.join(DATA, name))
        out.update({k[:-2]: (d[k], d[k[:-2] + "_F"]) for k in d.files if k.endswith("_P")})
    return out


CAPTURED = _captured()


@pytest.mark.parametrize("name", sorted(CAPTURED))
def test_captured_rows_same_report(name):
    P, F = CAPTURED[name]
    rep = _same(P, F)
    if name == "16b":
        assert rep.first["faces"] == (32, 480) and rep.first["position"] == 2 and 0 < rep.first["parameter"] < 1
    if name == "r23r":
        assert rep.first["faces"] == (386, 387) and rep.first["position"] == 0 and rep.first["parameter"] == 0.0
    if name == "xmiura":
        assert rep.status == "collision" and rep.first["position"] == 5
    if name in ("17a", "t17a", "f17a", "f22", "18c", "c18c", "17c", "flex5_23l"):
        assert rep.status == "collision-free"


def test_enough_captured_sequences():
    assert len(CAPTURED) >= 10
    assert {"16b", "r23r", "xmiura"} <= set(CAPTURED)


def _rolled_strip(thetas, shift=0.0, n=6):
    """A 1 x n strip rolled onto cylinders of total angle theta (its ends meet at theta = 2 pi); ``shift``:
    the far end displaced across the strip by that much (1 + d: it passes the start d apart)."""
    x = np.repeat(np.arange(n + 1, dtype=float), 2)
    y = np.tile([0.0, 1.0], n + 1)
    P = []
    for th in thetas:
        R, phi = n / th, th * x / n
        P.append(np.stack([R * np.sin(phi), y + shift * x / n, R * (1 - np.cos(phi))], 1))
    F = np.array([[2 * i, 2 * i + 2, 2 * i + 3, 2 * i + 1] for i in range(n)])
    return np.array(P), F


def test_contact_mid_interval_same_report():
    P, F = _rolled_strip([np.pi, 1.8 * np.pi, 2.3 * np.pi, 2.6 * np.pi])
    rep = _same(P, F)
    assert rep.status == "collision" and rep.first["position"] == 1 and 0 < rep.first["parameter"] < 1
    assert rep.first["kind"] == "faces meet"
    assert _same(P[::-1], F).status == "collision"
    assert _same(P, F, CollisionOptions(contact_tol=1e-3)).status == "collision"


def test_near_miss_same_report():
    P, F = _rolled_strip([np.pi, 1.5 * np.pi, 1.8 * np.pi, 2 * np.pi], shift=1 + 1e-6)
    rep = _same(P, F)
    assert rep.status == "collision-free"
    assert rep.closest_approach["position"] == 3 and 0 < rep.closest_approach["gap"] < 1e-5
    assert rep.closest_approach["faces"] == (5, 0)
    # a contact tolerance above the miss finds it
    assert _same(P, F, CollisionOptions(contact_tol=1e-3)).status == "collision"


@pytest.mark.parametrize("seed", range(3))
def test_catalogue_and_large_motions_same_report(seed):
    rng = np.random.default_rng(100 + seed)
    statuses = set()
    for seq in (voss_net(4, 5, seed=seed, n_positions=6), t_net(3, 5, seed=seed, n_positions=5),
                miura_ori(4, 4, n_positions=7), t_net(4, 6, seed=5, n_positions=5, t_range=(0.25, 3.0))):
        P, F = seq.positions, seq.faces
        statuses.add(_same(P, F).status)
        statuses.add(_same(P + rng.normal(scale=0.02, size=P.shape), F).status)
        wild = P[:3] + rng.normal(scale=0.5, size=P[:3].shape)
        statuses.add(_same(wild, F).status)
        statuses.add(_same(wild, F, CollisionOptions(continuous=False)).status)
        statuses.add(_same(P[::-1], F, CollisionOptions(contact_tol=1e-2)).status)
    assert statuses == {"collision", "collision-free"}


def test_single_position_and_two_positions_same_report():
    seq = voss_net(3, 4, seed=2, n_positions=2)
    _same(seq.positions[:1], seq.faces)
    _same(seq.positions[0], seq.faces)
    _same(seq.positions, seq.faces)


@pytest.mark.parametrize("shared", [False, True])
def test_swept_bound_below_the_gaps_along_the_motion(shared):
    """Where ``_swept_apart`` says a pair stays farther than t over a piece, the exact gap is above t at
    every sampled parameter (random, thin and nearly touching pairs under random linear motions)."""
    from algebra.collisions import _Pairs, _gaps, _swept_apart
    rng = np.random.default_rng(3 + shared)
    n = 400
    vi = rng.permutation(6 * n).reshape(n, 6)
    if shared:
        vi[:, 3] = vi[:, 0]
    pairs = _Pairs(np.arange(n), np.arange(n) + n, vi[:, :3], vi[:, 3:], np.zeros(n, dtype=np.int64))
    decided = 0
    for scale in (1.0, 0.3, 0.05):
        X0 = rng.normal(size=(6 * n, 3)) * [1.0, 1.0, rng.choice([1.0, 1e-3])]
        X1 = X0 + rng.normal(scale=scale, size=X0.shape)
        for t in (0.0, 0.05, 0.3):
            apart = _swept_apart(pairs, X0[None], X1[None], shared, t)
            decided += int(apart.sum())
            for s in np.linspace(0.0, 1.0, 41):
                g = _gaps(pairs, X0[None], X1[None], np.full(n, s), shared)
                assert np.all(g[apart] > t - 1e-12), float((t - g[apart]).max())
    assert decided > 0
