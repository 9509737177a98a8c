"""Collision check along a flexion: do faces meet at, or between, the positions?

The paper (section 5) says "we did not implement collision detection"; a
rigid-face flexion is only a mechanism over the range where its faces do not
pass through one another.  :func:`check_collisions` takes positions
``(N, nV, 3)`` and faces ``(nF, 4)`` (plain arrays, as the rest of ``algebra``)
and returns a :class:`CollisionReport`: "collision-free over the computed
range", or the first position (and parameter between positions) where faces
``i`` and ``j`` meet.

Model
-----
- **Faces** are two triangles each, split along the diagonal ``v0 v2``
  (``(v0, v1, v2)`` and ``(v0, v2, v3)``).  For planar faces this is the face;
  for skew faces it is the usual triangulation (not the bilinear patch, whose
  intersection tests need root finding and whose predicates no library
  offers).  A face's own two triangles are never tested against each other.
- **Motion between positions** ``k`` and ``k+1``: every vertex moves on the
  straight segment between its two positions, parameter ``s`` in ``[0, 1]``.
  The positions are samples of a rigid-face flexion; this interpolation is
  the only motion the samples define without a solver (it keeps the faces
  rigid to second order in the step, not exactly).
- **Contact**: faces meet when their distance is at most ``contact_tol``
  (relative to the mean edge length; default 1e-9), beyond the contact they
  are allowed:

  * no common vertex: the distance between the triangles;
  * one common vertex ``a`` (triangles ``abc``, ``ade``): the distance of each
    triangle's edge opposite ``a`` to the other triangle.  This is zero iff the
    triangles meet at a point other than ``a``: for non-coplanar triangles the
    intersection is a segment on the line of the two planes starting at ``a``,
    whose far end lies on ``bc`` or ``de``; the coplanar case is the same
    argument along a ray of the common sector;
  * a common edge ``ab`` (apexes ``c``, ``d``; the hinge of two faces): they
    meet beyond ``ab`` iff they are folded onto each other (signed opening
    angle ``theta`` about ``ab`` equal to 0: two triangles on the same side
    of ``ab`` in one plane always overlap next to ``ab``).  The separation is
    ``|theta| min(h_c, h_d)`` (``h``: apex heights over ``ab``), to first order
    the distance of the nearer apex from the other face.  Coplanar faces on
    opposite sides of their edge (``theta = pi``, a flat mesh) touch only
    along the edge and are not a collision.

Tests along the motion
----------------------
- Pairs at a distance (no common vertex, or one): **conservative**.  Along
  the interpolated motion every point of a triangle moves linearly in ``s``
  and the relative velocity of a point of each is a convex combination of the
  vertices' relative displacements ``D_a - D_b``, so the distance ``g(s)`` of
  a pair is Lipschitz with ``L = max_ab |D_a - D_b|`` (a rigid motion of the
  pair's neighbourhood costs nothing).  An interval ``[s0, s1]``
  is proved contact-free when ``g(s0) + g(s1) - L (s1 - s0) > 2 contact_tol``;
  otherwise it is halved, until ``L (s1 - s0) <= contact_tol`` (then the pair
  comes within ``1.5 contact_tol``: a contact).  Broad phase: axis-aligned
  boxes swept over pieces of the interval in which no vertex moves more than
  two mean edge lengths (they contain every interpolated triangle), sort and
  sweep along the longest axis; then cheap lower bounds (centroid balls, one
  triangle on one side of the other's plane) before the exact distances.
- Hinges (common edge ``uw``, apexes ``c``, ``d``): **exact up to root
  finding**.  The faces can only meet beyond ``uw`` when the four points are
  coplanar, and under the interpolation the signed volume
  ``V(s) = det[w - u, c - u, d - u]`` is a cubic in ``s``.  Its Bernstein
  coefficients on the interval bound it: when they share one strict sign, no
  coplanar moment exists; otherwise the real roots in ``[0, 1]`` are found
  (``numpy.roots``) and at each the side test says whether the faces are
  folded shut (``|theta| < pi/2``: a contact, "hinge folds through") or lie
  flat (``theta = pi``: the hinge passing through flat, no contact).  Near
  roots (complex pairs with a small imaginary part) count when the faces come
  within ``contact_tol`` there.  A hinge coplanar throughout (``V`` == 0, a
  flat sheet moving in its plane) is decided at the positions.

Libraries measured (2-core x86_64 VM, Python 3.11, Miura-ori positions)
-----------------------------------------------------------------------
- python-fcl 0.7 (FCL): one collision object per triangle in a
  ``DynamicAABBTreeCollisionManager``: 0.05 s to build and 0.17 s to
  self-collide 5,000 triangles (2,500 faces), several times faster than this
  module's static test (about 1 s per position on the shared machine, see
  ``benchmarks/collisions.py``); but it reports every pair sharing an edge or
  a vertex as colliding, with distance 0 whether the faces lie flat side by
  side or are folded onto each other, so the contacts that matter here
  (hinges folding shut or through) would need this module's own predicates
  anyway, and its continuous collision (``continuousCollide``) moves rigid
  objects, not the vertices of a deforming mesh.  13 MB installed, a compiled
  dependency for ``pip install .``.
- trimesh 5.2: its collision manager is FCL's; it has no triangle-triangle
  self-intersection of one mesh.
- So the predicates are written here in numpy (closest points after Ericson,
  *Real-Time Collision Detection*, 2005, sections 5.1.5 and 5.1.9),
  vectorised over pairs, with no extra dependency: ``pip install .`` suffices.
  Timings: ``benchmarks/collisions.py``.

Cost (loop6, issue 12)
----------------------
On the Table 1 rows the check is many numpy calls on small arrays (8-300 pairs
per call): the predicates test a triangle's three vertices / edges, and the
nine edge pairs, in one broadcast call each; the rounding bound of an
orientation is computed only where the rounded signs say "crossing" (the
entries the exact confirmation re-checks); and the exact gaps and lower bounds
at a piece's end are reused at the next piece's start where the pair's six
vertices are bitwise the same (now :class:`_Carry`).  Every number of the report
is as before (tests/test_collisions_speed.py runs the previous module,
tests/collisions_reference.py, beside this one).  Measured on the captured
final sequences of the rows' certified loops (CPU, best of 2, load ~6):
0.21-0.30 -> 0.07-0.11 s (flex rows 17a / 22 / 5/23l, N = 20; table1 17a,
N = 11), 0.39-0.42 -> 0.19 s (17c, 18c: 169 vertices, N = 4), 3.79 -> 1.31 s
(16d's T-net: 92 pieces).  FCL's broad phase alone (0.05 s for 5,000
triangles, above) would be a third to half of the whole check at these sizes,
and its narrow phase cannot replace the predicates: not used.

loop7: the closest approach is settled exactly only at the positions (the only
ends whose summary is reported; a piece's inner end needs exact gaps only where
the bisection uses them); the cheap lower bounds gained the separation along the
line of the two centroids (on 16d it decides 97 % of the pairs the balls and
planes left to the exact distance: 141k -> 3.6k exact pair gaps) and are
computed at a piece's ends from per-triangle frames (centroid, radius, plane once
per configuration).  A sharper valid lower bound changes no decision: a pair is
evaluated exactly wherever its bound does not decide, and its exact gap (at least
the bound) would decide the same way.  Reports equal to the previous module's
(tests/test_collisions_speed.py); 16d's check 1.31 -> 0.61 s, 17c / 18c
0.19-0.21 -> 0.13-0.16 s, the small rows 0-25 % less (CPU, best of 3, load 8).

coll9: the pieces are checked in groups of consecutive ones (:func:`_checked_pieces`: the first piece
alone -- a fitted net that meets itself at position 0 costs one piece -- then up to ``_GROUP_PAIRS``
candidate pairs at once), every stage one numpy call for the group (:func:`_group`: the pairs of all its
pieces concatenated, each pair with its piece ``p``), not one per piece.  Each piece keeps its own
numbers: the formulas are elementwise; the bisection's pruning and offers, the settling chunks and the
first contact are per piece (:class:`_Best`, :func:`_settle`), the hinges' cubics per piece
(:func:`_hinge_firsts`); pieces after a group's first contact are computed but not reported.  Pairs the
Lipschitz test leaves undecided are first tried against a separation along one fixed axis over the whole
piece (:func:`_axis_separation`: concave in ``s``, so its least value is at an end; tried where both
ends' lower bounds exceed ``2 contact_tol``); one proved above
``2 contact_tol`` leaves the bisection, which could only have offered it as a contact below ``1.5
contact_tol`` (a tiny interval needs ``a + b <= 3 tol`` of exact end gaps).  Reports equal to main
fd58708's (tests/test_collisions_groups.py, the old module beside the new on 16 captured final sequences
and hand-made contacts and near misses).  Measured (benchmarks/collisions.py, CPU best of 3, load 4.6):
table1 17a 0.072 -> 0.023 s, the flex rows 0.049-0.066 -> 0.018-0.038, 17c 0.151 -> 0.110, 18c 0.116 ->
0.103; 16b, 23r and Miura-ori 20 x 20 within 5 % of before (their pieces hold 1,000s of pairs, one or two
per group: per-pair arithmetic, not calls).

coll11: the broad phase tests only the two axes its sweep leaves open (4x less CPU for it); reductions over
axes of length 2-9 (norms, minima and maxima of a triangle's three terms or a pair's nine, centroids) are
chains of ufuncs (numpy's reduction over so short an axis costs 3-7x the chain; the same values); and the
bisection drops the intervals after an event already known in the piece, and all of the pieces after a
piece with one (:func:`_stops`).  Reports equal to main bbcd02e's bit for bit (tests/test_collisions_coll11.py:
the 15 sequences table1 --class-only and flex_table1 hand to the check, made contacts, near misses, hinges,
thin faces).  Tried and left out: exact end gaps replaced by anchor bounds (a pair's latest exact gap less
its vertices' relative displacement since): 23r's exact end gaps 35,079 -> 19,049, but the bounds' own
calls ate the saving (notes/coll11.md).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from fractions import Fraction
from functools import partial
from typing import Optional

import numpy as np

from .errors import AlgebraInputError
from .submeshes import check_mesh_sequence
from .tolerances import BROAD_STEP, CONTACT_TOL, FLAT_CUBIC, PARAM_SNAP, ROOT_IMAG

__all__ = ["CollisionOptions", "CollisionReport", "check_collisions", "triangle_distance",
           "CONTACT_TOL"]

_ORIENT_ROUNDING = 16.0  # orient3d's rounding error bound in units of eps |b-a||c-a||d-a| (_orient_error)
_PARALLEL = 1e-14     # relative |d1 x d2|^2 below which two segments count as parallel
_PAIR_CHUNK = 2_000_000   # broad-phase candidate pairs handled at once (memory)
_SETTLE_CHUNK = 512       # pairs evaluated at once (first chunk) while settling the closest approach
_SWEEP_ROUNDING = 64.0    # rounding margin of _axis_separation, in units of eps x the largest coordinate
_GROUP_PAIRS = 4096       # candidate pairs of consecutive pieces checked together (at most; _checked_pieces)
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
    (x mean edge length, hinges excluded), with its position and faces, over
    the pairs the broad phase keeps (boxes padded by the contact tolerance):
    ``exact`` says whether that is the smallest over all pairs (it is when it
    is at most ``reach``, ~2 x contact_tol less the coordinates' rounding: every
    pair that close is kept), and ``at_least`` is a proved lower bound over all
    pairs, ``min(gap, reach)``;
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
    """``np.linalg.norm(x, axis=-1)`` of a real (..., 3) array, as numpy computes it (``sqrt(add.reduce(x * x))``,
    whose three terms numpy adds in order: the same bits) without its argument handling (10,000s of calls on
    small arrays), and the sum written out (coll11: a reduction over an axis of length 3 costs 3x the two adds)."""
    y = x * x
    return np.sqrt(y[..., 0] + y[..., 1] + y[..., 2])


def _min_last(x):
    """``x.min(-1)`` over a short last axis as a chain of ``np.minimum`` (coll11: numpy's reduction over an axis
    of length 2-9 costs 5-7x the chain).  The same values: a minimum is exact and a NaN propagates either way;
    only where the terms hold both signs of zero may the chain return the other one (distances are never -0.0;
    a lower bound of 0 is never used as a value -- it is <= contact_tol, so the exact gap is evaluated there --
    and compares equal)."""
    out = np.minimum(x[..., 0], x[..., 1])
    for k in range(2, x.shape[-1]):
        np.minimum(out, x[..., k], out=out)
    return out


def _max_last(x):
    """``x.max(-1)`` over a short last axis as a chain of ``np.maximum`` (as :func:`_min_last`)."""
    out = np.maximum(x[..., 0], x[..., 1])
    for k in range(2, x.shape[-1]):
        np.maximum(out, x[..., k], out=out)
    return out


def _centroid(X):
    """``X.mean(-2)`` of points X (..., k, 3) as numpy computes it (the k rows added in order, divided by k:
    the same bits), without the reduction's cost over a short axis."""
    c = X[..., 0, :] + X[..., 1, :]
    for k in range(2, X.shape[-2]):
        c = c + X[..., k, :]
    return c / X.shape[-2]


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
    side = _dot(_cross(E, W), n[..., None, :]) >= 0
    inside = side[..., 0] & side[..., 1] & side[..., 2]
    nn = _norm(n)
    plane = np.abs(_dot(W[..., 0, :], n)) / np.maximum(nn, _TINY)
    t = np.clip(_dot(W, E) / np.maximum(_dot(E, E), _TINY), 0.0, 1.0)
    edges = _min_last(_norm(p[..., None, :] - (V0 + t[..., None] * E)))
    return np.where(inside & (nn > 0), plane, edges)


