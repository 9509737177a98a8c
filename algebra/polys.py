"""Dense polynomials over any domain's scalars (one implementation for all).

A univariate polynomial is a list ``p`` with ``p[k]`` the coefficient of
``x**k``; a bivariate one is a list of lists ``P[i][j]`` = coefficient of
``w**i v**j`` (first variable first).  Coefficients are the scalars of a
:class:`algebra.domains.Domain` (``fmpq``, ``arb``, :class:`Ball` arrays,
float arrays, sympy expressions); only ``+ - *`` are used, so every domain,
batched or not, runs the same code.  Degrees are formal: nothing is trimmed.
"""
from __future__ import annotations

__all__ = ["padd", "psub", "pmul", "pneg", "peval", "p2eval"]


def _z(p):
    return p[0] * 0


def padd(p, q):
    n = max(len(p), len(q))
    z = _z(p) if p else _z(q)
    return [(p[k] if k < len(p) else z) + (q[k] if k < len(q) else z) for k in range(n)]


def psub(p, q):
    n = max(len(p), len(q))
    z = _z(p) if p else _z(q)
    return [(p[k] if k < len(p) else z) - (q[k] if k < len(q) else z) for k in range(n)]


def pneg(p):
    return [-c for c in p]


def pmul(p, q):
    """Product of univariate polynomials (schoolbook; degrees here are <= 32)."""
    if not p or not q:
        return []
    out = [None] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            t = a * b
            k = i + j
            out[k] = t if out[k] is None else out[k] + t
    return out


def peval(p, x):
    """Horner evaluation."""
    acc = p[-1] * 1
    for c in reversed(p[:-1]):
        acc = acc * x + c
    return acc


def p2eval(P, w, v):
    """Evaluate ``P(w, v)``."""
    return peval([peval(row, v) for row in P], w)


# --------------------------------------------------------------------------- rings
class ListPolyRing:
    """Univariate polynomials as coefficient lists over any scalars (batched
    numpy/ball arrays, sympy expressions, ...)."""

    name = "list"

    @staticmethod
    def from_coeffs(cs):
        return list(cs)

    @staticmethod
    def coeffs(p, n):
        z = p[0] * 0 if p else 0
        return list(p[:n]) + [z] * (n - len(p))

    add = staticmethod(padd)
    sub = staticmethod(psub)
    mul = staticmethod(pmul)
    neg = staticmethod(pneg)


class FlintPolyRing:
    """Univariate polynomials as python-flint ``fmpq_poly`` / ``arb_poly``
    (the same algorithm, with C-level products)."""

    def __init__(self, cls, scalar_zero):
        self.cls = cls
        self.name = cls.__name__
        self._zero = scalar_zero

    def from_coeffs(self, cs):
        return self.cls(list(cs))

    def coeffs(self, p, n):
        c = list(p.coeffs())
        return c[:n] + [self._zero] * (n - len(c))

    @staticmethod
    def add(p, q):
        return p + q

    @staticmethod
    def sub(p, q):
        return p - q

    @staticmethod
    def mul(p, q):
        return p * q

    @staticmethod
    def neg(p):
        return -p


LIST_RING = ListPolyRing()
_FLINT_RINGS = {}


def ring_for(x):
    """The univariate polynomial ring suited to scalars like ``x``: flint
    polynomials for ``fmpq`` / ``arb``; coefficient lists otherwise (batched
    ``Ball`` / float arrays, whose per-coefficient operations are already
    vectorised over the batch, and sympy expressions).  Measured: array-at-a-
    time convolutions were no faster than coefficient lists of (B,) arrays."""
    try:
        import flint
    except ImportError:  # pragma: no cover
        return LIST_RING
    if isinstance(x, flint.fmpq):
        key = "fmpq"
        if key not in _FLINT_RINGS:
            _FLINT_RINGS[key] = FlintPolyRing(flint.fmpq_poly, flint.fmpq(0))
        return _FLINT_RINGS[key]
    if isinstance(x, flint.arb):
        key = "arb"
        if key not in _FLINT_RINGS:
            _FLINT_RINGS[key] = FlintPolyRing(flint.arb_poly, flint.arb(0))
        return _FLINT_RINGS[key]
    return LIST_RING


class BiRing:
    """Polynomials in (w, v) as lists over the w-degree of elements of a
    univariate ring ``R`` in v (:class:`ListPolyRing` or :class:`FlintPolyRing`):
    the ring the resultants F, G, H are computed in (``algebra.resultants``)."""

    def __init__(self, R):
        self.R = R

    def add(self, P, Q):
        R = self.R
        n = max(len(P), len(Q))
        return [P[i] if i >= len(Q) else Q[i] if i >= len(P) else R.add(P[i], Q[i]) for i in range(n)]

    def sub(self, P, Q):
        return self.add(P, self.neg(Q))

    def neg(self, P):
        return [self.R.neg(p) for p in P]

    def mul(self, P, Q):
        R = self.R
        out = [None] * (len(P) + len(Q) - 1)
        for i, a in enumerate(P):
            for k, b in enumerate(Q):
                t = R.mul(a, b)
                out[i + k] = t if out[i + k] is None else R.add(out[i + k], t)
        return out


__all__ += ["ListPolyRing", "FlintPolyRing", "BiRing", "ring_for", "LIST_RING"]

