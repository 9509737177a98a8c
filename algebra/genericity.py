"""Genericity conditions (29), (30), (32)-(34) and property (A) (Def. A.2).

Every condition is decided in the domain's arithmetic and is three-valued:
``TRUE`` (1) certified true, ``FALSE`` (0) certified false, ``UNDECIDED`` (2)
the balls could not tell (never a float comparison); the codes are
``algebra.domains``'.  For batched domains each result
is an int8 array over submeshes; for scalar domains an array of length 1.

Conditions (coefficients normalised as in (28); A_ij of ``z^i w^j`` in T1,
B_ij of ``v^i z^j`` in T2, C_ij of ``u^i v^j`` in T3, D_ij of ``w^i u^j`` in
T4):

- (29)  ``A22, B22, C22, D22 != 0``;
- (32)  ``B20, B00, A02 != 0`` (Lemma A.1: then ``C4 != 0``), and the analogue
  for ``D4`` of G: ``D20, C02, C00 != 0``; also reported directly: ``C4``
  and ``D4`` are not the zero polynomial;
- per sample (one position's ``w, z, v, u``):
  (30) the leading coefficients of T1 and T2 in ``z`` do not vanish
  (``A22 w^2 + A21 w + A20``, ``B22 v^2 + B12 v + B02``; the skew terms
  A21, B12 are 0 for planar faces), (33) those of T3 and T4 in ``u``
  (``C22 v^2 + C21 v + C20``, ``D22 w^2 + D12 w + D02``), and
  (34) ``C4(v) != 0``, ``D4(v) != 0``;
- property (A): each of psi_1..psi_4 takes N distinct values over the
  samples, all in (0, pi) or all in (-pi, 0).  With tangents ``t = tan(psi/2)``
  (monotone) this is: every ``t`` certainly nonzero with one sign per angle,
  and the balls of one angle pairwise disjoint.
"""
from __future__ import annotations

import numpy as np

from .domains import _ARB, FALSE, TRUE, UNDECIDED
from .polys import peval

__all__ = ["tri", "tri_all", "tri_every", "tri_any", "mesh_conditions", "sample_conditions", "property_A", "TRUE", "FALSE",
           "UNDECIDED", "tri_name"]


def tri(dom, x) -> np.ndarray:
    """Three-valued ``x != 0`` as an int8 array."""
    r = dom.nonzero(x)
    if isinstance(r, np.ndarray):
        return r.astype(np.int8).ravel()
    return np.array([UNDECIDED if r is None else (TRUE if r else FALSE)], np.int8)


def tri_all(*results) -> np.ndarray:
    """Conjunction of three-valued arrays: false if any is false, true if all
    are true, else undecided."""
    if all(type(r) is np.ndarray and r.shape == (1,) for r in results):
        # one item each (scalar domains, e.g. the arb escalation): the same answer without array temporaries
        v = [int(r[0]) for r in results]
        return np.array([FALSE if FALSE in v else (TRUE if all(x == TRUE for x in v) else UNDECIDED)], np.int8)
    return _conjunction(np.stack([np.asarray(r, np.int8) for r in results]))


def tri_every(values) -> int:
    """Conjunction of all entries of one three-valued array (e.g. a condition
    over all submeshes): ``TRUE``, ``FALSE`` or ``UNDECIDED``."""
    return int(_conjunction(np.asarray(values, np.int8).reshape(-1, 1))[0])


def tri_any(R) -> np.ndarray:
    """Disjunction along the first axis: true if any is true, false if all
    are false, else undecided."""
    R = np.asarray(R, np.int8)
    out = np.full(R.shape[1:], UNDECIDED, np.int8)
    out[(R == TRUE).any(0)] = TRUE
    out[(R == FALSE).all(0)] = FALSE
    return out


def _conjunction(R):
    out = np.full(R.shape[1:], UNDECIDED, np.int8)
    out[(R == TRUE).all(0)] = TRUE
    out[(R == FALSE).any(0)] = FALSE
    return out


def tri_name(v) -> str:
    return {TRUE: "certified", FALSE: "violated", UNDECIDED: "undecided"}[int(v)]


