"""The flex route's cheaper steps (notes/close8.md) against the code before them.

- the closure start's Gauss-Newton takes the SVD of the rows and columns that can be non-zero only,
  with the isogonal rows' derivatives analytic (numeric.closure._step_basis, ``_ACTIVE_ROWS``): the
  Jacobian equals the complex step to rounding, the kept singular values and the min-norm step agree
  with the whole SVD's, and every sign pattern of Table 1's 17a and 22 gets the same decision, the
  accepted meshes equal to the problem's rounding (its Jacobian's condition 1e9 .. 1e10);
- the free-base start derivatives of equal copies are solved once: the same bits;
- face_pair_list remembers its pairs: the same pairs, a fresh array each call;
- the handle continuation's corrector steps through the sparse normal equations: the same steps and
  corrector iterations as with the dense SVD, the positions the same up to a rigid motion each.
"""
from __future__ import annotations

import itertools
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from numeric import closure as C

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

PATTERNS = [tuple(p) for p in itertools.product((1.0, -1.0), repeat=4)]


def _table1_3x3(row):
    from flex_table1 import starts
    m = starts()[row][1][0]
    return m.V, m.F


def _scaled(X):
    X = np.asarray(X, dtype=np.float64)
    return X / float(np.linalg.norm(X.max(0) - X.min(0)))


def _meshes_on_the_way(row):
    """(Xs, r, options, closing) at the first iterations of both stages of a few patterns of ``row``:
    the given mesh, and the projection's end where the closing stage starts."""
    X, F = _table1_3x3(row)
    Xs = _scaled(X)
    out = []
    for signs in PATTERNS[:6]:
        o = C._start_options(C.ClosureOptions(), signs, "truncate")
        for closing, M in ((False, Xs), (True, C._solve_rows(Xs, F, o, closing=False)[0])):
            r = C._isogonal_residuals(M[None], F, o, closing)[0]
            if np.all(np.isfinite(r)):
                out.append((M, r, o, closing))
    return out, F


def test_isogonal_jacobian_is_the_complex_step():
    X, F = _table1_3x3("17a")
    rng = np.random.default_rng(8)
    for k in range(4):
        Xs = _scaled(X) + (0.02 * k) * rng.normal(size=X.shape)
        signs = PATTERNS[3 * k]
        E = np.eye(48).reshape(48, 16, 3) * (1j * C._COMPLEX_STEP)
        cs = (C.isogonal_rows(Xs[None] + E, signs).imag / C._COMPLEX_STEP).T          # (8, 48)
        an = C._isogonal_jacobian(Xs, signs).reshape(8, 48)
        assert np.abs(an - cs).max() <= 1e-13 * np.abs(cs).max()
        assert not np.any(an.reshape(8, 16, 3)[:, [0, 3, 12, 15]])                    # the corners enter no row


@pytest.mark.parametrize("row", ["17a", "22"])
def test_step_basis_of_the_active_rows(row, monkeypatch):
    cases, F = _meshes_on_the_way(row)
    fast = 0
    for Xs, r, o, closing in cases:
        act = C._active_jacobian(Xs, r, F, o, closing)
        J = C._rows_jacobian(Xs, r, F, o, closing)
        if act is None:
            continue
        fast += 1
        rows, Ja = act
        Jf = np.zeros_like(J)
        Jf[np.ix_(rows, C._CHAIN_COORDS)] = Ja
        assert np.abs(Jf - J).max() <= 1e-13 * np.abs(J).max()                        # nothing else is non-zero
        monkeypatch.setattr(C, "_ACTIVE_ROWS", False)
        sv0, V0, b0 = C._step_basis(Xs, r, F, o, closing)
        monkeypatch.setattr(C, "_ACTIVE_ROWS", True)
        sv1, V1, b1 = C._step_basis(Xs, r, F, o, closing)
        kept = sv0 > o.rank_rtol * sv0[0]
        assert np.abs(sv1[:kept.sum()] - sv0[kept]).max() <= 1e-12 * sv0[0]           # the whole SVD's noise floor
        s0 = C._TrialSteps(Xs.shape, o, sv0, V0, b0).first()[0]
        s1 = C._TrialSteps(Xs.shape, o, sv1, V1, b1).first()[0]
        assert np.abs(s1 - s0).max() <= 1e-6 * np.abs(s0).max()
    assert fast >= len(cases) // 2


