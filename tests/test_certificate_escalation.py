"""algebra.certificate: conditions undecided in binary64 balls are retried in arb, at most
MAX_ESCALATED_SUBMESHES of them, and the certificate says how many the cap left undecided."""
import numeric.catalog as cat
import algebra.certificate as certificate
from algebra.records import CertifyOptions
from algebra.tolerances import DEFAULT_ISO_TOL, DEFAULT_PLANAR_TOL, DEFAULT_TOL, MAX_ESCALATED_SUBMESHES


def _miura():
    # Miura-ori's A22 = A20 = 0 at every vertex: with data balls of 1e-9 the conditions stay undecided
    seq = cat.get("miura_ori", rows=5, cols=5, n_positions=5)
    return seq.positions, seq.faces, seq.grid_shape


def test_escalation_is_counted_and_the_cap_reported(monkeypatch):
    P, F, gs = _miura()
    c = certificate.certify_sequence(P, F, gs, data_tol=1e-9)
    esc = c.theorem_3_2["arb_escalation"]
    n = esc["undecided_in_binary64"]
    assert n == len(c.submeshes) == 9                   # 5 x 5 faces: 3 x 3 submeshes, all undecided
    assert esc == {"undecided_in_binary64": n, "retried_in_arb": n, "max_retried": MAX_ESCALATED_SUBMESHES,
                   "left_undecided_by_cap": 0}
    assert "more left undecided" not in c.arithmetic
    monkeypatch.setattr(certificate, "MAX_ESCALATED_SUBMESHES", 1)
    capped = certificate.certify_sequence(P, F, gs, data_tol=1e-9)
    esc = capped.theorem_3_2["arb_escalation"]
    assert (esc["retried_in_arb"], esc["left_undecided_by_cap"], esc["max_retried"]) == (1, n - 1, 1)
    assert f"({n - 1} more left undecided: at most 1 are retried)" in capped.arithmetic
    assert any("not retried in arb" in r for r in capped.theorem_3_2["reasons"])
    # the cap changes what is reported, never the verdict of the defect
    assert capped.verdict == c.verdict and capped.flexibility_defect == c.flexibility_defect


def test_options_default_to_the_named_tolerances():
    o = CertifyOptions()
    assert (o.tol, o.iso_tol, o.planar_tol, o.data_tol, o.length) == (DEFAULT_TOL, DEFAULT_ISO_TOL,
                                                                      DEFAULT_PLANAR_TOL, None, None)
    P, F, gs = _miura()
    c = certificate.certify_sequence(P[:2], F, gs)
    assert c.tol == DEFAULT_TOL and c.isometry["iso_tol"] == DEFAULT_ISO_TOL
