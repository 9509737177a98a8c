"""The Voss fit's skipped last Jacobian of a capped run (numeric.voss_refine.SKIP_FINAL_JACOBIAN): the same
fit, byte for byte, as with every Jacobian evaluated; the directional derivative behind the proof."""
import numpy as np
import pytest

import numeric.voss_refine as vr
from numeric.catalog import perturb, t_net, voss_net


def _target():
    s = perturb(t_net(4, 6, seed=1, n_positions=3), 0.02, seed=4)
    return s.positions[0], s.grid_shape


def _fit(monkeypatch, skip, cap):
    # the skip belongs to scipy's trf without the edge barrier (numeric.trust_region never evaluates the last
    # Jacobian of a capped run; with the barrier the residual has rows the directional proof does not cover)
    monkeypatch.setattr(vr, "BARRIER_WEIGHT", 0.0)
    monkeypatch.setattr(vr, "FIT_SOLVER", "scipy")
    monkeypatch.setattr(vr, "SKIP_FINAL_JACOBIAN", skip)
    used = []
    real = vr._final_placeholder
    monkeypatch.setattr(vr, "_final_placeholder", lambda *a: used.append(1) or real(*a))
    T, gs = _target()
    return vr.fit_voss_net(T, gs, max_evaluations=cap), len(used)


@pytest.mark.parametrize("cap", [4, 7, 10])
def test_skipped_final_jacobian_keeps_every_byte(monkeypatch, cap):
    a, skipped = _fit(monkeypatch, True, cap)
    b, none = _fit(monkeypatch, False, cap)
    assert skipped >= 1 and none == 0                 # the skip happened (both runs capped here)
    for fa, fb in zip((a,) + a.alternatives, (b,) + b.alternatives):
        assert fa.positions.tobytes() == fb.positions.tobytes()
        assert (fa.distance, fa.rms, fa.evaluations) == (fb.distance, fb.rms, fb.evaluations)
    assert len(a.alternatives) == len(b.alternatives) and a.evaluations == b.evaluations


def test_positions_along_is_the_jacobian_times_the_direction():
    s = voss_net(4, 5, seed=2, n_positions=3)
    T, gs = s.positions[0], s.grid_shape
    fit = vr.fit_voss_net(T, gs)
    m, n = gs
    z = np.concatenate([fit.al_row, fit.al_col[1:], fit.x, fit.y] + [np.log(fit.lengths[k]) for k in vr._LENGTH_KEYS])
    sizes = [len(fit.al_row), len(fit.al_col) - 1, len(fit.x), len(fit.y)] + [len(fit.lengths[k]) for k in vr._LENGTH_KEYS]
    cut = np.cumsum(sizes)[:-1]
    v = np.random.default_rng(3).standard_normal(z.size)
    J = vr.positions_jacobian(z, cut, (m, n))                       # (k, nV, 3)
    along = vr._positions_along(z, v, cut, (m, n))
    ref = np.tensordot(v, J, axes=1)
    assert np.max(np.abs(along - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_no_step_decides_nothing():
    z = np.zeros(5)
    assert vr._gradient_exceeds_gtol(z, z, np.ones(3), None, None, None, None, 1.0) is False


def test_normal_solver_option_gives_the_same_converged_net():
    """On a fit that converges (no cap), the "normal" trust-region solver stops at the scipy run's net to
    rounding (the capped fits are chaotic in rounding: notes/vsolve8.md)."""
    s = voss_net(4, 5, seed=2, n_positions=3)
    T, gs = perturb(s, 0.01, seed=5).positions[0], s.grid_shape
    a = vr.fit_voss_net(T, gs)
    b = vr.fit_voss_net(T, gs, solver="normal")
    assert abs(a.distance - b.distance) <= 1e-9 * a.distance
    assert np.max(np.abs(a.positions - b.positions)) <= 1e-8
    with pytest.raises(vr.MeshError):
        vr.fit_voss_net(T, gs, solver="lsmr")