def _segment_segment(p1, q1, p2, q2):
    """Distance between segments p1q1 and p2q2 (Ericson 5.1.9), vectorised."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    den = a * e - b * b
    tiny = _TINY
    # the divisor is at least the parallel threshold: where the quotient is used (den above it) it is den's
    # (the same bits); elsewhere a near-zero den of long edges (a mesh scaled by 1e6) no longer overflows
    parallel = _PARALLEL * a * e
    s = np.where(den > parallel, np.clip((b * f - c * e) / np.maximum(den, np.maximum(parallel, tiny)), 0.0, 1.0),
                 0.0)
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
    d = _min_last(_point_triangle(np.stack([p, q], -2), a1, b1, c1))
    d = np.minimum(d, _min_last(_segment_segment(p[..., None, :], q[..., None, :], np.stack([a, b, c], -2),
                                                 np.stack([b, c, a], -2))))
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
    d = _min_last(_point_triangle(X, ya, yb, yc))
    d = np.minimum(d[0], d[1])
    h = _crosses(X, X[..., [1, 2, 0], :], ya, yb, yc)
    hit = (h[0, ..., 0] | h[0, ..., 1] | h[0, ..., 2]) | (h[1, ..., 0] | h[1, ..., 1] | h[1, ..., 2])
    ss = _segment_segment(A[..., :, None, :], A[..., [1, 2, 0], None, :], B[..., None, :, :], B[..., None, [1, 2, 0], :])
    d = np.minimum(d, _min_last(ss.reshape(ss.shape[:-2] + (9,))))
    return np.where(hit, 0.0, d)


def _vertex_gap(A, B):
    """Triangles A, B (M, 3, 3) sharing vertex 0: distance of each one's
    opposite edge to the other triangle (0 iff they meet beyond vertex 0)."""
    X, Y = np.stack([A, B]), np.stack([B, A])          # both directions in one call
    g = _segment_triangle(X[:, :, 1], X[:, :, 2], Y[:, :, 0], Y[:, :, 1], Y[:, :, 2])
    return np.minimum(g[0], g[1])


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
    p: Optional[np.ndarray] = None   # (M,) the piece of each pair in a group of pieces (:func:`_group`)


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
    """Index pairs (p < q) of axis-aligned boxes that overlap (closed).

    Sort and sweep along the longest axis: the candidates ``(p, q)`` of sorted ranks ``p < q`` with
    ``lo_q <= hi_p`` overlap along that axis already (``lo_p <= lo_q <= hi_p``, and ``lo <= hi``), so only
    the two other axes are tested (coll11: on the sorted rows of one axis at a time, the second on the
    first's survivors; the same pairs in the same order as testing all three axes of ``lo[i]``, ``hi[j]``)."""
    ax = int(np.argmax(hi.max(0) - lo.min(0)))
    order = np.argsort(lo[:, ax], kind="stable")
    los = lo[order, ax]
    end = np.searchsorted(los, hi[order, ax], side="right")
    count = np.maximum(end - np.arange(order.size) - 1, 0)
    others = [a for a in range(3) if a != ax]
    lo_s = [np.ascontiguousarray(lo[order, a]) for a in others]
    hi_s = [np.ascontiguousarray(hi[order, a]) for a in others]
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
        for ls, hs in zip(lo_s, hi_s):
            ok = (ls[p] <= hs[q]) & (ls[q] <= hs[p])
            p, q = p[ok], q[ok]
        out_i.append(order[p])
        out_j.append(order[q])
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


def _at(Xs, pairs, v):
    """``Xs[p, v]`` of each pair's piece ``p`` (``v``: (M, k) vertex or triangle indices, or (M,)): the rows
    of a group's per-piece arrays; a one-piece group indexes its only piece directly (the same values)."""
    if Xs.shape[0] == 1:
        return Xs[0][v]
    return Xs[pairs.p[:, None] if v.ndim == 2 else pairs.p, v]


def _interp(pairs, X0s, X1s, s):
    """The two triangles of each pair at parameters ``s`` (M,) of its piece: ``(1 - s) X0 + s X1`` of the
    piece's configurations ``X0s[p]``, ``X1s[p]`` (``(G, nV, 3)``, ``p = pairs.p``), elementwise the
    formula of the single-piece check (the same bits)."""
    s = np.asarray(s, dtype=np.float64)[:, None, None]
    A = (1 - s) * _at(X0s, pairs, pairs.vi) + s * _at(X1s, pairs, pairs.vi)
    B = (1 - s) * _at(X0s, pairs, pairs.vj) + s * _at(X1s, pairs, pairs.vj)
    return A, B


def _gaps(pairs, X0s, X1s, s, shared):
    """Gaps of ``pairs`` at parameters ``s`` (M,) of their pieces (:func:`_interp`)."""
    A, B = _interp(pairs, X0s, X1s, s)
    return triangle_distance(A, B) if not shared else _vertex_gap(A, B)


def _ball(X):
    c = _centroid(X)
    return c, _max_last(_norm(X - c[..., None, :]))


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
    axis = (_min_last(np.einsum("...ki,...i->...k", Y, u)) - _max_last(np.einsum("...ki,...i->...k", X, u)))
    return np.maximum(d - rx - ry, axis)


def _plane_gap(X, T):
    """Lower bound of the distance of point sets X (..., k, 3) to triangles T
    (..., 3, 3): when all of X lies on one side of T's plane, its nearest
    distance to that plane; else 0."""
    n = _cross(T[..., 1, :] - T[..., 0, :], T[..., 2, :] - T[..., 0, :])
    n = n / np.maximum(_norm(n)[..., None], _TINY)
    d = np.einsum("...ki,...i->...k", X - T[..., :1, :], n)
    lo, hi = _min_last(d), _max_last(d)
    return np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))


