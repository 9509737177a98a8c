"""The certificate's internals as they were before cert8's speed-ups (main 2b3395c: algebra/continuation.py's
``follow_chain``, algebra/defect.py's ``_chain_conditioning``, ``_float_inverse``, ``_krawczyk_core``,
``_krawczyk``, ``_chain_point``, ``_krawczyk_balls``, ``_frame_coordinates``, ``_frame_bound``, ``_tube_balls``, algebra/certificate.py's ``_coefficients``, ``_escalate``, ``_genericity`` and ``_h_certified_nonzero``),
verbatim.

tests/test_certify_identity8.py installs these in place of the current ones and checks that every
certificate comes out the same, as a dict: the chain conditioning taking the Jacobians the
continuation evaluated at its points, the Krawczyk preconditioner taking the float Jacobian the test
evaluated at the same point, and the algebraic veto taking the genericity stage's relations and F, G
on its box (its four rotations in one batch), the ball products skipping the products with an exact
operand's zero radius, and the arb escalation building each vertex's balls once change no number and no
record.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.ball64 import Ball, ball_dot_rows
from algebra.bricard import stack_matrices, submesh_fold_tangents, submesh_relations
from algebra.certificate import (_NAMED, _Coefficients, _Genericity, _ball_points, _data_precision, _split_system)
from algebra.continuation import (STOP_CLOSED, STOP_FOLDED, STOP_MAXITER, STOP_REACHED, STOP_SINGULAR, ChainSamples,
                                  _closed, _corrector, _finite, _gather_kept, _kept_jacobian, _take_kept, batched_pinv,
                                  batched_solve, chain_jacobian, null_vector)
from algebra.defect import _Kept, _chunks, _gather_float, _system_float
from algebra.domains import BALL64
from algebra.fold_angles import gather_points
from algebra.genericity import TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri_all
from algebra.records import FloatInput
from algebra.resultants import res_F, res_G, resultants_FGH
from algebra.tolerances import (DEGENERATE_ISO_FACTOR, DEGENERATE_SIN, ESCALATION_PRECISIONS, KRAWCZYK_INFLATION,
                                MAX_ESCALATED_SUBMESHES, TUBE_INFLATE, TUBE_ITERATIONS, TUBE_MARGIN)
from algebra.domains import arb_domain
from algebra.zero_crossing import CONDITIONS_32, undecided_at_every_precision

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


def _chain_conditioning(Tf, cs, kept):
    """Smallest singular value of the kept relations' Jacobian (angle
    coordinates, each row scaled by its relation's coefficient size) at every
    chain point: it vanishes at a singular point of the chain (a node, where
    branches of the chain cross) and is small near one that a perturbation
    has split."""
    k = kept[cs.item]
    _, J = chain_jacobian(Tf[cs.item], cs.psi, k)
    scale = np.linalg.norm(Tf[cs.item[:, None], k], axis=(2, 3))
    Jn = J / np.maximum(scale[:, :, None], 1e-300)
    Jn = np.where(np.isfinite(Jn), Jn, 0.0)
    try:
        return np.linalg.svd(Jn, compute_uv=False)[:, -1]
    except np.linalg.LinAlgError:
        return np.zeros(cs.item.size)


def _float_inverse(Mf, kept, m, slice_dir):
    """Float inverse of the system's Jacobian at ``m`` (the Krawczyk preconditioner)."""
    _, J0 = _system_float(Mf, kept, m, slice_dir, m)
    with np.errstate(all="ignore"):
        J0 = np.where(np.isfinite(J0), J0, 0.0)
        try:
            Y = np.linalg.inv(J0)
        except np.linalg.LinAlgError:
            Y = batched_pinv(J0)
    return np.where(np.isfinite(Y), Y, 0.0)


def _krawczyk_core(Mb: Ball, kept, m, r, slice_dir, g: Ball):
    """One Krawczyk test of the kept relations plus the slice
    ``slice_dir . x = const`` on the boxes ``X = m +- r`` ((P, 4) floats).

    ``g`` (Ball (P,)) encloses the slice residual at ``m`` for every slice
    offset considered (0 for a single slice through ``m``; an interval for a
    tube).  With ``Y`` the float inverse of the Jacobian at ``m``,
    ``K = m - Y F(m) + (I - Y J(X)) (X - m)``; ``K`` inside the interior of
    ``X`` proves, for every slice offset in ``g``, exactly one solution in
    ``X``, and every Jacobian in ``J(X)`` nonsingular (Krawczyk 1969, Rump
    1983).  Returns (inside (P,), K Ball (P, 4))."""
    P = m.shape[0]
    Y = _float_inverse(Mb.mid, kept, m, slice_dir)      # (for the whole batch: a singular item's fallback)
    inside = np.zeros(P, bool)
    Km, Kr = np.empty((P, 4)), np.empty((P, 4))
    for c in _chunks(P):
        inside[c], K = _krawczyk_balls(Mb[c], kept[c], m[c], r[c], slice_dir[c], g[c], Y[c])
        Km[c], Kr[c] = K.mid, K.rad
    return inside, Ball(Km, Kr)


