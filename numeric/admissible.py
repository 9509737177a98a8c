"""The admissible set of the optimisations: no face collapses, no corner goes flat.

A mesh with a collapsed face (two vertices of a face meeting) or a corner of 0
or 180 degrees flexes trivially -- the face turns about a straight hinge, and
the vertex relations (28) of the paper, which need every sector angle in
(0, pi), do not describe it -- so Levenberg-Marquardt reaches "isometric and
flexible" cheaply there and the result says nothing about the mesh.  Measured:
row 17b of Table 1 collapsed an edge to 3e-10 mean edge lengths; making a
random skew 3x3 2nd order flexible (3.1) drove an interior corner to
|sin| = 5e-3 (0.3 degrees from flat), and the interpolation from it to 3e-6,
which algebra's certificate rejects as a degenerate vertex star.

:func:`non_degenerate` is the test numeric.lm's ``admissible`` calls on every
trial point: every vertex pair of a face at least ``fraction`` of its shortest
length over the start positions, and every corner's ``|sin|``
(numeric.metrics.corner_sines) at least ``fraction`` of its smallest start
value.  Relative floors, so a start that is already thin somewhere is not
refused; a step that thins it by another factor ``1 / fraction`` is.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .metrics import corner_sines, face_pair_list
from .tolerances import ADMISSIBLE_FRACTION

__all__ = ["non_degenerate", "ADMISSIBLE_FRACTION"]

#: numeric.tolerances.ADMISSIBLE_FRACTION (re-exported: the flexion generators import it here).


def non_degenerate(F, start, fraction: float) -> Callable[[np.ndarray], bool]:
    """``ok(X)`` for positions ``X`` (N, nV, 3) (or (nV, 3)): True when no
    face pair is shorter and no corner flatter than ``fraction`` times its
    start value (minimum over the start positions ``start`` (N0, nV, 3))."""
    F = np.asarray(F)
    start = np.asarray(start, dtype=float).reshape(-1, *np.shape(start)[-2:])
    pairs = face_pair_list(F)
    d0 = start[:, pairs[:, 0]] - start[:, pairs[:, 1]]
    floor2 = (fraction ** 2) * np.einsum("npk,npk->np", d0, d0).min(axis=0)
    sfloor = fraction * corner_sines(start, F).min(axis=0)

    def ok(X) -> bool:
        X = np.asarray(X, dtype=float).reshape(-1, *start.shape[1:])
        d = X[:, pairs[:, 0]] - X[:, pairs[:, 1]]
        if not np.all(np.einsum("npk,npk->np", d, d) >= floor2):
            return False
        return bool(np.all(corner_sines(X, F) >= sfloor))
    return ok
