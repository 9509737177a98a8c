"""PipelineOptions.reuse_polish (dup8): the certified loop does not repeat the solver's own polish.

numeric.flexion's handle continuation and numeric.interpolation's closure interpolation polish their
sequence (M_0 held, the options the loop's polish uses, plus the handle) and stamp it
(numeric.polish.stamp_sequence: options, reference, freedom, converged, a digest of the arrays).  The
loop's polish of that exact array (qmm.pipelines.polishing.already_polished) is skipped and said so.
A repeat keeps the positions bit for bit (0 iterations) and only re-projects the derivatives
(rounding): with the option the certificate, verdict, N, E_max, defect and positions are the same
bits, the derivatives the solver polish's (equal to the repeat's to rounding).  Changed arrays,
other options, freedom or reference: polished as before.
"""
from __future__ import annotations

import dataclasses
import os
import sys
from dataclasses import replace

import numpy as np
import pytest

import numeric.catalog as cat
from numeric import MeshSequence
from numeric.polish import PolishOptions
from qmm.pipelines import PipelineOptions, certified_sequence
from qmm.pipelines.flexion import FlexRequest, certified_flexion
from qmm.pipelines.polishing import already_polished
from record_helpers import without_times

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))

#: the derivatives a repeat re-projects: equal to the skipped ones to rounding (measured 2e-16 .. 2.4e-14)
_ROUNDING = 1e-12
_REUSED = "input already polished by the solver's own polish"


def _inserted(seq):
    """The positions the loop's densify inserted (meta "inserted into gaps [g1, g2, ...]": gap g_k's new
    position is at g_k + 1 + k)."""
    note = seq.meta.get("densified", "")
    if "gaps [" not in note:
        return []
    gaps = sorted(int(g) for g in note.split("gaps [")[1].split("]")[0].split(",") if g.strip())
    return [g + 1 + k for k, g in enumerate(gaps)]


def _same_results(new, old):
    """Everything the loop certified is the same bits, but the positions a densify inserted after the skip:
    their Hermite midpoints read the velocities, which a repeat re-projects (rounding, notes/dup8.md), so
    they agree to rounding; the derivatives equal to rounding."""
    assert new.verdict == old.verdict and new.n_positions == old.n_positions
    assert new.e_max == old.e_max and new.defect == old.defect
    assert new.premises_hold == old.premises_hold and new.rests_on_defect == old.rests_on_defect
    P, Q = new.sequence.positions, old.sequence.positions
    differ = [i for i in range(len(Q)) if not np.array_equal(P[i], Q[i])]
    assert set(differ) <= set(_inserted(old.sequence)), differ
    assert np.abs(P - Q).max() <= _ROUNDING * np.abs(Q).max()
    for a, b in ((new.sequence.velocities, old.sequence.velocities),
                 (new.sequence.accelerations, old.sequence.accelerations)):
        assert np.abs(a - b).max() <= _ROUNDING * np.abs(b).max()
    a, b = (without_times(dataclasses.asdict(r.certificate)) for r in (new, old))
    # the one field that reads the derivatives' residual: "derivatives satisfy (15) to 9.5e-16: order 2"
    # (the repeat's re-projected derivatives: 1.0e-15 on the voss net); the order it concludes the same
    na, nb = (d["theorem_3_2"].pop("order_note") for d in (a, b))
    assert na.split(": ")[-1] == nb.split(": ")[-1] and na.split(" to ")[0] == nb.split(" to ")[0]
    if differ:
        # fields read off the inserted positions' coordinates, which agree to rounding (above): the rms
        # isometry error E_2 and the collision check's closest approach (its gap to rounding; a tie of two
        # positions' gaps may fall on either).  Since numeric.densify's midpoints start near the flexion
        # (dens9: one Gauss-Newton step instead of two), the polish no longer washes the start's rounding out.
        e2a, e2b = a["isometry"].pop("E_2"), b["isometry"].pop("E_2")
        # E_2 is a relative length error, an rms of rounding-sized errors (2.5e-16): positions that agree to
        # _ROUNDING relative move it by at most that much (absolutely)
        assert abs(e2a - e2b) <= _ROUNDING and max(e2a, e2b) <= new.e_max
        ca = a["collisions"].pop("closest_approach", None)
        cb = b["collisions"].pop("closest_approach", None)
        assert (ca is None) == (cb is None)
        if ca is not None:
            assert abs(ca["gap"] - cb["gap"]) <= _ROUNDING * max(abs(cb["gap"]), 1.0)
            assert abs(ca["position"] - cb["position"]) <= 1
    assert a == b
    assert [r.n_positions for r in new.rounds] == [r.n_positions for r in old.rounds]


