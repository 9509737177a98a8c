"""numeric.refine.refine_sequence runs each round inside numeric.sparse.heap.retained_heap
(notes/r20b11.md): speed only.  Against the same refinement with the policy switched off
(``retained_heap`` replaced by a null context in numeric.refine, the code before): the returned
positions, velocities, accelerations and every round's record (but its time) the same bits, on row
20b's input (vertex star of valence 6, two rounds, the rigid stop: both rounds stop first-order
rigid) and on a round that runs its joint stage (no rigid stop); the heap's policy restored."""
import dataclasses
import re
from contextlib import nullcontext

import numpy as np

import numeric.refine as refine
import numeric.sparse.heap as heap
from numeric import catalog
from numeric.catalog import vertex_star

_TIME = re.compile(r"\d+\.\d+ ?s\b")


def _flat(v):
    """Dataclass records (IsometryMetrics holds arrays) as comparable tuples of bytes."""
    if dataclasses.is_dataclass(v):
        return tuple((f.name, _flat(getattr(v, f.name))) for f in dataclasses.fields(v))
    if isinstance(v, np.ndarray):
        return (v.shape, v.tobytes())
    return v


def _record(res):
    seq = res.sequence
    rounds = []
    for r in res.rounds:
        d = {f.name: _flat(getattr(r, f.name)) for f in dataclasses.fields(r) if f.name != "time"}
        d["stages"] = tuple(_TIME.sub("<t>", s) for s in d["stages"])
        rounds.append(d)
    return (res.positions, res.faces, None if seq is None else seq.velocities,
            None if seq is None else seq.accelerations, rounds, res.success, _flat(res.start_metrics))


def _assert_same(new, old):
    a, b = _record(new), _record(old)
    for x, y in zip(a[:4], b[:4]):
        assert (x is None) == (y is None) and (x is None or np.array_equal(x, y))
    assert a[4] == b[4] and a[5] == b[5] and a[6] == b[6]


def _both(monkeypatch, *args, **kw):
    new = refine.refine_sequence(*args, **kw)
    assert heap._depth == 0
    with monkeypatch.context() as m:
        m.setattr(refine, "retained_heap", nullcontext)
        old = refine.refine_sequence(*args, **kw)
    return new, old


def test_row_20b_input(monkeypatch):
    star = vertex_star(6, seed=1, planar=False, n_positions=6)
    new, old = _both(monkeypatch, star, 2, tol=1.2e-4, rigid_stop=True)
    _assert_same(new, old)
    assert new.success and all(r.stopped.startswith("first-order rigid") for r in new.rounds)


def test_round_with_its_joint_stage(monkeypatch):
    seq = catalog.get("miura_ori", n_positions=3, rows=2, cols=2)
    new, old = _both(monkeypatch, seq, 1)
    _assert_same(new, old)
    assert new.rounds[0].stopped == "" and new.rounds[0].iterations > 0
