"""scipy's two-point finite-difference Jacobian, its columns evaluated in one batched call.

``scipy.optimize.least_squares(fun, x0)`` without ``jac`` differences ``fun`` once per parameter
(scipy.optimize._numdiff.approx_derivative, method "2-point", no bounds): step
``h_i = sqrt(eps) sign(x_i) max(1, |x_i|)`` (sign +1 at 0), column ``(fun(x + h_i e_i) - fun(x)) / ((x_i +
h_i) - x_i)``.  The class fits of qmm.pipelines.class_refine (numeric.voss_refine's angle start,
numeric.tnet_refine, numeric.translational_refine, numeric.helical_refine) evaluate residuals whose cost is
mostly Python overhead per call on small arrays, so one call on the stack of the ``k`` shifted parameter
vectors costs little more than one evaluation.  :func:`two_point_jacobian` takes the same steps and the same
quotients as scipy: with a batched residual that gives each row the bits of the unbatched one, the Jacobian
-- and so every iterate of least_squares -- is scipy's to the bit (tests/test_fit_jacobians.py compares
against ``approx_derivative``).  Exact Jacobians (complex step, analytic) were not used here: they change
the iterates, and the fits are not convex (notes/voss5.md: a 1e-7 change of a start moved a capped Voss fit
from 3.9e-2 to 5.9e-2); the same differences at a batch's cost keep the fitted nets as they were.
"""
from __future__ import annotations

import numpy as np

__all__ = ["two_point_jacobian", "batched_least_squares_jac"]

#: scipy's relative step of the two-point scheme (float64): sqrt of the machine epsilon.
RELATIVE_STEP = np.finfo(np.float64).eps ** 0.5


def two_point_jacobian(batch_fun, x0, f0) -> np.ndarray:
    """``(m, k)`` two-point Jacobian of ``batch_fun`` at ``x0`` (k,), ``f0 = batch_fun(x0[None])[0]`` (m,):
    ``batch_fun`` maps parameter vectors (B, k) to residuals (B, m) in one call."""
    x0 = np.asarray(x0, dtype=np.float64)
    sign = (x0 >= 0).astype(float) * 2 - 1
    h = RELATIVE_STEP * sign * np.maximum(1.0, np.abs(x0))
    X = np.repeat(x0[None, :], x0.size, axis=0)
    idx = np.arange(x0.size)
    X[idx, idx] = x0 + h
    dx = (x0 + h) - x0
    F = np.asarray(batch_fun(X), dtype=np.float64).reshape(x0.size, -1)
    return ((F - np.asarray(f0, dtype=np.float64).ravel()[None, :]) / dx[:, None]).T


def batched_least_squares_jac(batch_fun):
    """``(fun, jac)`` for scipy least_squares from ``batch_fun`` (B, k) -> (B, m): ``fun(x)`` one row, and
    ``jac(x)`` the two-point Jacobian of :func:`two_point_jacobian` (scipy's steps), with ``f0`` the last
    ``fun`` value at that ``x`` (least_squares differences at the point it just evaluated)."""
    last = {}

    def fun(x):
        f = np.asarray(batch_fun(np.asarray(x, dtype=np.float64)[None, :]), dtype=np.float64).reshape(-1)
        last["x"], last["f"] = np.array(x, dtype=np.float64), f
        return f

    def jac(x):
        x = np.asarray(x, dtype=np.float64)
        f0 = last["f"] if "x" in last and np.array_equal(last["x"], x) else fun(x)
        return two_point_jacobian(batch_fun, x, f0)

    return fun, jac
