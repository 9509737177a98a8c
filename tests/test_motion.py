"""numeric.motion: submeshes a sequence moves as rigid bodies; the free-shape polish never accepts such a motion."""
import numpy as np

from numeric.catalog import miura_ori, t_net, translational_net, voss_net
from numeric.mesh import MeshSequence, grid_faces
from numeric.motion import partial_motion, still_submeshes


def _folded_sheet(n=6, angles=(0.0, 0.3, 0.6, 0.9), seed=4):
    """A wavy n x n grid whose vertex row 2 is straight (the x-axis) and whose rows 3.. turn about it:
    an exact flexion moving the submeshes of rows 0 .. 2 not at all."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    V = np.stack([j * 1.0, i - 2.0, 0.2 * rng.standard_normal((n, n))], -1).reshape(-1, 3)
    V[2 * n:3 * n, 1:] = 0.0
    out = []
    for t in angles:
        W = V.copy()
        m = np.arange(n * n) >= 3 * n
        y, z = V[m, 1], V[m, 2]
        W[m, 1], W[m, 2] = y * np.cos(t) - z * np.sin(t), y * np.sin(t) + z * np.cos(t)
        out.append(W)
    return np.stack(out), grid_faces(n, n), (n, n)


def test_fold_about_a_straight_row_is_a_partial_motion():
    P, F, gs = _folded_sheet()
    still = still_submeshes(P, gs).reshape(3, 3)
    # submesh row 2 (vertex rows 2..5: the hinge row on the axis and the rows turning about it) turns as one
    # body: still; submesh rows 0 and 1 straddle the fold: they move
    assert still[2].all() and not still[:2].any()
    pm = partial_motion(P, gs)
    assert pm.partial and pm.n_still == 3 and pm.still_origins[0] == (2, 0)
    assert "3 of 9" in pm.summary()


def test_catalogue_flexions_move_every_submesh():
    for seq in (miura_ori(4, 4, n_positions=5), t_net(4, 5, seed=7, n_positions=5),
                translational_net(4, 5, seed=3, n_positions=5), voss_net(4, 4, n_positions=5)):
        pm = partial_motion(seq.positions, seq.grid_shape)
        assert pm.n_still == 0 and not pm.partial


def test_no_submesh_no_record():
    P, F, gs = _folded_sheet()
    assert partial_motion(P, None) is None
    assert partial_motion(P[:, :9], (3, 3)) is None


def test_free_shape_polish_rejects_a_partial_motion():
    """A fold about a straight row, every vertex of every position moved by 1e-5 (no submesh still), given
    to the shape-free polish: it converges back onto a partial motion, which is rejected (the input comes
    back, with the reason); the same sequence unperturbed was a partial motion before the polish, which is
    then not the polish's doing (kept, flagged by the pipeline)."""
    from qmm.pipelines.polishing import polish
    P, F, gs = _folded_sheet()
    Q = P + 1e-5 * np.random.default_rng(0).standard_normal(P.shape)
    assert not partial_motion(Q, gs).partial
    seq = MeshSequence(Q, F, gs)
    out = polish(seq, 0, free_shape=True)
    assert not out.ok and "collapsed onto a partial motion" in out.note and out.sequence is seq
    exact = polish(MeshSequence(P, F, gs), 0, free_shape=True)
    assert "partial motion" not in exact.note
