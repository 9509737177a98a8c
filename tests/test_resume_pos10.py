"""numeric.polish: the shape-free positions stage skips, every other step, the finer trials that raised
``||c||`` by ``POLISH_RESUME_MARGIN`` at the step before, in the local-minimum regime (``_resume_factor``,
``_descent(start=...)``; notes/pos10.md), against the whole schedule every step (``_RESUME = [False]``:
the code before, bit for bit).

On row 20b's refined sequence (a stalled stage: every step accepted at the coarsest truncation, the
finer trials rejected at 13x and 300x) the polish is the same bit for bit with 4 of 18 factorisations
fewer; the stalled-looking stage that escapes (its 1e2 trial creeping to acceptance) keeps its path and
converges; converging shape-free polishes never resume; the rule and the fallback (nothing from the
resumed factor on reduces ``||c||``: the whole schedule) directly."""
import sys
from pathlib import Path

import numpy as np
import pytest

import numeric.polish as polish
from numeric import catalog
from numeric.polish import polish_sequence

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_values_first9 import row20b  # noqa: E402,F401  (row 20b's refined sequence, a module fixture)


def _polish(P, F, resume, **kw):
    """``polish_sequence(P, F, free_shape=True)`` with the resume on / off; also the trials
    (``_Stepper.step`` calls) and the ``start`` of every step (``_descent``)."""
    trials, starts = [], []
    step, descent = polish._Stepper.step, polish._descent

    def counted(self, factor):
        trials.append(factor)
        return step(self, factor)

    def spied(prob, stepper, x, nr, start=1.0, seen=None):
        starts.append(start)
        return descent(prob, stepper, x, nr, start, seen)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_RESUME", [resume])
        m.setattr(polish._Stepper, "step", counted)
        m.setattr(polish, "_descent", spied)
        res = polish_sequence(P, F, free_shape=True, **kw)
    return res, trials, starts


def _same(a, b):
    for x, y in ((a.positions, b.positions), (a.velocities, b.velocities), (a.accelerations, b.accelerations)):
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x, y)
    assert a.emax == b.emax and a.reason == b.reason and a.converged == b.converged
    assert len(a.stages) == len(b.stages)
    for s, t in zip(a.stages, b.stages):
        assert (s.name, s.iterations, s.status, s.stall, s.reason, s.residual) == \
            (t.name, t.iterations, t.status, t.stall, t.reason, t.residual)
        assert s.history == t.history and s.linear_history == t.linear_history


def test_row_20b_same_bits_fewer_factorisations(row20b):
    P, F = row20b.positions, row20b.faces
    new, t_new, s_new = _polish(P, F, True)
    old, t_old, s_old = _polish(P, F, False)
    _same(new, old)
    st = new.stages[0]
    assert st.name == "positions (shape free)" and st.status == "stalled" and st.stall == "local_minimum"
    assert "local minimum of ||c||" in new.reason
    # the old stage: every step tried 1, 1e2, 1e4 and took 1e4; the new one, once the accepted step's
    # linearisation removes < 10 % of c with a plateau ahead, starts every other step at 1e4
    n = st.iterations
    assert s_old == [1.0] * n and len(t_old) == 3 * n
    assert s_new[:2] == [1.0, 1.0] and 1e4 in s_new
    assert all(a == 1.0 or b == 1.0 for a, b in zip(s_new, s_new[1:]))     # never two resumed in a row
    assert len(t_new) == len(t_old) - 2 * s_new.count(1e4)


def test_escaping_stage_keeps_its_path():
    """The stalled-looking shape-free stage that escapes (a 4x4 free-base solve's polish onto a flat
    corner, tests/test_free_base_continuation.py: 14 steps at 1e4 with linear ratios 0.93-0.95 while
    its 1e2 trial crept from 2.0 to 1.02, then 1e2, 1, converged): resumed on the linear ratio alone it
    ran into max_iterations; with the extrapolation and the margin it takes the old path, bit for bit."""
    from numeric.starts import random_skew_grid
    from qmm.pipelines.flexion import handle_within_reach
    calls = []
    inner = polish.polish_sequence

    def capture(P, F, **kw):
        calls.append((np.array(P), np.array(F), kw))
        return inner(P, F, **kw)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_RESUME", [False])
        for mod in ("numeric.polish", "numeric.interpolation", "numeric.flexion", "numeric.sequence.driver",
                    "qmm.pipelines.flexion"):
            mm = __import__(mod, fromlist=["x"])
            if getattr(mm, "polish_sequence", None) is inner:
                m.setattr(mm, "polish_sequence", capture)
        handle_within_reach(random_skew_grid(4, 4, seed=11), None, 12, 0.05, free_base=True)
    cases = [c for c in calls if c[2].get("free_shape") and c[0].shape[0] * c[0].shape[1] * 3 == 375]
    assert cases
    P, F, kw = cases[0]
    kw = {k: v for k, v in kw.items() if k != "free_shape"}
    new, _, s_new = _polish(P, F, True, **kw)
    old, _, s_old = _polish(P, F, False, **kw)
    _same(new, old)
    st = new.stages[0]
    assert st.status == "converged" and st.iterations == 17
    assert s_old == [1.0] * 17 and any(f > 1.0 for f in s_new)     # it entered the regime, and left it


