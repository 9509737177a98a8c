"""close10's overhead cuts in numeric.closure's branch tracing (the trace's Jacobian filled by strided
slices, the minors' rows by one index, LAPACK's det without the signature keyword, the corrector without its
masks when every chain is alive, one ``np.errstate`` per trace): the same numbers bit for bit.  The oracle is
the code before, verbatim (tests/closure_reference10.py), installed in place of the current functions."""
import hashlib
import sys
from pathlib import Path

import numpy as np
import pytest

import numeric.closure as nc
import numeric.interpolation as ni
from numeric.flexion import interpolate
from numeric.starts import random_skew_grid

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import closure_reference10 as ref  # noqa: E402


def _digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@pytest.fixture
def reference(monkeypatch):
    """Install the code before close10 (tests/closure_reference10.py)."""
    def install():
        monkeypatch.setattr(nc._Forms, "relations", ref.forms_relations)
        for name in ("_det", "_tangent", "_trace", "_correct", "_correct_each", "_solve_each"):
            monkeypatch.setattr(nc, name, getattr(ref, name))
        monkeypatch.setattr(ni, "_trace", ref._trace)
    return install


def _starts():
    from flex_table1 import starts
    s = starts()
    return {"17a": s["17a"][1], "22": s["22"][1]}


def _meshes():
    out = {k: v[0].V for k, v in _starts().items()}
    for seed in (2, 3):
        m = random_skew_grid(3, 3, seed=seed)
        out[f"skew{seed}"] = m.V
    return out


def _traces():
    """Traces of the inputs alone and together, with the options the closure start uses."""
    out = []
    Xs = [X / np.linalg.norm(X.max(0) - X.min(0)) for X in _meshes().values()]
    Xb = np.stack(Xs)
    for X in Xs:
        out.append(nc._trace(X[None], 50, 0.02))
        out.append(nc._trace(X[None], 20, (0.04, 0.05), stop_above=1e-12))
        out.append(nc._trace(X[None] * 3.0, 100, 0.01))
    out.append(nc._trace(Xb, 50, 0.02, each=True))
    out.append(nc._trace(Xb, 20, np.array([[0.05, 0.04], [0.03, 0.05], [0.05, 0.05], [0.02, 0.05]]),
                         stop_above=1e-12, each=True))
    out.append(nc._trace(Xb, 20, 0.05, stop_above=1e-12))
    # a complex mesh (complex steps pass through the trace)
    out.append(nc._trace(Xb[:1] + 1e-30j * Xb[1:2], 10, 0.05))
    out.append(nc.chain_tangent(Xs[0]))
    return [_digest(*t) if isinstance(t, tuple) else _digest(t) for t in out]


def test_traces_bit_for_bit(reference):
    new = _traces()
    reference()
    assert _traces() == new


def _candidates(name, X, F, grid):
    out = []
    for k, cl in enumerate(nc.flexible_candidates(X, F, grid, general=False)):
        out.append((name, _digest(cl.positions), cl.step, cl.n_steps, cl.gap, cl.gap_start, cl.moved,
                    cl.iterations, cl.converged, cl.reason))
        if k == 1:
            break
    return out


def test_closure_candidates_bit_for_bit(reference):
    inputs = [(k, v[0].V, v[0].F, v[0].grid_shape) for k, v in _starts().items()]
    m = random_skew_grid(3, 3, seed=2)
    inputs.append(("skew2", m.V, m.F, m.grid_shape))
    new = [c for args in inputs for c in _candidates(*args)]
    assert new, "no candidates"
    reference()
    nc._stretch_memo.cache_clear()
    assert [c for args in inputs for c in _candidates(*args)] == new


def _interpolations():
    from table1 import PAPER
    s = _starts()
    out = []
    for (A, B), n, tol in ((s["17a"], 4, PAPER["17a"][4]), (s["22"], 20, None)):
        kw = {} if tol is None else {"tol": tol}
        res = interpolate(A, B, n_positions=n, **kw)
        sq = res.sequence
        out.append((_digest(sq.positions, sq.velocities, sq.accelerations), res.metrics.emax,
                    res.meta["closure"], res.meta["arclength"]))
    return out


@pytest.mark.slow
def test_interpolations_bit_for_bit(reference):
    """Table 1's 17a start (N = 4, what 17b / 17c refine) and flex 22 (N = 20)."""
    new = _interpolations()
    reference()
    nc._stretch_memo.cache_clear()
    assert _interpolations() == new


def test_cross_and_stack_same_bits():
    """numeric.closure._cross (differences written into the result) and _stack (np.stack written into one
    result) against the expressions they replace (main a340f28's ``_cross`` was the np.stack of the three
    differences), on real and complex-stepped arrays of the shapes the closure start uses."""
    rng = np.random.default_rng(10)

    def old_cross(a, b):
        a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
        b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
        return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)

    for shape in [(3,), (5, 3), (64, 8, 3), (4, 4, 4, 3)]:
        a, b = rng.normal(size=shape), rng.normal(size=shape)
        ac = a + 1e-30j * rng.normal(size=shape)
        for x, y in ((a, b), (ac, b), (b, ac), (ac, ac)):
            new, old = nc._cross(x, y), old_cross(x, y)
            assert new.dtype == old.dtype and new.shape == old.shape and new.tobytes() == old.tobytes()
    a, b = rng.normal(size=(6, 1, 3)), rng.normal(size=(6, 4, 3))
    assert nc._cross(a, b).tobytes() == old_cross(a, b).tobytes()
    for shape in [(64, 8, 3), (7, 4, 3), (12,)]:
        parts = [rng.normal(size=shape) + 1j * rng.normal(size=shape), rng.normal(size=shape), np.ones(shape)]
        for axis in range(-len(shape) - 1, len(shape) + 1):
            new, old = nc._stack(parts, axis), np.stack(parts, axis=axis)
            assert new.dtype == old.dtype and new.shape == old.shape and new.tobytes() == old.tobytes()
            assert new.flags.c_contiguous
