"""The polish's dense minimum-norm solves through a rank-revealing QR (numeric.minimum_norm, loop7)
give the truncated SVD's rank, null space and pseudo-inverse solution, and say "don't know" (None)
where the QR cannot certify the SVD's rank; the polish with them (PolishOptions.dense_qr, the
default) reaches what the SVD-only polish reached, to rounding."""
from dataclasses import replace

import numpy as np
import pytest

from numeric import catalog
from numeric.minimum_norm import rank_revealing_qr
from numeric.polish import PolishOptions, flexion_basis, polish_sequence

RT = 1e-8


def _matrix(m, n, rank, rng, tail=1e-14, low=1e-3):
    """An (m, n) matrix with ``rank`` singular values in [low, 1] and the rest at ``tail``."""
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    k = min(m, n)
    s = np.full(k, tail)
    s[:rank] = np.sort(np.exp(rng.uniform(np.log(low), 0.0, size=rank)))[::-1]
    return (U[:, :k] * s) @ V[:, :k].T


def _svd_reference(A):
    U, s, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])
    sf = np.concatenate([s, np.zeros(max(0, Vt.shape[0] - s.size))])
    null = sf <= RT * s.max()
    keep = s > RT * s.max()
    pinv = lambda b: Vt[:s.size][keep].T @ ((U[:, :s.size][:, keep].T @ b) / s[keep])
    return int(keep.sum()), Vt[null], pinv


@pytest.mark.parametrize("shape,rank", [((60, 40), 33), ((120, 90), 89), ((40, 60), 37), ((30, 30), 30),
                                        ((50, 20), 14)])
def test_rank_null_space_and_solution_of_the_truncated_svd(shape, rank):
    rng = np.random.default_rng(sum(shape) + rank)
    A = _matrix(*shape, rank, rng)
    f = rank_revealing_qr(A, RT)
    assert f is not None
    r, Ns, pinv = _svd_reference(A)
    assert f.rank == r == rank and f.nullity == shape[1] - rank == Ns.shape[0]
    Nq = f.null_basis()
    assert np.allclose(Nq.T @ Nq, np.eye(Nq.shape[1]), atol=1e-13)
    # the same subspace: the projections onto both agree to rounding (sigma_{r+1} / sigma_r ~ 1e-11)
    t = rng.normal(size=shape[1])
    assert np.linalg.norm(Nq @ (Nq.T @ t) - Ns.T @ (Ns @ t)) <= 1e-9 * np.linalg.norm(t)
    b = rng.normal(size=shape[0])
    x, ref = f.solve(b), pinv(b)
    assert np.linalg.norm(x - ref) <= 1e-9 * np.linalg.norm(ref)
    assert np.linalg.norm(Ns @ x) <= 1e-9 * np.linalg.norm(x)          # minimum norm: no null part


@pytest.mark.parametrize("spread", [(1e-9, 1e-7), (3e-9, 3e-8)])
def test_no_clear_gap_is_left_to_the_svd(spread):
    """Singular values on both sides of (or at) the threshold: the QR cannot certify the SVD's rank."""
    rng = np.random.default_rng(5)
    A = _matrix(50, 30, 20, rng, tail=1e-14)
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    s[20:25] = np.geomspace(spread[1], spread[0], 5) * s[0]
    assert rank_revealing_qr((U * s) @ Vt, RT) is None


def test_zero_and_empty_matrices():
    assert rank_revealing_qr(np.zeros((5, 4)), RT) is None
    assert rank_revealing_qr(np.zeros((0, 4)), RT) is None


def _perturbed(seq, scale, seed):
    P = seq.positions.copy()
    P[1:] += scale * np.random.default_rng(seed).normal(size=P[1:].shape)
    return P


