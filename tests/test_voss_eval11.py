"""voss11: the Voss fit's tangent Jacobian (numeric.angle_mesh._glue_tangents, _place_tangents, _skew_march) a
component at a time, with the same bits.

The current functions against verbatim copies of main bbcd02e's (tests/voss_eval_reference11.py): ``np.array_equal``
and the bytes (so signed zeros too) of every value and tangent on Table 1 rows 16b / 23r's Voss targets at parameter
vectors their fits evaluated (tests/data/veval10_voss_targets.npz), on catalogue Voss nets at their measured data
and at random parameters (grids with one interior row or column among them), on random forcing terms with exact
zeros of both signs, and a net whose ray parameter is not positive (the same MeshError).
"""
from __future__ import annotations

import os
import sys

import numpy as np
import pytest

import numeric.voss_refine as vr
from numeric import angle_mesh as am
from numeric.catalog import voss as cv
from numeric.errors import MeshError

sys.path.insert(0, os.path.dirname(__file__))
import voss_eval_reference11 as ref  # noqa: E402
from test_voss_eval10 import _all_cases, _directions, _net_data, _same  # noqa: E402


def _tangent_inputs(z, cut, gs):
    """The arguments of planar_mesh_tangents at z, as numeric.voss_refine.positions_jacobian builds them."""
    m, n = gs
    d, rf, cf, L = _net_data(z, cut, gs)
    S, dS = cv.voss_sectors_tangents(*d, *_directions(z, cut))
    _, _, x, y = d
    dar, dac, dx, dy = _directions(z, cut)
    g = 2 / (1 + x * x), 2 / (1 + y * y)
    drf = np.repeat((dx * g[0])[:, :, None], n - 1, axis=2)
    dcf = np.repeat((dy * g[1])[:, None, :], m - 1, axis=1)
    lengths = [L[k] for k in vr._LENGTH_KEYS]
    sizes = [v.size for v in lengths]
    dL = np.split(np.diag(np.concatenate(lengths)), np.cumsum(sizes)[:-1], axis=1)
    return S, rf, cf, lengths, dS, drf, dcf, dL


@pytest.mark.parametrize("component_min", [None, 0, 10 ** 9])
def test_tangents_same_bits(monkeypatch, component_min):
    """_glue_tangents' values and tangents, _place_tangents' and planar_mesh_tangents' output, byte for byte; with
    the column march a component at a time on every grid (0), on none (10 ** 9) and as chosen (None)."""
    if component_min is not None:
        monkeypatch.setattr(am, "COMPONENT_MARCH_MIN", component_min)
    checked, cases = 0, _all_cases()
    for z, cut, gs in (cases if component_min is None else cases[::3]):
        S, rf, cf, lengths, dS, drf, dcf, dL = _tangent_inputs(z, cut, gs)
        glue_args = (S, rf[:, 1:], cf[1:, :], dS, drf[:, :, 1:], dcf[:, 1:, :])
        new, old = am._glue_tangents(*glue_args), ref._glue_tangents(*glue_args)
        for a, b in zip(new[0] + new[1], old[0] + old[1]):
            assert _same(a, b)
        try:
            P0 = ref.planar_mesh_tangents(S, rf, cf, lengths, dS, drf, dcf, dL)
        except MeshError as e:
            with pytest.raises(MeshError, match=str(e).split("(")[0]):
                am.planar_mesh_tangents(S, rf, cf, lengths, dS, drf, dcf, dL)
            continue
        assert _same(am.planar_mesh_tangents(S, rf, cf, lengths, dS, drf, dcf, dL), P0)
        assert _same(am._place_tangents(old[0], old[1], lengths, dL, *gs),
                     ref._place_tangents(old[0], old[1], lengths, dL, *gs))
        checked += 1
    assert checked >= (20 if component_min is None else 7)


def test_forcing_same_bits_with_signed_zeros():
    """_forcing against ``_mm(MD, x) + _mm(MR, y)``: random values with exact +0 and -0 entries and whole zero
    directions (the Jacobian's directions that do not reach a face), written into a strided view."""
    rng = np.random.default_rng(11)
    for K, I, J in ((1, 1, 1), (5, 2, 7), (40, 6, 3), (13, 8, 9)):
        MD, MR = rng.normal(size=(I, J, 3, 3)), rng.normal(size=(I, J, 3, 3))
        x, y = rng.normal(size=(K, I, J, 3)), rng.normal(size=(K, I, J, 3))
        for a in (MD, MR, x, y):
            a[rng.random(a.shape) < 0.2] = 0.0
            a[rng.random(a.shape) < 0.2] = -0.0
        x[: K // 2] = 0.0
        y[: K // 3] = -0.0
        want = am._mm(MD, x) + am._mm(MR, y)
        _, FX = am._skewed((K,), I + 1, J + 1)
        am._forcing(MD, x, MR, y, FX[:, 1:, 1:])
        assert _same(np.array(FX[:, 1:, 1:]), want)
        assert not np.any(FX[:, 0, :]) and not np.any(FX[:, :, 0])


def test_skew_march_same_bits():
    """_skew_march in place (its sums written straight into the anti-diagonal) against the old copy, with and
    without a forcing term."""
    rng = np.random.default_rng(12)
    for K, I, J in ((1, 2, 2), (3, 6, 4), (7, 3, 9)):
        Ma, Ma_grid = am._skewed((), I, J, (3, 3))
        Ma_grid[1:, 1:] = rng.normal(size=(I - 1, J - 1, 3, 3))
        Y0, X0 = am._skewed((K,), I, J)
        X0[:, 0, :], X0[:, :, 0] = rng.normal(size=(K, J, 3)), rng.normal(size=(K, I, 3))
        F, FX = am._skewed((K,), I, J)
        FX[:, 1:, 1:] = rng.normal(size=(K, I - 1, J - 1, 3))
        for forcing in (None, F):
            a, b = Y0.copy(), Y0.copy()
            am._skew_march(a, Ma, forcing, I, J)
            ref._skew_march(b, Ma, forcing, I, J)
            assert _same(a, b) and not _same(a, Y0)
