"""numeric.polish: the shape-free positions stage resumes its trials at the last accepted truncation in
the local-minimum regime (``_resume_factor``, ``_descent(start=...)``; notes/pos10.md), against the
whole schedule every step (``_RESUME = [False]``: the code before, bit for bit).

On row 20b's refined sequence (a stalled stage: every step accepted at the coarsest truncation, the
finer trials rejected) the polish is the same bit for bit with 8 of 18 factorisations fewer; on
converging shape-free polishes the regime is never entered (the same bits, no resumed step); the rule
and the fallback (nothing from the resumed factor on reduces ``||c||``: the whole schedule) directly."""
import numpy as np
import pytest

import numeric.polish as polish
from numeric import catalog
from numeric.catalog import vertex_star
from numeric.polish import polish_sequence
from numeric.refine import refine_sequence


def _polish(P, F, resume, **kw):
    """``polish_sequence(P, F, free_shape=True)`` with the resume on / off; also the trials
    (``_Stepper.step`` calls) of its shape-free positions stage and the factors it resumed at."""
    trials, resumed = [], []
    step, rule = polish._Stepper.step, polish._resume_factor

    def counted(self, factor):
        trials.append(factor)
        return step(self, factor)

    def spied(*a):
        f = rule(*a)
        resumed.append(f)
        return f
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_RESUME", [resume])
        m.setattr(polish._Stepper, "step", counted)
        m.setattr(polish, "_resume_factor", spied)
        res = polish_sequence(P, F, free_shape=True, **kw)
    return res, trials, resumed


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


@pytest.fixture(scope="module")
def row20b():
    """Row 20b's refined sequence (table1: vertex star of valence 6, two rounds, the rigid stop)."""
    star = vertex_star(6, seed=1, planar=False, n_positions=6)
    return refine_sequence(star, 2, tol=1.2e-4, rigid_stop=True).sequence


def test_row_20b_same_bits_fewer_factorisations(row20b):
    P, F = row20b.positions, row20b.faces
    new, t_new, r_new = _polish(P, F, True)
    old, t_old, r_old = _polish(P, F, False)
    _same(new, old)
    st = new.stages[0]
    assert st.name == "positions (shape free)" and st.status == "stalled" and st.stall == "local_minimum"
    assert "local minimum of ||c||" in new.reason
    # the old stage: every step tried 1, 1e2, 1e4 and took 1e4; the new one resumes at 1e4 once the
    # accepted step's linearisation removes < 10 % of c
    assert r_old == []
    assert any(f > 1.0 for f in r_new)
    n = st.iterations
    assert len(t_old) == 3 * n
    assert len(t_new) == len(t_old) - 2 * sum(1 for f in r_new[:n - 1] if f == 1e4)
    assert len(t_new) < len(t_old)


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
    lin_min = polish.POLISH_MINIMUM_LINEAR
    assert f([1e4], 0.99, "normal") == 1e4
    assert f([1e2], lin_min, "normal") == 1e2
    assert f([1e4], 0.5, "normal") == 1.0            # the model removes half of c: the whole schedule
    assert f([1e4], float("nan"), "normal") == 1.0
    assert f([1.0], 0.99, "normal") == 1.0           # the finest accepted: nothing to skip
    assert f([], 0.99, "normal") == 1.0              # a halved step
    assert f([1e4], 0.99, "svd") == 1.0              # dense steps share one SVD: not resumed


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
    as without the resume."""
    prob = _Norms({1.0: 0.5, 1e2: 2.0, 1e4: 2.0, 1e6: 3.0})
    x = np.zeros(1)
    s_new, s_old = _Steps(), _Steps()
    taken_new, taken_old = [], []
    new = polish._descent(prob, s_new, x, 1.0, 1e4, taken_new)
    old = polish._descent(prob, s_old, x, 1.0, 1.0, taken_old)
    assert np.array_equal(new[0], old[0]) and new[2] == old[2] == 0.5
    assert taken_new == taken_old == [1.0]
    assert s_new.asked == [1e4, 1e6, 1.0] and s_old.asked == [1.0]
    # resumed where the resumed trial reduces ||c||: only it is computed
    prob = _Norms({1.0: 4.0, 1e2: 2.0, 1e4: 0.7, 1e6: 3.0})
    s = _Steps()
    taken = []
    out = polish._descent(prob, s, x, 1.0, 1e4, taken)
    assert s.asked == [1e4] and taken == [1e4] and out[2] == 0.7
    # nothing reduces ||c|| anywhere: the halving of the finest step, as before (None at the end)
    prob = _Norms({1.0: 4.0, 1e2: 2.0, 1e4: 2.0, 1e6: 3.0})
    assert polish._descent(prob, _Steps(), x, 1.0, 1e4, []) is None
    assert polish._descent(prob, _Steps(), x, 1.0, 1.0, []) is None
