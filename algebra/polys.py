"""Dense polynomials over any domain's scalars (one implementation for all).

A univariate polynomial is a list ``p`` with ``p[k]`` the coefficient of
``x**k``; a bivariate one is a list of lists ``P[i][j]`` = coefficient of
``w**i v**j`` (first variable first).  Coefficients are the scalars of a
:class:`algebra.domains.Domain` (``fmpq``, ``arb``, :class:`Ball` arrays,
float arrays, sympy expressions); only ``+ - *`` are used, so every domain,
batched or not, runs the same code.  Degrees are formal: nothing is trimmed.
"""
from __future__ import annotations

import numpy as np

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


class BallPolyRing:
    """Univariate polynomials with binary64 :class:`~algebra.ball64.Ball`
    coefficients held as ONE ball of shape ``(n, *batch)`` (row ``k`` the
    coefficient of ``x**k``): the operations of :class:`ListPolyRing` on
    coefficient lists, done a row (or a whole polynomial) at a time.

    Every coefficient comes out bit for bit as :class:`ListPolyRing` computes
    it: the ball formulas are elementwise, so one operation on stacked rows is
    the same operations as one per row, and :meth:`mul` keeps the schoolbook
    order of :func:`pmul` (the products ``p[i] q[j]`` at once, then for ``i =
    0, 1, ...`` the row ``p[i] q`` added into ``out[i:]``, so each ``out[k]``
    sums its terms in increasing ``i``, its first term assigned, as there).
    Padding to a common length uses ``p[0] * 0``, as :func:`padd` does.  What
    changes is the number of Python-level ball operations: ``len(p)`` instead
    of ``2 len(p) len(q)`` per product, which is what a resultant of one or a
    few submeshes costs (issue 12, notes/cert6.md: the list ring's per-call
    overhead, the resultants stage, was half of a 3x3 certificate: F, G, H of 1 / 16 / 100 / 324 submeshes
    66 / 46 / 49 / 53 ms in the list ring, 4.1 / 5.1 / 9.0 / 18.5 ms here)."""

    name = "ball-rows"

    @staticmethod
    def from_coeffs(cs):
        from .ball64 import Ball, _ball
        cs = [_ball(c) for c in cs]
        mids = np.broadcast_arrays(*[c.mid for c in cs])
        rads = np.broadcast_arrays(*[c.rad for c in cs])
        return Ball._new(np.stack(mids), np.stack(rads))

    @staticmethod
    def coeffs(p, n):
        from .ball64 import Ball
        k = min(n, p.mid.shape[0])
        out = [Ball._new(p.mid[i].copy(), p.rad[i].copy()) for i in range(k)]
        if k < n:
            z = out[0] * 0 if out else 0
            out += [z] * (n - k)
        return out

    @staticmethod
    def _pad(p, n, z):
        """``p`` padded to ``n`` rows with the ball ``z`` (one row)."""
        from .ball64 import Ball
        m = p.mid.shape[0]
        if m == n:
            return p
        reps = (n - m,) + (1,) * (p.mid.ndim - 1)
        return Ball._new(np.concatenate([p.mid, np.tile(z.mid, reps)]),
                         np.concatenate([p.rad, np.tile(z.rad, reps)]))

    @classmethod
    def _aligned(cls, p, q):
        from .ball64 import Ball
        if p.mid.shape[0] == q.mid.shape[0]:
            return p, q
        r = p if p.mid.shape[0] else q
        z = Ball._new(r.mid[:1], r.rad[:1]) * 0          # padd's p[0] * 0 (no sanitising of NaN midpoints)
        n = max(p.mid.shape[0], q.mid.shape[0])
        return cls._pad(p, n, z), cls._pad(q, n, z)

    @classmethod
    def add(cls, p, q):
        a, b = cls._aligned(p, q)
        return a + b

    @classmethod
    def sub(cls, p, q):
        a, b = cls._aligned(p, q)
        return a - b

    @staticmethod
    def neg(p):
        return -p

    #: batches up to this many items stack the six minors of a 4x4 determinant (measured: 3.8 / 5.0 / 8.9 /
    #: 21.8 ms stacked against 5.6 / 6.7 / 9.2 / 18.0 ms in the loop for F, G, H of 1 / 25 / 100 / 361
    #: submeshes; both give the same bits, so this only picks the faster)
    STACK_MAX_ITEMS = 160

    @staticmethod
    def stackable(ps) -> bool:
        """Whether :meth:`stack` applies (and pays): one length and batch shape, a small batch."""
        return (len({(p.mid.shape, p.rad.shape) for p in ps}) == 1
                and ps[0].mid[0].size <= BallPolyRing.STACK_MAX_ITEMS)

    @staticmethod
    def stack(ps):
        """Polynomials of one length and batch shape as one, with a new batch axis after the
        coefficient axis (for :func:`algebra.resultants._det`'s six minors at once; :meth:`unstack`
        takes one out); None if their shapes differ."""
        from .ball64 import Ball
        if not BallPolyRing.stackable(ps):
            return None
        return Ball._new(np.stack([p.mid for p in ps], 1), np.stack([p.rad for p in ps], 1))

    @staticmethod
    def unstack(P, k):
        from .ball64 import Ball
        return Ball._new(P.mid[:, k].copy(), P.rad[:, k].copy())

    @staticmethod
    def mul(p, q):
        from .ball64 import Ball
        lp, lq = p.mid.shape[0], q.mid.shape[0]
        t = Ball._new(p.mid[:, None], p.rad[:, None]) * Ball._new(q.mid[None], q.rad[None])   # (lp, lq, ...)
        mid = np.empty((lp + lq - 1,) + t.mid.shape[2:])
        rad = np.empty_like(mid)
        mid[:lq], rad[:lq] = t.mid[0], t.rad[0]
        for i in range(1, lp):
            if lq > 1:
                s = Ball._new(mid[i:i + lq - 1], rad[i:i + lq - 1]) + Ball._new(t.mid[i, :lq - 1], t.rad[i, :lq - 1])
                mid[i:i + lq - 1], rad[i:i + lq - 1] = s.mid, s.rad
            mid[i + lq - 1], rad[i + lq - 1] = t.mid[i, lq - 1], t.rad[i, lq - 1]
        return Ball._new(mid, rad)


LIST_RING = ListPolyRing()
BALL_RING = BallPolyRing()
_FLINT_RINGS = {}


def ring_for(x):
    """The univariate polynomial ring suited to scalars like ``x``: flint
    polynomials for ``fmpq`` / ``arb``; coefficient lists otherwise (batched
    ``Ball`` / float arrays, whose per-coefficient operations are already
    vectorised over the batch, and sympy expressions).  Measured: array-at-a-
    time convolutions were no faster than coefficient lists of (B,) arrays
    (kern4, large batches); binary64 balls use :class:`BallPolyRing`, whose
    rows give the list ring's bits with a few Python calls (small batches:
    the 3x3 and 7x7 meshes of Table 1, where the calls were the cost)."""
    from .ball64 import Ball
    if isinstance(x, Ball):
        return BALL_RING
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


__all__ += ["ListPolyRing", "BallPolyRing", "FlintPolyRing", "BiRing", "ring_for", "LIST_RING", "BALL_RING"]

