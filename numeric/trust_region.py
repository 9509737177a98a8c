"""scipy's trust-region reflective least squares without bounds, its subproblem on the normal matrix.

``trust_region_lsq(fun, jac, x0, x_scale, max_nfev)`` is the algorithm of
``scipy.optimize.least_squares(method="trf")`` for a problem without bounds and with the linear loss
(scipy's ``trf_no_bounds``: Branch, Coleman & Li 1999; More 1978 for the subproblem), step for step: the
same start radius ``||x0 / scale||``, the same ``x_scale`` (a vector, or "jac": the column norms, never
decreasing), the same step quality ratio and radius update, the same ftol / xtol / gtol tests and statuses,
the same count of evaluations against ``max_nfev``.  Only the trust-region subproblem
``min ||J_h p + f||, ||p|| <= Delta`` is solved otherwise: scipy takes one SVD of the ``m x n`` scaled
Jacobian ``J_h`` per iteration and then runs More's Newton iteration on ``phi(alpha) = ||p(alpha)|| - Delta``
in the singular basis; here the same iteration (the same bracket, start, update and stopping rule,
``rtol`` 0.01, at most 10 steps) runs on Cholesky factors of ``A + alpha I``, ``A = J_h^T J_h`` (n x n):
``p(alpha) = -(A + alpha I)^-1 g_h`` and ``phi'(alpha) = -||L^-1 p||^2 / ||p||`` are the same quantities as
scipy's sums over singular values, so in exact arithmetic the iterates are scipy's.  Where ``A`` is not
safely factorisable (its reciprocal condition estimate below :data:`NORMAL_RCOND_MIN`, i.e. ``cond(J_h)``
above ~1e5, or a factorisation breaks down) the iteration falls back to scipy's own SVD path for that
iterate, so the normal equations never decide a step whose accuracy they cannot give.

Why not scipy: on the Voss fit of Table 1 row 16b (numeric.voss_refine, 1755 residuals x 347 parameters) the
SVD is 26-60 ms CPU per iteration on this 2-core VM (numpy / scipy gesdd alike, by load; 2.1 s of the 8.7 s fit,
80 SVDs), ``J_h^T J_h`` 3.5 ms and a Cholesky factor 0.8 ms (a subproblem takes 1-5 of them); the fit
8.7 -> 7.2 s.  Other candidates change the algorithm, not only its linear algebra: ``tr_solver="lsmr"`` (a
2-d subspace step), MINPACK's ``method="lm"`` (unblocked QR with pivoting per Jacobian; it counts evaluations
differently), the project's numeric.lm (sparse, Madsen-Nielsen-Tingleff damping).  The last Jacobian of a
run that stops at the evaluation cap is not evaluated (scipy evaluates it and uses it only to report the
gradient): such a run reports status 0 even where scipy, seeing a gradient below gtol there, would report 1.

The iterates differ from scipy's in rounding, and the capped Voss fits are chaotic in rounding
(notes/fit6.md): on the fit-quality campaign (notes/vsolve8.md) every fit that converges gave the same net to
1e-15, but the capped rounds of rows 17c and 23r ended farther from CC^r(M_0) (23r 6.3e-2 -> 1.2e-1; so does
scipy's own trf with the cap moved by two evaluations), so numeric.voss_refine keeps scipy by default and offers
this as ``fit_voss_net(..., solver="normal")``.  ``tr_solver="lsmr"`` and ``method="lm"`` were slower there and
farther on 16b.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, cho_solve, lapack, solve_triangular, svd

__all__ = ["TrustRegionResult", "trust_region_lsq", "NORMAL_RCOND_MIN"]

#: Reciprocal condition estimate of ``A = J_h^T J_h`` below which the subproblem is solved from the SVD of
#: ``J_h`` (scipy's path) instead of Cholesky factors of ``A + alpha I``: 1e-10 keeps the normal equations'
#: step to ~1e-6 relative (their error ~ eps cond(A)).  A performance knob deciding *how* the step is
#: computed, not whether one counts.  The Voss fits of Table 1 measured cond(J_h) <= 3.6e4 (cond(A) <= 1.3e9).
NORMAL_RCOND_MIN = 1e-10
#: scipy's ``solve_lsq_trust_region`` defaults: relative tolerance of ``||p|| = Delta``, Newton steps.
SUBPROBLEM_RTOL = 0.01
SUBPROBLEM_MAX_ITER = 10
_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class TrustRegionResult:
    """``x``, ``cost`` (0.5 ||f||^2), ``nfev``, ``njev``, ``status`` (scipy's: 0 the evaluation cap, 1 gtol,
    2 ftol, 3 xtol, 4 ftol and xtol), ``optimality`` (||g||_inf at the last Jacobian evaluated) and
    ``svd_iterations``: how many subproblems fell back to the SVD (:data:`NORMAL_RCOND_MIN`)."""

    x: np.ndarray
    cost: float
    nfev: int
    njev: int
    status: int
    optimality: float
    svd_iterations: int = 0


class _Cholesky:
    """``p(alpha)``, ``||p||``, ``phi'`` from Cholesky factors of ``A + alpha I`` (``A = J_h^T J_h``)."""

    def __init__(self, A, g):
        self.A, self.g, self.n = A, g, A.shape[0]

    def factor(self, alpha):
        c, info = lapack.dpotrf(self.A + alpha * np.eye(self.n), lower=1, clean=1)
        if info != 0:
            raise LinAlgError("not positive definite")
        return c

    def solve(self, alpha, c=None):
        c = self.factor(alpha) if c is None else c
        p = -cho_solve((c, True), self.g, check_finite=False)
        q = solve_triangular(c, p, lower=True, check_finite=False)
        pn = np.linalg.norm(p)
        return p, pn, -np.dot(q, q) / pn

    def gauss_newton(self):
        """``(full rank, p(0), ||p||, phi'(0))``: full rank where A factors with rcond >= NORMAL_RCOND_MIN;
        raises LinAlgError where A does not factor or is too ill-conditioned to decide (the SVD decides)."""
        c = self.factor(0.0)
        rcond, info = lapack.dpocon(c, np.linalg.norm(self.A, 1), uplo="L")
        if info != 0 or not rcond >= NORMAL_RCOND_MIN:
            raise LinAlgError("ill-conditioned normal matrix")
        return (True,) + self.solve(0.0, c)


