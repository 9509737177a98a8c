"""The flexibility defect's internals as they were before cert10 (main a340f28: algebra/defect.py's
``_chain_conditioning``, ``_node_limits``, ``_certified_branch``, ``_float_gaps_below`` and
``flexibility_defect``), verbatim.

tests/test_certify_identity10.py installs these in place of the current ones and checks that every
certificate comes out the same, as a dict: the conditioning test decided by a-priori bounds on the
Gram matrix where they decide, with LAPACK's SVD only near the threshold, changes no comparison, and
the coefficient balls of the chain points' submeshes taken from ``T`` by index (``_Rows``) instead of
the copy ``T[item]`` change no ball.  (``flexibility_defect`` here calls this module's
``_node_limits`` and ``_float_gaps_below``; ``_certify_some`` calls algebra.defect's
``_certified_branch``, which the test replaces by this one.)
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.ball64 import Ball
from algebra.continuation import STOP_REACHED, chain_jacobian, relation_value_grad
from algebra.defect import (BRANCH_LENGTH, DefectResult, MIN_PAD, MIN_STRETCH, _XV, _YV, _certify_some, _chain_point,
                            _gap_bounds, _links, _measured_range, _notes, _on_branch, _sorted_points, choose_dropped)
from algebra.tolerances import NODE_FRACTION


def _chain_conditioning(Tf, cs, kept):
    """Smallest singular value of the kept relations' Jacobian (angle
    coordinates, each row scaled by its relation's coefficient size) at every
    chain point: it vanishes at a singular point of the chain (a node, where
    branches of the chain cross) and is small near one that a perturbation
    has split.  The Jacobian is the one :func:`~algebra.continuation.follow_chain` evaluated
    at each point (``cs.jacobian``, the same bits as evaluating it again), if it kept it."""
    k = kept[cs.item]
    J = chain_jacobian(Tf[cs.item], cs.psi, k)[1] if cs.jacobian is None else cs.jacobian
    scale = np.linalg.norm(Tf[cs.item[:, None], k], axis=(2, 3))
    Jn = J / np.maximum(scale[:, :, None], 1e-300)
    Jn = np.where(np.isfinite(Jn), Jn, 0.0)
    try:
        return np.linalg.svd(Jn, compute_uv=False)[:, -1]
    except np.linalg.LinAlgError:
        return np.zeros(cs.item.size)


def _node_limits(Tf, cs, dropped, kept, B):
    """Arclength, in each direction, of the first chain point near a node:
    where the tested relation's gradient (in angle coordinates, normalised by
    its coefficients) or the chain's conditioning (:func:`_chain_conditioning`)
    falls below ``NODE_FRACTION`` of its value at the anchor.  Near a node of
    the curve ``T_d = 0`` or of the chain (e.g. the flat state of flat-foldable
    vertices, where branches cross) a perturbation splits the crossing, the
    perturbed chain can turn onto another branch, and the gap is no longer of
    the order of the perturbation (it grows like its square root), so the
    range stops short of it."""
    d = dropped[cs.item]
    M = Tf[cs.item, d]
    _, ga, gb = relation_value_grad(M, cs.psi[np.arange(d.size), _XV[d]], cs.psi[np.arange(d.size), _YV[d]])
    at0 = np.abs(cs.arclength) == 0
    low = np.zeros(cs.item.size, bool)
    for g in (np.hypot(ga, gb) / np.maximum(np.linalg.norm(M, axis=(1, 2)), 1e-300),
              _chain_conditioning(Tf, cs, kept)):
        g0 = np.zeros(B)
        np.maximum.at(g0, cs.item[at0], g[at0])
        low |= g < NODE_FRACTION * g0[cs.item]
    lim_lo = np.full(B, -np.inf)
    lim_hi = np.full(B, np.inf)
    neg = low & (cs.arclength < 0)
    pos = low & (cs.arclength > 0)
    np.maximum.at(lim_lo, cs.item[neg], cs.arclength[neg])
    np.minimum.at(lim_hi, cs.item[pos], cs.arclength[pos])
    return lim_lo, lim_hi


def _certified_branch(T: Ball, kept, item, psi_pts, tang, s):
    """Certify the points (tangent coordinates) and the tubes between
    consecutive ones; returns (x, ok_point, box, on_branch)."""
    xt = np.tan(0.5 * psi_pts)
    slice_dir = tang * (1.0 + xt * xt) * 0.5
    sn = np.linalg.norm(slice_dir, axis=1, keepdims=True)
    slice_dir = slice_dir / np.where(sn > 0, sn, 1.0)
    Mb = T[item]
    kp = kept[item]
    x, ok, box = _chain_point(Mb, kp, xt, slice_dir)
    # the link of each point: the tube from its neighbour towards the anchor
    n = item.size
    prev = np.where(s > 0, np.arange(n) - 1, np.arange(n) + 1)
    valid = (s != 0) & (prev >= 0) & (prev < n)
    prev = np.clip(prev, 0, max(n - 1, 0))
    valid &= item[prev] == item
    link = np.zeros(n, bool)
    v = np.flatnonzero(valid & ok & ok[prev])
    if v.size:
        link[v] = _links(Mb[v], kp[v], x[prev[v]], box[prev[v]], x[v], box[v])
    return x, ok, box, _on_branch(item, s, ok, link | (s == 0))


def _float_gaps_below(T: Ball, dropped, item, psi_pts, base, tol, B) -> bool:
    """Whether every submesh's float closure gap at its chain points on the
    fixed stretch (``base``) is below ``tol``: only then can the mesh be
    ``flexible`` at ``tol``, and only then is the branch beyond certified."""
    i = np.flatnonzero(base)
    _, _, est = _gap_bounds(T[item[i]], dropped[item[i]], Ball(np.tan(0.5 * psi_pts[i])), np.zeros(i.size, bool))
    worst = np.zeros(B)
    np.maximum.at(worst, item[i], np.where(np.isfinite(est), est, np.inf))
    return bool((worst < tol).all())


def flexibility_defect(T: Ball, psi0, length=None, dropped=None, targets=None,
                       min_pad: float = MIN_PAD, margin: float = 0.05, max_step=None,
                       certify_below=None) -> DefectResult:
    """Flexibility defect of a batch of 3x3 submeshes (see the module docstring).

    Parameters
    ----------
    T : Ball (B, 4, 3, 3)
        Normalised coefficient matrices of T1..T4 in binary64 balls.
    psi0 : (B, 4) float
        Fold angles psi_1..psi_4 of the configuration to start from (the anchor).
    length : float or (B,) float, optional
        Arclength (radians) in each direction; overrides the range below
        (a range cut by it below ``BRANCH_LENGTH`` before the branch ends,
        or a stretch shorter than ``MIN_STRETCH``, is then reported short).
    targets : (N, B, 4) float, optional
        Fold angles of all positions.  The data's stretch is
        ``SEQUENCE_LENGTH`` each way from the anchor (``DEFAULT_LENGTH``
        without targets), extended to the stretch the positions occupy along
        the chain (their nearest chain points, padded by ``margin`` of its
        length, at least ``min_pad``): never less than the fixed stretch,
        whatever the data.  The range measured is the whole branch
        (``BRANCH_LENGTH`` each way or to its end; module docstring).
    dropped : (B,) int, optional
        Relation to test (0..3); default :func:`choose_dropped`.
    max_step : float or (B,) float, optional
        Largest continuation step (default ``algebra.continuation``'s: a
        twelfth of the length followed).
    certify_below : float, optional
        Cost only: certify the branch beyond the fixed stretch only if every
        submesh's float gap on the fixed stretch is below this (the caller's
        ``tol``: otherwise no ``flexible`` is possible and the float chain
        beyond, in ``estimate_range``, is all the report needs).  Points not
        certified end the certified branch; every bound stays sound.
    """
    Tf = T.mid
    psi0 = np.asarray(psi0, float)
    B = psi0.shape[0]
    dropped = choose_dropped(Tf, psi0) if dropped is None else np.asarray(dropped, int)
    kept = np.array([[k for k in range(4) if k != d] for d in dropped], int).reshape(B, 3)
    targets = None if targets is None else np.asarray(targets, float)
    cs, r_lo, r_hi, b_lo, b_hi, h_lo, h_hi, follow = _measured_range(Tf, psi0, kept, length, targets, min_pad,
                                                                      margin, max_step)
    n_lo, n_hi = _node_limits(Tf, cs, dropped, kept, B)
    at_node = (n_lo > r_lo) | (n_hi < r_hi)
    r_lo = np.maximum(r_lo, n_lo)
    r_hi = np.minimum(r_hi, n_hi)
    keep = (cs.arclength >= r_lo[cs.item] - 1e-12) & (cs.arclength <= r_hi[cs.item] + 1e-12)
    item, psi_pts, tang, s = _sorted_points(cs, keep)
    todo = (s >= b_lo[item] - 1e-12) & (s <= b_hi[item] + 1e-12)
    if certify_below is None or _float_gaps_below(T, dropped, item, psi_pts, todo, certify_below, B):
        todo[:] = True
    ok, box, branch = _certify_some(T, kept, item, psi_pts, tang, s, todo)
    lo, hi, est = _gap_bounds(T[item], dropped[item], box, ok & branch)
    sel = branch & ok
    fixed = sel & (s >= b_lo[item] - 1e-12) & (s <= b_hi[item] + 1e-12)
    lower, lower_all, upper, estimate = np.zeros(B), np.zeros(B), np.zeros(B), np.zeros(B)
    upper_branch = np.zeros(B)
    in_data = sel & (s >= h_lo[item] - 1e-12) & (s <= h_hi[item] + 1e-12)
    np.maximum.at(lower, item[in_data], lo[in_data])
    np.maximum.at(lower_all, item[sel], lo[sel])
    np.maximum.at(upper, item[fixed], hi[fixed])
    np.maximum.at(upper_branch, item[sel], hi[sel])
    np.maximum.at(estimate, item[fixed], np.where(np.isfinite(est[fixed]), est[fixed], np.inf))
    estimate_range = np.zeros(B)
    np.maximum.at(estimate_range, item, np.where(np.isfinite(est), est, np.inf))
    n_points = np.bincount(item, minlength=B)
    n_cert = np.bincount(item[sel], minlength=B)
    # the certified stretch: from the farthest branch point backwards to the farthest forwards
    s_lo, s_hi = np.zeros(B), np.zeros(B)
    np.minimum.at(s_lo, item[sel], s[sel])
    np.maximum.at(s_hi, item[sel], s[sel])
    stretch = s_hi - s_lo
    # a range cut by the caller's ``length`` below BRANCH_LENGTH (not by the branch's own end) is short too
    cut = (length is not None) & (follow < BRANCH_LENGTH) & (cs.stop == STOP_REACHED).any(1)
    short = (stretch < MIN_STRETCH) | cut
    upper = np.where(np.bincount(item[fixed], minlength=B) > 0, upper, np.inf)
    upper_branch = np.where(n_cert > 0, upper_branch, np.inf)
    broken = n_cert < n_points
    notes = _notes(cs, B, stretch, short, broken, at_node, n_points, n_cert, upper)
    return DefectResult(lower, upper, estimate, dropped, np.stack([r_lo, r_hi], 1), cs.reach, cs.stop,
                        n_points, n_cert, tuple(notes), np.stack([s_lo, s_hi], 1), short, lower_all,
                        estimate_range, upper_branch)
