"""The node limits of the flexibility defect as they were before cert10 (main a340f28:
algebra/defect.py's ``_chain_conditioning`` and ``_node_limits``), verbatim.

tests/test_certify_identity10.py installs these in place of the current ones and checks that every
certificate comes out the same, as a dict: the conditioning test decided by a-priori bounds on the
Gram matrix where they decide, with LAPACK's SVD only near the threshold, changes no comparison.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.continuation import chain_jacobian, relation_value_grad
from algebra.defect import _XV, _YV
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