def _lower_gaps(pairs, X0s, X1s, s, shared):
    """Cheap lower bounds of :func:`_gaps` (centroid balls, the centroid axis, and one
    triangle on one side of the other's plane).  Only their values change with a sharper
    bound, never a decision: a pair is evaluated exactly wherever its bound does not
    decide, and an exact gap would decide the same way (it is at least the bound)."""
    A, B = _interp(pairs, X0s, X1s, s)
    if not shared:
        lb = _ball_gap(A, B)
        pg = _plane_gap(np.stack([B, A]), np.stack([A, B]))
        return np.maximum(lb, np.maximum(pg[0], pg[1]))
    X, Y = np.stack([A[:, 1:], B[:, 1:]]), np.stack([B, A])     # both directions in one call
    lb = np.maximum(_ball_gap(X, Y), _plane_gap(X, Y))
    return np.minimum(lb[0], lb[1])


def _triangle_frames(Xs, T):
    """Per configuration of ``Xs`` (G, nV, 3) and triangle of ``T``: centroid (G, nT, 3), centroid-ball
    radius (G, nT), unit normal (G, nT, 3) and plane offset ``<n, v0>`` (G, nT): what
    :func:`_end_lower_gaps` needs of each triangle, computed once per configuration instead of once per pair."""
    P = Xs[:, T]
    c = _centroid(P)
    r = _max_last(_norm(P - c[..., None, :]))
    nrm = _cross(P[..., 1, :] - P[..., 0, :], P[..., 2, :] - P[..., 0, :])
    nrm = nrm / np.maximum(_norm(nrm), _TINY)[..., None]
    return c, r, nrm, _dot(nrm, P[..., 0, :])


