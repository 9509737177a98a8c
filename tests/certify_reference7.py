"""The float continuation as it was before cont7's speed-ups (commit f15ca04, algebra/continuation.py), verbatim.

tests/test_certify_identity7.py installs these in place of the current ones and checks that every
chain and every certificate comes out the same, bit for bit: the trigonometric relations of
the followed chain evaluated as stacked arrays (a few numpy calls instead of ~65), the 4x4 Newton
systems solved by numpy's solve gufunc without the linalg wrapper, the four minors of the null
vector as one det call, change no point and no record.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.bricard import X_VAR, Y_VAR
from algebra.continuation import (STOP_FOLDED, STOP_MAXITER, STOP_REACHED, STOP_SINGULAR, ChainSamples, _closed,
                                  _finite, batched_pinv, relation_value_grad)


def chain_jacobian(T, psi, kept):
    """Values (m, 3) and Jacobian (m, 3, 4) of the kept relations.

    ``T`` (m, 4, 3, 3) float, ``psi`` (m, 4), ``kept`` (m, 3) int relation
    indices."""
    return _kept_jacobian(_gather_kept(T, kept), psi)


def _gather_kept(T, kept):
    """The kept relations' coefficients (nested 3 x 3, each (m, 3)) and variable indices (m, 3) each,
    gathered once for :func:`_kept_jacobian` (a Newton loop evaluates the same ones
    again and again)."""
    rows = np.arange(kept.shape[0])[:, None]
    M = T[rows, kept]
    # the nine coefficients as contiguous arrays (the values of M[..., i, j], read faster)
    return ([[np.ascontiguousarray(M[..., i, j]) for j in range(3)] for i in range(3)],
            np.asarray(X_VAR)[kept], np.asarray(Y_VAR)[kept])


def _kept_jacobian(gathered, psi):
    """:func:`chain_jacobian` from the coefficients of :func:`_gather_kept`."""
    M, ix, iy = gathered
    m = psi.shape[0]
    rows = np.arange(m)[:, None]
    R, ga, gb = relation_value_grad(M, psi[rows, ix], psi[rows, iy])
    J = np.zeros((m, 3, 4))
    r3 = np.arange(3)[None, :]
    # each (row, relation) has one x and one other y column: the sums 0 + g of an accumulation
    J[rows, r3, ix] = ga + 0.0
    J[rows, r3, iy] = gb + 0.0
    return R, J


def batched_solve(A, b):
    """Solve the batch ``A x = b`` ((m, n, n), (m, n)); items that are singular
    or not finite get a least-squares (minimum-norm) solution or zeros, never an
    exception: a failed item is simply a point that will not be certified."""
    A = _finite(A)
    b = _finite(b)
    try:
        x = np.linalg.solve(A, b[..., None])[..., 0]
        if np.isfinite(x).all():
            return x
    except np.linalg.LinAlgError:
        x = np.zeros_like(b)
    out = np.zeros_like(b)
    for i in range(A.shape[0]):
        try:
            out[i] = np.linalg.lstsq(A[i], b[i], rcond=None)[0]
        except np.linalg.LinAlgError:
            out[i] = 0.0
    return _finite(out)


def null_vector(J):
    """Unit null vector of full-rank 3x4 matrices (m, 3, 4) by signed 3x3
    minors (generalised cross product), with its norm before normalising
    (small = nearly singular)."""
    cols = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
    J = _finite(J)
    n = np.stack([(-1) ** i * np.linalg.det(J[:, :, c]) for i, c in enumerate(cols)], -1)
    nn = np.linalg.norm(n, axis=1)
    scale = np.prod(np.linalg.norm(J, axis=2), axis=1)  # Hadamard bound of the minors
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / nn[:, None], nn / np.where(scale > 0, scale, 1.0)


def follow_chain(T, psi0, kept, length, max_step=None, min_step=1e-7, fold_margin=0.05,
                 max_iter=600):
    """Follow the chain curves of a batch from ``psi0`` in both directions.

    Parameters
    ----------
    T : (B, 4, 3, 3) float
        Normalised coefficient matrices of T1..T4 of each submesh.
    psi0 : (B, 4) float
        Start configurations (fold angles psi_1..psi_4).
    kept : (B, 3) int
        The three relations followed (the fourth is the one tested).
    length : (B,) float
        Arclength (radians) to follow in each direction.

    Returns :class:`ChainSamples` (the start point is included once).
    """
    B = psi0.shape[0]
    length = np.broadcast_to(np.asarray(length, float), (B,))
    if max_step is None:
        max_step = np.maximum(length / 12.0, 1e-4)
    max_step = np.broadcast_to(np.asarray(max_step, float), (B,))
    # items: (submesh, direction)
    it_sub = np.concatenate([np.arange(B), np.arange(B)])
    it_dir = np.concatenate([-np.ones(B), np.ones(B)])
    Ti = T[it_sub]
    ki = kept[it_sub]
    Li = length[it_sub]
    hmax = max_step[it_sub]
    # start: correct onto the chain (a few Newton steps, minimum-norm)
    psi = psi0[it_sub].astype(float).copy()
    for _ in range(3):
        R, J = chain_jacobian(Ti, psi, ki)
        psi = psi - np.einsum("mij,mj->mi", batched_pinv(J), _finite(R))
    R, J = chain_jacobian(Ti, psi, ki)
    t, cond = null_vector(J)
    t = t * it_dir[:, None]
    n = psi.shape[0]
    h = np.minimum(hmax, 0.25 * hmax + 0.0)
    s = np.zeros(n)
    active = np.isfinite(t).all(1) & (cond > 1e-12)
    stop = np.where(active, STOP_MAXITER, STOP_SINGULAR)
    out_psi = [psi0.astype(float)]
    out_t = [t[:B] * -1.0]
    out_item = [np.arange(B)]
    out_s = [np.zeros(B)]
    for _ in range(max_iter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        x0 = psi[idx]
        t0 = t[idx]
        hh = h[idx]
        pred = x0 + hh[:, None] * t0
        x = pred.copy()
        ok = np.ones(idx.size, bool)
        kept_idx = _gather_kept(Ti[idx], ki[idx])
        for _k in range(8):
            R, J = _kept_jacobian(kept_idx, x)
            A = np.concatenate([J, t0[:, None, :]], axis=1)
            rhs = -np.concatenate([R, np.einsum("mi,mi->m", t0, x - pred)[:, None]], axis=1)
            dx = batched_solve(A, rhs)
            x = x + dx
            if np.max(np.abs(dx)) < 1e-15:
                break
        R, J = _kept_jacobian(kept_idx, x)
        tn, cond = null_vector(J)
        sgn = np.sign(np.einsum("mi,mi->m", tn, t0))
        tn = tn * np.where(sgn == 0, 1.0, sgn)[:, None]
        cosang = np.einsum("mi,mi->m", tn, t0)
        step = np.linalg.norm(x - x0, axis=1)
        ok = (np.abs(R).max(1) < 1e-12) & np.isfinite(x).all(1) & (cosang > np.cos(0.25)) \
            & (step < 2.0 * hh + 1e-12) & (cond > 1e-12)
        folded = ok & (np.abs(x).max(1) > np.pi - fold_margin)
        acc = ok & ~folded
        a_idx = idx[acc]
        psi[a_idx] = x[acc]
        t[a_idx] = tn[acc]
        s[a_idx] += step[acc]
        if a_idx.size:
            out_psi.append(x[acc])
            out_t.append(tn[acc])
            out_item.append(it_sub[a_idx])
            out_s.append(s[a_idx] * it_dir[a_idx])
        h[a_idx] = np.minimum(hh[acc] * 1.6, hmax[a_idx])
        rej = idx[~ok]
        h[rej] *= 0.5
        collapsed = rej[h[rej] < min_step]
        active[collapsed] = False
        stop[collapsed] = STOP_SINGULAR
        f_idx = idx[folded]
        active[f_idx] = False
        stop[f_idx] = STOP_FOLDED
        done = a_idx[s[a_idx] >= Li[a_idx]]
        active[done] = False
        stop[done] = STOP_REACHED
        _closed(psi, t, s, hmax, active, stop, B)
    reach = np.stack([s[:B], s[B:]], 1)
    stops = np.stack([stop[:B], stop[B:]], 1)
    return ChainSamples(np.concatenate(out_psi), np.concatenate(out_t), np.concatenate(out_item),
                        np.concatenate(out_s), reach, stops)

