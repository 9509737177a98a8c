"""The closure start's batched evaluation (numeric.closure, notes/close7.md): the same numbers, bit for bit.

- ``_trace(..., each=True)`` traces every mesh of a batch as if alone (its own corrector iterations,
  its own ``stop_above``): the entries of one-mesh traces, bit for bit, also with a step pair per mesh
  and chains that end;
- ``_isogonal_starts`` (the isogonal starts of :func:`flexible_candidates`, their traces deferred and
  batched) gives what :func:`isogonal_start` gives pattern by pattern: the same decisions, meshes, gaps,
  stretches and reasons, in the same order;
- a trial batch's rows (``_trial_rows``: the corner sums, forms and tangent computed once for the
  admissibility test and the rows) are those of the previous two-step evaluation;
- ``_Forms.of_meshes`` (one gather, one Rodrigues basis call) and the direct LAPACK gufuncs
  (``_det``, ``_solve_each``) are the previous arithmetic (kept verbatim here).
"""
from __future__ import annotations

import itertools
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from numeric import closure as C
from numeric.starts import random_skew_grid

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

PATTERNS = [tuple(p) for p in itertools.product((1.0, -1.0), repeat=4)]


def _scaled(V):
    V = np.asarray(V, dtype=np.float64)
    return V / float(np.linalg.norm(V.max(0) - V.min(0)))


def _table_inputs():
    from flex_table1 import starts
    S = starts()
    return [(row, S[row][1][0].V, S[row][1][0].F) for row in ("17a", "22")]


def _meshes():
    """Scaled 3x3 meshes: two Table 1 starts, random skew grids, and two flexible isogonal meshes
    (accepted starts: their chains close, nothing stops them early)."""
    out = [_scaled(V) for _, V, _ in _table_inputs()]
    out += [_scaled(random_skew_grid(3, 3, seed=s).V) for s in range(6)]
    # steep grids whose chains end within 3 rad (seed 3: 2.15 back; seed 4: 0.30 back, 1.85 forward)
    out += [_scaled(random_skew_grid(3, 3, seed=s, jitter=0.3, height=h).V) for s, h in ((3, 2.0), (4, 4.0))]
    name, V, F = _table_inputs()[1]
    for signs in PATTERNS[:6]:
        r = C.isogonal_start(V, F, (4, 4), signs)
        if r is not None:
            out.append(_scaled(r.positions))
    return np.stack(out)


@pytest.mark.parametrize("n,h,stop", [(50, 0.02, None), (20, "pairs", 1e-12), (20, "pairs", None),
                                      (30, 0.04, 1e-3), (40, 0.075, None)])
def test_each_trace_is_the_one_mesh_trace(n, h, stop):
    X = _meshes()
    H = (np.random.default_rng(7).uniform(0.01, 0.08, size=(len(X), 2)) if h == "pairs"
         else np.full((len(X), 2), h))
    turns, gaps = C._trace(X, n, H, stop_above=stop, each=True)
    for i in range(len(X)):
        t1, g1 = C._trace(X[i:i + 1], n, (float(H[i, 0]), float(H[i, 1])), stop_above=stop)
        assert np.array_equal(t1[0], turns[i], equal_nan=True), i
        assert np.array_equal(g1[0], gaps[i], equal_nan=True), i
    if h == 0.075:
        assert np.isnan(turns).any()        # some chains end inside the stretch (the dead rows held)


def test_branch_lengths_of_a_batch_are_branch_length():
    X = _meshes()
    assert C._branch_lengths(X, 1.0) == [C.branch_length(x, 1.0) for x in X]


@pytest.mark.parametrize("which", ["17a", "skew3"])
def test_batched_isogonal_starts_are_isogonal_start(which, monkeypatch):
    if which == "17a":
        _, V, F = _table_inputs()[0]
    else:
        m = random_skew_grid(3, 3, seed=3)
        V, F = m.V, m.F
    # a small deferral (3) as well as the default: the schedule changes, the results do not
    for deferred in (C._DEFERRED_STARTS, 3):
        monkeypatch.setattr(C, "_DEFERRED_STARTS", deferred)
        got = list(C._isogonal_starts(V, F, (4, 4), PATTERNS, "truncate", C.ClosureOptions()))
        assert [s for s, _ in got] == PATTERNS
        accepted = 0
        for signs, r in got:
            one = C.isogonal_start(V, F, (4, 4), signs, "truncate")
            assert (r is None) == (one is None), signs
            if r is not None:
                accepted += 1
                assert np.array_equal(r.positions, one.positions)
                assert (r.gap, r.step, r.moved, r.reason, r.iterations) == (
                    one.gap, one.step, one.moved, one.reason, one.iterations)
        assert accepted >= 1


