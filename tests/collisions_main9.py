"""Frozen reference: algebra/collisions.py of main fd58708 (before coll9 checked the pieces in groups), its
code verbatim (the module docstring shortened, the imports absolute).  tests/test_collisions_groups.py runs it
beside the new module and asserts equal reports."""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Optional

import numpy as np

from algebra.errors import AlgebraInputError
from algebra.submeshes import check_mesh_sequence
from algebra.tolerances import BROAD_STEP, CONTACT_TOL, FLAT_CUBIC, PARAM_SNAP, ROOT_IMAG

__all__ = ["CollisionOptions", "CollisionReport", "check_collisions", "triangle_distance",
           "CONTACT_TOL"]

_ORIENT_ROUNDING = 16.0  # orient3d's rounding error bound in units of eps |b-a||c-a||d-a| (_orient_error)
_PARALLEL = 1e-14     # relative |d1 x d2|^2 below which two segments count as parallel
_PAIR_CHUNK = 2_000_000   # broad-phase candidate pairs handled at once (memory)
_SETTLE_CHUNK = 512       # pairs evaluated at once (first chunk) while settling the closest approach
_TINY = np.finfo(float).tiny
_EPS = np.finfo(float).eps
_DEGREE_DROP = 1e-13      # a cubic's leading coefficients below this x the largest are dropped before roots


@dataclass(frozen=True)
class CollisionOptions:
    """``contact_tol``: distance (x mean edge length) at which faces meet;
    ``continuous``: also test between consecutive positions."""

    contact_tol: float = CONTACT_TOL
    continuous: bool = True


@dataclass(frozen=True)
class CollisionReport:
    """Result of :func:`check_collisions`.

    ``status``: ``"collision-free"`` (over the computed range) or
    ``"collision"``; ``first``: ``None`` or the first contact, a dict with
    ``position`` (k), ``parameter`` (s in [0, 1] towards position k + 1; 0 means
    at position k), ``faces`` (i, j), ``kind`` (``"faces meet"``, ``"folded
    onto each other"`` at a position, or ``"hinge folds through"`` between
    positions), ``edge`` (the common edge of a hinge, else None) and ``gap``
    (distance at the contact, x mean edge length).
    ``closest_approach``: smallest distance of faces at the positions
    (x mean edge length, hinges excluded), with its position and faces;
    ``tightest_hinge``: smallest ``|theta|`` (rad) of a hinge at the positions;
    ``hinge_cubics_solved``: hinges whose coplanarity cubic needed roots;
    ``pairs_tested``: candidate triangle pairs after the broad phase (summed
    over the intervals), ``time`` in seconds.
    """

    status: str
    summary: str
    first: Optional[dict]
    n_positions: int
    n_faces: int
    faces_as: str
    motion: str
    method: str
    contact_tol: float
    closest_approach: dict
    tightest_hinge: dict
    hinge_cubics_solved: int
    pairs_tested: int
    time: float

    @property
    def is_collision_free(self) -> bool:
        """True only when no contact was found over the computed range."""
        return self.status == "collision-free"

    def to_dict(self) -> dict:
        return _plain(asdict(self))


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


# ----------------------------------------------------------------------------- predicates

def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _norm(x):
    """``np.linalg.norm(x, axis=-1)`` of a real array, as numpy computes it (``sqrt(add.reduce(x * x))``:
    the same bits) without its argument handling (10,000s of calls on small arrays)."""
    return np.sqrt(np.add.reduce(x * x, axis=-1))


