"""The polish reuses work only where the inputs are identical (loop6, issue 12).

- The count of non-trivial infinitesimal flexions (PolishResult.nontrivial_flexions) takes the
  nullity the derivatives stage's dense SVD found for the same matrix at the same position, instead
  of a second SVD: it must equal the count computed afresh (numeric.polish.flexion_basis).
- A Gauss-Newton stage whose start meets its goals returns it unchanged, 0 iterations, converged.
"""
import numpy as np
import pytest

from numeric import polish as P
from numeric.catalog import miura_ori, rigid_skew, strip_2xn, t_net, voss_net
from numeric.scenarios import mesh_scale

CASES = [lambda: voss_net(4, 5, seed=3, n_positions=4), lambda: t_net(3, 4, seed=1, n_positions=3),
         lambda: miura_ori(3, 4, n_positions=3), lambda: strip_2xn(5, seed=2, n_positions=3),
         lambda: rigid_skew(3, 3, seed=4, n_positions=3)]


@pytest.mark.parametrize("make", CASES)
def test_flexion_count_from_the_derivatives_svd_equals_a_fresh_count(make):
    seq = make()
    F = seq.faces
    s = mesh_scale(seq.positions[0], F)
    Ps = seq.positions / s
    opts = P.PolishOptions()
    counts = {}
    P._polish_derivatives(Ps, F, 2, None if seq.velocities is None else seq.velocities, None, s, opts, counts)
    fresh = P._nontrivial_flexions(Ps, F, opts.fixed_face, opts.rank_rtol)
    assert set(counts) == set(range(Ps.shape[0]))
    assert P._nontrivial_flexions(Ps, F, opts.fixed_face, opts.rank_rtol, counts) == fresh
    assert fresh == tuple(int(P.flexion_basis(X, F, opts.fixed_face)[0].shape[0]) for X in Ps)


def test_polish_result_counts_as_before_on_flexible_and_rigid_meshes():
    for seq, flexible in ((voss_net(3, 4, seed=5, n_positions=4), True),
                          (rigid_skew(3, 3, seed=4, n_positions=3), False)):
        r = P.polish_sequence(seq.positions, seq.faces, velocities=seq.velocities,
                              accelerations=seq.accelerations)
        Ps = r.positions / r.meta["scale"]
        fresh = tuple(int(P.flexion_basis(X, seq.faces)[0].shape[0]) for X in Ps)
        assert r.nontrivial_flexions == fresh
        assert all(k >= 1 for k in fresh) == flexible


def test_a_stage_whose_start_meets_its_goals_stops_at_once():
    seq = voss_net(3, 4, seed=2, n_positions=3)
    F = seq.faces
    s = mesh_scale(seq.positions[0], F)
    Q = np.stack([seq.positions[0], seq.positions[1]]) / s
    lay, _, prob = P._position_problem(Q, F, 0, False, None)
    done = P._positions_done(lay, prob, F, Q.shape[:2], 0, None, P.PolishOptions().emax_goal)
    assert done(prob.x0)
    x, rep = P.gauss_newton(prob, done, P.PolishOptions(), "position 1")
    assert np.array_equal(x, prob.x0) and rep.iterations == 0 and rep.converged
    assert rep.residual == rep.start_residual == pytest.approx(float(np.linalg.norm(prob.residuals(prob.x0))))
    # a start that misses its goal still iterates
    Qp = Q.copy()
    Qp[1] += 1e-6 * np.random.default_rng(0).standard_normal(Qp[1].shape)
    lay, _, prob = P._position_problem(Qp, F, 0, False, None)
    done = P._positions_done(lay, prob, F, Qp.shape[:2], 0, None, P.PolishOptions().emax_goal)
    x, rep = P.gauss_newton(prob, done, P.PolishOptions(), "position 1")
    assert rep.iterations >= 1 and rep.converged