def _reuse_notes(pr):
    return [n for n in pr.notes if _REUSED in n]


@pytest.fixture(scope="module")
def voss_handle():
    seq = cat.get("voss_net", seed=3, n_positions=1)
    req = FlexRequest("handle", n_positions=20)
    return [certified_flexion(seq, req, PipelineOptions(reuse_polish=r)) for r in (False, True)]


def test_handle_flexion_of_a_voss_net_skips_the_repeat(voss_handle):
    old, new = voss_handle
    assert old.solver.sequence.meta["polish_stamp"].handle
    _same_results(new.pipeline, old.pipeline)
    assert new.pipeline.verdict == "flexible"
    assert len(_reuse_notes(new.pipeline)) == 1 and "N = 20" in _reuse_notes(new.pipeline)[0]
    assert "plus its handle constraint" in _reuse_notes(new.pipeline)[0]
    assert not _reuse_notes(old.pipeline)
    assert new.pipeline.stages["polish"].iterations == 0 and new.pipeline.stages["polish"].calls == 1


def test_interpolation_skips_at_the_solver_array_not_at_the_densified_one():
    seq = cat.get("rigid_skew", seed=7, n_positions=2)       # qmm catalog rigid_skew --set seed=7 -n 2
    req = FlexRequest("interpolate", n_positions=10)
    old, new = (certified_flexion(seq, req, PipelineOptions(reuse_polish=r)).pipeline for r in (False, True))
    _same_results(new, old)
    # the loop densified N = 10 -> 11: that sequence (new positions) is polished as before
    assert old.n_positions == new.n_positions == 11 and new.stages["polish"].calls == 2
    notes = _reuse_notes(new)
    assert len(notes) == 1 and notes[0].startswith("polish at N = 10:")


@pytest.mark.parametrize("row", ["22"])
def test_flex_row(row):
    import flex_table1 as ft
    kind, data = ft.starts()[row]
    res = ft.run_row(kind, data)
    old, new = (certified_sequence(res.sequence, PipelineOptions(reuse_polish=r), reference=int(res.reference))
                for r in (False, True))
    _same_results(new, old)
    assert len(_reuse_notes(new)) == 1 and not _reuse_notes(old)


def test_no_skip_where_array_options_freedom_or_reference_differ(voss_handle):
    seq = voss_handle[0].solver.sequence
    ref = int(voss_handle[0].solver.reference)
    opts = PolishOptions(dense_qr=True)
    assert already_polished(seq, ref, opts, False)
    # one coordinate one ulp away: another array
    P = np.array(seq.positions)
    P[3, 5, 1] = np.nextafter(P[3, 5, 1], np.inf)
    moved = MeshSequence(P, seq.faces, seq.grid_shape, velocities=seq.velocities,
                         accelerations=seq.accelerations, meta=dict(seq.meta))
    assert already_polished(moved, ref, opts, False) == ""
    V = np.array(seq.velocities)
    V[1, 2, 0] = np.nextafter(V[1, 2, 0], np.inf)
    dv = MeshSequence(seq.positions, seq.faces, seq.grid_shape, velocities=V,
                      accelerations=seq.accelerations, meta=dict(seq.meta))
    assert already_polished(dv, ref, opts, False) == ""
    assert already_polished(seq, ref, PolishOptions(dense_qr=False), False) == ""
    assert already_polished(seq, ref, replace(opts, order=1), False) == ""
    assert already_polished(seq, ref, replace(opts, emax_goal=opts.emax_goal / 10), False) == ""
    assert already_polished(seq, ref, PolishOptions(dense_qr=False), True) == ""
    assert already_polished(seq, (ref + 1) % seq.n_positions, opts, False) == ""
    unconverged = dict(seq.meta, polish_stamp=replace(seq.meta["polish_stamp"], converged=False))
    bad = MeshSequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities,
                       accelerations=seq.accelerations, meta=unconverged)
    assert already_polished(bad, ref, opts, False) == ""
    unstamped = MeshSequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities,
                             accelerations=seq.accelerations)
    assert already_polished(unstamped, ref, opts, False) == ""
