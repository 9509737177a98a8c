"""Arithmetic domains: exact QQ, arb balls, binary64 balls, float64, symbolic.

One algorithm runs over several arithmetics (STYLE.md, SymPy/python-flint):
the code in ``geometry``, ``bricard`` and ``resultants`` only uses ``+ - * /``
on scalars, integer constants, and the few methods of a :class:`Domain`
(``dom(x)`` to convert, ``dom.sqrt``, ``dom.where``, ``dom.zero``).  The
domain picks the small differences:

==========  ====================  ==========  ========================================
domain      scalar type           batched     sqrt
==========  ====================  ==========  ========================================
``QQ``      ``flint.fmpq``        no          exact, or :class:`AlgebraInputError`
``ARB``     ``flint.arb``         no          ball sqrt at the domain's precision
``BALL64``  :class:`Ball` arrays  yes         rigorous binary64 balls (``ball64``)
``FLOAT``   ``numpy.float64``     yes         ``numpy.sqrt``
``SYMBOLIC``  sympy expressions   no          ``sympy.sqrt``
==========  ====================  ==========  ========================================

"Batched" domains carry one value per item (3x3 submesh, position) in each
scalar, so the same formulas evaluate all items at once.  Three-valued
predicates (``nonzero``, ``sign``) return ``True``/``False``/``None`` for
scalars and, for batched domains, int8 arrays with one encoding: ``nonzero``
1 (certainly true), 0 (certainly false); ``sign`` +1, -1, 0 (an exact zero);
both ``UNDECIDED`` = 2 where the balls cannot tell (2 is no sign, so one code
serves both; ``algebra.genericity`` uses the same constants).  There is no global precision: an
``ARB`` domain carries its ``prec`` and its computations run inside
``with dom.context():``.
"""
from __future__ import annotations

import contextlib
from fractions import Fraction

import numpy as np

from .ball64 import Ball
from .errors import AlgebraInputError

__all__ = ["Domain", "QQ", "ARB", "BALL64", "FLOAT", "SYMBOLIC", "arb_domain", "TRUE", "FALSE", "UNDECIDED"]

TRUE, FALSE, UNDECIDED = 1, 0, 2     # three-valued int8 codes of batched predicates (see above)