def _krawczyk(Mb: Ball, kept, xt, slice_dir):
    """Krawczyk test around ``xt`` (P, 4) for the kept relations + slice
    ``slice_dir . (x - xt) = 0``, at rising box sizes.  Returns (ok (P,), box
    Ball (P, 4)): a unique chain point on the slice in each certified box."""
    P = xt.shape[0]
    ok = np.zeros(P, bool)
    box = Ball(xt.copy(), np.full((P, 4), np.inf))
    scale = 1.0 + np.abs(xt).max(1)
    f0, J0 = _system_float(Mb.mid, kept, xt, slice_dir, xt)
    with np.errstate(all="ignore"):
        newton = np.abs(batched_solve(J0, f0)).max(1)
    for factor in KRAWCZYK_INFLATION:
        idx = np.flatnonzero(~ok)
        if idx.size == 0:
            break
        r = np.maximum(factor * newton[idx], 1e-13 * factor * scale[idx])
        r = np.minimum(r, 1e-3 * scale[idx])
        inside, K = _krawczyk_core(Mb[idx], kept[idx], xt[idx], np.repeat(r[:, None], 4, 1), slice_dir[idx],
                                   Ball(np.zeros(idx.size)))
        good = idx[inside]
        ok[good] = True
        box.mid[good] = K.mid[inside]
        box.rad[good] = K.rad[inside]
    return ok, box


def _coefficients(inp: FloatInput, opts) -> _Coefficients:
    P, sub, N = inp.P, inp.sub, inp.n_positions
    QbN = _ball_points(P, sub.index)                 # each scalar (N, nS)
    tanb = submesh_fold_tangents(BALL64, QbN)        # 4 Balls (N, nS)
    psi = 2 * np.arctan(np.stack([t.mid for t in tanb], -1))   # (N, nS, 4)
    # the anchor: the position closest to all others in fold angles (the middle of a flexion), so that the
    # chain is followed over the shortest stretch in each direction; its face shapes define "the mesh"
    spread = np.linalg.norm(psi[:, None] - psi[None, :], axis=3).max(axis=(1, 2)) if N > 1 else np.zeros(1)
    anchor = int(np.argmin(spread))
    dtol, delta = _data_precision(inp, anchor, opts)
    # the anchor's coordinates as exact balls and as balls of radius delta (genericity), stacked: (2, nS)
    Q2 = [tuple(Ball(np.stack([c.mid[anchor]] * 2), np.stack([c.rad[anchor], np.full(c.mid[anchor].shape, delta)]))
                for c in q) for q in QbN]
    (T0, Tn), (sec0, _) = _split_system(submesh_relations(BALL64, Q2))
    Tb = stack_matrices(T0)                          # Ball (nS, 4, 3, 3)
    # degenerate vertex stars: a sector angle of (nearly) 0 or pi makes two edges collinear, a face can then
    # turn about a straight hinge without changing any central fold, and the vertex relations miss it
    sins = np.stack([np.abs(sec0[k][m][1].mid) for k in range(4) for m in range(4)])   # (16, nS)
    deg_thr = max(DEGENERATE_SIN, DEGENERATE_ISO_FACTOR * min(inp.iso.E_max, opts.iso_tol))
    return _Coefficients(anchor, psi, tanb, T0, Tb, sins, deg_thr, sins.min(0) < deg_thr, dtol, delta, Tn)


