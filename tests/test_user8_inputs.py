"""Certificates of third-party meshes (engineer user8): built by tests/user8_fixtures.py (numpy only), with
flexibility / rigidity shown there independently (the fixture's own flexion solver moves a flexible mesh with
residual ~1e-15 and cannot move the rigid ones).  A rigid mesh is never `flexible`, at any tolerance; the
flexible nets are `flexible` at the default tolerance.  Fast: tols 1e-8 and 1e-3; `-m slow`: 1e-8 .. 1e-3."""
import numpy as np
import pytest

import user8_fixtures as U
from algebra.certificate import certify_sequence


def _flexed(P, F, gs, fracs):
    h = (0, gs[0] * gs[1] - 1)
    d = U.handle_distance(P[0], h)
    return np.concatenate([P, U.flex(P[0], F, h, [d * f for f in fracs])])


def _rigid_inputs():
    out = {}
    P, F, gs = U.qnet(4, 4, 0)
    C = U.other_configurations(P[0], F, count=3, seed=1)
    assert len(C) == 3
    out["qnet_4_configurations"] = (np.concatenate([P, C]), F, gs)
    out["qnet_configurations_and_mirror"] = (np.concatenate([P, C, U.mirror(P)]), F, gs)
    X, Y, res = U.close_configurations(P[0], F, 1e-5)
    assert res < 1e-13 and U.congruence_distance(X, Y) > 1e-6
    out["qnet_configurations_1e-5_apart"] = (np.stack([X, Y]), F, gs)
    S, F, gs = U.skew_grid(4, 4, 0)
    C = U.other_configurations(S[0], F, count=3, seed=2)
    out["skew_configurations"] = (np.concatenate([S, C]), F, gs)
    X, Y, res = U.close_configurations(S[0], F, 1e-4, skew=True)
    assert res < 1e-13
    out["skew_configurations_1e-4_apart_and_mirror"] = (np.stack([X, Y, U.mirror(X)]), F, gs)
    out["trapezoid_net"] = U.tnet(4, 5, 0)
    out["oblique_homothetic_rows"] = U.axial_tnet(4, 5, 0, axis=(0.4, 0.1, 1.0))
    return out


@pytest.fixture(scope="module")
def rigid():
    data = _rigid_inputs()
    for name, (P, F, gs) in data.items():
        assert U.isometry_error(P, F) < 1e-14, name
        h = (0, gs[0] * gs[1] - 1)                 # independent evidence: no flexion moves the handle by 0.2 %
        with pytest.raises(RuntimeError):
            U.flex(P[0], F, h, [U.handle_distance(P[0], h) * 0.998])
    return data


def _verdicts(data, tols):
    return {(name, tol): certify_sequence(P, F, gs, tol=tol).verdict
            for name, (P, F, gs) in data.items() for tol in tols}


def test_rigid_meshes_are_never_flexible(rigid):
    bad = {k: v for k, v in _verdicts(rigid, (1e-8, 1e-3)).items() if v == "flexible"}
    assert not bad


@pytest.mark.slow
def test_rigid_meshes_are_never_flexible_at_any_tol(rigid):
    bad = {k: v for k, v in _verdicts(rigid, (1e-8, 1e-6, 1e-4, 1e-3)).items() if v == "flexible"}
    assert not bad


def test_independent_flexible_nets_certify_flexible_at_the_default_tol():
    nets = {"voss_4x5": U.voss_net(4, 5, seed=1), "voss_5x6": U.voss_net(5, 6, seed=3),
            "axial_tnet_4x5": U.axial_tnet(4, 5, 0)}
    for name, (P, F, gs) in nets.items():
        S = _flexed(P, F, gs, [0.99, 0.98, 0.97, 0.96, 0.95])
        assert U.isometry_error(S, F) < 1e-14, name
        cert = certify_sequence(S, F, gs)
        assert cert.verdict == "flexible", (name, cert.reasons)
