"""proofs/: every statement runs and shows what it claims (reduced sizes)."""
import json

import numpy as np
import pytest

import proofs
from proofs import ProofInputError, resolve_keys, run_statement
from proofs.record import ESTABLISHED, ERRATUM, ProofRecord


@pytest.fixture(scope="module")
def rec():
    cache = {}

    def get(key):
        if key not in cache:
            cache[key] = run_statement(key, reduced=True)
        return cache[key]
    return get


def test_shape_of_F_printed_C4_is_the_B02_B20_swap(rec):
    r = rec("F-shape")
    assert r.status == ERRATUM
    assert r.fact("deg_w_F") == 4 and r.fact("deg_v_F") == 4 and r.fact("odd_monomials") == 0
    assert r.fact("algebra_equals_sympy") and r.fact("algebra_equals_flint") and r.fact("closed_form_ok")
    assert r.fact("printed_is_B02_B20_swap")
    assert r.fact("n_term_differences") == 12
    assert r.fact("computed_zero_at_lemma_point") and not r.fact("printed_zero_at_lemma_point")
    assert any("T_2(v, z)" in e.corrected for e in r.errata)


def test_lemma_A1_and_D4_analogue(rec):
    r = rec("A.1")
    assert r.status == ESTABLISHED
    assert r.fact("C4_locus") == ("A02", "B00", "B20") and r.fact("C4_locus_proved")
    assert r.fact("D4_locus") == ("D20", "C02", "C00") and r.fact("D4_locus_proved")
    assert r.fact("C4_powers") == (2, 2, 2)


def test_H_degree_parity_and_skew(rec):
    r = rec("H-degree")
    assert r.status == ESTABLISHED
    assert set(r.fact("planar_deg_H_instances")) == {32}
    assert set(r.fact("planar_odd_coeffs_instances")) == {0}
    assert set(r.fact("skew_deg_H_instances")) == {32}
    assert min(r.fact("skew_odd_coeffs_instances")) > 0
    assert len(r.fact("skew_mesh_odd_certain")) > 0
    assert r.fact("planar_relations_symmetric") and not r.fact("skew_relations_symmetric")
    assert r.fact("generic_res_even") and r.fact("generic_res_bidegree") == ((4, 4),)


def test_sample_counts_match_paper_and_theorem32(rec):
    r = rec("N-table")
    assert r.status == ESTABLISHED
    assert r.fact("N_planar_0") == (25, 17) and r.fact("N_planar_1") == (17, 9) and r.fact("N_planar_2") == (14, 6)
    assert r.fact("N_skew_0") == (49, 33)
    assert r.fact("bad_planar") == 8 and r.fact("bad_skew") == 16


def test_sample_counts_catch_a_wrong_derivation(monkeypatch):
    from algebra import theorem32
    from proofs import sample_counts
    wrong = dict(theorem32.LEADING_CONDITIONS)
    wrong["(34) C4(v)"] = 2            # a wrong degree in algebra's derivation ...
    monkeypatch.setattr(theorem32, "LEADING_CONDITIONS", wrong)
    assert sample_counts.prove().status == "refuted"    # ... is caught


def test_tangency_double_root(rec):
    r = rec("A.4")
    assert r.status == ESTABLISHED
    assert r.fact("detJ_zero") and r.fact("rank_J") == 3 and r.fact("H_nonzero")
    assert r.fact("mult_v0") == 2 and r.fact("mult_minus_v0") == 2 and r.fact("tangent")
    assert r.fact("leading_nonzero")
    assert r.fact("control_mult_v0") == 1 and not r.fact("control_detJ_zero")


def test_second_order_triple_root(rec):
    """Issue 9 item 8: a rational rigid 3x3, infinitesimally flexible of order 2 at a
    configuration that is a root of H of multiplicity exactly 3 (Prop. A.4's
    3(N - 8) >= 17); the 1st-order control is a double root."""
    r = rec("A.4-2")
    assert r.status == ESTABLISHED
    assert r.fact("detJ_zero") and r.fact("rank_J") == 3 and r.fact("second_order")
    assert r.fact("H_nonzero") and r.fact("mult_v0") == 3 and r.fact("mult_minus_v0") == 3
    assert r.fact("leading_nonzero") and r.fact("star_real") and r.fact("star_arb")
    assert r.fact("control_second_order") is False and r.fact("control_mult_v0") == 2


def test_second_order_osculation_is_exact():
    """The construction's own step: the chain w -> z -> v -> u and T4 agree to h^2
    (T4(w0 + h, u(h)) has no h^0, h^1, h^2 terms) and T4's star is real."""
    import flint
    from proofs.second_order import build_second_order_example, chain_expansion
    from algebra.bricard import evaluate_relation
    T, X, info = build_second_order_example(3, 2)
    u0, u1, u2 = chain_expansion(T[:3], X)
    def r(h):
        return evaluate_relation(T[3], X[0] + h, u0 + u1 * h + u2 * h * h)
    for h in (flint.fmpq(1, 10**5), flint.fmpq(-1, 10**5)):
        ratio = r(h) / r(h / 10)            # exactly cubic: 1000 up to O(h)
        assert flint.fmpq(990) < ratio < flint.fmpq(1010)
    assert info["cos2_a3"] < 1 and info["arb_star"]


