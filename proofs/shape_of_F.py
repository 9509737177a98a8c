"""Item 1: the shape of F = Res_z(T1, T2) and its leading coefficient C4(v)
(Appendix A, (28), (31)).

F is computed with ``algebra.resultants.res_F`` (Bezout determinant) on
symbolic flint coefficients, and cross-checked against ``sympy.resultant``
and flint's own ``fmpq_mpoly.resultant`` (Sylvester).  The printed C4 is
compared term by term with the computed one, and each of the two readings of
B02 / B20 is tested against Lemma A.1.
"""
from __future__ import annotations

import sympy as sp

from algebra.resultants import res_F

from .record import ERRATUM, REFUTED, Erratum, ProofRecord, StepTimer
from .symbolic import bivariate, coefficient_names, deg, planar_relation, ring, to_sympy, univariate

__all__ = ["prove", "printed_C4", "STATEMENT"]

KEY = "F-shape"
STATEMENT = ("We then compute the resultant of T_1, T_2. It has the form F(w, v) = C_4(v)w^4 + ... + "
             "C_1(v)w + C_0(v) = 0 (31) where C_4(v) = (A_02^2B_22^2 - 2A_02A_22B_02B_22 + "
             "A_22^2B_02^2)v^4 + (2A_02^2B_20B_22 - 2A_02A_22B_00B_22 - 2A_02A_22B_02B_20 + "
             "2A_22^2B_00B_02 + 4A_02A_22)v^2 + (A_02^2B_20^2 - 2A_02A_22B_00B_20 + A_22^2B_00^2).")
CONVENTIONS = ("(28) as printed for the coefficient names: T1(z, w) = (A22 w^2 + A20) z^2 + 2 w z + "
               "(A02 w^2 + A00), A_ij of z^i w^j; T2(v, z) = (B22 v^2 + B02) z^2 + 2 v z + "
               "(B20 v^2 + B00), B_ij of v^i z^j (first index = the first variable v, as in "
               "(28) 'B20 u^2 + B02 z^2', in (30) 'B22 v^2 + B02' and in (37)). F = Res_z(T1, T2) "
               "(Sylvester convention, sympy's), F[i][j] of w^i v^j; C4 = coefficient of w^4.")


def printed_C4(S):
    """The C4(v) printed after (31), transcribed literally (``S``: dict of sympy symbols)."""
    A02, A22, B00, B02, B20, B22, v = (S[n] for n in ("A02", "A22", "B00", "B02", "B20", "B22", "v"))
    return ((A02**2 * B22**2 - 2 * A02 * A22 * B02 * B22 + A22**2 * B02**2) * v**4
            + (2 * A02**2 * B20 * B22 - 2 * A02 * A22 * B00 * B22 - 2 * A02 * A22 * B02 * B20
               + 2 * A22**2 * B00 * B02 + 4 * A02 * A22) * v**2
            + (A02**2 * B20**2 - 2 * A02 * A22 * B00 * B20 + A22**2 * B00**2))


def _terms(expr, gens):
    return dict(sp.Poly(sp.expand(expr), *gens).terms())


