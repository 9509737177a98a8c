"""Vectorised rigorous ball arithmetic in binary64 (midpoint-radius).

A :class:`Ball` holds numpy arrays ``mid`` and ``rad`` of one shape and stands
for the sets ``[mid - rad, mid + rad]`` elementwise.  Every operation returns
a ball that contains the exact result for every choice of points in the
operand balls.  It is the fast batched companion of python-flint's ``arb``
(which ``algebra`` uses for single items and for higher precision): one call
covers all 3x3 submeshes and all positions at once.

Error model (why the enclosures are rigorous)
---------------------------------------------
IEEE-754 binary64, round-to-nearest, as numpy uses on every platform it
supports; ``+ - * / sqrt`` are correctly rounded, so for each operation
``fl(x op y) = (x op y)(1 + d) + e`` with ``|d| <= u = 2**-53`` and
``|e| <= 2**-1075`` (underflow; zero for ``+ -``).  The midpoint is the
rounded result of the operation on the midpoints; the radius is the
propagated input radius plus ``2u|mid|`` (plus an underflow term), evaluated
with round-to-nearest and then inflated by :func:`_up`, which multiplies by
``1 + 2**-48`` and adds ``2**-1060``: enough to dominate the rounding of the
at most six non-negative operations in any radius formula here
(``(1-u)**6 (1 + 2**-48) > 1``).  Sums of ``n`` products (convolutions) use
the standard a-priori bound ``|fl(sum) - sum| <= gamma_n sum|terms|`` with
``gamma_n = n u / (1 - n u)``, valid for any summation order and with or
without fused multiply-add.  No transcendental function is used: geometry
that needs angles works with their tangents (see ``algebra.geometry``).

Bounds are converted to endpoints with :func:`numpy.nextafter`, so
``lower()``/``upper()`` are guaranteed outward.  NaN or infinite midpoints
or radii mean "no information": predicates then answer undecided.
"""
from __future__ import annotations

import numpy as np

__all__ = ["Ball", "U", "gamma"]

U = 2.0 ** -53
_INFLATE = 1.0 + 2.0 ** -48
_TINY = 2.0 ** -1060


def gamma(n: int) -> float:
    """``gamma_n = n u / (1 - n u)`` rounded up (a-priori sum bound)."""
    g = n * U / (1.0 - n * U)
    return float(np.nextafter(g, np.inf))


def _up(x):
    """Inflate a radius computed with round-to-nearest into an upper bound."""
    return x * _INFLATE + _TINY


def _asarr(x):
    return np.asarray(x, dtype=np.float64)


def _same_arrays(a, b, m) -> bool:
    """Whether the radius of ``a op b`` (result midpoints ``m``) may be computed in
    place: float64 arrays of one shape, no broadcasting (the in-place forms of
    the radius formulas then do exactly the operations of the plain ones, in
    their order: the same bits, fewer temporaries; measured 2-3x faster on the
    certifier's batches, notes/kern4.md)."""
    return (type(m) is np.ndarray and type(a.rad) is np.ndarray and type(b.rad) is np.ndarray
            and type(a.mid) is np.ndarray and type(b.mid) is np.ndarray
            and a.mid.shape == b.mid.shape == m.shape == a.rad.shape == b.rad.shape
            and m.dtype == a.rad.dtype == b.rad.dtype == a.mid.dtype == b.mid.dtype == np.float64)


def _sum_radius(ra, rb, m):
    """``_up(ra + rb + U |m|)`` in place (same operations, same order)."""
    r = ra + rb
    t = np.abs(m)
    t *= U
    r += t
    r *= _INFLATE
    r += _TINY
    return r


