"""A residual block with a sparse finite-difference Jacobian, for numeric.lm.

:class:`FDBlock` wraps a vectorised residual function ``fun(x) -> r`` and its
structural Jacobian pattern (0/1 sparse matrix).  Columns that share no row
are grouped (greedy colouring, as Curtis, Powell and Reid 1974), and one
forward difference per group fills all of its columns: about as many
residual evaluations per Jacobian as the widest row has entries.  The block
runs on the project's LM (numeric.lm.levenberg_marquardt) through a
one-group VariableLayout (padded to whole 3-vectors, the padding fixed).

scipy.optimize's ``approx_derivative`` does the same grouping but is private
API (``scipy.optimize._numdiff``); this is 40 lines.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..lm import LMOptions, levenberg_marquardt
from ..problem import Problem, VariableLayout
from ..residuals import ResidualBlock

__all__ = ["FDBlock", "column_groups", "FD_STEP"]

#: Relative forward-difference step (about the square root of the float64 epsilon).  Measured
#: on the cross-field problem of a 7 x 7 pair: central differences (step 6e-6) reach the same
#: (26) residual, 1.6e-15, in the same 23 LM iterations at 1.4x the CPU time.
FD_STEP = 1.5e-8


def column_groups(pattern: sp.spmatrix) -> np.ndarray:
    """(n_cols,) int: a colour per column, columns of one colour share no row."""
    P = sp.csc_matrix(pattern)
    n_rows, n_cols = P.shape
    colour = np.empty(n_cols, dtype=np.int64)
    occupied = []
    for j in range(n_cols):
        rows = P.indices[P.indptr[j]:P.indptr[j + 1]]
        for c, occ in enumerate(occupied):
            if not occ[rows].any():
                occ[rows] = True
                colour[j] = c
                break
        else:
            occ = np.zeros(n_rows, dtype=bool)
            occ[rows] = True
            occupied.append(occ)
            colour[j] = len(occupied) - 1
    return colour


class FDBlock(ResidualBlock):
    """``fun`` (n,) -> (m,) with Jacobian pattern ``pattern`` (m, n); name ``c_fd``."""

    name = "c_fd"

    def __init__(self, fun, pattern: sp.spmatrix, weight: float = 1.0):
        self.weight = float(weight)
        n = pattern.shape[1]
        self.pad = (-n) % 3      # whole 3-vectors for VariableLayout: padding with residual = its value
        self.fun = fun if not self.pad else (lambda x: np.concatenate([fun(x[:n]), x[n:]]))
        if self.pad:
            pattern = sp.bmat([[pattern, None], [None, sp.identity(self.pad)]])
        P = sp.coo_matrix(pattern)
        P.sum_duplicates()
        self.n = P.shape[1]
        self.n_residuals = P.shape[0]
        self.rows, self.cols = P.row.astype(np.int64), P.col.astype(np.int64)
        self.colour = column_groups(P)

    def evaluate(self, z, jacobian=False):
        x = z[:self.n]
        r = self.fun(x)
        if not jacobian:
            return r, None
        vals = np.empty(self.rows.size)
        step = FD_STEP * np.maximum(1.0, np.abs(x))
        col_colour = self.colour[self.cols]
        for c in range(int(self.colour.max()) + 1):
            sel = self.colour == c
            xp = x.copy()
            xp[sel] += step[sel]
            dr = self.fun(xp) - r
            k = col_colour == c
            vals[k] = dr[self.rows[k]] / step[self.cols[k]]
        return r, vals

    def solve(self, x0, max_iterations: int):
        """LM (numeric.lm) from ``x0``: ``(x, LMResult)``."""
        lay = VariableLayout()
        lay.add("x", np.concatenate([x0, np.zeros(self.pad)]).reshape(-1, 3))
        prob = Problem(lay, [self])
        res = levenberg_marquardt(prob, LMOptions(max_iterations=int(max_iterations)))
        return prob.full(res.x)[:self.n - self.pad], res
