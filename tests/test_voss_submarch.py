"""The Voss fit's complex-step Jacobian marches each parameter from its first moved row / column (fit7) and
gives the full march's bits: numeric.angle_mesh.planar_mesh_positions with ``like_last`` / ``shared_lengths``
(frames, directions and interior intersections of the unmoved quadrant copied from the last batch element)
equals the plain batched march bit for bit, and numeric.voss_refine.positions_jacobian equals the
all-parameter complex-step Jacobian (every parameter a batch element of its own) bit for bit on Table 1's
Voss grid sizes (7 x 7, 13 x 13, 9 x 65 vertices) and other seeds and shapes."""
import numpy as np
import pytest

from numeric import voss_refine as vr
from numeric.angle_mesh import planar_mesh_positions
from numeric.catalog.voss import voss_angles

from test_fit_jacobians import _all_complex_jacobian, _voss_z


@pytest.mark.parametrize("rows, cols, seed", [(6, 6, 0), (12, 12, 0), (8, 64, 0), (4, 7, 3), (7, 5, 4),
                                              (2, 5, 1), (5, 2, 2), (3, 3, 5)])
def test_voss_jacobian_is_the_all_complex_one_bit_for_bit(rows, cols, seed):
    z, cut, gs = _voss_z(rows, cols, seed=seed)
    z = z + 1e-4 * np.random.default_rng(seed).normal(size=z.size)
    J, ref = vr.positions_jacobian(z, cut, gs, method="complex"), _all_complex_jacobian(z, cut, gs)
    assert J.dtype == ref.dtype and J.tobytes() == ref.tobytes()        # byte for byte: signed zeros too


def _batch(rows, cols, rng, B):
    """A real Voss net's march data with B - 1 complex-step elements that move sectors, folds or lengths
    at random places (the last element unmoved)."""
    sec, x, y = voss_angles(rows, cols, seed=2)
    m, n = rows + 1, cols + 1
    rf = np.repeat(2 * np.arctan(x)[:, None], n - 1, axis=-1)
    cf = np.repeat(2 * np.arctan(y)[None, :], m - 1, axis=0)
    L = [rng.uniform(0.8, 1.2, k) for k in (n - 3, m - 3, n - 2, n - 2, m - 2, m - 2)]
    S = np.repeat((sec + 0j)[None], B, axis=0)
    RF, CF = np.repeat((rf + 0j)[None], B, axis=0), np.repeat((cf + 0j)[None], B, axis=0)
    Ls = [np.repeat((v + 0j)[None], B, axis=0) for v in L]
    for k in range(B - 1):
        what = k % 4
        a, b = rng.integers(0, m - 2), rng.integers(0, n - 2)
        if what == 0:
            S[k, a:, b:, :] += 1j * 1e-30 * rng.normal(size=S[k, a:, b:, :].shape)
        elif what == 1:
            RF[k, a, b:] += 1j * 1e-30
        elif what == 2:
            CF[k, a:, b] += 1j * 1e-30
        else:
            i = rng.integers(0, 6)
            if Ls[i].shape[1]:
                Ls[i][k, rng.integers(0, Ls[i].shape[1])] += 1j * 1e-30
    return S, RF, CF, Ls


@pytest.mark.parametrize("rows, cols", [(3, 3), (4, 9), (8, 6), (2, 7)])
def test_like_last_and_shared_lengths_are_the_plain_march_bit_for_bit(rows, cols):
    rng = np.random.default_rng(rows * 100 + cols)
    S, RF, CF, Ls = _batch(rows, cols, rng, 17)
    plain = planar_mesh_positions(S, RF, CF, Ls)
    assert np.array_equal(planar_mesh_positions(S, RF, CF, Ls, like_last=True), plain)
    K = 9                               # placements on the last element's directions, lengths moved
    Ks = [np.repeat(v[-1:], K, axis=0) for v in Ls]
    for k in range(K):
        for i in rng.choice(6, size=1 + k % 3, replace=False):
            if Ks[i].shape[1]:
                Ks[i][k, rng.integers(0, Ks[i].shape[1])] += 1j * 1e-30 * (1 + k)
    got = planar_mesh_positions(S, RF, CF, Ls, like_last=True, shared_lengths=Ks)
    own = planar_mesh_positions(np.repeat(S[-1:], K, axis=0), np.repeat(RF[-1:], K, axis=0),
                                np.repeat(CF[-1:], K, axis=0), Ks)
    assert np.array_equal(got[:17], plain) and np.array_equal(got[17:], own)
