"""numeric.densify: more positions of a flexion, the reference kept."""
import numpy as np
import pytest

import numeric.catalog as cat
from numeric import MeshError, MeshSequence
from numeric.densify import densify, extend_ends, gap_sizes, insert_between
from numeric.metrics import isometry_metrics


@pytest.mark.parametrize("name", ["miura_ori", "t_net", "voss_net"])
def test_insert_keeps_reference_and_hermite_beats_midpoint(name):
    s = cat.get(name, n_positions=5)
    d = densify(s, 9, reference=2)
    assert d.n_positions == 9
    r = d.meta["reference"]
    assert np.array_equal(d.positions[r], s.positions[2])
    plain = densify(MeshSequence(s.positions, s.faces, s.grid_shape), 9, reference=2)
    e_h = isometry_metrics(d.positions, d.faces, reference=r).emax
    e_m = isometry_metrics(plain.positions, s.faces, reference=plain.meta["reference"]).emax
    assert e_h < 0.1 * e_m          # tangents of the curve: an O(h^4) start, not O(h^2)
    assert e_h < 1e-2


def test_insert_splits_the_largest_gaps_first():
    s = cat.get("miura_ori", n_positions=4)
    P = s.positions[[0, 1, 3]]               # gap 1 is twice as large
    seq = MeshSequence(P, s.faces, s.grid_shape, velocities=s.velocities[[0, 1, 3]])
    g = gap_sizes(seq.positions)
    d = densify(seq, 4, reference=0)
    assert int(np.argmax(g)) == 1 and d.n_positions == 4
    assert np.array_equal(d.positions[3], P[2]) and np.array_equal(d.positions[1], P[1])


def test_extend_ends_and_bad_input():
    s = cat.get("t_net", n_positions=4)
    e = extend_ends(s, reference=0)
    assert e.n_positions == 6 and e.meta["reference"] == 1
    assert np.array_equal(e.positions[1], s.positions[0])
    with pytest.raises(MeshError):
        extend_ends(MeshSequence(s.positions, s.faces, s.grid_shape))     # no velocities
    with pytest.raises(MeshError):
        insert_between(s, [7])
    with pytest.raises(MeshError):
        densify(s, 8, mode="nowhere")


def test_densify_aligns_positions_left_in_arbitrary_frames():
    """Positions of one flexion each moved by an arbitrary rigid motion (as a solver that frees every mesh
    leaves them): densify(align=True) turns them back before inserting, so the inserted starts are about as
    good as from the sequence in one frame (the turned velocities lose their rigid part, so not exactly);
    without it the starts are midpoints of rigid motions; the reference stays bitwise."""
    import numpy as np
    from numeric.catalog import translational_net
    from numeric.densify import densify
    from numeric.mesh import MeshSequence
    from numeric.metrics import isometry_metrics
    seq = translational_net(3, 3, seed=2, n_positions=4)
    rng = np.random.default_rng(1)
    P, V = seq.positions.copy(), seq.velocities.copy()
    for k in range(1, 4):
        Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
        Q *= np.sign(np.linalg.det(Q))
        P[k], V[k] = P[k] @ Q.T + rng.standard_normal(3), V[k] @ Q.T
    moved = MeshSequence(P, seq.faces, seq.grid_shape, velocities=V)
    e = lambda s: isometry_metrics(s.positions, s.faces, reference=int(s.meta["reference"])).emax
    good = densify(MeshSequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities), 7)
    out = densify(moved, 7, align=True)
    assert e(densify(moved, 7)) > 10 * e(out)                  # unaligned: midpoints of rigid motions
    assert e(out) <= 3 * e(good) + 1e-12
    assert np.array_equal(out.positions[out.meta["reference"]], P[0])
