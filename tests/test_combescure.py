"""Combescure transforms (paper 4.3.2): angles kept, flexibility kept (Schief et al. 2008,
Th. 3.1), impossible factors refused."""
import numpy as np
import pytest

from algebra.certificate import certify_sequence
from numeric import MeshError, catalog
from numeric.design import design_3x3
from numeric.design.combescure import combescure
from numeric.linkage import fold_angles


def grid_sectors(P, gs):
    """Sector angles (m-2, n-2, 4) of every interior vertex of a grid position."""
    m, n = gs
    P = np.asarray(P).reshape(m, n, 3)
    out = np.zeros((m - 2, n - 2, 4))
    for i in range(1, m - 1):
        for j in range(1, n - 1):
            e = [P[i, j + 1] - P[i, j], P[i + 1, j] - P[i, j], P[i, j - 1] - P[i, j], P[i - 1, j] - P[i, j]]
            for k in range(4):
                x, y = e[k], e[(k + 1) % 4]
                out[i - 1, j - 1, k] = np.arccos(np.dot(x, y) / np.linalg.norm(x) / np.linalg.norm(y))
    return out


def face_distances(P, F):
    Q = P[..., F, :]
    i, j = np.triu_indices(4, 1)
    return np.linalg.norm(Q[..., i, :] - Q[..., j, :], axis=-1)


@pytest.mark.parametrize("make, rf, cf", [
    (lambda: catalog.voss_net(4, 5, seed=2, n_positions=6, velocities=False), [1.3, 0.8, 1.1, 0.9, 1.2],
     [0.7, 1.4, 1.0, 1.1]),
    (lambda: design_3x3("linear_conjugate", seed=4, n_positions=6).sequence, [1.2, 0.9, 1.1], [0.8, 1.0, 1.3]),
    (lambda: catalog.t_net(4, 6, seed=1, n_positions=5, velocities=False), [1.0] * 6, [2.0, 1.0, 0.8, 1.0]),
])
def test_parallel_mesh_keeps_angles_and_flexibility(make, rf, cf):
    seq = make()
    res = combescure(seq, rf, cf)
    out = res.sequence
    gs = seq.grid_shape
    for k in (0, out.n_positions - 1):
        assert np.max(np.abs(grid_sectors(out.positions[k], gs) - grid_sectors(seq.positions[k], gs))) < 1e-9
    _, psi0 = fold_angles(seq.positions, seq.faces)
    _, psi1 = fold_angles(out.positions, out.faces)
    assert np.max(np.abs(psi0 - psi1)) < 1e-9                    # parallel faces: same folds
    D = face_distances(out.positions, out.faces)
    assert np.max(np.abs(D - D[0])) < 1e-9                       # the parallel flexion is isometric
    assert np.ptp(res.row_ratios) > 0.1                           # not a similarity
    assert certify_sequence(seq.positions, seq.faces, gs).verdict == "flexible"
    c = certify_sequence(out.positions, out.faces, gs)
    assert c.verdict == "flexible", c.reasons


def test_impossible_factors_are_refused():
    seq = design_3x3("voss", seed=3, n_positions=4).sequence
    with pytest.raises(MeshError, match="turn face"):
        combescure(seq, [1, 1, 1], [1, 8, 1], row=1, col=1)
    with pytest.raises(MeshError, match="positive"):
        combescure(seq, [1, -1, 1], [1, 1, 1])
    with pytest.raises(MeshError, match="3 finite factors"):
        combescure(seq, [1, 1], [1, 1, 1])
    with pytest.raises(MeshError, match="not planar"):
        combescure(catalog.rigid_skew(3, 3, mode="rigid_motions", n_positions=2), 1.0, 1.0)
    with pytest.raises(MeshError, match="outside"):
        combescure(seq, 1.0, 1.0, row=7)
