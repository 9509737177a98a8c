"""qmm.pipelines: certify in the loop (issue 9 item 3) -- the library, without the CLI."""
import json

import numpy as np

import numeric.catalog as cat
from numeric import MeshSequence
from qmm.pipelines import NOT_CERTIFIED, PipelineOptions, certified_sequence
from qmm.pipelines.output import certificate_path, pipeline_json

NO_POLISH = PipelineOptions(polish=False)


def test_producer_densifies_to_theorem_count():
    """A generic class (translational net) at N = 4: flexible, but below Theorem 3.2's count;
    the loop asks the exact flexion for more positions until the premises hold."""
    def produce(n):
        return cat.get("translational_net", n_positions=n)
    r = certified_sequence(produce(4), NO_POLISH, producer=produce)
    assert r.verdict == "flexible" and r.premises_hold and r.generic_premises
    assert r.rounds[0].n_positions == 4 and not r.rounds[0].premises_hold
    assert r.n_positions > 4 and r.certificate.n_positions == r.n_positions
    assert r.certificate.theorem_3_2["N_given"] == r.n_positions
    assert r.stages["certify"].calls == len(r.rounds) >= 2


def test_degenerate_class_rests_on_the_defect():
    """Miura-ori: genericity is not certified (A22 = A20 = 0): more positions cannot help."""
    def produce(n):
        return cat.get("miura_ori", n_positions=n)
    r = certified_sequence(produce(4), NO_POLISH, producer=produce)
    assert r.verdict == "flexible" and not r.premises_hold
    assert "genericity" in r.rests_on_defect and r.n_positions == 4 and len(r.rounds) == 1
    assert "rests on the defect" in r.summary()


def test_rigid_control_is_never_called_flexible():
    seq = cat.get("rigid_skew", rows=3, cols=3, seed=3, mode="noisy", n_positions=5)
    r = certified_sequence(seq, NO_POLISH)
    assert r.verdict == "rigid" and not r.is_flexible
    assert r.summary().startswith("verdict rigid") and r.stop.startswith("stop:")


def test_no_certify_and_irregular_meshes_are_not_certified():
    seq = cat.get("miura_ori", n_positions=3)
    r = certified_sequence(seq, PipelineOptions(certify=False, polish=False))
    assert r.verdict == NOT_CERTIFIED and r.certificate is None and not r.rounds
    star = cat.vertex_star(6, seed=1, planar=False, n_positions=4)
    r = certified_sequence(star, NO_POLISH)
    assert r.verdict == NOT_CERTIFIED and r.infinitesimal["irregular_vertices"] == 1
    assert r.infinitesimal["n_nontrivial"] >= 1 and "Prop. 2.2" in r.notes[-1]


def test_json_record_matches_the_summary(tmp_path):
    seq = cat.get("voss_net", n_positions=4)
    base = np.array(seq.positions[0])
    r = certified_sequence(seq, NO_POLISH, base=base)
    d = json.loads(pipeline_json(r, {"command": "test"}))
    assert d["verdict"] == r.verdict == d["certificate"]["verdict"]
    assert d["n_positions"] == r.n_positions and d["summary"] == r.summary()
    assert d["base_distance"] == 0.0 and not d["base_moved"] and "base = input" in r.summary()
    assert d["input_length_error"] < 1e-12
    assert certificate_path(tmp_path / "a.npz").name == "a.certificate.json"
    moved = MeshSequence(seq.positions + 1e-3, seq.faces, seq.grid_shape)
    r2 = certified_sequence(moved, NO_POLISH, base=base)
    assert r2.base_moved and "base moved" in r2.summary()


def test_handle_targets_within_reach():
    """The retry's targets: the symmetric split of numeric.flexion.handle_distances, and one side
    only when the other is dropped (M_0 at an end of the sweep)."""
    from numeric.flexion import handle_distances
    from qmm.pipelines.flexion import _targets
    for n in (3, 6, 20):
        want, ref = handle_distances(2.0, n, 0.05)
        assert np.allclose(_targets(2.0, n, 0.05, 0.05), np.delete(want, ref))
    up = _targets(2.0, 6, 0.0, 0.03)
    assert up.size == 5 and np.all(up > 2.0) and np.isclose(up.max(), 2.06)
    both = _targets(2.0, 11, 0.05, 0.01)
    assert both.size == 10 and (both > 2.0).sum() < (both < 2.0).sum()
