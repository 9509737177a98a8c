"""algebra/defect.py's and algebra/continuation.py's functions as they were before cert11 (main bbcd02e:
``continuation._kept_jacobian``, ``continuation._corrector``, ``defect._gather_float``, ``defect._system_float``, ``defect._Kept``,
``defect._target_range``, ``defect._minor_signs``, ``defect._sigma_decided``,
``defect._gap_bounds``), verbatim.

tests/test_certify_identity11.py installs these in place of the current ones and checks that every
certificate comes out the same, as a dict, and the functions' outputs bit for bit.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.ball64 import Ball
from algebra.bricard import poly_basis, relation_form
from algebra.continuation import _trig_stacked, batched_solve
from algebra.continuation import relation_value_grad
from algebra.defect import _U, _UNDERFLOW, _XV, _YV, _atan_dist_upper, _gamma, _rel_ball, _rel_float
from algebra.tolerances import SVD_VALUE_MARGIN


def _kept_jacobian(gathered, psi):
    """:func:`chain_jacobian` from the coefficients of :func:`_gather_kept`."""
    M, idx, ix, iy = gathered
    m = psi.shape[0]
    rows = np.arange(m)[:, None]
    R, ga, gb = _trig_stacked(M, psi[rows, idx])
    J = np.zeros((m, 3, 4))
    r3 = np.arange(3)[None, :]
    # each (row, relation) has one x and one other y column: the sums 0 + g of an accumulation
    J[rows, r3, ix] = ga + 0.0
    J[rows, r3, iy] = gb + 0.0
    return R, J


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
    rhs = np.empty((m, 4))
    x = pred.copy()
    for _ in range(iterations):
        R, ga, gb = _trig_stacked(M, x[rows, both])
        A = base.copy()
        # each (row, relation) has one x and one other y column: the sums 0 + g of an accumulation
        A[rows, r3, ix] = ga + 0.0
        A[rows, r3, iy] = gb + 0.0
        rhs[:, :3] = R
        rhs[:, 3] = np.einsum("mi,mi->m", t0, x - pred)
        np.negative(rhs, out=rhs)
        dx = batched_solve(A, rhs)
        x = x + dx
        if np.max(np.abs(dx)) < stop:
            break
    return x


def _gather_float(Mf, kept):
    """The three kept relations' float coefficients, stacked over the relations (nested 3 x 3, each
    (3, P), contiguous), and their variable indices (3, P) each, for :func:`_system_float` (gathered
    once where a Newton loop evaluates them again)."""
    rows = np.arange(kept.shape[0])
    M = Mf[rows[None, :], kept.T]                       # (3, P, 3, 3): relation rr of item p at [rr, p]
    return ([[np.ascontiguousarray(M[..., i, j]) for j in range(3)] for i in range(3)], _XV[kept.T], _YV[kept.T])


def _system_float(Mf, kept, x, slice_dir, x_ref, gathered=None):
    """Kept relations + slice in tangent coordinates: values (P, 4), Jacobian (P, 4, 4).
    ``gathered``: :func:`_gather_float` of ``(Mf, kept)``, if already taken.  The three relations
    are evaluated as one stack (elementwise: each relation's own bits, a third of the calls)."""
    P = x.shape[0]
    rows = np.arange(P)
    M, ix, iy = _gather_float(Mf, kept) if gathered is None else gathered
    f = np.empty((P, 4))
    J = np.zeros((P, 4, 4))
    v, dx, dy = _rel_float(M, x[rows[None, :], ix], x[rows[None, :], iy])     # (3, P) each
    f[:, :3] = v.T
    # one x and one other y column per relation: the sums 0 + d of an accumulation
    r3 = np.arange(3)[:, None]
    J[rows[None, :], r3, ix] = dx + 0.0
    J[rows[None, :], r3, iy] = dy + 0.0
    f[:, 3] = np.einsum("pi,pi->p", slice_dir, x - x_ref)
    J[:, 3, :] = slice_dir
    return f, J


class _Kept:
    """The three kept relations of a batch, their coefficients taken out of
    ``Mb`` (Ball (P, 4, 3, 3)) once, stacked over the relations: the nested
    3x3 coefficient balls (3, P) and the indices of the two variables of each
    (3, P) (a gather is exact), for the callers that evaluate the same
    relations at several boxes (a Krawczyk test, the iterations of a tube).
    :meth:`values` and :meth:`jacobian` compute only what the caller uses,
    each entry by the operations of ``algebra.bricard.evaluate_relation``, the
    three relations in one stack (elementwise ball operations: each relation's
    own bits, a third of the Python-level operations; tests/
    test_certify_identity.py checks the balls against the evaluator of
    earlier versions, bit for bit)."""

    __slots__ = ("M", "ix", "iy", "n")

    def __init__(self, Mb: Ball, kept, rel=None):
        if rel is None:
            a = np.arange(kept.shape[0])
            G = Mb[a[None, :], kept.T]                      # Ball (3, P, 3, 3), checked as Ball() checks
            # each coefficient's (3, P) balls contiguous (the values of ``_nested(G)``'s strided views: the
            # same elementwise operations on them, fewer cache lines)
            mid = np.ascontiguousarray(np.moveaxis(G.mid, (2, 3), (0, 1)))
            rad = np.ascontiguousarray(np.moveaxis(G.rad, (2, 3), (0, 1)))
            rel = ([[Ball._new(mid[i, j], rad[i, j]) for j in range(3)] for i in range(3)], _XV[kept.T], _YV[kept.T])
        self.M, self.ix, self.iy = rel
        self.n = self.ix.shape[1]

    def take(self, idx) -> "_Kept":
        """The relations of the items ``idx``."""
        return _Kept(None, None, ([[c[:, idx] for c in row] for row in self.M], self.ix[:, idx], self.iy[:, idx]))

    def _args(self, X: Ball):
        a = np.arange(self.n)[None, :]
        return X[a, self.ix], X[a, self.iy]                 # (3, P) each

    def values(self, X: Ball) -> Ball:
        """Values of the kept relations at the ball points ``X`` (P, 4): Ball (P, 3)."""
        x, y = self._args(X)
        bx, _ = poly_basis(x)
        by, _ = poly_basis(y)
        v = relation_form(self.M, bx, by)
        return Ball(np.ascontiguousarray(v.mid.T), np.ascontiguousarray(v.rad.T))

    def jacobian(self, X: Ball):
        """The Jacobian's three relation rows at the ball points ``X`` (P, 4):
        mid, rad (P, 4, 4), the fourth row zero."""
        P = self.n
        a = np.arange(P)[None, :]
        r3 = np.arange(3)[:, None]
        x, y = self._args(X)
        bx, dbx = poly_basis(x)
        by, dby = poly_basis(y)
        dx = relation_form(self.M, dbx, by)
        dy = relation_form(self.M, bx, dby)
        Jm, Jr = np.zeros((P, 4, 4)), np.zeros((P, 4, 4))
        Jm[a, r3, self.ix] += dx.mid
        Jr[a, r3, self.ix] += dx.rad
        Jm[a, r3, self.iy] += dy.mid
        Jr[a, r3, self.iy] += dy.rad
        return Jm, Jr


def _target_range(cs, B, psi0, targets, min_pad, margin):
    """Arclength range per submesh: the hull of 0 and the chain parameters of
    the nearest chain points to the other positions, padded on each side by
    ``margin`` of its length, at least ``min_pad``."""
    lo = np.zeros(B)
    hi = np.zeros(B)
    if targets is not None and len(targets):
        order = np.argsort(cs.item, kind="stable")
        starts = np.searchsorted(cs.item[order], np.arange(B))
        ends = np.searchsorted(cs.item[order], np.arange(B), side="right")
        for b in range(B):
            sel = order[starts[b]:ends[b]]
            d = np.linalg.norm(cs.psi[sel][None, :, :] - targets[:, b][:, None, :], axis=2)   # (N, n_b)
            sk = cs.arclength[sel][np.argmin(d, axis=1)]
            lo[b], hi[b] = min(0.0, sk.min()), max(0.0, sk.max())
    width = hi - lo
    pad = np.maximum(margin * width, min_pad)
    return lo - pad, hi + pad


def _minor_signs(G, t):
    """``(positive, negative)`` (P,) bool for symmetric float Gram matrices ``G`` (``G[i][j]`` (P,)
    arrays, ``G[i][j] is G[j][i]``) and shifts ``t`` (P,): where ``G - t I`` is certainly positive
    definite (its three leading principal minors certainly positive: Sylvester) and where it certainly
    has a negative eigenvalue (a leading minor certainly negative: ``d1`` or ``d2 < 0`` by interlacing,
    ``d3 < 0`` as the product of the eigenvalues).  In floating point with a-priori error bounds:
    ``A = fl(G - s I)`` is within ``u (|G_ii| + |s|)`` of ``G - s I`` on its diagonal (so within that
    in the 2-norm), so ``s`` is ``t`` moved outwards by twice that for each test; a minor of ``A``
    evaluated by cofactors (at most 5 roundings on a path) is within ``gamma_6`` x its absolute-value
    expression (+ an underflow term) of the exact one (Higham, Accuracy and Stability, 3.1)."""
    out = []
    with np.errstate(all="ignore"):
        eta = np.nextafter(4 * _U * (np.maximum(np.maximum(np.abs(G[0][0]), np.abs(G[1][1])), np.abs(G[2][2]))
                                     + np.abs(t)), np.inf)
        for shift, positive in ((np.nextafter(t + eta, np.inf), True), (np.nextafter(t - eta, -np.inf), False)):
            a = [[G[i][j] - shift if i == j else G[i][j] for j in range(3)] for i in range(3)]
            b = [[np.abs(x) for x in row] for row in a]
            g = 1.0 + 16 * _U                     # the bounds' own rounding (sums and products of non-negatives)
            d1 = a[0][0]
            d2 = a[0][0] * a[1][1] - a[0][1] * a[1][0]
            e2 = (_gamma(3) * (b[0][0] * b[1][1] + b[0][1] * b[1][0]) + _UNDERFLOW) * g
            c = (a[1][1] * a[2][2] - a[1][2] * a[2][1], a[1][0] * a[2][2] - a[1][2] * a[2][0],
                 a[1][0] * a[2][1] - a[1][1] * a[2][0])
            cb = (b[1][1] * b[2][2] + b[1][2] * b[2][1], b[1][0] * b[2][2] + b[1][2] * b[2][0],
                  b[1][0] * b[2][1] + b[1][1] * b[2][0])
            d3 = a[0][0] * c[0] - a[0][1] * c[1] + a[0][2] * c[2]
            e3 = (_gamma(6) * (b[0][0] * cb[0] + b[0][1] * cb[1] + b[0][2] * cb[2]) + _UNDERFLOW) * g
            if positive:
                out.append((d1 > 0) & (d2 > e2) & (d3 > e3))
            else:
                out.append((d1 < 0) | (d2 < -e2) | (d3 < -e3))
    return out[0], out[1]


def _sigma_decided(Jn, thr):
    """``(above, below)`` (P,) bool: where LAPACK's smallest singular value ``s`` of ``Jn`` (P, 3, 4) is
    certainly ``>= thr`` / ``< thr`` without computing it.  With ``sigma`` the exact smallest singular
    value, ``|s - sigma| <= e = SVD_VALUE_MARGIN |Jn|_F`` (LAPACK's error bound, with a wide margin:
    ``algebra.tolerances``); ``sigma^2`` is the smallest eigenvalue of the Gram matrix ``Jn Jn^T``
    (3x3), whose float value ``G`` (symmetric: each entry computed once) is within
    ``gamma_4 |Jn|_F^2`` of it in the 2-norm (Weyl: so are the eigenvalues).  So ``s >= thr`` where
    ``sigma > thr + 2e``, i.e. ``G - t I`` certainly positive definite for
    ``t >= (thr + 2e)^2 + gamma_4 |Jn|_F^2``, and ``s < thr`` where ``sigma < thr - 2e``, i.e.
    ``G - t I`` certainly not positive semidefinite for ``t <= (thr - 2e)^2 - gamma_4 |Jn|_F^2``
    (:func:`_minor_signs`).  Neither where that decides nothing (within about ``2e`` of the
    threshold, or non-finite): those items take the SVD."""
    with np.errstate(all="ignore"):
        R = np.ascontiguousarray(np.moveaxis(Jn, 0, 2))             # (3, 4, P): contiguous rows of items
        G = [[None] * 3 for _ in range(3)]
        for i in range(3):
            for j in range(i, 3):
                G[i][j] = G[j][i] = ((R[i, 0] * R[j, 0] + R[i, 1] * R[j, 1]) + R[i, 2] * R[j, 2]) + R[i, 3] * R[j, 3]
        fro2 = np.nextafter((G[0][0] + G[1][1] + G[2][2]) * (1 + 8 * _U), np.inf)      # >= |Jn|_F^2
        e = np.nextafter(SVD_VALUE_MARGIN * np.sqrt(fro2), np.inf)
        eta = np.nextafter(8 * _U * fro2, np.inf)                                     # >= gamma_4 |Jn|_F^2
        hi = np.nextafter(thr + 2.0 * e, np.inf)
        lo = np.nextafter(thr - 2.0 * e, -np.inf)
        t_hi = np.nextafter(np.nextafter(hi * hi, np.inf) + eta, np.inf)
        t_lo = np.nextafter(np.nextafter(lo * lo, -np.inf) - eta, -np.inf)
        above, _ = _minor_signs(G, t_hi)
        _, below = _minor_signs(G, t_lo)
        ok = np.isfinite(fro2) & np.isfinite(thr)
    return above & ok, below & ok & (lo > 0) & ~above


def _gap_bounds(Mb: Ball, d, box: Ball, ok):
    """Rigorous bounds of the closure gap at certified chain points."""
    P = d.size
    rows = np.arange(P)
    ip, iq = _XV[d], _YV[d]
    M = Mb[rows, d]
    Mf = M.mid
    xp, xq = box.mid[rows, ip], box.mid[rows, iq]
    rp, rq = box.rad[rows, ip], box.rad[rows, iq]
    a0 = 2 * np.arctan(xp)
    b0 = 2 * np.arctan(xq)
    # float foot point on R_d = 0 (projection iterations in angle coordinates)
    fa, fb = a0.copy(), b0.copy()
    for _ in range(8):
        R, Ra, Rb = relation_value_grad(Mf, fa, fb)
        g2 = Ra * Ra + Rb * Rb
        with np.errstate(all="ignore"):
            step = np.where(g2 > 0, R / g2, 0.0)
        fa = fa - step * Ra
        fb = fb - step * Rb
    R0, Ra0, Rb0 = relation_value_grad(Mf, a0, b0)
    dstar = np.hypot(fa - a0, fb - b0)
    est = np.where(np.isfinite(dstar), dstar, np.abs(R0) / np.hypot(Ra0, Rb0))
    with np.errstate(all="ignore"):
        gn = np.hypot(Ra0, Rb0)
        na = np.where(dstar > 1e-13, (fa - a0) / dstar, np.where(R0 > 0, -Ra0, Ra0) / gn)
        nb = np.where(dstar > 1e-13, (fb - b0) / dstar, np.where(R0 > 0, -Rb0, Rb0) / gn)
    upper = np.full(P, np.inf)
    chain_err = 2.0 * np.hypot(rp, rq) * (1 + 1e-12)
    for beta0 in (1e-13, 1e-11, 1e-9):
        todo = ok & ~np.isfinite(upper)
        if not todo.any():
            break
        i = np.flatnonzero(todo)
        beta = beta0 + 1e-3 * np.where(np.isfinite(dstar[i]), dstar[i], 0.0)
        ea = a0[i] - beta * na[i]
        eb = b0[i] - beta * nb[i]
        far = np.where(np.isfinite(dstar[i]), dstar[i], 0.0) + beta
        fa2 = a0[i] + far * na[i]
        fb2 = b0[i] + far * nb[i]
        if (np.abs(np.concatenate([ea, eb, fa2, fb2])) >= np.pi).any():
            keep = (np.abs(ea) < np.pi) & (np.abs(eb) < np.pi) & (np.abs(fa2) < np.pi) & (np.abs(fb2) < np.pi)
        else:
            keep = np.ones(i.size, bool)
        ta_p, ta_q = np.tan(0.5 * ea), np.tan(0.5 * eb)
        tb_p, tb_q = np.tan(0.5 * fa2), np.tan(0.5 * fb2)
        va, _, _ = _rel_ball(M[i], ta_p, ta_q)
        vb, _, _ = _rel_ball(M[i], tb_p, tb_q)
        change = ((va.is_positive() & vb.is_negative()) | (va.is_negative() & vb.is_positive())) & keep
        ub = np.hypot(_atan_dist_upper(xp[i], ta_p, tb_p), _atan_dist_upper(xq[i], ta_q, tb_q))
        ub = np.nextafter(ub * (1 + 1e-12), np.inf) + chain_err[i]
        upper[i[change]] = ub[change]
    # lower bounds: T_d != 0 on a box around the chain point
    lower = np.zeros(P)
    for frac in (0.85, 0.6, 0.3, 0.1):
        todo = ok & (lower == 0) & (est > 1e-12)
        if not todo.any():
            break
        i = np.flatnonzero(todo)
        rho = frac * est[i]
        rho_p = np.minimum(rho, np.pi - 0.05 - np.abs(a0[i]))
        rho_q = np.minimum(rho, np.pi - 0.05 - np.abs(b0[i]))
        good = (rho_p > 0) & (rho_q > 0)
        dp = np.maximum(np.abs(np.tan(0.5 * (a0[i] + rho_p)) - xp[i]), np.abs(np.tan(0.5 * (a0[i] - rho_p)) - xp[i]))
        dq = np.maximum(np.abs(np.tan(0.5 * (b0[i] + rho_q)) - xq[i]), np.abs(np.tan(0.5 * (b0[i] - rho_q)) - xq[i]))
        Bp = Ball(xp[i], dp + rp[i])
        Bq = Ball(xq[i], dq + rq[i])
        # centred form: T(c) + dT(box) . (box - c)
        vc, _, _ = _rel_ball(M[i], Ball(xp[i], rp[i]), Ball(xq[i], rq[i]))
        vnaive, gx, gy = _rel_ball(M[i], Bp, Bq)
        vbox = vc + gx * Ball(np.zeros(i.size), dp) + gy * Ball(np.zeros(i.size), dq)
        excl = (vbox.is_nonzero() | vnaive.is_nonzero()) & good
        cp = (Ball(dp) * 2.0) / ((Ball(np.abs(xp[i])) + (dp + rp[i])).sqr() + 1.0)
        cq = (Ball(dq) * 2.0) / ((Ball(np.abs(xq[i])) + (dq + rq[i])).sqr() + 1.0)
        lb = np.minimum(cp.lower(), cq.lower())
        lower[i[excl]] = np.maximum(lb[excl], 0.0)
    return lower, upper, est