def _hull_gap(P, cp, rp, Q, cq, rq):
    """The ball and centroid-axis bounds of :func:`_ball_gap` for point sets P (M, k, 3), Q (M, l, 3)
    with their centroids and ball radii given."""
    u = cq - cp
    d = _norm(u)
    u = u / np.maximum(d, _TINY)[:, None]
    axis = _min_last(np.einsum("mki,mi->mk", Q, u)) - _max_last(np.einsum("mki,mi->mk", P, u))
    return np.maximum(d - rp - rq, axis)


def _side_gap(P, nrm, off):
    """:func:`_plane_gap` of point sets P (M, k, 3) against planes ``<n, x> = off`` (unit n)."""
    d = np.einsum("mki,mi->mk", P, nrm) - off[:, None]
    lo, hi = _min_last(d), _max_last(d)
    return np.where(lo > 0, lo, np.where(hi < 0, -hi, 0.0))


def _end_lower_gaps(pairs, Xs, shared, frames):
    """:func:`_lower_gaps` at the configurations ``Xs[p]`` (pieces' ends) from the triangles' frames
    (:func:`_triangle_frames`): the same three bounds (balls, centroid axis, planes), each triangle's
    centroid, radius and plane computed once (they differ from the per-pair values only in rounding;
    any valid lower bound leaves the decisions as they were, see :func:`_lower_gaps`)."""
    i, j = pairs.i, pairs.j
    A, B = _at(Xs, pairs, pairs.vi), _at(Xs, pairs, pairs.vj)
    if not shared:
        ci, ri, ni, oi = (_at(f, pairs, i) for f in frames)
        cj, rj, nj, oj = (_at(f, pairs, j) for f in frames)
        return np.maximum(np.maximum(_hull_gap(A, ci, ri, B, cj, rj), _side_gap(B, ni, oi)), _side_gap(A, nj, oj))
    out = None
    for E, t, Tt in ((A[:, 1:], j, B), (B[:, 1:], i, A)):      # each one's opposite edge to the other
        ce = _centroid(E)
        re = _max_last(_norm(E - ce[:, None, :]))
        ct, rt, nt, ot = (_at(f, pairs, t) for f in frames)
        g = np.maximum(_hull_gap(E, ce, re, Tt, ct, rt), _side_gap(E, nt, ot))
        out = g if out is None else np.minimum(out, g)
    return out


def _axis_separation(P0, P1, Q0, Q1):
    """A lower bound of the distance between the convex hulls of point sets P (M, k, 3) and Q (M, l, 3)
    over a whole piece of the motion, every point moving linearly from ``P0`` to ``P1`` (``Q0`` to ``Q1``):
    their separation along one fixed unit axis ``u`` (from P's centroid to Q's, at the piece's middle).
    ``min_q <q(s), u> - max_p <p(s), u>`` is a minimum of functions linear in ``s`` minus a maximum of such,
    concave in ``s``, so its least value over ``[0, 1]`` is at an end; projecting onto a line does not
    increase distances, so it bounds the distance at every ``s`` of the piece."""
    u = (_centroid(Q0) + _centroid(Q1)) - (_centroid(P0) + _centroid(P1))
    u = u / np.maximum(_norm(u), _TINY)[:, None]
    sep = [_min_last(np.einsum("mki,mi->mk", Q, u)) - _max_last(np.einsum("mki,mi->mk", P, u))
           for P, Q in ((P0, Q0), (P1, Q1))]
    return np.minimum(sep[0], sep[1])


def _swept_apart(pairs, X0s, X1s, shared, threshold):
    """Pairs proved farther apart than ``threshold`` over their whole piece (:func:`_axis_separation`; for a
    pair sharing a vertex, each one's opposite edge against the other triangle, as :func:`_vertex_gap`)."""
    A0, A1, B0, B1 = (_at(X, pairs, v) for v in (pairs.vi, pairs.vj) for X in (X0s, X1s))
    if not shared:
        return _axis_separation(A0, A1, B0, B1) > threshold
    return ((_axis_separation(A0[:, 1:], A1[:, 1:], B0, B1) > threshold)
            & (_axis_separation(B0[:, 1:], B1[:, 1:], A0, A1) > threshold))


