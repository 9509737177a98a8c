"""The Voss Jacobian's cheaper stars and gluing (voss7) give the old arithmetic's bits, byte for byte (signed
zeros included): numeric.angle_mesh's rotations about +x with ``K`` and ``K @ K`` made once are
numeric.linkage.rotation_matrices about (1, 0, 0); an einsum against a unit vector is the frame's column
(``_column``); ``vertex_stars`` is the formula it had before (written out here, with rotation_matrices and
the einsums); the stars of ``_stars_like_last`` (the down fold's part only on interior row 0 / column 0)
are the full stars there."""
import numpy as np
import pytest

from numeric import angle_mesh as am
from numeric.linkage import rotation_matrices

from test_voss_submarch import _batch


def _special(shape, rng):
    """Complex-step-like values (real O(1), imaginary 1e-30 or exactly +-0), with real and imaginary parts
    of +-0 sprinkled in."""
    re, im = rng.normal(size=shape), rng.normal(size=shape) * 1e-30
    pick = rng.integers(0, 6, size=shape)
    re = np.where(pick == 1, 0.0, np.where(pick == 2, -0.0, re))
    im = np.where(pick == 3, 0.0, np.where(pick == 4, -0.0, im))
    out = np.empty(shape, dtype=np.complex128)
    out.real, out.imag = re, im
    return out


def _bytes_equal(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("complex_input", [True, False])
def test_rotations_about_x_are_rotation_matrices_byte_for_byte(complex_input):
    rng = np.random.default_rng(1)
    t = _special((5000,), rng)
    t = t if complex_input else t.real.copy()
    axis = np.zeros((t.size, 3))
    axis[:, 0] = 1.0
    assert _bytes_equal(am._rotations_about_x(t), rotation_matrices(axis, t))


@pytest.mark.parametrize("real_vector", [True, False])
def test_column_is_the_einsum_against_a_unit_vector_byte_for_byte(real_vector):
    rng = np.random.default_rng(2)
    A = _special((4000, 3, 3), rng)
    for j in (0, 1, 2):
        e = np.zeros((A.shape[0], 3), dtype=np.float64 if real_vector else np.complex128)
        e[:, j] = 1.0
        assert _bytes_equal(am._column(A, j), np.einsum("...ij,...j->...i", A, e))


def _old_vertex_stars(sectors, fold_right, fold_down):
    """numeric.angle_mesh.vertex_stars (checks False) as it was before voss7, written out."""
    s, xr, xd = (np.asarray(v, dtype=np.complex128) for v in (sectors, fold_right, fold_down))
    shape = np.broadcast_shapes(s.shape[:-1], xr.shape, xd.shape)
    s, xr, xd = np.broadcast_to(s, shape + (4,)), np.broadcast_to(xr, shape), np.broadcast_to(xd, shape)
    zero, one = np.zeros(shape), np.ones(shape)
    ez = np.stack([zero, zero, one], axis=-1)
    r = np.stack([one, zero, zero], axis=-1)
    d = np.stack([np.cos(s[..., 0]), np.sin(s[..., 0]), zero], axis=-1)
    l_flat = np.stack([np.cos(s[..., 0] + s[..., 1]), np.sin(s[..., 0] + s[..., 1]), zero], axis=-1)
    u_flat = np.stack([np.cos(s[..., 3]), -np.sin(s[..., 3]), zero], axis=-1)
    Rd, Rr = rotation_matrices(-d, xd), rotation_matrices(r, xr)
    mv = lambda A, x: np.einsum("...ij,...j->...i", A, x)          # noqa: E731
    l, u = mv(Rd, l_flat), mv(Rr, u_flat)
    n = np.stack([ez, mv(Rd, ez), am._unit(am._cross(l, u)), mv(Rr, ez)], axis=-2)
    return {"r": r, "d": d, "l": l, "u": u, "n": n}


@pytest.mark.parametrize("rows, cols", [(3, 3), (4, 9), (8, 64), (6, 2)])
def test_stars_are_the_old_formula_and_like_last_reads_them_where_used(rows, cols):
    rng = np.random.default_rng(rows * 10 + cols)
    S, RF, CF, _ = _batch(rows, cols, rng, 23)
    xr, xd = RF[..., :, 1:], CF[..., 1:, :]
    old = _old_vertex_stars(S, xr, xd)
    new = am.vertex_stars(S, xr, xd, checks=False)
    for key in old:
        assert _bytes_equal(new[key], old[key]), key
    st, moved = am._stars_like_last(S, xr, xd)
    assert moved.any()
    for key in ("d", "u"):
        assert _bytes_equal(st[key], old[key]), key
    assert _bytes_equal(st["n3"], np.ascontiguousarray(old["n"][..., 3, :]))
    assert _bytes_equal(st["l_top"], np.ascontiguousarray(old["l"][:, 0]))
    assert _bytes_equal(st["n1_top"], np.ascontiguousarray(old["n"][:, 0, :, 1]))
    assert _bytes_equal(st["l_left"], np.ascontiguousarray(old["l"][:, :, 0]))
