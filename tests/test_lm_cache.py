"""numeric.lm's per-run caches (kern4) change no number.

The normal equations with the Jacobian's pattern analysed once
(``_CachedNormalEquations``) equal :func:`numeric.lm.normal_equations` bit for
bit, with and without dense rows and after the Jacobian's values change; a
whole LM run with them follows the same iterates as with the plain function;
``numeric.sparse.heap.retained_heap`` nests and restores.
"""
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp

import numeric.lm as lm
from numeric.lm import LMOptions, levenberg_marquardt, normal_equations
from numeric.sparse import dense_rows
from numeric.sparse.heap import retained_heap

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from refine_scaling import build_system  # noqa: E402


def _same(a, b):
    A0, G0, g0 = a
    A1, G1, g1 = b
    assert A0.nnz == A1.nnz and A0.data.size == A1.data.size
    assert np.array_equal(A0.indptr, A1.indptr) and np.array_equal(A0.indices, A1.indices)
    assert np.array_equal(A0.data, A1.data) and np.array_equal(g0, g1)
    assert (G0 is None) == (G1 is None)
    if G0 is not None:
        assert np.array_equal(G0.toarray(), G1.toarray())


def test_cached_normal_equations_equal_the_plain_ones_bit_for_bit():
    prob, _ = build_system(16)             # 16 vertices: no dense rows
    rng = np.random.default_rng(3)
    ne = lm._CachedNormalEquations()
    for k in range(3):
        x = prob.x0 + 1e-3 * k * rng.normal(size=prob.n_free)
        r, J = prob.evaluate(x)
        d = dense_rows(J)
        _same(normal_equations(r, J, d), ne(r, J, d))
    # a matrix of another pattern, with dense rows: analysed again, still equal
    J = sp.random(60, 40, density=0.1, random_state=4, format="csr")
    J = sp.vstack([J, sp.csr_matrix(np.ones((2, 40)))]).tocsr()
    r = rng.normal(size=J.shape[0])
    d = dense_rows(J)
    assert d.size == 2
    _same(normal_equations(r, J, d), ne(r, J, d))
    J.data *= 1.7                                    # same pattern, new values
    _same(normal_equations(r, J, d), ne(r, J, d))
    # exact zeros on the same pattern: scipy's product drops zero sums, so A's pattern changes with
    # the values (the case that overflowed fixed-size output arrays); and back
    Z = J.copy()
    Z.data[Z.indices < 7] = 0.0
    for M in (Z, J, Z):
        _same(normal_equations(r, M, d), ne(r, M, d))


def test_lm_with_the_cache_follows_the_plain_iterates(monkeypatch):
    prob, _ = build_system(49)             # dense rows (c_fl,norm), multifrontal
    opts = LMOptions(max_iterations=4, eps1=0.0, eps2=0.0)
    new = levenberg_marquardt(prob, opts)
    monkeypatch.setattr(lm, "_CachedNormalEquations", lambda: normal_equations)
    monkeypatch.setattr(lm, "retained_heap", __import__("contextlib").nullcontext)
    old = levenberg_marquardt(prob, opts)
    assert np.array_equal(new.cost_history, old.cost_history)
    assert np.array_equal(new.x, old.x) and new.accepted == old.accepted


def test_retained_heap_nests():
    import numeric.sparse.heap as heap
    with retained_heap():
        with retained_heap():
            a = np.ones(10 ** 6)
        assert heap._depth in (0, 1)      # 1 on glibc, 0 where it does nothing
        del a
    assert heap._depth == 0


def test_normal_equations_analysis_shared_across_runs_changes_nothing():
    """A second LM run on a pattern seen before takes the analysis of the first
    (numeric.lm._NORMAL_ANALYSES) and follows the same iterates as a run that
    analysed afresh; a new instance on a hit gives the plain normal equations bit for bit."""
    prob, _ = build_system(16)
    opts = LMOptions(max_iterations=3, eps1=0.0, eps2=0.0)
    lm._NORMAL_ANALYSES._items.clear()
    fresh = levenberg_marquardt(prob, opts)
    hits = lm._NORMAL_ANALYSES.hits
    again = levenberg_marquardt(prob, opts)
    assert lm._NORMAL_ANALYSES.hits == hits + 1
    assert np.array_equal(fresh.cost_history, again.cost_history) and np.array_equal(fresh.x, again.x)
    r, J = prob.evaluate(prob.x0 + 1e-3)
    d = dense_rows(J)
    _same(normal_equations(r, J, d), lm._CachedNormalEquations()(r, J, d))
    # another dense-row selection on the same pattern is another analysis, not the cached one
    d2 = np.array([0, 5], dtype=np.int64)
    _same(normal_equations(r, J, d2), lm._CachedNormalEquations()(r, J, d2))