def _cross(a, b):
    """``np.cross`` of (..., 3) arrays with its products and differences in the same order (the
    same bits), without its axis bookkeeping: np.cross was 0.58 s of a 3.8 s certified 17a row
    (flex5's profile).  The solver half has its own copy (the halves share no code)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _point_segment(p, a, b):
    ab = b - a
    t = np.clip(_dot(p - a, ab) / np.maximum(_dot(ab, ab), _TINY), 0.0, 1.0)
    return _norm(p - (a + t[..., None] * ab))


def _point_triangle(p, a, b, c):
    """Distance of points p to triangles abc (broadcast over leading axes).  The three edges
    are handled in one broadcast call each (elementwise the same operations as one call per edge)."""
    n = _cross(b - a, c - a)
    V0 = np.stack(np.broadcast_arrays(a, b, c), -2)            # (..., 3 vertices, 3)
    E = np.stack(np.broadcast_arrays(b, c, a), -2) - V0          # edges b - a, c - b, a - c
    W = p[..., None, :] - V0                                     # p - a, p - b, p - c
    inside = (_dot(_cross(E, W), n[..., None, :]) >= 0).all(-1)
    nn = _norm(n)
    plane = np.abs(_dot(W[..., 0, :], n)) / np.maximum(nn, _TINY)
    t = np.clip(_dot(W, E) / np.maximum(_dot(E, E), _TINY), 0.0, 1.0)
    edges = _norm(p[..., None, :] - (V0 + t[..., None] * E)).min(-1)
    return np.where(inside & (nn > 0), plane, edges)


def _segment_segment(p1, q1, p2, q2):
    """Distance between segments p1q1 and p2q2 (Ericson 5.1.9), vectorised."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    den = a * e - b * b
    tiny = _TINY
    s = np.where(den > _PARALLEL * a * e, np.clip((b * f - c * e) / np.maximum(den, tiny), 0.0, 1.0), 0.0)
    t = (b * s + f) / np.maximum(e, tiny)
    s = np.where(t < 0, np.clip(-c / np.maximum(a, tiny), 0.0, 1.0),
                 np.where(t > 1, np.clip((b - c) / np.maximum(a, tiny), 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return _norm((p1 + s[..., None] * d1) - (p2 + t[..., None] * d2))


def _orient(a, b, c, d):
    return _dot(_cross(b - a, c - a), d - a)


def _orient_error(a, b, c, d):
    """A bound on the rounding error of ``_orient(a, b, c, d)`` in binary64
    (Shewchuk's orient3d bound (7 + 56 eps) eps times the permanent of
    |b - a|, |c - a|, |d - a|, the permanent at most 1.2 |b - a| |c - a| |d - a|;
    ``_ORIENT_ROUNDING`` = 16 leaves a factor 2)."""
    return _ORIENT_ROUNDING * _EPS * _norm(b - a) * _norm(c - a) * _norm(d - a)


def _orient_exact(a, b, c, d):
    """The sign of orient(a, b, c, d) of binary64 points (3,), in exact rational
    arithmetic (every double is a rational)."""
    a, b, c, d = ([Fraction(float(t)) for t in x] for x in (a, b, c, d))
    u, v, w = ([x[k] - a[k] for k in range(3)] for x in (b, c, d))
    det = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
           + u[2] * (v[0] * w[1] - v[1] * w[0]))
    return float((det > 0) - (det < 0))


def _crosses(p, q, a, b, c):
    """Segments pq that cross triangles abc (strictly; the touching cases are
    caught by the distance terms, which are then near 0).

    Five orientations decide it.  A crossing found on a sign that is within its
    rounding error bound (``_orient_error``: nearly coplanar points, e.g. two
    faces of one flat strip) is confirmed in exact arithmetic: the rounded
    signs reported flat neighbours as meeting (faces of a ruled cylinder
    lattice 0.11 mean edge lengths apart, tests/test_collisions.py).  Only
    crossings are re-checked, so no meeting that the rounded test finds is
    dropped unless the exact signs refute it."""
    pts = (a, b, c, p), (a, b, c, q), (p, q, a, b), (p, q, b, c), (p, q, c, a)
    o = [_orient(*x) for x in pts]
    hit = _crossing_signs(*o)
    if not np.any(hit):
        return hit
    # the rounding bounds only where the rounded signs say "crossing" (elementwise the same values as
    # bounds over the whole array: the same unsure set, at a fraction of the cost)
    hit = np.array(hit, dtype=bool)
    sel = np.nonzero(hit)
    X = [[np.broadcast_to(t, hit.shape + (3,))[sel] for t in x] for x in pts]
    ov = [np.broadcast_to(v, hit.shape)[sel] for v in o]
    unsure = np.logical_or.reduce([np.abs(v) <= _orient_error(*x) for v, x in zip(ov, X)])
    for n in np.flatnonzero(unsure):
        idx = tuple(ax[n] for ax in sel)
        hit[idx] = _crossing_signs(*(_orient_exact(*(t[n] for t in x)) for x in X))
    return hit


def _crossing_signs(sp, sq, o1, o2, o3):
    return (sp * sq < 0) & (((o1 > 0) & (o2 > 0) & (o3 > 0)) | ((o1 < 0) & (o2 < 0) & (o3 < 0)))


def _segment_triangle(p, q, a, b, c):
    """Distance between segments pq and triangles abc: 0 where the segment
    crosses the triangle, else the nearest of endpoints-to-triangle and
    segment-to-edges (both endpoints, and the three edges, in one broadcast call each)."""
    a1, b1, c1 = a[..., None, :], b[..., None, :], c[..., None, :]
    d = _point_triangle(np.stack([p, q], -2), a1, b1, c1).min(-1)
    d = np.minimum(d, _segment_segment(p[..., None, :], q[..., None, :], np.stack([a, b, c], -2),
                                       np.stack([b, c, a], -2)).min(-1))
    return np.where(_crosses(p, q, a, b, c), 0.0, d)


def triangle_distance(A, B) -> np.ndarray:
    """Distances between triangles ``A`` (M, 3, 3) and ``B`` (M, 3, 3) (0 when
    they intersect): the nearest of the six vertex-triangle and nine
    edge-edge distances, 0 where an edge of one crosses the other.

    The three vertices (edges) of one triangle are tested against the other in one broadcast
    call, the nine edge pairs in another: elementwise the same operations as one call per
    vertex or pair (the same bits, tests/test_collisions.py), a third of the numpy calls."""
    X, Y = np.stack([A, B]), np.stack([B, A])          # both directions in one call
    ya, yb, yc = (Y[..., None, m, :] for m in range(3))
    d = _point_triangle(X, ya, yb, yc).min(-1).min(0)
    hit = _crosses(X, X[..., [1, 2, 0], :], ya, yb, yc).any(-1).any(0)
    d = np.minimum(d, _segment_segment(A[..., :, None, :], A[..., [1, 2, 0], None, :],
                                       B[..., None, :, :], B[..., None, [1, 2, 0], :]).min((-2, -1)))
    return np.where(hit, 0.0, d)


def _vertex_gap(A, B):
    """Triangles A, B (M, 3, 3) sharing vertex 0: distance of each one's
    opposite edge to the other triangle (0 iff they meet beyond vertex 0)."""
    X, Y = np.stack([A, B]), np.stack([B, A])          # both directions in one call
    return _segment_triangle(X[:, :, 1], X[:, :, 2], Y[:, :, 0], Y[:, :, 1], Y[:, :, 2]).min(0)


def _hinge_angle(U, W, C, D):
    """Signed opening angle theta about the edge UW from apex C to apex D (0:
    folded onto each other, +-pi: flat), and min apex height.  Shapes (..., 3)."""
    e = W - U
    e = e / np.linalg.norm(e, axis=-1, keepdims=True)
    w1 = (C - U) - _dot(C - U, e)[..., None] * e
    w2 = (D - U) - _dot(D - U, e)[..., None] * e
    theta = np.arctan2(_dot(e, _cross(w1, w2)), _dot(w1, w2))
    return theta, np.minimum(np.linalg.norm(w1, axis=-1), np.linalg.norm(w2, axis=-1))


# ----------------------------------------------------------------------------- structure

@dataclass(frozen=True)
class _Pairs:
    """Triangle pairs of one class: triangles ``i``, ``j`` with their vertex
    indices reordered so that shared vertices come first."""

    i: np.ndarray
    j: np.ndarray
    vi: np.ndarray      # (M, 3) vertex indices of triangle i (shared first)
    vj: np.ndarray


def _triangles(F):
    T = np.concatenate([F[:, [0, 1, 2]], F[:, [0, 2, 3]]])
    return T, np.concatenate([np.arange(F.shape[0]), np.arange(F.shape[0])])


def _hinges(T, tface):
    """Triangle pairs of different faces sharing an edge: (i, j, u, w, c, d)
    with edge (u, w) and apexes c (in i), d (in j)."""
    nT = T.shape[0]
    E = np.stack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]], 1).reshape(-1, 2)
    apex = T[:, [2, 0, 1]].reshape(-1)
    tri = np.repeat(np.arange(nT), 3)
    key = np.sort(E, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    ks = key[order]
    same = np.flatnonzero((ks[1:] == ks[:-1]).all(1))
    a, b = order[same], order[same + 1]
    keep = tface[tri[a]] != tface[tri[b]]
    a, b = a[keep], b[keep]
    u, w = key[a, 0], key[a, 1]
    return tri[a], tri[b], u, w, apex[a], apex[b]


def _box_pairs(lo, hi):
    """Index pairs (p < q) of axis-aligned boxes that overlap (closed)."""
    ax = int(np.argmax(hi.max(0) - lo.min(0)))
    order = np.argsort(lo[:, ax], kind="stable")
    los = lo[order, ax]
    end = np.searchsorted(los, hi[order, ax], side="right")
    count = np.maximum(end - np.arange(order.size) - 1, 0)
    out_i, out_j = [], []
    start = 0
    while start < order.size:
        stop = start + 1
        csum = np.cumsum(count[start:])
        stop = start + max(1, int(np.searchsorted(csum, _PAIR_CHUNK, side="right")))
        c = count[start:stop]
        p = np.repeat(np.arange(start, stop), c)
        off = np.cumsum(c) - c
        q = p + 1 + (np.arange(p.size) - np.repeat(off, c))
        i, j = order[p], order[q]
        ok = ((lo[i] <= hi[j]) & (lo[j] <= hi[i])).all(1)
        out_i.append(i[ok])
        out_j.append(j[ok])
        start = stop
    i, j = np.concatenate(out_i), np.concatenate(out_j)
    return np.minimum(i, j), np.maximum(i, j)


def _classify(i, j, T, tface):
    """Split candidate triangle pairs into (no common vertex, one common
    vertex) classes; pairs of one face and hinges (two common) are dropped.
    Pairs of distinct faces with three common vertices (coincident triangles)
    are returned separately: they always meet."""
    keep = tface[i] != tface[j]
    i, j = i[keep], j[keep]
    eq = T[i][:, :, None] == T[j][:, None, :]          # (M, 3, 3)
    n = eq.sum((1, 2))
    z = n == 0
    far = _Pairs(i[z], j[z], T[i[z]], T[j[z]])
    o = np.flatnonzero(n == 1)
    ri = np.argmax(eq[o].any(2), axis=1)                # slot of the shared vertex in i
    rj = np.argmax(eq[o].any(1), axis=1)
    roll = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])
    vi = np.take_along_axis(T[i[o]], roll[ri], 1)
    vj = np.take_along_axis(T[j[o]], roll[rj], 1)
    one = _Pairs(i[o], j[o], vi, vj)
    three = np.flatnonzero(n == 3)
    return far, one, (i[three], j[three])


