"""Regularised Newton iteration of paper 4.3.1 for underdetermined systems F(X) = 0.

4.3.1: "Such a system, written as F(X) = 0, is solved by a regularized Newton
method": each step solves the linearised system ``F(X) + J h = 0`` for the
minimum-norm ``h`` (``h = -J^+ F(X)``, Moore-Penrose pseudo-inverse), so the
iteration lands on the variety near the initial guess (Gauss-Newton on an
underdetermined system converges quadratically to a nearby point of a smooth
variety).  ``J`` is by central differences (the systems here have at most 16
unknowns and a dozen equations; an analytic Jacobian would save microseconds).

Libraries measured: ``scipy.optimize.least_squares`` (trust-region, LM) does
not take the minimum-norm step in the null space (its regularisation moves the
solution along the variety, away from the user's guess) and ``scipy.optimize.root``
requires a square system; ``numpy.linalg.pinv`` is exactly the paper's step, so
the loop below is ten lines around it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["NewtonOptions", "NewtonResult", "regularised_newton"]


@dataclass(frozen=True)
class NewtonOptions:
    """tol: stop when ||F(X)|| < tol; max_iterations; step: central difference
    step of the Jacobian; max_step: largest accepted ||h|| (longer steps are
    scaled down, a damping that keeps the iteration away from poles)."""

    tol: float = 1e-13
    max_iterations: int = 60
    step: float = 1e-7
    max_step: float = 0.5
    stall_iterations: int = 12
    stall_factor: float = 0.5
    rcond: float = 1e-15          # relative cut of small singular values in the pseudo-inverse (numpy's default)


@dataclass(frozen=True)
class NewtonResult:
    """x (n,); iterations; residual ||F(x)||; converged (residual < tol)."""

    x: np.ndarray
    iterations: int
    residual: float
    converged: bool


def _jacobian(fun, x, h, vectorised=False):
    if vectorised:                      # fun takes (B, n) -> (B, m): all differences in one call
        E = h * np.eye(x.size)
        R = np.asarray(fun(np.concatenate([x + E, x - E])))
        return ((R[:x.size] - R[x.size:]) / (2 * h)).T
    cols = []
    for e in np.eye(x.size):
        cols.append((fun(x + h * e) - fun(x - h * e)) / (2 * h))
    return np.stack(cols, axis=1)


def regularised_newton(fun: Callable[[np.ndarray], np.ndarray], x0,
                       options: NewtonOptions = NewtonOptions(), vectorised: bool = False) -> NewtonResult:
    """Solve ``fun(x) = 0`` by ``x <- x - pinv(J(x)) fun(x)`` (4.3.1) from ``x0``.

    fun : (n,) -> (m,) float, m <= n typically.  Non-finite residuals stop the
    iteration (not converged).  ``vectorised``: fun also maps (B, n) -> (B, m) (the
    Jacobian's 2n evaluations then take one call).  Returns a :class:`NewtonResult`.
    """
    x = np.array(x0, dtype=np.float64)
    r = np.asarray(fun(x), dtype=np.float64)
    history = []
    for it in range(options.max_iterations):
        res = float(np.linalg.norm(r))
        if not np.isfinite(res):
            return NewtonResult(x, it, res, False)
        if res < options.tol:
            return NewtonResult(x, it, res, True)
        history.append(res)
        k = options.stall_iterations
        if len(history) > k and not res < options.stall_factor * history[-1 - k]:
            return NewtonResult(x, it, res, False)
        J = _jacobian(fun, x, options.step, vectorised)
        if not np.all(np.isfinite(J)):
            return NewtonResult(x, it, res, False)
        h = -np.linalg.pinv(J, rcond=options.rcond) @ r
        nh = float(np.linalg.norm(h))
        if nh > options.max_step:
            h *= options.max_step / nh
        x = x + h
        r = np.asarray(fun(x), dtype=np.float64)
    res = float(np.linalg.norm(r))
    return NewtonResult(x, options.max_iterations, res, bool(res < options.tol))