def test_flexible_candidates_first_is_the_first_accepted_pattern():
    _, V, F = _table_inputs()[1]
    first = next(iter(C.flexible_candidates(V, F, (4, 4), general=False)))
    for signs in C.isogonal_sign_patterns(V):
        r = C.isogonal_start(V, F, (4, 4), signs, "truncate")
        if r is not None:
            break
    assert np.array_equal(first.positions, r.positions) and first.reason == r.reason


def test_trial_rows_are_the_two_step_evaluation():
    name, V, F = _table_inputs()[0]
    X = _scaled(V)
    rng = np.random.default_rng(3)
    for signs, closing in ((PATTERNS[5], True), (PATTERNS[9], False)):
        o = replace(C.ClosureOptions(), isogonal_signs=signs, barrier_straight=0.1)
        for scale in (1e-3, 0.05, 0.3):         # large steps make some trial meshes inadmissible
            Xb = X[None] + scale * rng.normal(size=(19, 16, 3))
            idx, R = C._trial_rows(Xb, F, o, closing)
            old_idx = np.flatnonzero(C._admissible_batch(Xb, F, o))
            assert np.array_equal(idx, old_idx)
            if idx.size:
                assert np.array_equal(R, C._isogonal_residuals(Xb[idx], F, o, closing), equal_nan=True)


def _previous_of_meshes(X):
    """_Forms.of_meshes as it was (commit f15ca04), verbatim."""
    u = C._unit(X[:, C._AXIS_TO] - X[:, C._AXIS_FROM])
    wi, wo = X[:, C._OUTER_IN] - X[:, C._VERTEX], X[:, C._OUTER_OUT] - X[:, C._VERTEX]
    n = np.sqrt((wi * wi).sum(axis=2) * (wo * wo).sum(axis=2))[..., None]
    c = (wi * wo).sum(axis=2) / n[..., 0]
    rn = np.sqrt(n)
    bi, bo = C._rotation_basis(u[:, C._FACE_IN], wi / rn), C._rotation_basis(u[:, C._FACE_OUT], wo / rn)
    return np.einsum("bkix,bkjx->bkij", bi, bo), c


def test_forms_and_gufuncs_are_the_previous_arithmetic():
    rng = np.random.default_rng(0)
    for B in (1, 2, 36):
        for complex_step in (False, True):
            X = rng.normal(size=(B, 16, 3)) + np.arange(16)[None, :, None] * 0.3
            if complex_step:
                X = X + 1e-30j * rng.normal(size=X.shape)
            f = C._Forms.of_meshes(X)
            G, c = _previous_of_meshes(X)
            assert np.array_equal(f.G, G) and np.array_equal(f.c, c)
            M = rng.normal(size=(B, 4, 3, 3)) * (1 + 0j if complex_step else 1)
            assert np.array_equal(C._det(M), np.linalg.det(M))
    A = rng.normal(size=(6, 4, 4))
    A[2] = 0.0
    A[4, 1] = A[4, 0]
    b = rng.normal(size=(6, 4))
    x = C._solve_each(A, b)
    for i in range(6):
        if i in (2, 4):
            assert np.isnan(x[i]).all()      # singular: nan for that member only
        else:
            assert np.array_equal(x[i], np.linalg.solve(A[i], b[i]))


def test_stepped_moebius_rows_are_the_36_mesh_complex_step():
    """The Moebius rows' complex steps from 16 coloured meshes (_stepped_mobius_rows) equal those of
    one mesh per coordinate, bit for bit (also where a vertex map has no real branch: nan)."""
    E = np.eye(48).reshape(48, 16, 3) * (1j * C._COMPLEX_STEP)
    rng = np.random.default_rng(11)
    meshes = list(_meshes()) + [_scaled(random_skew_grid(3, 3, seed=s, jitter=0.3, height=4.0).V) for s in (4, 5)]
    for X in meshes + [X + 0.05 * rng.normal(size=X.shape) for X in meshes[:4]]:
        whole = C.mobius_closure_rows(X[None] + E[C._CHAIN_COORDS])
        assert np.array_equal(C._stepped_mobius_rows(X), whole, equal_nan=True)
    assert C._COLOUR_STEPS.shape[0] == 16