def _gaps(pairs, X0, X1, s, shared):
    """Gaps of ``pairs`` at parameters ``s`` (M,) between positions X0, X1."""
    s = np.asarray(s, dtype=np.float64)[:, None, None]
    A = (1 - s) * X0[pairs.vi] + s * X1[pairs.vi]
    B = (1 - s) * X0[pairs.vj] + s * X1[pairs.vj]
    return triangle_distance(A, B) if not shared else _vertex_gap(A, B)


def _ball(X):
    c = X.mean(-2)
    return c, _norm(X - c[..., None, :]).max(-1)


def _ball_gap(X, Y):
    """Lower bounds of the distance of point sets X (..., k, 3), Y (..., l, 3)
    (their convex hulls): by their centroid balls, and by their separation along
    the line of the centroids (projection onto a line does not increase distances:
    ``min <y, u> - max <x, u>``, ``u`` the unit vector from X's centroid to Y's;
    much sharper than the balls for the thin triangles of a fine mesh: on row 16d's
    moving pieces it decides 97 % of the pairs the balls and planes leave open)."""
    (cx, rx), (cy, ry) = _ball(X), _ball(Y)
    u = cy - cx
    d = _norm(u)
    u = u / np.maximum(d, _TINY)[..., None]
    axis = (np.einsum("...ki,...i->...k", Y, u).min(-1) - np.einsum("...ki,...i->...k", X, u).max(-1))
    return np.maximum(d - rx - ry, axis)


