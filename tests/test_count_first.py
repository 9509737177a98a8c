"""PipelineOptions.count_first (loop8): densify to Theorem 3.2's count before the first certificate.

Row 17a (a random skew mesh interpolated at N = 4, no producer): its first certificate at N = 4 only asks
for N >= 11 (order 2, skew faces).  With ``count_first`` the loop densifies the same polished N = 4
sequence to 11 before certifying, so the final sequence and its certificate are the same bit for bit
and one certificate is saved; the rounds list only the certificates that ran, the notes say why N grew.
"""
from __future__ import annotations

import dataclasses
import os
import sys

import numpy as np
import pytest

from algebra.theorem32 import samples_required
from numeric.catalog import strip_2xn, voss_net
from qmm.pipelines import PipelineOptions, certified_sequence
from record_helpers import without_times

sys.path.insert(0, os.path.join(os.path.dirname(__file__), os.pardir, "benchmarks"))

@pytest.fixture(scope="module")
def row17a():
    import table1
    return table1.build_rows(["17a"])[0]


def test_count_first_17a_same_certificate_one_round_fewer(row17a):
    seq = row17a.seq
    old = certified_sequence(seq, PipelineOptions(), reference=row17a.reference)
    new = certified_sequence(seq, PipelineOptions(count_first=True), reference=row17a.reference)
    # the old loop: N = 4 certified, asked for 11, densified, certified again
    assert [r.n_positions for r in old.rounds] == [4, 11]
    assert old.rounds[0].action == "densify to N = 11"
    count = samples_required("skew", 2, generic=True).N
    assert count == 11
    # the new loop: the one certificate at the count
    assert [r.n_positions for r in new.rounds] == [11]
    assert {**new.rounds[0].to_dict(), "index": 1} == old.rounds[1].to_dict()
    assert any(n.startswith("densified N = 4 -> 11 before the first certificate") for n in new.notes)
    for a, b in ((new.sequence.positions, old.sequence.positions),
                 (new.sequence.velocities, old.sequence.velocities),
                 (new.sequence.accelerations, old.sequence.accelerations)):
        assert np.array_equal(a, b)
    assert new.verdict == old.verdict == "flexible" and new.premises_hold and old.premises_hold
    assert new.e_max == old.e_max and new.defect == old.defect and new.n_positions == 11
    assert (without_times(dataclasses.asdict(new.certificate))
            == without_times(dataclasses.asdict(old.certificate)))


def test_count_first_table1_uses_it_for_17a_only():
    import table1
    assert table1.COUNT_FIRST_ROWS == frozenset({"17a"})


def test_count_first_degenerate_mesh_without_producer_is_stated():
    """A Voss net (degenerate: its genericity is not certified) without a producer: the option
    certifies the longer sequence (planar faces, order 2: N >= 6) and says so; off, N stays 4."""
    seq = voss_net(3, 3, seed=0, n_positions=4)
    off = certified_sequence(seq, PipelineOptions(collisions=False))
    on = certified_sequence(seq, PipelineOptions(collisions=False, count_first=True))
    assert off.n_positions == 4 and off.verdict == "flexible"
    n = samples_required("planar", 2, generic=True).N
    assert on.n_positions == n and on.verdict == "flexible"
    assert [r.n_positions for r in on.rounds] == [n]
    assert any(f"-> {n} before the first certificate" in s for s in on.notes)


def test_count_first_no_submesh_unchanged():
    """A 2 x n strip has no 3x3 submesh: Theorem 3.2 is not needed, nothing is densified."""
    seq = strip_2xn(4, seed=1, n_positions=4)
    off = certified_sequence(seq, PipelineOptions(collisions=False))
    on = certified_sequence(seq, PipelineOptions(collisions=False, count_first=True))
    assert on.n_positions == off.n_positions == 4
    assert not any("before the first certificate" in s for s in on.notes)
    assert np.array_equal(on.sequence.positions, off.sequence.positions)
    assert on.verdict == off.verdict
