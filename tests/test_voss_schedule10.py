"""The Voss fit's schedule (notes/voss10.md): in the class route's scored last round of a capped fit
(qmm.pipelines.class_refine.VOSS_STOP_STALLED) a run stops where its cost stalls (numeric.voss_refine.STOP_DROP
over STALL_WINDOW evaluations), and a run that stopped so, or at the cap with its cost stalled (STALL_DROP), is
not followed by the second scaling (FIT_SCALINGS); every other round, and a run still descending at the cap,
keep session 9's schedule.

Here the mechanism on a small net (a cap of 4 evaluations forces the capped path): a run stopped at its stall
is the run capped there, bit for bit; with no stall the old two-run fit, bit for bit; stalled at the cap, the
first scaling alone; and the class route asks for it only in the scored round above VOSS_FIT_FULL_VERTICES.
Table 1's rows on the new path (16d, 23r) are in tests/test_voss_stable9.py."""
from __future__ import annotations

import numpy as np
import pytest

import numeric.voss_refine as vr
import qmm.pipelines.class_refine as cr
from numeric.catalog import voss_net
from qmm.pipelines.flexion import subdivided_reference

CAP = 4
WINDOW = 2           # STALL_WINDOW for runs of CAP evaluations


def _target():
    return subdivided_reference(voss_net(4, 4, seed=1, n_positions=4), 1, 0)


def _same(a, b):
    """Two VossFits equal in every number they report (net, distances, evaluations, status, alternatives)."""
    assert len(a.alternatives) == len(b.alternatives)
    for f, g in zip((a,) + a.alternatives, (b,) + b.alternatives):
        assert np.array_equal(f.positions, g.positions)
        assert (f.distance, f.rms, f.status) == (g.distance, g.rms, g.status)
    assert a.evaluations == b.evaluations


def test_stalled_compares_the_least_cost_before_and_within_the_last_window(monkeypatch):
    monkeypatch.setattr(vr, "STALL_WINDOW", 3)
    assert not vr._stalled([5.0, 4.0, 3.0], 0.1)                     # no evaluation before the window
    assert vr._stalled([5.0, 1.0, 2.0, 0.95, 3.0], 0.1)               # least 1.0 -> 0.95: a fall of 5 %
    assert not vr._stalled([5.0, 1.0, 2.0, 0.85, 3.0], 0.1)           # 15 %
    assert vr._stalled([5.0, 1.0, 9.0, 9.0, 9.0], 0.1)                # rejected trial points only: no fall
    assert not vr._stalled([500.0, 400.0, 10.0, 10.0, 10.0], 0.1)     # infeasible nets' costs before


@pytest.fixture
def target_and_old():
    T = _target()
    old = {s: vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **({"reference": T.V} if s else {}))
           for s in (False, True)}
    assert all(f.evaluations == 2 * CAP for f in old.values())     # both scalings ran to the cap
    return T, old


def test_stop_here_asks_a_stalled_cost_and_no_nearer_net_in_the_window(monkeypatch):
    monkeypatch.setattr(vr, "STALL_WINDOW", 3)
    monkeypatch.setattr(vr, "STOP_DROP", 0.1)
    stalled = [5.0, 1.0, 2.0, 0.95, 3.0]
    assert vr._stop_here(stalled, 0) and vr._stop_here(stalled, 2)
    assert not vr._stop_here(stalled, 3)                          # a nearer net at the 3rd evaluation
    assert not vr._stop_here([5.0, 1.0, 2.0, 0.85, 3.0], 0)       # the cost still falls


def test_a_run_stopped_at_its_stall_is_the_run_capped_there_bit_for_bit(monkeypatch, target_and_old):
    T, _ = target_and_old
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STOP_DROP", 1.0)                   # stalled as soon as the window has a before
    new = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, stop_stalled=True)
    assert new.evaluations == WINDOW + 1 and new.status == vr.CAP_STATUS
    monkeypatch.setattr(vr, "FIT_SCALINGS", vr.FIT_SCALINGS[:1])
    _same(new, vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=WINDOW + 1))


def test_a_scored_run_stops_at_most_at_the_cap_as_the_run_capped_there_bit_for_bit(monkeypatch, target_and_old):
    T, _ = target_and_old
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STOP_DROP", 1.0)
    monkeypatch.setattr(vr, "STALL_DROP", 1.0)                  # no second scaling, stopped or capped
    new = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, stop_stalled=True, reference=T.V)
    k = new.evaluations
    assert WINDOW < k <= CAP
    monkeypatch.setattr(vr, "FIT_SCALINGS", vr.FIT_SCALINGS[:1])
    _same(new, vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=k, reference=T.V))


@pytest.mark.parametrize("scored", [False, True])
def test_without_a_stall_the_two_run_fit_bit_for_bit(monkeypatch, target_and_old, scored):
    T, old = target_and_old
    ref = {"reference": T.V} if scored else {}
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STOP_DROP", -1.0)                  # no run stalls: a fall of more than 100 % asked
    monkeypatch.setattr(vr, "STALL_DROP", -1.0)
    _same(vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, stop_stalled=True, **ref), old[scored])
    monkeypatch.setattr(vr, "STOP_DROP", 1.0)                   # stop_stalled False ignores a stall
    monkeypatch.setattr(vr, "STALL_DROP", 1.0)
    _same(vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **ref), old[scored])


@pytest.mark.parametrize("scored", [False, True])
def test_stalled_at_the_cap_the_first_scaling_alone_bit_for_bit(monkeypatch, target_and_old, scored):
    T, _ = target_and_old
    ref = {"reference": T.V} if scored else {}
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STOP_DROP", -1.0)                  # runs to the cap
    monkeypatch.setattr(vr, "STALL_DROP", 1.0)                  # and stalled there
    new = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, stop_stalled=True, **ref)
    assert new.evaluations == CAP
    monkeypatch.setattr(vr, "FIT_SCALINGS", vr.FIT_SCALINGS[:1])
    _same(new, vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **ref))


def test_the_class_route_asks_it_of_the_scored_capped_round_only(monkeypatch):
    seen = []
    real = vr.fit_voss_net

    def fit(X, gs, **kw):
        seen.append((kw.get("reference") is not None, kw.get("stop_stalled", False), kw.get("max_evaluations")))
        return real(X, gs, **kw)

    monkeypatch.setattr(vr, "fit_voss_net", fit)
    seq = voss_net(3, 3, seed=1, n_positions=4)
    target = subdivided_reference(seq, 2, 0)                     # rounds of 49 and 169 vertices
    assert cr._candidate("voss", seq, 2, 0, target, None, {}).distance is not None
    assert seen == [(False, False, None), (True, True, cr.VOSS_FIT_EVALUATIONS)]
    seen.clear()
    monkeypatch.setattr(cr, "VOSS_FIT_FULL_VERTICES", 0)         # every round capped: only the scored one stops
    cr._candidate("voss", seq, 2, 0, target, None, {})
    assert seen == [(False, False, cr.VOSS_FIT_EVALUATIONS), (True, True, cr.VOSS_FIT_EVALUATIONS)]
    seen.clear()
    monkeypatch.setattr(cr, "VOSS_STOP_STALLED", False)          # session 9's schedule
    cr._candidate("voss", seq, 2, 0, target, None, {})
    assert [s[1] for s in seen] == [False, False]
