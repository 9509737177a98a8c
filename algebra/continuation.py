"""Batched pseudo-arclength continuation of the chain of three vertex relations.

Dropping one of the four relations of a 3x3 submesh (say T4) leaves three,
``T1(z, w) = T2(v, z) = T3(u, v) = 0``, a one-parameter curve in the fold
angles ``psi = (psi_1, .., psi_4)``.  This module follows it from the actual
configuration in both directions by pseudo-arclength continuation (predictor
along the tangent, Newton corrector on the relations plus the arclength
hyperplane; Keller's method), so turning points of single fold angles are no
obstacle.  Arclength is measured in radians in psi-space.  Relations are used
in their trigonometric form

    R(a, b) = T(tan(a/2), tan(b/2)) cos^2(a/2) cos^2(b/2)
            = sum M_ij sin^i(a/2) cos^(2-i)(a/2) sin^j(b/2) cos^(2-j)(b/2),

which has the same zeros and no poles.  All submeshes (and both directions)
run at once as one batch with per-item adaptive steps.  This is float
numerics; ``algebra.defect`` certifies the points it returns.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bricard import X_VAR, Y_VAR, evaluate_relation_trig

#: Up to this many items (submesh directions) :func:`_trig_stacked` carries the relations of the followed
#: chain as stacked arrays; above it the nine coefficient arrays one by one (the same operations).  Measured
#: (per evaluation, loaded machine, load 8): 41 against 82 us at 2 items, 73 / 96 at 96, 108 / 133 at 200,
#: equal near 256, 930 against 310 us at 648, where the stacked products no longer fit the cache.
STACKED_MAX_ITEMS = 256

__all__ = ["relation_value_grad", "chain_jacobian", "follow_chain", "ChainSamples", "null_vector"]

STOP_REACHED, STOP_SINGULAR, STOP_FOLDED, STOP_MAXITER, STOP_CLOSED = 0, 1, 2, 3, 4
STOP_NAMES = {STOP_REACHED: "range reached", STOP_SINGULAR: "step size collapsed (singular point?)",
              STOP_FOLDED: "a fold angle approached +-pi", STOP_MAXITER: "iteration limit",
              STOP_CLOSED: "the branch closed (a loop: the two directions met)"}

#: The two directions of one chain have met (the branch is a closed loop) when their fronts are within
#: this many largest steps of each other with opposite tangents (cosine below -CLOSE_COS) after both
#: travelled more than CLOSE_MIN_TRAVEL largest steps in all.  Judgement: a front moves at most two
#: largest steps per iteration, so two fronts passing each other come within about that distance; the
#: tangent test excludes a branch crossing itself (a node: transverse tangents).
CLOSE_STEPS = 2.5
CLOSE_COS = 0.9
CLOSE_MIN_TRAVEL = 6.0


def relation_value_grad(M, a, b):
    """Trigonometric relation ``R(a, b)`` and its partials for coefficient
    matrices ``M`` (..., 3, 3) at angles ``a``, ``b`` (...)
    (:func:`algebra.bricard.evaluate_relation_trig`)."""
    return evaluate_relation_trig(M, a, b)


def chain_jacobian(T, psi, kept):
    """Values (m, 3) and Jacobian (m, 3, 4) of the kept relations.

    ``T`` (m, 4, 3, 3) float, ``psi`` (m, 4), ``kept`` (m, 3) int relation
    indices."""
    return _kept_jacobian(_gather_kept(T, kept), psi)


_X_VAR = np.asarray(X_VAR)
_Y_VAR = np.asarray(Y_VAR)


def _gather_kept(T, kept):
    """The kept relations' coefficients and variable indices, gathered once for
    :func:`_kept_jacobian` (a Newton loop evaluates the same ones again and again):
    ``(M, idx, ix, iy)`` with ``M`` (3, 3, m, 3) contiguous, ``M[i, j][k, r]`` the
    coefficient ``M_ij`` of relation ``kept[k, r]``; ``ix``, ``iy`` (m, 3) the columns of
    its first and second angle and ``idx`` (2, m, 3) the two stacked."""
    rows = np.arange(kept.shape[0])[:, None]
    M = np.ascontiguousarray(np.moveaxis(T[rows, kept], (2, 3), (0, 1)))
    ix, iy = _X_VAR[kept], _Y_VAR[kept]
    return M, np.stack([ix, iy]), ix, iy


def _take_kept(gathered, idx):
    """Items ``idx`` of a :func:`_gather_kept` result (the same numbers as gathering them anew)."""
    M, both, ix, iy = gathered
    return M[:, :, idx], both[:, idx], ix[idx], iy[idx]


def _trig_stacked(M, ang):
    """The trigonometric relation ``R(a, b)`` and its partials ``(R, dR/da, dR/db)``
    (each (m, 3)) for stacked coefficients ``M`` (3, 3, m, 3) and angles ``ang`` (2, m, 3)
    (``a = ang[0]``, ``b = ang[1]``).

    The operations of :func:`algebra.bricard.evaluate_relation_trig` elementwise, in
    its order (the half-angle bases ``(cos^2, sin cos, sin^2)`` and their derivatives
    ``(-sin cos, (cos^2 - sin^2) / 2, sin cos)``, the inner sums ``sum_j M_ij by_j``
    from j = 0 up, then the outer sums from i = 0 up), carried by stacked arrays: about
    20 numpy calls instead of about 65 on arrays of a few numbers, where a call's cost
    does not depend on its size.  The same bits (tests/test_certify_identity7.py)."""
    if ang.shape[1] > STACKED_MAX_ITEMS:
        return evaluate_relation_trig([[M[i, j] for j in range(3)] for i in range(3)], ang[0], ang[1])
    half = 0.5 * ang
    s = np.sin(half)
    c = np.cos(half)
    B = np.empty((6,) + ang.shape)             # [cc, sc, ss, -sc, (cc - ss)/2, sc][a or b]: contiguous rows
    np.multiply(c, c, out=B[0])
    np.multiply(s, c, out=B[1])
    np.multiply(s, s, out=B[2])
    np.negative(B[1], out=B[3])
    np.subtract(B[0], B[2], out=B[4])
    B[4] *= 0.5
    B[5] = B[1]
    X = B[:, 0].reshape((2, 3) + ang.shape[1:])   # [basis, derivative][i] of a
    Y = B[:, 1].reshape((2, 3) + ang.shape[1:])   # the same of b
    P = M[None] * Y[:, None]                   # [basis or derivative of b][i][j]
    rows = P[:, :, 0] + P[:, :, 1]
    rows += P[:, :, 2]                          # sum_j M_ij by_j, sum_j M_ij dby_j
    Q = rows[:, None] * X[None]                 # [b's][a's][i]
    out = Q[:, :, 0] + Q[:, :, 1]
    out += Q[:, :, 2]
    return out[0, 0], out[0, 1], out[1, 0]


def _kept_jacobian(gathered, psi):
    """:func:`chain_jacobian` from the coefficients of :func:`_gather_kept`."""
    M, idx, ix, iy = gathered
    m = psi.shape[0]
    rows = np.arange(m)[:, None]
    R, ga, gb = _trig_stacked(M, psi[rows, idx])
    J = np.zeros((m, 3, 4))
    # each (row, relation) has one x and one other y column: the sums 0 + g of an accumulation
    put_pairs(J, pair_positions(J.shape, rows, np.arange(3)[None, :], ix, iy), ga, gb)
    return R, J


def pair_positions(shape, rows, r3, ix, iy):
    """Flat positions (1-D) of the entries ``J[rows, r3, ix]`` and ``J[rows, r3, iy]`` of a C-contiguous
    stack ``J`` of ``shape`` (m, r, n) (the index arrays broadcast as numpy's indexing broadcasts them),
    in the order of the broadcast values: for :func:`put_pairs`."""
    _, r, n = shape
    base = rows * (r * n) + r3 * n
    return (base + ix).ravel(), (base + iy).ravel()


def put_pairs(J, pos, gx, gy):
    """``J[rows, r3, ix] = gx + 0.0`` then ``J[rows, r3, iy] = gy + 0.0`` (``pos``: :func:`pair_positions`;
    ``gx``, ``gy`` of the index arrays' broadcast shape), by one flat index each: the same entries get
    the same values, without numpy's three-array fancy indexing (59 against 218 us on a (2048, 4, 4)
    stack, measured).  ``J`` must be C-contiguous: its flat view is written."""
    f = np.reshape(J, -1, copy=False)             # raises instead of copying where J is not contiguous
    f[pos[0]] = (gx + 0.0).ravel()
    f[pos[1]] = (gy + 0.0).ravel()


def _private_gufuncs():
    """numpy's LAPACK gufuncs, called as numpy.linalg.solve / det call them (without the wrappers'
    checks), if this numpy has them with that calling convention (probed once on a 1x1 system);
    else None: the public functions, the same results.  A private module: the probe keeps a numpy
    that renames or re-signs it on the public path instead of failing at the first certificate."""
    try:
        from numpy.linalg import _umath_linalg as g
        one = np.ones((1, 1, 1))
        if (g.solve(one, one, signature="dd->d")[0, 0, 0] == 1.0
                and g.det(one, signature="d->d")[0] == 1.0):
            return g
    except Exception:   # pragma: no cover - another numpy layout
        pass
    return None


_umath_linalg = _private_gufuncs()


def _solve(A, b):
    """``numpy.linalg.solve(A, b)`` for float64 stacks ``A`` (m, n, n), ``b`` (m, n, 1)
    by the gufunc it calls, without its wrapper's checks (a third of its cost on a few
    4x4 systems).  A singular item gives NaN here where numpy.linalg.solve raises
    LinAlgError: :func:`batched_solve` treats both alike (the per-item fallback)."""
    if _umath_linalg is None:
        return np.linalg.solve(A, b)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
        return _umath_linalg.solve(A, b, signature="dd->d")


def _det(A):
    """``numpy.linalg.det(A)`` for a float64 stack ``A`` (..., n, n), by the gufunc it calls."""
    if _umath_linalg is None:
        return np.linalg.det(A)
    return _umath_linalg.det(A, signature="d->d")


def _corrector(gathered, pred, t0, iterations=8, stop=1e-15):
    """Newton corrector from the predictor ``pred`` (m, 4) on the kept relations
    (:func:`_gather_kept`) and the arclength hyperplane ``t0 . (x - pred) = 0``: the
    systems ``[J; t0] dx = -[R; t0 . (x - pred)]`` (Keller), assembled in place (the
    values of concatenating ``J`` and ``t0``), at most ``iterations`` steps, until
    ``max |dx| < stop``."""
    M, both, ix, iy = gathered
    m = pred.shape[0]
    rows = np.arange(m)[:, None]
    r3 = np.arange(3)[None, :]
    base = np.zeros((m, 4, 4))
    base[:, 3] = t0
    pos = pair_positions(base.shape, rows, r3, ix, iy)
    rhs = np.empty((m, 4))
    x = pred.copy()
    for _ in range(iterations):
        R, ga, gb = _trig_stacked(M, x[rows, both])
        A = base.copy()
        # each (row, relation) has one x and one other y column: the sums 0 + g of an accumulation
        put_pairs(A, pos, ga, gb)
        rhs[:, :3] = R
        rhs[:, 3] = np.einsum("mi,mi->m", t0, x - pred)
        np.negative(rhs, out=rhs)
        dx = batched_solve(A, rhs)
        x = x + dx
        if np.max(np.abs(dx)) < stop:
            break
    return x


def _finite(A):
    return np.where(np.isfinite(A), A, 0.0)


def batched_solve(A, b):
    """Solve the batch ``A x = b`` ((m, n, n), (m, n)); items that are singular
    or not finite get a least-squares (minimum-norm) solution or zeros, never an
    exception: a failed item is simply a point that will not be certified."""
    A = _finite(A)
    b = _finite(b)
    try:
        x = _solve(A, b[..., None])[..., 0]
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


def batched_pinv(A):
    """Pseudo-inverses of a batch, zeros for items where the SVD fails."""
    A = _finite(A)
    try:
        return np.linalg.pinv(A)
    except np.linalg.LinAlgError:
        out = np.zeros(A.shape[:-2] + (A.shape[-1], A.shape[-2]))
        for i in range(A.shape[0]):
            try:
                out[i] = np.linalg.pinv(A[i])
            except np.linalg.LinAlgError:
                pass
        return out


_MINOR_COLUMNS = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
_MINOR_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])


def null_vector(J):
    """Unit null vector of full-rank 3x4 matrices (m, 3, 4) by signed 3x3
    minors (generalised cross product), with its norm before normalising
    (small = nearly singular).  The four minors of each item as one stack of
    determinants (each the LU determinant of its own 3x3 matrix, as four calls)."""
    J = _finite(J)
    n = _det(J[:, :, _MINOR_COLUMNS].swapaxes(1, 2)) * _MINOR_SIGNS
    nn = np.linalg.norm(n, axis=1)
    scale = np.prod(np.linalg.norm(J, axis=2), axis=1)  # Hadamard bound of the minors
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / nn[:, None], nn / np.where(scale > 0, scale, 1.0)


def _closed(psi, t, s, hmax, active, stop, B):
    """Stop both directions of every chain whose two fronts have met (a closed
    loop, covered once by the two directions together; ``CLOSE_STEPS``)."""
    both = np.flatnonzero(active[:B] & active[B:])
    if both.size == 0:
        return
    lim = CLOSE_STEPS * np.maximum(hmax[both], hmax[B + both])
    far = s[both] + s[B + both] > CLOSE_MIN_TRAVEL * np.maximum(hmax[both], hmax[B + both])
    near = np.linalg.norm(psi[both] - psi[B + both], axis=1) < lim
    opposite = np.einsum("mi,mi->m", t[both], t[B + both]) < -CLOSE_COS
    met = both[far & near & opposite]
    for idx in (met, B + met):
        active[idx] = False
        stop[idx] = STOP_CLOSED


@dataclass(frozen=True)
class ChainSamples:
    """Points of the chain curves of a batch of submeshes.

    ``psi`` (P, 4): sample points (radians); ``tangent`` (P, 4): unit
    tangents there; ``item`` (P,): submesh of each point; ``arclength`` (P,):
    signed arclength from the start; ``reach`` (B, 2): arclength reached in
    the negative and positive directions; ``stop`` (B, 2): why each direction
    stopped (codes in ``STOP_NAMES``); ``jacobian`` (P, 3, 4) or None: the kept
    relations' Jacobian at each point, ``chain_jacobian(T[item], psi, kept[item])[1]``
    bit for bit (:func:`follow_chain` evaluates it at every accepted point for the
    tangent; ``algebra.defect``'s chain conditioning reuses it instead of evaluating
    it again)."""

    psi: np.ndarray
    tangent: np.ndarray
    item: np.ndarray
    arclength: np.ndarray
    reach: np.ndarray
    stop: np.ndarray
    jacobian: np.ndarray | None = None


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
    gathered = _gather_kept(Ti, ki)            # the active items' part of it taken at each step
    out_psi = [psi0.astype(float)]
    out_t = [t[:B] * -1.0]
    out_item = [np.arange(B)]
    out_s = [np.zeros(B)]
    # the Jacobian at the start points as given (psi0, not the corrected psi: the points recorded)
    out_J = [chain_jacobian(T, out_psi[0], kept)[1]]
    for _ in range(max_iter):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        x0 = psi[idx]
        t0 = t[idx]
        hh = h[idx]
        pred = x0 + hh[:, None] * t0
        kept_idx = gathered if idx.size == n else _take_kept(gathered, idx)
        x = _corrector(kept_idx, pred, t0)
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
            out_J.append(J[acc])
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
                        np.concatenate(out_s), reach, stops, np.concatenate(out_J))
