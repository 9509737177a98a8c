"""veval10: the Voss fit's residual and Jacobian evaluations made cheaper with the same bits.

The current numeric.angle_mesh / numeric.catalog.voss / numeric.rigid_motion / numeric.voss_refine /
numeric.trust_region functions against verbatim copies of main a340f28's (tests/voss_eval_reference10.py):
``np.array_equal`` and the bytes (so signed zeros too) on Table 1 rows 16b / 23r's Voss targets at parameter
vectors their fits evaluated (tests/data/veval10_voss_targets.npz: the first, middle and last Jacobians and the
ones where the edge barrier is active), on catalogue Voss nets at random parameters, near the edge cut, on
grids with one interior row or column, on nets that do not close (the same MeshError); then whole fits with
the old evaluation functions installed in numeric.voss_refine against the current ones (every returned array
byte for byte).
"""
from __future__ import annotations

import os
import sys

import numpy as np
import pytest

import numeric.voss_refine as vr
from numeric import angle_mesh as am
from numeric import rigid_motion as rm
from numeric import trust_region as tr
from numeric.catalog import voss as cv
from numeric.catalog import voss_net
from numeric.errors import MeshError
from numeric.mesh import grid_faces

sys.path.insert(0, os.path.dirname(__file__))
import voss_eval_reference10 as ref  # noqa: E402

DATA = np.load(os.path.join(os.path.dirname(__file__), "data", "veval10_voss_targets.npz"))
TARGETS = ("16b_r2", "23r_r2", "23r_r1")


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b) and a.tobytes() == b.tobytes()


def _target(name):
    gs = tuple(int(v) for v in DATA[name + "_grid"])
    return DATA[name + "_target"], gs, tuple(int(v) for v in DATA[name + "_cut"])


def _net_data(z, cut, gs):
    m, n = gs
    ar, ac, xx, yy, L = vr._unpack(np.asarray(z, dtype=np.float64), cut)
    rf, cf = vr._folds(xx, yy, m, n, 0.0)
    return (ar, ac, xx, yy), rf[0], cf[0], L


def _catalog_cases():
    """(z, cut, grid) of catalogue Voss nets at their measured data and at random parameters near it."""
    rng = np.random.default_rng(10)
    sr, sc = vr._calibrated_signs()
    out = []
    for rows, cols, seed in ((3, 3, 1), (4, 7, 2), (7, 5, 3), (2, 6, 4), (6, 2, 5), (8, 8, 6)):
        s = voss_net(rows, cols, seed=seed, n_positions=3)
        m, n = s.grid_shape
        G = s.positions[1].reshape(m, n, 3)
        ar, ac, x, y, L = vr._measured(G, sr, sc)
        z = np.concatenate([ar, ac[1:], x, y] + [np.log(L[k]) for k in vr._LENGTH_KEYS])
        cut = tuple(int(v) for v in np.cumsum([len(ar), len(ac) - 1, len(x), len(y)]
                                               + [len(L[k]) for k in vr._LENGTH_KEYS])[:-1])
        out.append((z, cut, (m, n)))
        for scale in (1e-3, 3e-2):
            out.append((z + scale * rng.normal(size=z.size), cut, (m, n)))
    return out


def _table_cases():
    for name in TARGETS:
        _, gs, cut = _target(name)
        for z in np.concatenate([DATA[name + "_z"], DATA[name + "_zres"]]):
            yield z, cut, gs


def _all_cases():
    return list(_table_cases()) + _catalog_cases()


def _march(mod_sectors, mod_mesh, z, cut, gs):
    d, rf, cf, L = _net_data(z, cut, gs)
    S = mod_sectors(*d)
    try:
        res = mod_mesh(S, rf, cf, **L)
    except MeshError as e:
        return S, str(e)
    return S, res


def test_residual_march_same_bits():
    """voss_sectors and planar_mesh_from_angles (the residual's net): sectors, positions, the three closure measures."""
    n = 0
    for z, cut, gs in _all_cases():
        S1, r1 = _march(cv.voss_sectors, am.planar_mesh_from_angles, z, cut, gs)
        S0, r0 = _march(ref.voss_sectors, ref.planar_mesh_from_angles, z, cut, gs)
        assert _same(S1, S0)
        if isinstance(r0, str):
            assert r1 == r0
            continue
        n += 1
        assert _same(r1.positions, r0.positions)
        assert (r1.vertex_closure, r1.frame_closure, r1.ray_gap) == (r0.vertex_closure, r0.frame_closure, r0.ray_gap)
    assert n >= 20


