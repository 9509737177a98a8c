"""flex11 (notes/flex11.md): the free-base handle flexion's start accelerations from D1's own SVD.

numeric.sequence.start.truncated_accelerations (``SequenceOptions.start_accelerations =
"truncated"``, what numeric.flexion.handle_flexion's free-base route asks for) against the LSQR of
numeric.scenarios.initial_derivatives (the code before, installed with monkeypatch):

- on Table 1's 5/23l (table1's N = 5 at its tol, and the free-base start of flex_table1's N = 20)
  the same positions, velocities and accelerations (sha256), E_max, success / exact, base change
  and LM stage iterations; only the LM derivatives stage's cost figures in the record move (its
  start differs along D1's own direction);
- the truncated start's D1 is initial_derivatives' D1 bit for bit; its D2 has no part along D1 and
  is numpy's truncated pseudo-inverse; where the truncation would drop anything but D1's direction
  (unequal weights, a rigid mesh, a second small singular value, D1 off the singular vector) the
  LSQR start, bit for bit; where LM stage (2) misses its goal from the truncated start, the stage
  again from the LSQR start (the same result and records);
- numeric.scenarios._second_order_given_first (its system now built by ``_second_order_system``)
  against a verbatim copy of the code before: the same bits.
"""
from __future__ import annotations

import hashlib
import re
from typing import Optional

import numpy as np
import pytest

import numeric.sequence.start as nst
from numeric.energies import Weights
from numeric.errors import MeshError
from numeric.problem import Problem, VariableLayout
from numeric.residuals import CFix, CFl2
from numeric.scenarios import _second_order_given_first, initial_derivatives
from numeric.sequence.options import SequenceOptions
from numeric.sparse.lsqr import lsqr_batch
from numeric.starts import cylinder_moebius_grid, random_skew_grid