class _Singular:
    """scipy's quantities in the singular basis of ``J_h`` (its ``solve_lsq_trust_region``)."""

    def __init__(self, J_h, f):
        U, self.s, Vt = svd(J_h, full_matrices=False)
        self.V, self.uf = Vt.T, U.T.dot(f)
        self.suf = self.s * self.uf
        m, n = J_h.shape
        self.full_rank = m >= n and self.s[-1] > _EPS * m * self.s[0]

    def solve(self, alpha):
        denom = self.s ** 2 + alpha
        p = -self.V.dot(self.suf / denom)
        pn = np.linalg.norm(self.suf / denom)
        return p, pn, -np.sum(self.suf ** 2 / denom ** 3) / pn

    def gauss_newton(self):
        if not self.full_rank:
            return False, None, None, None
        p = -self.V.dot(self.uf / self.s)
        pn = np.linalg.norm(p)
        return True, p, pn, self.solve(0.0)[2] if pn > 0 else 0.0


def _subproblem(model, g_norm, Delta, initial_alpha):
    """More's iteration as scipy's ``solve_lsq_trust_region`` runs it: ``(step, alpha)``."""
    full_rank, p, pn, dphi = model.gauss_newton()
    if full_rank and pn <= Delta:
        return p, 0.0
    alpha_upper = g_norm / Delta
    alpha_lower = -(pn - Delta) / dphi if full_rank else 0.0
    if initial_alpha is None or not full_rank and initial_alpha == 0:
        alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
    else:
        alpha = initial_alpha
    for _ in range(SUBPROBLEM_MAX_ITER):
        if alpha < alpha_lower or alpha > alpha_upper:
            alpha = max(0.001 * alpha_upper, (alpha_lower * alpha_upper) ** 0.5)
        _, pn, dphi = model.solve(alpha)
        phi = pn - Delta
        if phi < 0:
            alpha_upper = alpha
        ratio = phi / dphi
        alpha_lower = max(alpha_lower, alpha - ratio)
        alpha -= (phi + Delta) * ratio / Delta
        if np.abs(phi) < SUBPROBLEM_RTOL * Delta:
            break
    p = model.solve(alpha)[0]
    return p * (Delta / np.linalg.norm(p)), alpha


def _step(J_h, f, g_h, Delta, alpha, counts, normal=None):
    """The subproblem's step from the normal matrix, or from the SVD where that cannot decide.  ``normal``: a
    dict kept for one ``J_h``, where its normal matrix ``J_h^T J_h`` is computed once (a rejected step retries
    with the same ``J_h``: the same matrix, the same bits)."""
    g_norm = np.linalg.norm(g_h)
    try:
        if normal is None:
            A = J_h.T @ J_h
        else:
            A = normal.get("A")
            if A is None:
                A = normal["A"] = J_h.T @ J_h
        return _subproblem(_Cholesky(A, g_h), g_norm, Delta, alpha)
    except LinAlgError:
        counts["svd"] += 1
        return _subproblem(_Singular(J_h, f), g_norm, Delta, alpha)


