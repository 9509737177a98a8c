"""numeric.closure: the chain of four spherical 4-bars of a 3x3 mesh closes exactly on
flexible meshes, not on rigid ones; its positions are isometric; make_flexible yields a
mesh whose flexion the certifier confirms (issue 9 item 4)."""
import numpy as np
import pytest

import numeric.catalog as cat
from numeric.closure import (ClosureOptions, chain_positions, chain_tangent, chain_turns, closure_gaps,
                             corner_angles, grid_cells, is_3x3, make_flexible)
from numeric.errors import MeshError
from numeric.metrics import isometry_metrics, rigid_deviation
from numeric.multiconfig import chain_gap_profile


@pytest.mark.parametrize("seq", [cat.miura_ori(3, 3, n_positions=3), cat.t_net(3, 3, seed=2, n_positions=3),
                                 cat.voss_net(3, 3, seed=1, n_positions=3)],
                         ids=["miura", "t_net", "voss"])
def test_chain_closes_on_flexible_meshes_and_its_positions_are_isometric(seq):
    X = seq.mesh(1).V
    g = closure_gaps(X, 20, 0.05)                     # +-1 rad of the chain
    assert np.all(np.isfinite(g)) and np.abs(g).max() < 1e-12
    T = chain_turns(X, 20, 0.05)
    P = chain_positions(X, T)
    assert isometry_metrics(P, seq.faces).emax < 1e-12
    assert rigid_deviation(P, 20).max() > 0.01          # a real motion


def test_chain_does_not_close_on_a_rigid_mesh():
    X = cat.rigid_skew(3, 3, seed=3, mode="single").mesh(0).V
    g = closure_gaps(X, 20, 0.05)
    assert np.nanmax(np.abs(g)) > 1e-2
    # independently: numeric.multiconfig's chain of planar-star relations (local dihedrals)
    assert np.nanmax(chain_gap_profile(X, np.linspace(-0.5, 0.5, 41) + 0.0)) > 1e-3


def test_grid_cells_rejects_other_meshes():
    strip = cat.strip_2xn(4, seed=0, n_positions=2).mesh(0)
    assert not is_3x3(strip.F, strip.grid_shape)
    with pytest.raises(MeshError):
        grid_cells(strip.F, strip.grid_shape)


def test_make_flexible_closes_the_chain_of_a_rigid_mesh_and_the_certifier_agrees():
    from algebra.certificate import certify_sequence
    A = cat.rigid_skew(3, 3, seed=3, mode="single").mesh(0)
    res = make_flexible(A.V, A.F, A.grid_shape)
    assert res.converged and res.gap <= 1e-13, res.reason
    assert 0 < res.moved < 0.1                                   # near the given mesh
    assert np.abs(chain_tangent(res.positions)).min() >= ClosureOptions().min_rate
    assert corner_angles(res.positions, A.F).min() >= ClosureOptions().min_angle
    T = chain_turns(res.positions, 10, 0.05)[10:]
    P = chain_positions(res.positions, T)
    assert isometry_metrics(P, A.F).emax < 1e-11
    c = certify_sequence(P, A.F, A.grid_shape)
    assert c.verdict == "flexible" and c.tol == 1e-8, c.reasons


def test_interpolation_of_a_random_skew_pair_certifies_flexible_at_the_default_tol():
    """Issue 9 items 4, 7: the pair of benchmarks/interpolate_rate.py (a random skew 3x3 and a 2 %
    deformation of it), seed 0 (the first seed of the table), interpolated by the default two-phase
    start.  Phase 1 moves this mesh far (0.32 bbox diagonals: the nearest flexible mesh its
    Gauss-Newton finds); the test bounds that distance rather than asserting it is small."""
    import sys
    import os
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(__file__)), "benchmarks"))
    from interpolate_rate import random_pair
    from algebra.certificate import certify_sequence
    from numeric.flexion import interpolate
    A, B = random_pair(0)
    res = interpolate(A, B, n_positions=20)
    assert res.success and res.exact, res.summary()
    assert "closure_gap" in res.meta                         # the two-phase start was used
    assert max(res.meta["end_distance"]) < 0.5               # bbox diagonals from the given pair
    assert res.motion.max() > 1e-3                           # not congruent copies
    s = res.sequence
    c = certify_sequence(s.positions, s.faces, s.grid_shape, velocities=s.velocities,
                         accelerations=s.accelerations)
    assert c.tol == 1e-8 and c.verdict == "flexible", c.reasons
    assert c.theorem_3_2["order"] == 2