def test_residual_march_errors_and_edge_cases():
    """A net that does not close (the same MeshError text), non-finite folds (the old path), and batched / complex
    input and one-row / one-column grids to voss_sectors (one interior row or column of planar_mesh_from_angles:
    the catalogue nets 2 x 6 and 6 x 2 of :func:`_catalog_cases`)."""
    z, cut, gs = _catalog_cases()[3]
    bad = np.array(z)
    bad[cut[1]:cut[2]] *= 25.0                     # steep row folds: a face does not close
    for zz in (bad,):
        S1, r1 = _march(cv.voss_sectors, am.planar_mesh_from_angles, zz, cut, gs)
        S0, r0 = _march(ref.voss_sectors, ref.planar_mesh_from_angles, zz, cut, gs)
        assert _same(S1, S0)
        assert isinstance(r0, str) and r1 == r0
    d, rf, cf, L = _net_data(z, cut, gs)
    S = cv.voss_sectors(*d)
    rf = np.array(rf)
    rf[0, 1] = np.nan
    a, b = am.planar_mesh_from_angles(S, rf, cf, **L), ref.planar_mesh_from_angles(S, rf, cf, **L)
    assert np.array_equal(a.positions, b.positions, equal_nan=True)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-0.4, 0.4, (2, 5)), rng.uniform(-0.4, 0.4, (2, 7))
    ar, ac = rng.uniform(1.2, 1.9, (2, 7)), rng.uniform(1.2, 1.9, (2, 5))
    assert _same(cv.voss_sectors(ar, ac, x, y), ref.voss_sectors(ar, ac, x, y))
    h = 1j * 1e-30 * rng.normal(size=x.shape)
    assert _same(cv.voss_sectors(ar[0], ac[0], x[0] + h[0], y[0]), ref.voss_sectors(ar[0], ac[0], x[0] + h[0], y[0]))
    for I, J in ((1, 6), (6, 1), (1, 1), (2, 2)):
        args = rng.uniform(1.2, 1.9, J), rng.uniform(1.2, 1.9, I), rng.uniform(-0.4, 0.4, I), rng.uniform(-0.4, 0.4, J)
        assert _same(cv.voss_sectors(*args), ref.voss_sectors(*args))


def test_positions_jacobian_same_bits():
    """The tangent Jacobian (with and without the residual's sectors passed) and voss_sectors_tangents."""
    for z, cut, gs in _all_cases():
        d, _, _, _ = _net_data(z, cut, gs)
        S = cv.voss_sectors(*d)
        try:
            P0 = ref.positions_jacobian(z, cut, gs, method="tangent")
        except MeshError as e:
            with pytest.raises(MeshError, match=str(e).split("(")[0]):
                vr.positions_jacobian(z, cut, gs, method="tangent")
            continue
        assert _same(vr.positions_jacobian(z, cut, gs, method="tangent"), P0)
        assert _same(vr._net_sectors(z, cut), S) and vr._net_sectors(z, cut) is vr._net_sectors(z, cut)
        assert _same(cv.voss_sectors_tangents(*d, *_directions(z, cut), sectors=S)[1],
                     ref.voss_sectors_tangents(*d, *_directions(z, cut))[1])


def _directions(z, cut):
    na = int(cut[3])
    dar, dac, dx, dy = np.split(np.eye(na), cut[:3], axis=1)
    return dar, np.concatenate([dar[:, :1], dac], axis=1), dx, dy


