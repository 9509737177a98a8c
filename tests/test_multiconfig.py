"""numeric.multiconfig: rigid 3x3 meshes in several exactly isometric configurations."""
import numpy as np
import pytest

import numeric.catalog as cat
from numeric import MeshError
from numeric.metrics import isometry_metrics, planarity
from numeric.multiconfig import (ISO_TARGET, MultiConfigOptions, central_chain, chain_closure_gap,
                                 chain_gap_profile, multiconfig, planar_multiconfig, sample_multiconfig,
                                 skew_multiconfig)


def _relations(V):
    c, f, _ = central_chain(V)
    x, y = np.tan(f / 2).T
    return c[:, 0] * x * x * y * y + c[:, 1] * x * x + c[:, 2] * y * y + c[:, 3] * x * y + c[:, 4]


@pytest.mark.parametrize("name", ["voss_net", "flat_foldable_3x3", "translational_net"])
def test_chain_relations_vanish_and_close_on_flexible_meshes(name):
    """The check's own relations: 0 on every position of an exact flexion, and the
    chain closes (gap 0) along the flexion between the positions."""
    q = cat.get(name, n_positions=3) if name == "flat_foldable_3x3" else cat.get(name, rows=3, cols=3, n_positions=3)
    for V in q.positions:
        assert np.max(np.abs(_relations(V))) < 1e-12
    tops = [central_chain(V)[1][0, 1] for V in q.positions]
    mid = 0.5 * (tops[0] + tops[1])
    assert chain_closure_gap(q.positions[0], mid) < 1e-12
    prof = chain_gap_profile(q.positions[0], np.linspace(min(tops), max(tops), 7))
    assert np.max(prof) < 1e-12


@pytest.mark.parametrize("gen,planar", [(planar_multiconfig, True), (skew_multiconfig, False)])
@pytest.mark.parametrize("n,seed", [(2, 3), (3, 1), (4, 2)])
def test_multiconfig_isometric_distinct_rigid(gen, planar, n, seed):
    q = gen(n, seed=seed)
    P = q.positions
    assert P.shape == (n, 16, 3) and q.grid_shape == (4, 4)
    assert isometry_metrics(P, q.faces).emax <= ISO_TARGET
    if planar:
        assert max(planarity(V, q.faces)[1] for V in P) < 1e-12
    # distinct configurations, not rigid motions of each other: central folds differ
    folds = q.meta["central_folds"]
    assert np.all(np.max(np.abs(np.diff(folds, axis=0)), axis=1) > 1e-4)
    # every configuration satisfies the four vertex relations; the chain does not close between them
    for V in P:
        assert np.max(np.abs(_relations(V))) < 1e-12
    assert np.all(q.meta["midpoint_gaps"] > 1e-10)
    assert q.meta["rigidity_margin"] >= 1e-3
    assert q.meta["flexible"] is False
    # independent: the certifier's normalised |H| (flexible meshes: below 1e-15)
    from algebra.certificate import certify_sequence
    assert certify_sequence(P, q.faces, q.grid_shape).submeshes[0].H["normalized_size"] > 1e-8


def test_close_configurations():
    """Configurations 1e-3 .. 1e-2 rad apart (the hard case) are produced and checked."""
    q = planar_multiconfig(3, seed=5, spacings=[2e-3, 1e-2])
    sep = q.meta["separations"]
    assert sep.min() < 5e-2 and isometry_metrics(q.positions, q.faces).emax <= ISO_TARGET


def test_rigid_by_resultant():
    """Independent check with the certifier's H (algebra): normalised |H| is far
    from the flexible meshes' (below 1e-15), and the default tolerance says rigid."""
    from algebra.certificate import certify_sequence
    for q in (planar_multiconfig(2, seed=3), skew_multiconfig(2, seed=1)):
        c = certify_sequence(q.positions, q.faces, q.grid_shape)
        assert c.submeshes[0].H["normalized_size"] > 1e-8
        assert c.verdict != "flexible"
    flex = cat.get("voss_net", rows=3, cols=3, n_positions=2)
    c = certify_sequence(flex.positions, flex.faces, flex.grid_shape)
    assert c.submeshes[0].H["normalized_size"] < 1e-15


def test_options_and_errors():
    q = multiconfig(MultiConfigOptions(n_configs=2, planar=False, seed=3))
    assert q.meta["planar"] is False
    with pytest.raises(MeshError):
        planar_multiconfig(7)
    with pytest.raises(MeshError):
        planar_multiconfig(3, spacings=[0.1])
    with pytest.raises(MeshError):
        skew_multiconfig(2, spacings=[-0.1])


def test_sample_multiconfig_retries():
    q = sample_multiconfig(2, planar=True, seed=11)
    assert q.meta["attempts"] >= 1 and isometry_metrics(q.positions, q.faces).emax <= ISO_TARGET


@pytest.mark.parametrize("planar", [True, False])
def test_chain_configurations_and_extension(planar):
    """Every real configuration of the chain is found (the given ones among them),
    realises isometrically, and extends a mesh to 5 checked configurations."""
    from numeric.multiconfig import chain_configurations, extend_configurations, realise_configuration
    q = (planar_multiconfig if planar else skew_multiconfig)(2, seed=3)
    C = chain_configurations(q.positions[0])
    given = np.array([central_chain(V)[1] for V in q.positions])
    for g in given:
        assert np.min(np.max(np.abs(C - g), axis=(1, 2))) < 1e-10
    W = np.array([realise_configuration(q.positions[0], f) for f in C])
    assert isometry_metrics(np.concatenate([q.positions[:1], W]), q.faces).emax <= ISO_TARGET
    r = extend_configurations(q, 5)
    assert r.n_positions == 5 and r.meta["extended_from"] == 2
    assert isometry_metrics(r.positions, r.faces).emax <= ISO_TARGET
    np.testing.assert_array_equal(r.positions[:2], q.positions)


@pytest.mark.parametrize("n", [5, 6])
def test_sample_multiconfig_many(n):
    q = sample_multiconfig(n, planar=True, seed=2)
    assert q.n_positions == n and q.meta["e_max"] <= ISO_TARGET
