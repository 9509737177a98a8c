"""The class fits' cheaper Jacobians and marches (fit6) give the fits' old numbers to the bit.

- numeric.fd_jacobian.two_point_jacobian is scipy's two-point Jacobian (approx_derivative, what least_squares
  computes without ``jac``) bit for bit (the Voss fit's angle start; the helical and translational fits run
  on numeric.lockstep_lm since fits9: tests/test_class_fits9.py);
- numeric.catalog.voss_sectors and numeric.angle_mesh's vertex placement by anti-diagonals are the
  cell-by-cell recurrences (written out here) bit for bit;
- numeric.voss_refine.positions_jacobian with the length columns on shared directions is the all-parameter
  complex-step Jacobian bit for bit, and matches central differences;
- the Voss fit's second scaling runs only after a first run that did not stop at a stationary point.
"""
import numpy as np
import pytest
from scipy.optimize._numdiff import approx_derivative

from numeric import voss_refine as vr
from numeric.angle_mesh import _glue_frames, _place_vertices, planar_mesh_positions, vertex_stars
from numeric.catalog import voss_net
from numeric.catalog.voss import _isogonal_beta, voss_angles, voss_sectors
from numeric.fd_jacobian import batched_least_squares_jac, two_point_jacobian
from qmm.pipelines.flexion import subdivided_reference

#: central differences carry ~h^2 + 1e-16 / h (measured 5e-11 .. 3e-10 of the largest entry,
#: tests/test_voss_jacobian.py); the complex step has neither
JACOBIAN_RTOL = 1e-7


def _target(seq, rounds=1):
    return subdivided_reference(seq, rounds, 0)


def test_two_point_jacobian_is_scipys():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(7, 5))

    def batch(X):                          # elementwise, so that a row of a batch is the unbatched row's bits
        return np.sin(X[:, None, :] * A[None]).sum(axis=-1) + X[:, :1] ** 2

    for x in (rng.normal(size=5), np.zeros(5), 1e3 * rng.normal(size=5)):
        f0 = batch(x[None])[0]
        J = two_point_jacobian(batch, x, f0)
        assert np.array_equal(J, approx_derivative(lambda v: batch(v[None])[0], x, method="2-point", f0=f0))
    fun, jac = batched_least_squares_jac(batch)
    assert np.array_equal(jac(x), approx_derivative(fun, x, method="2-point"))


def _voss_sectors_by_cells(al_row, al_col, x, y):
    """The face-closure recurrence cell by cell (numeric.catalog.voss before fit6)."""
    I, J = x.shape[-1], y.shape[-1]
    P = x[..., :, None] * y[..., None, :]
    shape = np.broadcast_shapes(al_row.shape[:-1], al_col.shape[:-1], P.shape[:-2]) + (I, J)
    dtype = np.result_type(al_row, al_col, P, np.float64)
    al, be = np.zeros(shape, dtype=dtype), np.zeros(shape, dtype=dtype)
    al[..., 0, :], al[..., 1:, 0] = al_row, al_col[..., 1:]
    P = np.broadcast_to(P, shape)
    be[..., 0, :] = _isogonal_beta(al[..., 0, :], P[..., 0, :])
    be[..., :, 0] = _isogonal_beta(al[..., :, 0], P[..., :, 0])
    for a in range(1, I):
        for b in range(1, J):
            al[..., a, b] = 2 * np.pi - al[..., a - 1, b - 1] - be[..., a - 1, b] - be[..., a, b - 1]
            be[..., a, b] = _isogonal_beta(al[..., a, b], P[..., a, b])
    return np.stack([al, be, al, be], axis=-1)


def test_voss_sectors_by_diagonals_are_the_cell_recurrence():
    rng = np.random.default_rng(4)
    for I, J in ((1, 1), (1, 5), (4, 1), (3, 7), (7, 12)):
        for batch in ((), (3,)):
            x = rng.uniform(0.2, 0.5, batch + (I,)) * (-1.0) ** np.arange(I)
            y = rng.uniform(0.2, 0.5, batch + (J,)) * (-1.0) ** np.arange(J)
            ar = np.pi / 2 - 0.1 + 0.05 * rng.normal(size=batch + (J,))
            ac = np.pi / 2 - 0.1 + 0.05 * rng.normal(size=batch + (I,))
            assert np.array_equal(voss_sectors(ar, ac, x, y), _voss_sectors_by_cells(ar, ac, x, y))
            if batch:                   # complex step, batched as in the Voss fit's Jacobian
                xc = x + 1j * 1e-30 * rng.normal(size=x.shape)
                assert np.array_equal(voss_sectors(ar, ac, xc, y), _voss_sectors_by_cells(ar, ac, xc, y))


def _interior_by_cells(R, D, P, I, J):
    """Interior vertices cell by cell: where the down ray of (a, b+1) meets the right ray of (a+1, b)."""
    P = P.copy()
    for a in range(1, I):
        for b in range(1, J):
            D1, R2 = D[..., a - 1, b, :], R[..., a, b - 1, :]
            w = P[..., a + 1, b, :] - P[..., a, b + 1, :]
            g11, g12, g22 = np.sum(D1 * D1, axis=-1), -np.sum(D1 * R2, axis=-1), np.sum(R2 * R2, axis=-1)
            h1, h2 = np.sum(D1 * w, axis=-1), -np.sum(R2 * w, axis=-1)
            det = g11 * g22 - g12 * g12
            sd, tr_ = (g22 * h1 - g12 * h2) / det, (g11 * h2 - g12 * h1) / det
            p1 = P[..., a, b + 1, :] + sd[..., None] * D1
            p2 = P[..., a + 1, b, :] + tr_[..., None] * R2
            P[..., a + 1, b + 1, :] = 0.5 * (p1 + p2)
    return P


