"""algebra.isometry: E_2, E_max (Table 1) and orientation flips (11) on copies with known answers."""
import numpy as np

import numeric.catalog as cat
from algebra.isometry import FACE_PAIRS, face_pair_lengths, isometry_errors


def _rotation(seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.linalg.det(q))             # proper rotation


def test_face_pairs_of_a_unit_square():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    L = face_pair_lengths(V[None], np.array([[0, 1, 2, 3]]))
    assert L.shape == (1, 1, 6) and len(FACE_PAIRS) == 6
    assert np.allclose(L[0, 0], [1, 1, 1, 1, np.sqrt(2), np.sqrt(2)], rtol=0, atol=1e-15)


def test_exactly_scaled_copy():
    seq = cat.get("rigid_skew", rows=4, cols=4, seed=0, mode="single")
    X = seq.positions[0]
    for s in (2.0, 0.5, 1.25):                          # powers of two and a dyadic: lengths scale exactly
        iso = isometry_errors(np.stack([X, s * X]), seq.faces)
        assert abs(iso.E_max - abs(s - 1)) < 1e-15 and abs(iso.E_2 - abs(s - 1)) < 1e-15
        assert iso.E_max_per_position.tolist() == [0.0, iso.E_max]
        assert iso.orientation_flips == 0              # scaling by s > 0 keeps every volume sign
    # several positions: E_max the largest, E_2 the root mean square of the per-position values
    iso = isometry_errors(np.stack([X, 2 * X, 0.5 * X]), seq.faces)
    assert abs(iso.E_max - 1.0) < 1e-15
    assert abs(iso.E_2 - np.sqrt((1.0 ** 2 + 0.5 ** 2) / 2)) < 1e-15


def test_rigid_motion_is_isometric_and_a_mirror_flips_skew_faces():
    seq = cat.get("rigid_skew", rows=4, cols=4, seed=0, mode="single")
    X = seq.positions[0]
    moved = X @ _rotation(1).T + np.array([3.0, -1.0, 2.0])
    iso = isometry_errors(np.stack([X, moved]), seq.faces)
    assert iso.E_max < 1e-14 and iso.orientation_flips == 0
    # a mirror image keeps all six distances of every face, but not the orientation of a skew face (11)
    mirror = X * np.array([1.0, 1.0, -1.0])
    iso = isometry_errors(np.stack([X, mirror]), seq.faces)
    assert iso.E_max < 1e-15
    assert iso.orientation_flips == len(seq.faces)
    # planar faces: the volume is rounding noise and carries no orientation
    pl = cat.get("rigid_planar", rows=4, cols=4, seed=0, mode="single").positions[0]
    iso = isometry_errors(np.stack([pl, pl * np.array([1.0, 1.0, -1.0])]), seq.faces)
    assert iso.orientation_flips == 0


def test_single_position_and_one_moved_vertex():
    seq = cat.get("rigid_skew", rows=3, cols=3, seed=4, mode="single")
    X = seq.positions[0]
    iso = isometry_errors(X[None], seq.faces)
    assert (iso.E_2, iso.E_max, iso.orientation_flips) == (0.0, 0.0, 0)
    Y = X.copy()
    Y[0] += np.array([1e-3, 0, 0])                     # vertex 0: in one face (a grid corner)
    L0 = face_pair_lengths(X[None], seq.faces)[0]
    L1 = face_pair_lengths(Y[None], seq.faces)[0]
    iso = isometry_errors(np.stack([X, Y]), seq.faces)
    assert iso.E_max == np.max(np.abs(L1 - L0) / L0)
    assert abs(iso.E_2 - np.linalg.norm(L1 - L0) / np.linalg.norm(L0)) < 1e-15
    assert 0 < iso.E_max < 1e-2
