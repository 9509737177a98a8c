"""hflex10 (notes/hflex10.md): the handle-flexion rows' Python overhead, the same bits.

- numeric.continuation: M_0's tangent computed once for both directions (``_Tangents``);
- numeric.polish.gauss_newton: ``done`` asked once per vector, before the Jacobian after a step
  (``_JUDGED_ONCE``), and the normal steps through numeric.lm's cached normal equations
  (``_CACHED_NORMALS``);
- numeric.sparse.lsqr: the per-system scalars with inline divisions (against the pre-lm9 LSQR of
  tests/test_lm9.py, verbatim there);
- numeric.sequence.result: the derivative residuals without building a Problem
  (numeric.sequence.build.max_abs_constraints);
- qmm.pipelines.flexion.handle_within_reach: no second ``_within_reach`` that must say None again.

Each against the code before (the flags off, the old functions installed): the same arrays (sha256),
the same stage reports (every field but ``time``), the same records; on Table 1's rows 5/23l
(flex_table1's N = 20 and table1's N = 5), on inputs not in Table 1 (voss_net seed 3 held, a random
skew grid with every mesh free, a perturbed held sequence whose polish runs Gauss-Newton)."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

import numeric.continuation as nco
import numeric.polish as npo
import numeric.scenarios as nsc
from numeric.polish import PolishOptions, polish_sequence

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from test_check_first import _reports, _sha  # noqa: E402  (sha256 of arrays; stage reports but time)


def _timeless(x) -> str:
    return re.sub(r"\d+\.\d+ s\b", "T s", repr(x))


def _cont_key(c):
    if c is None:
        return None
    return (_sha(c.positions, c.distances), c.reference, c.reached.tolist(), c.steps, c.rejected,
            c.corrector_iterations, c.reason)


def _result_key(res):
    sq = res.sequence
    meta = {k: v for k, v in res.meta.items() if k != "cost_histories"}
    pol = res.polish
    return (_sha(res.positions, *(() if sq is None else (sq.positions, sq.velocities, sq.accelerations))),
            repr(res.metrics), res.success, res.exact, res.reason, _timeless(sorted((k, str(v)) for k, v in meta.items())),
            _cont_key(res.continuation), None if pol is None else _reports(pol.stages))


class _Old:
    """The code before hflex10, installed with monkeypatch: the flags off, M_0's tangent computed per
    call, the pre-lm9 LSQR (tests/test_lm9.py's verbatim copy; lm9's is bit for bit the same)."""

    def __init__(self, monkeypatch):
        self.mp = monkeypatch

    def install(self):
        import test_lm9
        self.mp.setattr(npo, "_JUDGED_ONCE", False)
        self.mp.setattr(npo, "_CACHED_NORMALS", False)
        self.mp.setattr(nco._Tangents, "__call__",
                        lambda self, X: nco._tangent(X, self.F, self.i, self.j, self.fixed_face))
        self.mp.setattr(nsc, "lsqr_batch", test_lm9._lsqr_before)

    def undo(self):
        self.mp.undo()


_CALLS = {"flexion_basis": 0}


def _counted(f):
    def g(*a, **k):
        _CALLS["flexion_basis"] += 1
        return f(*a, **k)
    return g


def _both(run, monkeypatch):
    old = _Old(monkeypatch)
    old.install()
    a = run()
    old.undo()
    return a, run()


def test_flex_row_523l_bit_for_bit(monkeypatch):
    """flex_table1's 5/23l: the given mesh's failed attempt, the free-base solve on 5 positions, the
    continuation to N = 20 from its M_0 and its held polish -- old and new the same in every record."""
    import flex_table1 as ft
    kind, data = ft.starts()["5/23l"]
    old, new = _both(lambda: ft.run_row(kind, data), monkeypatch)
    assert new.success and new.exact and new.continuation.steps == 19
    assert _result_key(old) == _result_key(new)
    assert _timeless(sorted(old.sequence.meta.items())) == _timeless(sorted(new.sequence.meta.items()))
    # the free-base route's sequence is a copy of the continuation's record with its meta (not validated
    # again): the same fields as the MeshSequence built before
    from numeric.mesh import MeshSequence
    sq = new.sequence
    again = MeshSequence(sq.positions, sq.faces, sq.grid_shape, velocities=sq.velocities,
                         accelerations=sq.accelerations, meta=dict(sq.meta))
    for name in ("positions", "faces", "velocities", "accelerations"):
        a, b = getattr(again, name), getattr(sq, name)
        assert a.dtype == b.dtype and np.array_equal(a, b) and not b.flags.writeable
    assert again.grid_shape == sq.grid_shape and sq.meta["input_position"] is None


def test_table1_row_523l_bit_for_bit(monkeypatch):
    """table1's 5/23l route (N = 5, tol the paper's 6.4e-5): the failed held attempt, then every mesh free."""
    from numeric.starts import cylinder_moebius_grid
    from qmm.pipelines.flexion import handle_within_reach
    mesh = cylinder_moebius_grid()

    def run():
        first, note0 = handle_within_reach(mesh, None, 5, 0.05, tol=6.4e-5)
        res, note = handle_within_reach(mesh, None, 5, 0.05, free_base=True, tol=6.4e-5)
        return first, note0, res, note
    (f0, n0, r0, m0), (f1, n1, r1, m1) = _both(run, monkeypatch)
    assert not f1.success and "rigid to first order" in f1.reason and r1.success
    assert _result_key(f0) == _result_key(f1) and n0 == n1
    assert _result_key(r0) == _result_key(r1) and m0 == m1


def test_rigid_start_tangent_once(monkeypatch):
    """The given 5/23l mesh is rigid to first order: both directions stop at M_0 with the same reason,
    from one flexion basis (two before)."""
    from numeric.continuation import handle_continuation
    from numeric.flexion import default_handle, handle_distances
    from numeric.starts import cylinder_moebius_grid
    mesh = cylinder_moebius_grid()
    i, j = default_handle(mesh.F, mesh.V)
    dist, _ = handle_distances(float(np.linalg.norm(mesh.V[i] - mesh.V[j])), 20, 0.05)
    monkeypatch.setattr(nco, "flexion_basis", _counted(npo.flexion_basis))
    _CALLS["flexion_basis"] = 0
    new = handle_continuation(mesh.V, mesh.F, (i, j), dist)
    assert _CALLS["flexion_basis"] == 1
    monkeypatch.setattr(nco._Tangents, "__call__",
                        lambda self, X: nco._tangent(X, self.F, self.i, self.j, self.fixed_face))
    _CALLS["flexion_basis"] = 0
    old = handle_continuation(mesh.V, mesh.F, (i, j), dist)
    assert _CALLS["flexion_basis"] == 2
    assert _cont_key(old) == _cont_key(new)
    assert new.reason.count("rigid to first order") == 2 and new.steps == 0


def test_inputs_not_in_table1(monkeypatch):
    """voss_net seed 3 held (continuation, 8 positions) and random_skew_grid(4, 4, seed=2) with every mesh
    free (the free-base solve, then the continuation from its M_0): old and new the same."""
    import numeric.catalog as cat
    from numeric.mesh import QuadMesh
    from numeric.starts import random_skew_grid
    from qmm.pipelines.flexion import handle_within_reach
    seq = cat.get("voss_net", seed=3, n_positions=1)
    voss = QuadMesh(seq.positions[0], seq.faces, seq.grid_shape)
    skew = random_skew_grid(4, 4, seed=2)

    def run():
        return (handle_within_reach(voss, None, 8, 0.05)[0],
                handle_within_reach(skew, None, 8, 0.05, free_base=True))
    (v0, (s0, t0)), (v1, (s1, t1)) = _both(run, monkeypatch)
    assert v1.success and v1.continuation.corrector_iterations > 0
    assert _result_key(v0) == _result_key(v1)
    assert _result_key(s0) == _result_key(s1) and t0 == t1


def test_gauss_newton_runs_and_stalls_the_same(monkeypatch):
    """Gauss-Newton with steps that converge (a held sequence perturbed by 1e-7), and with steps that
    stall (the shape-free positions of a perturbed rigid sequence): the same reports and arrays."""
    import flex_table1 as ft
    kind, data = ft.starts()["5/23l"]
    res = ft.run_row(kind, data)
    P, F = res.positions, data.F
    rng = np.random.default_rng(3)
    Q = P.copy()
    Q[np.arange(P.shape[0]) != res.reference] += 1e-7 * rng.standard_normal(Q[1:].shape)
    R = P + 1e-3 * rng.standard_normal(P.shape)            # rigid: no exact solution near it

    def run():
        a = polish_sequence(Q, F, reference=int(res.reference), options=PolishOptions(dense_qr=True))
        b = polish_sequence(R[:4], F, reference=0, free_shape=True, options=PolishOptions(order=0, max_iterations=12))
        return a, b
    (a0, b0), (a1, b1) = _both(run, monkeypatch)
    for x, y in ((a0, a1), (b0, b1)):
        assert _sha(x.positions, x.velocities, x.accelerations) == _sha(y.positions, y.velocities, y.accelerations)
        assert _reports(x.stages) == _reports(y.stages)
    assert sum(r.iterations for r in a1.stages) > 0
    assert any(r.status != "converged" for r in b1.stages)


def test_max_abs_constraints_without_the_problem():
    """numeric.sequence.build.max_abs_constraints = Problem(...).max_abs_constraint(x0), bit for bit, on a
    derivative problem (positions held) and a joint problem with the handle, a zero weight among them."""
    from numeric.energies import Weights
    from numeric.problem import Problem
    from numeric.sequence.build import build_blocks, max_abs_constraints
    from numeric.starts import random_skew_grid
    m = random_skew_grid(4, 4, seed=7)
    rng = np.random.default_rng(1)
    P = m.V[None] + 1e-2 * rng.standard_normal((3,) + m.V.shape)
    D1, D2 = rng.standard_normal(P.shape), rng.standard_normal(P.shape)
    for kw in (dict(fix_positions=True, handle_s=None, weights=Weights()),
               dict(fix_positions=False, handle_s=(0, 15, np.array([1.0, 1.1, 1.2])), weights=Weights(fix=0.0))):
        lay, blocks, _ = build_blocks(P, m.F, reference=0, fixed=(), order=2, fixed_face=0, D1=D1, D2=D2, **kw)
        prob = Problem(lay, blocks)
        want = prob.max_abs_constraint(prob.x0)
        got = max_abs_constraints(lay, blocks)
        assert list(got) == list(want) and all(repr(got[k]) == repr(want[k]) for k in want)
        names = ("c_fl,1", "c_fl,2")                # the derivative residuals of make_result: those entries
        part = max_abs_constraints(lay, blocks, names)
        assert list(part) == [k for k in want if k in names] and all(repr(part[k]) == repr(want[k]) for k in part)


def test_within_reach_none_means_one_side_none():
    """handle_within_reach skips _one_side after _within_reach said None: _one_side starts with that same
    call, so it is None there too (5/23l's failed attempt, and a sweep short on both sides)."""
    from types import SimpleNamespace
    from qmm.pipelines.flexion import _one_side, _targets, _within_reach
    d0 = 2.0
    for got in ([d0], [d0 * 0.99, d0], list(_targets(d0, 6, 0.05, 0.05)) + [d0]):
        res = SimpleNamespace(meta={"distances": np.array(sorted(got))})
        if _within_reach(res, d0, 6, 0.05, 0.05) is None:
            assert _one_side(res, d0, 6, 0.05, 0.05) is None


def test_stage_dense_rows_follow_the_pattern():
    """numeric.polish._StageNormals.dense_rows = numeric.sparse.linsolve.dense_rows: kept while the
    Jacobians share their indptr (a Problem's), recomputed for another pattern, a CSC matrix passed on."""
    import scipy.sparse as sp
    from numeric.sparse.linsolve import dense_rows
    rng = np.random.default_rng(2)
    A = sp.random(60, 80, density=0.1, format="csr", random_state=3)
    A = sp.vstack([A, sp.csr_matrix(rng.standard_normal((2, 80)))], format="csr")     # two dense rows
    st = npo._StageNormals()
    B = sp.csr_matrix((A.data * 2.0, A.indices, A.indptr), shape=A.shape, copy=False)  # the same indptr
    C = sp.random(62, 80, density=0.05, format="csr", random_state=4)                    # another pattern
    for M in (A, B, C, A.tocsc(), A):
        assert np.array_equal(st.dense_rows(M), dense_rows(M))
    assert st.dense_rows(B) is st.dense_rows(A) and dense_rows(A).size == 2


def test_cross_equal_and_broadcast_shapes():
    """numeric.residuals._cross: np.cross's values bit for bit, shapes equal (no broadcast_shapes) and not."""
    from numeric.residuals import _cross
    rng = np.random.default_rng(4)
    for sa, sb in (((1, 25, 3), (1, 25, 3)), ((5, 7, 3), (7, 3)), ((3,), (4, 3)), ((2, 1, 3), (1, 6, 3))):
        a, b = rng.standard_normal(sa), rng.standard_normal(sb)
        got = _cross(a, b)
        assert got.shape == np.broadcast_shapes(sa, sb) and np.array_equal(got, np.cross(a, b))
