"""The Voss fit's schedule (notes/voss10.md): the class route's scored last round does not follow a run that
stopped at its evaluation cap with its cost stalled (numeric.voss_refine._stalled) by the second scaling
(numeric.voss_refine.FIT_SCALINGS); every other round, and a run still descending at the cap, keeps it.

Here the mechanism on a small net (a cap of 4 evaluations forces the capped path): with every capped run
called stalled, the fit is the first scaling's run alone, bit for bit; with none, the old two-run fit, bit for
bit; and the class route asks for it only in the scored round.  Table 1's rows on the new path (16d, 23r) are in
tests/test_voss_stable9.py."""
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
    monkeypatch.setattr(vr, "STALL_DROP", 0.1)
    assert not vr._stalled([5.0, 4.0, 3.0])                     # no evaluation before the window
    assert vr._stalled([5.0, 1.0, 2.0, 0.95, 3.0])               # least 1.0 -> 0.95: a drop of 5 %
    assert not vr._stalled([5.0, 1.0, 2.0, 0.85, 3.0])           # 15 %
    assert vr._stalled([5.0, 1.0, 9.0, 9.0, 9.0])                # rejected trial points only: no drop
    assert not vr._stalled([500.0, 400.0, 10.0, 10.0, 10.0])     # infeasible nets' costs before


@pytest.mark.parametrize("scored", [False, True])
def test_a_stalled_capped_run_alone_is_the_first_scaling_alone_bit_for_bit(monkeypatch, scored):
    T = _target()
    ref = {"reference": T.V} if scored else {}
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STALL_DROP", 1.0)                   # every capped run stalled
    new = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, rescale_stalled=False, **ref)
    assert new.evaluations == CAP
    monkeypatch.setattr(vr, "FIT_SCALINGS", vr.FIT_SCALINGS[:1])
    _same(new, vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **ref))


@pytest.mark.parametrize("scored", [False, True])
def test_a_capped_run_still_descending_keeps_the_second_scaling_bit_for_bit(monkeypatch, scored):
    T = _target()
    ref = {"reference": T.V} if scored else {}
    old = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **ref)
    assert old.evaluations == 2 * CAP                            # both scalings ran (the capped path)
    monkeypatch.setattr(vr, "STALL_WINDOW", WINDOW)
    monkeypatch.setattr(vr, "STALL_DROP", -1.0)                  # no capped run stalled
    _same(vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, rescale_stalled=False, **ref), old)
    monkeypatch.setattr(vr, "STALL_DROP", 1.0)                   # rescale_stalled=True ignores the stall
    _same(vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=CAP, **ref), old)


def test_the_class_route_asks_it_of_the_scored_last_round_only(monkeypatch):
    seen = []

    def fit(X, gs, **kw):
        seen.append((X.shape[0], kw.get("reference") is not None, kw["rescale_stalled"], kw.get("max_evaluations")))
        return real(X, gs, **kw)

    real = vr.fit_voss_net
    monkeypatch.setattr(vr, "fit_voss_net", fit)
    monkeypatch.setattr(cr, "VOSS_FIT_FULL_VERTICES", 0)         # every round capped
    seq = voss_net(3, 3, seed=1, n_positions=4)
    target = subdivided_reference(seq, 2, 0)
    cand = cr._candidate("voss", seq, 2, 0, target, None, {})
    assert cand.distance is not None
    assert [s[1:] for s in seen] == [(False, True, cr.VOSS_FIT_EVALUATIONS), (True, False, cr.VOSS_FIT_EVALUATIONS)]
    seen.clear()
    monkeypatch.setattr(cr, "VOSS_RESCALE_SCORED", True)        # the session-9 schedule
    cr._candidate("voss", seq, 2, 0, target, None, {})
    assert [s[2] for s in seen] == [True, True]
