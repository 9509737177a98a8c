"""numeric.sequence.start.fitted_derivatives: derivatives fitted to positions by linear
least squares (the refinement rounds' start, 4.2)."""
import numpy as np

from numeric.catalog import t_net, translational_net
from numeric.face_geometry import face_pairs
from numeric.scenarios import mesh_scale
from numeric.sequence.start import fitted_derivatives


def _c_fl(P, D1, D2, F):
    """Largest |c_fl,1| (13) and |c_fl,2| (15) over all positions."""
    pairs, _ = face_pairs(F)
    e = P[:, pairs[:, 0]] - P[:, pairs[:, 1]]
    de = D1[:, pairs[:, 0]] - D1[:, pairs[:, 1]]
    dde = D2[:, pairs[:, 0]] - D2[:, pairs[:, 1]]
    c1 = np.einsum("npk,npk->np", e, de)
    c2 = np.einsum("npk,npk->np", e, dde) + np.einsum("npk,npk->np", de, de)
    return float(np.abs(c1).max()), float(np.abs(c2).max())


#: LSQR run to 3.1's settings (the default stops early: a start, not a solution)
EXACT = dict(tol=1e-14, iterations_per_variable=20, max_iterations=10 ** 6)


def _scaled(seq):
    s = mesh_scale(seq.positions[0], seq.faces)
    return seq.positions / s, seq.velocities / s


def _second_order_system(P, D1, F, fixed_face=0):
    """The linear least-squares system of (15) + (18) for D2 of one position: (A, b)."""
    n = P.shape[0]
    pairs, _ = face_pairs(F)
    e = P[pairs[:, 0]] - P[pairs[:, 1]]
    de = D1[pairs[:, 0]] - D1[pairs[:, 1]]
    A = np.zeros((len(pairs) + 12, 3 * n))
    for r, (i, j) in enumerate(pairs):
        A[r, 3 * i:3 * i + 3] += e[r]
        A[r, 3 * j:3 * j + 3] -= e[r]
    for q, v in enumerate(F[fixed_face]):
        A[len(pairs) + 3 * q:len(pairs) + 3 * q + 3, 3 * v:3 * v + 3] = np.eye(3)
    b = np.concatenate([-np.einsum("pk,pk->p", de, de), np.zeros(12)])
    return A, b


def test_an_exact_flexion_fits_13_17_and_least_squares_15():
    """Given the exact velocities of a flexion (closed form, T-net), the fitted
    velocities meet (13) and the normalisation (17) (the correction is a rigid
    motion holding the fixed face (18)); the accelerations are the least-squares
    solution of (15) + (18): their residual is the dense minimum's."""
    seq = t_net(3, 3, seed=7)
    P, D1 = _scaled(seq)
    fit1, fit2 = fitted_derivatives(P, seq.faces, D1, order=2, fixed_face=0, **EXACT)
    c1, _ = _c_fl(P, fit1, fit2, seq.faces)
    assert c1 <= 1e-9
    assert np.abs(fit1[:, seq.faces[0]]).max() <= 1e-9         # (18)
    m = np.mean(np.sum(fit1 * fit1, axis=2), axis=1)
    assert np.allclose(m, 1.0)                                  # (17)
    for k in (0, P.shape[0] - 1):
        A, b = _second_order_system(P[k], fit1[k], seq.faces)
        best = np.linalg.lstsq(A, b, rcond=None)[0]
        ours = np.linalg.norm(A @ fit2[k].ravel() - b)
        assert ours <= np.linalg.norm(A @ best - b) * (1 + 1e-6) + 1e-10


def test_a_perturbed_guess_is_corrected_onto_13():
    """A guess off the flexion (random noise on the velocities of a translational
    net) comes back to (13) up to LSQR's tolerance."""
    seq = translational_net(3, 4, seed=2)
    P, D1 = _scaled(seq)
    rng = np.random.default_rng(0)
    guess = D1 + 0.05 * rng.normal(size=D1.shape) * np.abs(D1).max()
    before, _ = _c_fl(P, guess, np.zeros_like(guess), seq.faces)
    fit1, fit2 = fitted_derivatives(P, seq.faces, guess, order=2, fixed_face=0, **EXACT)
    c1, c2 = _c_fl(P, fit1, fit2, seq.faces)
    assert before > 1e-3
    assert c1 <= 1e-8 * before
    # the default (LSQR stopped early, the refinement rounds' start) still removes most of it
    fit1, fit2 = fitted_derivatives(P, seq.faces, guess, order=2, fixed_face=0)
    c1, _ = _c_fl(P, fit1, fit2, seq.faces)
    assert c1 <= 1e-2 * before
    assert np.allclose(np.mean(np.sum(fit1 * fit1, axis=2), axis=1), 1.0)


def test_order_one_gives_zero_accelerations():
    seq = t_net(3, 3, seed=1)
    P, D1 = _scaled(seq)
    fit1, fit2 = fitted_derivatives(P, seq.faces, D1, order=1)
    assert fit1.shape == P.shape and np.all(fit2 == 0)