def _kabsch_cases():
    rng = np.random.default_rng(7)
    for k, nV in ((1, 4), (2, 9), (5, 30), (347, 585), (3, 2)):
        A = rng.normal(size=(nV, 3))
        B = A @ np.linalg.qr(rng.normal(size=(3, 3)))[0].T + 0.05 * rng.normal(size=(nV, 3))
        dA = rng.normal(size=(k, nV, 3))
        dA[:, : nV // 2] = 0.0                  # sparse directions, as the Voss Jacobian's (70 % zeros)
        yield A, dA, B


def test_kabsch_derivative_same_bits():
    """aligned_onto_derivative (the vertex mean by the transposed reduction, the last sum in place), and on the
    Table 1 targets' Jacobians."""
    for A, dA, B in _kabsch_cases():
        assert _same(rm.aligned_onto_derivative(A, dA, B), ref.aligned_onto_derivative(A, dA, B))
        assert _same(rm._vertex_mean(dA), dA.mean(axis=1, keepdims=True))
    for name in ("16b_r2", "23r_r2"):
        T, gs, cut = _target(name)
        z = DATA[name + "_z"][1]
        d, rf, cf, L = _net_data(z, cut, gs)
        X = am.planar_mesh_from_angles(cv.voss_sectors(*d), rf, cf, **L).positions
        P = vr.positions_jacobian(z, cut, gs)
        assert _same(rm.aligned_onto_derivative(X, P, T), ref.aligned_onto_derivative(X, P, T))


def test_barrier_jacobian_near_the_cut():
    """The barrier's rows written into a given array (the Jacobian's) equal the old ones, on the targets' barrier-
    active points and on a catalogue net with one row-1 edge shrunk to just above the hard cut."""
    for name in ("16b_r2", "23r_r2"):
        T, (m, n), cut = _target(name)
        e_min = float(vr._edges(T, grid_faces(m, n)).min())
        E, e_b, e_c = vr._grid_edges(m, n), vr.BARRIER_FRACTION * e_min, vr.MIN_EDGE_FRACTION * e_min
        active = 0
        for z in DATA[name + "_z"]:
            d, rf, cf, L = _net_data(z, cut, (m, n))
            X = am.planar_mesh_from_angles(cv.voss_sectors(*d), rf, cf, **L).positions
            P = vr.positions_jacobian(z, cut, (m, n))
            out = np.full((E.shape[0], P.shape[0]), np.nan)
            vr._barrier_jacobian(X, P, E, e_b, e_c, out=out)
            old = ref._barrier_jacobian(X, P, E, e_b, e_c)
            assert _same(out, old) and _same(vr._barrier_jacobian(X, P, E, e_b, e_c), old)
            active += int(np.any(old))
        assert active >= 1
    z, cut, (m, n) = _catalog_cases()[15]          # voss_net(8, 8): shrink row-1 edge 3 towards the cut
    d, rf, cf, L = _net_data(z, cut, (m, n))
    X0 = am.planar_mesh_from_angles(cv.voss_sectors(*d), rf, cf, **L).positions
    e_min = float(vr._edges(X0, grid_faces(m, n)).min())
    zz = np.array(z)
    zz[cut[3] + 3] += np.log(0.12 * e_min / L["row_lengths"][3])
    d, rf, cf, L = _net_data(zz, cut, (m, n))
    X = am.planar_mesh_from_angles(cv.voss_sectors(*d), rf, cf, **L).positions
    E = vr._grid_edges(m, n)
    P = vr.positions_jacobian(zz, cut, (m, n))
    assert _same(P, ref.positions_jacobian(zz, cut, (m, n)))
    e_b, e_c = vr.BARRIER_FRACTION * e_min, vr.MIN_EDGE_FRACTION * e_min
    old = ref._barrier_jacobian(X, P, E, e_b, e_c)
    assert np.any(old)
    assert _same(vr._barrier_jacobian(X, P, E, e_b, e_c, out=np.ones_like(old)), old)


def test_trust_region_same_bits():
    """trust_region_lsq (x_scale 1: the products by 1 skipped; the normal matrix kept over rejected steps) on a
    small nonlinear problem with rejected steps, both scalings."""
    t = np.linspace(0.0, 3.0, 40)
    y = 2.0 * np.exp(-1.3 * t) + 0.5 * np.sin(3.0 * t)

    def fun(p):
        return p[0] * np.exp(-p[1] * t) + p[2] * np.sin(p[3] * t) - y

    def jac(p):
        return np.stack([np.exp(-p[1] * t), -p[0] * t * np.exp(-p[1] * t), np.sin(p[3] * t),
                         p[2] * t * np.cos(p[3] * t)], axis=1)

    with np.errstate(over="ignore", invalid="ignore"):     # far trial steps overflow exp: not finite, rejected
        _trust_region_runs(fun, jac)


def _trust_region_runs(fun, jac):
    rejected = 0
    for x0 in ((1.0, 0.5, 1.0, 2.0), (4.0, 3.0, -1.0, 5.0), (10.0, 0.01, 3.0, 0.5), (0.1, 8.0, 5.0, 9.0)):
        for scale in (1.0, "jac", np.array([1.0, 2.0, 1.0, 1.0])):
            a = tr.trust_region_lsq(fun, jac, np.array(x0), x_scale=scale, max_nfev=60)
            b = ref.trust_region_lsq(fun, jac, np.array(x0), x_scale=scale, max_nfev=60)
            assert _same(a.x, b.x) and (a.cost, a.nfev, a.njev, a.status, a.optimality, a.svd_iterations) == \
                (b.cost, b.nfev, b.njev, b.status, b.optimality, b.svd_iterations)
            rejected += a.nfev > a.njev
    assert rejected >= 2                          # runs with rejected steps (the kept normal matrix)


def _old_evaluations(monkeypatch):
    """numeric.voss_refine with the old evaluation functions installed (adapters for the new keywords)."""
    def bj(X, P, E, e_b, e_c, out=None):
        J = ref._barrier_jacobian(X, P, E, e_b, e_c)
        if out is None:
            return J
        out[...] = J
        return out

    def vst(*args, sectors=None):
        return ref.voss_sectors_tangents(*args)
    for name, f in (("planar_mesh_from_angles", ref.planar_mesh_from_angles), ("voss_sectors", ref.voss_sectors),
                    ("voss_sectors_tangents", vst), ("positions_jacobian", ref.positions_jacobian),
                    ("aligned_onto_derivative", ref.aligned_onto_derivative), ("_barrier_jacobian", bj),
                    ("trust_region_lsq", ref.trust_region_lsq)):
        monkeypatch.setattr(vr, name, f)


def _fit_record(fit):
    fits = (fit,) + tuple(fit.alternatives)
    return ([f.positions.tobytes() for f in fits], [(f.distance, f.rms, f.evaluations, f.status) for f in fits],
            [np.concatenate([f.al_row, f.al_col, f.x, f.y]).tobytes() for f in fits])


def _compare_fit(monkeypatch, target, gs, **kw):
    fit = vr.fit_voss_net(target, gs, **kw)
    with monkeypatch.context() as mp:
        _old_evaluations(mp)
        old = _fit_record(vr.fit_voss_net(target, gs, **kw))
    assert _fit_record(fit) == old
    return fit


def test_whole_fit_same_small(monkeypatch):
    """A whole fit, old evaluation functions against new: a catalogue net's Catmull-Clark refinement (7 x 9
    vertices, with a reference: the nearest-evaluated alternative)."""
    from numeric.catalog import perturb
    from numeric.subdivision import catmull_clark
    s = perturb(voss_net(3, 4, seed=5, n_positions=3), 0.02, seed=1)
    sub = catmull_clark(np.asarray(s.faces), s.positions.shape[1], grid_shape=s.grid_shape)
    X = np.asarray(sub.S @ s.positions[1])
    fit = _compare_fit(monkeypatch, X, sub.grid_shape, reference=X + 1e-3)
    assert fit.evaluations >= 5


@pytest.mark.slow
def test_whole_fit_same_table1(monkeypatch):
    """The same on Table 1 row 23r's first round (11 x 11, capped at 60 evaluations per run: both scalings run)
    and rows 16b's and 23r's second rounds (9 x 65 and 21 x 21 vertices, with their route's reference CC^r(M_0))."""
    for name in ("23r_r1", "16b_r2", "23r_r2"):
        T, gs, _ = _target(name)
        ref_ = {"reference": DATA[name + "_reference"]} if name + "_reference" in DATA.files else {}
        _compare_fit(monkeypatch, T, gs, max_evaluations=int(DATA[name + "_cap"]), **ref_)
