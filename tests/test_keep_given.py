"""The polish's derivatives stage keeps given derivatives that meet its goal (deriv9, issue 12 item 1).

numeric.polish's derivatives stage re-solved (pivoted QR / SVD / sparse Gauss-Newton per position) the
derivatives of the class route's exact flexions, which their producers can give to rounding.  With
``PolishOptions.keep_given`` (default on) the given derivatives, carried to face f_0's frame and the (17)
scale (``_given_start``), are checked by the test that ends the stage's Gauss-Newton (``_derivatives_done``:
(13), (15) relative, the volume rows, (18), (17) to ``flex_goal``) and kept where they pass; the count of
non-trivial infinitesimal flexions is then computed where it is read (``FlexionCounts``), by the stage's own
matrix and rank decision.  Here, on exact flexions of every class the route fits (Voss, T-net,
translational; fitted to Catmull-Clark refinements of catalogue nets, none of them a Table 1 input) and on
catalogue sequences: the kept derivatives meet the same goal (checked independently), the counts, positions
and convergence equal the full stage's, and where the check fails the stage's output is the old one bit for
bit.
"""
import numpy as np
import pytest

import numeric.polish as polish
from numeric.catalog import t_net, translational_net, voss_net
from numeric.catalog.translational import _translational_positions
from numeric.polish import PolishOptions, flex_residuals, polish_sequence
from numeric.scenarios import mesh_scale
from numeric.tnet_refine import fit_axial_tnet_grid
from numeric.tolerances import POLISH_FLEX_GOAL
from numeric.translational_refine import fit_translational_net
from numeric.voss_refine import fit_voss_net
from qmm.pipelines.flexion import subdivided_reference

#: The exact flexions' derivatives are rounding-level: far below the goal (1e-11), so the check is not marginal.
EXACT_DERIVATIVES = 1e-13


def _refined(seq, fit):
    T = subdivided_reference(seq, 1, 0)
    return fit(T.V, T.grid_shape)


def _flexions():
    return {
        "voss fit of CC(voss_net(3, 3, seed=4))": _refined(voss_net(3, 3, seed=4, n_positions=3), fit_voss_net).flexion(4),
        "tnet fit of CC(t_net(3, 4, seed=2))": _refined(t_net(3, 4, seed=2, n_positions=3), fit_axial_tnet_grid).flexion(4),
        "translational fit of CC(translational_net(3, 3, seed=3))":
            _refined(translational_net(3, 3, seed=3, n_positions=3), fit_translational_net).flexion(5),
    }


@pytest.fixture(scope="module")
def flexions():
    return _flexions()


def _polish(seq, keep, order=2, V=None, A=None):
    return polish_sequence(seq.positions, seq.faces, velocities=seq.velocities if V is None else V,
                           accelerations=(seq.accelerations if A is None else A) if order == 2 else None,
                           options=PolishOptions(dense_qr=True, order=order, keep_given=keep))


def _meets_goal(res, F, order):
    """The stage's goal, written out: per position (13) and (15) relative, c_fix (18) of D1 and D2 on
    face 0, (17) in the polish's scaled units, and the stage's own test (``_derivatives_done``)."""
    s = mesh_scale(res.positions[0], F)
    for k in range(res.positions.shape[0]):
        P, D1 = res.positions[k:k + 1], res.velocities[k:k + 1]
        D2 = None if order < 2 else res.accelerations[k:k + 1]
        r13, r15 = flex_residuals(P, F, D1, D2)
        assert r13 <= POLISH_FLEX_GOAL and (order < 2 or r15 <= POLISH_FLEX_GOAL)
        assert np.abs(D1[0, F[0]]).max() / s <= POLISH_FLEX_GOAL
        assert order < 2 or np.abs(D2[0, F[0]]).max() / s <= POLISH_FLEX_GOAL
        assert abs(np.mean(np.sum((D1[0] / s) ** 2, axis=1)) - 1.0) <= POLISH_FLEX_GOAL
        lay = polish.VariableLayout()
        X = lay.add("X", P[0] / s)[None]
        I1 = lay.add("D1", D1[0] / s)[None]
        I2 = lay.add("D2", D2[0] / s)[None] if order == 2 else None
        lay.fix("X")
        prob = polish.Problem(lay, polish._derivative_blocks(F, X, I1, I2, order, 0))
        assert polish._derivatives_done(lay, prob, F, order, POLISH_FLEX_GOAL, 1, P.shape[1])(prob.x0)


def test_exact_flexions_keep_their_derivatives(flexions):
    for name, seq in flexions.items():
        F = np.asarray(seq.faces)
        # the given derivatives are the producers' own, exact to rounding, and face 0 moves in them
        # (the stage's frame change of _given_start is exercised)
        r13, r15 = flex_residuals(seq.positions, F, seq.velocities, seq.accelerations)
        assert max(r13, r15) <= EXACT_DERIVATIVES, name
        assert np.abs(seq.velocities[:, F[0]]).max() > 1e-3 or name.startswith("translational"), name
        new, full = _polish(seq, True), _polish(seq, False)
        dn = [s for s in new.stages if s.name.startswith("derivatives")]
        assert len(dn) == seq.n_positions and all(s.step == "given" and s.converged and s.iterations == 0
                                                  for s in dn), name
        assert not any(s.step == "given" for s in full.stages)
        assert new.converged and full.converged, name
        assert np.array_equal(new.positions, full.positions), name
        assert new.emax == full.emax
        # the same counts as the full stage (computed where read, by the stage's matrix and rank decision)
        assert tuple(new.nontrivial_flexions) == tuple(full.nontrivial_flexions), name
        assert new.nontrivial_flexions == full.nontrivial_flexions
        _meets_goal(new, F, 2)
        _meets_goal(full, F, 2)
        # the same flexion: where it is the only one, the kept velocity is the full stage's (up to rounding)
        for k, n in enumerate(new.nontrivial_flexions):
            if n == 1:
                a, b = new.velocities[k].ravel(), full.velocities[k].ravel()
                assert np.linalg.norm(a - b) <= 1e-8 * np.linalg.norm(b), name