class Ball:
    """Arrays of real balls ``mid +- rad`` (rigorous; see the module docstring).

    Construct from exact floats with ``Ball(x)`` (radius 0) or from
    ``Ball(mid, rad)``.  Arithmetic with plain Python/numpy floats treats them
    as exact.  Indexing, ``reshape`` and ``stack`` work like numpy.
    """

    __slots__ = ("mid", "rad")
    __array_priority__ = 1000  # make numpy defer to our reflected operators

    def __init__(self, mid, rad=None):
        self.mid = _asarr(mid)
        if rad is None:
            self.rad = np.zeros_like(self.mid)
        else:
            r = _asarr(rad)
            self.rad = np.broadcast_to(r, self.mid.shape).copy() if r.shape != self.mid.shape else r
        bad = ~np.isfinite(self.mid) | np.isnan(self.rad)
        if bad.any():   # no information: an infinite radius (never NaN, which would compare False silently)
            self.rad = np.where(bad, np.inf, self.rad)
            self.mid = np.where(np.isfinite(self.mid), self.mid, 0.0)

    @classmethod
    def _new(cls, mid, rad):
        """Internal constructor without checks (results of operations; a NaN
        that arises is mapped to an infinite radius at every decision point:
        ``lower``, ``upper``, ``mag``, ``mig``)."""
        b = object.__new__(cls)
        b.mid = mid
        b.rad = rad
        return b

    # ----------------------------------------------------------- structure
    @property
    def shape(self):
        return self.mid.shape

    @property
    def ndim(self):
        return self.mid.ndim

    def __len__(self):
        return len(self.mid)

    def __getitem__(self, idx):
        return Ball(self.mid[idx], self.rad[idx])

    def __setitem__(self, idx, value):
        value = _ball(value)
        self.mid[idx] = value.mid
        self.rad[idx] = value.rad

    def reshape(self, *shape):
        return Ball(self.mid.reshape(*shape), self.rad.reshape(*shape))

    def copy(self):
        return Ball(self.mid.copy(), self.rad.copy())

    @staticmethod
    def stack(balls, axis=0):
        balls = [_ball(b) for b in balls]
        return Ball(np.stack([b.mid for b in balls], axis), np.stack([b.rad for b in balls], axis))

    @staticmethod
    def zeros(shape):
        return Ball(np.zeros(shape), np.zeros(shape))

    def __repr__(self):
        return f"Ball(mid={self.mid!r}, rad={self.rad!r})"

    # ---------------------------------------------------------- arithmetic
    def __neg__(self):
        return Ball._new(-self.mid, self.rad)

    def __pos__(self):
        return self

    def __add__(self, other):
        o = _ball(other)
        m = self.mid + o.mid
        if _same_arrays(self, o, m):
            return Ball._new(m, _sum_radius(self.rad, o.rad, m))
        return Ball._new(m, _up(self.rad + o.rad + U * np.abs(m)))

    __radd__ = __add__

    def __sub__(self, other):
        o = _ball(other)
        m = self.mid - o.mid
        if _same_arrays(self, o, m):
            return Ball._new(m, _sum_radius(self.rad, o.rad, m))
        return Ball._new(m, _up(self.rad + o.rad + U * np.abs(m)))

    def __rsub__(self, other):
        return _ball(other) - self

    def __mul__(self, other):
        o = _ball(other)
        m = self.mid * o.mid
        if _same_arrays(self, o, m):
            # the formula below evaluated in place: the same operations in the same order
            r = np.abs(self.mid)
            r *= o.rad
            t = np.abs(o.mid)
            t += o.rad
            t *= self.rad
            r += t
            np.abs(m, out=t)
            t *= U
            r += t
            r *= _INFLATE
            r += _TINY
            return Ball._new(m, r)
        r = np.abs(self.mid) * o.rad + self.rad * (np.abs(o.mid) + o.rad) + U * np.abs(m)
        return Ball._new(m, _up(r))

    __rmul__ = __mul__

    def __truediv__(self, other):
        o = _ball(other)
        den = np.abs(o.mid) - o.rad
        den = np.nextafter(den, -np.inf) * (1.0 - 4 * U)  # lower bound of |o|
        ok = den > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            m = self.mid / o.mid
            r = (self.rad + np.abs(m) * o.rad) / np.where(ok, den, 1.0)
        r = _up(_up(r) + U * np.abs(m))
        r = np.where(ok, r, np.inf)
        return Ball(np.where(ok, m, 0.0), r)

    def __rtruediv__(self, other):
        return _ball(other) / self

    def __pow__(self, n: int):
        if not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError("Ball ** n needs an integer n >= 0")
        if n == 0:
            return Ball(np.ones_like(self.mid))
        if n == 2:
            return self.sqr()
        out = self
        for _ in range(n - 1):
            out = out * self
        return out

    def sqr(self):
        """``x**2`` (tighter than ``x * x``: non-negative)."""
        a = np.abs(self.mid)
        hi = np.nextafter(a + self.rad, np.inf)
        lo = np.maximum(np.nextafter(a - self.rad, -np.inf), 0.0)
        h2 = hi * hi
        m = (h2 + lo * lo) * 0.5
        r = (h2 - lo * lo) * 0.5
        return Ball._new(m, _up(r + 8 * U * h2))

    def sqrt(self):
        """Square root; balls reaching below 0 are clipped at 0 (the caller
        must know the argument is non-negative: it is, for squared norms)."""
        lo = self.mid - self.rad
        lo = np.nextafter(lo, -np.inf)
        hi = np.nextafter(self.mid + self.rad, np.inf)
        pos = lo > 0
        with np.errstate(invalid="ignore", divide="ignore"):
            m = np.sqrt(np.where(pos, self.mid, 1.0))
            slo = np.sqrt(np.where(pos, lo, 1.0)) * (1.0 - 4 * U)
            r = self.rad / (slo + m * (1.0 - 4 * U))
        r = _up(_up(r) + U * m)
        # balls touching zero: [0, sqrt(hi)]
        with np.errstate(invalid="ignore"):
            shi = np.nextafter(np.sqrt(np.maximum(hi, 0.0)), np.inf) * (1.0 + 4 * U)
        m = np.where(pos, m, shi * 0.5)
        r = np.where(pos, r, _up(shi * 0.5))
        r = np.where(hi >= 0, r, np.inf)  # negative: no real square root
        return Ball(m, r)

    def abs(self):
        a = np.abs(self.mid)
        lo = np.maximum(a - self.rad, 0.0)
        hi = a + self.rad
        return Ball((lo + hi) * 0.5, _up((hi - lo) * 0.5 + U * hi))

    # --------------------------------------------------------- reductions
    def sum(self, axis=None):
        n = self.mid.size if axis is None else self.mid.shape[axis]
        m = self.mid.sum(axis=axis)
        a = np.abs(self.mid).sum(axis=axis)
        r = self.rad.sum(axis=axis)
        g = gamma(max(n, 1))
        return Ball(m, _up((r + g * a) * (1.0 + 2 * g) + n * _TINY))

    # ---------------------------------------------------------- endpoints
    def lower(self):
        """Rigorous lower endpoints (float array; -inf where unknown)."""
        x = np.nextafter(self.mid - self.rad, -np.inf)
        return np.where(np.isnan(x), -np.inf, x)

    def upper(self):
        """Rigorous upper endpoints (float array; +inf where unknown)."""
        x = np.nextafter(self.mid + self.rad, np.inf)
        return np.where(np.isnan(x), np.inf, x)

    def mag(self):
        """Upper bound of ``|x|``."""
        x = np.nextafter(np.abs(self.mid) + self.rad, np.inf)
        return np.where(np.isnan(x), np.inf, x)

    def mig(self):
        """Lower bound of ``|x|`` (0 if the ball contains 0 or is unknown)."""
        x = np.nextafter(np.abs(self.mid) - self.rad, -np.inf)
        return np.where(x > 0, x, 0.0)

    # ------------------------------------------------- three-valued tests
    def is_positive(self):
        """Elementwise: True where certainly > 0 (False does not mean <= 0)."""
        return self.lower() > 0

    def is_negative(self):
        return self.upper() < 0

    def is_nonzero(self):
        """True where the ball certainly excludes 0."""
        return self.is_positive() | self.is_negative()

    def contains(self, x):
        """True where the exact float (array) ``x`` lies in the ball."""
        x = _asarr(x)
        return (self.lower() <= x) & (x <= self.upper())

    def overlaps(self, other):
        o = _ball(other)
        return (self.lower() <= o.upper()) & (o.lower() <= self.upper())

    def union(self, other):
        o = _ball(other)
        lo = np.minimum(self.lower(), o.lower())
        hi = np.maximum(self.upper(), o.upper())
        return Ball.from_bounds(lo, hi)

    @staticmethod
    def from_bounds(lo, hi):
        lo = _asarr(lo)
        hi = _asarr(hi)
        m = lo * 0.5 + hi * 0.5
        r = np.maximum(m - lo, hi - m)
        return Ball(m, _up(r * (1.0 + 2 * U) + U * np.abs(m)))