def _refined_gaps(pairs, X0s, X1s, s, shared, need, lb=None):
    """Gaps at ``s``: exact where ``need(lower_bound)`` holds, else the lower bound
    (``lb``: the lower bounds at ``s`` when already computed)."""
    if lb is None:
        lb = _lower_gaps(pairs, X0s, X1s, s, shared)
    m = need(lb)
    out = lb.copy()
    if m.any():
        idx = np.flatnonzero(m)
        out[idx] = _gaps(_subset(pairs, idx), X0s, X1s, np.asarray(s)[idx], shared)
    return out


def _settle(pairs, exact, out, m, pieces):
    """Make the minimum of ``out`` exact in each piece of ``pieces`` (bool per piece): its other pairs
    (``~m``: still lower bounds) evaluated in the order of their lower bounds, in chunks doubling in
    size from ``_SETTLE_CHUNK``, until none can beat the piece's best (``exact(idx)``: the exact gaps).
    Every piece goes through the chunks it would alone (the same evaluated pairs); all pieces' chunks
    of a round in one call."""
    p = pairs.p
    best = np.full(pieces.size, np.inf)
    np.minimum.at(best, p[m], out[m])
    rest = np.flatnonzero(~m & pieces[p])
    if not rest.size:
        return out
    # the pairs come piece after piece (_concat): each piece's own, by lower bound (stable: by index)
    cut = np.searchsorted(p[rest], np.arange(pieces.size + 1))
    order = [rest[a:b][np.argsort(out[rest[a:b]], kind="stable")] for a, b in zip(cut[:-1], cut[1:])]
    active = [q for q in range(pieces.size) if order[q].size]
    k, size = 0, _SETTLE_CHUNK
    while active:
        chunks = [c[out[c] < best[q]] for q, c in ((q, order[q][k:k + size]) for q in active)]
        active = [q for q, c in zip(active, chunks) if c.size]      # a piece with nothing to evaluate is settled
        if not active:
            break
        chunk = np.concatenate([c for c in chunks if c.size])
        out[chunk] = exact(chunk)
        np.minimum.at(best, p[chunk], out[chunk])
        k, size = k + size, 2 * size
        active = [q for q in active if order[q].size > k]            # pieces whose pairs are all seen are settled
    return out


def _subset(pairs, m):
    return _Pairs(pairs.i[m], pairs.j[m], pairs.vi[m], pairs.vj[m], pairs.p[m])


# ----------------------------------------------------------------------------- along the motion


def _lipschitz(pairs, Ds):
    """Bound on |d gap / ds| of each pair: the largest relative displacement
    ``|D_a - D_b|`` of a vertex a of one triangle and b of the other (a point
    of each at fixed barycentric coordinates has relative velocity
    ``sum_ab alpha_a beta_b (D_a - D_b)``); ``Ds[p]`` the displacement of the pair's piece."""
    n = _norm(_at(Ds, pairs, pairs.vi)[:, :, None] - _at(Ds, pairs, pairs.vj)[:, None, :])
    return _max_last(n.reshape(n.shape[0], 9))


class _Best:
    """The earliest contact ``(s, m, gap)`` found so far in each piece of a group (``m`` the pair's
    index within its piece's class, -1: none): an offer replaces it only at a strictly smaller ``s``;
    among one offer's entries of a piece the smallest ``s``, then the smallest ``m``, competes."""

    def __init__(self, n_pieces, p, off):
        self.s = np.full(n_pieces, np.inf)
        self.m = np.full(n_pieces, -1)
        self.g = np.full(n_pieces, np.nan)
        self.p, self.off = p, off

    def offer(self, s, idx, g):
        if not s.size:
            return
        p = self.p[idx]
        order = np.lexsort((idx, s, p))
        ps = p[order]
        k = order[np.flatnonzero(np.r_[True, ps[1:] != ps[:-1]])]     # each piece's earliest entry
        pk = p[k]
        better = s[k] < self.s[pk]
        k, pk = k[better], pk[better]
        self.s[pk], self.m[pk], self.g[pk] = s[k], idx[k] - self.off[pk], g[k]


def _first_contacts(pairs, shared, X0s, X1s, g0, g1, L, tol, best, apart, stop=None):
    """Per piece the earliest ``(s, m, gap)`` in ``[0, 1]`` where pair ``m`` comes within
    ``tol`` along the interpolated motion, by the Lipschitz bisection of the
    module docstring, into ``best`` (:class:`_Best`; ``m = -1``: every pair proved apart).  ``g0``,
    ``g1`` may be lower bounds where they exceed ``tol``; midpoints are evaluated exactly only where
    the cheap bounds of :func:`_lower_gaps` do not decide.  All pieces of a group in one loop: each
    piece's intervals are those of its own bisection (the tests are elementwise, the pruning by its
    own best), so every piece's answer is the one it would get alone.

    ``stop`` (coll11, per piece, :func:`_stops`): intervals starting after it are dropped -- an event of the
    piece known already (a hinge's, the other class's) comes first; the piece's answer is the same wherever it
    is at most ``stop``, and loses to that event otherwise."""
    p = pairs.p
    h = g0 <= tol
    best.offer(np.zeros(int(h.sum())), np.flatnonzero(h), g0[h])
    live = best.m < 0                          # a piece with a contact at its start is done
    h = (g1 <= tol) & live[p]
    best.offer(np.ones(int(h.sum())), np.flatnonzero(h), g1[h])
    idx = np.flatnonzero(live[p] & ~apart)
    s0, s1, a, b = np.zeros(idx.size), np.ones(idx.size), g0[idx], g1[idx]
    while idx.size:
        w = s1 - s0
        keep = (a + b - L[idx] * w <= 2 * tol) & (s0 < best.s[p[idx]])
        if stop is not None:
            keep &= s0 <= stop[p[idx]]
        idx, s0, s1, a, b, w = idx[keep], s0[keep], s1[keep], a[keep], b[keep], w[keep]
        tiny = L[idx] * w <= tol
        best.offer(s0[tiny], idx[tiny], np.minimum(a, b)[tiny])
        idx, s0, s1, a, b = idx[~tiny], s0[~tiny], s1[~tiny], a[~tiny], b[~tiny]
        if not idx.size:
            break
        mid = 0.5 * (s0 + s1)
        half = L[idx] * (s1 - s0) / 2
        gm = _refined_gaps(_subset(pairs, idx), X0s, X1s, mid, shared,
                           lambda lb: (lb <= tol) | (a + lb - half <= 2 * tol) | (lb + b - half <= 2 * tol))
        h = gm <= tol
        best.offer(mid[h], idx[h], gm[h])
        idx = np.concatenate([idx, idx])
        s0, s1 = np.concatenate([s0, mid]), np.concatenate([mid, s1])
        a, b = np.concatenate([a, gm]), np.concatenate([gm, b])


