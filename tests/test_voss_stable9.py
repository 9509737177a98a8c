"""The Voss fit's answer is a property of its input, not a draw of rounding (notes/voss9.md, notes/vcap9.md).

Until session 8 the Voss fits of the class route's rounds above 100 vertices stopped at a cap of 20
evaluations far from a stationary point, and a relative 1e-15 change of the Jacobian moved the route's distance
by up to 2x (Table 1 row 17c round 2: 9.27e-2 .. 9.72e-2; 23r 5.4e-2 .. 1.2e-1).  With the edge barrier and the
pulled angle start (numeric.voss_refine) every round either stops on its tolerances or, above
qmm.pipelines.class_refine.VOSS_FIT_FULL_VERTICES, at the route's cap VOSS_FIT_EVALUATIONS (60 since vcap9),
and the same perturbation moves the route's distance (the largest vertex distance to CC^r(M_0) over its bbox
diagonal, what qmm.pipelines.class_refine compares between classes) by at most ~1e-6 relative.  Here, at the
route's own cap: row 17c (fast; 169 vertices in round 2, which converges within the cap) and row 23r (slow; 121
and 441 vertices, both rounds stopped by the cap), each against the old settings on the same row, where the
same draws scatter.  Since session 10 (notes/voss10.md) the scored last round of a capped fit stops a run where
its cost stalls and runs no second scaling after it (qmm.pipelines.class_refine.VOSS_STOP_STALLED): row 16d
(fast; one round of 165 vertices, stopped at its stall) and 23r's round 2 (stalled at the cap) take that path,
stable, and at the distance of session 9's schedule (23r bit for bit).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import numeric.voss_refine as vr
import qmm.pipelines.class_refine as cr
from qmm.pipelines.flexion import subdivided_reference

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

#: The perturbation of the Jacobian: about its own rounding.
PERTURBATION = 1e-15
#: The stability asked of the route's distance (relative) under that perturbation.
STABLE_RTOL = 1e-6
#: What "chaotic" means for the old settings: two draws whose distances differ by more than this (relative).
CHAOTIC_RTOL = 1e-3
#: The least-squares status of a run stopped by its evaluation cap (scipy's and numeric.trust_region's).
CAP_STATUS = 0


def _row(name):
    import class_fits
    seq, rounds, ref, _ = class_fits.table_rows({name})[name]
    return seq, rounds, ref, subdivided_reference(seq, rounds, ref)


def _draws(monkeypatch, row, seeds):
    """The route's Voss distance per seed (None: unperturbed) and ``(vertices, status)`` of every round's runs."""
    seq, rounds, ref, target = row
    real_jac, real_fit = vr.positions_jacobian, vr.fit_voss_net
    out, statuses = [], []

    def fit(*a, **k):
        f = real_fit(*a, **k)
        statuses.extend((a[0].shape[0], g.status) for g in (f,) + f.alternatives
                        if g.status != -1)                                  # -1: the nearest evaluated
        return f

    monkeypatch.setattr(vr, "fit_voss_net", fit)
    for seed in seeds:
        if seed is None:
            monkeypatch.setattr(vr, "positions_jacobian", real_jac)
        else:
            rng = np.random.default_rng(seed)
            monkeypatch.setattr(vr, "positions_jacobian", lambda z, c, g, method=None, rng=rng:
                                real_jac(z, c, g, method) * (1 + PERTURBATION * rng.standard_normal((z.size,) + (
                                    int(np.prod(g)), 3))))
        cand = cr._candidate("voss", seq, rounds, ref, target, None, {})
        assert cand.distance is not None, cand.note
        out.append(cand.distance)
    monkeypatch.setattr(vr, "positions_jacobian", real_jac)
    monkeypatch.setattr(vr, "fit_voss_net", real_fit)
    return np.array(out), statuses


def _old_settings(monkeypatch):
    """Session 8's fit (its bits: main fd58708's Table 1 distances, checked below): no barrier, the angle start
    without pull (finite differences), the complex step, scipy's trf, the cap of 20 above 100 vertices, the last
    round not scored against CC^r(M_0)."""
    monkeypatch.setitem(cr._FITTERS, "voss", cr._per_round(cr._voss_fit))
    monkeypatch.setattr(vr, "BARRIER_WEIGHT", 0.0)
    monkeypatch.setattr(vr, "ANGLE_START_PULL", 0.0)
    monkeypatch.setattr(vr, "JACOBIAN_METHOD", "complex")
    monkeypatch.setattr(vr, "FIT_SOLVER", "scipy")
    monkeypatch.setattr(cr, "VOSS_FIT_EVALUATIONS", 20)


def _check(monkeypatch, name, seeds, old_seeds, main_distance):
    row = _row(name)
    d, statuses = _draws(monkeypatch, row, [None] + seeds)
    for vertices, status in statuses:     # every run stopped on ftol / gtol, or at the route's cap where it has one
        assert status in vr.STATIONARY_STATUS or (status == CAP_STATUS and vertices > cr.VOSS_FIT_FULL_VERTICES)
    assert np.max(np.abs(d - d[0])) <= STABLE_RTOL * d[0], d
    with monkeypatch.context() as mp:                          # the same row scatters with the old settings
        _old_settings(mp)
        old, _ = _draws(mp, row, [None] + old_seeds)
    assert old[0] == main_distance                             # the old settings are main's fit, bit for bit
    assert np.max(old) - np.min(old) > CHAOTIC_RTOL * np.min(old), old
    return d, statuses


def test_row_17c_voss_distance_is_stable_under_jacobian_rounding(monkeypatch):
    d, _ = _check(monkeypatch, "17c", [1, 2, 3], [1001, 1003, 1005], 0.09496797522464454)
    assert d[0] < 0.1                  # and nearer CC^2(M_0) than the converged old fit (9.716e-2 at cap >= 35)


def _runs_per_round(statuses, draws):
    """{vertices: runs per draw} from :func:`_draws`' statuses."""
    out = {}
    for vertices, _ in statuses:
        out[vertices] = out.get(vertices, 0) + 1
    return {v: k / draws for v, k in out.items()}