def test_vertex_placement_by_diagonals_is_the_cell_recurrence():
    rng = np.random.default_rng(5)
    for rows, cols in ((3, 3), (4, 9), (8, 8)):
        sec, x, y = voss_angles(rows, cols, seed=1)
        m, n = rows + 1, cols + 1
        rf = np.repeat(2 * np.arctan(x)[:, None], n - 1, axis=-1)
        cf = np.repeat(2 * np.arctan(y)[None, :], m - 1, axis=0)
        L = tuple(rng.uniform(0.8, 1.2, k) for k in (n - 3, m - 3, n - 2, n - 2, m - 2, m - 2))
        st = vertex_stars(sec, rf[:, 1:], cf[1:, :])
        R, D, Lf, U, _ = _glue_frames(st, (), m - 2, n - 2)
        P, _ = _place_vertices(R, D, Lf, U, L, (), m, n)
        ref = _interior_by_cells(R, D, P, m - 2, n - 2)    # from P's row 1 and column 1, cell by cell
        assert np.array_equal(ref[1:-1, 1:-1], P[1:-1, 1:-1])


def _voss_z(rows, cols, seed=0):
    s = voss_net(rows, cols, seed=seed, n_positions=3)
    m, n = s.grid_shape
    G = s.positions[1].reshape(m, n, 3)
    ar, ac, x, y, L = vr._measured(G, *vr._calibrated_signs())
    z = np.concatenate([ar, ac[1:], x, y] + [np.log(L[k]) for k in vr._LENGTH_KEYS])
    cut = np.cumsum([len(ar), len(ac) - 1, len(x), len(y)] + [len(L[k]) for k in vr._LENGTH_KEYS])[:-1]
    return z, cut, (m, n)


def _all_complex_jacobian(z, cut, grid_shape):
    """Every parameter a complex-step batch element of its own (numeric.voss_refine before fit6)."""
    m, n = grid_shape
    Z = z[None, :] + 1j * vr.COMPLEX_STEP * np.eye(z.size)
    ar, ac, xx, yy, L = vr._unpack(Z, cut)
    rf = np.repeat(2 * np.arctan(xx)[..., :, None], n - 1, axis=-1)
    cf = np.repeat(2 * np.arctan(yy)[..., None, :], m - 1, axis=-2)
    return planar_mesh_positions(voss_sectors(ar, ac, xx, yy), rf, cf, [L[k] for k in vr._LENGTH_KEYS]).imag / vr.COMPLEX_STEP


def test_voss_jacobian_with_shared_length_directions_is_the_all_complex_one_and_finite_differences():
    rng = np.random.default_rng(6)
    for rows, cols in ((3, 3), (4, 7), (6, 5)):
        z, cut, gs = _voss_z(rows, cols)
        z = z + 1e-3 * rng.normal(size=z.size)
        J = vr.positions_jacobian(z, cut, gs, method="complex")       # the complex step (the default, forward
        assert np.array_equal(J, _all_complex_jacobian(z, cut, gs))    # mode: tests/test_voss_tangents8.py)
        m, n = gs

        def march(w):
            ar, ac, x, y, L = vr._unpack(w, cut)
            rf, cf = vr._folds(x, y, m, n, 0.0)
            return planar_mesh_positions(voss_sectors(ar, ac, x, y), rf[0], cf[0],
                                         [L[k] for k in vr._LENGTH_KEYS]).ravel()
        Jf = approx_derivative(march, z, method="3-point")
        assert np.abs(J.reshape(z.size, -1).T - Jf).max() <= JACOBIAN_RTOL * np.abs(Jf).max()


def test_voss_fit_runs_the_second_scaling_only_after_a_first_run_short_of_a_stationary_point():
    T = _target(voss_net(3, 3, n_positions=4))               # Table 1 row 18b: the first run stops by gtol
    fit = vr.fit_voss_net(T.V, T.grid_shape)
    assert fit.alternatives == () and 0 < fit.evaluations < 4000
    capped = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=2)     # stops at the cap: both run
    assert len(capped.alternatives) == 1 and capped.evaluations == 4
    assert capped.distance <= capped.alternatives[0].distance


@pytest.mark.parametrize("scalings", [(1.0, "jac"), ("jac", 1.0)])
def test_voss_fit_second_run_reuses_the_first_jacobian_bit_for_bit(monkeypatch, scalings):
    """The second run's first Jacobian comes from the first run (same start); a run gives the same net
    whether it runs first or second (the cached Jacobian keeps its memory order)."""
    T = _target(voss_net(4, 4, seed=1, n_positions=4))
    monkeypatch.setattr(vr, "STATIONARY_STATUS", ())
    monkeypatch.setattr(vr, "FIT_SCALINGS", scalings)
    both = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=6)
    monkeypatch.setattr(vr, "FIT_SCALINGS", scalings[1:])
    alone = vr.fit_voss_net(T.V, T.grid_shape, max_evaluations=6)
    runs = (both,) + tuple(both.alternatives)
    assert any(np.array_equal(r.positions, alone.positions) for r in runs)
