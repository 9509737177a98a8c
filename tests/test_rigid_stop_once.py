"""numeric.refine's ``rigid_stop`` in one pass (loop8): the first-order rigidity test sits in
numeric.sequence.solve after stage (1), so the positions stage runs once per round; before, the
capped round was a solve of its own and a round not proved rigid was solved again from the start.

The reference below is that two-pass algorithm written out (numeric.refine at main 2b3395c): the
round with stage (3) capped at 0 iterations, kept when its stages are (1) and (3) only, the result
succeeded and every position is proved rigid; else the round solved again without the cap.  Both
outcomes (proved rigid; the proof mocked to fail) must equal it bit for bit.
"""
import numpy as np
import pytest

import numeric.refine as refine_mod
import numeric.sequence.solve as solve_mod
from numeric.catalog import vertex_star
from numeric.refine import refine_sequence


def _two_pass(P, F, gs, derivs, opts, proof):
    res = refine_mod._round_solve(P, F, gs, derivs, opts, 0)
    names = [name for name, _ in res.meta["stages"]]
    if names == ["positions", "joint"] and res.sequence is not None and res.success:
        if all(proof(X, F).rigid for X in res.positions):
            return res, True
    return refine_mod._round_solve(P, F, gs, derivs, opts, opts.iterations), False


def _without_time(report: str) -> str:
    return report.rsplit(", ", 1)[0]


@pytest.fixture(scope="module")
def star():
    return vertex_star(6, seed=1, planar=False, n_positions=6)


@pytest.mark.parametrize("proved", [True, False])
def test_rigid_stop_runs_stage_one_once_and_equals_the_two_pass_round(star, monkeypatch, proved):
    real = solve_mod.first_order_rigidity

    def proof(V, F):
        p = real(V, F)
        return p if proved else type(p)(False, p.sigma, p.sigma_max, p.bound)
    monkeypatch.setattr(solve_mod, "first_order_rigidity", proof)
    runs, inputs = [], []
    run = solve_mod._Stager.run

    def counted(self, name, *a, **k):
        runs.append((name, k.get("iterations")))
        return run(self, name, *a, **k)
    monkeypatch.setattr(solve_mod._Stager, "run", counted)
    once = refine_mod._rigid_stop_solve

    def captured(*a):
        inputs.append(a)
        return once(*a)
    monkeypatch.setattr(refine_mod, "_rigid_stop_solve", captured)
    res = refine_sequence(star, 1, tol=1.2e-4, rigid_stop=True)
    assert res.success, res.reason
    assert [name for name, _ in runs].count("positions") == 1          # stage (1) once
    assert res.rounds[0].stopped.startswith("first-order rigid") == proved
    # the same round by the two-pass algorithm
    monkeypatch.setattr(solve_mod._Stager, "run", run)
    P, F, gs, derivs, opts = inputs[0]
    old, stopped = _two_pass(P, F, gs, derivs, opts, proof)
    assert stopped == proved
    new, _ = once(P, F, gs, derivs, opts)
    new = new if new is not None else refine_mod._round_solve(P, F, gs, derivs, opts, opts.iterations)
    for a, b in ((new.positions, old.positions), (new.sequence.velocities, old.sequence.velocities),
                 (new.sequence.accelerations, old.sequence.accelerations)):
        assert np.array_equal(a, b)
    assert np.array_equal(new.metrics.emax_per_position, old.metrics.emax_per_position)
    assert np.array_equal(new.metrics.e2_per_position, old.metrics.e2_per_position)
    assert new.iterations == old.iterations and new.success == old.success
    assert [(n, _without_time(r)) for n, r in new.meta["stages"]] == \
        [(n, _without_time(r)) for n, r in old.meta["stages"]]
    assert new.meta["max_fl"] == old.meta["max_fl"]
    assert np.array_equal(res.positions, new.positions)
    if not proved:                                                      # the full joint stage ran
        assert ("joint", 0) in runs and [n for n, _ in new.meta["stages"]][:2] == ["positions", "joint"]
        assert "rigid_stop" not in new.meta