def _genericity(inp: FloatInput, co: _Coefficients, opts) -> _Genericity:
    """(29), (30), (32)-(34) and property (A) with the coordinates as balls of
    radius ``data_tol`` x (mean edge length) (``co.relations_data``, ``co.delta``);
    undecided submeshes retried in arb (:func:`_escalate`)."""
    P, sub, N, anchor = inp.P, inp.sub, inp.n_positions, co.anchor
    dtol, delta, Tn = co.data_tol, co.delta, co.relations_data
    Pn = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(P, sub.index)]
    Fn = res_F(Tn[0], Tn[1])
    Gn = res_G(Tn[2], Tn[3])
    tann = submesh_fold_tangents(BALL64, Pn)
    mc = mesh_conditions(BALL64, Tn, Fn, Gn)
    samples = [tuple(Ball(t.mid[k], t.rad[k]) for t in tann) for k in range(N)]
    # (30), (33), (34) of all N samples in one call: the samples stacked (N, nS) against the relations' (nS,)
    # coefficients (elementwise ball operations: each sample's own bits)
    sc = sample_conditions(BALL64, Tn, Fn, Gn, tuple(Ball(t.mid, t.rad) for t in tann))
    pa = property_A(BALL64, samples)
    mesh_cond = {k: v.copy() for k, v in mc.items()}
    samp_good = tri_all(*sc.values()).reshape(N, len(sub))          # (N, nS)
    undecided_sub = np.flatnonzero((pa == UNDECIDED) | (np.stack(list(mc.values())) == UNDECIDED).any(0)
                                   | (samp_good == UNDECIDED).any(0))
    escalated = 0
    retried = undecided_sub[:MAX_ESCALATED_SUBMESHES]           # arb is per submesh: bounded effort
    # the submeshes whose (32) or (32') binary64 left undecided (only those can be proven undecided at every
    # precision; a condition decided over the box has no sign change in it)
    cand = np.zeros(retried.size, bool)
    for k in CONDITIONS_32:
        cand |= mc[k][retried] == UNDECIDED
    last_only = np.zeros(retried.size, bool)
    if cand.any():
        last_only[cand] = undecided_at_every_precision(P[anchor], sub.index[retried[cand]], delta)
    for b, lo in zip(retried, last_only):
        e = _escalate(P[anchor], P, sub.index[b], delta, last_only=bool(lo))
        escalated += 1
        for k, v in e["mesh"].items():
            mesh_cond[k][b] = v
        samp_good[:, b] = [tri_all(*[np.array([x], np.int8) for x in s.values()])[0] for s in e["samples"]]
        pa[b] = e["property_A"]
    coef_sizes = {name: np.abs(Tn[k][i][j].mid) for name, (k, i, j) in _NAMED.items()}
    return _Genericity(dtol, delta, mesh_cond, samp_good, pa, (samp_good == TRUE).sum(0), coef_sizes,
                       int(undecided_sub.size), escalated)


def _h_certified_nonzero(inp, co, precision, candidates=None):
    """Per submesh, on the box of every mesh whose anchor coordinates lie within ``precision`` x (mean
    edge length) of the data's: ``(nonzero (nS,) bool, margin (nS,))``.  ``nonzero``: for each of the
    four central folds ``x`` (w, z, v, u), the resultant ``H_x`` that ends in ``x`` (H of Appendix A
    for the relations taken from T1, T2, T3 or T4 round the central face) has a coefficient whose
    ball excludes 0.  ``margin``: the smallest over the four of the best coefficient's ``mig / mag``
    (1 for a point ball, 0 where every ball contains 0: how clearly it excludes 0).  ``candidates``
    (nS,) bool: only those submeshes are computed (the others count as not certified)."""
    P, F, sub = inp.P, inp.F, inp.sub
    nS = len(sub)
    cand = np.ones(nS, bool) if candidates is None else np.asarray(candidates, bool)
    nonzero, margin = np.zeros(nS, bool), np.zeros(nS)
    if not cand.any():
        return nonzero, margin
    X = P[co.anchor]
    elen = np.linalg.norm(X[F] - X[np.roll(F, -1, axis=1)], axis=2).mean()
    delta = precision * elen
    Pb = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(X[None], sub.index[cand])]
    Pb0 = [tuple(Ball(c.mid[0], c.rad[0]) for c in q) for q in Pb]
    T = list(submesh_relations(BALL64, Pb0).T)
    nz_c = np.ones(int(cand.sum()), bool)
    size = np.full(int(cand.sum()), np.inf)
    for k in range(4):                     # [T1..T4] rotated by k: H ends in v, u, w, z in turn
        H = resultants_FGH(tuple(T[k:] + T[:k]), BALL64).H
        migs = np.stack([h.mig() for h in H])            # (33, nS)
        mags = np.stack([h.mag() for h in H])
        nz = (migs > 0).any(0)
        with np.errstate(all="ignore"):
            rel = np.where(nz, (migs / np.maximum(mags, 1e-300)).max(0), 0.0)
        nz_c &= nz
        size = np.minimum(size, rel)
    nonzero[cand], margin[cand] = nz_c, np.where(nz_c, size, 0.0)
    return nonzero, margin


