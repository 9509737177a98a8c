"""numeric/closure.py's branch tracing as it was before close10's overhead cuts (main a340f28):
``_Forms.relations`` (here ``forms_relations``), ``_det``, ``_tangent``, ``_trace``, ``_correct``,
``_correct_each`` and ``_solve_each``, verbatim (only ``_Forms.relations`` renamed and dedented).

tests/test_closure_trace10.py installs these in place of the current ones and checks that the closure start,
the traces and the closure interpolation come out the same, bit for bit.
Do not edit: this is the reference.
"""
# flake8: noqa
from typing import Optional

import numpy as np

from numeric.closure import _LA, _MINOR_COLUMNS, _MINOR_SIGNS, _FIRST_AXIS, _Forms, _unit


def forms_relations(self, t, ks=(0, 1, 2, 3), jacobian=False):
    """``E_k`` (B, ..., K) at turns ``t`` (B, ..., 4) (any axes between the batch and the turns);
    with ``jacobian`` also dE/dt (B, ..., K, 4), as :meth:`_Chain.relations`.  One product
    ``[v; v'](t_in) G [v, v'](t_out)`` (2 x 2 per relation) gives ``E + c``, ``dE/dt_in`` and
    ``dE/dt_out`` at once."""
    G, c, fin, fout, rows, jin, jout = self._slices(tuple(ks), t.ndim)
    ct, st = np.cos(t), np.sin(t)
    W = np.empty(t.shape + (2, 3), dtype=ct.dtype)              # (B, ..., 4, 2, 3): v(t), v'(t) per turn
    W[..., 0, 0], W[..., 0, 1], W[..., 0, 2] = 1.0, ct, st
    W[..., 1, 0], W[..., 1, 1], W[..., 1, 2] = 0.0, -st, ct
    if not jacobian:
        E = np.matmul(np.matmul(W[..., fin, :1, :], G), np.swapaxes(W[..., fout, :1, :], -1, -2))
        return E[..., 0, 0] - c, None
    Z = np.matmul(np.matmul(W[..., fin, :, :], G), np.swapaxes(W[..., fout, :, :], -1, -2))
    J = np.zeros(Z.shape[:-2] + (4,), dtype=Z.dtype)
    J[..., rows, jin] = Z[..., 1, 0]
    J[..., rows, jout] = Z[..., 0, 1]
    return Z[..., 0, 0] - c, J


def _det(a):
    """``np.linalg.det`` of a float64 or complex128 stack (..., n, n): the same gufunc (LAPACK's LU,
    the same numbers), called without np.linalg's Python-level checks (a fifth of the small tangent's
    time, measured: notes/close7.md)."""
    if _LA is None:
        return np.linalg.det(a)
    return _LA.det(a, signature="D->D" if a.dtype.kind == "c" else "d->d")


def _tangent(J, prev=None):
    """Unit null vectors (B, 4) of J (B, 3, 4) (the signed 3x3 minors: analytic,
    so complex steps pass through), oriented along ``prev`` (or with a positive
    ``t_L`` component)."""
    minors = _det(np.swapaxes(J[:, :, _MINOR_COLUMNS], 1, 2))     # (B, 4): one batched call
    tau = _unit(minors * _MINOR_SIGNS)
    ref = prev if prev is not None else _FIRST_AXIS
    sgn = np.where((tau * ref).sum(axis=1).real < 0, -1.0, 1.0)
    return tau * sgn[:, None]