def _plane_gap(X, T):
    """Lower bound of the distance of point sets X (..., k, 3) to triangles T
    (..., 3, 3): when all of X lies on one side of T's plane, its nearest
    distance to that plane; else 0."""
    n = _cross(T[..., 1, :] - T[..., 0, :], T[..., 2, :] - T[..., 0, :])
    n = n / np.maximum(_norm(n)[..., None], _TINY)
    d = np.einsum("...ki,...i->...k", X - T[..., :1, :], n)
    lo, hi = d.min(-1), d.max(-1)
    return np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))


def _lower_gaps(pairs, X0, X1, s, shared):
    """Cheap lower bounds of :func:`_gaps` (centroid balls, the centroid axis, and one
    triangle on one side of the other's plane).  Only their values change with a sharper
    bound, never a decision: a pair is evaluated exactly wherever its bound does not
    decide, and an exact gap would decide the same way (it is at least the bound)."""
    s = np.asarray(s, dtype=np.float64)[:, None, None]
    A = (1 - s) * X0[pairs.vi] + s * X1[pairs.vi]
    B = (1 - s) * X0[pairs.vj] + s * X1[pairs.vj]
    if not shared:
        lb = _ball_gap(A, B)
        pg = _plane_gap(np.stack([B, A]), np.stack([A, B]))
        return np.maximum(lb, np.maximum(pg[0], pg[1]))
    X, Y = np.stack([A[:, 1:], B[:, 1:]]), np.stack([B, A])     # both directions in one call
    lb = np.maximum(_ball_gap(X, Y), _plane_gap(X, Y))
    return np.minimum(lb[0], lb[1])


def _triangle_frames(X, T):
    """Per triangle of ``T`` at configuration ``X``: centroid (nT, 3), centroid-ball radius (nT,),
    unit normal (nT, 3) and plane offset ``<n, v0>`` (nT,): what :func:`_end_lower_gaps` needs of
    each triangle, computed once per configuration instead of once per pair."""
    P = X[T]
    c = P.mean(1)
    r = _norm(P - c[:, None, :]).max(1)
    nrm = _cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    nrm = nrm / np.maximum(_norm(nrm), _TINY)[:, None]
    return c, r, nrm, _dot(nrm, P[:, 0])


def _hull_gap(P, cp, rp, Q, cq, rq):
    """The ball and centroid-axis bounds of :func:`_ball_gap` for point sets P (M, k, 3), Q (M, l, 3)
    with their centroids and ball radii given."""
    u = cq - cp
    d = _norm(u)
    u = u / np.maximum(d, _TINY)[:, None]
    axis = np.einsum("mki,mi->mk", Q, u).min(1) - np.einsum("mki,mi->mk", P, u).max(1)
    return np.maximum(d - rp - rq, axis)


def _side_gap(P, nrm, off):
    """:func:`_plane_gap` of point sets P (M, k, 3) against planes ``<n, x> = off`` (unit n)."""
    d = np.einsum("mki,mi->mk", P, nrm) - off[:, None]
    lo, hi = d.min(1), d.max(1)
    return np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))


def _end_lower_gaps(pairs, X, shared, frames):
    """:func:`_lower_gaps` at a configuration ``X`` (a piece's end) from the triangles' frames
    (:func:`_triangle_frames`): the same three bounds (balls, centroid axis, planes), each triangle's
    centroid, radius and plane computed once (they differ from the per-pair values only in rounding;
    any valid lower bound leaves the decisions as they were, see :func:`_lower_gaps`)."""
    c, r, nrm, off = frames
    i, j = pairs.i, pairs.j
    A, B = X[pairs.vi], X[pairs.vj]
    if not shared:
        return np.maximum(np.maximum(_hull_gap(A, c[i], r[i], B, c[j], r[j]), _side_gap(B, nrm[i], off[i])),
                          _side_gap(A, nrm[j], off[j]))
    out = None
    for E, t, Tt in ((A[:, 1:], j, B), (B[:, 1:], i, A)):      # each one's opposite edge to the other
        ce = E.mean(1)
        re = _norm(E - ce[:, None, :]).max(1)
        g = np.maximum(_hull_gap(E, ce, re, Tt, c[t], r[t]), _side_gap(E, nrm[t], off[t]))
        out = g if out is None else np.minimum(out, g)
    return out