def _krawczyk_balls(Mb: Ball, kept, m, r, slice_dir, g: Ball, Y):
    """The ball part of :func:`_krawczyk_core` for a batch of its items
    (``Y`` given): (inside, K)."""
    P = m.shape[0]
    rel = _Kept(Mb, kept)
    fm = rel.values(Ball(m))
    fb = Ball(np.concatenate([fm.mid, g.mid[:, None]], 1), np.concatenate([fm.rad, g.rad[:, None]], 1))
    Jm, Jr = rel.jacobian(Ball(m, r))
    Jm[:, 3, :] = slice_dir
    Yb = Ball(Y)
    YJ = ball_dot_rows(Yb, Ball(Jm, Jr))
    I_YJ = Ball(np.eye(4)[None] - YJ.mid, YJ.rad)
    d = Ball(np.zeros((P, 4, 1)), r[:, :, None])
    K = (Ball(m[..., None]) - ball_dot_rows(Yb, fb.reshape(P, 4, 1)) + ball_dot_rows(I_YJ, d)).reshape(P, 4)
    hi = np.nextafter(m + r, -np.inf)
    lo = np.nextafter(m - r, np.inf)
    return (K.upper() < hi).all(1) & (K.lower() > lo).all(1), K


def _frame_coordinates(Q, V: Ball, frame=None) -> Ball:
    """Enclosure of ``Q^-1 v`` for ``v`` in the balls ``V`` (P, 4): ``Q^T v``
    widened by ``|E| |Q^T v| / (1 - |E|)``, ``E = I - Q^T Q`` (infinity norms;
    ``Q`` is orthogonal up to rounding).  ``frame``: :func:`_frame_bound` of
    ``Q``, if already computed (it depends on ``Q`` only)."""
    R, e = _frame_bound(Q) if frame is None else frame
    y = ball_dot_rows(R, V.reshape(V.shape[0], 4, 1)).reshape(V.shape[0], 4)
    with np.errstate(all="ignore"):
        extra = np.where(e < 0.5, e * y.mag().max(1) / (1 - e), np.inf)
    return Ball(y.mid, np.nextafter((y.rad + extra[:, None]) * (1 + 4e-16), np.inf))


def _frame_bound(Q):
    """``(Q^T`` as exact balls, ``|I - Q^T Q|_inf`` bounded above) for :func:`_frame_coordinates`."""
    R = Ball(np.swapaxes(Q, 1, 2))
    E = Ball(np.eye(4)[None]) - ball_dot_rows(R, Ball(Q))
    return R, E.mag().sum(2).max(1)


