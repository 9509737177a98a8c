"""Resultants F, G, H of the Bricard-type system (Appendix A, (31) and after).

``F = Res_z(T1, T2)``, ``G = Res_u(T3, T4)``, ``H = Res_w(F, G)``, with
``T1(z, w), T2(v, z), T3(u, v), T4(w, u)`` given as 3x3 coefficient matrices
(``M[i][j]`` = coefficient of ``x**i y**j`` for ``T(x, y)``), see
``algebra.bricard``.

ONE implementation for every arithmetic: the resultant of two polynomials of
formal degree ``n`` whose coefficients lie in a polynomial ring is
``(-1)**(n(n-1)/2) det(B)`` with ``B`` the ``n x n`` Bezout matrix,

    (f(x) g(y) - f(y) g(x)) / (x - y) = sum_{i,j<n} B_ij x^i y^j,
    B_ij = sum_{a <= min(i,j), b = i+j+1-a <= n} (f_b g_a - f_a g_b),

and ``det(B)`` is expanded division-free (Laplace along the first two rows
for n = 4).  The entries are polynomials, so ``H`` comes out directly as a
polynomial in ``v`` (degree <= 4*4 + 4*4 = 32): no evaluation points, no
interpolation, no division; it runs unchanged over exact QQ (``fmpq``),
``arb`` balls, batched binary64 balls (:class:`algebra.ball64.Ball`), batched
float64 and sympy expressions.  Formal degrees are used throughout (as in the
paper): when leading coefficients vanish identically (e.g. at Miura-ori
vertices, A22 = A20 = 0) the formal resultant may vanish identically without
proving anything; ``algebra.genericity`` reports that case.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

from .polys import BiRing, p2eval, peval, ring_for

__all__ = ["Resultants", "resultant_bezout", "res_F", "res_G", "res_H", "resultants_FGH",
           "DEG_H_BOUND"]

DEG_H_BOUND = 32


def _bezout(f, g, ring):
    n = len(f) - 1
    B = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            acc = None
            for a in range(0, min(i, j) + 1):
                b = i + j + 1 - a
                if b > n:
                    continue
                t = ring.sub(ring.mul(f[b], g[a]), ring.mul(f[a], g[b]))
                acc = t if acc is None else ring.add(acc, t)
            B[i][j] = B[j][i] = acc
    return B


def _det(B, ring):
    n = len(B)
    if n == 1:
        return B[0][0]
    if n == 2:
        return ring.sub(ring.mul(B[0][0], B[1][1]), ring.mul(B[0][1], B[1][0]))
    if n == 4 and hasattr(ring, "stack") and ring.stackable([x for row in B for x in row]):
        return _det4_stacked(B, ring)
    if n == 4:
        # Laplace expansion along rows 0, 1: six pairs of 2x2 minors
        out = None
        cols = range(4)
        for c in combinations(cols, 2):
            rest = tuple(k for k in cols if k not in c)
            top = ring.sub(ring.mul(B[0][c[0]], B[1][c[1]]), ring.mul(B[0][c[1]], B[1][c[0]]))
            bot = ring.sub(ring.mul(B[2][rest[0]], B[3][rest[1]]), ring.mul(B[2][rest[1]], B[3][rest[0]]))
            term = ring.mul(top, bot)
            if (1 + c[0] + c[1]) % 2:  # sign (-1)^(1+c0+c1) with 0-based columns
                term = ring.neg(term)
            out = term if out is None else ring.add(out, term)
        return out
    # general n: cofactor expansion along the first row (small n only)
    out = None
    for c in range(n):
        minor = [row[:c] + row[c + 1:] for row in B[1:]]
        term = ring.mul(B[0][c], _det(minor, ring))
        if c % 2:
            term = ring.neg(term)
        out = term if out is None else ring.add(out, term)
    return out


def _det4_stacked(B, ring):
    """The Laplace expansion of :func:`_det` (n = 4) with its six pairs of minors as one
    stack (``ring.stack`` / ``ring.unstack``, :class:`algebra.polys.BallPolyRing`): the
    products and differences of the minors are elementwise, so each term gets the bits of
    the loop in :func:`_det`; the six terms are then summed in the loop's order."""
    cols = range(4)
    pairs = list(combinations(cols, 2))
    rests = [tuple(k for k in cols if k not in c) for c in pairs]
    st = ring.stack
    top = ring.sub(ring.mul(st([B[0][c[0]] for c in pairs]), st([B[1][c[1]] for c in pairs])),
                   ring.mul(st([B[0][c[1]] for c in pairs]), st([B[1][c[0]] for c in pairs])))
    bot = ring.sub(ring.mul(st([B[2][r[0]] for r in rests]), st([B[3][r[1]] for r in rests])),
                   ring.mul(st([B[2][r[1]] for r in rests]), st([B[3][r[0]] for r in rests])))
    terms = ring.mul(top, bot)
    out = None
    for k, c in enumerate(pairs):
        term = ring.unstack(terms, k)
        if (1 + c[0] + c[1]) % 2:  # sign (-1)^(1+c0+c1) with 0-based columns
            term = ring.neg(term)
        out = term if out is None else ring.add(out, term)
    return out