def _refined_gaps(pairs, X0, X1, s, shared, need, settle=False, lb=None, cache=None):
    """Gaps at ``s``: exact where ``need(lower_bound)`` holds, else the lower
    bound.  ``settle``: also make the minimum exact, evaluating the other
    pairs in the order of their lower bounds until none can beat it.
    ``lb``: the lower bounds at ``s`` when already computed; ``cache``: an
    :class:`_EndGaps` (an end of a piece) that supplies exact gaps already
    computed at bitwise the same vertex coordinates and records the new ones."""
    if lb is None:
        lb = _lower_gaps(pairs, X0, X1, s, shared)
    m = need(lb)
    out = lb.copy()

    def exact(idx):
        if cache is None:
            return _gaps(_subset(pairs, idx), X0, X1, np.asarray(s)[idx], shared)
        return cache.exact(pairs, idx, lambda sub: _gaps(_subset(pairs, sub), X0, X1, np.asarray(s)[sub], shared))

    if m.any():
        out[m] = exact(np.flatnonzero(m))
    if settle:
        rest = np.flatnonzero(~m)
        rest = rest[np.argsort(out[rest], kind="stable")]
        best = out[m].min(initial=np.inf)
        k, size = 0, _SETTLE_CHUNK
        while k < rest.size:                       # chunks doubling in size: few calls, little waste
            chunk = rest[k:k + size]
            chunk = chunk[out[chunk] < best]
            if not chunk.size:
                break
            out[chunk] = exact(chunk)
            best = min(best, float(out[chunk].min()))
            k, size = k + size, 2 * size
    return out


class _EndGaps:
    """Gaps of triangle pairs at one end of a piece of the motion, handed to the next piece,
    whose start is the same configuration: ``X(1)`` of a piece is ``X(0)`` of the next (bitwise
    inside an interval; across positions ``P_k + 1 (P_{k+1} - P_k)`` and ``P_{k+1}`` may differ
    in the last bit, so a pair's value is reused only when its six vertices have bitwise the
    same coordinates in both: then it is the very number the next piece would compute, the
    report unchanged).  Two tables: the exact gaps (:func:`_gaps`) and the cheap lower bounds
    (:func:`_lower_gaps`).  ``exact(pairs, idx, compute)`` / ``lower(pairs, compute)``: the
    values of ``pairs[idx]`` (all pairs), reused where known and valid, computed (and recorded
    for the next piece) elsewhere.  Measured (benchmarks/certified_loop.py, tests/test_collisions_speed.py):
    on row 16d's T-net (92 pieces) and the flex rows (one piece per interval, 98-100 % of the vertices
    bitwise equal across positions) most values are reused."""

    def __init__(self, n_triangles, X, previous=None):
        self.nT, self.X = int(n_triangles), X
        self._frames = None
        self.tables = {"exact": ([], []), "lower": ([], [])}
        self.prev = {}
        if previous is None:
            return
        same = None
        for name, (keys, vals) in previous.tables.items():
            k = np.concatenate(keys) if keys else np.zeros(0, np.int64)
            if not k.size:
                continue
            if same is None:
                same = np.all(previous.X == X, axis=1)       # vertices with bitwise the same coordinates
            order = np.argsort(k, kind="stable")
            self.prev[name] = (k[order], np.concatenate(vals)[order], same)

    def _values(self, name, pairs, idx, compute):
        keys = pairs.i[idx].astype(np.int64) * self.nT + pairs.j[idx]
        out = np.empty(idx.size)
        known = np.zeros(idx.size, dtype=bool)
        if name in self.prev:
            pk, pv, same = self.prev[name]
            at = np.minimum(np.searchsorted(pk, keys), pk.size - 1)
            known = (pk[at] == keys) & same[pairs.vi[idx]].all(1) & same[pairs.vj[idx]].all(1)
            out[known] = pv[at[known]]
        if not known.all():
            new = ~known
            out[new] = compute(idx[new])
        store_k, store_v = self.tables[name]
        store_k.append(keys)
        store_v.append(out)
        return out

    def exact(self, pairs, idx, compute):
        return self._values("exact", pairs, idx, compute)

    def lower(self, pairs, compute):
        return self._values("lower", pairs, np.arange(pairs.i.size), compute)

    def frames(self, T):
        """The triangles' frames at this end (:func:`_triangle_frames`), computed once."""
        if self._frames is None:
            self._frames = _triangle_frames(self.X, T)
        return self._frames


def _subset(pairs, m):
    return _Pairs(pairs.i[m], pairs.j[m], pairs.vi[m], pairs.vj[m])


# ----------------------------------------------------------------------------- along the motion

def _lipschitz(pairs, D):
    """Bound on |d gap / ds| of each pair: the largest relative displacement
    ``|D_a - D_b|`` of a vertex a of one triangle and b of the other (a point
    of each at fixed barycentric coordinates has relative velocity
    ``sum_ab alpha_a beta_b (D_a - D_b)``)."""
    return _norm(D[pairs.vi][:, :, None] - D[pairs.vj][:, None, :]).max((1, 2))


