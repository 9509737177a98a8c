"""The certificate reads straight (issue 9 item 6): the JSON and the Markdown say that
Theorem 3.2's premises are checked at the data's precision and the defect at --tol."""
import json

import numeric.catalog as cat
from algebra import report
from algebra.certificate import certify_sequence


def _cert(seq):
    return certify_sequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities)


def test_flexible_with_premises_states_both_hold():
    c = _cert(cat.get("translational_net"))
    t = json.loads(report.to_json(c))["theorem_3_2"]
    assert c.verdict == "flexible" and t["premises_hold"]
    assert "data's precision" in t["precision_relation"] and "Both hold" in t["precision_relation"]


def test_rigid_with_premises_is_not_a_contradiction():
    c = _cert(cat.get("rigid_skew", rows=3, cols=3, seed=2, mode="rigid_motions"))
    rel = c.theorem_3_2["precision_relation"]
    assert c.verdict == "rigid"
    assert f"tol {c.tol:.1e} rad" in rel
    if c.theorem_3_2["premises_hold"]:
        assert "concludes nothing" in rel
    md = report.to_markdown(c)
    assert "checked at the data's precision" in md and rel in md


def test_flexible_without_premises_rests_on_the_defect():
    c = _cert(cat.get("miura_ori", n_positions=6))
    assert c.verdict == "flexible" and not c.theorem_3_2["premises_hold"]
    assert "rests on the defect" in c.theorem_3_2["precision_relation"]
