"""small11: the leaner lockstep loop (numeric.lockstep_lm: no gathers when every problem is active, no damping
bookkeeping for the trust region, norms without np.linalg's wrapper), the helical residual's rotations and grid
indices formed once (numeric.helical_refine), the T-net residual's row means by ``add.reduce`` and the Voss fitter's
first round reusing the route's CC^1(M_0) (qmm.pipelines.class_refine) change no number: against verbatim copies of
the old code (tests/lockstep_reference11.py, tests/helical_reference11.py), byte for byte."""
import numpy as np
import pytest

import helical_reference11 as old_helical
import lockstep_reference11 as old_loop
import numeric.helical_refine as hr
import numeric.lockstep_lm as ll
import numeric.tnet_refine as tr
from numeric.catalog import perturb, t_net, voss_net
from numeric.translational_refine import fit_translational_net
from qmm.pipelines.flexion import subdivided_reference


def _result_bytes(sol):
    return tuple(np.asarray(getattr(sol, f)).tobytes() for f in ("x", "fun", "cost", "nfev", "status"))


def _curved(Z, idx):
    """Row-deterministic residuals of several small problems (problem ``idx`` shifts and scales its data): a
    Rosenbrock valley (rejected steps, secant resets), an exponential fit, a residual that vanishes at its
    minimum (gtol / xtol stops)."""
    a = 1.0 + 0.3 * idx
    x0, x1, x2 = Z[:, 0], Z[:, 1], Z[:, 2]
    t = np.linspace(0.0, 2.0, 7)
    expo = x2[:, None] * np.exp(-np.abs(x1)[:, None] * t) + x0[:, None] - (a[:, None] * np.exp(-0.7 * t) + 0.2)
    return np.concatenate([np.stack([10.0 * (x1 - x0 * x0), a - x0, 0.1 * np.sin(x0 * x2)], axis=1), expo], axis=1)


CONFIGS = [dict(method="lm", secant=True), dict(method="lm", secant=False), dict(method="trust", secant=False),
           dict(method="trust", secant=True)]


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: f"{c['method']}-secant{c['secant']}")
@pytest.mark.parametrize("max_nfev", [3, 12, 300])
def test_the_loop_is_the_old_loop_byte_for_byte(config, max_nfev):
    rng = np.random.default_rng(11)
    x0 = np.concatenate([rng.normal(size=(6, 3)) * [1.5, 2.0, 1.0], np.zeros((1, 3)),     # a zero start (radius 1)
                         [[1.0, 1.0, 1.0]]])                                              # near a minimum
    for scale in (None, np.array([1.0, 2.0, 0.5])):
        for tol in (1e-8, 1e-15):
            kw = dict(max_nfev=max_nfev, xtol=tol, ftol=tol, gtol=tol, **config)
            new = ll.lockstep_least_squares(_curved, x0, scale, **kw)
            old = old_loop.lockstep_least_squares(_curved, x0, scale, **kw)
            assert _result_bytes(new) == _result_bytes(old)
            assert len(set(new.status.tolist())) >= 1


def test_the_synthetic_problems_stop_in_several_ways():
    """The comparison above sees problems stop at different iterations for different reasons (partial batches)."""
    rng = np.random.default_rng(11)
    x0 = np.concatenate([rng.normal(size=(6, 3)) * [1.5, 2.0, 1.0], np.zeros((1, 3)), [[1.0, 1.0, 1.0]]])
    sol = ll.lockstep_least_squares(_curved, x0, max_nfev=300, xtol=1e-8, ftol=1e-8, gtol=1e-8)
    assert len(set(sol.nfev.tolist())) > 2
    trust = ll.lockstep_least_squares(_curved, x0, max_nfev=300, xtol=1e-15, ftol=1e-15, gtol=1e-15, method="trust",
                                      secant=False)
    assert len(set(trust.nfev.tolist())) > 2


