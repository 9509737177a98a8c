"""The isogonal starts in lockstep (numeric.closure._lockstep_starts, notes/close9.md): the same numbers bit for bit.

``flexible_candidates`` runs the starts' Gauss-Newton stages together (one batched residual, Jacobian, SVD
and trial-point evaluation per iteration for every start in flight).  Against the one-start-at-a-time code
(``_LOCKSTEP = False``, the code before close9):

- every pattern's answer of ``_isogonal_starts`` (truncated and LM steps) on 17a and 22 of
  benchmarks/flex_table1.py: the same decisions, meshes (sha256 of the positions), gaps, stretches, moves,
  iterations and reasons, in the same order, for several widths of the lockstep;
- the first candidates of ``flexible_candidates`` on 17a, 22, random skew 3x3 grids and catalogue meshes
  (``rigid_skew``, ``chimera_3x3``): sha256 of the positions and every field;
- Table 1's 17a start (``interpolate(*_start_17a(), n_positions=4)``, rows 17a / 17b / 17c of
  benchmarks/table1.py) and flex 22 (N = 20): the interpolated positions, velocities and accelerations.
"""
from __future__ import annotations

import hashlib
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from numeric import closure as C
from numeric.starts import random_skew_grid

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def _sha(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def _fields(r):
    """A ClosureResult as comparable values (the positions by hash)."""
    if r is None:
        return None
    return tuple(_sha(getattr(r, f.name)) if f.name == "positions" else getattr(r, f.name) for f in fields(r))


def _table_mesh(row):
    from flex_table1 import starts
    m = starts()[row][1][0]
    return m.V, m.F


def _run(monkeypatch, lockstep, width, fn):
    monkeypatch.setattr(C, "_LOCKSTEP", lockstep)
    monkeypatch.setattr(C, "_LOCKSTEP_WIDTH", width)
    C._stretch_memo.cache_clear()
    return fn()


@pytest.mark.parametrize("row,damping", [("17a", "truncate"), pytest.param("17a", "lm", marks=pytest.mark.slow),
                                         ("22", "truncate")])
def test_lockstep_starts_are_the_one_at_a_time_starts(row, damping, monkeypatch):
    V, F = _table_mesh(row)
    pats = C.isogonal_sign_patterns(V)
    old = [(s, _fields(r)) for s, r in C._isogonal_starts(V, F, (4, 4), pats, damping, C.ClosureOptions())]
    assert len(old) == 16
    for width in (1, 3, 16):
        monkeypatch.setattr(C, "_LOCKSTEP_WIDTH", width)
        new = [(s, _fields(r)) for s, r in C._lockstep_starts(V, F, (4, 4), pats, damping, C.ClosureOptions())]
        assert new == old, (row, damping, width)


def _catalogue(name, seed):
    from numeric.design.named import chimera_3x3
    from numeric.catalog.rigid import rigid_skew
    seq = {"rigid_skew": lambda: rigid_skew(seed=seed, n_positions=2),
           "chimera_3x3": lambda: chimera_3x3(seed=seed, n_positions=2)}[name]()
    return np.asarray(seq.positions[0]), np.asarray(seq.faces)


def _inputs():
    out = [("17a",) + _table_mesh("17a"), ("22",) + _table_mesh("22")]
    for s in (2, 3, 11):
        m = random_skew_grid(3, 3, seed=s)
        out.append((f"skew{s}", m.V, m.F))
    for name, seed in (("rigid_skew", 7), ("chimera_3x3", 3)):
        out.append((f"{name}{seed}",) + _catalogue(name, seed))
    return out


@pytest.mark.parametrize("name,V,F", [pytest.param(*t, marks=pytest.mark.slow) if t[0] == "skew11" else t
                                      for t in _inputs()], ids=[t[0] for t in _inputs()])
def test_first_candidates_bit_for_bit(name, V, F, monkeypatch):
    def first_two():
        g = C.flexible_candidates(V, F, (4, 4), general=False)
        return [_fields(next(g, None)), _fields(next(g, None))]
    old = _run(monkeypatch, False, 8, first_two)
    new = _run(monkeypatch, True, C._LOCKSTEP_WIDTH, first_two)
    assert old[0] is not None
    assert new == old


def _interpolated(row, n):
    from flex_table1 import starts
    from numeric.flexion import interpolate
    A, B = starts()[row][1]
    seq = interpolate(A, B, n_positions=n, **({"tol": _paper_tol()} if row == "17a" else {})).sequence
    return [_sha(seq.positions), _sha(seq.velocities), _sha(seq.accelerations)]


def _paper_tol():
    import table1
    return table1.PAPER["17a"][4]


@pytest.mark.parametrize("row,n", [("17a", 4), ("22", 20)])
def test_interpolation_rows_bit_for_bit(row, n, monkeypatch):
    old = _run(monkeypatch, False, 8, lambda: _interpolated(row, n))
    new = _run(monkeypatch, True, 8, lambda: _interpolated(row, n))
    assert new == old
