"""small10: the T-net axis search's one residual call for both orientations of a square grid changes no
number -- against tests/tnet_reference10.py (the old residual and search, verbatim), byte for byte."""
import numpy as np
import pytest

import numeric.tnet_refine as tr
import tnet_reference10 as ref
from numeric.catalog import perturb, t_net, voss_net
from qmm.pipelines.flexion import subdivided_reference

FIELDS = ("positions", "R", "origin", "scales", "profile", "heights")


def _target(seq, rounds=1):
    T = subdivided_reference(seq, rounds, 0)
    return T.V, T.grid_shape


def _fit_bytes(fit):
    return tuple(np.asarray(getattr(fit, f)).tobytes() for f in FIELDS) + (fit.distance, fit.rms, fit.evaluations,
                                                                             fit.transposed)


CASES = {"voss_net(3,3) (7 x 7, square)": (voss_net(3, 3, seed=4, n_positions=3), 1),
         "perturbed t_net(3,3) (7 x 7, square)": (perturb(t_net(3, 3, seed=2, n_positions=3), 0.03, seed=5), 1),
         "voss_net(3,4) (7 x 9, not square)": (voss_net(3, 4, seed=7, n_positions=3), 1)}


@pytest.mark.parametrize("name", list(CASES))
def test_tnet_fit_is_the_old_fit_byte_for_byte(name, monkeypatch):
    V, gs = _target(*CASES[name])
    new = _fit_bytes(tr.fit_axial_tnet_grid(V, gs))
    monkeypatch.setattr(tr, "_search", ref._search)
    monkeypatch.setattr(tr, "_start_residuals", ref._start_residuals)
    old = _fit_bytes(tr.fit_axial_tnet_grid(V, gs))
    assert new == old


def test_stacked_residual_rows_are_each_grids_own_rows():
    rng = np.random.default_rng(3)
    V, gs = _target(*CASES["perturbed t_net(3,3) (7 x 7, square)"])
    m, n, _, G, diag = tr.grid_target(V, gs, "x")
    grids = (G, G.transpose(1, 0, 2))
    starts = [tr._starts(Gt) for Gt in grids]
    R0s = [np.stack([R for R, _ in s]) for s in starts]
    p0s = [np.stack([p for _, p in s]) for s in starts]
    which = np.concatenate([np.full(len(s), g) for g, s in enumerate(starts)])
    both = tr._start_residuals(np.stack(grids), diag, np.concatenate(R0s), np.concatenate(p0s), which)
    Z = 0.05 * rng.normal(size=(12, 4)) * np.array([1, 1, diag, diag])
    idx = rng.integers(0, len(which), size=12)
    F = both(Z, idx)
    for g in range(2):
        alone = ref._start_residuals(grids[g], diag, R0s[g], p0s[g])
        sel = which[idx] == g
        first = 0 if g == 0 else len(starts[0])
        assert sel.any()
        assert F[sel].tobytes() == alone(Z[sel], idx[sel] - first).tobytes()


def _helical_bytes(fit):
    return (fit.positions.tobytes(), fit.R.tobytes(), fit.origin.tobytes(), repr(fit.params), fit.distance, fit.rms,
            fit.evaluations)


def _translational_bytes(fit):
    return (fit.positions.tobytes(), fit.distance, fit.rms, fit.evaluations)


@pytest.mark.parametrize("name", list(CASES))
def test_class_fits_on_the_old_lockstep_loop_are_the_same_bytes(name, monkeypatch):
    """The loop's bookkeeping (one ``|h|`` per step, no second eigen-decomposition of Gauss-Newton's model, no
    copies when every trust step is damped) changes no number of the T-net, helical or translational fit."""
    import lockstep_reference10 as old_loop
    import numeric.lockstep_lm as ll
    from numeric.helical_refine import fit_helical_lattice
    from numeric.translational_refine import fit_translational_net
    V, gs = _target(*CASES[name])
    new = (_fit_bytes(tr.fit_axial_tnet_grid(V, gs)), _helical_bytes(fit_helical_lattice(V, gs)),
           _translational_bytes(fit_translational_net(V, gs)))
    monkeypatch.setattr(ll, "lockstep_least_squares", old_loop.lockstep_least_squares)
    old = (_fit_bytes(tr.fit_axial_tnet_grid(V, gs)), _helical_bytes(fit_helical_lattice(V, gs)),
           _translational_bytes(fit_translational_net(V, gs)))
    assert new == old
