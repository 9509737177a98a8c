"""The Voss fit's Jacobian in forward mode (vjac8): numeric.voss_refine.positions_jacobian with method
"tangent" (numeric.catalog.voss.voss_sectors_tangents, numeric.angle_mesh.planar_mesh_tangents) against the
complex step (method "complex", the default, byte-identical to the all-parameter complex march:
tests/test_voss_submarch.py) and against central finite differences, on Table 1's Voss grid sizes and other
grids (7 x 3, 3 x 7, 4 x 4, 3 x 3 vertices); the parts on their own (sectors, general directions of the
march, a net that does not close)."""
import numpy as np
import pytest
from scipy.optimize._numdiff import approx_derivative

from numeric import voss_refine as vr
from numeric.angle_mesh import planar_mesh_from_angles, planar_mesh_positions, planar_mesh_tangents
from numeric.catalog.voss import voss_angles, voss_sectors, voss_sectors_tangents
from numeric.errors import MeshError

from test_fit_jacobians import _voss_z

#: Agreement of the forward-mode Jacobian with the complex-step one, per column, relative to the column's
#: largest entry: both are exact derivatives evaluated with other roundings (measured: at most 1.2e-14 on
#: the 234 Jacobians of Table 1's class fits, 5 x 33 .. 21 x 21 vertices).
TANGENT_RTOL = 1e-12
#: central differences (step ~ 6e-6): truncation ~ h^2 and rounding ~ 1e-16 / h (tests/test_voss_jacobian.py)
FD_RTOL = 1e-7


def _column_error(J, ref):
    J, ref = J.reshape(J.shape[0], -1), ref.reshape(ref.shape[0], -1)
    scale = np.abs(ref).max(axis=1)
    assert np.all(scale > 0)
    return float((np.abs(J - ref).max(axis=1) / scale).max())


@pytest.mark.parametrize("rows, cols, seed", [(6, 6, 0), (12, 12, 0), (8, 64, 0), (20, 20, 1), (6, 2, 1),
                                              (2, 6, 2), (3, 3, 3), (2, 2, 4), (4, 7, 3), (7, 5, 4)])
def test_forward_mode_jacobian_is_the_complex_step_one(rows, cols, seed):
    z, cut, gs = _voss_z(rows, cols, seed=seed)
    z = z + 1e-3 * np.random.default_rng(seed).normal(size=z.size)       # off the catalogue net
    J = vr.positions_jacobian(z, cut, gs, method="tangent")
    ref = vr.positions_jacobian(z, cut, gs, method="complex")
    assert J.shape == ref.shape == (z.size, gs[0] * gs[1], 3) and J.dtype == np.float64
    assert _column_error(J, ref) <= TANGENT_RTOL


@pytest.mark.parametrize("rows, cols", [(3, 3), (6, 2), (2, 6), (5, 7)])
def test_forward_mode_jacobian_matches_finite_differences(rows, cols):
    z, cut, gs = _voss_z(rows, cols, seed=rows + cols)
    m, n = gs

    def march(w):
        ar, ac, x, y, L = vr._unpack(w, cut)
        rf, cf = vr._folds(x, y, m, n, 0.0)
        return planar_mesh_from_angles(voss_sectors(ar, ac, x, y), rf[0], cf[0], **L).positions.ravel()
    Jf = approx_derivative(march, z, method="3-point")
    J = vr.positions_jacobian(z, cut, gs, method="tangent").reshape(z.size, -1).T
    assert np.abs(J - Jf).max() <= FD_RTOL * np.abs(Jf).max()