def _two_run_schedule(monkeypatch, row):
    """The route's Voss distance with session 9's schedule (every run to its tolerances or the cap, the second
    scaling after the cap)."""
    with monkeypatch.context() as mp:
        mp.setattr(cr, "VOSS_STOP_STALLED", False)
        d, statuses = _draws(mp, row, [None])
    return d[0], statuses


def test_row_16d_voss_distance_is_stable_with_one_capped_run(monkeypatch):
    """16d (165 vertices, one round, the T-net chosen): the scored round's first run stops at its stall, before
    the cap, and is not followed by the second scaling (notes/voss10.md); stable, and where the two-run schedule
    was."""
    row = _row("16d")
    d, statuses = _draws(monkeypatch, row, [None, 1, 2])
    assert statuses == [(165, CAP_STATUS)] * 3                  # one stopped run per draw: the new path
    assert np.max(np.abs(d - d[0])) <= STABLE_RTOL * d[0], d
    seq, rounds, ref, target = row
    assert cr._candidate("voss", seq, rounds, ref, target, None, {}).evaluations < cr.VOSS_FIT_EVALUATIONS
    two, two_statuses = _two_run_schedule(monkeypatch, row)
    assert two_statuses == [(165, CAP_STATUS)] * 2
    assert abs(two - d[0]) <= STABLE_RTOL * d[0]                # the second run brought it no nearer


@pytest.mark.slow
def test_row_23r_voss_distance_is_stable_under_jacobian_rounding(monkeypatch):
    row = _row("23r")
    d, statuses = _check(monkeypatch, "23r", [1, 2], [1000, 1001, 1005], 0.0630839777158105)
    assert CAP_STATUS in {s for _, s in statuses}   # its runs reach the route's cap (60): the capped path
    assert _runs_per_round(statuses, 3) == {121: 2, 441: 1}   # the scored round 2: one run (notes/voss10.md)
    two, two_statuses = _two_run_schedule(monkeypatch, row)
    assert _runs_per_round(two_statuses, 1) == {121: 2, 441: 2}
    assert two == d[0]                              # the second run of round 2 was never the route's net


@pytest.mark.slow
def test_row_16b_voss_distance_is_stable_with_its_last_round_stopped_at_the_stall(monkeypatch):
    """16b (165 and 585 vertices): round 2's run stops at its stall (its 39th evaluation; session 9's ran to ftol at
    the 47th, the route's net its 29th): stable, and the distance of session 9's schedule bit for bit."""
    row = _row("16b")
    d, statuses = _draws(monkeypatch, row, [None, 1, 2])
    assert statuses == [(165, CAP_STATUS), (165, CAP_STATUS), (585, CAP_STATUS)] * 3
    assert np.max(np.abs(d - d[0])) <= STABLE_RTOL * d[0], d
    two, two_statuses = _two_run_schedule(monkeypatch, row)
    assert two_statuses == [(165, CAP_STATUS), (165, CAP_STATUS), (585, 2)]      # round 2 to ftol
    assert two == d[0]