class Domain:
    """Base class; see the module docstring for the interface."""

    name = "?"
    is_exact = False
    is_rigorous = False
    batched = False

    def context(self):
        return contextlib.nullcontext()

    @property
    def zero(self):
        return self(0)

    @property
    def one(self):
        return self(1)

    def __call__(self, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def sqrt(self, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def where(self, cond, a, b):
        """``a`` where ``cond`` else ``b`` (``cond`` a bool or bool array of
        midpoint decisions: used only to pick between equivalent formulas)."""
        return a if cond else b

    def mid(self, x):
        """Float approximation (array for batched domains)."""
        return float(x)

    def nonzero(self, x):
        """Three-valued ``x != 0``."""
        raise NotImplementedError  # pragma: no cover

    def sign(self, x):
        """+1 / -1 where certain, 0 for an exact zero, None undecided."""
        raise NotImplementedError  # pragma: no cover

    def __repr__(self):
        return f"<domain {self.name}>"


class _QQ(Domain):
    name = "QQ"
    is_exact = True
    is_rigorous = True

    def __init__(self):
        import flint
        self._fmpq = flint.fmpq
        self._fmpz = flint.fmpz

    def __call__(self, x):
        fmpq = self._fmpq
        if isinstance(x, fmpq):
            return x
        if isinstance(x, (int, np.integer)):
            return fmpq(int(x))
        if isinstance(x, self._fmpz):
            return fmpq(x)
        if isinstance(x, Fraction):
            return fmpq(x.numerator, x.denominator)
        if isinstance(x, (float, np.floating)):
            if not np.isfinite(x):
                raise AlgebraInputError(f"non-finite number {x!r} in exact input")
            n, d = float(x).as_integer_ratio()
            return fmpq(n, d)
        if isinstance(x, str):
            try:
                f = Fraction(x.strip())
            except (ValueError, ZeroDivisionError):
                raise AlgebraInputError(f"not a rational number: {x!r}") from None
            return fmpq(f.numerator, f.denominator)
        raise AlgebraInputError(f"cannot convert {type(x).__name__} {x!r} to a rational")

    def sqrt(self, x):
        x = self(x)
        if x < 0:
            raise AlgebraInputError(f"exact input needs sqrt({x}) of a negative number")
        p, q = x.p, x.q
        rp, rq = p.isqrt(), q.isqrt()
        if rp * rp != p or rq * rq != q:
            raise AlgebraInputError(
                f"exact input needs sqrt({x}), which is irrational (algebraic numbers are not "
                f"supported: use Pythagorean data or give sector angles as rational tan-halves)")
        return self._fmpq(rp, rq)

    def mid(self, x):
        return float(x.p) / float(x.q) if abs(x.p) < 2 ** 1000 else float(Fraction(int(x.p), int(x.q)))

    def nonzero(self, x):
        return x != 0

    def sign(self, x):
        return 1 if x > 0 else (-1 if x < 0 else 0)


class _ARB(Domain):
    name = "ARB"
    is_rigorous = True

    def __init__(self, prec: int = 53):
        import flint
        self._flint = flint
        self.prec = int(prec)
        self.name = f"ARB{self.prec}"

    def context(self):
        return self._flint.ctx.workprec(self.prec)

    def __call__(self, x):
        flint = self._flint
        if isinstance(x, flint.arb):
            return x
        if isinstance(x, (float, np.floating)):
            return flint.arb(float(x))  # exact: a double is a dyadic rational
        if isinstance(x, (int, np.integer)):
            return flint.arb(int(x))
        if isinstance(x, flint.fmpq):
            return flint.arb(x)
        if isinstance(x, Fraction):
            return flint.arb(flint.fmpq(x.numerator, x.denominator))
        if isinstance(x, Ball):
            return flint.arb(float(x.mid), float(x.rad))
        return flint.arb(x)

    def sqrt(self, x):
        return x.sqrt()

    def mid(self, x):
        return float(x.mid())

    def nonzero(self, x):
        if x.is_zero():
            return False
        if 0 in x:
            return None
        return True

    def sign(self, x):
        if x > 0:
            return 1
        if x < 0:
            return -1
        if x.is_zero():
            return 0
        return None


class _BALL64(Domain):
    name = "BALL64"
    is_rigorous = True
    batched = True

    def __call__(self, x):
        if isinstance(x, Ball):
            return x
        return Ball(np.asarray(x, dtype=np.float64))

    def sqrt(self, x):
        return x.sqrt()

    def where(self, cond, a, b):
        a = self(a)
        b = self(b)
        c = np.asarray(cond, dtype=bool)
        return Ball(np.where(c, a.mid, b.mid), np.where(c, a.rad, b.rad))

    def mid(self, x):
        return self(x).mid

    def nonzero(self, x):
        x = self(x)
        out = np.full(x.shape, UNDECIDED, dtype=np.int8)
        out[x.is_nonzero()] = TRUE
        out[(x.mid == 0) & (x.rad == 0)] = FALSE
        return out

    def sign(self, x):
        x = self(x)
        out = np.full(x.shape, UNDECIDED, dtype=np.int8)
        out[x.is_positive()] = 1
        out[x.is_negative()] = -1
        out[(x.mid == 0) & (x.rad == 0)] = 0
        return out


class _FLOAT(Domain):
    name = "FLOAT"
    batched = True

    def __call__(self, x):
        if isinstance(x, Ball):
            return x.mid
        return np.asarray(x, dtype=np.float64) if not isinstance(x, float) else x

    def sqrt(self, x):
        return np.sqrt(x)

    def where(self, cond, a, b):
        return np.where(cond, a, b)

    def mid(self, x):
        return np.asarray(x, dtype=np.float64)

    def nonzero(self, x):
        return np.where(np.asarray(x) != 0, TRUE, FALSE).astype(np.int8)

    def sign(self, x):
        return np.sign(x).astype(np.int8)


class _SYMBOLIC(Domain):
    name = "SYMBOLIC"
    is_exact = True

    def __call__(self, x):
        import sympy
        if isinstance(x, (float, np.floating)):
            return sympy.Rational(*float(x).as_integer_ratio())
        return sympy.sympify(x)

    def sqrt(self, x):
        import sympy
        return sympy.sqrt(x)

    def mid(self, x):
        return float(x)

    def nonzero(self, x):
        import sympy
        z = sympy.simplify(x)
        if z == 0:
            return False
        return True if z.is_nonzero else None

    def sign(self, x):
        import sympy
        z = sympy.simplify(x)
        if z.is_positive:
            return 1
        if z.is_negative:
            return -1
        if z == 0:
            return 0
        return None


QQ = _QQ()
BALL64 = _BALL64()
FLOAT = _FLOAT()
SYMBOLIC = _SYMBOLIC()
_ARB_CACHE: dict = {}


def arb_domain(prec: int = 53) -> _ARB:
    """The ``ARB`` domain at ``prec`` bits (cached)."""
    if prec not in _ARB_CACHE:
        _ARB_CACHE[prec] = _ARB(prec)
    return _ARB_CACHE[prec]


ARB = arb_domain(53)