def _scalar(dom) -> bool:
    """Whether ``dom`` is python-flint's arb (one submesh per call, the arb escalation): the three-valued
    logic below then runs on Python ints (:func:`_tri1`, :func:`_all1`, :func:`_any1`): the same answers as
    the int8 arrays of one item, without their temporaries (measured: a third of the escalation's
    condition checks)."""
    return isinstance(dom, _ARB)


def _tri1(dom, x) -> int:
    """:func:`tri` of one scalar, as an int."""
    r = dom.nonzero(x)
    return UNDECIDED if r is None else (TRUE if r else FALSE)


def _all1(vals) -> int:
    """:func:`tri_all` of one item each (false if any is false, true if all are true)."""
    return FALSE if FALSE in vals else (TRUE if all(v == TRUE for v in vals) else UNDECIDED)


def _any1(vals) -> int:
    """:func:`tri_any` of one item each (true if any is true, false if all are false)."""
    return FALSE if all(v == FALSE for v in vals) else (TRUE if TRUE in vals else UNDECIDED)


def _one(v) -> np.ndarray:
    return np.array([v], np.int8)


def mesh_conditions(dom, T, F, G) -> dict:
    """Shape conditions of a submesh (no sample needed): (29), (32), the
    analogue of (32) for D4, and ``C4, D4`` not identically zero."""
    T1, T2, T3, T4 = T
    if _scalar(dom):
        with dom.context():
            t = lambda x: _tri1(dom, x)   # noqa: E731
            return {
                "(29) A22,B22,C22,D22 != 0": _one(_all1([t(M[2][2]) for M in T])),
                "(32) B20,B00,A02 != 0": _one(_all1([t(T2[2][0]), t(T2[0][0]), t(T1[0][2])])),
                "(32') D20,C02,C00 != 0": _one(_all1([t(T4[2][0]), t(T3[0][2]), t(T3[0][0])])),
                "C4 not identically 0": _one(_any1([t(c) for c in F[4]])),
                "D4 not identically 0": _one(_any1([t(c) for c in G[4]])),
            }
    with dom.context():
        out = {
            "(29) A22,B22,C22,D22 != 0": tri_all(*[tri(dom, M[2][2]) for M in T]),
            "(32) B20,B00,A02 != 0": tri_all(tri(dom, T2[2][0]), tri(dom, T2[0][0]), tri(dom, T1[0][2])),
            "(32') D20,C02,C00 != 0": tri_all(tri(dom, T4[2][0]), tri(dom, T3[0][2]), tri(dom, T3[0][0])),
        }
        c4 = np.stack([tri(dom, c) for c in F[4]])
        d4 = np.stack([tri(dom, c) for c in G[4]])
        out["C4 not identically 0"] = tri_any(c4)
        out["D4 not identically 0"] = tri_any(d4)
    return out


def sample_conditions(dom, T, F, G, sample) -> dict:
    """Conditions (30), (33), (34) at one sample ``(w, z, v, u)``."""
    T1, T2, T3, T4 = T
    w, z, v, u = sample
    with dom.context():
        lc1 = peval([T1[2][0], T1[2][1], T1[2][2]], w)       # coefficient of z^2 in T1(z, w)
        lc2 = peval([T2[0][2], T2[1][2], T2[2][2]], v)       # coefficient of z^2 in T2(v, z)
        lc3 = peval([T3[2][0], T3[2][1], T3[2][2]], v)       # coefficient of u^2 in T3(u, v)
        lc4 = peval([T4[0][2], T4[1][2], T4[2][2]], w)       # coefficient of u^2 in T4(w, u)
        if _scalar(dom):
            t = lambda x: _tri1(dom, x)   # noqa: E731
            return {"(30)": _one(_all1([t(lc1), t(lc2)])), "(33)": _one(_all1([t(lc3), t(lc4)])),
                    "(34)": _one(_all1([t(peval(list(F[4]), v)), t(peval(list(G[4]), v))]))}
        return {
            "(30)": tri_all(tri(dom, lc1), tri(dom, lc2)),
            "(33)": tri_all(tri(dom, lc3), tri(dom, lc4)),
            "(34)": tri_all(tri(dom, peval(list(F[4]), v)), tri(dom, peval(list(G[4]), v))),
        }


