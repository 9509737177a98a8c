"""numeric.polish's "check first, then build" (flex9, notes/flex9.md): a stage whose start meets its
goal is judged without building its Problem (``_Unbuilt``).  Against ``_CHECK_FIRST = False`` (the
Problem built first, the code before): the same output arrays bit for bit (sha256) and the same stage
reports, on the flex rows 22 (closure interpolation, held polish) and 5/23l (free-base solve, handle
continuation, held polish), on an input not in Table 1 (a voss_net's handle flexion, with the
certified loop's polish of given derivatives), and where the start does NOT meet the goal (perturbed
positions: Gauss-Newton runs in both paths)."""
from __future__ import annotations

import hashlib
import sys
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

import numeric.polish as npo
from numeric.polish import PolishOptions, polish_sequence

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def _sha(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(b"none" if a is None else np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def _reports(stages) -> list:
    skip = {"time"}
    return [tuple((f.name, repr(getattr(r, f.name))) for f in fields(r) if f.name not in skip) for r in stages]


def _both(run, monkeypatch):
    out = {}
    for flag in (False, True):
        monkeypatch.setattr(npo, "_CHECK_FIRST", flag)
        out[flag] = run()
    return out[False], out[True]


def _polish_key(pol):
    return (_sha(pol.positions, pol.velocities, pol.accelerations), _reports(pol.stages), pol.converged,
            pol.reason, repr(pol.emax), repr(pol.residual_13), repr(pol.residual_15), tuple(pol.nontrivial_flexions))


def _flex_key(res):
    sq = res.sequence
    pol = res.meta.get("polish")
    return (_sha(sq.positions, sq.velocities, sq.accelerations), repr(res.metrics.emax), str(pol))


def _timeless(text: str) -> str:
    import re
    return re.sub(r"\d+\.\d+ s\b", "T s", text)


@pytest.mark.parametrize("row", ["22", "5/23l"])
def test_flex_rows_bit_for_bit(row, monkeypatch):
    import flex_table1 as ft
    kind, data = ft.starts()[row]
    old, new = _both(lambda: ft.run_row(kind, data), monkeypatch)
    assert old.success and new.success
    ko, kn = _flex_key(old), _flex_key(new)
    assert ko[:2] == kn[:2]
    assert _timeless(ko[2]) == _timeless(kn[2])


def test_held_polish_checked_and_unmet_starts(monkeypatch):
    """The held polish of row 22's positions: as given (every start meets its goal: nothing built), and
    perturbed by 1e-7 (positions and derivatives need Gauss-Newton: the Problem is built in both paths)."""
    import flex_table1 as ft
    kind, (A, B) = ft.starts()["22"]
    res = ft.run_row(kind, (A, B))
    P, F = res.positions, A.F
    opts = PolishOptions(order=2, fixed_face=0, dense_qr=True)
    rng = np.random.default_rng(5)
    Q = P.copy()
    Q[1:] += 1e-7 * rng.standard_normal(Q[1:].shape)
    for X in (P, Q):
        old, new = _both(lambda: polish_sequence(X, F, reference=0, options=opts), monkeypatch)
        assert _polish_key(old) == _polish_key(new)
    assert sum(r.iterations for r in new.stages) > 0          # the perturbed case did run Gauss-Newton


def test_given_derivatives_not_in_table1(monkeypatch):
    """An input not in Table 1: voss_net seed 3's handle flexion (held M_0), then the certified loop's
    polish of it with its derivatives given (keep_given's check) -- both paths the same bits."""
    import numeric.catalog as cat
    from qmm.pipelines.flexion import handle_within_reach
    from numeric.mesh import QuadMesh
    seq = cat.get("voss_net", seed=3, n_positions=1)
    M = QuadMesh(seq.positions[0], seq.faces, seq.grid_shape)

    def run():
        res = handle_within_reach(M, None, 8, 0.05)[0]
        sq = res.sequence
        pol = polish_sequence(sq.positions, M.F, reference=int(res.reference), velocities=sq.velocities,
                              accelerations=sq.accelerations, options=PolishOptions(dense_qr=True))
        return res, pol
    (r0, p0), (r1, p1) = _both(run, monkeypatch)
    assert r0.success and r1.success
    assert _flex_key(r0)[:2] == _flex_key(r1)[:2]
    assert _polish_key(p0) == _polish_key(p1)
    assert any(r.step == "given" for r in p1.stages)