def _first_contact(pairs, shared, X0, X1, g0, g1, L, tol):
    """Earliest ``(s, m, gap)`` in ``[0, 1]`` where pair ``m`` comes within
    ``tol`` along the interpolated motion, by the Lipschitz bisection of the
    module docstring; ``None`` when every pair is proved apart.  ``g0``, ``g1``
    may be lower bounds where they exceed ``tol``; midpoints are evaluated
    exactly only where the cheap bounds of :func:`_lower_gaps` do not decide."""
    best = [np.inf, -1, np.nan]

    def offer(s, m, g):
        if s.size:
            k = int(np.lexsort((m, s))[0])
            if s[k] < best[0]:
                best[:] = [float(s[k]), int(m[k]), float(g[k])]

    h = g0 <= tol
    offer(np.zeros(int(h.sum())), np.flatnonzero(h), g0[h])
    if best[1] >= 0:
        return tuple(best)
    h = g1 <= tol
    offer(np.ones(int(h.sum())), np.flatnonzero(h), g1[h])
    idx = np.arange(g0.size)
    s0, s1, a, b = np.zeros(g0.size), np.ones(g0.size), g0, g1
    while idx.size:
        w = s1 - s0
        keep = (a + b - L[idx] * w <= 2 * tol) & (s0 < best[0])
        idx, s0, s1, a, b, w = idx[keep], s0[keep], s1[keep], a[keep], b[keep], w[keep]
        tiny = L[idx] * w <= tol
        offer(s0[tiny], idx[tiny], np.minimum(a, b)[tiny])
        idx, s0, s1, a, b = idx[~tiny], s0[~tiny], s1[~tiny], a[~tiny], b[~tiny]
        if not idx.size:
            break
        mid = 0.5 * (s0 + s1)
        half = L[idx] * (s1 - s0) / 2
        gm = _refined_gaps(_subset(pairs, idx), X0, X1, mid, shared,
                           lambda lb: (lb <= tol) | (a + lb - half <= 2 * tol) | (lb + b - half <= 2 * tol))
        h = gm <= tol
        offer(mid[h], idx[h], gm[h])
        idx = np.concatenate([idx, idx])
        s0, s1 = np.concatenate([s0, mid]), np.concatenate([mid, s1])
        a, b = np.concatenate([a, gm]), np.concatenate([gm, b])
    return tuple(best) if best[1] >= 0 else None


# Bernstein coefficients on [0, 1] of the cubic through its values at s = 0, 1/3, 2/3, 1
_VALUES_TO_BERNSTEIN = np.array([[1.0, 0.0, 0.0, 0.0], [-5 / 6, 3.0, -3 / 2, 1 / 3],
                                 [1 / 3, -3 / 2, 3.0, -5 / 6], [0.0, 0.0, 0.0, 1.0]])
# power coefficients a0..a3 of the cubic from the same values
_VALUES_TO_POWER = np.linalg.inv(np.vander(np.array([0.0, 1 / 3, 2 / 3, 1.0]), 4, increasing=True))


def _hinge_volume(X0, X1, U, W, C, D, s):
    """Signed volumes det[w - u, c - u, d - u] at parameters s (k,): (k, nH)."""
    s = np.asarray(s, dtype=np.float64)[:, None, None]
    P = [(1 - s) * X0[v][None] + s * X1[v][None] for v in (U, W, C, D)]
    return _orient(P[0], P[1], P[2], P[3])


def _hinge_first(hinge, X0, X1, tol, scale):
    """Hinges along the interval (module docstring): ``(event or None, cubics
    solved)`` with event ``(s, m, gap, through)``; ``through``: a coplanar
    moment with the faces on one side (they fold shut or through), else
    folded shut within ``tol`` at an end of the interval."""
    hi, hj, U, W, C, D = hinge
    if U.size == 0:
        return None, 0
    events = []
    for s in (0.0, 1.0):
        X = X0 + s * (X1 - X0)
        th, hh = _hinge_angle(X[U], X[W], X[C], X[D])
        m = np.flatnonzero(np.abs(th) * hh <= tol)
        events += [(s, int(k), float(np.abs(th[k]) * hh[k]), False) for k in m[:1]]
    vals = _hinge_volume(X0, X1, U, W, C, D, [0.0, 1 / 3, 2 / 3, 1.0])     # (4, nH)
    bern = _VALUES_TO_BERNSTEIN @ vals
    flat = np.abs(bern).max(0) <= FLAT_CUBIC * scale ** 3
    cand = np.flatnonzero(~flat & ~((bern > 0).all(0) | (bern < 0).all(0)))
    power = _VALUES_TO_POWER @ vals[:, cand]
    for n, k in enumerate(cand):
        a = power[:, n]
        lead = np.flatnonzero(np.abs(a[::-1]) > _DEGREE_DROP * np.abs(a).max())
        roots = np.roots(a[::-1][lead[0]:]) if lead.size and lead[0] < 3 else np.zeros(0)
        roots = roots[(np.abs(roots.imag) <= ROOT_IMAG) & (roots.real >= -ROOT_IMAG)
                      & (roots.real <= 1 + ROOT_IMAG)]
        for root in roots[np.argsort(roots.real)]:
            r = float(np.clip(root.real, 0.0, 1.0))
            X = X0 + r * (X1 - X0)
            th, hh = _hinge_angle(X[U[k]], X[W[k]], X[C[k]], X[D[k]])
            # a real root: coplanar there, shut if on one side; a near-real pair: only if within tol
            if abs(th) < np.pi / 2 and (root.imag == 0 or abs(th) * hh <= tol):
                events.append((r, int(k), float(abs(th) * hh), True))
                break
    if not events:
        return None, int(cand.size)
    return min(events, key=lambda e: (e[0], e[1])), int(cand.size)


