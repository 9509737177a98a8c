"""Count first from the certificate's own setup stage (coll9): algebra.certificate.certificate_setup.

qmm.pipelines.certified._count_first used to re-derive the face kind (face_planarity of every position at
DEFAULT_PLANAR_TOL) and the infinitesimal order (algebra.derivatives.infinitesimal_order) with the same
calls the certificate's setup makes; it now calls the setup itself.  The setup entry point must give what
certify_sequence's setup stage gives, and the pipeline's result must be the one main fd58708's
_count_first (written out below, verbatim) gave: every field but the clocks.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time

import numpy as np
import pytest

from algebra.certificate import _setup, certificate_setup, certify_sequence
from algebra.records import CertifyOptions
from numeric.catalog import t_net, voss_net
from qmm.pipelines import PipelineOptions, certified_sequence
from record_helpers import without_times

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))


def _old_count_first(loop, seq, ref):
    """main fd58708's qmm.pipelines.certified._count_first, verbatim (the oracle)."""
    from algebra.derivatives import infinitesimal_order
    from algebra.errors import AlgebraInputError
    from algebra.isometry import face_planarity
    from algebra.submeshes import find_submeshes
    from algebra.theorem32 import samples_required
    from algebra.tolerances import DEFAULT_PLANAR_TOL
    from qmm.pipelines.certified import _densified, _is_irregular
    o = loop.options
    if _is_irregular(seq):
        return seq, ref
    try:
        if find_submeshes(seq.faces, seq.n_vertices, seq.grid_shape).index.shape[0] == 0:
            return seq, ref
    except AlgebraInputError:
        return seq, ref
    P = np.asarray(seq.positions, dtype=np.float64)
    plan = max(float(np.max(face_planarity(X, seq.faces))) for X in P)
    faces = "planar" if plan <= DEFAULT_PLANAR_TOL else "skew"
    order, _ = infinitesimal_order(P, seq.faces, seq.velocities, seq.accelerations, o.iso_tol)
    bound = samples_required(faces, int(order), generic=True)
    n0 = seq.n_positions
    if n0 >= bound.N or bound.N > o.max_positions:
        return seq, ref
    t0 = time.perf_counter()
    out, ref = _densified(seq, ref, bound.N, None, o)
    loop.stages["densify"] = loop.stages["densify"].plus(time.perf_counter() - t0)
    loop.notes.append(f"densified N = {n0} -> {bound.N} before the first certificate (count first): "
                      f"{bound.statement}; a certificate at N = {n0} could not meet it")
    loop.say(f"count first: densify N = {n0} -> {bound.N} ({bound.statement})")
    if o.polish:
        out, _ = loop.polish(out, ref)
    return out, ref


def _record(pr):
    d = pr.to_dict()
    d["stages"] = {k: {f: v for f, v in s.items() if f != "seconds"} for k, s in d["stages"].items()}
    d["certificate"] = None if pr.certificate is None else without_times(dataclasses.asdict(pr.certificate))
    return d


def _assert_same_result(a, b):
    assert _record(a) == _record(b)
    for f in ("positions", "velocities", "accelerations"):
        x, y = getattr(a.sequence, f), getattr(b.sequence, f)
        assert (x is None and y is None) or np.array_equal(x, y)


@pytest.fixture(scope="module")
def row17a():
    import table1
    return table1.build_rows(["17a"])[0]


def _with_old(monkeypatch, run):
    import qmm.pipelines.certified as C
    new = run()
    monkeypatch.setattr(C, "_count_first", _old_count_first)
    old = run()
    monkeypatch.undo()
    return new, old


def test_17a_count_first_result_as_before(row17a, monkeypatch):
    opts = PipelineOptions(count_first=True)
    new, old = _with_old(monkeypatch, lambda: certified_sequence(row17a.seq, opts, reference=row17a.reference))
    _assert_same_result(new, old)
    assert [r.n_positions for r in new.rounds] == [11] and new.verdict == "flexible" and new.premises_hold


@pytest.mark.parametrize("make", [lambda: voss_net(3, 3, seed=0, n_positions=4),      # densified to 6
                                  lambda: t_net(3, 4, seed=2, n_positions=7)])         # already at the count
def test_other_meshes_count_first_result_as_before(make, monkeypatch):
    seq = make()
    opts = PipelineOptions(count_first=True, collisions=False)
    new, old = _with_old(monkeypatch, lambda: certified_sequence(seq, opts))
    _assert_same_result(new, old)


def test_setup_entry_point_is_the_certificates_setup(row17a):
    seq = row17a.seq
    inp = certificate_setup(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities,
                            accelerations=seq.accelerations)
    ref = _setup(seq.positions, seq.faces, seq.grid_shape, seq.velocities, seq.accelerations, CertifyOptions())
    assert np.array_equal(inp.P, ref.P) and np.array_equal(inp.F, ref.F) and np.array_equal(inp.planarity,
                                                                                             ref.planarity)
    assert (inp.faces_kind, inp.order, inp.order_note) == (ref.faces_kind, ref.order, ref.order_note)
    assert np.array_equal(inp.sub.index, ref.sub.index)
    assert repr(inp.iso) == repr(ref.iso) and np.array_equal(inp.iso.E_max_per_position, ref.iso.E_max_per_position)
    cert = certify_sequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities,
                            accelerations=seq.accelerations)
    assert cert.faces == inp.faces_kind == "skew" and cert.planarity == float(inp.planarity.max())
    assert inp.order == 2


def test_setup_entry_point_refuses_bad_input():
    from algebra.errors import AlgebraInputError
    seq = voss_net(3, 3, seed=0, n_positions=3)
    with pytest.raises(AlgebraInputError):
        certificate_setup(seq.positions, seq.faces, iso_tol=-1.0)
    with pytest.raises(AlgebraInputError):
        certificate_setup(seq.positions, seq.faces, velocities=np.zeros((2, 3)))
