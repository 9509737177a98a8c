"""Stage 2 of the sequence solver: the start derivatives.

Positions start where the caller puts them (copies of M_0, the straight
path between two positions, an extrapolation along the derivatives).  The
derivatives start from the exact E_flex,1 minimiser and the least-squares
accelerations of (15) (numeric.scenarios.initial_derivatives, 3.1), or from
the caller's derivatives, rescaled to fulfil (17) when asked.
"""
from __future__ import annotations

import numpy as np

from ..scenarios import initial_derivatives
from .inputs import SequenceInput
from .options import SequenceOptions

__all__ = ["start_derivatives", "normalised_derivatives"]


def normalised_derivatives(d1: np.ndarray, d2: np.ndarray):
    """Derivatives ``(l d1, l^2 d2)`` of every position (N, nV, 3), scaled units,
    with ``l`` per position such that c_fl,norm (17) holds: the mean of
    ``|l d1_i|^2`` is 1.  (15) is homogeneous under this scaling
    (``c_fl,1 -> l c_fl,1``, ``c_fl,2 -> l^2 c_fl,2``), so a flexion stays a
    flexion; positions whose velocities vanish are left as they are."""
    m = np.mean(np.sum(d1 * d1, axis=2), axis=1)                 # (N,)
    lam = np.where(m > 0, 1.0 / np.sqrt(np.where(m > 0, m, 1.0)), 1.0)
    return d1 * lam[:, None, None], d2 * (lam * lam)[:, None, None]


def start_derivatives(inp: SequenceInput, Ps: np.ndarray, opts: SequenceOptions):
    """``(D1, D2)`` (scaled units, (N, nV, 3)) at positions ``Ps``: the given
    derivatives (normalised if ``opts.normalise_derivatives``) or
    numeric.scenarios.initial_derivatives; ``(None, None)`` for order 0."""
    if opts.order == 0:
        return None, None
    if inp.derivatives_s is None:
        return initial_derivatives(Ps, inp.F, opts.order, opts.fixed_face, opts.weights)
    d1, d2 = inp.derivatives_s
    d2 = np.zeros_like(d1) if d2 is None else d2
    if opts.normalise_derivatives:
        d1, d2 = normalised_derivatives(d1, d2)
    return d1, d2