def prove(reduced: bool = False) -> ProofRecord:
    t = StepTimer()
    names = coefficient_names(letters=("A", "B")) + ["w", "v", "z"]
    R = ring(names)
    S = R.symbols
    with t.step("F symbolic (algebra.res_F on flint polynomials)"):
        T1, T2 = planar_relation(R, "A"), planar_relation(R, "B")
        F = res_F(T1, T2)
        Fp = bivariate(F, R)
        C4 = univariate(F[4], R)
    with t.step("cross-checks (flint Sylvester resultant, sympy.resultant)"):
        t1 = bivariate([[T1[i][j] for j in range(3)] for i in range(3)], R, "z", "w")
        t2 = bivariate([[T2[i][j] for j in range(3)] for i in range(3)], R, "v", "z")
        flint_F = t1.resultant(t2, "z")
        same_flint = (flint_F - Fp).is_zero()
        zs = S["z"]
        sym_F = sp.resultant(to_sympy(t1, R), to_sympy(t2, R), zs)
        same_sympy = sp.expand(sym_F - to_sympy(Fp, R)) == 0
    with t.step("degrees and monomials"):
        deg_w, deg_v = deg(Fp, R, "w"), deg(Fp, R, "v")
        monos = sorted((e[names.index("w")], e[names.index("v")]) for e in Fp.to_dict())
        monos = sorted(set(monos))
        odd = [m for m in monos if (m[0] + m[1]) % 2]
    with t.step("C4: closed form and comparison with the printed formula"):
        c = _c4_against_printed(C4, R, S)
    C4s, vs, closed, closed_ok, pr, diff = (c[k] for k in ("C4s", "vs", "closed", "closed_ok", "pr", "diff"))
    printed_is_swap, printed_at_lemma = c["printed_is_swap"], c["printed_at_lemma"]
    computed_zero_at_lemma, printed_zero_at_lemma = c["computed_zero_at_lemma"], c["printed_zero_at_lemma"]
    printed_zero_at_swap = c["printed_zero_at_swap"]
    ok = same_flint and same_sympy and closed_ok and deg_w == 4 and deg_v == 4
    status = ERRATUM if (ok and printed_is_swap and diff) else REFUTED
    errata = _errata(C4s, vs)
    computed = (
        ("F = Res_z(T1, T2)", f"polynomial in w, v of degree {deg_w} in w and {deg_v} in v, "
                              f"{len(Fp.to_dict())} terms; monomials w^i v^j present: {monos}"),
        ("C4(v) (computed)", sp.latex(sp.collect(C4s, vs))),
        ("C4(v) closed form", sp.latex(closed)),
        ("C4(v) (printed)", sp.latex(sp.collect(pr, vs))),
        ("printed - computed", sp.latex(sp.factor(sp.expand(pr - C4s)))),
        ("printed C4 at A02 = B00 = B20 = 0", sp.latex(printed_at_lemma)),
    )
    evidence = (
        f"algebra.res_F equals flint's Sylvester resultant: {same_flint}; equals sympy.resultant: {same_sympy}.",
        f"deg_w F = {deg_w}, deg_v F = {deg_v}; monomials with i + j odd: {odd or 'none'} (planar symmetry).",
        f"computed C4 equals (A22(B20 v^2+B00) - A02(B22 v^2+B02))^2 + 4 A02 A22 v^2: {closed_ok}.",
        "term-by-term differences (computed vs printed): " + "; ".join(diff),
        f"printed C4 with B02 <-> B20 exchanged equals the computed C4 exactly: {printed_is_swap}.",
        f"Lemma A.1 (C4 == 0 at A02 = B00 = B20 = 0): computed C4 vanishes there: {computed_zero_at_lemma}; "
        f"printed C4 vanishes there: {printed_zero_at_lemma} (it is {printed_at_lemma}); printed C4 "
        f"vanishes at A02 = B00 = B02 = 0 instead: {printed_zero_at_swap}. So Lemma A.1 and (28), "
        f"(30), (37) use B_ij of v^i z^j; the printed C4 alone uses the other reading.",
    )
    facts = (("deg_w_F", deg_w), ("deg_v_F", deg_v), ("odd_monomials", len(odd)),
             ("algebra_equals_sympy", same_sympy), ("algebra_equals_flint", same_flint),
             ("closed_form_ok", closed_ok), ("printed_is_B02_B20_swap", printed_is_swap),
             ("n_term_differences", len(diff)), ("computed_zero_at_lemma_point", computed_zero_at_lemma),
             ("printed_zero_at_lemma_point", printed_zero_at_lemma))
    return ProofRecord(KEY, "Shape of F and its leading coefficient C4(v)", STATEMENT,
                       "Appendix A, (28), (31)", CONVENTIONS, computed, status, evidence, errata, facts,
                       t.steps, t.total)