def _trace(X, n_steps: int, h, newton: int = 8, tol: float = 1e-14, stop_above: Optional[float] = None,
           each: bool = False):
    """Pseudo-arclength continuation of the chain of relations 0, 1, 2 from
    the turns 0 (the mesh ``X`` itself) in both directions, ``n_steps`` steps of
    length ``h`` each way (arclength in radians of the turns; ``h = (back,
    forward)`` for different steps on the two sides; with ``each`` also (B, 2), a pair per mesh).
    Returns ``turns`` (B, 2 n + 1, 4) (index ``n`` the mesh itself, the negative
    direction first) and ``gaps`` (B, 2 n + 1): ``E_3``, 0 on a flexion; nan
    from where a corrector failed (a singular point or the end of the chain).

    Both directions of every mesh go in one batch (rows ``0 .. B-1`` forward,
    ``B .. 2B-1`` back) with the relations in closed form (:class:`_Forms`); a
    step's corrector runs until every live chain has converged (plus one
    iteration); a chain that has ended neither takes part nor holds the others.

    ``stop_above``: stop after the first step where a chain has ended or a gap exceeds it (the
    remaining entries nan).  A step depends on the earlier ones only, so the entries traced are
    those of the whole trace: a caller that refuses any gap above ``stop_above`` and any nan
    (:func:`isogonal_start`) decides as from the whole trace.

    ``each``: the meshes are traced independently, each as if alone in the batch (its two
    directions' corrector runs until both have converged plus one iteration, then holds; its
    ``stop_above`` stops it alone): the entries of ``_trace(X[i:i + 1], ...)`` for every ``i``, bit
    for bit (tests/test_closure_batch.py), at the cost of one batch -- the isogonal starts' traces
    together (:func:`_isogonal_starts`; one mesh's trace is Python-call bound)."""
    X = np.asarray(X)
    B = X.shape[0]
    forms = _Forms.of_meshes(X)
    both = forms.tile(2)
    turns = np.full((B, 2 * n_steps + 1, 4), np.nan, dtype=X.dtype)
    turns[:, n_steps] = 0.0
    t0 = np.zeros((B, 4), dtype=X.dtype)
    tau0 = _tangent(forms.jacobian_at_mesh())
    H = np.broadcast_to(np.asarray(h, dtype=np.float64).reshape(-1, 2) if np.ndim(h) else np.full((1, 2), float(h)),
                        (B, 2)) if each else None
    if each:
        hs = np.concatenate([H[:, 1], H[:, 0]])
    else:
        hb, hf = (float(h), float(h)) if np.ndim(h) == 0 else (float(h[0]), float(h[1]))
        hs = np.repeat([hf, hb], B)
    t, tau = np.concatenate([t0, t0]), np.concatenate([tau0, -tau0])
    alive = np.ones(2 * B, dtype=bool)
    eye = np.eye(4)
    hcol, hmax, emax = hs[:, None], 2.0 * hs, 1e3 * tol
    correct = _correct_each if each else _correct
    for k in range(1, n_steps + 1):
        x = t + hcol * tau
        x, E, J = correct(both, x, t, tau, hs, alive, newton, tol, eye)
        d = (x - t).real
        # np.linalg.norm(d, axis=1) is sqrt of the sum of d * d for a real d (numpy's code): the same bits
        alive &= np.isfinite(x).all(axis=1) & (np.abs(E.real).max(axis=1) <= emax) & (np.sqrt((d * d).sum(axis=1)) <= hmax)
        xa = np.where(alive[:, None], x, np.nan)
        turns[:, n_steps + k] = xa[:B]
        turns[:, n_steps - k] = xa[B:]
        if not alive.any():
            break
        if stop_above is not None:
            E3, _ = both.relations(x, (3,))
            far = (np.abs(E3.real[:, 0]) > stop_above).reshape(2, B).any(axis=0)
            stop = far | ~alive.reshape(2, B).all(axis=0)              # per mesh
            if not each and stop.any():
                break
            if stop.all():
                break
            alive &= np.concatenate([~stop, ~stop])
        tau = _tangent(J if np.isfinite(J).all() else np.nan_to_num(J), tau)     # nan_to_num copies a finite J
        t = np.where(alive[:, None], x, t)
    ok = np.all(np.isfinite(turns), axis=2)
    E3, _ = forms.relations(np.nan_to_num(turns), (3,))
    gaps = np.where(ok, E3[..., 0], np.nan)
    return turns, gaps


def _correct(both, x, t, tau, hs, alive, newton, tol, eye):
    """The corrector of one step of :func:`_trace`: Newton on relations 0, 1, 2 and the step's
    hyperplane until every live chain has converged, plus one iteration.  Returns ``(x, E, J)``."""
    extra, fresh = 1, False
    a2, a3, tau3 = alive[:, None], alive[:, None, None], tau[:, None, :]
    for _ in range(newton):
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
        r = np.concatenate([E, (((x - t) * tau).sum(axis=1) - hs)[:, None]], axis=1)
        if not (np.abs(r.real[alive]) > tol).any():
            if extra == 0:
                fresh = True                 # E, J are of this x: no second evaluation
                break
            extra -= 1
        A = np.where(a3, np.concatenate([J, tau3], axis=1), eye)
        x = x + _solve_each(A, -np.where(a2, r, 0.0))
    if not fresh:
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
    return x, E, J


def _correct_each(both, x, t, tau, hs, alive, newton, tol, eye):
    """:func:`_correct` for each mesh of the batch as if alone (``_trace(..., each=True)``): a mesh
    (rows ``i``, ``i + B``) whose live rows have converged counts down its own extra iteration and then
    holds (its rows stay out of the solve; their ``E, J`` are re-evaluated at the same ``x``, the same
    numbers)."""
    B2 = x.shape[0]
    extra = np.ones(B2 // 2, dtype=np.int64)
    done = np.zeros(B2 // 2, dtype=bool)
    for _ in range(newton):
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
        r = np.concatenate([E, (((x - t) * tau).sum(axis=1) - hs)[:, None]], axis=1)
        big = (np.abs(r.real) > tol).any(axis=1) & alive
        conv = ~big.reshape(2, -1).any(axis=0) & ~done
        done |= conv & (extra == 0)
        extra -= conv & (extra > 0)
        if done.all():
            return x, E, J
        act = alive & ~np.concatenate([done, done])
        A = np.where(act[:, None, None], np.concatenate([J, tau[:, None, :]], axis=1), eye)
        x = x + _solve_each(A, -np.where(act[:, None], r, 0.0))
    E, J = both.relations(x, (0, 1, 2), jacobian=True)
    return x, E, J


def _solve_each(A, b):
    """``A^-1 b`` for a batch (B, 4, 4), (B, 4); nan for a member whose matrix LAPACK finds singular
    (only that member: the batch call raises for all)."""
    if _LA is not None:     # the gufunc of np.linalg.solve: a singular member's solution is nan
        with np.errstate(all="ignore"):
            return _LA.solve(A, b[..., None], signature="DD->D" if np.result_type(A, b).kind == "c"
                             else "dd->d")[..., 0]
    with np.errstate(all="ignore"):
        try:
            return np.linalg.solve(A, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            out = np.full_like(b, np.nan)
            for i in range(A.shape[0]):
                try:
                    out[i] = np.linalg.solve(A[i], b[i])
                except np.linalg.LinAlgError:
                    pass
            return out
