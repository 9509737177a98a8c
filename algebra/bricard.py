"""Bricard-type vertex relations T1-T4 of a 3x3 submesh (Appendix A, (28)).

The 3x3 submesh
---------------
``Q[a][b]`` (a, b = 0..3) are its 16 vertices; local face ``(a, b)`` is
``(Q[a][b], Q[a][b+1], Q[a+1][b+1], Q[a+1][b])`` in the mesh's orientation,
the central face is ``(1, 1)`` with vertices ``c0, c1, c2, c3 = Q[1][1],
Q[1][2], Q[2][2], Q[2][1]``.  Its edges carry the fold angles of Appendix A::

    psi_1 = w : edge c3 -> c0     psi_2 = z : edge c0 -> c1
    psi_3 = v : edge c1 -> c2     psi_4 = u : edge c2 -> c3

(``w, z, v, u = tan(psi/2)``), each measured at the START of its edge in the
central face's orientation (for skew faces the two ends differ, see
``algebra.geometry``).  The vertex relations are ``T1(z, w)`` at ``c0``,
``T2(v, z)`` at ``c1``, ``T3(u, v)`` at ``c2``, ``T4(w, u)`` at ``c3``: at
``c_k`` the first variable ``x`` is the edge leaving ``c_k`` and the second
``y`` the edge arriving at ``c_k``.  A relation is a 3x3 coefficient matrix
``M[i][j]`` of ``x**i y**j``.

The relation at one vertex
--------------------------
With sector angles ``a1`` (central face), ``a2`` (the face across y's edge),
``a3`` (the opposite corner face) and ``a4`` (the face across x's edge), and
``x, y`` the tangents of the half fold angles *measured at this vertex*::

    [cos(a1-a2-a4) - cos a3] x^2 y^2 + [cos(a1+a2-a4) - cos a3] x^2
  + [cos(a1-a2+a4) - cos a3] y^2 + 4 sin a2 sin a4 x y + [cos(a1+a2+a4) - cos a3] = 0

(derivation: place the central sector in a plane, rotate the neighbouring
sectors about their edges by the fold angles, and require the angle between
the two outer edges to be ``a3``; Izmestiev 2017, Lemma 4.3, in our sign
convention).  Normalised so that the mixed coefficient is 2, this is (28):
``T1 = A22 z^2 w^2 + A20 z^2 + A02 w^2 + 2 z w + A00`` with ``A_ij`` the
coefficient of ``z^i w^j``, and likewise ``B_ij`` of ``v^i z^j``, ``C_ij`` of
``u^i v^j``, ``D_ij`` of ``w^i u^j``.

Skew faces: the second variable ``y`` is measured at the other end of its
edge, ``y_local = tan((psi + c)/2)`` with ``c`` the constant twist of the two
tetrahedra (:func:`algebra.geometry.edge_twist`), a Moebius function of
``y = tan(psi/2)``; substituting and clearing denominators gives
``T~ = T + A21 z^2 w + A12 z w^2 + A10 z + A01 w`` (Aikyn et al. 2024).

Coefficients are computed from the face geometry (sector angles and twists),
which is the same at every position of a flexion.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import (angle_about, corner_cos_sin, corner_normal, edge_twist, half_pair,
                       half_tan, vsub)

__all__ = ["LOCAL_FACES", "CENTRAL", "vertex_relation", "substitute_second", "normalize",
           "submesh_relations", "submesh_fold_tangents", "evaluate_relation", "BricardSystem",
           "relations_from_sector_tangents", "VARIABLES", "relation_form", "poly_basis", "trig_basis",
           "evaluate_relation_trig"]

VARIABLES = ("w", "z", "v", "u")  # psi_1 .. psi_4

# local vertex index q = 4a + b; faces (a, b) as 4-tuples of local indices
LOCAL_FACES = {(a, b): (4 * a + b, 4 * a + b + 1, 4 * (a + 1) + b + 1, 4 * (a + 1) + b)
               for a in range(3) for b in range(3)}
CENTRAL = LOCAL_FACES[(1, 1)]                       # (c0, c1, c2, c3) = (5, 6, 10, 9)
SIDE = [(0, 1), (1, 2), (2, 1), (1, 0)]             # face across edge c_k -> c_{k+1}
CORNER = [(0, 0), (0, 2), (2, 2), (2, 0)]           # face opposite the central one at c_k
# index of the relation's variables in (w, z, v, u): T_k(x, y) at c_k
X_VAR = [1, 2, 3, 0]   # T1: z, T2: v, T3: u, T4: w
Y_VAR = [0, 1, 2, 3]   # T1: w, T2: z, T3: v, T4: u


def _nxt_prv(face, q):
    k = face.index(q)
    return face[(k + 1) % 4], face[(k - 1) % 4]


def vertex_relation(cs1, cs2, cs3, cs4):
    """Coefficient matrix ``M[i][j]`` of ``x^i y^j`` (unnormalised, mixed
    coefficient ``4 sin a2 sin a4``) from ``(cos, sin)`` of the four sector
    angles a1..a4 (see the module docstring)."""
    c1, s1 = cs1
    c2, s2 = cs2
    c3, _ = cs3
    c4, s4 = cs4
    cp = c2 * c4 - s2 * s4   # cos(a2 + a4)
    sp = s2 * c4 + c2 * s4   # sin(a2 + a4)
    cm = c2 * c4 + s2 * s4   # cos(a2 - a4)
    sm = s2 * c4 - c2 * s4   # sin(a2 - a4)
    z = c1 * 0
    m22 = c1 * cp + s1 * sp - c3      # cos(a1 - a2 - a4) - cos a3
    m20 = c1 * cm - s1 * sm - c3      # cos(a1 + a2 - a4) - cos a3
    m02 = c1 * cm + s1 * sm - c3      # cos(a1 - a2 + a4) - cos a3
    m00 = c1 * cp - s1 * sp - c3      # cos(a1 + a2 + a4) - cos a3
    m11 = 4 * s2 * s4
    return [[m00, z, m02], [z, m11, z], [m20, z, m22]]


def substitute_second(M, s, c):
    """Substitute ``y -> (c y + s)/(c - s y)`` in ``M`` and clear the
    denominator ``(c - s y)^2``; ``(s, c)`` is a nonzero multiple of
    ``(sin(t/2), cos(t/2))`` for the twist ``t`` (``y_local = tan((psi+t)/2)``)."""
    P = [[c * c, -2 * c * s, s * s],          # (c - s y)^2
         [c * s, c * c - s * s, -(c * s)],     # (c y + s)(c - s y)
         [s * s, 2 * c * s, c * c]]            # (c y + s)^2
    return [[M[i][0] * P[0][k] + M[i][1] * P[1][k] + M[i][2] * P[2][k] for k in range(3)]
            for i in range(3)]


def normalize(M):
    """Scale ``M`` so that its mixed coefficient ``M[1][1]`` is 2 (28)."""
    f = (M[1][1] * 0 + 2) / M[1][1]
    return [[M[i][j] * f for j in range(3)] for i in range(3)]


def _coef(M, i, j):
    """``M[i][j]`` of a nested 3x3 list, or ``M[..., i, j]`` of a stacked array
    (numpy array or :class:`~algebra.ball64.Ball` of shape (..., 3, 3))."""
    return M[i][j] if isinstance(M, (list, tuple)) else M[..., i, j]


def _nested(M):
    """The nine coefficients as a nested list, taken out of a stacked array once."""
    return M if isinstance(M, (list, tuple)) else [[M[..., i, j] for j in range(3)] for i in range(3)]


def _times(a, b):
    """``a * b`` where ``b`` may be the exact integer 1 (kept out of ball radii)."""
    return a if (isinstance(b, int) and b == 1) else a * b


def relation_form(M, bx, by):
    """``sum_ij M[i][j] bx[i] by[j]`` for bases ``bx``, ``by`` of three entries
    each (``None`` stands for 0, the integer 1 for an exact 1).

    The one evaluator of the vertex relations: the polynomial ``T(x, y)`` uses
    the monomials ``(1, x, x^2)`` (:func:`poly_basis`), the trigonometric form
    ``R(a, b) = T(tan a/2, tan b/2) cos^2(a/2) cos^2(b/2)`` of
    ``algebra.continuation`` the half-angle monomials (:func:`trig_basis`),
    and partial derivatives the derivatives of the bases.  Only ``+`` and
    ``*`` are used, so it runs over every domain (exact QQ, arb, binary64
    balls, float arrays, sympy) and batched coefficient stacks alike.
    The inner sums ``sum_j M[i][j] by[j]`` (:func:`_form_rows`) are shared by
    forms with the same ``by`` (a value and its ``x``-partial), the same
    operations in the same order either way."""
    return _form_combine(_form_rows(M, by, bx), bx)


def _form_rows(M, by, need=(1, 1, 1)):
    """``[sum_j M[i][j] by[j] for i]`` (``None`` where ``need[i]`` is None)."""
    rows = []
    for i in range(3):
        row = None
        if need[i] is not None:
            for j in range(3):
                if by[j] is None:
                    continue
                t = _times(_coef(M, i, j), by[j])
                row = t if row is None else row + t
        rows.append(row)
    return rows


def _form_combine(rows, bx):
    """``sum_i rows[i] bx[i]`` (the outer sum of :func:`relation_form`)."""
    acc = None
    for i in range(3):
        if bx[i] is None:
            continue
        t = _times(rows[i], bx[i])
        acc = t if acc is None else acc + t
    return acc


def _square(x):
    return x.sqr() if hasattr(x, "sqr") and hasattr(x, "rad") else x * x


def poly_basis(x):
    """Monomials ``(1, x, x^2)`` of one variable of ``T`` and their derivatives."""
    return (1, x, _square(x)), (None, 1, x * 2)


def trig_basis(a):
    """Half-angle monomials ``(cos^2, sin cos, sin^2)`` of ``a/2`` (float
    arrays) and their derivatives in ``a``: the basis of the trigonometric
    form of a relation (no poles, same zeros as ``T``)."""
    s = np.sin(0.5 * a)
    c = np.cos(0.5 * a)
    sc, cc, ss = s * c, c * c, s * s
    return (cc, sc, ss), (-sc, 0.5 * (cc - ss), sc)


def evaluate_relation(M, x, y, partials: bool = False, dom=None):
    """``T(x, y) = sum M[i][j] x^i y^j`` (and ``dT/dx``, ``dT/dy`` with
    ``partials=True``), by :func:`relation_form`.  ``M``: a nested 3x3 list of
    scalars or a stacked (..., 3, 3) array or Ball; ``dom`` (optional)
    converts ``x`` and ``y`` first (e.g. ``BALL64`` makes float arguments
    exact balls, so that ``x^2`` is enclosed rigorously)."""
    if dom is not None:
        x, y = dom(x), dom(y)
    M = _nested(M) if partials else M
    bx, dbx = poly_basis(x)
    by, dby = poly_basis(y)
    if not partials:
        return relation_form(M, bx, by)
    rows = _form_rows(M, by)
    return _form_combine(rows, bx), _form_combine(rows, dbx), relation_form(M, bx, dby)


def evaluate_relation_trig(M, a, b):
    """Trigonometric form ``R(a, b)`` and its partials in the angles (float
    arrays ``a``, ``b``; ``M`` (..., 3, 3))."""
    fa, da = trig_basis(a)
    fb, db = trig_basis(b)
    M = _nested(M)
    rows = _form_rows(M, fb)
    return _form_combine(rows, fa), _form_combine(rows, da), relation_form(M, fa, db)


@dataclass(frozen=True)
class BricardSystem:
    """T1..T4 of one 3x3 submesh (or a batch) over one domain.

    ``T`` : the four normalised 3x3 coefficient matrices (mixed term 2);
    ``T_raw`` : the same before normalisation; ``twist`` : for each relation
    the half-angle pair ``(s, c)`` of the twist substituted into its second
    variable (``s == 0`` for planar faces); ``sectors`` : ``(cos, sin)`` of the
    16 sector angles, ``sectors[k][m]`` at ``c_k`` for a1..a4 (m = 0..3)."""

    T: tuple
    T_raw: tuple
    twist: tuple
    sectors: tuple


def _stackable(dom, Q) -> bool:
    """Whether the 16 points of ``Q`` are stacked along a new leading axis (the stacked
    forms of :func:`submesh_relations` and :func:`submesh_fold_tangents`): binary64
    Balls of one shape.  (Float arrays: measured slower stacked, 0.8 against 0.7 ms,
    their operations being cheap; scalar domains cannot stack.)"""
    from .ball64 import Ball
    if not dom.batched or not isinstance(Q[0][0], Ball):
        return False
    shape = Q[0][0].mid.shape
    return all(isinstance(c, Ball) and c.mid.shape == shape and c.rad.shape == shape for q in Q for c in q)


def _stack_points(Q, vertices):
    """The points ``Q[v]`` for ``v`` in ``vertices``, stacked along a new leading axis."""
    from .ball64 import Ball
    if isinstance(Q[0][0], Ball):
        return tuple(Ball._new(np.stack([Q[v][d].mid for v in vertices]), np.stack([Q[v][d].rad for v in vertices]))
                     for d in range(3))
    return tuple(np.stack([Q[v][d] for v in vertices]) for d in range(3))


def _unstack(x, k):
    """Item ``k`` of the leading axis of a stacked result (nested lists and tuples followed)."""
    from .ball64 import Ball
    if isinstance(x, Ball):
        return Ball._new(x.mid[k].copy(), x.rad[k].copy())
    if isinstance(x, (list, tuple)):
        return type(x)(_unstack(y, k) for y in x)
    return x[k].copy() if isinstance(x, np.ndarray) and x.ndim else x


#: the corners of :func:`submesh_relations` (vertex, next, previous) for the four relations k (rows)
#: and the four sector angles a1..a4 (columns), and the six points of each twist (edge c_{k-1} -> c_k)
_CORNERS = [[(CENTRAL[k],) + _nxt_prv(face, CENTRAL[k])
             for face in (CENTRAL, LOCAL_FACES[SIDE[(k - 1) % 4]], LOCAL_FACES[CORNER[k]], LOCAL_FACES[SIDE[k]])]
            for k in range(4)]
_TWIST_NORMALS = [[(CENTRAL[(k - 1) % 4],) + _nxt_prv(CENTRAL, CENTRAL[(k - 1) % 4]),
                   (CENTRAL[k],) + _nxt_prv(CENTRAL, CENTRAL[k]),
                   (CENTRAL[(k - 1) % 4],) + _nxt_prv(LOCAL_FACES[SIDE[(k - 1) % 4]], CENTRAL[(k - 1) % 4]),
                   (CENTRAL[k],) + _nxt_prv(LOCAL_FACES[SIDE[(k - 1) % 4]], CENTRAL[k])] for k in range(4)]


def _submesh_relations_stacked(dom, Q) -> BricardSystem:
    """:func:`submesh_relations` with the four relations (and the four sector angles of
    each) stacked along a leading axis: every operation is elementwise, so each
    coefficient gets the bits of the loop over ``k``, with a sixteenth of the
    operations for the sector angles and a quarter for the rest (small batches:
    their Python-level cost, notes/cert6.md)."""
    pts = lambda col, sel: _stack_points(Q, [sel[k][m][col] for k in range(4) for m in range(4)])
    cs = corner_cos_sin(dom, pts(0, _CORNERS), pts(1, _CORNERS), pts(2, _CORNERS))       # (16, ...): k-major
    cs4 = [tuple(_take_m(c, m) for c in cs) for m in range(4)]                           # per angle: (4, ...)
    M = vertex_relation(*cs4)
    nrm = corner_normal(pts(0, _TWIST_NORMALS), pts(1, _TWIST_NORMALS), pts(2, _TWIST_NORMALS))   # (16, ...)
    nf_a, nf_b, ng_a, ng_b = [tuple(_take_m(c, m) for c in nrm) for m in range(4)]
    a = _stack_points(Q, [CENTRAL[(k - 1) % 4] for k in range(4)])
    b = _stack_points(Q, [CENTRAL[k] for k in range(4)])
    zt = edge_twist(dom, a, b, nf_a, nf_b, ng_a, ng_b)
    s, c = half_pair(dom, zt)
    M = substitute_second(M, s, c)
    Tn = normalize(M)
    T = tuple(_unstack(Tn, k) for k in range(4))
    T_raw = tuple(_unstack(M, k) for k in range(4))
    tw = tuple(_unstack((s, c), k) for k in range(4))
    sec = tuple(tuple(_unstack(cs4[m], k) for m in range(4)) for k in range(4))
    return BricardSystem(T, T_raw, tw, sec)


def _take_m(x, m):
    """Column ``m`` of a (16, ...) k-major stack of Balls or arrays: the (4, ...) stack over k."""
    from .ball64 import Ball
    if isinstance(x, Ball):
        return Ball._new(x.mid.reshape((4, 4) + x.mid.shape[1:])[:, m], x.rad.reshape((4, 4) + x.rad.shape[1:])[:, m])
    return x.reshape((4, 4) + x.shape[1:])[:, m]


def submesh_relations(dom, Q) -> BricardSystem:
    """T1..T4 of the 3x3 submesh with vertices ``Q`` (sequence of 16 points,
    local index ``4a + b``; each point a 3-tuple of ``dom`` scalars).  Batched
    domains with coordinates of one shape run the four relations as one stack
    (:func:`_submesh_relations_stacked`, the same bits); others loop over them."""
    if _stackable(dom, Q):
        with dom.context():
            return _submesh_relations_stacked(dom, Q)
    with dom.context():
        T, T_raw, tw, sec = [], [], [], []
        for k in range(4):
            ck = CENTRAL[k]
            cprev = CENTRAL[(k - 1) % 4]
            faces = [CENTRAL, LOCAL_FACES[SIDE[(k - 1) % 4]], LOCAL_FACES[CORNER[k]], LOCAL_FACES[SIDE[k]]]
            cs = []
            for face in faces:   # a1 central, a2 across y's edge, a3 corner, a4 across x's edge
                n, p = _nxt_prv(face, ck)
                cs.append(corner_cos_sin(dom, Q[ck], Q[n], Q[p]))
            M = vertex_relation(*cs)
            # twist of the y-edge c_{k-1} -> c_k between its ends (central face f, side face g)
            f = CENTRAL
            g = LOCAL_FACES[SIDE[(k - 1) % 4]]
            nf_a = corner_normal(Q[cprev], *[Q[i] for i in _nxt_prv(f, cprev)])
            nf_b = corner_normal(Q[ck], *[Q[i] for i in _nxt_prv(f, ck)])
            ng_a = corner_normal(Q[cprev], *[Q[i] for i in _nxt_prv(g, cprev)])
            ng_b = corner_normal(Q[ck], *[Q[i] for i in _nxt_prv(g, ck)])
            zt = edge_twist(dom, Q[cprev], Q[ck], nf_a, nf_b, ng_a, ng_b)
            s, c = half_pair(dom, zt)
            M = substitute_second(M, s, c)
            T_raw.append(M)
            T.append(normalize(M))
            tw.append((s, c))
            sec.append(tuple(cs))
        return BricardSystem(tuple(T), tuple(T_raw), tuple(tw), tuple(sec))


def submesh_fold_tangents(dom, Q):
    """``(w, z, v, u)``: tangents of the half fold angles psi_1..psi_4 of the
    central edges of the submesh at the position ``Q`` (each measured at the
    start of its edge, see the module docstring)."""
    if _stackable(dom, Q):
        # the four edges as one stack (elementwise operations: the bits of the loop below)
        with dom.context():
            st = lambda sel: _stack_points(Q, sel)
            a = [CENTRAL[k] for k in range(4)]
            b = [CENTRAL[(k + 1) % 4] for k in range(4)]
            nf_n, nf_p = zip(*[_nxt_prv(CENTRAL, CENTRAL[k]) for k in range(4)])
            ng_n, ng_p = zip(*[_nxt_prv(LOCAL_FACES[SIDE[k]], CENTRAL[k]) for k in range(4)])
            Qa = st(a)
            nf = corner_normal(Qa, st(nf_n), st(nf_p))
            ng = corner_normal(Qa, st(ng_n), st(ng_p))
            t = half_tan(dom, angle_about(dom, nf, ng, vsub(st(b), Qa)))
            z, v, u, w = [_unstack(t, k) for k in range(4)]
            return w, z, v, u
    with dom.context():
        out = []
        for k in range(4):     # edge c_k -> c_{k+1}: variable X_VAR[k]
            a, b = CENTRAL[k], CENTRAL[(k + 1) % 4]
            g = LOCAL_FACES[SIDE[k]]
            nf = corner_normal(Q[a], *[Q[i] for i in _nxt_prv(CENTRAL, a)])
            ng = corner_normal(Q[a], *[Q[i] for i in _nxt_prv(g, a)])
            out.append(half_tan(dom, angle_about(dom, nf, ng, vsub(Q[b], Q[a]))))
        z, v, u, w = out
        return w, z, v, u


def relations_from_sector_tangents(dom, t) -> BricardSystem:
    """T1..T4 of a planar-faced 3x3 submesh from its 16 sector angles given as
    tangents of the half angles: ``t[k][m]`` at ``c_k`` for a1 (central face),
    a2 (across the arriving edge), a3 (corner face), a4 (across the leaving
    edge).  Planar faces: flexibility depends only on these angles (4.3.2)."""
    with dom.context():
        T, sec = [], []
        for k in range(4):
            cs = []
            for m in range(4):
                tk = dom(t[k][m])
                d = 1 + tk * tk
                cs.append(((1 - tk * tk) / d, (2 * tk) / d))
            M = vertex_relation(*cs)
            T.append(normalize(M))
            sec.append(tuple(cs))
        zero = cs[0][0] * 0
        return BricardSystem(tuple(T), tuple(T), tuple((zero, zero + 1) for _ in range(4)), tuple(sec))


def stack_matrices(mats):
    """Stack the four 3x3 matrices of a batched system into one array
    (B, 4, 3, 3): a float ndarray, or a :class:`Ball` for ball entries."""
    from .ball64 import Ball
    first = mats[0][0][0]
    if isinstance(first, Ball):
        mid = np.stack([np.stack([np.stack([np.broadcast_to(m[i][j].mid, first.shape) for j in range(3)], -1)
                                  for i in range(3)], -2) for m in mats], -3)
        rad = np.stack([np.stack([np.stack([np.broadcast_to(m[i][j].rad, first.shape) for j in range(3)], -1)
                                  for i in range(3)], -2) for m in mats], -3)
        return Ball(mid, rad)
    shape = np.shape(first)
    return np.stack([np.stack([np.stack([np.broadcast_to(np.asarray(m[i][j], float), shape) for j in range(3)], -1)
                               for i in range(3)], -2) for m in mats], -3)
