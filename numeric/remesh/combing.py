"""Consistent labelling of per-face crosses (combing) on a disk-like quad mesh.

The pencil of 3.2.2 / 3.3 gives each face an unordered, unsigned pair
``{+-t, +-tbar}``.  Parametrisation (numeric.remesh.extract) needs one
labelling over the whole patch: ``t`` of neighbouring faces nearly parallel,
and the same for ``tbar``.  :func:`comb_cross_field` walks the face adjacency
from the face whose field is best conditioned, labelling the best-conditioned
face of the frontier next (so a noisy face is labelled last, from its best
neighbour), and at each face picks among the 8 labellings (swap or not, two signs) the one closest
to its parent's.  Faces without a field (nan) take their parent's vectors
projected into their tangent plane, and are reported as ``filled``.  An edge
whose best match is still poor (``MATCH_COS`` below) marks a singularity of
the cross field, which a disk patch without singularities should not have:
``mismatched`` counts them.

libigl's ``comb_cross_field`` / ``comb_frame_field`` (Python bindings 2.6.3,
measured) comb triangle-mesh fields given per-face PD1/PD2 and bisectors; they
fail on faces without a field (nan) and return no mismatch report, and our
fields live on quads.  This walk is 40 lines of numpy.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from .fundamental_form import face_neighbours

__all__ = ["CombedField", "comb_cross_field", "smooth_cross_field", "MATCH_COS", "SMOOTH_STRENGTH"]

#: Smallest |cos| between a face's t (and tbar) and its parent's counted as a smooth match.
MATCH_COS = 0.7
#: Weight of the smoothness term of :func:`smooth_cross_field` against a weight-1 face.
SMOOTH_STRENGTH = 1.0


@dataclass(frozen=True)
class CombedField:
    """t, tbar : (nF, 3) unit vectors, consistently labelled; filled : (nF,) bool
    (no field of its own, copied from the parent); mismatched : (nF,) bool (poor
    match with the parent); seed : the start face."""

    t: np.ndarray
    tbar: np.ndarray
    filled: np.ndarray
    mismatched: np.ndarray
    seed: int


def _tangent(v, n):
    v = v - np.dot(v, n) * n
    nv = np.linalg.norm(v)
    return v / nv if nv > 0 else v


def _label(g, f, t, tb, has, normals, out_t, out_b, mism):
    """Label face g from its labelled neighbour f (the best of the 8 labellings)."""
    pt, pb = out_t[f], out_b[f]
    if not has[g]:
        out_t[g], out_b[g] = _tangent(pt, normals[g]), _tangent(pb, normals[g])
        return
    best = None
    for a, b in ((t[g], tb[g]), (tb[g], t[g])):
        ca, cb = float(np.dot(a, pt)), float(np.dot(b, pb))
        score = abs(ca) + abs(cb)
        if best is None or score > best[0]:
            best = (score, np.sign(ca or 1.0) * a, np.sign(cb or 1.0) * b, min(abs(ca), abs(cb)))
    out_t[g], out_b[g] = best[1], best[2]
    mism[g] = best[3] < MATCH_COS


def comb_cross_field(F, n_vertices: int, t, tbar, normals, quality=None) -> CombedField:
    """Comb the per-face pair ``(t, tbar)`` (nF, 3) each, nan where a face has none,
    over the faces of ``F``; ``normals`` (nF, 3) unit; ``quality`` (nF,) picks the
    seed (largest; default the first face with a field).  Returns a :class:`CombedField`."""
    nb = face_neighbours(F, n_vertices)
    nF = nb.shape[0]
    t = np.array(t, dtype=np.float64)
    tb = np.array(tbar, dtype=np.float64)
    has = np.all(np.isfinite(t), axis=1) & np.all(np.isfinite(tb), axis=1)
    out_t, out_b = np.full((nF, 3), np.nan), np.full((nF, 3), np.nan)
    filled, mism = ~has, np.zeros(nF, dtype=bool)
    if not has.any():
        return CombedField(out_t, out_b, filled, mism, -1)
    q = np.zeros(nF) if quality is None else np.nan_to_num(np.asarray(quality, dtype=np.float64), nan=-1e300)
    seed = int(np.argmax(np.where(has, q, -np.inf)))
    out_t[seed], out_b[seed] = t[seed], tb[seed]
    done = np.zeros(nF, dtype=bool)
    heap = [(-q[seed], seed, seed)]
    while heap:                       # best-conditioned faces first, each from its labelled neighbour
        _, g, f = heapq.heappop(heap)
        if done[g]:
            continue
        done[g] = True
        if g != f:
            _label(g, f, t, tb, has, normals, out_t, out_b, mism)
        for k in nb[g]:
            if k >= 0 and not done[k]:
                heapq.heappush(heap, (-(q[k] if has[k] else -np.inf), int(k), int(g)))
    return CombedField(out_t, out_b, filled, mism, seed)


def smooth_cross_field(F, n_vertices: int, t, tbar, normals, weights, strength: float = SMOOTH_STRENGTH,
                       orthogonal: bool = False):
    """A smoothed copy of a combed field: per direction the least-squares solution of
    ``sum_f w_f |x_f - t_f|^2 + strength * sum_{f ~ g} |x_f - x_g|^2`` (one sparse solve per
    coordinate), projected into each face's tangent plane and normalised.  Faces with a
    small weight (an ill-conditioned pencil) follow their neighbours.  ``orthogonal``
    (the skew case, (27)'s ``<t, tbar> = 0``): tbar is replaced by ``n x t`` on the side of
    the smoothed tbar.  Returns ``(t, tbar)`` (nF, 3)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    nb = face_neighbours(F, n_vertices)
    nF = nb.shape[0]
    f = np.repeat(np.arange(nF), 4)
    g = nb.ravel()
    keep = g >= 0
    f, g = f[keep], g[keep]
    A = sp.csr_matrix((np.ones(f.size), (f, g)), shape=(nF, nF))
    L = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    w = np.clip(np.nan_to_num(np.asarray(weights, dtype=np.float64)), 0.0, None)
    w = w / w.max() if w.max() > 0 else np.ones(nF)
    M = (sp.diags(w + 1e-12) + strength * L).tocsc()
    solve = spla.factorized(M)
    out = []
    for v in (np.asarray(t, float), np.asarray(tbar, float)):
        x = np.stack([solve(w * v[:, k]) for k in range(3)], axis=1)
        x -= np.einsum("fk,fk->f", x, normals)[:, None] * normals
        out.append(x / np.linalg.norm(x, axis=1)[:, None])
    t2, tb2 = out
    if orthogonal:
        nt = np.cross(normals, t2)
        tb2 = nt * np.sign(np.einsum("fk,fk->f", nt, tb2))[:, None]
    return t2, tb2