# Bernstein coefficients on [0, 1] of the cubic through its values at s = 0, 1/3, 2/3, 1
_VALUES_TO_BERNSTEIN = np.array([[1.0, 0.0, 0.0, 0.0], [-5 / 6, 3.0, -3 / 2, 1 / 3],
                                 [1 / 3, -3 / 2, 3.0, -5 / 6], [0.0, 0.0, 0.0, 1.0]])
# power coefficients a0..a3 of the cubic from the same values
_VALUES_TO_POWER = np.linalg.inv(np.vander(np.array([0.0, 1 / 3, 2 / 3, 1.0]), 4, increasing=True))

def _hinge_volume(X0s, X1s, U, W, C, D, s):
    """Signed volumes det[w - u, c - u, d - u] at parameters s (k,) of the pieces ``X0s[p]`` -> ``X1s[p]``
    (``(G, nV, 3)``): (k, G, nH)."""
    s = np.asarray(s, dtype=np.float64)[:, None, None, None]
    P = [(1 - s) * X0s[:, v][None] + s * X1s[:, v][None] for v in (U, W, C, D)]
    return _orient(P[0], P[1], P[2], P[3])


def _hinge_firsts(hinge, X0s, X1s, tol, scale):
    """Hinges along each piece ``X0s[p]`` -> ``X1s[p]`` of a group (module docstring): per piece
    ``(event or None, cubics solved)`` with event ``(s, m, gap, through)``; ``through``: a coplanar
    moment with the faces on one side (they fold shut or through), else folded shut within ``tol`` at
    an end of the piece.  The angles at the ends and the volumes of all pieces in one call each
    (elementwise); each piece's cubic from its own (4, nH) values, as the one-piece check computed it."""
    hi, hj, U, W, C, D = hinge
    G = X0s.shape[0]
    if U.size == 0:
        return [(None, 0)] * G
    ends = []
    for s in (0.0, 1.0):
        X = X0s + s * (X1s - X0s)
        th, hh = _hinge_angle(X[:, U], X[:, W], X[:, C], X[:, D])
        ends.append((s, th, hh, np.abs(th) * hh <= tol))
    vals = _hinge_volume(X0s, X1s, U, W, C, D, [0.0, 1 / 3, 2 / 3, 1.0])     # (4, G, nH)
    return [_hinge_piece(hinge, X0s[q], X1s[q], [(s, th[q], hh[q], c[q]) for s, th, hh, c in ends],
                         np.ascontiguousarray(vals[:, q]), tol, scale) for q in range(G)]


def _hinge_first(hinge, X0, X1, tol, scale):
    """:func:`_hinge_firsts` of the one piece ``X0`` -> ``X1``: ``(event or None, cubics solved)``."""
    return _hinge_firsts(hinge, X0[None], X1[None], tol, scale)[0]


def _hinge_piece(hinge, X0, X1, ends, vals, tol, scale):
    """:func:`_hinge_firsts` of one piece from its hinge angles at the ends and volumes ``vals`` (4, nH)."""
    hi, hj, U, W, C, D = hinge
    events = []
    for s, th, hh, close in ends:
        m = np.flatnonzero(close)
        events += [(s, int(k), float(np.abs(th[k]) * hh[k]), False) for k in m[:1]]
    bern = _VALUES_TO_BERNSTEIN @ vals
    flat = np.abs(bern).max(0) <= FLAT_CUBIC * scale ** 3
    cand = np.flatnonzero(~flat & ~((bern > 0).all(0) | (bern < 0).all(0)))
    if cand.size:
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


def _broad(X0, X1, T, tface, tol):
    """Broad phase of one piece: the candidate pairs of boxes swept over it, split into classes
    (:func:`_classify`)."""
    lo = np.minimum(X0[T].min(1), X1[T].min(1)) - tol
    hi = np.maximum(X0[T].max(1), X1[T].max(1)) + tol
    i, j = _box_pairs(lo, hi)
    return _classify(i, j, T, tface)


def _concat(parts):
    """One :class:`_Pairs` of the pieces' pairs, piece after piece (``p``: the piece), and each
    piece's first index (``off``, with the total at the end)."""
    sizes = [x.i.size for x in parts]
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    cat = _Pairs(*(np.concatenate([getattr(x, f) for x in parts]) for f in ("i", "j", "vi", "vj")),
                 np.repeat(np.arange(len(parts)), sizes))
    return cat, off


def _end_gaps(exact, lb, undecided, tol, settle):
    """Gaps at the pieces' end (s = 0 or 1) and the mask of the exact ones: exact (``exact(idx)``) where
    the lower bound ``lb`` is within ``tol`` or does not prove the piece apart (``undecided``), else the
    bound; the minimum made exact in the pieces whose end is a position of the sequence (``settle``,
    :func:`_settle`)."""
    m = (lb <= tol) | undecided
    out = lb.copy()
    done = np.zeros(lb.size, dtype=bool)

    def evaluate(idx):
        done[idx] = True
        return exact(idx)

    if m.any():
        idx = np.flatnonzero(m)
        out[idx] = evaluate(idx)
    if settle.any():
        out = _settle(exact.pairs, evaluate, out, m, settle)
    return out, done


class _Exact:
    """``exact(idx)``: the exact gaps of ``pairs[idx]`` at the end ``s`` of their pieces; where a value at
    bitwise the same six vertex coordinates is known (``known``: a :class:`_Carry` lookup, the previous
    piece's end being this piece's start), it is taken instead of computed again (the very number)."""

    def __init__(self, pairs, X0s, X1s, s, shared, known=None):
        self.pairs, self.X0s, self.X1s, self.s, self.shared, self.known = pairs, X0s, X1s, float(s), shared, known

    def __call__(self, idx):
        out = np.empty(idx.size)
        have = np.zeros(idx.size, dtype=bool)
        if self.known is not None:
            out, have = self.known(idx)
        new = np.flatnonzero(~have)
        if new.size:
            out[new] = _gaps(_subset(self.pairs, idx[new]), self.X0s, self.X1s, np.full(new.size, self.s),
                             self.shared)
        return out


