"""Stage (2) of the staged LM solve stops at the joint stage's goal (numeric.sequence.solve,
notes/flex6.md): fewer iterations, the same polished flexion as running it to its cap (the previous
code, reproduced here by dropping that goal), bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from numeric.sequence import solve as S
from numeric.starts import cylinder_moebius_grid, random_skew_grid


def _stage_iterations(res):
    import re
    return {name: int(re.search(r"after (\d+) iterations", rep).group(1)) for name, rep in res.meta["stages"]}


def _free_solve(mesh):
    from qmm.pipelines.flexion import handle_within_reach
    return handle_within_reach(mesh, None, 5, 0.05, free_base=True)[0]


@pytest.mark.parametrize("mesh", [cylinder_moebius_grid(), random_skew_grid(4, 4, seed=2)],
                         ids=["5/23l", "skew4x4_seed2"])
def test_derivative_stage_stops_at_the_joint_goal_with_the_same_result(mesh, monkeypatch):
    new = _free_solve(mesh)
    its = _stage_iterations(new)
    assert new.success and new.exact
    assert its["derivatives"] < 10 and its["joint"] == 0      # (3) starts at its goal

    run = S._Stager.run

    def to_the_cap(self, name, *a, **kw):                     # the previous stage (2): no goal
        if name == "derivatives":
            kw = dict(kw, goal_emax=None)
        return run(self, name, *a, **kw)
    monkeypatch.setattr(S._Stager, "run", to_the_cap)
    old = _free_solve(mesh)
    assert _stage_iterations(old)["derivatives"] > its["derivatives"]
    assert np.array_equal(new.positions, old.positions)
    assert np.array_equal(new.sequence.velocities, old.sequence.velocities)
    assert np.array_equal(new.sequence.accelerations, old.sequence.accelerations)
    assert new.metrics.emax == old.metrics.emax


def test_derivative_stage_without_isometric_positions_runs_as_before():
    """Where stage (1) does not reach the target (a rigid random 4x4), stage (2) keeps its cap."""
    res = _free_solve(random_skew_grid(4, 4, seed=5))
    assert _stage_iterations(res)["derivatives"] == 10
