"""Checkerboard second fundamental form (paper 3.2.1, (22)-(25)) against the smooth one."""
import numpy as np
import pytest
import scipy.linalg

from numeric import grid_faces
from numeric.remesh import checkerboard_second_form, cylinder_bending_pair, face_neighbours

_FD = 1e-3  # step of the 4th-order central differences of the smooth surfaces
_REF_TOL = 1e-9  # accuracy of that finite-difference reference (measured: ~1e-10 on the cylinder)


def sphere(a, b):  # radius 1.3, latitude a, longitude b
    R = 1.3
    return np.stack([R * np.cos(a) * np.cos(b), R * np.cos(a) * np.sin(b), R * np.sin(a)], axis=-1)


def cylinder(a, b):  # radius 0.9, axis z
    return np.stack([0.9 * np.cos(a), 0.9 * np.sin(a), b], axis=-1)


def saddle(a, b):  # K < 0 on the sampled range (z_aa z_bb - z_ab^2 = -(1 + 0.4 b) - 0.16 a^2)
    return np.stack([a, b, 0.5 * (a * a - b * b) + 0.2 * a * a * b], axis=-1)


SURFACES = {"sphere": (sphere, 1), "cylinder": (cylinder, 0), "saddle": (saddle, -1)}
_RANGE = (-0.4, 0.4)
_ANGLE = 0.5  # grid turned against the principal directions ...
_SHEAR = 0.6  # ... and sheared, so that b1, b2 are far from conjugate (on the sphere too)


def _sample(fun, n):
    g = np.linspace(*_RANGE, n)
    a, b = np.meshgrid(g, g, indexing="ij")
    a = a + _SHEAR * b
    c, s = np.cos(_ANGLE), np.sin(_ANGLE)
    a, b = c * a - s * b, s * a + c * b
    return fun(a, b).reshape(-1, 3), np.stack([a.ravel(), b.ravel()], axis=1), grid_faces(n, n)


def _derivatives(fun, a, b):
    h = _FD
    w1 = np.array([1, -8, 0, 8, -1]) / (12 * h)
    w2 = np.array([-1, 16, -30, 16, -1]) / (12 * h * h)
    k = np.arange(-2, 3)
    xa = sum(w * fun(a + i * h, b) for w, i in zip(w1, k))
    xb = sum(w * fun(a, b + i * h) for w, i in zip(w1, k))
    xaa = sum(w * fun(a + i * h, b) for w, i in zip(w2, k))
    xbb = sum(w * fun(a, b + i * h) for w, i in zip(w2, k))
    xab = sum(wi * wj * fun(a + i * h, b + j * h) for wi, i in zip(w1, k) for wj, j in zip(w1, k))
    return xa, xb, xaa, xab, xbb


def _smooth_in_face_basis(fun, params, F, form):
    """Smooth II (Weingarten sign irrelevant) and principal directions, in each face's basis (22)."""
    c = params[F].mean(axis=1)
    xa, xb, xaa, xab, xbb = _derivatives(fun, c[:, 0], c[:, 1])
    n = np.cross(xa, xb)
    n /= np.linalg.norm(n, axis=1)[:, None]
    J = np.stack([xa, xb], axis=2)  # (nF, 3, 2)
    II = np.stack([np.einsum("fi,fi->f", x, n) for x in (xaa, xab, xab, xbb)], axis=1).reshape(-1, 2, 2)
    I = np.einsum("fki,fkj->fij", J, J)
    C = np.stack([np.linalg.pinv(J[f]) @ form.basis[f].T for f in range(F.shape[0])])  # (nF, 2, 2)
    II_b = np.einsum("fki,fkl,flj->fij", C, II, C)
    prin = []
    for f in range(F.shape[0]):
        _, W = scipy.linalg.eigh(II[f], I[f])
        prin.append(np.linalg.solve(C[f], W))  # columns: principal directions in b coordinates
    return II_b, np.stack(prin)


def _interior(form):
    return ~form.one_sided.any(axis=1)


