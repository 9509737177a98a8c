"""Make a user's pair checkerboard-isometric: the energy of (8) on the project's LM
(paper 3.2 step 1, "e.g., using the method of Jiang et al. 2020"; 2.2.1).

Minimises, over the vertices of ``M'`` with ``M`` held fixed,

    E = sum_f sum_{k=1..3} (c_f,k / s^2)^2  +  lambda_prox * sum_i (|v'_i - v'_i,0| / s)^2

where ``c_f`` are the three differences of (8) (``|v0 - v2|^2``, ``|v1 - v3|^2`` and
``<v0 - v2, v1 - v3>``, M minus M'), ``s^2`` the mean squared face diagonal of M
and ``v'_i,0`` the given M'.  The proximity term is a plain regulariser that
keeps M' near its input (Jiang et al. use closeness to the surface and
fairness; not implemented here).  With ``polish`` a second LM run from the
result drops the proximity term, so (8) can be met to rounding.

Default: no proximity term (one run).  Measured (plane / cylinder, grid turned
0.3, M' perturbed by 0.1 h per coordinate, benchmarks/remesh_foundations.py):
with lambda_prox = 1e-4, 1e-2 or 0.1 the first run hits LM's 100-iteration limit
(2.5 / 15 / 32 s at 9 / 17 / 33 vertices a side) and the final displacement is
the same as without it (0.25-0.32 face diagonals); without it LM converges in
8 / 15 / 28 iterations (0.05 / 0.4 / 3.0 s).  LM's damped steps from the given
M' already stay near it (the problem has about as many unknowns, 3 nV, as
conditions, 3 nF).  Solved by :func:`numeric.lm.levenberg_marquardt`
(Madsen et al. 2004) with analytic sparse Jacobians.  The result says whether
(8) was reached (``max_relative`` of the residual at most the target), never
assumes it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from ..lm import LMOptions, LMResult, levenberg_marquardt
from ..problem import Problem, VariableLayout
from ..residuals import ResidualBlock
from .isometry import IsometryResidual, checkerboard_residual
from .pairs import SurfacePair

__all__ = ["CCheckerboard", "IsometrizeOptions", "IsometrizeResult", "make_checkerboard_isometric"]


class CCheckerboard(ResidualBlock):
    """The three conditions (8) per face, scaled by ``1 / scale2``.

    F : (nF, 4) int; X, Y : (nV, 3) int index arrays of M and M' into z.
    Residual order: face-major, then (|v0 - v2|^2, |v1 - v3|^2, <v0 - v2, v1 - v3>).
    """

    name = "c_cb"

    def __init__(self, F, X, Y, scale2: float, weight: float = 1.0):
        self.weight = float(weight)
        self.F = np.asarray(F, dtype=np.int64)
        self.X, self.Y = np.asarray(X), np.asarray(Y)
        self.inv = 1.0 / float(scale2)
        cols = np.concatenate([self.X[self.F].reshape(-1, 12), self.Y[self.F].reshape(-1, 12)], axis=1)
        self._pattern(np.repeat(cols[:, None, :], 3, axis=1))

    def evaluate(self, z, jacobian=False):
        x = z[self.X[self.F]]  # (nF, 4, 3)
        y = z[self.Y[self.F]]
        e, g = x[:, 0] - x[:, 2], x[:, 1] - x[:, 3]
        f, h = y[:, 0] - y[:, 2], y[:, 1] - y[:, 3]
        dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
        c = np.stack([dot(e, e) - dot(f, f), dot(g, g) - dot(h, h), dot(e, g) - dot(f, h)], axis=1) * self.inv
        if not jacobian:
            return c.ravel(), None
        nF, zero = self.F.shape[0], np.zeros_like(e)
        J = np.empty((nF, 3, 8, 3))
        J[:, 0] = np.stack([2 * e, zero, -2 * e, zero, -2 * f, zero, 2 * f, zero], axis=1)
        J[:, 1] = np.stack([zero, 2 * g, zero, -2 * g, zero, -2 * h, zero, 2 * h], axis=1)
        J[:, 2] = np.stack([g, e, -g, -e, -h, -f, h, f], axis=1)
        return c.ravel(), (J * self.inv).ravel()


class _Proximity(ResidualBlock):
    """``(z[cols] - target) / scale``: keeps M' near its input."""

    name = "c_prox"

    def __init__(self, Y, target, scale: float, weight: float):
        self.weight = float(weight)
        self.cols = np.asarray(Y, dtype=np.int64).ravel()
        self.rows = np.arange(self.cols.size, dtype=np.int64)
        self.n_residuals = self.cols.size
        self.target = np.asarray(target, dtype=np.float64).ravel()
        self.inv = 1.0 / float(scale)

    def evaluate(self, z, jacobian=False):
        c = (z[self.cols] - self.target) * self.inv
        return c, (np.full(c.size, self.inv) if jacobian else None)


@dataclass(frozen=True)
class IsometrizeOptions:
    """proximity : lambda_prox; polish : a second run without the proximity term;
    target : the relative residual of (8) called reached; lm : LMOptions (each run)."""

    proximity: float = 0.0
    polish: bool = True
    target: float = 1e-8
    lm: LMOptions = LMOptions(max_iterations=100)


@dataclass(frozen=True)
class IsometrizeResult:
    """pair : the pair with the optimised M'; before, after : residuals of (8);
    reached : ``after.max_relative <= options.target``; displacement : max
    |v' - v'_0| over the mean face diagonal of M; lm : the LM record."""

    pair: SurfacePair
    before: IsometryResidual
    after: IsometryResidual
    reached: bool
    displacement: float
    lm: LMResult
    polish_lm: "LMResult | None" = None


def make_checkerboard_isometric(pair: SurfacePair, options: IsometrizeOptions = IsometrizeOptions()
                                ) -> IsometrizeResult:
    """Move M' (``pair.V1``) to satisfy (8) against the fixed M (``pair.V0``)."""
    if not (np.isfinite(options.proximity) and options.proximity >= 0):
        raise MeshError(f"proximity must be finite and >= 0, got {options.proximity!r}")
    d1 = pair.V0[pair.F[:, 0]] - pair.V0[pair.F[:, 2]]
    d2 = pair.V0[pair.F[:, 1]] - pair.V0[pair.F[:, 3]]
    scale2 = float(np.mean(0.5 * (np.sum(d1 * d1, axis=1) + np.sum(d2 * d2, axis=1))))
    res = _solve(pair, pair.V1, scale2, options.proximity, options.lm)
    V1, polish = res[0], None
    if options.polish and options.proximity > 0:
        V1, polish = _solve(pair, V1, scale2, 0.0, options.lm)
    out = SurfacePair(pair.V0, V1, pair.F, pair.grid_shape, pair.params, pair.name)
    after = checkerboard_residual(out)
    disp = float(np.max(np.linalg.norm(V1 - pair.V1, axis=1)) / np.sqrt(scale2))
    return IsometrizeResult(out, checkerboard_residual(pair), after, after.max_relative <= options.target, disp,
                            res[1], polish)


def _solve(pair, V1_start, scale2, proximity, lm_options):
    layout = VariableLayout()
    X = layout.add("X", pair.V0)
    Y = layout.add("Y", V1_start)
    layout.fix("X")
    blocks = [CCheckerboard(pair.F, X, Y, scale2), _Proximity(Y, pair.V1, np.sqrt(scale2), proximity)]
    res = levenberg_marquardt(Problem(layout, blocks), lm_options)
    return layout.values(res.z, "Y"), res