def test_appendix_B_reconstruction(rec):
    r = rec("B")
    assert r.status == ERRATUM and len(r.errata) == 4
    assert r.fact("exact_H_zero") and r.fact("exact_constraints") and not r.fact("exact_F_zero")
    assert r.fact("exact_C4_nonzero") and r.fact("exact_flex_v_values") >= 5
    assert max(r.fact("newton_residuals")) < 1e-12 and max(r.fact("newton_H_max")) < 1e-9
    assert r.fact("polished_H_max") < 1e-40
    assert r.fact("random_H_nonzero")
    assert r.fact("control_linear_H_nonzero") and r.fact("control_printed_H_nonzero")
    assert r.fact("control_vertex_H_nonzero")
    assert r.fact("coords_fold_err") < 1e-9 and r.fact("coords_relation_err") < 1e-9 and r.fact("coords_isometry") < 1e-9


def test_known_classes(rec):
    r = rec("classes")
    assert r.status == ESTABLISHED
    assert r.fact("iso_H_support") == (16,) and r.fact("iso_condition_matches")
    assert r.fact("anti_H_support") == (16,) and r.fact("anti_condition_matches")
    assert r.fact("Voss_H_zero") and r.fact("Voss_control_support") == (16,)
    assert r.fact("flat-foldable_H_zero") and r.fact("flat-foldable_control_support") == (16,)
    assert r.fact("miura_formal_F_zero") and r.fact("miura_condition") == "0"
    assert not r.fact("miura_control_condition_zero") and r.fact("miura_control_flex_v_values") == 0
    assert r.fact("tnet_formal_H_zero") and r.fact("tnet_true_H_zero") and r.fact("tnet_F_factors") == ("w - v",)
    assert r.fact("tnet_control_formal_H_zero") and not r.fact("tnet_control_true_H_zero")
    assert r.fact("tnet_flex_residual") < 1e-12 < r.fact("tnet_control_flex_residual")


def test_prop22_miura(rec):
    r = rec("2.2")
    assert r.status == ESTABLISHED
    assert r.fact("miura_isometry") < 1e-12 and r.fact("miura_fold_change") > 0.1
    assert r.fact("broken_2_3") == ((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (2, 1), (2, 2))
    assert r.fact("corner_2_3") == ((2, 0),)
    assert r.fact("broken_0_2") == ((0, 0), (0, 1)) and r.fact("corner_0_2") == ((0, 2),)


def test_resolve_keys_and_record_validation():
    assert resolve_keys(None) == proofs.statement_keys()
    assert resolve_keys(["b", "A.1"]) == ("A.1", "B")
    with pytest.raises(ProofInputError):
        resolve_keys(["A.9"])
    with pytest.raises(ValueError):
        ProofRecord("k", "t", "s", "src", "c", (), "maybe", ())


def test_meshbuild_roundtrip_and_newton():
    from algebra.bricard import submesh_fold_tangents, submesh_relations
    from algebra.domains import FLOAT
    from proofs.appendix_b import constraints, regularised_newton
    from proofs.meshbuild import planar_3x3
    from proofs.tangency import build_example, cs_from_tan_half
    T, X, info = build_example(7, False)
    sec = []
    for k in range(4):
        c3 = float(info["corner_cos"][k])
        sec.append([tuple(map(float, cs_from_tan_half(info["central"][k]))),
                    tuple(map(float, cs_from_tan_half(info["side"][k][0]))), (c3, (1 - c3 * c3) ** 0.5),
                    tuple(map(float, cs_from_tan_half(info["side"][k][1])))])
    P = planar_3x3(sec, [float(x) for x in X])
    Q = [tuple(p) for p in P]
    assert np.allclose([float(x) for x in submesh_fold_tangents(FLOAT, Q)], [float(x) for x in X], atol=1e-12)
    S = submesh_relations(FLOAT, Q)
    assert max(abs(float(S.T[k][i][j]) - float(T[k][i][j])) for k in range(4) for i in range(3) for j in range(3)) < 1e-12
    x, it, res = regularised_newton(lambda y, m: constraints(y, m=m), np.random.default_rng(0).uniform(0.3, 2.8, 16))
    assert res < 1e-12 and it < 30


def test_cli_proofs(tmp_path, capsys):
    from qmm.cli import main
    out = tmp_path / "p.json"
    md = tmp_path / "p.md"
    rc = main(["proofs", "--only", "A.1,N-table", "--json", str(out), "--report", str(md), "--quiet"])
    assert rc == 0
    data = json.loads(out.read_text())
    assert [r["key"] for r in data["records"]] == ["A.1", "N-table"]
    assert "Groebner" in md.read_text()
    assert "established" in capsys.readouterr().out
    assert main(["proofs", "--only", "nope"]) == 2


@pytest.mark.slow
def test_all_statements_full_size():
    records = proofs.run_all()
    assert [r.key for r in records] == list(proofs.statement_keys())
    assert all(proofs.is_success(r.status) for r in records)
    b = next(r for r in records if r.key == "B")
    assert b.fact("newton_converged") == 4          # all four kappa choices solved and flexible