def test_isogonal_and_moebius_rows_vanish_on_isogonal_flexible_meshes_not_on_a_rigid_one():
    """The rows of the isogonal start (numeric.closure, "Isogonal start"): 0 to rounding on the
    catalogue's Miura-ori and Voss net (isogonal vertices, flexible); the Moebius closure rows
    of a rigid skew 3x3 moved onto isogonality (8 rows only) are far from 0 (it does not flex)."""
    from numeric.closure import isogonal_rows, isogonal_signs, mobius_closure_rows
    for seq in (cat.miura_ori(3, 3, n_positions=3), cat.voss_net(3, 3, seed=1, n_positions=3)):
        X = seq.mesh(1).V
        assert np.abs(isogonal_rows(X[None], isogonal_signs(X))).max() < 1e-12
        assert np.abs(mobius_closure_rows(X[None])).max() < 1e-12
    A = cat.rigid_skew(3, 3, seed=3, mode="single").mesh(0)
    assert np.abs(isogonal_rows(A.V[None], isogonal_signs(A.V))).max() > 1e-2


def test_isogonal_candidate_of_a_rigid_mesh_closes_and_the_certifier_agrees():
    from algebra.certificate import certify_sequence
    from numeric.closure import flexible_candidates
    A = cat.rigid_skew(3, 3, seed=5, mode="single").mesh(0)
    res = next(flexible_candidates(A.V, A.F, A.grid_shape, general=False))
    assert res.reason.startswith("isogonal start") and res.gap <= 1e-12
    assert 0 < res.moved < 0.2
    assert corner_angles(res.positions, A.F).min() >= ClosureOptions().min_angle
    g = closure_gaps(res.positions / np.linalg.norm(np.ptp(res.positions, axis=0)), 20, 0.05)
    assert np.all(np.isfinite(g)) and np.abs(g).max() < 1e-12                  # +-1 rad of the chain
    T = chain_turns(res.positions, 10, 0.05)[10:]
    P = chain_positions(res.positions, T)
    assert isometry_metrics(P, A.F).emax < 1e-11
    c = certify_sequence(P, A.F, A.grid_shape)
    assert c.verdict == "flexible" and c.tol == 1e-8, c.reasons


def test_judged_interpolation_of_an_untuned_pair_certifies_flexible():
    """Issue 9 item 4 on a seed outside the table's (not used for tuning): the pipeline's
    judged interpolation (qmm.pipelines.interpolation) certifies flexible at the default tol,
    order 2, near the given pair."""
    import sys
    import os
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(__file__)), "benchmarks"))
    from interpolate_rate import random_pair
    from numeric.interpolation import end_distances
    from qmm.pipelines.interpolation import judged_interpolation
    A, B = random_pair(SEED_UNTUNED)
    j = judged_interpolation(A, B, n_positions=20)
    assert j.phase == "closure" and j.flexible, j.tried
    assert j.certificate.tol == 1e-8 and j.certificate.theorem_3_2["order"] == 2
    assert j.result.exact and j.result.motion.max() > 1e-3
    ends = end_distances(j.result.positions, A.V, B.V)
    assert max(ends["end_distance"]) < 0.2, ends


#: A seed of benchmarks/interpolate_rate.py's pairs outside 0..19 and 100..119.
SEED_UNTUNED = 203
