"""The collision check of coll11 (issue 12) reports what main bbcd02e's did, bit for bit.

coll11 changed algebra/collisions.py in three ways: the broad phase tests only the two axes its sweep leaves
open; reductions over axes of length 2-9 are chains of ufuncs; and the bisection drops what an event known
in the piece already beats (``_stops``).  tests/collisions_main11.py is main bbcd02e's module verbatim; every
report field but the time must be equal, compared as JSON text (so -0.0 against 0.0 would count): on the 15
sequences that ``benchmarks/table1.py --class-only`` and ``benchmarks/flex_table1.py`` hand to the check
(captured from a run of both, tests/data/coll11_sequences.npz: 16b, 17c and 23r meet between positions), and
on made inputs: faces touching exactly at one position, near-touching ones just inside and just outside the
contact tolerance, hinges folding shut at a position, thin and degenerate faces, rolled strips, noisy
catalogue flexions with many positions and other tolerances.  And the pieces: the broad phase's pairs, the
short reductions' bits.
"""
import json
import os

import numpy as np
import pytest

import collisions_main11 as main11
from algebra import collisions as C
from algebra.collisions import CollisionOptions, check_collisions
from numeric.catalog import miura_ori, t_net, voss_net
from record_helpers import without_closest_bound
from test_collisions_groups import _rolled_strip

DATA = os.path.join(os.path.dirname(__file__), "data")
SEQ = np.load(os.path.join(DATA, "coll11_sequences.npz"))
NAMES = sorted(k[:-2] for k in SEQ.files if k.endswith("_P"))


def _text(rep):
    d = without_closest_bound(rep.to_dict())
    d.pop("time")
    return json.dumps(d, sort_keys=True, default=repr)


def _same(P, F, options=None):
    new, old = check_collisions(P, F, options), main11.check_collisions(P, F, options)
    assert _text(new) == _text(old), (_text(new), _text(old))
    return new


@pytest.mark.parametrize("name", NAMES)
def test_captured_sequences_same_report(name):
    rep = _same(SEQ[name + "_P"], SEQ[name + "_F"])
    contacts = {"16b": ((8, 455), 2), "17c": ((122, 133), 2), "23r": ((357, 381), 2)}
    if name in contacts:
        assert (rep.first["faces"], rep.first["position"]) == contacts[name] and 0 < rep.first["parameter"] < 1
    else:
        assert rep.status == "collision-free"


def test_captured_sequences_cover_the_class_rows():
    assert len(NAMES) == 15 and {"16b", "17c", "23r", "17a", "f22", "f5_23l", "5_23l"} <= set(NAMES)


def _two_quads(heights, dx=0.0, thin=0.6):
    """Quad 0 fixed in z = 0; quad 1 above it at height h (one per position), shifted by dx along x, its
    width ``thin``; quad 2 shares an edge with quad 0, quad 3 a vertex."""
    base = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0.3], [2, 1, 0.3], [2, 2, 0.1]], float)
    P = []
    for h in heights:
        top = np.array([[0.2 + dx, 0.2, h], [0.2 + dx + thin, 0.2, h], [0.2 + dx + thin, 0.8, h],
                        [0.2 + dx, 0.8, h]])
        P.append(np.concatenate([base, top]))
    F = np.array([[0, 1, 2, 3], [7, 8, 9, 10], [1, 4, 5, 2], [2, 5, 6, 6]])
    F[3] = [2, 5, 6, 3]
    return np.array(P), F


@pytest.mark.parametrize("case", ["touch_at_position", "inside_tol", "outside_tol", "through", "thin",
                                  "needle", "static"])
def test_made_contacts_same_report(case):
    tol = C.CONTACT_TOL
    if case == "touch_at_position":
        P, F = _two_quads([0.5, 0.3, 0.1, 0.0, 0.1, 0.2])
    elif case == "inside_tol":      # the closest approach just inside the contact tolerance (of the mean edge)
        P, F = _two_quads([0.4, 0.2, 0.9 * tol, 0.2, 0.4])
    elif case == "outside_tol":     # ... and just outside it: collision-free
        P, F = _two_quads([0.4, 0.2, 3 * tol, 0.2, 0.4])
    elif case == "through":         # passes through between positions
        P, F = _two_quads([0.5, 0.25, -0.25, -0.5])
    elif case == "thin":            # a sliver face (width 1e-7) sweeping close over the others
        P, F = _two_quads(np.linspace(0.3, 1e-3, 9), dx=0.1, thin=1e-7)
    elif case == "needle":          # a nearly degenerate face (width 1e-9) moving sideways at a small height
        P, F = _two_quads(np.full(8, 2e-3), dx=0.0, thin=1e-9)
        P[:, 7:, 0] += np.linspace(0, 3, 8)[:, None]
    else:
        P, F = _two_quads([0.5, 0.0, 0.5])
    rep = _same(P, F)
    _same(P[::-1], F)
    _same(P, F, CollisionOptions(contact_tol=1e-3))
    _same(P, F, CollisionOptions(continuous=False))
    if case in ("touch_at_position", "inside_tol", "through"):
        assert rep.status == "collision"
    if case in ("outside_tol", "thin"):
        assert rep.status == "collision-free"


