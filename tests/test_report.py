"""algebra.report: JSON, Markdown and the summary line of certificate records (built directly)."""
import json
import math

from algebra.records import Certificate, SubmeshCertificate
from algebra.report import summary_line, to_json, to_markdown


def _sub(origin, defect, lower, status, **kw):
    base = dict(origin=origin, central_face=4, vertices=tuple(range(16)), defect=defect, defect_lower=lower,
                defect_estimate=0.5 * (defect + lower) if math.isfinite(defect) else float("nan"),
                defect_status=status, dropped_relation="T2",
                chain={"range": [-0.3, 0.3], "reach": [0.3, 0.3], "stop": [], "points": 12, "certified": 12},
                bricard_residual=1e-16, self_check=2e-16, property_A="certified",
                genericity={"(29) A22,B22,C22,D22 != 0": "certified"}, n_good_samples=20,
                H={"degree_bound": 32, "degree": 30, "normalized_size": 1e-3, "odd_part_relative": 0.0}, note="")
    base.update(kw)
    return SubmeshCertificate(**base)


def _float_cert(subs, verdict="rigid", proof="interval"):
    return Certificate(
        verdict=verdict, proof=proof, reasons=("because",), mode="float", faces="planar", planarity=1e-17,
        n_positions=20, n_vertices=16, n_faces=9, grid_shape=(4, 4), tol=1e-8,
        isometry={"E_2": 1e-16, "E_max": 5e-16, "orientation_flips": 0, "iso_tol": 1e-6},
        flexibility_defect=max(s.defect for s in subs), flexibility_defect_lower=max(s.defect_lower for s in subs),
        theorem_3_2={"N_required": 17, "N_required_generic": 9, "N_given": 20, "N_good_min": 20, "order": 1,
                     "order_note": "velocities", "bound": "Prop. A.4", "property_A": "certified",
                     "genericity": {"(29) A22,B22,C22,D22 != 0": "certified"}, "premises_hold": True,
                     "reasons": []},
        submeshes=tuple(subs), arithmetic="binary64 balls", timings={"total": 0.1})


def test_json_is_strict_and_round_trips():
    c = _float_cert([_sub((0, 0), float("inf"), 2e-3, "above_tol"), _sub((0, 1), 1e-12, 0.0, "below_tol")])
    text = to_json(c)                                 # allow_nan=False: raises on a NaN or inf left in
    d = json.loads(text)
    assert d == c.to_dict()
    assert d["flexibility_defect"] == "inf" and d["submeshes"][0]["defect"] == "inf"
    assert d["submeshes"][0]["defect_estimate"] is None          # NaN -> null
    assert d["grid_shape"] == [4, 4] and d["theorem_3_2"]["N_required"] == 17


def test_summary_line_and_markdown_of_a_float_certificate():
    c = _float_cert([_sub((0, 0), float("inf"), 2e-3, "above_tol"), _sub((1, 0), 1e-12, 0.0, "below_tol")])
    line = summary_line(c)
    assert line.startswith("rigid (interval); planar faces; 2 submeshes")
    # a rigid verdict rests on the lower bound; an infinite upper bound is never printed beside a verdict (issue 10)
    assert "defect >= 2.00e-03 rad (tol 1e-08)" in line and "N = 20" in line and "premises hold" in line
    assert "inf" not in line
    md = to_markdown(c, title="T")
    assert md.startswith("# T\n") and "**Verdict: rigid** (proof: interval)" in md and "- because" in md
    rows = [l for l in md.splitlines() if l.startswith("| (")]
    assert len(rows) == 2 and "above_tol" in rows[0] and "2.00e-03 .. not certified" in rows[0]
    assert "verdict rests on | defect >= 2.00e-03 rad" in md
    assert "| (1, 0) | 0 .. 1.00e-12 | below_tol | T2 |" in rows[1]
    assert "**premises hold: True**" in md


def test_exact_certificate_rendering():
    s = _sub((0, 0), 0.0, 0.0, "exact", H={"degree_bound": 32, "degree": -1, "is_zero": True,
                                           "has_odd_powers": False})
    c = Certificate(verdict="flexible", proof="exact", reasons=("H == 0",), mode="exact", faces="planar",
                    planarity=0.0, n_positions=0, n_vertices=16, n_faces=9, grid_shape=(4, 4), tol=0.0,
                    isometry={"E_2": 0.0, "E_max": 0.0, "orientation_flips": 0}, flexibility_defect=0.0,
                    flexibility_defect_lower=0.0, theorem_3_2={"bound": "not used: exact H", "genericity": {},
                                                               "premises_hold": True, "reasons": []},
                    submeshes=(s,), arithmetic="exact rationals")
    assert summary_line(c) == "flexible (exact); planar faces; 1 submeshes; H == 0 for all"
    md = to_markdown(c)
    assert "| (0, 0) | True | -1 | False |" in md and "E_max" not in md.split("## Theorem 3.2")[0]