@pytest.mark.parametrize("row", ["17a", "22"])
def test_active_rows_give_the_same_decisions(row, monkeypatch):
    """Every sign pattern (truncated steps) decided as by the whole SVD (the previous code), the accepted
    meshes equal to 1e-6 of their size (measured on the 990 starts of notes/close8.md: <= 6e-8 on every
    first candidate; the Gauss-Newton's Jacobian has condition 1e9 .. 1e10)."""
    X, F = _table1_3x3(row)
    got = {}
    for flag in (False, True):
        monkeypatch.setattr(C, "_ACTIVE_ROWS", flag)
        got[flag] = [C.isogonal_start(X, F, (4, 4), signs, "truncate") for signs in PATTERNS]
    accepted = 0
    for a, b in zip(got[False], got[True]):
        assert (a is None) == (b is None)
        if a is not None:
            accepted += 1
            assert np.abs(a.positions - b.positions).max() <= 1e-6 * np.abs(a.positions).max()
            assert a.gap <= 1e-12 and b.gap <= 1e-12 and a.step == b.step
    assert accepted >= 1


def test_initial_derivatives_of_copies_same_bits():
    from numeric.scenarios import _distinct_meshes, initial_derivatives, mesh_scale
    from numeric.starts import cylinder_moebius_grid
    M = cylinder_moebius_grid(4, 4)
    X = M.V / mesh_scale(M.V, M.F)
    Y = X + 1e-3 * np.random.default_rng(1).normal(size=X.shape)
    batch = np.stack([X, Y, X, X, Y])
    U, inv = _distinct_meshes(batch)
    assert U.shape[0] == 2 and np.array_equal(U[inv], batch)
    D1, D2 = initial_derivatives(batch, M.F, 2)
    one = [initial_derivatives(Z, M.F, 2) for Z in (X, Y)]
    for k, j in enumerate(inv):
        assert np.array_equal(D1[k], one[j][0]) and np.array_equal(D2[k], one[j][1])


def test_face_pair_list_remembered():
    from numeric.face_geometry import face_pairs
    from numeric.metrics import face_pair_list
    from numeric.starts import random_skew_grid
    F = random_skew_grid(3, 4, seed=0).F
    pairs, _ = face_pairs(F)
    want = np.unique(np.sort(pairs, axis=1), axis=0)
    a = face_pair_list(F)
    assert np.array_equal(a, want)
    a[:] = -1                                               # a caller's change does not reach the memo
    assert np.array_equal(face_pair_list(np.array(F)), want)


def _aligned(P, Q):
    """``P`` (nV, 3) moved rigidly onto ``Q`` (Kabsch)."""
    pc, qc = P.mean(0), Q.mean(0)
    U, _, Vt = np.linalg.svd((P - pc).T @ (Q - qc))
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    return (P - pc) @ (Vt.T @ np.diag([1.0, 1.0, d]) @ U.T).T + qc


@pytest.mark.parametrize("name", ["t_net", "voss_net"])
def test_corrector_normal_steps_as_the_svd(name):
    from numeric.catalog import registry
    from numeric.continuation import ContinuationOptions, handle_continuation
    from numeric.flexion import default_handle, handle_distances
    s = registry.get(name, seed=3)
    V, F = np.asarray(s.positions[0], dtype=np.float64), s.faces
    i, j = default_handle(F, V)
    dist, _ = handle_distances(float(np.linalg.norm(V[i] - V[j])), 6, 0.05)
    base = ContinuationOptions()
    assert base.corrector.step == "normal"
    svd = replace(base, corrector=replace(base.corrector, step="svd"))
    a = handle_continuation(V, F, (i, j), dist, options=svd)
    b = handle_continuation(V, F, (i, j), dist, options=base)
    assert a.complete and b.complete
    assert (a.steps, a.rejected, a.corrector_iterations) == (b.steps, b.rejected, b.corrector_iterations)
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    assert np.array_equal(a.positions[a.reference], b.positions[b.reference])        # M_0 held
    for P, Q in zip(b.positions, a.positions):
        assert np.abs(_aligned(P, Q) - Q).max() <= 1e-12 * diag