def _hinge(angles):
    """Two unit squares sharing the edge x = 0, the second turned about it by ``angles`` (pi: flat, 0: folded
    shut onto the first)."""
    P = [np.array([[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0], [np.cos(a), 0, np.sin(a)], [np.cos(a), 1, np.sin(a)]])
         for a in angles]
    return np.array(P, float), np.array([[0, 3, 2, 1], [0, 1, 5, 4]])


def test_hinges_folding_shut_same_report():
    _same(*_hinge(np.linspace(np.pi, 0.0, 7)))                 # folded shut exactly at the last position
    _same(*_hinge(np.linspace(np.pi, -0.3, 7)))                # folds through between positions
    rep = _same(*_hinge(np.linspace(np.pi, 0.05, 9)))
    assert rep.status == "collision-free"


def test_rolled_strips_same_report():
    _same(*_rolled_strip([np.pi, 1.8 * np.pi, 2.3 * np.pi, 2.6 * np.pi]))
    _same(*_rolled_strip(np.linspace(np.pi, 2 * np.pi, 12), shift=1 + 1e-6, n=8))
    P, F = _rolled_strip(np.linspace(np.pi, 2 * np.pi, 12), shift=1 + 1e-6, n=8)
    _same(P, F, CollisionOptions(contact_tol=1e-3))


@pytest.mark.parametrize("seed", range(2))
def test_flexions_with_many_positions_same_report(seed):
    """Many positions and pieces, noise, large motions, reversed order, other contact tolerances; both
    statuses."""
    rng = np.random.default_rng(200 + seed)
    statuses = set()
    for seq in (voss_net(4, 5, seed=seed, n_positions=16), t_net(4, 6, seed=5, n_positions=12,
                                                                     t_range=(0.25, 3.0)),
                miura_ori(5, 5, n_positions=14)):
        P, F = seq.positions, seq.faces
        statuses.add(_same(P, F).status)
        statuses.add(_same(P + rng.normal(scale=0.01, size=P.shape), F).status)
        statuses.add(_same(P[::-1], F, CollisionOptions(contact_tol=1e-2)).status)
        statuses.add(_same(P[::2], F, CollisionOptions(contact_tol=1e-3)).status)
    assert statuses == {"collision", "collision-free"}


def test_box_pairs_same_as_main():
    rng = np.random.default_rng(5)
    for k in range(200):
        n = int(rng.integers(1, 300))
        c = rng.normal(size=(n, 3)) * rng.choice([0.1, 1.0, 10.0])
        w = rng.random((n, 3)) * rng.choice([0.01, 0.3, 3.0])
        if k % 3 == 0:                               # ties in every coordinate
            c, w = np.round(c, 1), np.round(w, 1)
        new, old = C._box_pairs(c - w, c + w), main11._box_pairs(c - w, c + w)
        assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(new, old))


def test_short_reductions_same_bits():
    rng = np.random.default_rng(6)
    for shape in ((1000, 3), (2, 300, 3, 3), (50, 9), (400, 2)):
        x = rng.normal(size=shape) * rng.choice([1e-200, 1e-8, 1.0, 1e150], size=shape[:-1] + (1,))
        x[rng.random(shape) < 0.05] = 0.0
        if shape[-1] == 3:
            assert np.array_equal(C._norm(x), np.sqrt(np.add.reduce(x * x, axis=-1)))
        d = np.abs(x)
        assert np.array_equal(C._min_last(d), d.min(-1)) and np.array_equal(C._max_last(d), d.max(-1))
        if x.ndim >= 3:
            assert np.array_equal(C._centroid(x), x.mean(-2))
    P = rng.normal(size=(100, 4, 3))
    assert np.array_equal(C._centroid(P), P.mean(-2))


def test_stops_prune_and_reports_stay(monkeypatch):
    """``_stops`` drops bisection intervals after an event known in the piece (a hinge's, the first class's)
    and whole pieces after a piece with an event; on inputs where both happen the reports are main's."""
    within, after = [], []
    orig = C._stops

    def spy(known, snaps):
        stop = orig(known, snaps)
        within.append(int((np.isfinite(stop) & (stop >= 0)).sum()))
        after.append(int((stop < 0).sum()))
        return stop

    monkeypatch.setattr(C, "_stops", spy)
    _same(*_hinge(np.linspace(np.pi, -0.3, 7)))
    _same(*_rolled_strip([np.pi, 1.8 * np.pi, 2.3 * np.pi, 2.6 * np.pi]))
    _same(*_two_quads([0.5, 0.3, 0.1, 0.0, 0.1, 0.2]))
    _same(*_two_quads([0.5, 0.25, -0.25, -0.5]))
    assert sum(within) > 0 and sum(after) > 0
