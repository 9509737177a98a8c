"""algebra.theorem32: the sample bounds of Theorem 3.2 against the paper's numbers (Props. A.3-A.5)."""
import pytest

from algebra.theorem32 import (bad_sample_count, bound_table, degree_bound_H, effective_premise,
                               samples_required, zeros_forcing_zero)

# (faces, infinitesimal order) -> (N for any samples, N for generic samples), as printed in the paper:
# Theorem 3.2 / Prop. A.3 (25, 17), Prop. A.4 (17, 9 first order; 14, 6 second order), Prop. A.5 (49, 33)
PAPER = {("planar", 0): (25, 17), ("planar", 1): (17, 9), ("planar", 2): (14, 6), ("skew", 0): (49, 33)}


@pytest.mark.parametrize("key", sorted(PAPER))
def test_bounds_are_the_papers(key):
    faces, order = key
    any_n, generic_n = PAPER[key]
    b = samples_required(faces, order, generic=False)
    g = samples_required(faces, order, generic=True)
    assert (b.N, g.N) == (any_n, generic_n)
    # the record states the count it used: mult (N - bad) >= zeros, and N is the smallest such
    for r in (b, g):
        assert r.multiplicity == order + 1 and r.deg_H == 32
        assert r.multiplicity * (r.N - r.bad_samples) >= r.zeros_needed
        assert r.multiplicity * (r.N - 1 - r.bad_samples) < r.zeros_needed
        assert f"N >= {r.N}" in r.statement


def test_degree_and_zero_counts():
    assert degree_bound_H() == 32                      # 4*4 + 4*4 (Sylvester matrix of F, G)
    assert degree_bound_H(2, 4, 4, 4) == 4 * 4 + 2 * 4
    assert zeros_forcing_zero("planar") == 17          # H even: h(v^2) of degree <= 16, (35)
    assert zeros_forcing_zero("skew") == 33            # no symmetry: deg + 1
    assert zeros_forcing_zero("planar", 20) == 11
    assert bad_sample_count("planar") == 8             # 1+1+1+1+2+2 (even polynomials, one sign)
    assert bad_sample_count("skew") == 16              # 2+2+2+2+4+4 (Prop. A.5: N - 16 >= 33)


def test_skew_infinitesimal_counts_not_in_the_paper():
    # the same count for skew faces with infinitesimal flexibility (the module docstring's numbers)
    assert [samples_required("skew", k).N for k in (1, 2)] == [33, 27]
    assert [samples_required("skew", k, generic=True).N for k in (1, 2)] == [17, 11]
    rows = {(f, k): (n, ng) for f, k, n, ng in bound_table()}
    assert len(rows) == 6 and all(rows[k] == v for k, v in PAPER.items())


def test_effective_premise_treats_uncertified_samples_as_bad():
    # planar, order 0: 17 zeros needed, at most 8 bad samples
    assert effective_premise("planar", 0, n_good=0, n_given=25)        # 25 - 8 >= 17
    assert not effective_premise("planar", 0, n_good=0, n_given=24)
    assert effective_premise("planar", 0, n_good=17, n_given=17)       # all generic: 17 suffice
    assert not effective_premise("planar", 0, n_good=16, n_given=17)   # one may be bad: 16 < 17
    assert effective_premise("planar", 0, n_good=20, n_given=21)
    # never more bad samples than the a-priori maximum: 30 given, none certified, 30 - 8 >= 17
    assert effective_premise("planar", 0, n_good=0, n_given=30)
    # second order: every sample a zero of multiplicity 3
    assert effective_premise("planar", 2, n_good=6, n_given=6) and not effective_premise("planar", 2, 5, 5)
    assert effective_premise("skew", 0, 33, 33) and not effective_premise("skew", 0, 32, 48)


def test_bad_arguments():
    with pytest.raises(ValueError, match="order"):
        samples_required("planar", 3)
    with pytest.raises(ValueError, match="planar"):
        samples_required("curved", 0)
    with pytest.raises(ValueError, match="planar"):
        bad_sample_count("curved")