def _ball(x) -> Ball:
    if isinstance(x, Ball):
        return x
    if isinstance(x, (int, float)):
        if x != x or x in (np.inf, -np.inf) or (isinstance(x, int) and abs(x) > 2 ** 53):
            return Ball(float(x))
        return Ball._new(np.float64(x), np.float64(0.0))
    return Ball(x)


def ball_dot_rows(A: Ball, B: Ball) -> Ball:
    """Rigorous batched matrix product ``A @ B`` for balls of shape (..., n, k)
    and (..., k, m) (one sum of ``k`` products per entry)."""
    k = A.shape[-1]
    m = A.mid @ B.mid
    absA = np.abs(A.mid)
    absB = np.abs(B.mid)
    a = absA @ absB
    r = absA @ B.rad + A.rad @ (absB + B.rad)
    g = gamma(k + 1)
    # _up((r + g a)(1 + 2 g) + k TINY), in place: the same operations in the same order
    a *= g
    r += a
    return Ball(m, _product_radius_tail(r, k, g))


def _product_radius_tail(r, k: int, g: float):
    """The last steps of :func:`ball_dot_rows`' radius, in place: ``_up(r (1 + 2 g) + k TINY)``."""
    r *= 1.0 + 2 * g
    r += k * _TINY
    r *= _INFLATE
    r += _TINY
    return r


