"""The isogonal starts' shortcuts (numeric.closure, notes/flex6.md): the same decisions and meshes.

- :func:`numeric.closure.isogonal_start` refuses a start without tracing its chain where the rows say
  it cannot close (``_hopeless``) and traces the gaps only up to the first above
  CLOSURE_ISOGONAL_GAP: every pattern of two Table 1 inputs and a random skew 3x3 gets the same
  verdict as from the whole measurement (``make_isogonal_flexible(..., measure_all=True)``, the
  previous code path), and an accepted start the same mesh, bit for bit;
- the early-stopped trace is a prefix of the whole trace, bit for bit;
- the batched sector cosines and the remembered rolled faces are the previous arithmetic (kept
  verbatim here), bit for bit.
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
from numeric.tolerances import CLOSURE_HOPELESS_ROWS, CLOSURE_ISOGONAL_GAP

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

PATTERNS = [tuple(p) for p in itertools.product((1.0, -1.0), repeat=4)]


def _inputs():
    from flex_table1 import starts
    S = starts()
    out = [(row, S[row][1][0].V, S[row][1][0].F) for row in ("17a", "22")]
    m = random_skew_grid(3, 3, seed=2)
    return out + [("skew2", m.V, m.F)]


def _verdict_from_whole(X, F, signs, damping):
    """The decision of isogonal_start from the whole measurement (the code before the shortcuts)."""
    o = replace(C.ClosureOptions(), isogonal_signs=tuple(signs), damping=damping,
                max_iterations=max(40, C.ClosureOptions().max_iterations))
    r = C.make_isogonal_flexible(X, F, (4, 4), o, measure_all=True)
    ok = r.gap <= CLOSURE_ISOGONAL_GAP and r.n_steps * (r.step[0] + r.step[1]) >= o.accept_length
    return ok, r


@pytest.mark.parametrize("name,X,F", _inputs(), ids=lambda v: v if isinstance(v, str) else "")
def test_isogonal_start_decides_as_the_whole_measurement(name, X, F):
    accepted, refused_untraced = 0, 0
    for signs in PATTERNS:
        ok, whole = _verdict_from_whole(X, F, signs, "truncate")
        r = C.isogonal_start(X, F, (4, 4), signs, "truncate")
        assert (r is not None) == ok, (name, signs, whole.reason)
        if ok:
            accepted += 1
            assert np.array_equal(r.positions, whole.positions)
            assert r.gap == whole.gap and r.step == whole.step and r.moved == whole.moved
        else:
            short = C.make_isogonal_flexible(X, F, (4, 4), replace(
                C.ClosureOptions(), isogonal_signs=signs, max_iterations=40), measure_all=False)
            refused_untraced += "not traced" in short.reason
            assert not short.gap <= CLOSURE_ISOGONAL_GAP
    assert accepted >= 1                       # every input has a pattern that closes
    if name == "17a":
        assert refused_untraced >= 3           # the shortcut is taken (4 of its 15 refusals)


def test_hopeless_rows_refuse_only_far_gaps():
    """Where _hopeless says a chain cannot close, its measured gap is far above CLOSURE_ISOGONAL_GAP;
    on the accepted meshes it is False."""
    name, X, F = _inputs()[0]
    seen = 0
    for signs in PATTERNS:
        ok, whole = _verdict_from_whole(X, F, signs, "truncate")
        Y = whole.positions / float(np.linalg.norm(whole.positions.max(0) - whole.positions.min(0)))
        if C._hopeless(Y, signs):
            seen += 1
            assert not ok and not whole.gap < 1e3 * CLOSURE_ISOGONAL_GAP
        if ok:
            assert not C._hopeless(Y, signs)
            assert float(np.abs(C.mobius_closure_rows(Y[None])).max()) < CLOSURE_HOPELESS_ROWS
    assert seen >= 3


def test_stopped_trace_is_a_prefix_of_the_whole_trace():
    m = random_skew_grid(3, 3, seed=3)
    X = m.V / float(np.linalg.norm(m.V.max(0) - m.V.min(0)))
    n, h = 20, (0.05, 0.04)
    turns, gaps = C._trace(X[None], n, h)
    t2, g2 = C._trace(X[None], n, h, stop_above=CLOSURE_ISOGONAL_GAP)
    done = np.isfinite(g2[0])
    assert done.sum() < done.size                            # it stopped early (a rigid mesh)
    assert np.array_equal(t2[0][done], turns[0][done]) and np.array_equal(g2[0][done], gaps[0][done])
    assert np.nanmax(np.abs(g2)) > CLOSURE_ISOGONAL_GAP      # at the first gap above the limit
    assert np.abs(gaps[0][np.isfinite(gaps[0])]).max() > CLOSURE_ISOGONAL_GAP
    # on a mesh whose chain closes nothing stops: the whole trace
    from flex_table1 import starts
    A, F = starts()["17a"][1][0].V, starts()["17a"][1][0].F
    r = C.isogonal_start(A, F, (4, 4), (1.0, -1.0, -1.0, 1.0))
    Y = r.positions / float(np.linalg.norm(r.positions.max(0) - r.positions.min(0)))
    a, b = C._trace(Y[None], n, r.step), C._trace(Y[None], n, r.step, stop_above=CLOSURE_ISOGONAL_GAP)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def _sector_cosines_before(Xb):
    out = []
    for p, nb in C.CENTRAL_STARS:
        e = C._unit(Xb[:, list(nb)] - Xb[:, p:p + 1])
        out.append((e * np.roll(e, -1, axis=1)).sum(axis=2))
    return np.stack(out, axis=1)


def test_batched_sector_cosines_and_rolled_faces_are_the_previous_arithmetic():
    rng = np.random.default_rng(5)
    X = rng.normal(size=(12, 16, 3))
    Z = X + 1e-30j * rng.normal(size=X.shape)
    assert np.array_equal(C.sector_cosines(X), _sector_cosines_before(X))
    assert np.array_equal(C.sector_cosines(Z), _sector_cosines_before(Z))
    F = random_skew_grid(3, 3, seed=1).F
    F0, Fp, Fm = C._rolled_faces(F)
    assert np.array_equal(F0, F) and np.array_equal(Fp, np.roll(F, 1, axis=1))
    assert np.array_equal(Fm, np.roll(F, -1, axis=1))
    assert C._rolled_faces(F.copy())[1] is Fp                 # remembered by content


def test_rows_jacobian_without_active_barriers_is_the_whole_complex_step():
    """_rows_jacobian steps only the 36 non-corner coordinates where no barrier row is active: the
    same matrix as stepping all 48 (the previous code), bit for bit, at the given mesh and at its
    isogonal projections (projection and closing rows)."""
    name, X, F = _inputs()[0]
    Xs = X / float(np.linalg.norm(X.max(0) - X.min(0)))
    E = np.eye(48).reshape(48, 16, 3) * (1j * C._COMPLEX_STEP)
    checked = skipped = 0
    for signs in PATTERNS[:8]:
        o = replace(C.ClosureOptions(), isogonal_signs=signs, max_iterations=40)
        Y = C._solve_rows(Xs, F, o, closing=False)[0]
        for M in (Xs, Y):
            for closing in (False, True):
                r = C._isogonal_residuals(M[None], F, o, closing)[0]
                if not np.all(np.isfinite(r)):            # _solve_rows stops before its Jacobian there
                    continue
                whole = (C._isogonal_residuals(M[None] + E, F, o, closing).imag / C._COMPLEX_STEP).T
                active = np.any(r[C._ISOGONAL_ROWS:C._ISOGONAL_ROWS + C._n_barriers(F)])
                skipped += not active
                assert np.array_equal(C._rows_jacobian(M, r, F, o, closing), whole)
                checked += 1
    assert checked >= 16 and skipped >= 8