def _static_summary(far, one, g0, X0, hinge, scale):
    """(closest distance, faces, tightest hinge |theta|, hinge index) at one position."""
    gmin, pair = np.inf, None
    for cls, g in zip((far, one), g0):
        if g.size and g.min() < gmin:
            m = int(np.argmin(g))
            gmin, pair = float(g[m]), (int(cls.i[m]), int(cls.j[m]))
    hi, hj, U, W, C, D = hinge
    tmin, hm = np.inf, None
    if U.size:
        th, _ = _hinge_angle(X0[U], X0[W], X0[C], X0[D])
        hm = int(np.argmin(np.abs(th)))
        tmin = float(np.abs(th[hm]))
    return gmin / scale, pair, tmin, hm


def _interval(k, X0, X1, T, tface, hinge, tol, scale, moving, snap_from=np.inf, start=None,
              ends_at=(True, True)):
    """Earliest contact on the motion from X0 (position k) to X1, and the
    static summary at X0 (and X1).  Returns (event or None, summaries, info, end):
    ``start`` / ``end`` the :class:`_EndGaps` at X0 (from the previous piece) and at X1.
    ``ends_at``: whether X0 / X1 are positions of the sequence.  Only there is the summary
    (closest approach) reported, so only there is the minimum gap settled exactly; a piece's
    inner end needs exact gaps only where the bisection uses them (the settled extra values
    belong to pairs the first test of :func:`_first_contact` drops either way: their lower
    bounds already prove them apart)."""
    lo = np.minimum(X0[T].min(1), X1[T].min(1)) - tol
    hi = np.maximum(X0[T].max(1), X1[T].max(1)) + tol
    i, j = _box_pairs(lo, hi)
    far, one, three = _classify(i, j, T, tface)
    D = X1 - X0
    events = []
    if three[0].size:
        events.append((0.0, "faces meet", int(three[0][0]), int(three[1][0]), None, 0.0))
    ends = []
    nT = T.shape[0]
    c0 = _EndGaps(nT, X0, start) if moving else None
    c1 = _EndGaps(nT, X1) if moving else None
    for cls, shared in ((far, False), (one, True)):
        n = cls.i.size
        L = _lipschitz(cls, D)
        if moving:
            lb0 = c0.lower(cls, lambda sub: _end_lower_gaps(_subset(cls, sub), X0, shared, c0.frames(T)))
            lb1 = c1.lower(cls, lambda sub: _end_lower_gaps(_subset(cls, sub), X1, shared, c1.frames(T)))
        else:
            lb0 = _end_lower_gaps(cls, X0, shared, _triangle_frames(X0, T))
            lb1 = lb0
        undecided = lb0 + lb1 - L <= 2 * tol
        g0 = _refined_gaps(cls, X0, X1, np.zeros(n), shared, lambda lb: (lb <= tol) | undecided,
                           settle=ends_at[0], lb=lb0, cache=c0)
        g1 = _refined_gaps(cls, X0, X1, np.ones(n), shared, lambda lb: (lb <= tol) | undecided,
                           settle=ends_at[1], lb=lb1, cache=c1) if moving else g0
        ends.append((g0, g1))
        if moving:
            ev = _first_contact(cls, shared, X0, X1, g0, g1, L, tol)
        else:
            h = np.flatnonzero(g0 <= tol)
            ev = (0.0, int(h[0]), float(g0[h[0]])) if h.size else None
        if ev is not None:
            events.append((ev[0], "faces meet", int(cls.i[ev[1]]), int(cls.j[ev[1]]), None, ev[2]))
    hev, ncub = _hinge_first(hinge, X0, X1 if moving else X0, tol, scale)
    if hev is not None:
        m = hev[1]
        inside = hev[3] and 0.0 < hev[0] < min(1.0, snap_from)     # a coplanar moment strictly between positions
        kind = "hinge folds through" if inside else "folded onto each other"
        events.append((hev[0], kind, int(hinge[0][m]), int(hinge[1][m]), (int(hinge[2][m]), int(hinge[3][m])),
                       hev[2]))
    # earliest first (a contact within the snap of the next position counts as at it); at equal parameters a
    # hinge (it names the edge) before other pairs
    events = [(1.0 if e[0] >= snap_from else e[0],) + tuple(e[1:]) for e in events]
    first = min(events, key=lambda e: (e[0], e[4] is None, e[2], e[3])) if events else None
    summaries = [_static_summary(far, one, [g[0] for g in ends], X0, hinge, 1.0)]
    if moving:
        summaries.append(_static_summary(far, one, [g[1] for g in ends], X1, hinge, 1.0))
    return first, summaries, (int(far.i.size + one.i.size + hinge[0].size), ncub), c1