@pytest.mark.parametrize("name,kw", [("miura_ori", dict(rows=3, cols=4)), ("voss_net", dict(rows=4, cols=4)),
                                     ("rigid_skew", dict(seed=4))])
def test_converging_or_other_stages_unchanged(name, kw):
    """Shape-free polishes of perturbed catalogue sequences (flexible: the positions stage converges;
    rigid: it stops or converges elsewhere): bit for bit, and no step resumed where the stage converged."""
    seq = catalog.get(name, n_positions=4, **kw)
    P = seq.positions + 1e-7 * np.random.default_rng(3).standard_normal(seq.positions.shape)
    new, _, r_new = _polish(P, seq.faces, True)
    old, _, _ = _polish(P, seq.faces, False)
    _same(new, old)
    if new.stages[0].converged:
        assert all(f == 1.0 for f in r_new)


def test_resume_rule():
    f = polish._resume_factor
    o = polish.PolishOptions()
    plateau = [1.75e-3, 2.74e-4, 2.66e-4]              # 20b's first three ||c||
    both = [(1.0, 300.0), (1e2, 13.0), (1e4, 0.98)]
    assert f(both, 1.0, 0.98, "normal", plateau, o) == 1e4
    assert f([(1.0, 300.0), (1e2, 1.5), (1e4, 0.98)], 1.0, 0.98, "normal", plateau, o) == 1e2
    assert f([(1.0, 1.5), (1e2, 13.0), (1e4, 0.98)], 1.0, 0.98, "normal", plateau, o) == 1.0
    assert f(both, 1.0, 0.5, "normal", plateau, o) == 1.0          # the model removes half of c
    assert f(both, 1.0, float("nan"), "normal", plateau, o) == 1.0
    assert f(both, 1.0, 0.98, "svd", plateau, o) == 1.0            # dense steps share one SVD
    assert f(both, 1.0, 0.98, "normal", [1.0, 0.93, 0.865, 0.80], o) == 1.0   # heading to zero
    assert f(both, 1.0, 0.98, "normal", plateau[:2], o) == 1.0     # no extrapolation yet
    assert f([(1.0, 0.5)], 1.0, 0.98, "normal", plateau, o) == 1.0  # the finest taken
    halved = [(1.0, 3.0), (1e2, 2.0), (1e4, 1.5), (1e6, 1.2)]      # no full step reduced ||c||
    assert f(halved, 1.0, 0.98, "normal", plateau, o) == 1.0
    assert f([], 1.0, 0.98, "normal", plateau, o) == 1.0


class _Steps:
    """A stepper whose step at factor f is ``[f]``; records the factors asked for."""
    kind, rank = "normal", None

    def __init__(self):
        self.asked = []

    def step(self, factor):
        self.asked.append(factor)
        return np.array([factor])


class _Norms:
    """A problem whose residual norm at ``x = [f]`` is ``norms[f]`` (halved steps: 5)."""

    def __init__(self, norms):
        self.norms = norms

    def residuals(self, x):
        return np.array([self.norms.get(float(x[0]), 5.0)])


def test_descent_falls_back_to_the_whole_schedule():
    """Resumed at 1e4 where only the finest trial reduces ||c||: the whole schedule runs and takes it,
    as without the resume; ``seen`` records the whole schedule's trials only."""
    prob = _Norms({1.0: 0.5, 1e2: 2.0, 1e4: 2.0, 1e6: 3.0})
    x = np.zeros(1)
    s_new, s_old = _Steps(), _Steps()
    seen_new, seen_old = [], []
    new = polish._descent(prob, s_new, x, 1.0, 1e4, seen_new)
    old = polish._descent(prob, s_old, x, 1.0, 1.0, seen_old)
    assert np.array_equal(new[0], old[0]) and new[2] == old[2] == 0.5
    assert seen_new == seen_old == [(1.0, 0.5)]
    assert s_new.asked == [1e4, 1e6, 1.0] and s_old.asked == [1.0]
    # resumed where the resumed trial reduces ||c||: only it is computed, nothing recorded
    prob = _Norms({1.0: 4.0, 1e2: 2.0, 1e4: 0.7, 1e6: 3.0})
    s, seen = _Steps(), []
    out = polish._descent(prob, s, x, 1.0, 1e4, seen)
    assert s.asked == [1e4] and seen == [] and out[2] == 0.7
    seen = []
    polish._descent(prob, _Steps(), x, 1.0, 1.0, seen)
    assert seen == [(1.0, 4.0), (1e2, 2.0), (1e4, 0.7)]
    # nothing reduces ||c|| anywhere: the halving of the finest step, as before (None at the end)
    prob = _Norms({1.0: 4.0, 1e2: 2.0, 1e4: 2.0, 1e6: 3.0})
    assert polish._descent(prob, _Steps(), x, 1.0, 1e4, []) is None
    assert polish._descent(prob, _Steps(), x, 1.0, 1.0, []) is None