def _form_angle_error(name, n):
    fun, _ = SURFACES[name]
    V, params, F = _sample(fun, n)
    form = checkerboard_second_form(V, F)
    II_b, _ = _smooth_in_face_basis(fun, params, F, form)
    inner = _interior(form)
    x = form.Lambda[inner].reshape(-1, 4)
    y = II_b[inner].reshape(-1, 4)
    cos = np.abs(np.einsum("fi,fi->f", x, y)) / (np.linalg.norm(x, axis=1) * np.linalg.norm(y, axis=1))
    return float(np.max(1 - cos))


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_lambda_is_the_smooth_form_up_to_scale(name):
    err = [_form_angle_error(name, n) for n in (9, 17, 33)]
    assert err[-1] < 1e-4, err
    # converges under refinement (second order: /4 per halving), unless exact to rounding already
    assert max(err) < _REF_TOL or (err[1] < err[0] / 3 and err[2] < err[1] / 3), err


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_principal_directions_are_conjugate(name):
    fun, _ = SURFACES[name]
    worst = []
    for n in (9, 17, 33):
        V, params, F = _sample(fun, n)
        form = checkerboard_second_form(V, F)
        _, P = _smooth_in_face_basis(fun, params, F, form)
        p1, p2 = P[:, :, 0], P[:, :, 1]
        val = np.abs(form.evaluate(p1, p2)) / (np.linalg.norm(form.Lambda.reshape(-1, 4), axis=1)
                                               * np.linalg.norm(p1, axis=1) * np.linalg.norm(p2, axis=1))
        worst.append(float(val[_interior(form)].max()))
    assert worst[-1] < 1e-3 and (max(worst) < _REF_TOL or worst[2] < worst[0] / 10), worst


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_det_sign_matches_gaussian_curvature(name):
    fun, sign = SURFACES[name]
    V, params, F = _sample(fun, 17)
    form = checkerboard_second_form(V, F)
    det = np.linalg.det(form.Lambda)
    rel = det / np.sum(form.Lambda.reshape(-1, 4) ** 2, axis=1)
    if sign == 0:
        assert np.max(np.abs(rel)) < 1e-12  # r1 and r2 both lie along the rulings
    else:
        assert np.all(np.sign(det) == sign) and np.min(sign * rel) > 1e-3


def test_lambda_annihilates_r_as_in_25():
    V, _, F = _sample(saddle, 9)
    form = checkerboard_second_form(V, F)
    e = np.eye(2)
    for k, r in ((0, form.alpha), (1, form.beta)):
        val = form.evaluate(np.broadcast_to(e[k], r.shape), r)
        assert np.max(np.abs(val)) < 1e-12 * np.max(np.abs(form.Lambda))


def test_grid_on_the_rulings_is_flagged_degenerate():
    p = cylinder_bending_pair(6, 6, grid_angle=0.0)
    assert checkerboard_second_form(p.V1, p.F).degenerate.all()  # r2 = 0 along the rulings
    assert checkerboard_second_form(p.V0, p.F).degenerate.all()  # the plane: no form at all


def test_face_neighbours_of_a_grid():
    F = grid_faces(3, 4)  # faces (i, j) at i*3 + j, 2 x 3 faces
    nb = face_neighbours(F, 12)
    # face 1 = (0, 1): f1 across v1v2 is (0, 2), f-1 is (0, 0), f2 across v2v3 is (1, 1), f-2 none
    assert nb[1].tolist() == [2, 0, 4, -1]
    assert nb[5].tolist() == [-1, 4, -1, 2]


def test_near_conjugate_grid_is_measured():
    """(25) collapses on a conjugate grid: the sphere's orthogonal grid has tiny grid_conjugacy."""
    g = np.linspace(-0.4, 0.4, 9)
    a, b = np.meshgrid(g, g, indexing="ij")
    form = checkerboard_second_form(sphere(a, b).reshape(-1, 3), grid_faces(9, 9))
    V, _, F = _sample(sphere, 9)
    sheared = checkerboard_second_form(V, F)
    assert np.median(form.grid_conjugacy) < 0.05 < 0.3 < np.min(sheared.grid_conjugacy)