@pytest.mark.parametrize("rows, cols", [(6, 9), (2, 5), (5, 2), (8, 64), (2, 2)])
def test_sector_tangents_are_the_complex_step_of_voss_sectors(rows, cols):
    sec, x, y = voss_angles(rows, cols, seed=1)
    ar, ac = sec[0, :, 0], sec[:, 0, 0]
    rng = np.random.default_rng(rows * cols)
    d = [rng.normal(size=(5, v.size)) for v in (ar, ac, x, y)]
    S, dS = voss_sectors_tangents(ar, ac, x, y, *d)
    h = vr.COMPLEX_STEP
    Sc = voss_sectors(*(v[None] + 1j * h * dv for v, dv in zip((ar, ac, x, y), d)))
    assert np.array_equal(S, voss_sectors(ar, ac, x, y))                  # the values: voss_sectors itself
    assert np.abs(dS - Sc.imag / h).max() <= TANGENT_RTOL * np.abs(dS).max()


@pytest.mark.parametrize("rows, cols", [(4, 4), (6, 2), (2, 6), (7, 9), (2, 2), (3, 2)])
def test_march_tangents_along_general_directions(rows, cols):
    """Random directions of every sector, fold and length (folds that vary along a polyline: not Voss data),
    against the complex-step batch of planar_mesh_positions."""
    sec, x, y = voss_angles(rows, cols, seed=3)
    m, n = rows + 1, cols + 1
    rng = np.random.default_rng(rows + 10 * cols)
    rf = np.repeat(2 * np.arctan(x)[:, None], n - 1, axis=-1) + 0.01 * rng.normal(size=(m - 2, n - 1))
    cf = np.repeat(2 * np.arctan(y)[None, :], m - 1, axis=0) + 0.01 * rng.normal(size=(m - 1, n - 2))
    L = [rng.uniform(0.8, 1.2, k) for k in (n - 3, m - 3, n - 2, n - 2, m - 2, m - 2)]
    Ka, Ks = 7, 5
    dS, dRF, dCF = (rng.normal(size=(Ka,) + a.shape) for a in (sec, rf, cf))
    dL = [rng.normal(size=(Ks, v.size)) for v in L]
    got = planar_mesh_tangents(sec, rf, cf, L, dS, dRF, dCF, dL)
    h = vr.COMPLEX_STEP
    angles = planar_mesh_positions(sec + 1j * h * dS, rf + 1j * h * dRF, cf + 1j * h * dCF, L).imag / h
    lengths = planar_mesh_positions(sec, rf, cf, [v + 1j * h * dv for v, dv in zip(L, dL)]).imag / h
    ref = np.concatenate([angles, lengths])
    assert got.shape == ref.shape == (Ka + Ks, m * n, 3)
    assert np.abs(got - ref).max() <= TANGENT_RTOL * np.abs(ref).max()


def test_march_tangents_raise_where_the_net_does_not_close():
    sec, x, y = voss_angles(4, 4, seed=0)
    m, n = 5, 5
    rf = np.repeat(2 * np.arctan(x)[:, None], n - 1, axis=-1)
    cf = np.repeat(2 * np.arctan(y)[None, :], m - 1, axis=0)
    L = [np.ones(k) for k in (n - 3, m - 3, n - 2, n - 2, m - 2, m - 2)]
    L[0] = np.array([1.0, 40.0])                  # a row-1 edge so long that a down ray meets behind its start
    with pytest.raises(MeshError):
        planar_mesh_from_angles(sec, rf, cf, row_lengths=L[0])
    with pytest.raises(MeshError):
        planar_mesh_tangents(sec, rf, cf, L, np.zeros((1,) + sec.shape), np.zeros((1,) + rf.shape),
                             np.zeros((1,) + cf.shape), [np.zeros((1, v.size)) for v in L])


def test_the_default_method_is_the_tangent_one():
    """The default is forward mode since the fit converges (numeric.voss_refine.JACOBIAN_METHOD, notes/voss9.md);
    an unknown method is an error."""
    z, cut, gs = _voss_z(4, 5, seed=1)
    assert vr.JACOBIAN_METHOD == "tangent"
    assert vr.positions_jacobian(z, cut, gs).tobytes() == vr.positions_jacobian(z, cut, gs, method="tangent").tobytes()
    with pytest.raises(ValueError):
        vr.positions_jacobian(z, cut, gs, method="finite")
