"""The flexibility defect of a 3x3 submesh: a calibrated, rigorously bounded
distance from flexing, in radians.

Definition (the closure gap)
----------------------------
Drop one of the four vertex relations, ``T_d``; the other three leave a
one-parameter curve (a chain around three vertices of the central face).
Follow the branch of it through the actual configuration (the fold angles of
position 0) by pseudo-arclength continuation (``algebra.continuation``) over
an arclength range chosen from the data and reported: the stretch of the
chain that the given positions occupy (their nearest chain points), padded
by 5% (at least 0.01 rad) at each end; for a single position (or positions
whose fold angles move by less than 1e-3 rad) +-1.5 rad, as far as the chain
goes.  At each point ``p`` of the chain the *closure gap* is the
distance, in radians in the plane of the two fold angles that ``T_d``
relates, from ``p`` to the real curve ``T_d = 0``.  The defect is the largest
closure gap over the chain points.

- A flexible submesh has gap 0 along the whole branch (its flexion lies in
  the chain), so a closed-form flexion gives rounding-level defects.
- Moving a vertex of a flexible mesh by ``eps`` times the edge length moves
  the chain and the curve ``T_d = 0`` by ``O(eps)``: the defect is of order
  ``eps`` (slope 1 on a log-log plot; see ``benchmarks/calibration.py``).
  The distance to the curve, not the distance along one fold angle to a root
  of ``T_d(., u)``, keeps this true near points where ``dT_d/dw = 0``.
- The plain size of the resultant H has no such calibration (near a flexible
  mesh F and G nearly share a factor and ``|H|`` falls like ``eps^2`` or
  faster); H is reported separately.

The dropped relation is the one whose removal leaves the best-conditioned
chain at the configuration (largest normalised 3x3 minor).

Rigour
------
Chain points come from floating-point continuation; each is then certified
in binary64 ball arithmetic (``algebra.ball64``) in the tangent coordinates
``x = tan(psi/2)`` where the relations are polynomials: a Krawczyk test on
the three kept relations plus a slice hyperplane proves a unique chain point
in a small box.  For that box, an upper bound of the gap comes from a
certified sign change of ``T_d`` along a segment (a point of ``T_d = 0`` on
it, intermediate value theorem) and a lower bound from proving ``T_d != 0``
on a box containing a disc around the chain point.  Angle differences are
bounded from tangent differences by ``|atan a - atan b| <= |a - b| / (1 +
m^2)`` (``m`` the smallest ``|t|`` between them), so no transcendental
function enters the bounds.  What is rigorous: each reported chain point is a
true point of the chain curve (within its box) and the gap bounds hold there.
What is numerical: that consecutive points lie on one branch (the steps are
small and the tangents consistent, but no tube is certified).  A point whose
certification fails makes the upper bound infinite (never rounds towards a
claim).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .ball64 import Ball, ball_dot_rows
from .bricard import X_VAR, Y_VAR, evaluate_relation
from .domains import BALL64
from .continuation import STOP_NAMES, batched_pinv, batched_solve, chain_jacobian, follow_chain, relation_value_grad

__all__ = ["DefectResult", "flexibility_defect", "choose_dropped", "DEFAULT_LENGTH"]

DEFAULT_LENGTH = 1.5      # radians of arclength each way for one position (or congruent positions)
MIN_PAD = 0.01            # radians: the least padding of a moving sequence's range at each end
MIN_REACH_FRACTION = 0.25  # a chain shorter than this fraction of 2L leaves the defect undecided

_XV = np.asarray(X_VAR)
_YV = np.asarray(Y_VAR)


@dataclass(frozen=True)
class DefectResult:
    """Flexibility defects of a batch of submeshes (radians).

    ``lower``/``upper``: rigorous bounds (``upper = inf`` where not certified);
    ``estimate``: floating-point value; ``dropped``: index 0..3 of the relation
    tested (T1..T4); ``length`` (B, 2): the arclength range measured (from,
    to; position 0 at 0);
    ``reach`` (B, 2): arclength reached backwards / forwards; ``stop`` (B, 2):
    why each direction stopped; ``n_points``/``n_certified``: chain points and
    how many were certified; ``note``: per submesh, why the upper bound is
    infinite (empty when it is finite)."""

    lower: np.ndarray
    upper: np.ndarray
    estimate: np.ndarray
    dropped: np.ndarray
    length: np.ndarray
    reach: np.ndarray
    stop: np.ndarray
    n_points: np.ndarray
    n_certified: np.ndarray
    note: tuple

    def stop_reasons(self, i):
        return tuple(STOP_NAMES[int(s)] for s in self.stop[i])


def choose_dropped(T, psi0):
    """Index of the relation to drop: the one leaving the largest smallest
    singular value of the 3x4 Jacobian of the other three, each row scaled by
    the size of its relation's coefficients (not by the row itself, which
    would hide a relation whose gradient vanishes at the configuration)."""
    B = psi0.shape[0]
    best = np.zeros(B, int)
    bestval = np.full(B, -1.0)
    scale = np.linalg.norm(T, axis=(2, 3))            # (B, 4)
    for d in range(4):
        keep = [k for k in range(4) if k != d]
        kept = np.tile(keep, (B, 1))
        _, J = chain_jacobian(T, psi0, kept)
        Jn = J / np.maximum(scale[:, keep][:, :, None], 1e-300)
        Jn = np.where(np.isfinite(Jn), Jn, 0.0)
        try:
            sv = np.linalg.svd(Jn, compute_uv=False)[:, -1]
        except np.linalg.LinAlgError:
            sv = np.full(B, -1.0)
        sv = np.where(np.isfinite(sv), sv, -1.0)
        upd = sv > bestval + 1e-12
        best[upd] = d
        bestval[upd] = sv[upd]
    return best


# ----------------------------------------------------------- relations (one evaluator: algebra.bricard)
def _rel_ball(M: Ball, x, y):
    """``T(x, y)`` and its partials for ball coefficients ``M`` (..., 3, 3)
    and ball (or exact float) arguments."""
    return evaluate_relation(M, x, y, partials=True, dom=BALL64)


def _rel_float(M, x, y):
    return evaluate_relation(M, x, y, partials=True)


def _system_float(Mf, kept, x, slice_dir, x_ref):
    """Kept relations + slice in tangent coordinates: values (P, 4), Jacobian (P, 4, 4)."""
    P = x.shape[0]
    rows = np.arange(P)
    f = np.empty((P, 4))
    J = np.zeros((P, 4, 4))
    for r in range(3):
        k = kept[:, r]
        M = Mf[rows, k]
        ix, iy = _XV[k], _YV[k]
        v, dx, dy = _rel_float(M, x[rows, ix], x[rows, iy])
        f[:, r] = v
        J[rows, r, ix] += dx
        J[rows, r, iy] += dy
    f[:, 3] = np.einsum("pi,pi->p", slice_dir, x - x_ref)
    J[:, 3, :] = slice_dir
    return f, J


def _krawczyk(Mb: Ball, kept, xt, slice_dir):
    """Krawczyk test around ``xt`` (P, 4) for the kept relations + slice
    ``slice_dir . (x - xt) = 0``.  Returns (ok (P,), box Ball (P, 4))."""
    P = xt.shape[0]
    rows = np.arange(P)
    Mf = Mb.mid
    f0, J0 = _system_float(Mf, kept, xt, slice_dir, xt)
    with np.errstate(all="ignore"):
        J0 = np.where(np.isfinite(J0), J0, 0.0)
        try:
            Y = np.linalg.inv(J0)
        except np.linalg.LinAlgError:
            Y = batched_pinv(J0)
    Y = np.where(np.isfinite(Y), Y, 0.0)
    # f at the exact float point, in balls
    fb_mid = np.zeros((P, 4))
    fb_rad = np.zeros((P, 4))
    for r in range(3):
        k = kept[:, r]
        M = Mb[rows, k]
        v, _, _ = _rel_ball(M, xt[rows, _XV[k]], xt[rows, _YV[k]])
        fb_mid[:, r] = v.mid
        fb_rad[:, r] = v.rad
    fb = Ball(fb_mid, fb_rad)       # slice residual is exactly 0 at xt
    ok = np.zeros(P, bool)
    box = Ball(xt.copy(), np.full((P, 4), np.inf))
    scale = 1.0 + np.abs(xt).max(1)
    newton = np.abs(np.einsum("pij,pj->pi", Y, f0)).max(1)
    for factor in (1e3, 1e6, 1e9):
        todo = ~ok
        if not todo.any():
            break
        idx = np.flatnonzero(todo)
        r = np.maximum(factor * newton[idx], 1e-13 * factor * scale[idx])
        r = np.minimum(r, 1e-3 * scale[idx])
        X = Ball(xt[idx], np.repeat(r[:, None], 4, 1))
        Jm = np.zeros((idx.size, 4, 4))
        Jr = np.zeros((idx.size, 4, 4))
        for rr in range(3):
            k = kept[idx, rr]
            M = Mb[idx, k]
            _, dx, dy = _rel_ball(M, X[np.arange(idx.size), _XV[k]], X[np.arange(idx.size), _YV[k]])
            a = np.arange(idx.size)
            Jm[a, rr, _XV[k]] += dx.mid
            Jr[a, rr, _XV[k]] += dx.rad
            Jm[a, rr, _YV[k]] += dy.mid
            Jr[a, rr, _YV[k]] += dy.rad
        Jm[:, 3, :] = slice_dir[idx]
        JX = Ball(Jm, Jr)
        Yb = Ball(Y[idx])
        YJ = ball_dot_rows(Yb, JX)
        I_YJ = Ball(np.eye(4)[None] - YJ.mid, YJ.rad)
        d = Ball(np.zeros((idx.size, 4, 1)), np.repeat(r[:, None, None], 4, 1))
        Yf = ball_dot_rows(Yb, fb[idx].reshape(idx.size, 4, 1))
        corr = ball_dot_rows(I_YJ, d)
        K = Ball(xt[idx][..., None]) - Yf + corr
        K = K.reshape(idx.size, 4)
        hi = np.nextafter(xt[idx] + r[:, None], -np.inf)
        lo = np.nextafter(xt[idx] - r[:, None], np.inf)
        inside = (K.upper() < hi).all(1) & (K.lower() > lo).all(1)
        good = idx[inside]
        ok[good] = True
        box.mid[good] = K.mid[inside]
        box.rad[good] = K.rad[inside]
    return ok, box


def _atan_dist_upper(x, t1, t2):
    """Upper bound of ``2 max_{q in [t1, t2]} |atan(x) - atan(q)|`` (floats,
    elementwise), rigorous: ``2 max(|x - t1|, |x - t2|) / (1 + m^2)`` with
    ``m`` the smallest ``|t|`` on the hull of ``x, t1, t2``."""
    lo = np.minimum(np.minimum(x, t1), t2)
    hi = np.maximum(np.maximum(x, t1), t2)
    m = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    X = Ball(x)
    num = (X - t1).abs().union((X - t2).abs()) * 2.0
    den = Ball(m).sqr() + 1.0
    return (num / den).upper()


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
        _, gx, gy = _rel_ball(M[i], Bp, Bq)
        vbox = vc + gx * Ball(np.zeros(i.size), dp) + gy * Ball(np.zeros(i.size), dq)
        vnaive, _, _ = _rel_ball(M[i], Bp, Bq)
        excl = (vbox.is_nonzero() | vnaive.is_nonzero()) & good
        cp = (Ball(dp) * 2.0) / ((Ball(np.abs(xp[i])) + (dp + rp[i])).sqr() + 1.0)
        cq = (Ball(dq) * 2.0) / ((Ball(np.abs(xq[i])) + (dq + rq[i])).sqr() + 1.0)
        lb = np.minimum(cp.lower(), cq.lower())
        lower[i[excl]] = np.maximum(lb[excl], 0.0)
    return lower, upper, est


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


NODE_FRACTION = 0.25   # stop where |grad T_d| falls below this fraction of its value at the start


def _node_limits(Tf, cs, dropped, B):
    """Arclength, in each direction, of the first chain point where the
    tested relation's gradient (in angle coordinates, normalised by its
    coefficients) falls below ``NODE_FRACTION`` of its value at position 0:
    the chain approaches a node of the curve ``T_d = 0`` (e.g. the flat state
    of a flat-foldable vertex, where two branches cross).  There a
    perturbation splits the crossing and the distance to the curve is no
    longer of the order of the perturbation, so the range stops short of it."""
    d = dropped[cs.item]
    M = Tf[cs.item, d]
    _, ga, gb = relation_value_grad(M, cs.psi[np.arange(d.size), _XV[d]], cs.psi[np.arange(d.size), _YV[d]])
    g = np.hypot(ga, gb) / np.maximum(np.linalg.norm(M, axis=(1, 2)), 1e-300)
    g0 = np.zeros(B)
    at0 = np.abs(cs.arclength) == 0
    np.maximum.at(g0, cs.item[at0], g[at0])
    low = g < NODE_FRACTION * g0[cs.item]
    lim_lo = np.full(B, -np.inf)
    lim_hi = np.full(B, np.inf)
    neg = low & (cs.arclength < 0)
    pos = low & (cs.arclength > 0)
    np.maximum.at(lim_lo, cs.item[neg], cs.arclength[neg])
    np.minimum.at(lim_hi, cs.item[pos], cs.arclength[pos])
    return lim_lo, lim_hi


def flexibility_defect(T: Ball, psi0, length=None, dropped=None, targets=None,
                       min_pad: float = MIN_PAD, margin: float = 0.05) -> DefectResult:
    """Flexibility defect of a batch of 3x3 submeshes (see the module docstring).

    Parameters
    ----------
    T : Ball (B, 4, 3, 3)
        Normalised coefficient matrices of T1..T4 in binary64 balls.
    psi0 : (B, 4) float
        Fold angles psi_1..psi_4 of the configuration to start from (position 0).
    length : float or (B,) float, optional
        Arclength (radians) in each direction; overrides the range from data.
    targets : (N, B, 4) float, optional
        Fold angles of all positions: the chain is then measured over the range
        the positions occupy along it (their nearest chain points), padded by
        ``margin`` of its length on each side (at least ``min_pad``): where the
        data is.  A rigid mesh has gap ~ |arclength|, so over a range of length
        R its defect is of order R times its closure rate, far above any useful
        tolerance unless R is below ~1e-6 rad, when the positions count as not
        moving.  A submesh whose fold angles move by less than 1e-3 rad while
        others move more is measured over +-(the largest span of the
        sequence).  Without targets, or when no submesh moves:
        ``DEFAULT_LENGTH`` each way, as far as the chain goes (a long range is the most sensitive:
        a perturbation can leave a mesh flexible to second order at its
        configuration, with a gap growing like arclength squared).
    dropped : (B,) int, optional
        Relation to test (0..3); default :func:`choose_dropped`.
    """
    Tf = T.mid
    psi0 = np.asarray(psi0, float)
    B = psi0.shape[0]
    if dropped is None:
        dropped = choose_dropped(Tf, psi0)
    dropped = np.asarray(dropped, int)
    kept = np.array([[k for k in range(4) if k != d] for d in dropped], int).reshape(B, 3)
    if length is not None:
        follow = np.broadcast_to(np.asarray(length, float), (B,)).copy()
        targets = None
    elif targets is not None and len(targets) > 1:
        targets = np.asarray(targets, float)
        span = np.linalg.norm(targets - psi0[None], axis=2).max(0)
        still = ~(span > 1e-3)
        moving = span[~still]
        # a submesh that barely moves while others do is measured over the arclength the sequence moves
        # (its largest span); only a sequence that does not move at all gets the single-position range
        still_len = DEFAULT_LENGTH if moving.size == 0 else max(float(moving.max()) * (1 + margin), min_pad)
        follow = np.where(still, still_len, np.minimum(1.2 * span + 2 * min_pad, 3.5))
    else:
        targets = None
        still = np.ones(B, bool)
        follow = np.full(B, DEFAULT_LENGTH)
    cs = follow_chain(Tf, psi0, kept, follow)
    if length is not None:
        r_lo, r_hi = -follow, follow
    else:
        r_lo, r_hi = _target_range(cs, B, psi0, targets, min_pad, margin)
        r_lo = np.where(still, -follow, r_lo)
        r_hi = np.where(still, follow, r_hi)
    n_lo, n_hi = _node_limits(Tf, cs, dropped, B)
    at_node = (n_lo > r_lo) | (n_hi < r_hi)
    wanted = r_hi - r_lo
    r_lo = np.maximum(r_lo, n_lo)
    r_hi = np.minimum(r_hi, n_hi)
    keep = (cs.arclength >= r_lo[cs.item] - 1e-12) & (cs.arclength <= r_hi[cs.item] + 1e-12)
    item = cs.item[keep]
    psi_pts = cs.psi[keep]
    tang = cs.tangent[keep]
    # certification in tangent coordinates
    xt = np.tan(0.5 * psi_pts)
    slice_dir = tang * (1.0 + xt * xt) * 0.5
    sn = np.linalg.norm(slice_dir, axis=1, keepdims=True)
    slice_dir = slice_dir / np.where(sn > 0, sn, 1.0)
    Mb = T[item]
    kp = kept[item]
    # refine in tangent coordinates (float Newton on relations + slice through the point)
    x = xt.copy()
    for _ in range(2):
        f, J = _system_float(Mb.mid, kp, x, slice_dir, xt)
        with np.errstate(all="ignore"):
            dx = batched_solve(J, f)
        dx = np.where(np.isfinite(dx), dx, 0.0)
        x = x - dx
    ok, box = _krawczyk(Mb, kp, x, slice_dir)
    lo, hi, est = _gap_bounds(Mb, dropped[item], box, ok)
    hi = np.where(ok, hi, np.inf)
    lower = np.zeros(B)
    upper = np.zeros(B)
    estimate = np.zeros(B)
    np.maximum.at(lower, item, lo)
    np.maximum.at(upper, item, hi)
    np.maximum.at(estimate, item, np.where(np.isfinite(est), est, np.inf))
    n_points = np.bincount(item, minlength=B)
    n_cert = np.bincount(item, weights=ok.astype(float), minlength=B).astype(int)
    # how much of the wanted range the chain covered (stopping short of nodes counts against it)
    covered = np.maximum(np.minimum(cs.reach[:, 1], r_hi), 0) + np.maximum(np.minimum(cs.reach[:, 0], -r_lo), 0)
    short = covered < MIN_REACH_FRACTION * wanted
    notes = []
    for b in range(B):
        if covered[b] == 0 and n_points[b] <= 1:
            notes.append("the chain cannot leave the configuration: it is a singular point of the vertex relations "
                         "(e.g. a flat state where two branches cross)")
        elif n_cert[b] < n_points[b]:
            notes.append(f"{n_points[b] - n_cert[b]} of {n_points[b]} chain points not certified")
        elif short[b]:
            why = "; ".join(STOP_NAMES[int(s)] for s in cs.stop[b])
            if at_node[b]:
                why = "near a node of the tested relation's curve; " + why
            notes.append(f"chain measured over only {covered[b]:.3g} of {wanted[b]:.3g} rad ({why})")
        elif not np.isfinite(upper[b]):
            notes.append("no certified point of the tested relation's curve near the chain")
        else:
            notes.append("")
    upper = np.where(short, np.inf, upper)
    return DefectResult(lower, upper, estimate, dropped, np.stack([r_lo, r_hi], 1), cs.reach, cs.stop,
                        n_points, n_cert, tuple(notes))