def _tube_balls(Mb: Ball, kept, boxa: Ball, boxb: Ball, xa, h, t, Q, m, Y):
    """The ball part of :func:`_tube` for a batch of its items (chord ``t``,
    frame ``Q``, midpoint ``m``, float preconditioner ``Y`` given): ok per item."""
    tb = Ball(t)
    sa = (tb * (boxa - Ball(xa))).sum(axis=1)
    sb = (tb * (boxb - Ball(xa))).sum(axis=1)
    S = Ball.from_bounds(np.minimum(sa.lower(), sb.lower()), np.maximum(sa.upper(), sb.upper()))
    g = (tb * (Ball(m) - Ball(xa))).sum(axis=1) - S          # slice residual at m, every offset in S
    frame = _frame_bound(Q)
    need = np.maximum(_frame_coordinates(Q, boxa - Ball(m), frame).mag(),
                      _frame_coordinates(Q, boxb - Ball(m), frame).mag())
    r = need.copy()                                          # Y holds both point boxes
    r[:, 0] = np.maximum(r[:, 0], g.mag()) * (1 + TUBE_MARGIN) + 1e-15
    r[:, 1:] += TUBE_MARGIN * h[:, None]
    Qb = Ball(Q)
    rel = _Kept(Mb, kept)
    fm = rel.values(Ball(m))
    Fm = Ball(np.concatenate([fm.mid, g.mid[:, None]], 1), np.concatenate([fm.rad, g.rad[:, None]], 1))
    slice_row = ball_dot_rows(tb.reshape(-1, 1, 4), Qb).reshape(-1, 4)      # t^T Q, ~ (1, 0, 0, 0)
    Yb = Ball(Y)
    YF = ball_dot_rows(Yb, Fm.reshape(-1, 4, 1)).reshape(-1, 4)
    n = t.shape[0]
    done = np.zeros(n, bool)
    # the items still iterating (a tube once proved stays proved, its box fixed): every item's
    # iterates are those of iterating all of them, computed for fewer
    act = np.arange(n)
    for _ in range(TUBE_ITERATIONS):
        full = act.size == n
        ra = r if full else r[act]
        Qa = Q if full else Q[act]
        rx = np.nextafter(np.einsum("pij,pj->pi", np.abs(Qa), ra) * (1 + 1e-12), np.inf)
        Jm, Jr = (rel if full else rel.take(act)).jacobian(Ball(m if full else m[act], rx))  # J over an x-box holding m + Q Y
        JQ = ball_dot_rows(Ball(Jm, Jr), Qb if full else Qb[act])
        sr = slice_row if full else slice_row[act]
        JQ = Ball(np.concatenate([JQ.mid[:, :3], sr.mid[:, None]], 1),
                  np.concatenate([JQ.rad[:, :3], sr.rad[:, None]], 1))
        YJ = ball_dot_rows(Yb if full else Yb[act], JQ)
        I_YJ = Ball(np.eye(4)[None] - YJ.mid, YJ.rad)
        K = ball_dot_rows(I_YJ, Ball(np.zeros(ra.shape + (1,)), ra[..., None])).reshape(-1, 4) \
            - (YF if full else YF[act])
        lim = np.nextafter(ra, -np.inf)
        inside = (K.upper() < lim).all(1) & (K.lower() > -lim).all(1)
        done[act[inside]] = True
        if done.all():
            break
        grow = np.maximum(ra, np.nextafter(TUBE_INFLATE * K.mag(), np.inf))   # epsilon-inflation
        grow[:, 0] = ra[:, 0]
        r[act[~inside]] = grow[~inside]
        act = act[~inside]
    return done


def _escalate(P0, Psamples, index, delta, last_only=False):
    """Recompute the conditions of one submesh in arb at rising precision
    (coordinates as balls of radius ``delta``).  ``last_only``: at the last precision only, for a
    submesh whose earlier precisions are proven to leave a condition undecided
    (``algebra.zero_crossing``), so that they would run on to the last one: the same answer."""
    import flint
    out = {}
    d = float(delta)
    # the coordinates as arb balls once for both precisions: arb(float, float) is exact in its midpoint and
    # its radius's upper bound whatever the context's precision (the same balls as built per precision)
    arb = flint.arb
    Q = [tuple(arb(x, d) for x in q) for q in np.asarray(P0)[np.asarray(index)].tolist()]            # 16 x 3
    QN = [[tuple(arb(x, d) for x in q) for q in X] for X in np.asarray(Psamples)[:, np.asarray(index)].tolist()]
    for prec in (ESCALATION_PRECISIONS[-1:] if last_only else ESCALATION_PRECISIONS):
        dom = arb_domain(prec)
        with dom.context():
            sysa = submesh_relations(dom, Q)
            Fa, Ga = res_F(sysa.T[0], sysa.T[1]), res_G(sysa.T[2], sysa.T[3])    # the conditions use F and G, not H
            mc = mesh_conditions(dom, sysa.T, Fa, Ga)
            samples = [submesh_fold_tangents(dom, Qk) for Qk in QN]
            sc = [sample_conditions(dom, sysa.T, Fa, Ga, s) for s in samples]
            pa = property_A(dom, samples)
        out = {"mesh": {k: int(v[0]) for k, v in mc.items()},
               "samples": [{k: int(v[0]) for k, v in s.items()} for s in sc],
               "property_A": int(pa[0]), "prec": prec}
        undecided = [v for v in out["mesh"].values() if v == UNDECIDED]
        undecided += [v for s in out["samples"] for v in s.values() if v == UNDECIDED]
        if out["property_A"] != UNDECIDED and not undecided:
            break
    return out


def _chain_point(Mb: Ball, kept, x0, slice_dir):
    """Float chain point on the slice through ``x0`` with normal ``slice_dir``
    (Newton), and its point certificate: (x, ok, box)."""
    x = x0.copy()
    gathered = _gather_float(Mb.mid, kept)
    for _ in range(4):
        f, J = _system_float(Mb.mid, kept, x, slice_dir, x0, gathered)
        with np.errstate(all="ignore"):
            dx = batched_solve(J, f)
        x = x - np.where(np.isfinite(dx), dx, 0.0)
    ok, box = _krawczyk(Mb, kept, x, slice_dir)
    return x, ok, box