def test_catalogue_sequences_order_one():
    """Catalogue sequences give velocities only (exact closed forms: translational, T-net): a first-order
    polish keeps them; the counts and positions are the full stage's."""
    for seq in (translational_net(3, 4, seed=5, n_positions=4), t_net(3, 4, seed=1, n_positions=4)):
        new, full = _polish(seq, True, order=1), _polish(seq, False, order=1)
        assert all(s.step == "given" for s in new.stages if s.name.startswith("derivatives"))
        assert np.array_equal(new.positions, full.positions) and new.converged and full.converged
        assert tuple(new.nontrivial_flexions) == tuple(full.nontrivial_flexions)
        _meets_goal(new, np.asarray(seq.faces), 1)


def test_missed_goal_runs_the_stage_bit_for_bit(flexions):
    """Given derivatives off by 1e-7 at one position: that position runs the stage exactly as without the
    option (the same bits), the others keep theirs; accelerations off everywhere: nothing kept, every
    output the old one bit for bit."""
    seq = flexions["voss fit of CC(voss_net(3, 3, seed=4))"]
    A = seq.accelerations * (1 + 1e-7)
    new, full = _polish(seq, True, A=A), _polish(seq, False, A=A)
    assert not any(s.step == "given" for s in new.stages)
    for a, b in ((new.positions, full.positions), (new.velocities, full.velocities),
                 (new.accelerations, full.accelerations)):
        assert np.array_equal(a, b)
    assert tuple(new.nontrivial_flexions) == tuple(full.nontrivial_flexions)
    assert [(s.name, s.status, s.iterations, s.residual) for s in new.stages] == \
        [(s.name, s.status, s.iterations, s.residual) for s in full.stages]
    V = seq.velocities.copy()
    V[1] = V[1] * (1 + 1e-7) + 1e-7 * np.roll(V[1], 1, axis=0)
    new, full = _polish(seq, True, V=V), _polish(seq, False, V=V)
    steps = [s.step for s in new.stages if s.name.startswith("derivatives")]
    assert steps[1] != "given" and all(st == "given" for i, st in enumerate(steps) if i != 1)
    assert np.array_equal(new.velocities[1], full.velocities[1])
    assert np.array_equal(new.accelerations[1], full.accelerations[1])
    assert tuple(new.nontrivial_flexions) == tuple(full.nontrivial_flexions)


def test_counts_are_computed_where_read(flexions, monkeypatch):
    seq = flexions["tnet fit of CC(t_net(3, 4, seed=2))"]
    calls = []
    real = polish._stage_nullity
    monkeypatch.setattr(polish, "_stage_nullity", lambda *a: calls.append(1) or real(*a))
    res = _polish(seq, True)
    assert calls == [] and len(res.nontrivial_flexions) == seq.n_positions and calls == []
    counts = tuple(res.nontrivial_flexions)
    assert len(calls) == seq.n_positions
    tuple(res.nontrivial_flexions)
    assert len(calls) == seq.n_positions           # once
    s = mesh_scale(seq.positions[0], seq.faces)
    fresh = polish._nontrivial_flexions(res.positions / s, np.asarray(seq.faces), 0, PolishOptions().rank_rtol)
    assert counts == fresh and all(n >= 1 for n in counts)


def test_voss_flexion_derivatives_exact(flexions):
    """The Voss flexion's velocities (complex step) and accelerations (Cauchy's formula) against
    differences of the positions: the same derivatives to the differences' error."""
    seq = flexions["voss fit of CC(voss_net(3, 3, seed=4))"]
    fit = _refined(voss_net(3, 3, seed=4, n_positions=3), fit_voss_net)
    ts = seq.meta["parameter_values"]
    h = 1e-3

    def at(dt):
        return fit.flexion(len(ts), (ts[0] + dt, ts[-1] + dt)).positions
    V = (at(-2 * h) - 8 * at(-h) + 8 * at(h) - at(2 * h)) / (12 * h)
    A = (16 * (at(h) + at(-h)) - at(2 * h) - at(-2 * h) - 30 * seq.positions) / (12 * h * h)
    size = np.abs(seq.positions).max()
    assert np.abs(V - seq.velocities).max() <= 1e-9 * size
    assert np.abs(A - seq.accelerations).max() <= 1e-6 * size
    assert max(flex_residuals(seq.positions, seq.faces, seq.velocities, seq.accelerations)) <= EXACT_DERIVATIVES


def test_translational_second_derivative_closed_form():
    rng = np.random.default_rng(0)
    pa, za, qb, wb = rng.uniform(.8, 1.2, 4), rng.uniform(-.5, .5, 4), rng.uniform(.8, 1.2, 5), rng.uniform(-.5, .5, 5)
    t = np.array([0.1, -0.2])
    d2 = _translational_positions(pa, za, qb, wb, t, deriv=2)
    errs = []
    for h in (1e-2, 1e-3):
        fd = (_translational_positions(pa, za, qb, wb, t + h, deriv=1)
              - _translational_positions(pa, za, qb, wb, t - h, deriv=1)) / (2 * h)
        errs.append(np.abs(fd - d2).max())
    assert errs[1] <= 1e-5 and errs[0] / errs[1] > 90          # the central difference's h^2 convergence
