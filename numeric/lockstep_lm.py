"""Levenberg-Marquardt for many small dense least-squares problems at once, in lockstep.

The class fits' axis searches (numeric.tnet_refine: 4 parameters, 8 starts per grid orientation) solve the
same small problem from several starts.  Run one by one through ``scipy.optimize.least_squares`` (trf), each
iteration costs a residual call, a Jacobian call and trf's bookkeeping (an SVD of the Jacobian, the trust
region's secular equation), mostly Python overhead on arrays of a few thousand entries: on Table 1's row 18b
the 16 starts took 636 evaluations and 409 Jacobians, 0.26 s CPU, for 16 least-squares problems of 4
parameters (notes/tfit8.md).  Here every start is a problem of one batch: each iteration evaluates the trial
points of all unfinished problems in **one** residual call and their two-point Jacobians in **one** more,
and solves the damped k x k systems of all of them in one batched eigen-decomposition.

Method: Levenberg-Marquardt with the damping update of Madsen, Nielsen and Tingleff ("Methods for non-linear
least squares problems", 2004, Algorithm 3.16: ``mu0 = tau max diag(J^T J)``; on a gain ratio ``rho > 0``
the step is taken and ``mu *= max(1/3, 1 - (2 rho - 1)^3)``, ``nu = 2``; else ``mu *= nu``, ``nu *= 2``), in
the variables scaled by ``x_scale`` (scipy's meaning: ``x = x_scale * u``).  The step solves
``(M + mu I) h = -J_u^T f`` by the eigen-decomposition of the k x k model Hessian ``M``, once per Jacobian
(a rejected step only changes ``mu``).  ``M = J_u^T J_u + S`` with the secant second-order term ``S`` of
Dennis, Gay and Welsch (NL2SOL, ACM TOMS 7 (1981) 348-368: the structured update of ``sum f_i Hess f_i``
from ``(J_+ - J)^T f_+``, with its sizing), reset to ``J_u^T J_u`` where ``M`` is not positive definite or
a step shows no positive curvature: the T-net fit is a large-residual problem, where Gauss-Newton's ``J^T J``
alone converged linearly, ~0.74 per evaluation on row 16b (notes/tfit8.md).  The Jacobian is
scipy's two-point finite difference (numeric.fd_jacobian's steps ``sqrt(eps) sign(x) max(1, |x|)``), so a
problem's stationary points -- where ``J_fd(x)^T f(x) = 0`` -- are the ones least_squares(trf) with its
default differences converges to; the paths there differ, so a start may reach another stationary point
than trf from the same start (tests/test_lockstep_lm.py compares the two on the fits' problems).

``method="trust"`` replaces the damping by scipy trf's trust region (its radius rule, the damped step on the
radius by Newton on the secular equation, trf's xtol test after the trial step): the helical-lattice and
translational fits, whose Levenberg-Marquardt steps from some starts left for a valley running off to an
infinite radius where trf's bounded first steps did not (notes/fits9.md).

Stops, per problem (scipy's tests, same meaning of the tolerances): ``gtol`` -- ``|J_u^T f|_inf < gtol``;
``xtol`` -- ``|h| < xtol (xtol + |u|)``; ``ftol`` -- an accepted step with ``dF < ftol F`` and ``rho > 0.25``;
or ``max_nfev`` residual evaluations (the Jacobians' differences not counted, as least_squares counts).

Libraries measured: scipy.optimize.least_squares (trf and lm) solves one problem per call (a loop over the
starts; its per-iteration overhead is what this removes); its "lm" method (MINPACK) would also need one
call per start.  No library batches independent small problems in lockstep without a new dependency (jax).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fd_jacobian import RELATIVE_STEP

__all__ = ["LockstepResult", "lockstep_least_squares", "two_point_jacobians"]

#: Madsen-Nielsen-Tingleff's initial damping factor (``mu0 = tau max diag(J^T J)``).
INITIAL_DAMPING = 1e-3
#: Gain ratio above which an ftol stop counts (scipy's check_termination).
FTOL_RATIO = 0.25
#: A model Hessian ``J^T J + S`` whose smallest eigenvalue is below this fraction of its largest is
#: replaced by ``J^T J`` (the secant term reset): the damped step then stays a descent step.
SECANT_DEFINITENESS = 1e-14
#: The trust-region variant (``method="trust"``): scipy trf's radius rule (shrink to a quarter of the step
#: below this gain ratio, double a step on the boundary above the next), the secular equation solved to this
#: relative accuracy of the step length in at most TRUST_NEWTON_STEPS Newton steps (scipy's
#: solve_lsq_trust_region: rtol 0.01, 10 iterations), a step counted on the boundary from this fraction of it.
TRUST_SHRINK_RATIO, TRUST_GROW_RATIO, TRUST_BOUNDARY = 0.25, 0.75, 0.95
TRUST_RTOL, TRUST_NEWTON_STEPS = 0.01, 10
#: The secular equation's first damping, relative to the model's largest eigenvalue (a singular model's
#: Gauss-Newton step is infinite; this keeps the first Newton point finite and below the root).
TRUST_MU_FLOOR = 1e-12
#: Scipy's status codes, reused: max_nfev, gtol, ftol, xtol.
STATUS_MAX_NFEV, STATUS_GTOL, STATUS_FTOL, STATUS_XTOL = 0, 1, 2, 3
_TINY = np.finfo(float).tiny


@dataclass(frozen=True)
class LockstepResult:
    """Per problem (S of them): ``x`` (S, k), ``fun`` (S, M) the residual at ``x``, ``cost`` (S,)
    ``0.5 |fun|^2``, ``nfev`` (S,) residual evaluations, ``status`` (S,) scipy's codes (0 max_nfev, 1 gtol,
    2 ftol, 3 xtol)."""

    x: np.ndarray
    fun: np.ndarray
    cost: np.ndarray
    nfev: np.ndarray
    status: np.ndarray


def _row_norms(a):
    """``np.linalg.norm(a, axis=1)`` of a real (S, k) array, as numpy computes it (``sqrt`` of the sum of the
    squares), without its wrapper: the same bytes."""
    return np.sqrt(np.add.reduce(a * a, axis=1))


def two_point_jacobians(batch_fun, X, F0, idx) -> np.ndarray:
    """``(S, M, k)`` two-point Jacobians of problems ``idx`` (S,) at ``X`` (S, k) with residuals ``F0``
    (S, M), in one call ``batch_fun(Z (S k, k), problem index (S k,))``: scipy's steps and quotients
    (numeric.fd_jacobian.two_point_jacobian, per problem)."""
    S, k = X.shape
    sign = (X >= 0).astype(float) * 2 - 1
    h = RELATIVE_STEP * sign * np.maximum(1.0, np.abs(X))
    Z = np.repeat(X[:, None, :], k, axis=1)                      # (S, k, k): row j moves parameter j
    ar = np.arange(k)
    Xh = X + h
    Z[:, ar, ar] = Xh
    dx = Xh - X
    F = batch_fun(Z.reshape(S * k, k), np.repeat(idx, k)).reshape(S, k, -1)
    return np.swapaxes((F - F0[:, None, :]) / dx[:, :, None], 1, 2)


def _model(A, Sm):
    """Per problem the eigen-decomposition ``(w (S, k), Q (S, k, k))`` of the model Hessian ``A + Sm``
    (``A = Ju^T Ju``, ``Sm`` the secant second-order term), or of ``A`` alone where ``A + Sm`` is not
    positive definite (that problem's ``Sm`` is reset to 0, in place).  ``Sm`` None: Gauss-Newton's model
    ``A`` (what ``Sm = 0`` gives, bit for bit: ``A`` has no ``-0.0``, an einsum's sums start from ``+0.0``, so
    ``A + 0 == A``; and a problem's ``A`` decomposed again would give its own bytes again)."""
    if Sm is None:
        w, Q = np.linalg.eigh(A)
        return np.maximum(w, 0.0), Q
    w, Q = np.linalg.eigh(A + Sm)
    bad = w[:, 0] <= SECANT_DEFINITENESS * np.maximum(w[:, -1], _TINY)
    if np.any(bad):
        Sm[bad] = 0.0
        w[bad], Q[bad] = np.linalg.eigh(A[bad])
    return np.maximum(w, 0.0), Q


def _secant_update(Sm, s, y, ys):
    """Dennis, Gay and Welsch's update of the second-order term (NL2SOL, ACM TOMS 7 (1981), eq. 4.4, with
    its sizing ``tau = min(1, |s.ys| / |s.Sm s|)``): ``Sm`` (S, k, k) after the steps ``s`` (S, k), with
    ``y = g_+ - g`` and ``ys = (J_+ - J)^T f_+`` (S, k); a problem with ``y.s <= 0`` (no positive curvature
    along its step) restarts from ``S = 0``, Gauss-Newton's model."""
    ysd = np.einsum("sk,sk->s", y, s)
    ok = ysd > 0
    if not np.any(ok):
        return np.zeros_like(Sm)
    every = bool(ok.all())                                       # (no copies when every problem updates)
    if not every:
        Sm, s, y, ys, ysd = Sm[ok], s[ok], y[ok], ys[ok], ysd[ok]
    sSs = np.einsum("sk,skj,sj->s", s, Sm, s)
    tau = np.where(sSs != 0, np.minimum(1.0, np.abs(np.einsum("sk,sk->s", s, ys)) / np.where(sSs != 0, np.abs(sSs), 1.0)), 1.0)
    Sm = tau[:, None, None] * Sm
    v = ys - np.einsum("skj,sj->sk", Sm, s)
    Sn = Sm + (v[:, :, None] * y[:, None, :] + y[:, :, None] * v[:, None, :]) / ysd[:, None, None] \
        - (np.einsum("sk,sk->s", v, s) / ysd ** 2)[:, None, None] * y[:, :, None] * y[:, None, :]
    if every:
        return Sn
    out = np.zeros((ok.size,) + Sn.shape[1:])
    out[ok] = Sn
    return out


def _damped_steps(w, Q, g, mu):
    """Per problem the step ``h`` (S, k) of ``(M + mu I) h = -g`` (``M = Q diag(w) Q^T`` the model Hessian)
    and the predicted reduction ``0.5 h . (mu h - g) = -(g.h + 0.5 h.M h)`` (S,) of the model (Madsen,
    Nielsen and Tingleff, eq. 3.14)."""
    h = -np.einsum("sij,sj->si", Q, np.einsum("sji,sj->si", Q, g) / (w + mu[:, None]))
    return h, 0.5 * np.einsum("sk,sk->s", h, mu[:, None] * h - g)


def _trust_steps(w, Q, g, radius):
    """Per problem the step ``h`` (S, k) of the trust-region subproblem ``min g.h + 0.5 h.M h``, ``|h| <=
    radius`` (``M = Q diag(w) Q^T`` positive semi-definite), as scipy's exact trf solver (Moré and Sorensen):
    the Gauss-Newton step where it is inside, else ``(M + mu I) h = -g`` with ``mu > 0`` solving ``|h(mu)| =
    radius`` to TRUST_RTOL (Newton on ``1 / radius - 1 / |h(mu)|`` from below: monotone), and the predicted
    reduction (S,) as :func:`_damped_steps`."""
    c = np.einsum("sji,sj->si", Q, g)                            # g in the eigenbasis
    c2 = c * c
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.sqrt((c2 / (w * w)).sum(axis=1))                  # |Gauss-Newton step| (inf or nan: singular)
    out = ~(q <= radius)
    mu = np.zeros(w.shape[0])
    if out.any():
        every = bool(out.all())                                  # (no copies when every step is damped)
        c2o, wo, ro = (c2, w, radius) if every else (c2[out], w[out], radius[out])
        mo = np.maximum(TRUST_MU_FLOOR * wo[:, -1] + _TINY - wo[:, 0], 0.0)
        going = np.ones(mo.size, dtype=bool)                     # per problem: its own Newton steps only
        near = TRUST_RTOL * ro
        for _ in range(TRUST_NEWTON_STEPS):
            den = wo + mo[:, None]
            d2 = c2o / den ** 2
            qo = np.sqrt(d2.sum(axis=1))
            going &= np.abs(qo - ro) > near
            if not going.any():
                break
            step = (qo / ro - 1.0) * qo * qo / (d2 / den).sum(axis=1)
            mo = np.where(going, mo + step, mo)
        if every:
            mu = mo
        else:
            mu[out] = mo
    h = -np.einsum("sij,sj->si", Q, c / (w + mu[:, None]))
    return h, mu, 0.5 * np.einsum("sk,sk->s", h, mu[:, None] * h - g)


def _update_radius(radius, act, hn, rho, good):
    """scipy trf's trust-radius rule (``update_tr_radius``), in place for problems ``act``: a quarter of the
    step's length ``hn`` (``|h|`` per problem) where the trial did not reduce the cost or its gain ratio
    ``rho`` is below 0.25, twice the radius where ``rho`` exceeds 0.75 and the step reached the boundary."""
    shrink = ~good | (rho < TRUST_SHRINK_RATIO)
    grow = ~shrink & (rho > TRUST_GROW_RATIO) & (hn >= TRUST_BOUNDARY * radius[act])
    radius[act[shrink]] = TRUST_SHRINK_RATIO * hn[shrink]
    radius[act[grow]] *= 2.0


def lockstep_least_squares(batch_fun, x0, x_scale=None, *, max_nfev: int = 100, ftol: float = 1e-8,
                           xtol: float = 1e-8, gtol: float = 1e-8, secant: bool = True,
                           method: str = "lm") -> LockstepResult:
    """Minimise ``0.5 |f_s(x)|^2`` for every problem ``s`` from ``x0[s]`` (S, k) (module docstring).
    ``batch_fun(X (B, k), idx (B,))`` returns the residuals (B, M) of problems ``idx`` at the rows of
    ``X``; it must be deterministic row by row.  ``x_scale`` (k,) the variables' scales (default 1).
    ``secant``: the model Hessian ``J^T J + S`` with NL2SOL's secant second-order term (else Gauss-Newton's
    ``J^T J``).  ``method``: ``"lm"`` (Levenberg-Marquardt's damping, the module docstring) or ``"trust"``
    (scipy trf's trust region instead: the radius from ``|x0 / x_scale|`` (1 where 0), the steps of
    :func:`_trust_steps`, the radius quartered to a quarter of the step below a gain ratio of 0.25 and doubled
    above 0.75 for a step on its boundary, as trf; measured on the helical-lattice fit, whose Levenberg-Marquardt
    steps from some starts jumped into a valley running off to an infinite radius: notes/fits9.md).  A problem
    of the batch follows its own path whatever the others do."""
    if method not in ("lm", "trust"):
        raise ValueError(f"method must be 'lm' or 'trust', got {method!r}")
    trust = method == "trust"
    X = np.array(x0, dtype=np.float64, ndmin=2)
    S, k = X.shape
    D = np.ones(k) if x_scale is None else np.broadcast_to(np.asarray(x_scale, dtype=np.float64), (k,)).copy()
    allp = np.arange(S)
    F = np.asarray(batch_fun(X, allp), dtype=np.float64)
    cost = 0.5 * np.einsum("sm,sm->s", F, F)
    nfev = np.ones(S, dtype=int)
    status = np.full(S, -1)
    J = two_point_jacobians(batch_fun, X, F, allp) * D
    A, g = np.einsum("smi,smj->sij", J, J), np.einsum("smk,sm->sk", J, F)
    Sm = np.zeros((S, k, k)) if secant else None                 # None: Gauss-Newton's model (_model)
    w, Q = _model(A, Sm)
    mu = INITIAL_DAMPING * np.max(np.einsum("sii->si", A), axis=1)
    nu = np.full(S, 2.0)
    radius = np.where(np.any(X != 0, axis=1), np.linalg.norm(X / D, axis=1), 1.0) if trust else None
    status[np.abs(g).max(axis=1) < gtol] = STATUS_GTOL
    while True:                                                 # (session 11: the same operations on the
        live = status < 0                                       # same values as before, fewer of them: no
        over = live & (nfev >= max_nfev)                        # gathers when every problem is active, no
        if over.any():                                          # damping bookkeeping for the trust region,
            status[over] = STATUS_MAX_NFEV                      # norms without np.linalg's wrapper;
            live &= ~over                                       # tests/test_lockstep_lean11.py: bit for bit)
        act = np.flatnonzero(live)
        if act.size == 0:
            break
        full = act.size == S                                    # every problem active: views, not copies
        if trust:
            h, _, pred = _trust_steps(*((w, Q, g, radius) if full else (w[act], Q[act], g[act], radius[act])))
        else:
            h, pred = _damped_steps(*((w, Q, g, mu) if full else (w[act], Q[act], g[act], mu[act])))
        u = (X if full else X[act]) / D
        hn = _row_norms(h)
        small = hn < xtol * (xtol + _row_norms(u))
        if not trust and small.any():                           # Levenberg-Marquardt: a small step stops
            status[act[small]] = STATUS_XTOL                    # before it is taken
            keep = ~small
            act, h, pred, u, full = act[keep], h[keep], pred[keep], u[keep], False
            if act.size == 0:
                continue
        Xn = (u + h) * D
        Fn = np.asarray(batch_fun(Xn, act), dtype=np.float64)
        nfev[act] += 1
        cn = 0.5 * np.einsum("sm,sm->s", Fn, Fn)
        dF = (cost if full else cost[act]) - cn
        pos = pred > 0
        rho = np.where(pos, dF / np.where(pos, pred, 1.0), -1.0)
        good = (rho > 0) & np.isfinite(cn)
        if trust:                                               # trf's radius rule, and its xtol test after
            _update_radius(radius, act, hn, rho, good)          # the trial (a reducing step is taken first)
            if small.any():
                status[act[small]] = STATUS_XTOL
        elif not good.all():                                    # (the damping is Levenberg-Marquardt's only)
            bad = act[~good]
            mu[bad] *= nu[bad]
            nu[bad] *= 2.0
        every = bool(good.all())
        acc = act if every else act[good]
        if acc.size == 0:
            continue
        r = rho if every else rho[good]
        fstop = ((dF if every else dF[good]) < ftol * cost[acc]) & (r > FTOL_RATIO)
        if every:
            X[acc], F[acc], cost[acc] = Xn, Fn, cn
        else:
            X[acc], F[acc], cost[acc] = Xn[good], Fn[good], cn[good]
        if not trust:
            mu[acc] *= np.maximum(1.0 / 3.0, 1.0 - (2.0 * r - 1.0) ** 3)
            nu[acc] = 2.0
        hg = h if every else h[good]
        if trust:                                               # stopped problems need no Jacobian
            sg = small if every else small[good]                # (their xtol status set above)
            status[acc[fstop & ~sg]] = STATUS_FTOL
            done = fstop | sg
            if done.any():
                keep = ~done
                acc, hg, fstop = acc[keep], hg[keep], fstop[keep]
                if acc.size == 0:
                    continue
        Xa, Fa = (X, F) if acc.size == S else (X[acc], F[acc])
        Jn = two_point_jacobians(batch_fun, Xa, Fa, acc) * D
        gn = np.einsum("smk,sm->sk", Jn, Fa)
        An = np.einsum("smi,smj->sij", Jn, Jn)
        if secant:
            ys = gn - np.einsum("smk,sm->sk", J[acc], Fa)
            Sa = _secant_update(Sm[acc], hg, gn - g[acc], ys)
            w[acc], Q[acc] = _model(An, Sa)
            Sm[acc] = Sa
        else:
            w[acc], Q[acc] = _model(An, None)
        J[acc], g[acc], A[acc] = Jn, gn, An
        status[acc[fstop]] = STATUS_FTOL
        gstop = np.abs(gn).max(axis=1) < gtol
        status[acc[gstop & (status[acc] < 0)]] = STATUS_GTOL
    return LockstepResult(X, F, cost, nfev, status)