CASES = {"voss_net(3,3) (7 x 7)": (voss_net(3, 3, seed=4, n_positions=3), 1),
         "perturbed t_net(3,3) (7 x 7)": (perturb(t_net(3, 3, seed=2, n_positions=3), 0.03, seed=5), 1),
         "voss_net(3,4) (7 x 9)": (voss_net(3, 4, seed=7, n_positions=3), 1)}


def _target(seq, rounds):
    T = subdivided_reference(seq, rounds, 0)
    return T.V, T.grid_shape


def _fits_bytes(V, gs):
    t = tr.fit_axial_tnet_grid(V, gs)
    h = hr.fit_helical_lattice(V, gs)
    s = fit_translational_net(V, gs)
    return (tuple(np.asarray(getattr(t, f)).tobytes() for f in ("positions", "R", "origin", "scales", "profile",
                                                                    "heights")) + (t.distance, t.rms, t.evaluations),
            (h.positions.tobytes(), h.R.tobytes(), h.origin.tobytes(), repr(h.params), h.distance, h.rms,
             h.evaluations, h.skew),
            (s.positions.tobytes(), s.distance, s.rms, s.evaluations))


@pytest.mark.parametrize("name", list(CASES))
def test_class_fits_are_the_old_fits_byte_for_byte(name, monkeypatch):
    V, gs = _target(*CASES[name])
    new = _fits_bytes(V, gs)
    monkeypatch.setattr(ll, "lockstep_least_squares", old_loop.lockstep_least_squares)
    monkeypatch.setattr(hr, "_start_residuals", old_helical._start_residuals)
    monkeypatch.setattr(hr, "_placed", old_helical._placed)
    assert _fits_bytes(V, gs) == new


def test_axis_rotations_are_the_old_bytes():
    rng = np.random.default_rng(5)
    Z = rng.normal(size=(40, 11)) * np.r_[np.logspace(-7, 0.5, 40)[:, None]]
    for rows in (slice(0, 40), slice(0, 10), slice(20, 40), slice(0, 1), slice(39, 40)):   # mixed, small, none small
        assert hr._axis_rotations(Z[rows]).tobytes() == old_helical._axis_rotations(Z[rows]).tobytes()
    Z[3, :2] = 0.0
    assert hr._axis_rotations(Z).tobytes() == old_helical._axis_rotations(Z).tobytes()


def test_helical_residual_rows_are_the_old_rows():
    rng = np.random.default_rng(6)
    V, gs = _target(*CASES["voss_net(3,4) (7 x 9)"])
    R0s = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(3)])
    o0s = rng.normal(size=(3, 3))
    new, old = hr._start_residuals(V, 2.5, R0s, o0s, gs), old_helical._start_residuals(V, 2.5, R0s, o0s, gs)
    for B in (1, 3, 33):
        Z, idx = rng.normal(size=(B, 11)), rng.integers(0, 3, size=B)
        assert new(Z, idx).tobytes() == old(Z, idx).tobytes()


def test_voss_fitter_reuses_the_routes_target():
    """The Voss fitter's first round is the route's CC^1(M_0) itself: the fit as from its own subdivision."""
    import qmm.pipelines.class_refine as cr
    from numeric.subdivision import catmull_clark
    from numeric.voss_refine import fit_voss_net
    seq = voss_net(2, 2, seed=3, n_positions=3)
    target = subdivided_reference(seq, 1, 0)
    fit = cr._voss(seq, 1, 0, target)[0]
    sub = catmull_clark(np.asarray(seq.faces), seq.positions[0].shape[0], grid_shape=seq.grid_shape)
    X = np.asarray(sub.S @ np.asarray(seq.positions[0], dtype=np.float64))
    assert X.tobytes() == np.asarray(target.V).tobytes()
    own = fit_voss_net(X, sub.grid_shape, reference=target.V)
    cands = (own,) + tuple(getattr(own, "alternatives", ()))
    best = min(cands, key=lambda f: cr.aligned_distance(f.positions, target.V)[0])
    assert fit.positions.tobytes() == best.positions.tobytes()