def _sha(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(b"-" if a is None else np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _old_second_order_given_first(X, D1, F, fixed_face, w: Weights, tol: float = 1e-14,
                                  iterations_per_variable: int = 20, max_iterations: Optional[int] = None):
    """numeric.scenarios._second_order_given_first before flex11, verbatim."""
    X = np.asarray(X, dtype=np.float64)
    single = X.ndim == 2
    Xb = X[None] if single else X
    D1b = np.asarray(D1, dtype=np.float64).reshape(Xb.shape)
    nb, nV = Xb.shape[0], Xb.shape[1]
    lay = VariableLayout()
    xi = lay.add("X", Xb.reshape(-1, 3)).reshape(nb, nV, 3)
    d1 = lay.add("D1", D1b.reshape(-1, 3)).reshape(nb, nV, 3)
    d2 = lay.add("D2", np.zeros((nb * nV, 3))).reshape(nb, nV, 3)
    lay.fix("X")
    lay.fix("D1")
    f0 = np.asarray(F)[fixed_face]
    prob = Problem(lay, [CFl2(F, xi, d1, d2, max(w.fl2, 1e-300)), CFix(f0, d2, max(w.fix, 1e-300), 2)])
    r, J = prob.evaluate(prob.x0)
    n = 3 * nV
    col_block = np.repeat(np.arange(nb), n)          # free variables: D2 of mesh 0, 1, ...
    lim = iterations_per_variable * n if max_iterations is None else min(iterations_per_variable * n,
                                                                         int(max_iterations))
    sol = lsqr_batch(J, -r, col_block, nb, atol=tol, btol=tol, iter_lim=lim)
    out = sol.reshape(nb, nV, 3)
    return out[0] if single else out


def _lsqr_start(monkeypatch):
    """The code before: the truncated start replaced by initial_derivatives (LSQR)."""
    monkeypatch.setattr(nst, "_truncated_start",
                        lambda Ps, F, ff, w: (*initial_derivatives(Ps, F, 2, ff, w), False))


def _stage_iterations(res):
    return [(name, int(re.search(r"after (\d+) iterations", rep).group(1))) for name, rep in res.meta["stages"]]


def _key(res):
    sq = res.sequence
    return (_sha(res.positions, sq.positions, sq.velocities, sq.accelerations), repr(res.metrics), res.success,
            res.exact, res.reason, _stage_iterations(res), res.meta.get("base_change"))


@pytest.fixture(scope="module")
def moebius():
    return cylinder_moebius_grid()


def _small_solve(mesh, tol=None):
    """The free-base solve on 5 positions as the rows run it (qmm.pipelines.flexion)."""
    from qmm.pipelines.flexion import handle_within_reach
    kw = {} if tol is None else {"tol": tol}
    return handle_within_reach(mesh, None, 5, 0.05, free_base=True, **kw)[0]


def test_5_23l_free_base_solve_the_same_positions_and_derivatives(moebius, monkeypatch):
    """table1's N = 5 (its tol 6.4e-5 -> the solver's) and the default tol of flex_table1's start."""
    for tol in (6.4e-5, None):
        new = _small_solve(moebius, tol)
        with monkeypatch.context() as m:
            _lsqr_start(m)
            old = _small_solve(moebius, tol)
        assert new.success and new.exact
        assert _key(new) == _key(old)
        assert dict(_stage_iterations(new))["derivatives"] == 1


def _start_of(mesh):
    """The free-base solve's positions after LM stage (1), where the start derivatives are taken."""
    import numeric.sequence.solve as nss
    captured = {}
    origs = {name: getattr(nss, name) for name in ("start_derivatives", "truncated_start_derivatives")}

    def capturing(orig):
        def cap(inp, Ps, opts):
            captured.setdefault("Ps", Ps.copy())
            captured.setdefault("F", inp.F)
            return orig(inp, Ps, opts)
        return cap
    for name, orig in origs.items():
        setattr(nss, name, capturing(orig))
    try:
        _small_solve(mesh)
    finally:
        for name, orig in origs.items():
            setattr(nss, name, orig)
    return captured["Ps"], captured["F"]


def _factors(Ps, F, w=Weights()):
    from numeric.scenarios import _first_order
    out = []
    for X in Ps:
        svd = []
        _first_order(X, F, 0, w, svd=svd)
        out.append(svd[0])
    return out


def test_truncated_start_d1_bitwise_d2_without_its_d1_part(moebius):
    from numeric.scenarios import _second_order_system
    Ps, F = _start_of(moebius)
    D1, D2, used = nst._truncated_start(Ps, F, 0, Weights())
    D1_ref, D2_lsqr = initial_derivatives(Ps, F, 2, 0, Weights())
    assert used and np.array_equal(D1, D1_ref)
    assert not np.array_equal(D2, D2_lsqr)              # the truncated solve applied
    factors = _factors(Ps, F)
    for k in range(Ps.shape[0]):
        u = D1[k].ravel() / np.linalg.norm(D1[k])
        # no part along D1 (the near-null direction of (15)'s matrix): <= rounding of |D2|
        assert abs(u @ D2[k].ravel()) <= 1e-9 * np.linalg.norm(D2[k])
        # LSQR kept a few per cent of it; the rest of the two solutions agree (measured 3e-6 relative:
        # LSQR stopped at its condition limit, not at its atol / btol)
        lsqr = D2_lsqr[k].ravel()
        assert abs(u @ lsqr) > 1e3 * abs(u @ D2[k].ravel())
        rest = lsqr - (u @ lsqr) * u
        assert np.linalg.norm(rest - D2[k].ravel()) <= 2e-5 * np.linalg.norm(rest)
        # the matrix of (15) is the SVD's; D2 = its pseudo-inverse truncated at START_D2_RTOL (numpy's pinv)
        r, J, _, _ = _second_order_system(Ps[k], D1[k], F, 0, Weights())
        Jd = J.toarray()
        rows = np.abs(Jd).sum(1) > 0
        assert np.array_equal(Jd[rows], factors[k][0])
        ref = np.linalg.pinv(Jd[rows], rcond=nst.START_D2_RTOL) @ -r[rows]
        assert np.max(np.abs(ref - D2[k].ravel())) <= 1e-11 * np.max(np.abs(ref))


def _lsqr_taken(Ps, F, w=Weights()):
    """_truncated_start = initial_derivatives bit for bit; returns truncated_accelerations' answer."""
    D1, D2, used = nst._truncated_start(Ps, F, 0, w)
    D1_ref, D2_ref = initial_derivatives(Ps, F, 2, 0, w)
    assert not used and np.array_equal(D1, D1_ref) and np.array_equal(D2, D2_ref)
    return nst.truncated_accelerations(Ps, D1, F, _factors(Ps, F, w), 0, w)


def test_lsqr_where_the_truncation_is_not_d1s_direction(moebius):
    Ps, F = _start_of(moebius)
    # unequal weights of (13) / (15): (15)'s matrix is not the SVD's
    assert _lsqr_taken(Ps, F, Weights(fl2=2.0)) is None
    # a rigid mesh: no singular value below the cut (a well-conditioned system, LSQR's own)
    rigid = random_skew_grid(3, 3, seed=11)
    X = (rigid.V / np.linalg.norm(rigid.V.max(0) - rigid.V.min(0)))[None]
    assert _lsqr_taken(X, rigid.F) is None
    # a second small singular value (catalogue t_net seed 3, freed: 2.3e-7 beside D1's 6e-12)
    import numeric.catalog as cat
    from numeric.mesh import QuadMesh
    seq = cat.get("t_net", seed=3, n_positions=1)
    Pt, Ft = _start_of(QuadMesh(seq.positions[0], seq.faces, seq.grid_shape))
    assert _lsqr_taken(Pt, Ft) is None
    # D1 off the singular vector
    D1, _ = initial_derivatives(Ps, F, 1, 0, Weights())
    D1p = D1 + 1e-3 * np.roll(D1, 1, axis=1)
    assert nst.truncated_accelerations(Ps, D1p, F, _factors(Ps, F), 0, Weights()) is None


def _stages_text(res):
    return re.sub(r"\d+\.\d+ s\b", "T s", repr(res.meta["stages"]))


def test_stage_2_again_from_the_lsqr_start_where_it_misses_its_goal(moebius, monkeypatch):
    """Where LM stage (2) does not reach its goal from the truncated start, it runs again from the LSQR
    start: the result and its records as without the option (forced here: a truncated start far off)."""
    def far(Ps, F, ff, w):
        D1, D2 = initial_derivatives(Ps, F, 2, ff, w)
        return D1, D2 + 1e3, True
    monkeypatch.setattr(nst, "_truncated_start", far)
    new = _small_solve(moebius, 6.4e-5)
    _lsqr_start(monkeypatch)
    old = _small_solve(moebius, 6.4e-5)
    assert _key(new) == _key(old)
    assert _stages_text(new) == _stages_text(old)


def test_second_order_given_first_bit_for_bit(moebius):
    Ps, F = _start_of(moebius)
    D1, _ = initial_derivatives(Ps, F, 1, 0, Weights())
    for args in ((Ps, D1), (Ps[0], D1[0])):
        for kw in ({}, {"max_iterations": 50}, {"tol": 1e-8, "iterations_per_variable": 2}):
            assert np.array_equal(_second_order_given_first(*args, F, 0, Weights(), **kw),
                                  _old_second_order_given_first(*args, F, 0, Weights(), **kw))
    skew = random_skew_grid(4, 4, seed=2)
    X = skew.V[None] / 3.0
    D1s, _ = initial_derivatives(X, skew.F, 1, 1, Weights(fl2=0.5, fix=2.0))
    assert np.array_equal(_second_order_given_first(X, D1s, skew.F, 1, Weights(fl2=0.5, fix=2.0)),
                          _old_second_order_given_first(X, D1s, skew.F, 1, Weights(fl2=0.5, fix=2.0)))


def test_start_accelerations_option():
    assert SequenceOptions().start_accelerations == "lsqr"
    assert SequenceOptions(start_accelerations="truncated").start_accelerations == "truncated"
    with pytest.raises(MeshError):
        SequenceOptions(start_accelerations="svd")
