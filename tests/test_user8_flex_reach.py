"""qmm flex --method handle on a flexible mesh whose M_0 sits next to a turning point of the handle distance
(engineer user8; the mesh is built by tests/user8_fixtures.py, which shares no code with qmm).

A discrete Voss net 4x5 (seed 1): its handle distance (vertices 4, 15) turns 0.03 % above M_0's.  Before the fix,
the four halvings of the short side never reached REACH_DROP, `qmm flex --positions 5` exited 1 saying "the given
mesh does not flex as given" (with --positions 10 it succeeded); now the side is dropped after the retries."""
import numpy as np

import user8_fixtures as U
from numeric import QuadMesh
from numeric.flexion import handle_flexion
from qmm.pipelines.flexion import handle_within_reach


def _mesh():
    P, F, gs = U.voss_net(4, 5, seed=1, amp=1.0)
    return QuadMesh(P[0], F, grid_shape=gs), P, F


def test_the_fixture_flexes_by_independent_continuation():
    m, P, F = _mesh()
    d = U.handle_distance(P[0], (4, 15))
    Q = U.flex(P[0], F, (4, 15), [0.99 * d, 0.97 * d])               # this fixture's own solver
    assert U.isometry_error(np.concatenate([P, Q]), F) < 1e-14
    try:                                                              # and the distance turns just above d
        U.flex(P[0], F, (4, 15), [1.001 * d])
        raise AssertionError("handle distance grew by 0.1 %")
    except RuntimeError:
        pass


def test_handle_flexion_next_to_a_turning_point_drops_the_short_side():
    m, P, F = _mesh()
    assert not handle_flexion(m, n_positions=5, rel_range=0.05).success   # the +-5 % sweep cannot be had
    res, note = handle_within_reach(m, None, 5, 0.05)
    assert res.success, res.reason
    assert "turning point" in note and "+0.000%" in note
    S = res.sequence
    ref = res.reference
    assert np.array_equal(S.positions[ref], m.V)                      # the given mesh held bit for bit
    assert S.positions.shape[0] == 5
    assert U.isometry_error(S.positions[[ref] + [k for k in range(5) if k != ref]], F) < 1e-12
