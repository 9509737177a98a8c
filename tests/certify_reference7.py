"""The float continuation and the arb escalation as they were before cont7's speed-ups (commit f15ca04,
algebra/continuation.py; algebra/certificate.py's ``_escalate`` and ``_genericity``), verbatim.

tests/test_certify_identity7.py installs these in place of the current ones and checks that every
chain and every certificate comes out the same, bit for bit: the trigonometric relations of
the followed chain evaluated as stacked arrays (a few numpy calls instead of ~65), the 4x4 Newton
systems solved by numpy's solve gufunc without the linalg wrapper, the four minors of the null
vector as one det call, change no point and no record; nor does starting the arb escalation at its
last precision where algebra.zero_crossing proves the first one undecided.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.ball64 import Ball
from algebra.bricard import X_VAR, Y_VAR, submesh_fold_tangents, submesh_relations
from algebra.certificate import _NAMED, _Coefficients, _Genericity
from algebra.domains import BALL64, arb_domain
from algebra.fold_angles import gather_points
from algebra.genericity import TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri_all
from algebra.records import FloatInput
from algebra.resultants import res_F, res_G
from algebra.tolerances import ESCALATION_PRECISIONS, MAX_ESCALATED_SUBMESHES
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




def _escalate(P0, Psamples, index, delta):
    """Recompute the conditions of one submesh in arb at rising precision
    (coordinates as balls of radius ``delta``)."""
    import flint
    out = {}
    d = float(delta)
    # the coordinates as arb balls once for both precisions: arb(float, float) is exact in its midpoint and
    # its radius's upper bound whatever the context's precision (the same balls as built per precision)
    arb = flint.arb
    Q = [tuple(arb(x, d) for x in q) for q in np.asarray(P0)[np.asarray(index)].tolist()]            # 16 x 3
    QN = [[tuple(arb(x, d) for x in q) for q in X] for X in np.asarray(Psamples)[:, np.asarray(index)].tolist()]
    for prec in ESCALATION_PRECISIONS:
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
    for b in undecided_sub[:MAX_ESCALATED_SUBMESHES]:          # arb is per submesh: bounded effort
        e = _escalate(P[anchor], P, sub.index[b], delta)
        escalated += 1
        for k, v in e["mesh"].items():
            mesh_cond[k][b] = v
        samp_good[:, b] = [tri_all(*[np.array([x], np.int8) for x in s.values()])[0] for s in e["samples"]]
        pa[b] = e["property_A"]
    coef_sizes = {name: np.abs(Tn[k][i][j].mid) for name, (k, i, j) in _NAMED.items()}
    return _Genericity(dtol, delta, mesh_cond, samp_good, pa, (samp_good == TRUE).sum(0), coef_sizes,
                       int(undecided_sub.size), escalated)
