"""numeric.polish.polish_sequence runs inside numeric.sparse.heap.retained_heap (notes/r20b11.md):
speed only.  Against the same polish with the policy switched off (``retained_heap`` replaced by a
null context, the code before): every array and every stage report of the result the same bits,
on row 20b's refined sequence polished as the certified pipeline does (shape free, its velocities
and accelerations: the shape-free positions stage stalls, the derivatives stage proves every
position unreachable) and on a held, converging polish of a perturbed Miura-ori; and the heap's
policy is restored after the polish, also where it raises."""
import dataclasses
import sys
from contextlib import nullcontext
from pathlib import Path

import numpy as np
import pytest

import numeric.polish as polish
import numeric.sparse.heap as heap
from numeric import catalog
from numeric.errors import MeshError

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_values_first9 import row20b  # noqa: E402,F401  (row 20b's refined sequence, a module fixture)


def _fields(res):
    out = {}
    for f in dataclasses.fields(res):
        if f.name == "time":
            continue
        v = getattr(res, f.name)
        if f.name == "stages":
            v = tuple((dataclasses.replace(s, time=0.0), s.history, s.linear_history) for s in v)
        elif f.name == "nontrivial_flexions":
            v = tuple(v)
        out[f.name] = v
    return out


def _assert_same(a, b):
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for k in fa:
        x, y = fa[k], fb[k]
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            assert (x is None) == (y is None) and (x is None or np.array_equal(x, y)), k
        elif isinstance(x, float) and np.isnan(x):
            assert np.isnan(y), k
        else:
            assert x == y, k


def _both(monkeypatch, *args, **kw):
    new = polish.polish_sequence(*args, **kw)
    assert heap._depth == 0
    with monkeypatch.context() as m:
        m.setattr(polish, "retained_heap", nullcontext)
        old = polish.polish_sequence(*args, **kw)
    return new, old


def test_row_20b_shape_free(monkeypatch, row20b):
    new, old = _both(monkeypatch, row20b.positions, row20b.faces, free_shape=True,
                     velocities=row20b.velocities, accelerations=row20b.accelerations)
    _assert_same(new, old)
    assert not new.converged and new.stages[0].status == "stalled"
    assert any(s.status == "unreachable" for s in new.stages[1:])


def test_held_miura_converges_the_same(monkeypatch):
    seq = catalog.get("miura_ori", n_positions=4, rows=3, cols=4)
    P = seq.positions.copy()
    P[1:] += 1e-8 * np.random.default_rng(3).standard_normal(P[1:].shape)      # M_0 held as given
    new, old = _both(monkeypatch, P, seq.faces)
    _assert_same(new, old)
    assert new.converged


def test_policy_restored_after_an_error():
    seq = catalog.get("miura_ori", n_positions=2, rows=3, cols=4)
    with pytest.raises(MeshError):
        polish.polish_sequence(seq.positions, seq.faces, reference=5)
    assert heap._depth == 0