def resultant_bezout(f, g, ring=None):
    """Resultant of ``sum f[k] x^k`` and ``sum g[k] x^k`` (formal degree
    ``len(f) - 1 == len(g) - 1``) with coefficients in ``ring`` (an object with
    ``add, sub, mul, neg``; default: univariate coefficient lists).  Equals the
    Sylvester determinant (sympy's ``resultant`` convention)."""
    if len(f) != len(g):
        raise ValueError("resultant_bezout needs equal formal degrees")
    if ring is None:
        from .polys import LIST_RING
        ring = LIST_RING
    n = len(f) - 1
    d = _det(_bezout(f, g, ring), ring)
    if (n * (n - 1) // 2) % 2:
        d = ring.neg(d)
    return d


def _bi_in_w(R, cs):
    """Polynomial in w with scalar coefficients ``cs`` (constant in v)."""
    return [R.from_coeffs([c]) for c in cs]


def _bi_in_v(R, cs):
    return [R.from_coeffs(cs)]


def _to_nested(R, P, nw, nv):
    rows = [R.coeffs(p, nv) for p in P[:nw]]
    zero = rows[0][0] * 0
    return rows + [[zero] * nv for _ in range(nw - len(rows))]


def _res_shared(Ta, Tb, a_in, b_in):
    """Res over the variable shared by ``Ta`` (its first index) and ``Tb`` (its
    second index): ``a_in`` / ``b_in`` (:func:`_bi_in_w` or :func:`_bi_in_v`) say
    which of w, v the other variable of each relation is.  5 x 5 nested result."""
    R = ring_for(Ta[0][0])
    f = [a_in(R, Ta[i]) for i in range(3)]                                     # coeff of s^i in Ta
    g = [b_in(R, [Tb[0][j], Tb[1][j], Tb[2][j]]) for j in range(3)]            # coeff of s^j in Tb
    return _to_nested(R, resultant_bezout(f, g, BiRing(R)), 5, 5)


def res_F(T1, T2):
    """``F(w, v) = Res_z(T1, T2)`` for ``T1(z, w)`` and ``T2(v, z)`` (31).

    Returns ``F[i][j]`` = coefficient of ``w**i v**j`` (5 x 5)."""
    return _res_shared(T1, T2, _bi_in_w, _bi_in_v)


def res_G(T3, T4):
    """``G(w, v) = Res_u(T3, T4)`` for ``T3(u, v)`` and ``T4(w, u)``.

    Returns ``G[i][j]`` = coefficient of ``w**i v**j`` (5 x 5)."""
    return _res_shared(T3, T4, _bi_in_v, _bi_in_w)


def res_H(F, G):
    """``H(v) = Res_w(F, G)`` with formal degree 4 in ``w``; list of 33
    coefficients (``H[k]`` of ``v**k``)."""
    R = ring_for(F[0][0])
    f = [R.from_coeffs(F[i]) for i in range(5)]
    g = [R.from_coeffs(G[i]) for i in range(5)]
    return R.coeffs(resultant_bezout(f, g, R), DEG_H_BOUND + 1)


@dataclass(frozen=True)
class Resultants:
    """``F``, ``G`` (5x5 nested lists, ``[i][j]`` of ``w^i v^j``) and ``H``
    (33 coefficients of ``v^k``) over one domain's scalars."""

    F: list
    G: list
    H: list

    def F_at(self, w, v):
        return p2eval(self.F, w, v)

    def G_at(self, w, v):
        return p2eval(self.G, w, v)

    def H_at(self, v):
        return peval(self.H, v)

    @property
    def C4(self):
        """Leading coefficient of F in w, a polynomial in v (Lemma A.1)."""
        return list(self.F[4])

    @property
    def D4(self):
        """Leading coefficient of G in w, a polynomial in v."""
        return list(self.G[4])


def resultants_FGH(T, dom=None) -> Resultants:
    """F, G, H of the four vertex relations ``T = (T1, T2, T3, T4)`` (each a
    3x3 coefficient matrix over one domain).  ``dom`` only supplies the
    precision context for ``arb``."""
    ctx = dom.context() if dom is not None else None
    if ctx is None:
        return _fgh(T)
    with ctx:
        return _fgh(T)


def _fgh(T):
    T1, T2, T3, T4 = T
    F = res_F(T1, T2)
    G = res_G(T3, T4)
    return Resultants(F, G, res_H(F, G))