class _Carry:
    """Values at the pieces' ends (s = 1) of one class, looked up at the next pieces' starts (s = 0): the end
    of piece q is the start of piece q + 1 (bitwise inside an interval; across positions
    ``P_k + 1 (P_{k+1} - P_k)`` and ``P_{k+1}`` may differ in the last bit, so a pair's value is taken only
    when its six vertices have bitwise the same coordinates in both: then it is the very number the start
    would compute).  Entries are keyed ``(q + 1) nT^2 + i nT + j`` (``q = -1``: the last piece of the previous
    group, ``prev``)."""

    def __init__(self, nT, prev_X, prev, X0s, X1s):
        self.nT2 = np.int64(nT) * nT
        self.nT = nT
        G = X0s.shape[0]
        src = np.concatenate([prev_X[None] if prev_X is not None else np.full((1,) + X0s.shape[1:], np.nan),
                              X1s[:-1]])
        self.same = np.all(src == X0s, axis=-1)                     # (G, nV): vertices equal to the source's
        self.tables = {} if prev is None else {k: v for k, v in prev.items()}
        self.G = G

    def key(self, pairs, idx, shift):
        return (pairs.p[idx].astype(np.int64) + shift) * self.nT2 + pairs.i[idx].astype(np.int64) * self.nT \
            + pairs.j[idx]

    def add(self, name, pairs, idx, vals):
        k = self.key(pairs, idx, 1)
        old = self.tables.get(name)
        if old is not None:
            k, vals = np.concatenate([old[0], k]), np.concatenate([old[1], vals])
        o = np.argsort(k, kind="stable")
        self.tables[name] = (k[o], vals[o])

    def lookup(self, name, pairs, idx):
        out, known = np.empty(idx.size), np.zeros(idx.size, dtype=bool)
        tab = self.tables.get(name)
        if tab is None or not tab[0].size or not idx.size:
            return out, known
        keys = self.key(pairs, idx, 0)
        tk, tv = tab
        at = np.minimum(np.searchsorted(tk, keys), tk.size - 1)
        p = pairs.p[idx][:, None]
        known = (tk[at] == keys) & self.same[p, pairs.vi[idx]].all(1) & self.same[p, pairs.vj[idx]].all(1)
        out[known] = tv[at[known]]
        return out, known

    def last(self, pairs):
        """The entries of the group's last piece, re-keyed for the next group's first piece."""
        out = {}
        for name, (k, v) in self.tables.items():
            m = k // self.nT2 == self.G
            out[name] = (k[m] - self.G * self.nT2, v[m])
        return out


def _moving_ends(cls, shared, X0s, X1s, frames, L, tol, margin, carry, nT, at):
    """The gaps of one class at both ends of the pieces of a moving group: ``(g0, g1, apart, carry out)``.
    Lower bounds at both ends (those at the start taken from ``carry`` -- the previous group's last end --
    or from the previous piece's end where the six vertices are bitwise the same, :class:`_Carry`); pairs the
    bounds and the Lipschitz constant ``L`` leave undecided, unless one fixed axis keeps them apart over the
    whole piece (``apart``, :func:`_swept_apart`), and pairs within ``tol`` evaluated exactly; the closest
    approach settled at the ends that are positions (``at``: per piece, for s = 0 and s = 1)."""
    cy = _Carry(nT, None if carry is None else carry[0], None if carry is None else carry[1], X0s, X1s)
    lb1 = _end_lower_gaps(cls, X1s, shared, frames[1])
    everyone = np.arange(cls.i.size)
    lb0, known = cy.lookup("lower", cls, everyone)
    rest = np.flatnonzero(~known)
    if rest.size:
        lb0[rest] = _end_lower_gaps(_subset(cls, rest), X0s, shared, frames[0])
    undecided = lb0 + lb1 - L <= 2 * tol
    apart = np.zeros(cls.i.size, dtype=bool)
    # a contact needs a gap <= 1.5 tol somewhere in the piece: pairs proved above that leave the test (tried only
    # where both ends' bounds exceed 2 tol: elsewhere it decided next to nothing on the captured rows)
    u = np.flatnonzero(undecided & (np.minimum(lb0, lb1) > 2 * tol))
    if u.size:
        apart[u] = _swept_apart(_subset(cls, u), X0s, X1s, shared, 2 * tol + margin)
    undecided &= ~apart
    g1, done1 = _end_gaps(_Exact(cls, X0s, X1s, 1.0, shared), lb1, undecided, tol, at[1])
    cy.add("lower", cls, everyone, lb1)
    cy.add("exact", cls, np.flatnonzero(done1), g1[done1])
    g0, _ = _end_gaps(_Exact(cls, X0s, X1s, 0.0, shared, partial(cy.lookup, "exact", cls)), lb0, undecided, tol,
                      at[0])
    return g0, g1, apart, cy.last(cls)