def ball_dot_rows_exact(A: Ball, B: Ball, exact_a: bool = False, exact_b: bool = False) -> Ball:
    """:func:`ball_dot_rows` where the caller expects ``A`` (``exact_a``) or ``B`` (``exact_b``) to be
    exact floats (radius 0 everywhere, as ``Ball(x)`` of finite ``x`` makes them; checked): the product
    with that zero radius is not formed where it is exactly 0, so the result is :func:`ball_dot_rows`'
    bit for bit.

    ``A.rad @ (|B.mid| + B.rad)`` with ``A.rad == +0`` is a matrix of zeros when ``B`` is finite (each
    product ``+0 * s`` with ``s >= 0`` finite is ``+0``; a sum of them, in any order, with or without
    fused multiply-add, is ``+-0``), and ``x + (+-0) == x`` for the non-negative ``x = |A.mid| @
    B.rad``; likewise ``|A.mid| @ B.rad`` with ``B.rad == +0`` and finite ``A.mid`` is ``+0``, and
    ``+0 + x == x`` for the non-negative ``x`` it is added to.  Where an operand has an infinite or NaN
    entry (``0 * inf`` is NaN) the products are formed as before.  Two of the four matrix products of
    a 4x4 ball product are floating-point work on zeros (~60 us each on 2048 items)."""
    if not (exact_a or exact_b):
        return ball_dot_rows(A, B)
    # the hints checked: the radius really zero (Ball() of a non-finite float gives it an infinite one)
    skip_r2 = exact_a and not A.rad.any() and bool(np.isfinite(B.mid).all() and np.isfinite(B.rad).all())
    skip_r1 = exact_b and not B.rad.any() and bool(np.isfinite(A.mid).all())
    if not (skip_r1 or skip_r2):
        return ball_dot_rows(A, B)
    k = A.shape[-1]
    m = A.mid @ B.mid
    absA = np.abs(A.mid)
    absB = np.abs(B.mid)
    a = absA @ absB
    g = gamma(k + 1)
    a *= g
    if skip_r1 and skip_r2:
        r = a                                   # (+-0 + +-0) + a * g: a * g
    else:
        r = absA @ B.rad if skip_r2 else A.rad @ (absB + B.rad)
        r += a
    return Ball(m, _product_radius_tail(r, k, g))


__all__ += ["ball_dot_rows", "ball_dot_rows_exact"]
