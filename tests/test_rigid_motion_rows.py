"""numeric.rigid_motion._rows_times (the Kabsch derivative's largest term): the bytes of the einsum it
replaced (on this build; within rounding on any) and of the explicit ``((p0 + p2) + p1) + 0`` sum, on the Voss
fits' shapes and others, +-0 included."""
import numpy as np
import pytest

from numeric.rigid_motion import _rows_times, aligned_onto_derivative, proper_rigid_motion


def _data(k, V, seed):
    rng = np.random.default_rng(seed)
    Ac = rng.standard_normal((V, 3))
    dR = rng.standard_normal((k, 3, 3))
    Ac[rng.random((V, 3)) < 0.05] = -0.0
    dR[rng.random((k, 3, 3)) < 0.05] = 0.0
    return Ac, dR


@pytest.mark.parametrize("k, V", [(1, 4), (5, 16), (47, 49), (107, 169), (187, 441), (347, 585), (40, 2401)])
def test_rows_times_bytes(k, V):
    Ac, dR = _data(k, V, k + V)
    out = _rows_times(Ac, dR)
    p = [Ac[None, :, None, j] * dR[:, None, :, j] for j in range(3)]
    assert out.tobytes() == (((p[0] + p[2]) + p[1]) + 0.0).tobytes()
    _assert_einsum_rounding(out, np.einsum("vj,kij->kvi", Ac, dR), np.abs(p[0]) + np.abs(p[1]) + np.abs(p[2]))


def _assert_einsum_rounding(got, ref, scale):
    """numpy 2.4's einsum on this x86-64 build sums in the same order (the same bytes, which keeps the Voss
    fits bit for bit: notes/vsolve8.md); another numpy or CPU may sum in another order, so what is asserted
    everywhere is agreement to the rounding of a 3-term sum (2 ulps of the terms' absolute sum)."""
    if got.tobytes() == ref.tobytes():
        return
    assert np.all(np.abs(got - ref) <= 2 * np.finfo(float).eps * scale)


def test_aligned_onto_derivative_bytes_unchanged():
    rng = np.random.default_rng(8)
    A = rng.standard_normal((585, 3))
    Q = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    B = A @ Q.T + 0.01 * rng.standard_normal((585, 3))
    dA = rng.standard_normal((60, 585, 3))
    R, _ = proper_rigid_motion(A, B)
    got = aligned_onto_derivative(A, dA, B)
    # the pre-vsolve8 formula, its last line written out
    Ac, Bc = A - A.mean(0), B - B.mean(0)
    dAc = dA - dA.mean(axis=1, keepdims=True)
    S = (Ac.T @ Bc) @ R
    dH = np.einsum("kvi,vj->kij", dAc, Bc)
    Bm = R.T @ np.swapaxes(dH, 1, 2) - dH @ R
    b = np.stack([Bm[:, 2, 1], Bm[:, 0, 2], Bm[:, 1, 0]], axis=1)
    w = np.linalg.solve(np.trace(S) * np.eye(3) - S, b.T).T
    Wx = np.zeros(w.shape[:1] + (3, 3))
    Wx[:, 0, 1], Wx[:, 0, 2], Wx[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    Wx[:, 1, 0], Wx[:, 2, 0], Wx[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    ref = np.einsum("vj,kij->kvi", Ac, R @ Wx) + dAc @ R.T
    scale = np.einsum("vj,kij->kvi", np.abs(Ac), np.abs(R @ Wx)) + np.abs(dAc) @ np.abs(R.T)
    _assert_einsum_rounding(got, ref, 2 * scale)