def _group(items, T, tface, hinge, tol, scale, carry=None):
    """Earliest contact and the static summaries of each piece of a group (consecutive pieces, all moving
    or all static): ``items`` = ``(X0, X1, moving, snap, ends_at, (far, one, three))`` per piece (the
    piece from X0 to X1, ``snap`` the parameter from which a contact counts as at the next position,
    ``ends_at`` whether X0 / X1 are positions of the sequence).  Returns per piece ``(event or None,
    [summary at X0 or None, summary at X1 or None], (pairs tested, hinge cubics solved))`` and the carry for
    the next group (the last end and its values, :class:`_Carry`; None when static).  The pieces'
    pairs go through every stage together (one numpy call per stage for the group, not per piece);
    each piece's numbers are those of its own check (elementwise formulas, per-piece pruning, settling
    and first contacts)."""
    G = len(items)
    moving = items[0][2]
    X0s = np.stack([it[0] for it in items])
    X1s = np.stack([it[1] for it in items])
    at0 = np.array([it[4][0] for it in items])
    at1 = np.array([it[4][1] for it in items]) & moving
    fr0 = _triangle_frames(X0s, T)
    fr1 = _triangle_frames(X1s, T) if moving else fr0
    Ds = X1s - X0s
    margin = _SWEEP_ROUNDING * _EPS * max(float(np.abs(X0s).max(initial=0.0)), float(np.abs(X1s).max(initial=0.0)))
    hinges = _hinge_firsts(hinge, X0s, X1s if moving else X0s, tol, scale)
    known = np.array([0.0 if it[5][2][0].size else (h[0][0] if h[0] is not None else np.inf)
                      for it, h in zip(items, hinges)])
    snaps = np.array([it[3] for it in items], dtype=float)
    per_class, carry_out = [], []
    for c, shared in ((0, False), (1, True)):
        cls, off = _concat([it[5][c] for it in items])
        L = _lipschitz(cls, Ds)
        apart = None
        if not moving:
            lb0 = _end_lower_gaps(cls, X0s, shared, fr0)
            g0, _ = _end_gaps(_Exact(cls, X0s, X1s, 0.0, shared), lb0, lb0 + lb0 - L <= 2 * tol, tol, at0)
            g1 = g0
        else:
            g0, g1, apart, last = _moving_ends(cls, shared, X0s, X1s, (fr0, fr1), L, tol, margin,
                                               None if carry is None else (carry[0], carry[1][c]), T.shape[0],
                                               (at0, at1))
            carry_out.append(last)
        best = _Best(G, cls.p, off)
        if moving:
            _first_contacts(cls, shared, X0s, X1s, g0, g1, L, tol, best, apart, _stops(known, snaps))
            known = np.where(best.m >= 0, np.minimum(known, best.s), known)
        else:
            h = g0 <= tol
            best.offer(np.zeros(int(h.sum())), np.flatnonzero(h), g0[h])
        per_class.append((off, g0, g1, best))
    out = []
    for q, (X0, X1, _, snap, ends, (far, one, three)) in enumerate(items):
        first = _piece_first(q, far, one, three, per_class, hinges[q], hinge, snap)
        summaries = [_piece_summary(far, one, per_class, q, col, X, hinge) if flag else None
                     for X, col, flag in ((X0, 1, ends[0]), (X1, 2, moving and ends[1]))]
        out.append((first, summaries, (int(far.i.size + one.i.size + hinge[0].size), hinges[q][1])))
    return out, ((X1s[-1], carry_out) if moving else None)


def _stops(known, snaps):
    """Per piece of a group, the parameter after which a pair's contact cannot be the group's first (coll11):
    ``known`` the earliest event found so far in each piece (coincident triangles at 0, a hinge's, the first
    class's contact; inf: none).  :func:`_piece_first` takes the least parameter (one within ``snap`` of
    the next position counting as 1), so in a piece whose known event is before its snap, a contact after
    that event comes later; a piece after one with an event is never reported (the driver stops at the
    first), so all of it is dropped (-1); elsewhere nothing (inf)."""
    stop = np.where(known < snaps, known, np.inf)
    ev = np.flatnonzero(np.isfinite(known))
    if ev.size:
        stop[ev[0] + 1:] = -1.0
    return stop


def _piece_first(q, far, one, three, per_class, hinge_result, hinge, snap):
    """The first contact of piece ``q`` of a group, or None: coincident triangles, each class's earliest
    contact (:class:`_Best`), the hinges' (:func:`_hinge_firsts`)."""
    events = []
    if three[0].size:
        events.append((0.0, "faces meet", int(three[0][0]), int(three[1][0]), None, 0.0))
    for cls, (off, g0, g1, best) in zip((far, one), per_class):
        if best.m[q] >= 0:
            m = int(best.m[q])
            events.append((float(best.s[q]), "faces meet", int(cls.i[m]), int(cls.j[m]), None, float(best.g[q])))
    hev, _ = hinge_result
    if hev is not None:
        m = hev[1]
        inside = hev[3] and 0.0 < hev[0] < min(1.0, snap)    # a coplanar moment strictly between positions
        kind = "hinge folds through" if inside else "folded onto each other"
        events.append((hev[0], kind, int(hinge[0][m]), int(hinge[1][m]), (int(hinge[2][m]), int(hinge[3][m])),
                       hev[2]))
    # earliest first (a contact within the snap of the next position counts as at it); at equal parameters
    # a hinge (it names the edge) before other pairs
    events = [(1.0 if e[0] >= snap else e[0],) + tuple(e[1:]) for e in events]
    return min(events, key=lambda e: (e[0], e[4] is None, e[2], e[3])) if events else None


def _piece_summary(far, one, per_class, q, col, X, hinge):
    """:func:`_static_summary` of piece ``q`` of a group at its start (``col`` 1) or end (2)."""
    return _static_summary(far, one, [pc[col][pc[0][q]:pc[0][q + 1]] for pc in per_class], X, hinge, 1.0)


def _checked_pieces(steps, T, tface, hinge, tol, scale):
    """``(step, piece result)`` of every piece in order (:func:`_group`'s results), the pieces checked in
    groups of consecutive ones: the first group is one piece (a contact at the first position, e.g. a
    fitted net that intersects itself, costs one piece), each next group takes pieces until it holds at
    least twice the previous budget of candidate pairs (``_GROUP_PAIRS`` at most).  A generator: the
    caller stops at the first contact, and the pieces after that group are never checked."""
    budget, group, npairs, carry = 1, [], 0, None
    for n, st in enumerate(steps):
        k, sa, sb, X0, X1, moving = st
        snap = 1.0 - PARAM_SNAP / (sb - sa) if moving and sb == 1.0 else np.inf
        broad = _broad(X0, X1, T, tface, tol)
        group.append((st, (X0, X1, moving, snap, (sa == 0, sb == 1), broad)))
        npairs += broad[0].i.size + broad[1].i.size
        if npairs >= budget or n == len(steps) - 1:
            res, carry = _group([g[1] for g in group], T, tface, hinge, tol, scale, carry)
            yield from zip([g[0] for g in group], res)
            budget = _GROUP_PAIRS
            group, npairs = [], 0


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
    for (k, sa, sb, X0, X1, moving), (ev, summaries, (npairs, ncub)) in _checked_pieces(steps, T, tface, hinge,
                                                                                       tol, scale):
        n_pairs += npairs
        n_cubics += ncub
        for pos, summ in zip((k if sa == 0 else None, k + 1 if sb == 1 else None), summaries):
            if pos is None or summ is None:
                continue
            g, pair, th, hm = summ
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
    # every pair within 2 tol at a position is kept by the broad phase (boxes padded by tol on each side), less
    # the rounding of min - tol / max + tol on coordinates of this size
    reach = max(0.0, 2 * tol - 4 * np.finfo(float).eps * float(np.abs(P).max())) / scale
    closest.update(exact=bool(closest["gap"] <= reach), at_least=float(min(closest["gap"], reach)), reach=reach)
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