def property_A(dom, samples) -> np.ndarray:
    """Property (A) (Def. A.2) of samples ``[(w, z, v, u), ...]`` (tangents of
    the half fold angles at each position), three-valued per submesh."""
    if len(samples) == 0:
        return np.array([FALSE], np.int8)
    if _scalar(dom):
        return _one(_all1([_property_A1(dom, [s[j] for s in samples]) for j in range(4)]))
    res = []
    for j in range(4):
        col = [s[j] for s in samples]
        signs = np.stack([_sign_arr(dom, x) for x in col])          # (N, B): +1, -1, 0 or UNDECIDED
        pos = (signs == 1).all(0)
        neg = (signs == -1).all(0)
        definite = (signs != UNDECIDED).all(0)
        mixed = definite & ~pos & ~neg                               # a certain zero or a sign change
        distinct = _pairwise_distinct(dom, col)
        r = np.full(signs.shape[1], UNDECIDED, np.int8)
        r[(pos | neg) & (distinct == TRUE)] = TRUE
        r[mixed | (distinct == FALSE)] = FALSE
        res.append(r)
    return tri_all(*res)


def _property_A1(dom, col) -> int:
    """One fold angle's column of :func:`property_A` for one submesh (scalar domain), as an int."""
    signs = []
    for x in col:
        sg = dom.sign(x)
        signs.append(UNDECIDED if sg is None else sg)
    pos = all(v == 1 for v in signs)
    neg = all(v == -1 for v in signs)
    mixed = all(v != UNDECIDED for v in signs) and not pos and not neg     # a certain zero or a sign change
    distinct = int(_pairwise_distinct(dom, col)[0])
    r = UNDECIDED
    if (pos or neg) and distinct == TRUE:
        r = TRUE
    if mixed or distinct == FALSE:
        r = FALSE
    return r


def _sign_arr(dom, x):
    s = dom.sign(x)
    if isinstance(s, np.ndarray):
        return s.astype(np.int8).ravel()
    return np.array([UNDECIDED if s is None else s], np.int8)


def _pairwise_distinct(dom, col):
    """TRUE if all values are certainly distinct, FALSE if two are certainly
    equal, else UNDECIDED (per submesh)."""
    from .ball64 import Ball
    n = len(col)
    if isinstance(col[0], Ball):
        lo = np.stack([np.atleast_1d(x.lower()) for x in col])
        hi = np.stack([np.atleast_1d(x.upper()) for x in col])
        mid = np.stack([np.atleast_1d(x.mid) for x in col])
        rad = np.stack([np.broadcast_to(np.atleast_1d(x.rad), np.shape(np.atleast_1d(x.mid))) for x in col])
        order = np.argsort(mid, axis=0)
        lo, hi, mid, rad = (np.take_along_axis(a, order, 0) for a in (lo, hi, mid, rad))
        sep = (hi[:-1] < lo[1:]).all(0) if n > 1 else np.ones(lo.shape[1], bool)
        point = rad == 0          # exact values (lower()/upper() round outward, so compare midpoints)
        same = ((mid[:-1] == mid[1:]) & point[:-1] & point[1:]).any(0) if n > 1 else np.zeros(lo.shape[1], bool)
        out = np.full(lo.shape[1], UNDECIDED, np.int8)
        out[sep] = TRUE
        out[same] = FALSE
        return out
    if isinstance(col[0], np.ndarray):       # floats: decided on the values themselves
        v = np.sort(np.stack([np.atleast_1d(x) for x in col]), axis=0)
        return np.where((np.diff(v, axis=0) != 0).all(0), TRUE, FALSE).astype(np.int8)
    vals = sorted(col, key=lambda x: dom.mid(x))
    out = TRUE
    for x, y in zip(vals, vals[1:]):
        d = dom.nonzero(y - x)
        if d is False:
            return np.array([FALSE], np.int8)
        if d is None:
            out = UNDECIDED
    return np.array([out], np.int8)