@pytest.mark.parametrize("name", ["voss", "tnet", "miura", "strip"])
def test_polish_with_the_qr_reaches_what_the_svd_reached(name):
    """M_0 held, the other positions perturbed (the positions stage steps) or exact (the derivatives
    stage alone): the same ranks and flexion counts, the positions equal to rounding, the velocities
    and accelerations equal to 1e-11 relative, the residuals as small."""
    seq = {"voss": lambda: catalog.voss_net(4, 4, seed=2, n_positions=4),
           "tnet": lambda: catalog.t_net(3, 5, seed=1, n_positions=4),
           "miura": lambda: catalog.miura_ori(3, 4, n_positions=4),
           "strip": lambda: catalog.strip_2xn(6, seed=0, n_positions=4)}[name]()
    for P in (seq.positions, _perturbed(seq, 1e-9, 1)):
        out = {}
        for qr in (False, True):
            out[qr] = polish_sequence(P, seq.faces, options=PolishOptions(dense_qr=qr))
        a, b = out[False], out[True]
        assert a.converged and b.converged, (a.summary(), b.summary())
        assert [s.rank for s in a.stages] == [s.rank for s in b.stages]
        assert a.nontrivial_flexions == b.nontrivial_flexions
        assert a.nontrivial_flexions == tuple(int(flexion_basis(X, seq.faces)[0].shape[0]) for X in b.positions)
        scale = np.abs(a.positions).max()
        assert np.abs(a.positions - b.positions).max() <= 4 * np.finfo(float).eps * scale
        for u, v in ((a.velocities, b.velocities), (a.accelerations, b.accelerations)):
            assert np.abs(u - v).max() <= 1e-11 * np.abs(u).max()
        goal = PolishOptions().flex_goal
        assert b.residual_13 <= goal and b.residual_15 <= goal and b.emax <= PolishOptions().emax_goal


def test_rigid_mesh_stays_unconverged_with_the_same_diagnosis():
    seq = catalog.rigid_skew(3, 3, seed=9, n_positions=4)
    a, b = (polish_sequence(seq.positions, seq.faces, options=replace(PolishOptions(), dense_qr=qr))
            for qr in (False, True))
    assert not a.converged and not b.converged
    assert [s.status for s in a.stages] == [s.status for s in b.stages]
    assert [s.rank for s in a.stages] == [s.rank for s in b.stages]
    assert a.nontrivial_flexions == b.nontrivial_flexions


def test_the_certified_loop_polishes_with_the_qr_only_with_m0_held():
    """qmm.pipelines.polishing: M_0 held -> dense_qr on; the shape free -> the SVD (bits as before)."""
    from qmm.pipelines.polishing import polish
    seq = catalog.voss_net(4, 4, seed=3, n_positions=4)
    P = _perturbed(seq, 1e-9, 2)
    from numeric import MeshSequence
    s = MeshSequence(P, seq.faces, seq.grid_shape, velocities=seq.velocities, accelerations=seq.accelerations)
    for free, qr in ((False, True), (True, False)):
        got = polish(s, 0, free_shape=free).sequence
        ref = polish_sequence(P, seq.faces, free_shape=free, velocities=seq.velocities,
                              accelerations=seq.accelerations, options=PolishOptions(dense_qr=qr))
        assert np.array_equal(got.velocities, ref.velocities) and np.array_equal(got.accelerations, ref.accelerations)


@pytest.mark.parametrize("tail", [1e-14, 1e-12, 1e-10])
def test_deviation_bounds_the_distance_to_the_svd_solution(tail):
    """Wedin's bound (RankRevealingQR.deviation): the QR's rank-r solution within it of the SVD's."""
    rng = np.random.default_rng(int(-np.log10(tail)))
    for shape, rank in (((80, 50), 44), ((50, 70), 40)):
        A = _matrix(*shape, rank, rng, tail=tail, low=1e-2)
        f = rank_revealing_qr(A, RT)
        assert f is not None and f.rank == rank
        _, _, pinv = _svd_reference(A)
        for _ in range(5):
            b = rng.normal(size=shape[0])
            assert np.linalg.norm(f.solve(b) - pinv(b)) <= f.deviation(np.linalg.norm(b))