def _check_termination(dF, F, dx_norm, x_norm, ratio, ftol, xtol):
    """scipy's ``check_termination``: 4 ftol and xtol, 2 ftol, 3 xtol, else None."""
    ftol_ok = dF < ftol * F and ratio > 0.25
    xtol_ok = dx_norm < xtol * (xtol + x_norm)
    return 4 if ftol_ok and xtol_ok else 2 if ftol_ok else 3 if xtol_ok else None


def _radius(Delta, actual, predicted, step_norm, bound_hit):
    """scipy's ``update_tr_radius``: ``(Delta, ratio)``."""
    ratio = actual / predicted if predicted > 0 else 1.0 if predicted == actual == 0 else 0.0
    if ratio < 0.25:
        Delta = 0.25 * step_norm
    elif ratio > 0.75 and bound_hit:
        Delta *= 2.0
    return Delta, ratio


def _jac_scale(J, scale_inv_old=None):
    """scipy's ``compute_jac_scale``: ``(scale, scale_inv)`` from the column norms, never decreasing."""
    scale_inv = np.sum(J ** 2, axis=0) ** 0.5
    if scale_inv_old is None:
        scale_inv[scale_inv == 0] = 1
    else:
        scale_inv = np.maximum(scale_inv, scale_inv_old)
    return 1 / scale_inv, scale_inv


def trust_region_lsq(fun, jac, x0, x_scale=1.0, max_nfev=None, ftol=1e-8, xtol=1e-8,
                     gtol=1e-8) -> TrustRegionResult:
    """Minimise ``0.5 ||fun(x)||^2`` from ``x0`` as ``scipy.optimize.least_squares(fun, x0, jac=jac,
    method="trf", x_scale=x_scale, max_nfev=max_nfev)`` does without bounds (module docstring).
    ``fun`` must be finite at ``x0``; a non-finite trial residual shrinks the radius (scipy's rule)."""
    x = np.array(x0, dtype=np.float64)
    n = x.size
    f = np.asarray(fun(x), dtype=np.float64)
    if not np.all(np.isfinite(f)):
        raise ValueError("Residuals are not finite in the initial point.")
    J = np.asarray(jac(x), dtype=np.float64)
    nfev, njev, counts = 1, 1, {"svd": 0}
    max_nfev = n * 100 if max_nfev is None else int(max_nfev)
    cost, g = 0.5 * np.dot(f, f), J.T.dot(f)
    jac_scale = isinstance(x_scale, str) and x_scale == "jac"
    if jac_scale:
        scale, scale_inv = _jac_scale(J)
    else:
        scale = np.resize(np.asarray(x_scale, dtype=np.float64), x.shape)
        scale_inv = 1 / scale
    ones = not jac_scale and bool(np.all(scale == 1.0))
    Delta = np.linalg.norm(x * scale_inv) or 1.0
    alpha, status = 0.0, None
    while True:
        g_norm = np.linalg.norm(g, ord=np.inf)
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break
        d = scale
        if ones:                        # x * 1.0 is x (every float): the scaled problem is the problem itself
            g_h, J_h = g, J
        else:
            g_h, J_h = d * g, J * d
        actual, normal = -1, {}
        while actual <= 0 and nfev < max_nfev:
            step_h, alpha = _step(J_h, f, g_h, Delta, alpha, counts, normal)
            Js = J_h.dot(step_h)
            predicted = -(0.5 * np.dot(Js, Js) + np.dot(step_h, g_h))
            step = d * step_h
            x_new = x + step
            f_new = np.asarray(fun(x_new), dtype=np.float64)
            nfev += 1
            step_h_norm = np.linalg.norm(step_h)
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * np.dot(f_new, f_new)
            actual = cost - cost_new
            Delta_new, ratio = _radius(Delta, actual, predicted, step_h_norm, step_h_norm > 0.95 * Delta)
            status = _check_termination(actual, cost, np.linalg.norm(step), np.linalg.norm(x), ratio, ftol, xtol)
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual > 0:
            x, f, cost = x_new, f_new, cost_new
            if status is None and nfev == max_nfev:
                break                   # the cap: scipy's last Jacobian would only report the gradient
            J = np.asarray(jac(x), dtype=np.float64)
            njev += 1
            g = J.T.dot(f)
            if jac_scale:
                scale, scale_inv = _jac_scale(J, scale_inv)
    return TrustRegionResult(x, float(cost), nfev, njev, 0 if status is None else int(status), float(g_norm),
                             counts["svd"])
