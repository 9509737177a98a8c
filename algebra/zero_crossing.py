"""Genericity conditions (32), (32') proven undecidable in balls at every precision.

The certificate's arb escalation (``algebra.certificate._escalate``) recomputes the
conditions of a submesh whose binary64 balls left one undecided, with the anchor's
coordinates as balls of radius ``delta`` (the data's precision), in arb at 128 bits and,
if anything is still undecided, at 256 bits; the record is the last precision's answer.
On Voss nets every submesh has B20 and A02 (D20, C02) vanishing to the data's precision,
so both precisions always run (notes/cert6.md: 30-43 % of such a certificate).

This module proves, before any arb arithmetic, that the first precision cannot decide:
if a coefficient ``c`` of condition (32) (B20, B00, A02) takes both signs on the box of
coordinates, every enclosure of ``c`` over the box -- arb's at any precision included --
contains 0, so ``c != 0`` is undecided there; if moreover each of the condition's three
coefficients is certainly nonzero at some point of the box, no enclosure of them is the
exact zero ball, so none is "violated", and the condition (their conjunction,
``algebra.genericity.tri_all``) is undecided at every precision.  The escalation then
starts at its last precision, whose answer the record holds either way: the same record
(tests/test_certify_identity7.py compares it with the full escalation).

The two signs are certified at points ``x + delta/2 s`` of the box, ``s`` a few fixed
opposite pairs of sign vectors (:data:`DIRECTIONS`; a coefficient that is ~0 at the
midpoint and not flat takes opposite signs on most pairs), each in binary64 point balls
(``algebra.ball64``: rigorous), all submeshes and points in one stacked call.  Between a
point of each sign ``c`` changes sign: by the intermediate value theorem on the segment
joining them (inside the box, which is convex) ``c`` vanishes on it where it is
continuous; where it is not, some divisor of its formula vanishes on the segment
(edge-length products, the normalisation ``T[1][1]``: the formula uses +, -, *, / and
square roots of sums of squares), and an arb division by a ball containing 0 gives an
indeterminate ball, which contains 0 too (it propagates: NaN times anything is NaN).  The
branch of ``algebra.geometry.half_pair`` (chosen at a ball's midpoint) scales a relation
by a positive factor that ``normalize`` removes, so every branch computes the same
normalised coefficient where it is defined; where the chosen branch's pair vanishes,
``T_raw[1][1]`` vanishes and the same indeterminate ball results.  As a further guard the
normalisations ``T_raw[k][1][1]`` must be certainly nonzero over the whole box in binary64
balls (no divisor vanishes anywhere in it).

A submesh for which any step fails (``delta`` 0, a point not inside the box, no certified
sign change) is escalated as before, from the first precision.  Cost: one call of
binary64 balls on 7 n items, ~3 ms for 16 submeshes and ~6 ms for 64, against ~0.8 ms of
python-flint arithmetic per submesh saved (measured: 16 / 64 Voss submeshes escalated at
128 and 256 bits 31 / 127 ms, at 256 bits only 18 / 65 ms).
"""
from __future__ import annotations

import numpy as np

from .ball64 import Ball
from .bricard import submesh_relations
from .domains import BALL64
from .tolerances import ZERO_CROSSING_BOX_MARGIN as BOX_MARGIN, ZERO_CROSSING_POINT_FRACTION as POINT_FRACTION

__all__ = ["CONDITIONS_32", "undecided_at_every_precision"]

#: the coefficients (relation k, i, j) of the conditions of ``algebra.genericity.mesh_conditions``
#: proven undecidable here: (32) B20, B00, A02 and (32') D20, C02, C00
CONDITIONS_32 = {"(32) B20,B00,A02 != 0": ((1, 2, 0), (1, 0, 0), (0, 0, 2)),
                 "(32') D20,C02,C00 != 0": ((3, 2, 0), (2, 0, 2), (2, 0, 0))}

_COEFS = [c for cs in CONDITIONS_32.values() for c in cs]        # the six coefficients, in order


def _directions(k, seed=20261217):
    """``k`` pairs of opposite sign vectors in the 48 coordinates (fixed: a deterministic choice)."""
    s = np.where(np.random.default_rng(seed).random((k, 48)) < 0.5, -1.0, 1.0)
    return np.concatenate([s, -s])


#: the points tested: the midpoint moved by POINT_FRACTION x delta along each of these sign vectors
#: (opposite pairs: a coefficient that is ~0 at the midpoint and not flat takes opposite signs on most pairs)
DIRECTIONS = _directions(3)


def _points(X):
    """16 points of 3-tuples of arrays from coordinates ``X`` (..., 48)."""
    return [tuple(X[..., 3 * q + e] for e in range(3)) for q in range(16)]


def _coef(T, kij):
    k, i, j = kij
    return T[k][i][j]


def undecided_at_every_precision(P0, index, delta) -> np.ndarray:
    """Per submesh (rows of ``index``, (n, 16) vertex indices of ``P0`` (nV, 3)): True where
    (32) or (32') is proven undecided in every enclosure over the coordinate box
    ``P0[index] +- delta`` (module docstring); False where not proven (then nothing is claimed)."""
    X = np.asarray(P0, float)[np.asarray(index)].reshape(len(index), 48)      # (n, 48)
    n, d = X.shape[0], float(delta)
    h = POINT_FRACTION * d
    if n == 0 or not d > 0 or not np.all(h + np.spacing(np.abs(X) + h) <= BOX_MARGIN * d):
        return np.zeros(n, bool)
    K = len(DIRECTIONS)
    pts = X[:, None, :] + h * DIRECTIONS[None]                                  # (n, K, 48)
    # one call of binary64 balls: the boxes (radius delta, n items) and the points (radius 0, K n items)
    Y = np.concatenate([X, pts.reshape(-1, 48)])
    R = np.concatenate([np.full(n, d), np.zeros(K * n)])
    with np.errstate(all="ignore"):
        sysb = submesh_relations(BALL64, [tuple(Ball(c, R) for c in q) for q in _points(Y)])
    guard = np.all([sysb.T_raw[k][1][1].is_nonzero()[:n] for k in range(4)], axis=0)          # (n,)
    pos, neg = {}, {}
    for c in _COEFS:
        v = _coef(sysb.T, c)[n:]
        pos[c] = v.is_positive().reshape(n, K).any(1)
        neg[c] = v.is_negative().reshape(n, K).any(1)
    nonzero = {c: pos[c] | neg[c] for c in _COEFS}            # certainly nonzero at a point of the box
    both_signs = {c: pos[c] & neg[c] for c in _COEFS}          # both signs in the box: a zero in it
    out = np.zeros(n, bool)
    for coefs in CONDITIONS_32.values():
        crossing = np.any([both_signs[c] for c in coefs], axis=0)
        never_zero = np.all([nonzero[c] for c in coefs], axis=0)
        out |= crossing & never_zero
    return out & guard