def _pieces(P, step):
    """Intervals between consecutive positions cut into pieces in which no
    vertex moves more than ``step`` (so that swept boxes stay local):
    ``(k, s_a, s_b, X(s_a), X(s_b), True)``."""
    out = []
    for k in range(P.shape[0] - 1):
        D = P[k + 1] - P[k]
        n = max(1, int(np.ceil(float(np.linalg.norm(D, axis=1).max()) / step)))
        s = np.linspace(0.0, 1.0, n + 1)
        for a, b in zip(s[:-1], s[1:]):
            out.append((k, float(a), float(b), P[k] + a * D, P[k] + b * D, True))
    return out


def check_collisions(positions, faces, options: CollisionOptions | None = None) -> CollisionReport:
    """Face-face contacts of a quad mesh at every position and along the
    interpolated motion between consecutive positions (module docstring).

    Parameters
    ----------
    positions : (N, nV, 3) float (or (nV, 3)), the positions of a flexion in order
    faces : (nF, 4) int, consistently oriented quads
    options : :class:`CollisionOptions`

    Returns the :class:`CollisionReport` of the first contact in the order of
    the positions (earliest parameter first), or "collision-free".  Raises
    :class:`AlgebraInputError` for bad input."""
    t_start = time.perf_counter()
    opts = CollisionOptions() if options is None else options
    if not (opts.contact_tol >= 0 and np.isfinite(opts.contact_tol)):
        raise AlgebraInputError(f"contact_tol must be a finite number >= 0, got {opts.contact_tol}")
    P, F = check_mesh_sequence(positions, faces)
    N = P.shape[0]
    E = P[0][F] - P[0][np.roll(F, -1, axis=1)]
    scale = float(np.linalg.norm(E, axis=2).mean())
    tol = opts.contact_tol * scale
    T, tface = _triangles(F)
    hinge = _hinges(T, tface)
    continuous = opts.continuous and N > 1
    steps = _pieces(P, BROAD_STEP * scale) if continuous else [(k, 0.0, 0.0, P[k], P[k], False) for k in range(N)]
    first, closest, tight = None, dict(gap=np.inf), dict(theta=np.inf)
    n_pairs, n_cubics = 0, 0
    end = None          # exact gaps at the end of the previous piece (_EndGaps), the start of this one
    for k, sa, sb, X0, X1, moving in steps:
        snap = 1.0 - PARAM_SNAP / (sb - sa) if moving and sb == 1.0 else np.inf
        ev, summaries, (npairs, ncub), end = _interval(k, X0, X1, T, tface, hinge, tol, scale, moving, snap, end,
                                                       ends_at=(sa == 0, sb == 1))
        n_pairs += npairs
        n_cubics += ncub
        for pos, (g, pair, th, hm) in zip((k if sa == 0 else None, k + 1 if sb == 1 else None), summaries):
            if pos is None:
                continue
            if g / scale < closest["gap"]:
                closest = dict(gap=g / scale, position=pos,
                               faces=None if pair is None else (int(tface[pair[0]]), int(tface[pair[1]])))
            if th < tight["theta"]:
                tight = dict(theta=th, position=pos,
                             edge=None if hm is None else (int(hinge[2][hm]), int(hinge[3][hm])))
        if ev is not None:
            s, kind, ti, tj, edge, gap = ev
            s = sa + s * (sb - sa)
            pos, par = (k + 1, 0.0) if s >= 1.0 - PARAM_SNAP else (k, float(s))
            fi, fj = sorted((int(tface[ti]), int(tface[tj])))
            first = dict(position=pos, parameter=par, faces=(fi, fj), kind=kind, edge=edge, gap=gap / scale)
            break
    if first is None:
        status = "collision-free"
        summary = (f"collision-free over the computed range ({N} positions"
                   f"{', and the motion between them' if continuous else ''})")
    else:
        status = "collision"
        where = (f"at position {first['position']}" if first["parameter"] == 0.0 else
                 f"between positions {first['position']} and {first['position'] + 1} "
                 f"(parameter {first['parameter']:.4f})")
        summary = f"faces {first['faces'][0]} and {first['faces'][1]} meet {where}" + \
            (f" ({first['kind']} about edge {first['edge']})" if first["edge"] else "")
    motion = ("linear interpolation of every vertex between consecutive positions" if continuous
              else "positions only (no motion between them)")
    method = ("conservative (Lipschitz bisection) for faces apart or sharing a vertex; for hinges (faces "
              "sharing an edge) the real roots of the cubic coplanarity determinant, each tested for the faces "
              "being folded shut" if continuous else "static tests at each position")
    return CollisionReport(
        status=status, summary=summary, first=first, n_positions=N, n_faces=int(F.shape[0]),
        faces_as="two triangles per face, split along the diagonal v0-v2", motion=motion, method=method,
        contact_tol=float(opts.contact_tol),
        closest_approach={k: (float(v) if isinstance(v, float) else v) for k, v in closest.items()},
        tightest_hinge=tight, hinge_cubics_solved=int(n_cubics),
        pairs_tested=int(n_pairs), time=round(time.perf_counter() - t_start, 6))
