"""Resultants F, G, H (Appendix A): one implementation over QQ, arb, binary64
balls and float64, checked against sympy and flint and against each other."""
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
import flint

import numeric.catalog as cat
from algebra.ball64 import Ball
from algebra.bricard import submesh_relations
from algebra.domains import BALL64, FLOAT, QQ, arb_domain
from algebra.fold_angles import gather_points
from algebra.resultants import resultants_FGH
from algebra.submeshes import find_submeshes

z, w, v, u = sp.symbols("z w v u")


def _random_T(seed, skew):
    rnd = np.random.default_rng(seed)
    T = []
    for _ in range(4):
        M = [[QQ(Fraction(int(rnd.integers(-9, 10)), int(rnd.integers(1, 7)))) for _ in range(3)] for _ in range(3)]
        M[1][1] = QQ(2)
        if not skew:
            M[0][1] = M[1][0] = M[1][2] = M[2][1] = QQ(0)
        T.append(M)
    return T


def _sym(M, x, y):
    return sum(sp.Rational(int(M[i][j].p), int(M[i][j].q)) * x ** i * y ** j for i in range(3) for j in range(3))


@pytest.mark.parametrize("seed,skew", [(0, False), (1, True), (2, True)])
def test_exact_resultants_match_sympy_chain(seed, skew):
    T = _random_T(seed, skew)
    r = resultants_FGH(T, QQ)
    Fs = sp.Poly(sp.resultant(_sym(T[0], z, w), _sym(T[1], v, z), z), w, v)
    Gs = sp.Poly(sp.resultant(_sym(T[2], u, v), _sym(T[3], w, u), u), w, v)
    Hs = sp.Poly(sp.resultant(Fs.as_expr(), Gs.as_expr(), w), v)
    for i in range(5):
        for j in range(5):
            assert sp.Rational(int(r.F[i][j].p), int(r.F[i][j].q)) == Fs.coeff_monomial(w ** i * v ** j)
            assert sp.Rational(int(r.G[i][j].p), int(r.G[i][j].q)) == Gs.coeff_monomial(w ** i * v ** j)
    for k in range(33):
        assert sp.Rational(int(r.H[k].p), int(r.H[k].q)) == Hs.coeff_monomial(v ** k)


def test_exact_H_matches_flint_mpoly_resultant():
    T = _random_T(5, True)
    r = resultants_FGH(T, QQ)
    ctx = flint.fmpq_mpoly_ctx.get(("w", "v"), "lex")
    Fm = ctx.from_dict({(i, j): c for i, row in enumerate(r.F) for j, c in enumerate(row) if c != 0})
    Gm = ctx.from_dict({(i, j): c for i, row in enumerate(r.G) for j, c in enumerate(row) if c != 0})
    Hm = Fm.resultant(Gm, "w").to_dict()
    for k in range(33):
        assert Hm.get((0, k), 0) == r.H[k]


def test_degree_bound_and_parity_on_random_meshes():
    for seed in range(3):
        for kind, even in (("rigid_planar", True), ("rigid_skew", False)):
            seq = cat.get(kind, rows=3, cols=3, seed=seed, mode="single")
            sub = find_submeshes(seq.faces, seq.n_vertices, seq.grid_shape)
            dom = arb_domain(200)
            with dom.context():
                Q = [tuple(dom(float(c)) for c in seq.positions[0][sub.index[0, q]]) for q in range(16)]
                r = resultants_FGH(submesh_relations(dom, Q).T, dom)
                H = r.H
                assert len(H) == 33                       # degree <= 32 by construction ...
                assert not (0 in H[32]) or not (0 in H[30])  # ... and it is attained (or nearly) generically
                big = max(abs(float(h.mid())) for h in H)
                odd = max(abs(float(H[k].mid())) + float(H[k].rad()) for k in range(1, 33, 2))
                if even:   # planar faces: H is even up to the rounding of the float data (~1e-16 relative)
                    assert odd < 1e-12 * big
                else:
                    assert odd > 1e-6 * big


def _domains_for(seq):
    sub = find_submeshes(seq.faces, seq.n_vertices, seq.grid_shape)
    P = np.asarray(seq.positions[:1])
    Qf = gather_points(P, sub.index)
    Qf = [tuple(c[0] for c in q) for q in Qf]
    Qb = [tuple(Ball(c) for c in q) for q in Qf]
    return sub, Qf, Qb


@pytest.mark.parametrize("kind", ["rigid_planar", "rigid_skew"])
def test_ball_encloses_exact_and_float_is_within_radius(kind):
    seq = cat.get(kind, rows=4, cols=4, seed=11, mode="single")
    sub, Qf, Qb = _domains_for(seq)
    rb = resultants_FGH(submesh_relations(BALL64, Qb).T, BALL64)
    rf = resultants_FGH(submesh_relations(FLOAT, Qf).T, FLOAT)
    dom = arb_domain(300)
    for b in range(len(sub)):
        with dom.context():
            Qa = [tuple(dom(float(c[b])) for c in q) for q in Qf]
            ra = resultants_FGH(submesh_relations(dom, Qa).T, dom)
            for k in range(33):
                exact = ra.H[k]                       # 300-bit ball of the exact value of the float data
                ball = rb.H[k]
                lo, hi = float(ball.lower()[b]), float(ball.upper()[b])
                assert lo <= exact.mid() - exact.rad() and exact.mid() + exact.rad() <= hi
                # the float result lies within the ball's radius (plus its own rounding)
                assert abs(rf.H[k][b] - ball.mid[b]) <= 2 * ball.rad[b] + 1e-15 * abs(ball.mid[b])
    # the ball radius is small relative to the size of H
    Hm = np.stack([h.mid for h in rb.H])
    Hr = np.stack([h.rad for h in rb.H])
    assert (Hr.max(0) < 1e-8 * np.abs(Hm).max(0)).all()


def test_translational_net_has_H_zero_and_rigid_control_does_not():
    seq = cat.get("translational_net", n_positions=2)
    sub, Qf, Qb = _domains_for(seq)
    rb = resultants_FGH(submesh_relations(BALL64, Qb).T, BALL64)
    Fsize = max(np.abs(c.mid).max() for row in rb.F for c in row)
    Gsize = max(np.abs(c.mid).max() for row in rb.G for c in row)
    Hmag = max(h.mag().max() for h in rb.H)
    assert Hmag < 1e-12 * Fsize ** 4 * Gsize ** 4       # H == 0 to the precision of the data
    seq = cat.get("rigid_planar", rows=3, cols=3, seed=4, mode="single")
    sub, Qf, Qb = _domains_for(seq)
    rb = resultants_FGH(submesh_relations(BALL64, Qb).T, BALL64)
    assert any(h.is_nonzero().any() for h in rb.H)      # H certainly != 0