def _c4_against_printed(C4, R, S):
    """The computed C4 against its closed form, the printed formula (term by term), the B02 <-> B20
    exchange and Lemma A.1's point: a dict of the values the record reports."""
    A02, A22, B00, B02, B20, B22, vs = (S[n] for n in ("A02", "A22", "B00", "B02", "B20", "B22", "v"))
    C4s = sp.expand(to_sympy(C4, R))
    closed = (A22 * (B20 * vs**2 + B00) - A02 * (B22 * vs**2 + B02))**2 + 4 * A02 * A22 * vs**2
    closed_ok = sp.expand(closed - C4s) == 0
    pr = sp.expand(printed_C4(S))
    gens = (A02, A22, B00, B02, B20, B22, vs)
    tc, tp = _terms(C4s, gens), _terms(pr, gens)
    diff = []
    for mono in sorted(set(tc) | set(tp), reverse=True):
        a, b = tc.get(mono, 0), tp.get(mono, 0)
        if a != b:
            m = sp.Mul(*[g**e for g, e in zip(gens, mono)])
            diff.append(f"{m}: computed {a}, printed {b}")
    swapped = sp.expand(pr.subs({B02: B20, B20: B02}, simultaneous=True))
    printed_is_swap = sp.expand(swapped - C4s) == 0
    # which reading agrees with Lemma A.1 (C4 == 0 iff A02 = B00 = B20 = 0)?
    lemma_point = {A02: 0, B00: 0, B20: 0}
    computed_zero_at_lemma = sp.expand(C4s.subs(lemma_point)) == 0
    printed_zero_at_lemma = sp.expand(pr.subs(lemma_point)) == 0
    printed_at_lemma = sp.factor(pr.subs(lemma_point))
    printed_zero_at_swap = sp.expand(pr.subs({A02: 0, B00: 0, B02: 0})) == 0
    return dict(vs=vs, C4s=C4s, closed=closed, closed_ok=closed_ok, pr=pr, diff=diff, printed_is_swap=printed_is_swap,
                computed_zero_at_lemma=computed_zero_at_lemma, printed_zero_at_lemma=printed_zero_at_lemma,
                printed_at_lemma=printed_at_lemma, printed_zero_at_swap=printed_zero_at_swap)


def _errata(C4s, vs):
    """The two corrections to Appendix A this statement shows."""
    return (
        Erratum("Appendix A, formula for C4(v) after (31)",
                "C4 = (A02^2B22^2 - 2A02A22B02B22 + A22^2B02^2)v^4 + (... - 2A02A22B00B22 ... + "
                "2A22^2B00B02 ...)v^2 + (A02^2B20^2 - 2A02A22B00B20 + A22^2B00^2)",
                "C4 = (A22(B20 v^2 + B00) - A02(B22 v^2 + B02))^2 + 4 A02 A22 v^2 = "
                + sp.sstr(sp.collect(C4s, vs)),
                "Res_z(T1, T2) computed three ways (Bezout in algebra.res_F, flint Sylvester, "
                "sympy.resultant) with T2 read as in (28)/(30)/(37); the printed formula is the "
                "computed one with B02 and B20 exchanged (exact identity), i.e. it reads B_ij as "
                "the coefficient of z^i v^j. Only the computed reading makes Lemma A.1 true."),
        Erratum("Appendix A, (28), second line",
                "T_2(u, z) := B22 u^2 z^2 + B20 u^2 + B02 z^2 + 2uz + B00",
                "T_2(v, z) := B22 v^2 z^2 + B20 v^2 + B02 z^2 + 2vz + B00",
                "psi_3 = v is the fold shared by the vertices of T2 and T3 (Appendix A, variables "
                "w, z, v, u); F = Res_z(T1, T2) is said to depend on (w, v), and (30), (37) use "
                "v; u belongs to T3 and T4."),
    )
