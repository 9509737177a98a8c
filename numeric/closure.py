"""The closure of the chain of four spherical 4-bar linkages of a 3x3 quad mesh.

A 3x3 mesh (4 x 4 vertices, vertex ``(i, j)`` at ``4 i + j``) flexes with
rigid faces iff the four vertex linkages around its central face close
along a continuum (Prop. 2.2; Appendix A: ``H = 0``).  This module writes
that closure with rotations only (no Bricard polynomial; ``numeric`` never
imports ``algebra``, whose T1-T4 are the certifier's):

- hold the central face; each of the four *edge faces* (left ``L``, below
  ``S``, right ``R``, above ``U``) can only turn about its central edge, by
  ``t_L, t_S, t_R, t_U`` (radians, 0 at the given mesh ``X``);
- at a central vertex ``p`` the *corner face* joins the two edge faces
  through ``p``: the angle between their outer edges at ``p`` is the corner
  face's sector angle, so ``(Rot(u_in, t_in) w_in) . (Rot(u_out, t_out)
  w_out) = w_in . w_out`` (the spherical 4-bar of ``p``; ``u`` the unit
  central-edge axes, ``w`` the outer edges at ``p``).  Given ``t_in`` this is
  ``A cos t_out + B sin t_out = C``: two roots, the one followed is the one
  nearest the previous step (the branch through ``X``);
- going round ``L -> S -> R -> U -> L`` (vertices 5, 6, 10, 9) from ``t_L =
  theta`` returns ``t_L' (theta)``; the *closure gap* ``g(theta) = t_L' -
  theta`` vanishes at ``theta = 0`` for every mesh, and identically on an
  interval iff the mesh flexes (the whole mesh follows from the four turns:
  :func:`chain_positions`).  Skew faces need nothing extra: the rotations
  are of the faces themselves.

:func:`make_flexible` moves the vertices of ``X`` as little as possible
(Gauss-Newton with minimum-norm steps, truncated SVD, as numeric.polish)
until ``g`` vanishes to rounding at ``K`` angles spread over a stretch of
the branch: the shape-only first phase of the interpolation
(numeric.interpolation).  ``K`` exceeds the 32 roots a non-zero ``H`` can
have (deg H <= 32, Appendix A), so a mesh with all ``K`` gaps zero flexes.

Isogonal start
--------------
The general start above is ill-conditioned: the gaps at ``K`` points of a
short stretch are nearly a Taylor series in the arclength, the Jacobian's
singular values fall geometrically (measured: 1e2, 9, 1.2, 3.5e-2, 1e-4,
7e-6, ... for seed 1 of benchmarks/interpolate_rate.py), and Gauss-Newton
stalls for about half the random skew 3x3 at gaps 1e-2 .. 1e-8.
:func:`make_isogonal_flexible` aims at a class where the closure is three
well-conditioned conditions.  A central vertex is *isogonal* when its
opposite sector angles are equal (``alpha_1 = alpha_3, alpha_2 = alpha_4``) or
supplementary (``alpha_1 + alpha_3 = alpha_2 + alpha_4 = pi``, the same up
to reversing one edge): its spherical 4-bar then relates the half-angle
tangents of the two central-edge turns by a Moebius map ``y = (a x + b) /
(c x + d)`` (Izmestiev's isogonal/anti-isogonal vertices; the turn differs
from the vertex's own dihedral angle by a constant, which is a Moebius map
of the half-angle tangent too; checked numerically: the 3x4 fit matrix has
singular value 1e-17 along the chain).  The chain closes iff the product of
the four maps is the identity in PGL(2): :func:`mobius_closure_rows`, each
map fitted through three of its points.  Skew faces need nothing extra (the
maps are of the faces' turns).  The start: least-norm Gauss-Newton onto the
isogonal rows (:func:`isogonal_rows`, 8 rows), then with the three closure
rows, under the corner-angle barrier; sixteen sign patterns (equal or
supplementary per vertex), nearest first (:func:`flexible_candidates`).
Measured on seeds 0..2: closes to 1e-14 .. 4e-13 over +-1 rad in ~1 s CPU,
moving the mesh 0.06 .. 0.1 bbox diagonals (the general start: 3-40 s CPU,
0.05 .. 0.32, half of them stall).  The supplementary variant is drawn to
straight hinge lines (two opposite edges of a central vertex collinear: the
mesh then folds trivially about that line); :func:`straight_rows` is an
optional barrier against it, and the certifier reports such lines.  Each
vertex map is fitted on the small root of its quadratic: near a node of
the vertex's curve the three fitted points can mix its two Moebius factors,
the rows vanish and the chain does not close (measured: seed 9, gap 1.4e-2
at rows 5.5e-12); :func:`flexible_candidates` therefore offers a mesh only
after measuring the chain's own gaps.  (Choosing the root nearer the branch's
tangent line instead, and rows measuring the turn error at three fixed
points instead of the entries of the product, converged less often on seed 2:
tried and reverted.)  :func:`_isogonal_starts` runs the starts' Gauss-Newton one at a time; the chains of
the starts that need tracing are traced together (:func:`_isogonal_starts`, ``_trace(..., each=True)``:
each mesh's numbers as traced alone), and the closing stage's complex steps of the Moebius rows share
meshes between coordinates that enter disjoint vertex relations (:func:`_stepped_mobius_rows`): the
same meshes bit for bit, a third less CPU on Table 1's 17a start (notes/close7.md).  Each Gauss-Newton step
takes the SVD of the 8-11 rows (of 84-87) and 36 coordinates that can be non-zero where no barrier is active, the
isogonal rows' derivatives analytic (:func:`_step_basis`): the same decisions on every first candidate of 30 inputs,
a fifth less CPU on 17a's start (notes/close8.md).  :func:`flexible_candidates` runs the starts' Gauss-Newton in
lockstep, four at a time (:func:`_lockstep_starts`: one batched Jacobian, stacked SVD and trial evaluation per
iteration, the isogonal rows' complex steps on the Moebius rows' coloured meshes): the same meshes bit for bit, a
quarter less CPU on 17a's start (notes/close9.md).

Libraries: none of the field computes this (the closure of a linkage chain
with skew faces); numpy only.  ``numeric.multiconfig.chain_closure_gap``
is the same chain through the planar vertex relation (local dihedrals),
written for another purpose; this one uses rotations so that skew faces are
exact and batches many meshes (the finite-difference Jacobian).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import numpy as np

try:        # the gufuncs behind np.linalg.det / solve (called directly on the chain's tiny stacks)
    from numpy.linalg import _umath_linalg as _LA
    # probed once with the calling convention used below: a numpy that changes the private module
    # falls back to the public functions instead of failing inside a solve
    if not (_LA.det(np.eye(2)[None], signature="d->d")[0] == 1.0 and
            _LA.solve(np.eye(2)[None], np.ones((1, 2, 1)), signature="dd->d")[0, 0, 0] == 1.0):
        _LA = None
except Exception:           # pragma: no cover - a numpy without it: np.linalg's public functions
    _LA = None

from .errors import MeshError
from .linkage import frame_motions, rotation_matrices
from .tolerances import (CLOSURE_BARRIER_ANGLE, CLOSURE_BARRIER_RATE, CLOSURE_HOPELESS_ROWS, CLOSURE_ISOGONAL_GAP,
                         CLOSURE_ISOGONAL_STARTS, CLOSURE_MIN_ANGLE, CLOSURE_MIN_RATE, CLOSURE_USABLE_GAP)

__all__ = ["ClosureOptions", "ClosureResult", "grid_cells", "closure_gaps", "chain_turns",
           "chain_positions", "make_flexible", "branch_length", "is_3x3", "corner_angles", "chain_tangent",
           "make_isogonal_flexible", "flexible_candidates", "isogonal_sign_patterns", "given_mesh_flexes",
           "isogonal_projections", "isogonal_start", "isogonal_rows",
           "isogonal_signs", "sector_cosines", "mobius_closure_rows", "straight_rows"]

GRID = (4, 4)
#: Edge faces (left, below, right, above): cell (row, col), axis (p, q) on the central face.
EDGE_CELLS = ((1, 0), (0, 1), (1, 2), (2, 1))
EDGE_AXES = ((5, 9), (5, 6), (6, 10), (9, 10))
#: Moving vertices of each edge face (not on its axis).
EDGE_MOVERS = ((4, 8), (1, 2), (7, 11), (13, 14))
#: Chain steps: (vertex p, edge face in, edge face out, outer vertex of in at p, outer vertex of out at p,
#: corner vertex of the corner face at p).
STEPS = ((5, 0, 1, 4, 1, 0), (6, 1, 2, 2, 7, 3), (10, 2, 3, 11, 14, 15), (9, 3, 0, 13, 8, 12))


@dataclass(frozen=True)
class ClosureOptions:
    """half_range : the arclength of the chain sampled each way (radians of the
    edge-face turns), reached in ``stages`` (fractions), each side cut to
    ``range_fraction`` of where the chain ends when it ends sooner (stages
    shorter than ``min_length`` are not tried); samples : ``K`` points (both
    sides together); max_iterations (per stage), goal (largest gap: cos of the
    corner angle's error), accept (the largest gap a result may keep) and
    accept_length (the least stretch, both sides together, it must hold on: a
    small gap over a short stretch does not make a mesh flexible),
    rank_rtol (SVD truncation); damping: how the Gauss-Newton step is
    shortened when the full step does not descend ("truncate": the SVD cut
    at rising levels, a trust region in rank; "lm": Levenberg-Marquardt
    steps ``V diag(s / (s^2 + mu s_0^2)) U^T r``, mu raised by 10 until the
    step descends (the general start keeps mu, lowered 100-fold after each
    success; the isogonal start tries mu from 1e-12 each iteration)); min_angle: no step may make a corner angle
    of a face smaller than this or larger than pi minus this (degenerate
    vertex stars flex trivially, and the certifier refuses them); min_rate:
    nor a component of the chain's unit tangent smaller than this (a hinge
    that stays put: Gauss-Newton is drawn to such degenerate flexible meshes);
    isogonal: add rows (weight ``isogonal_weight``) that make every central
    vertex isogonal (module docstring, "Isogonal start"); barrier_rate,
    barrier_angle, barrier_weight: residual rows that push back
    (linearly, with this weight) where a tangent component or corner angle
    comes within these of the limits, so that the steps slide along them;
    max_move: the isogonal start gives up once the mesh has moved farther
    than this (largest vertex move over the bbox diagonal): a caller that
    holds a nearer flexible mesh already (qmm.pipelines.interpolation) need
    not finish a farther one."""

    half_range: float = 1.0
    stages: Tuple[float, ...] = (0.25, 0.5, 1.0)
    range_fraction: float = 0.8
    min_length: float = 0.1
    accept: float = CLOSURE_USABLE_GAP
    accept_length: float = 1.0
    min_angle: float = CLOSURE_MIN_ANGLE
    min_rate: float = CLOSURE_MIN_RATE
    barrier_rate: float = CLOSURE_BARRIER_RATE
    barrier_angle: float = CLOSURE_BARRIER_ANGLE
    barrier_weight: float = 1.0
    samples: int = 40
    max_iterations: int = 25
    goal: float = 1e-14
    rank_rtol: float = 1e-10
    damping: str = "truncate"
    isogonal: bool = False
    isogonal_weight: float = 1.0
    isogonal_signs: Optional[Tuple[float, ...]] = None
    barrier_straight: float = 0.0
    straight_weight: float = 10.0
    max_move: float = np.inf


@dataclass(frozen=True)
class ClosureResult:
    """positions: the flexible mesh (nV, 3); step: arclength steps (back,
    forward) and n_steps: their number each way, of the stretch closed; gap:
    largest |g| over it; gap_start: at the start (full stretch); moved: largest
    vertex move over the bbox diagonal; iterations; converged (gap <= goal);
    reason: why a stage stopped short."""

    positions: np.ndarray
    step: float
    n_steps: int
    gap: float
    gap_start: float
    moved: float
    iterations: int
    converged: bool
    reason: str = ""


def is_3x3(F, grid_shape) -> bool:
    """True when ``F`` is the 4 x 4-vertex grid (in any face order / rotation of a face)."""
    try:
        grid_cells(F, grid_shape)
    except MeshError:
        return False
    return True


def grid_cells(F, grid_shape) -> np.ndarray:
    """Face index of each cell ``(i, j)`` of a 4 x 4-vertex grid: (3, 3) int.
    MeshError unless ``F`` is that grid."""
    if grid_shape is None or tuple(int(x) for x in grid_shape) != GRID or len(F) != 9:
        raise MeshError("the closure chain needs a 3x3 mesh (4 x 4 vertices)")
    sets = {frozenset(int(v) for v in f): k for k, f in enumerate(np.asarray(F))}
    out = np.zeros((3, 3), dtype=np.int64)
    for i in range(3):
        for j in range(3):
            key = frozenset((4 * i + j, 4 * i + j + 1, 4 * i + j + 5, 4 * i + j + 4))
            if key not in sets:
                raise MeshError("the faces are not the cells of the 4 x 4 vertex grid")
            out[i, j] = sets[key]
    return out


def _unit(v):
    """Unit vectors; analytic (no conjugate), so that complex steps pass through."""
    return v / np.sqrt((v * v).sum(axis=-1, keepdims=True))


def _cross(a, b):
    """``np.cross`` of (..., 3) arrays, the same products and differences (so the same bits),
    without its axis bookkeeping: it was a third of the isogonal start's time (cProfile, seed 4 of
    benchmarks/interpolate_rate.py: 106,000 calls).  Analytic, so complex steps pass through.  The
    differences are written into the result (no ``np.stack`` of three temporaries: the same values)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape),
                   dtype=np.result_type(a, b))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _stack(parts, axis):
    """``np.stack(parts, axis)`` of equal-shaped arrays written into one result (the same values, without
    np.stack's per-part Python bookkeeping: the closure start's small batches call it ~850 times)."""
    first = parts[0]
    ax = axis if axis >= 0 else first.ndim + 1 + axis
    out = np.empty(first.shape[:ax] + (len(parts),) + first.shape[ax:], dtype=np.result_type(*parts))
    lead = (slice(None),) * ax
    for i, part in enumerate(parts):
        out[lead + (i,)] = part
    return out


def _rot(u, t, w):
    """Rodrigues: ``w`` (B, 3) turned by ``t`` (B,) about unit ``u`` (B, 3)."""
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    return w * c + _cross(u, w) * s + u * np.sum(u * w, axis=1, keepdims=True) * (1.0 - c)


def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _drot(u, t, w):
    """d/dt of :func:`_rot`."""
    c, s = np.cos(t)[:, None], np.sin(t)[:, None]
    return -w * s + _cross(u, w) * c + u * np.sum(u * w, axis=1, keepdims=True) * s


class _Chain:
    """The four vertex relations of a batch of meshes X (B, 16, 3): relation
    ``k`` at vertex ``STEPS[k][0]`` is ``E_k = (Rot(u_in, t_in) w_in) . (Rot(u_out,
    t_out) w_out) / (|w_in| |w_out|) - cos(sector angle)`` (0 when the corner face
    fits), in the turns ``t = (t_L, t_S, t_R, t_U)``.  The definition, by rotating the
    outer edges; the solvers evaluate the same relations in closed form (:class:`_Forms`;
    tests/test_closure_forms.py compares the two)."""

    def __init__(self, X):
        X = np.asarray(X)
        self.u = [_unit(X[:, q] - X[:, p]) for p, q in EDGE_AXES]
        self.w_in, self.w_out, self.c = [], [], []
        for p, fin, fout, qin, qout, _ in STEPS:
            wi, wo = X[:, qin] - X[:, p], X[:, qout] - X[:, p]
            n = np.sqrt((wi * wi).sum(axis=1) * (wo * wo).sum(axis=1))[:, None]
            self.w_in.append(wi / np.sqrt(n))
            self.w_out.append(wo / np.sqrt(n))
            self.c.append((wi * wo).sum(axis=1) / n[:, 0])

    def relations(self, t, ks=(0, 1, 2, 3), jacobian=False):
        """``E_k`` (B, len(ks)) at turns ``t`` (B, 4); with ``jacobian`` also
        dE/dt (B, len(ks), 4)."""
        dt = np.result_type(t, self.c[0])
        E = np.empty((t.shape[0], len(ks)), dtype=dt)
        J = np.zeros((t.shape[0], len(ks), 4), dtype=dt) if jacobian else None
        for r, k in enumerate(ks):
            _, fin, fout, *_ = STEPS[k]
            a = _rot(self.u[fin], t[:, fin], self.w_in[k])
            b = _rot(self.u[fout], t[:, fout], self.w_out[k])
            E[:, r] = np.sum(a * b, axis=1) - self.c[k]
            if jacobian:
                J[:, r, fin] = np.sum(_drot(self.u[fin], t[:, fin], self.w_in[k]) * b, axis=1)
                J[:, r, fout] = np.sum(a * _drot(self.u[fout], t[:, fout], self.w_out[k]), axis=1)
        return E, J


#: Columns kept in the 3x3 minor ``j`` of a 3x4 matrix (column ``j`` deleted) and its cofactor sign.
_MINOR_COLUMNS = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
_MINOR_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])
#: The rows of the minors of a (B, 3, 4) stack, broadcast against ``_MINOR_COLUMNS[:, None, :]``: the (B, 4, 3, 3)
#: minors in one index (the entries of ``swapaxes(J[:, :, _MINOR_COLUMNS], 1, 2)``).
_MINOR_ROWS = np.arange(3)[None, :, None]
#: Input and output edge face (turn index) of each relation (:data:`STEPS`).
_FACE_IN = np.array([s[1] for s in STEPS])
_FACE_OUT = np.array([s[2] for s in STEPS])


_AXIS_FROM = np.array([a[0] for a in EDGE_AXES])
_AXIS_TO = np.array([a[1] for a in EDGE_AXES])
_VERTEX = np.array([s[0] for s in STEPS])
_OUTER_IN = np.array([s[3] for s in STEPS])
_OUTER_OUT = np.array([s[4] for s in STEPS])
#: Heads and tails of the edge vectors of :meth:`_Forms.of_meshes` (the four axes, the outer edges in, out).
_EDGE_HEADS = np.concatenate([_AXIS_TO, _OUTER_IN, _OUTER_OUT])
_EDGE_TAILS = np.concatenate([_AXIS_FROM, _VERTEX, _VERTEX])
_FACE_IN_OUT = np.concatenate([_FACE_IN, _FACE_OUT])


def _rotation_basis(u, w):
    """(..., 3, 3) rows ``P, Q, R`` with ``Rot(u, t) w = P + Q cos t + R sin t`` (Rodrigues:
    ``P = u (u . w)``, ``Q = w - P``, ``R = u x w``) for ``u``, ``w`` (..., 3)."""
    P = u * (u * w).sum(axis=-1, keepdims=True)
    return _stack([P, w - P, _cross(u, w)], -2)


class _Forms:
    """The vertex relations of :class:`_Chain` in closed form: ``E_k = v(t_in)^T G_k v(t_out) - c_k``
    with ``v(t) = (1, cos t, sin t)`` and ``G_k`` (3x3) the dot products of the Rodrigues bases of the
    two turned outer edges (:func:`_rotation_basis`).  The same function as :meth:`_Chain.relations`
    (equal to rounding), evaluated with a dozen array operations for all relations and meshes at
    once instead of ~100 per relation: the branch tracing (:func:`_trace`) was most of the closure
    start's time (cProfile of flex_table1's 17a: 12.4 of 14.9 s in 23,109 calls of the rotation
    form; notes/flex5.md).  Analytic (complex steps pass through).  Built by :meth:`of_meshes`."""

    def __init__(self, G, c):
        self.G, self.c = G, c          # (B, 4, 3, 3), (B, 4)
        self._cache = {}

    @classmethod
    def of_meshes(cls, X):
        """The forms of meshes X (B, 16, 3), the four relations at once (the arithmetic of
        :class:`_Chain` and :meth:`of`, vectorised over the relations)."""
        X = np.asarray(X)
        B = X.shape[0]
        d = X[:, _EDGE_HEADS] - X[:, _EDGE_TAILS]            # (B, 12, 3): axes, outer edges in, out
        u = _unit(d[:, :4])                                   # (B, 4, 3)
        wi, wo = d[:, 4:8], d[:, 8:]
        nn = (d[:, 4:] * d[:, 4:]).sum(axis=2)
        n = np.sqrt(nn[:, :4] * nn[:, 4:])[..., None]
        c = (wi * wo).sum(axis=2) / n[..., 0]
        rn = np.sqrt(n)
        # both outer edges' Rodrigues bases in one call (the same element-wise arithmetic as two)
        w = (d[:, 4:].reshape(B, 2, 4, 3) / rn[:, None]).reshape(B, 8, 3)
        basis = _rotation_basis(u[:, _FACE_IN_OUT], w)
        bi, bo = np.ascontiguousarray(basis[:, :4]), np.ascontiguousarray(basis[:, 4:])
        return cls(np.einsum("bkix,bkjx->bkij", bi, bo), c)

    def tile(self, reps: int) -> "_Forms":
        """The forms of the batch repeated ``reps`` times (both directions of a trace in one batch)."""
        return _Forms(np.concatenate([self.G] * reps), np.concatenate([self.c] * reps))

    def jacobian_at_mesh(self):
        """dE/dt (B, 3, 4) of relations 0, 1, 2 at the mesh itself (``t = 0``, ``v = (1, 1, 0)``,
        ``v' = (0, 0, 1)``): the chain's tangent there is its null vector (:func:`_tangent`)."""
        G = self.G[:, :3]
        J = np.zeros((G.shape[0], 3, 4), dtype=G.dtype)
        J[:, [0, 1, 2], [0, 1, 2]] = G[..., 2, 0] + G[..., 2, 1]
        J[:, [0, 1, 2], [1, 2, 3]] = G[..., 0, 2] + G[..., 1, 2]
        return J

    def relations(self, t, ks=(0, 1, 2, 3), jacobian=False):
        """``E_k`` (B, ..., K) at turns ``t`` (B, ..., 4) (any axes between the batch and the turns);
        with ``jacobian`` also dE/dt (B, ..., K, 4), as :meth:`_Chain.relations`.  One product
        ``[v; v'](t_in) G [v, v'](t_out)`` (2 x 2 per relation) gives ``E + c``, ``dE/dt_in`` and
        ``dE/dt_out`` at once."""
        G, c, fin, fout, rows, jin, jout = self._slices(tuple(ks), t.ndim)
        ct, st = np.cos(t), np.sin(t)
        W = np.empty(t.shape + (2, 3), dtype=ct.dtype)              # (B, ..., 4, 2, 3): v(t), v'(t) per turn
        W[..., 0, 0], W[..., 0, 1], W[..., 0, 2] = 1.0, ct, st
        W[..., 1, 0], W[..., 1, 1], W[..., 1, 2] = 0.0, -st, ct
        if not jacobian:
            E = np.matmul(np.matmul(W[..., fin, :1, :], G), np.swapaxes(W[..., fout, :1, :], -1, -2))
            return E[..., 0, 0] - c, None
        Z = np.matmul(np.matmul(W[..., fin, :, :], G), np.swapaxes(W[..., fout, :, :], -1, -2))
        J = np.zeros(Z.shape[:-2] + (4,), dtype=Z.dtype)
        if ks == (0, 1, 2):     # the trace's relations: entries (r, r) and (r, r + 1), strided (no fancy index)
            flat = J.reshape(J.shape[:-2] + (12,))
            flat[..., 0::5] = Z[..., 1, 0]
            flat[..., 1::5] = Z[..., 0, 1]
        else:
            J[..., rows, jin] = Z[..., 1, 0]
            J[..., rows, jout] = Z[..., 0, 1]
        return Z[..., 0, 0] - c, J

    def _slices(self, ks, ndim):
        """``G`` and ``c`` of relations ``ks`` shaped for turns of ``ndim`` axes, the turns' slices or
        indices in and out, and the Jacobian's row and column indices (remembered)."""
        key = (ks, ndim)
        hit = self._cache.get(key)
        if hit is None:
            kl = list(ks)
            lead = (self.G.shape[0],) + (1,) * (ndim - 2) + (len(ks),)
            fin, fout = (slice(0, 3), slice(1, 4)) if ks == (0, 1, 2) else (_FACE_IN[kl], _FACE_OUT[kl])
            hit = (self.G[:, kl].reshape(lead + (3, 3)), self.c[:, kl].reshape(lead), fin, fout,
                   np.arange(len(ks)), _FACE_IN[kl], _FACE_OUT[kl])
            self._cache[key] = hit
        return hit


#: The reference direction of :func:`_tangent` without a previous tangent (a positive ``t_L`` component).
_FIRST_AXIS = np.array([1.0, 0.0, 0.0, 0.0])


def _det(a):
    """``np.linalg.det`` of a float64 or complex128 stack (..., n, n): the same gufunc (LAPACK's LU,
    the same numbers), called without np.linalg's Python-level checks (a fifth of the small tangent's
    time, measured: notes/close7.md)."""
    if _LA is None:
        return np.linalg.det(a)
    if a.dtype.char in "dD":        # the loop numpy picks for the dtype (the same one; the keyword costs 2 us)
        return _LA.det(a)
    return _LA.det(a, signature="D->D" if a.dtype.kind == "c" else "d->d")


def _tangent(J, prev=None):
    """Unit null vectors (B, 4) of J (B, 3, 4) (the signed 3x3 minors: analytic,
    so complex steps pass through), oriented along ``prev`` (or with a positive
    ``t_L`` component)."""
    minors = _det(J[:, _MINOR_ROWS, _MINOR_COLUMNS[:, None, :]])     # (B, 4): one batched call
    tau = _unit(minors * _MINOR_SIGNS)
    ref = prev if prev is not None else _FIRST_AXIS
    sgn = np.where((tau * ref).sum(axis=1).real < 0, -1.0, 1.0)
    return tau * sgn[:, None]


def _trace(X, n_steps: int, h, newton: int = 8, tol: float = 1e-14, stop_above: Optional[float] = None,
           each: bool = False):
    """Pseudo-arclength continuation of the chain of relations 0, 1, 2 from
    the turns 0 (the mesh ``X`` itself) in both directions, ``n_steps`` steps of
    length ``h`` each way (arclength in radians of the turns; ``h = (back,
    forward)`` for different steps on the two sides; with ``each`` also (B, 2), a pair per mesh).
    Returns ``turns`` (B, 2 n + 1, 4) (index ``n`` the mesh itself, the negative
    direction first) and ``gaps`` (B, 2 n + 1): ``E_3``, 0 on a flexion; nan
    from where a corrector failed (a singular point or the end of the chain).

    Both directions of every mesh go in one batch (rows ``0 .. B-1`` forward,
    ``B .. 2B-1`` back) with the relations in closed form (:class:`_Forms`); a
    step's corrector runs until every live chain has converged (plus one
    iteration); a chain that has ended neither takes part nor holds the others.

    ``stop_above``: stop after the first step where a chain has ended or a gap exceeds it (the
    remaining entries nan).  A step depends on the earlier ones only, so the entries traced are
    those of the whole trace: a caller that refuses any gap above ``stop_above`` and any nan
    (:func:`isogonal_start`) decides as from the whole trace.

    ``each``: the meshes are traced independently, each as if alone in the batch (its two
    directions' corrector runs until both have converged plus one iteration, then holds; its
    ``stop_above`` stops it alone): the entries of ``_trace(X[i:i + 1], ...)`` for every ``i``, bit
    for bit (tests/test_closure_batch.py), at the cost of one batch -- the isogonal starts' traces
    together (:func:`_isogonal_starts`; one mesh's trace is Python-call bound)."""
    X = np.asarray(X)
    B = X.shape[0]
    forms = _Forms.of_meshes(X)
    both = forms.tile(2)
    turns = np.full((B, 2 * n_steps + 1, 4), np.nan, dtype=X.dtype)
    turns[:, n_steps] = 0.0
    t0 = np.zeros((B, 4), dtype=X.dtype)
    tau0 = _tangent(forms.jacobian_at_mesh())
    H = np.broadcast_to(np.asarray(h, dtype=np.float64).reshape(-1, 2) if np.ndim(h) else np.full((1, 2), float(h)),
                        (B, 2)) if each else None
    if each:
        hs = np.concatenate([H[:, 1], H[:, 0]])
    else:
        hb, hf = (float(h), float(h)) if np.ndim(h) == 0 else (float(h[0]), float(h[1]))
        hs = np.repeat([hf, hb], B)
    t, tau = np.concatenate([t0, t0]), np.concatenate([tau0, -tau0])
    alive = np.ones(2 * B, dtype=bool)
    eye = np.eye(4)
    hcol, hmax, emax = hs[:, None], 2.0 * hs, 1e3 * tol
    correct = _correct_each if each else _correct
    with np.errstate(all="ignore"):     # the correctors' solves (nan where singular: the chain's end)
        for k in range(1, n_steps + 1):
            x = t + hcol * tau
            x, E, J = correct(both, x, t, tau, hs, alive, newton, tol, eye)
            d = (x - t).real
            # np.linalg.norm(d, axis=1) is sqrt of the sum of d * d for a real d (numpy's code): the same bits
            alive &= np.isfinite(x).all(axis=1) & (np.abs(E.real).max(axis=1) <= emax) & (np.sqrt((d * d).sum(axis=1)) <= hmax)
            xa = np.where(alive[:, None], x, np.nan)
            turns[:, n_steps + k] = xa[:B]
            turns[:, n_steps - k] = xa[B:]
            if not alive.any():
                break
            if stop_above is not None:
                E3, _ = both.relations(x, (3,))
                far = (np.abs(E3.real[:, 0]) > stop_above).reshape(2, B).any(axis=0)
                stop = far | ~alive.reshape(2, B).all(axis=0)              # per mesh
                if not each and stop.any():
                    break
                if stop.all():
                    break
                alive &= np.concatenate([~stop, ~stop])
            tau = _tangent(J if np.isfinite(J).all() else np.nan_to_num(J), tau)     # nan_to_num copies a finite J
            t = np.where(alive[:, None], x, t)
    ok = np.all(np.isfinite(turns), axis=2)
    E3, _ = forms.relations(np.nan_to_num(turns), (3,))
    gaps = np.where(ok, E3[..., 0], np.nan)
    return turns, gaps


def _correct(both, x, t, tau, hs, alive, newton, tol, eye):
    """The corrector of one step of :func:`_trace`: Newton on relations 0, 1, 2 and the step's
    hyperplane until every live chain has converged, plus one iteration.  Returns ``(x, E, J)``."""
    extra, fresh = 1, False
    a2, a3, tau3 = alive[:, None], alive[:, None, None], tau[:, None, :]
    every = bool(alive.all())           # then the masks select everything: the same numbers without them
    for _ in range(newton):
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
        r = np.concatenate([E, (((x - t) * tau).sum(axis=1) - hs)[:, None]], axis=1)
        if not (np.abs(r.real if every else r.real[alive]) > tol).any():
            if extra == 0:
                fresh = True                 # E, J are of this x: no second evaluation
                break
            extra -= 1
        if every:
            x = x + _solve_quiet(np.concatenate([J, tau3], axis=1), -r)
        else:
            x = x + _solve_quiet(np.where(a3, np.concatenate([J, tau3], axis=1), eye), -np.where(a2, r, 0.0))
    if not fresh:
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
    return x, E, J


def _correct_each(both, x, t, tau, hs, alive, newton, tol, eye):
    """:func:`_correct` for each mesh of the batch as if alone (``_trace(..., each=True)``): a mesh
    (rows ``i``, ``i + B``) whose live rows have converged counts down its own extra iteration and then
    holds (its rows stay out of the solve; their ``E, J`` are re-evaluated at the same ``x``, the same
    numbers)."""
    B2 = x.shape[0]
    extra = np.ones(B2 // 2, dtype=np.int64)
    done = np.zeros(B2 // 2, dtype=bool)
    for _ in range(newton):
        E, J = both.relations(x, (0, 1, 2), jacobian=True)
        r = np.concatenate([E, (((x - t) * tau).sum(axis=1) - hs)[:, None]], axis=1)
        big = (np.abs(r.real) > tol).any(axis=1) & alive
        conv = ~big.reshape(2, -1).any(axis=0) & ~done
        done |= conv & (extra == 0)
        extra -= conv & (extra > 0)
        if done.all():
            return x, E, J
        act = alive & ~np.concatenate([done, done])
        if act.all():       # the masks select everything: the same numbers without them
            x = x + _solve_quiet(np.concatenate([J, tau[:, None, :]], axis=1), -r)
        else:
            A = np.where(act[:, None, None], np.concatenate([J, tau[:, None, :]], axis=1), eye)
            x = x + _solve_quiet(A, -np.where(act[:, None], r, 0.0))
    E, J = both.relations(x, (0, 1, 2), jacobian=True)
    return x, E, J


def _solve_each(A, b):
    """``A^-1 b`` for a batch (B, 4, 4), (B, 4); nan for a member whose matrix LAPACK finds singular
    (only that member: the batch call raises for all)."""
    if _LA is not None:     # the gufunc of np.linalg.solve: a singular member's solution is nan
        with np.errstate(all="ignore"):
            return _solve_quiet(A, b)
    with np.errstate(all="ignore"):
        try:
            return np.linalg.solve(A, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            out = np.full_like(b, np.nan)
            for i in range(A.shape[0]):
                try:
                    out[i] = np.linalg.solve(A[i], b[i])
                except np.linalg.LinAlgError:
                    pass
            return out


def _solve_quiet(A, b):
    """:func:`_solve_each` inside the caller's ``np.errstate(all="ignore")`` (:func:`_trace`'s loop: one context
    per trace instead of one per corrector iteration)."""
    if _LA is None:
        return _solve_each(A, b)
    return _LA.solve(A, b[..., None], signature="DD->D" if np.result_type(A, b).kind == "c" else "dd->d")[..., 0]


def closure_gaps(X, n_steps: int, h: float, stop_above: Optional[float] = None):
    """Closure gaps (B, 2 n) (or (2 n,) for one mesh) of the chain of ``X``
    at ``n_steps`` arclength steps ``h`` each way (:func:`_trace`, also for
    ``stop_above``; the mesh itself, where the gap is 0 for every mesh, left out)."""
    X = np.asarray(X)
    single = X.ndim == 2
    _, gaps = _trace(X[None] if single else X, n_steps, h, stop_above=stop_above)
    gaps = np.delete(gaps, n_steps, axis=1)
    return gaps[0] if single else gaps


def chain_turns(X, n_steps: int, h: float) -> np.ndarray:
    """Turns ``(t_L, t_S, t_R, t_U)`` (2 n + 1, 4) along the chain through ``X``."""
    turns, _ = _trace(np.asarray(X, dtype=np.float64)[None], n_steps, h)
    return turns[0]


def branch_length(X, max_length: float, h: float = 0.02) -> Tuple[float, float]:
    """Arclength (radians of the turns) the chain through ``X`` can be followed
    in each direction, up to ``max_length``: ``(back, forward)``."""
    n = int(np.ceil(max_length / h))
    turns, _ = _trace(np.asarray(X, dtype=np.float64)[None], n, h)
    return _followed(turns[0], n, h)


def _followed(turns, n, h):
    """``(back, forward)`` of :func:`branch_length` from one mesh's traced turns (2 n + 1, 4)."""
    ok = np.all(np.isfinite(turns), axis=1)
    fwd = ok[n + 1:]
    back = ok[:n][::-1]
    nf = n if fwd.all() else int(np.argmin(fwd))
    nb = n if back.all() else int(np.argmin(back))
    return nb * h, nf * h


def _branch_lengths(Xb, max_length: float, h: float = 0.02):
    """:func:`branch_length` of each mesh of Xb (B, 16, 3), traced in one batch (``_trace(...,
    each=True)``: the same numbers as one at a time)."""
    n = int(np.ceil(max_length / h))
    turns, _ = _trace(np.asarray(Xb, dtype=np.float64), n, h, each=True)
    return [_followed(t, n, h) for t in turns]


def chain_positions(X, turns) -> np.ndarray:
    """The mesh ``X`` (16, 3) with its edge faces turned by ``turns`` (K, 4)
    about the central edges and each corner face moved rigidly onto its two
    neighbours' outer edges: (K, 16, 3).  Exact positions of a flexion when
    the chain closes (the corner at vertex 9 joins U and L)."""
    X = np.asarray(X, dtype=np.float64)
    T = np.asarray(turns, dtype=np.float64)
    K = T.shape[0]
    P = np.repeat(X[None], K, axis=0)
    for f, ((p, q), movers) in enumerate(zip(EDGE_AXES, EDGE_MOVERS)):
        Rm = rotation_matrices(np.broadcast_to(X[q] - X[p], (K, 3)), T[:, f])
        for m in movers:
            P[:, m] = X[p] + np.einsum("kij,j->ki", Rm, X[m] - X[p])
    for p, _, _, qin, qout, corner in STEPS:
        ref = np.broadcast_to(np.stack([X[p], X[qin], X[qout]]), (K, 3, 3))
        cur = np.stack([P[:, p], P[:, qin], P[:, qout]], axis=1)
        R, t = frame_motions(ref, cur)
        P[:, corner] = np.einsum("kij,j->ki", R, X[corner]) + t
    return P


#: Complex step of the derivatives (Squire and Trapp 1998: exact to rounding, no cancellation).
_COMPLEX_STEP = 1e-30


#: (F bytes, shape) -> (F, F rolled by +1, F rolled by -1) of the last few face arrays.
_ROLLED: dict = {}


def _rolled_faces(F):
    """``(F, np.roll(F, 1, axis=1), np.roll(F, -1, axis=1))`` (remembered: every residual and
    admissibility evaluation of the Gauss-Newton stages needs them, ~1,600 times per interpolation)."""
    F = np.asarray(F)
    key = (F.shape, F.dtype.str, F.tobytes())
    hit = _ROLLED.get(key)
    if hit is None:
        if len(_ROLLED) >= 8:
            _ROLLED.pop(next(iter(_ROLLED)))
        hit = _ROLLED[key] = (F.copy(), np.roll(F, 1, axis=1), np.roll(F, -1, axis=1))
    return hit


def corner_angles(X, F) -> np.ndarray:
    """The angle at every corner of every face (nF, 4) radians: the sector
    angles of the vertex stars (a degenerate star has one near 0 or pi)."""
    X = np.asarray(X, dtype=np.float64)
    F = np.asarray(F)
    a = X[np.roll(F, 1, axis=1)] - X[F]
    b = X[np.roll(F, -1, axis=1)] - X[F]
    c = np.sum(a * b, axis=2) / (np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2))
    return np.arccos(np.clip(c, -1.0, 1.0))


def chain_tangent(X) -> np.ndarray:
    """Unit tangent (4,) of the chain at the mesh ``X`` itself: the rates of the
    turns ``t_L, t_S, t_R, t_U`` (a component near 0 is a hinge that stays put:
    a degenerate vertex star decoupling the chain)."""
    return _tangent(_Forms.of_meshes(np.asarray(X, dtype=np.float64)[None]).jacobian_at_mesh())[0]


def _admissible(Xs, F, options):
    ang = corner_angles(Xs, F)
    if ang.min() < options.min_angle or ang.max() > np.pi - options.min_angle:
        return False
    return bool(np.abs(chain_tangent(Xs)).min() >= options.min_rate)


def _admissible_batch(Xb, F, options) -> np.ndarray:
    """:func:`_admissible` of each mesh of a batch Xb (B, nV, 3): (B,) bool, the same arithmetic."""
    return _admissible_parts(Xb, F, options)[0]


def _admissible_parts(Xb, F, options):
    """``(ok, (a, b), forms, tau)``: :func:`_admissible` of each mesh of Xb (B, nV, 3) and what it
    computes on the way -- the faces' corner edge vectors, the chain's forms (:class:`_Forms`) and its
    unit tangent at each mesh -- for the trial points' rows (:func:`_trial_rows`)."""
    F, Fp, Fm = _rolled_faces(F)
    a = Xb[:, Fp] - Xb[:, F]
    b = Xb[:, Fm] - Xb[:, F]
    sums = ((a * b).sum(axis=3), (a * a).sum(axis=3), (b * b).sum(axis=3))
    # np.linalg.norm(a, axis=3) is sqrt of the sum of a * a (numpy's own code for real arrays): the same bits
    c = sums[0] / (np.sqrt(sums[1]) * np.sqrt(sums[2]))
    ang = np.arccos(np.clip(c, -1.0, 1.0)).reshape(Xb.shape[0], -1)
    ok = (ang.min(axis=1) >= options.min_angle) & (ang.max(axis=1) <= np.pi - options.min_angle)
    forms = _Forms.of_meshes(Xb)
    tau = _tangent(forms.jacobian_at_mesh())
    return ok & (np.abs(tau).min(axis=1) >= options.min_rate), sums, forms, tau


def _trial_rows(Xb, F, options, closing):
    """``(idx, rows)``: the admissible meshes of the trial batch Xb (their indices, :func:`_admissible`)
    and their rows (:func:`_isogonal_residuals`), with the corner edges, forms and tangents computed
    once for both (each mesh's numbers as before: they were computed up to three times, a third of
    the trial points' time in cProfile of 17a, notes/close7.md)."""
    ok, sums, forms, tau = _admissible_parts(Xb, F, options)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return idx, None
    if idx.size < Xb.shape[0]:
        Xb, sums, tau = Xb[idx], tuple(v[idx] for v in sums), tau[idx]
        forms = _Forms(forms.G[idx], forms.c[idx])
    return idx, _isogonal_residuals(Xb, F, options, closing, pre=(sums, forms, tau))


class _TrialSteps:
    """The trial steps of one iteration of :func:`_solve_rows`, in order: per truncation level
    (``_CUTS``) or LM damping the min-norm step from the SVD ``sv, Vt`` of the Jacobian and ``b = U^T
    r``, times 1, 1/2, .. 1/16.  ``first()`` is the first trial alone; ``rest()`` the others, built only
    when it fails (most iterations take the first: the other levels' steps were a sixth of an
    iteration's Python calls) and without a level whose step equals an earlier one's (the same trial
    points, all of which failed)."""

    FRACTIONS = (1.0, 0.5, 0.25, 0.125, 0.0625)

    def __init__(self, shape, options, sv, Vt, b):
        self.shape, self.options, self.sv, self.Vt, self.b = shape, options, sv, Vt, b
        self.lm = options.damping == "lm"
        self.levels = 10.0 ** np.arange(-12, 4, 1.0) if self.lm else _CUTS
        self._first = self._step(self.levels[0])

    def _step(self, cut):
        sv, Vt, b = self.sv, self.Vt, self.b
        if self.lm:
            return -(Vt.T @ (b * sv / (sv ** 2 + cut * sv[0] ** 2))).reshape(self.shape)
        keep = sv > self.options.rank_rtol * cut * sv[0]
        return -(Vt[keep].T @ (b[keep] / sv[keep])).reshape(self.shape)

    def first(self):
        return [self.FRACTIONS[0] * self._first]

    def rest(self):
        out, seen = [t * self._first for t in self.FRACTIONS[1:]], {self._first.tobytes()}
        for cut in self.levels[1:]:
            step = self._step(cut)
            key = step.tobytes()
            if key in seen:
                continue
            seen.add(key)
            out += [t * step for t in self.FRACTIONS]
        return out


def _first_descent(Xs, steps, F, options, closing, nr):
    """The first of the trial points ``Xs + step`` (in the order of ``steps``, a :class:`_TrialSteps`)
    that is admissible and whose rows (:func:`_isogonal_residuals`, ``closing``) are finite with a
    norm below ``nr``: ``(X, rows)`` or None.  The first trial alone, then the rest in one batch (a
    step that fails tries up to 80: one call instead of 80)."""
    for part in (steps.first, steps.rest):
        trial = part()
        if not trial:
            break
        Xb = Xs[None] + np.asarray(trial)
        idx, R = _trial_rows(Xb, F, options, closing)
        if idx.size == 0:
            continue
        good = np.all(np.isfinite(R), axis=1) & (np.linalg.norm(R, axis=1) < nr)
        if good.any():
            k = int(np.flatnonzero(good)[0])
            return Xb[idx[k]], R[k]
    return None


def _barriers(Xb, F, options, sums=None, tau=None):
    """Barrier rows (B, 4 + 2 * 4 nF) of meshes Xb (B, nV, 3): positive where a
    component of the chain's unit tangent falls below ``barrier_rate`` or a
    corner angle below ``barrier_angle`` (or above pi minus it), else 0;
    analytic where positive (complex steps pass through).  ``sums``, ``tau``: the corner edge
    vectors' products ``(a . b, a . a, b . b)`` and the chain's tangent of these meshes when the
    caller has them (:func:`_admissible_parts`)."""
    B = Xb.shape[0]
    if options.barrier_rate > 0:
        tau = _tangent(_Forms.of_meshes(Xb).jacobian_at_mesh()) if tau is None else tau
        tau = tau * np.where(tau.real < 0, -1.0, 1.0)
        r_rate = options.barrier_rate - tau
    else:       # barrier_rate - |tau| <= 0: these rows are 0 (the same zeros, without the tangent)
        r_rate = np.zeros((B, 4), dtype=Xb.dtype)
    if sums is None:
        F, Fp, Fm = _rolled_faces(F)
        a, b = Xb[:, Fp] - Xb[:, F], Xb[:, Fm] - Xb[:, F]
        sums = ((a * b).sum(axis=3), (a * a).sum(axis=3), (b * b).sum(axis=3))
    c = (sums[0] / np.sqrt(sums[1] * sums[2])).reshape(B, -1)
    cm = np.cos(options.barrier_angle)
    rows = np.concatenate([r_rate, c - cm, -cm - c], axis=1)
    return options.barrier_weight * np.where(rows.real > 0, rows, 0.0)


#: Central vertices of the 4 x 4 grid and their four neighbours in cyclic order (left, below, right, above).
CENTRAL_STARS = tuple((4 * i + j, (4 * i + j - 1, 4 * i + j - 4, 4 * i + j + 1, 4 * i + j + 4))
                      for i, j in ((1, 1), (1, 2), (2, 2), (2, 1)))


_STAR_CENTRES = np.array([p for p, _ in CENTRAL_STARS])
_STAR_NEIGHBOURS = np.array([nb for _, nb in CENTRAL_STARS])
_NEXT_NEIGHBOUR = np.array([1, 2, 3, 0])


def sector_cosines(Xb) -> np.ndarray:
    """Cosines of the four sector angles (B, 4, 4) of each central vertex
    (:data:`CENTRAL_STARS`; angle k between neighbours k and k + 1), analytic.
    The four stars in one batch (the same products and sums per angle as one
    star at a time: the same bits, tests/test_closure_starts.py)."""
    e = _unit(Xb[:, _STAR_NEIGHBOURS] - Xb[:, _STAR_CENTRES][:, :, None])    # (B, 4 stars, 4 edges, 3)
    return (e * e[:, :, _NEXT_NEIGHBOUR]).sum(axis=3)


def isogonal_signs(X) -> np.ndarray:
    """Per central vertex (4,): +1 where opposite sector angles are nearer equal
    (alpha_1 = alpha_3, alpha_2 = alpha_4) than supplementary (alpha_1 + alpha_3 =
    alpha_2 + alpha_4 = pi), else -1: the isogonal variant :func:`isogonal_rows` aims at."""
    c = sector_cosines(np.asarray(X, dtype=np.float64)[None])[0]
    eq = np.abs(c[:, 0] - c[:, 2]) + np.abs(c[:, 1] - c[:, 3])
    sup = np.abs(c[:, 0] + c[:, 2]) + np.abs(c[:, 1] + c[:, 3])
    return np.where(eq <= sup, 1.0, -1.0)


def isogonal_rows(Xb, signs) -> np.ndarray:
    """(B, 8): ``cos a_1 - s cos a_3`` and ``cos a_2 - s cos a_4`` at each
    central vertex (``s`` of :func:`isogonal_signs`): 0 on isogonal vertices."""
    c = sector_cosines(Xb)
    s = np.asarray(signs)[None, :]
    return np.concatenate([c[:, :, 0] - s * c[:, :, 2], c[:, :, 1] - s * c[:, :, 3]], axis=1)


def straight_rows(Xb, limit) -> np.ndarray:
    """(B, 8): positive where two opposite edges of a central vertex come within
    ``limit`` radians of a straight line (``-cos(limit) - e_k . e_(k+2)``), else 0:
    the barrier against straight hinge lines (a mesh that folds about one
    flexes trivially, and the isogonal rows are drawn to it)."""
    out = []
    for p, nb in CENTRAL_STARS:
        e = _unit(Xb[:, list(nb)] - Xb[:, p:p + 1])
        out.append((e[:, :2] * e[:, 2:]).sum(axis=2))
    rows = -np.cos(limit) - np.concatenate(out, axis=1)
    return np.where(rows.real > 0, rows, 0.0)


def _residuals(Xb, F, n_steps, h, options):
    """Gaps (B, 2 n), barrier rows and (``options.isogonal``) the isogonal rows and
    straight-line barrier of meshes Xb (B, nV, 3)."""
    parts = [closure_gaps(Xb, n_steps, h), _barriers(Xb, F, options)]
    if options.isogonal:
        parts.append(options.isogonal_weight * isogonal_rows(Xb, options.isogonal_signs))
    if options.barrier_straight > 0:
        parts.append(options.straight_weight * straight_rows(Xb, options.barrier_straight))
    return np.concatenate(parts, axis=1)


def _jacobian(Xs, F, n_steps, h, options):
    """d residuals / d coordinates (rows, 48) by complex steps, one mesh of the batch per coordinate."""
    n = Xs.size
    E = np.eye(n).reshape(n, *Xs.shape) * (1j * _COMPLEX_STEP)
    g = _residuals(Xs[None] + E, F, n_steps, h, options)
    return (g.imag / _COMPLEX_STEP).T


#: Truncation levels tried in turn (factors on rank_rtol): a trust region on the min-norm step.
_CUTS = (1.0, 1e2, 1e4, 1e6)


def _descend(Xs, F, n_steps, h, options, J, r, mu):
    """A descent step from ``Xs`` (residuals ``r``, Jacobian ``J``): the first
    admissible trial (module docstring of :class:`ClosureOptions`, ``damping``)
    whose residual norm is smaller.  Returns ``(Xs, r, rank, mu)`` or None."""
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    b = U.T @ r
    nr = float(np.linalg.norm(r))
    if options.damping == "lm":
        trials = [(None, m) for m in mu * 10.0 ** np.arange(0, 14)]
    else:
        trials = [(cut, None) for cut in _CUTS]
    keep = sv > 0
    for cut, m in trials:
        if m is None:
            keep = sv > options.rank_rtol * cut * sv[0]
            coef = np.where(keep, b / np.where(keep, sv, 1.0), 0.0)
            fractions = (1.0, 0.5, 0.25, 0.125, 0.0625)
        else:
            coef = b * sv / (sv ** 2 + m * sv[0] ** 2)
            fractions = (1.0,)
        step = -(Vt.T @ coef).reshape(Xs.shape)
        for t in fractions:
            if not _admissible(Xs + t * step, F, options):
                continue
            rn = _residuals((Xs + t * step)[None], F, n_steps, h, options)[0]
            if np.all(np.isfinite(rn)) and float(np.linalg.norm(rn)) < nr:
                return Xs + t * step, rn, int(keep.sum()), (max(m / 100.0, 1e-24) if m is not None else mu)
    return None


def _n_barriers(F):
    return 4 + 8 * len(F)


def _iso_ok(r, ng, F, options):
    rest = r[ng + _n_barriers(F):]
    return rest.size == 0 or float(np.abs(rest).max()) <= options.goal


def _gauss_newton(Xs, F, n_steps, h, options):
    """Min-norm Gauss-Newton on the gaps (and barrier rows) at fixed steps;
    returns (Xs, gaps, iterations, reason)."""
    r = _residuals(Xs[None], F, n_steps, h, options)[0]
    ng = 2 * n_steps
    it, mu = 0, 1e-20
    while True:
        g = r[:ng]
        if not np.all(np.isfinite(r)):
            return Xs, g, it, "the chain ends inside the stretch"
        gm = float(np.max(np.abs(g)))
        if gm <= options.goal and not np.any(r[ng:ng + _n_barriers(F)]) and _iso_ok(r, ng, F, options):
            return Xs, g, it, ""
        if it >= options.max_iterations:
            return Xs, g, it, f"max iterations: largest gap {gm:.1e}"
        J = _jacobian(Xs, F, n_steps, h, options)
        if not np.all(np.isfinite(J)):
            return Xs, g, it, "the chain of a nearby mesh ends inside the stretch"
        it += 1
        best = _descend(Xs, F, n_steps, h, options, J, r, mu)
        if best is None:
            return Xs, g, it, f"no descent at largest gap {gm:.1e}"
        Xs, r, _, mu = best


#: How many (mesh, stretch) -> (steps, gaps) :func:`_stretch_gaps` remembers.
_STRETCH_MEMO_SIZE = 8


def _stretch_gaps(Xs, length, n, fraction):
    """``(h, gaps)``: the steps of :func:`_stage_steps` and the closure gaps (2 n,) over them.  A pure
    function of its arguments, remembered for the last few meshes: every isogonal start and
    :func:`given_mesh_flexes` measure the given mesh the same way (17 times per interpolation)."""
    Xs = np.ascontiguousarray(Xs, dtype=np.float64)
    h, gaps = _stretch_memo(Xs.shape, Xs.tobytes(), float(length), int(n), float(fraction))
    return h, gaps.copy()


@functools.lru_cache(maxsize=_STRETCH_MEMO_SIZE)
def _stretch_memo(shape, raw, length, n, fraction):
    """:func:`_stretch_gaps` of the mesh with these bytes (an ``lru_cache``: benchmarks/_common.cold_caches
    empties it with the package's other caches, so that a repeated run pays for its first measurement)."""
    Xs = np.frombuffer(raw, dtype=np.float64).reshape(shape)
    h = _stage_steps(Xs, length, n, fraction)
    return h, closure_gaps(Xs, n, h)


def _stage_steps(Xs, length, n, fraction):
    """Steps (back, forward) of a stage: ``length`` each way, cut to
    ``fraction`` of where the chain through ``Xs`` ends."""
    back, fwd = branch_length(Xs, length)
    return _steps_of(back, fwd, length, n, fraction)


def _steps_of(back, fwd, length, n, fraction):
    """:func:`_stage_steps` from the branch lengths ``back``, ``fwd``."""
    hb = (length if back >= length else fraction * back) / n
    hf = (length if fwd >= length else fraction * fwd) / n
    return hb, hf


def make_flexible(X, F, grid_shape, options: ClosureOptions = ClosureOptions(), callback=None) -> ClosureResult:
    """A mesh near ``X`` whose chain closes at ``options.samples`` points
    spread over ``options.half_range`` each way (module docstring): the first,
    shape-only phase of interpolation.  The stretch grows in stages
    (``options.stages``: fractions of the full stretch, each side cut short of
    where the chain ends), each solved from the previous one by Gauss-Newton
    with minimum-norm steps.  The result is the last stage whose largest gap
    is at most ``options.accept`` (its stretch in ``step``).  ``X`` (16, 3)."""
    grid_cells(F, grid_shape)
    X0 = np.asarray(X, dtype=np.float64)
    if options.isogonal and options.isogonal_signs is None:
        options = replace(options, isogonal_signs=tuple(float(v) for v in isogonal_signs(X0)))
    diag = float(np.linalg.norm(X0.max(0) - X0.min(0)))
    Xs = X0 / diag
    n = max(2, options.samples // 2)
    g0 = float(np.nanmax(np.abs(_stretch_gaps(Xs, options.half_range, n, options.range_fraction)[1])))
    total, reason, good = 0, "", None
    for frac in options.stages:
        h = _stage_steps(Xs, options.half_range * frac, n, options.range_fraction)
        if min(h) * n < min(options.min_length, 0.99 * frac * options.half_range):
            reason = f"stretch {frac * options.half_range:.2f} rad: the chain ends within {min(h) * n:.3f} rad"
            break
        Xn, g, it, why = _gauss_newton(Xs, F, n, h, options)
        total += it
        if callback is not None:
            callback(frac, g, it, why)
        gap = float(np.max(np.abs(g))) if np.all(np.isfinite(g)) else np.inf
        if gap <= options.accept and n * (h[0] + h[1]) >= options.accept_length:
            good = (Xn, h, gap)
        if why:
            reason = f"stretch {frac * options.half_range:.2f} rad: {why}"
            if gap > options.accept:
                break
        Xs = Xn
    if good is None:
        return ClosureResult(X0, (0.0, 0.0), n, np.inf, g0, 0.0, total, False, reason or "no stage closed")
    Xs, h, gap = good
    Xout = Xs * diag
    moved = float(np.linalg.norm(Xout - X0, axis=1).max() / diag)
    return ClosureResult(Xout, h, n, gap, g0, moved, total, gap <= options.goal, reason)


# ----------------------------------------------------------------------------- isogonal start

#: Half-angle tangents of the input turns at which each vertex map is sampled (turns 0, +-0.1 rad):
#: close enough that the branch through the mesh is the small root, far enough that the fitted
#: Moebius map is accurate to ~1e-13 (rounding / spacing^2).
_MOBIUS_X = (-np.tan(0.05), 0.0, np.tan(0.05))


def _small_roots(A, Bc, C):
    """Half-angle tangents ``y`` of the root of ``A cos t + B sin t = C`` on the branch through
    ``t = 0``: in ``y = tan(t/2)`` it is ``(C + A) y^2 - 2 B y + (C - A) = 0``, whose small root in the
    stable form is ``(C - A) / (B + sgn(B) sqrt(A^2 + B^2 - C^2))``; nan where no real root.  Analytic."""
    sg = np.where(Bc.real < 0, -1.0, 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):      # no real branch: nan (the caller's test)
        return (C - A) / (Bc + sg * np.sqrt(A * A + Bc * Bc - C * C))


_SAMPLE_VECTORS: dict = {}


def _sample_vectors(x):
    """``(x, V)``: the tangents ``x`` as an array and ``V`` (len(x), 3) the vectors ``v(t) = (1, cos t,
    sin t)`` at their turns ``t = 2 atan x`` (remembered: :func:`_vertex_points` samples the same three)."""
    key = tuple(float(v) for v in np.ravel(x))
    hit = _SAMPLE_VECTORS.get(key)
    if hit is None:
        xa = np.asarray(x, dtype=float)
        turn = 2.0 * np.arctan(xa)
        hit = (xa, np.stack([np.ones_like(turn), np.cos(turn), np.sin(turn)], axis=1))
        if len(_SAMPLE_VECTORS) < 8:
            _SAMPLE_VECTORS[key] = hit
    return hit


def _vertex_points(forms, x):
    """Three points ``(x_j, y_j)`` (each (B, 4, len(x))) of every vertex relation near the mesh,
    in half-angle tangents of its input and output turns: sampled at the tangents ``x`` in whichever
    turn moves less along the chain (slope from the relation's Jacobian at the mesh: ``dE/dt_out =
    G_02 + G_12``, ``dE/dt_in = G_20 + G_21`` at ``t = 0``), the other solved for in closed form
    (:class:`_Forms`: with ``t_in`` given, ``E = (v_in^T G) v(t_out) - c``; :func:`_small_roots`)."""
    G, c = forms.G, forms.c[..., None]
    flat = np.abs((G[..., 0, 2] + G[..., 1, 2]).real) >= np.abs((G[..., 2, 0] + G[..., 2, 1]).real)
    x, V = _sample_vectors(x)
    vG = np.einsum("pi,bkij->bkpj", V, G)                     # v(t_in)^T G at the samples
    Gv = np.einsum("bkij,pj->bkpi", G, V)                     # G v(t_out) at the samples
    y_out = _small_roots(vG[..., 1], vG[..., 2], c - vG[..., 0])
    x_in = _small_roots(Gv[..., 1], Gv[..., 2], c - Gv[..., 0])
    X = np.broadcast_to(x, y_out.shape)
    return np.where(flat[..., None], X, x_in), np.where(flat[..., None], y_out, X)


def mobius_closure_rows(Xb, forms=None) -> np.ndarray:
    """(B, 3): how far the composition of the four vertex maps, each replaced by
    the Moebius map ``y = (a x + b) / (c x + d)`` through three of its points
    (:data:`_MOBIUS_X`), is from the identity: ``(P_12, P_21, P_11 - P_22) / |P|``
    of the product ``P``.  On isogonal vertices the vertex maps are Moebius maps
    (module docstring, "Isogonal start"), so these rows vanish iff the chain
    closes: three conditions instead of the whole gap function.  The four
    vertices and three points in one batch (:func:`_vertex_points`).  ``forms``: the meshes'
    :class:`_Forms` when the caller has them."""
    return _closure_of(_vertex_maps(_Forms.of_meshes(Xb) if forms is None else forms))


def _vertex_maps(forms):
    """(B, 4, 2, 2): the Moebius map ``[[a, b], [c, d]]`` of each vertex relation (unit Frobenius
    norm) through its three points (:func:`_vertex_points`); each relation's map depends on its own
    form only (:func:`_stepped_mobius_rows` relies on it)."""
    xs, y = _vertex_points(forms, _MOBIUS_X)
    M = _stack([xs, np.ones_like(y), -xs * y, -y], -1)                      # (B, 4, 3, 4)
    with np.errstate(invalid="ignore"):
        cols = _det(np.moveaxis(M[..., _MINOR_COLUMNS], 3, 2)) * _MINOR_SIGNS   # (B, 4, 4)
    Mk = cols.reshape(cols.shape[:2] + (2, 2))                               # [[a, b], [c, d]] per vertex
    return Mk / np.sqrt(np.sum(Mk * Mk, axis=(2, 3)))[..., None, None]


def _closure_of(Mk):
    """The rows of :func:`mobius_closure_rows` from the vertex maps Mk (B, 4, 2, 2)."""
    P = Mk[:, 3] @ (Mk[:, 2] @ (Mk[:, 1] @ Mk[:, 0]))
    n = np.sqrt(np.sum(P * P, axis=(1, 2)))
    return _stack([P[:, 0, 1], P[:, 1, 0], P[:, 0, 0] - P[:, 1, 1]], 1) / n[:, None]


def _isogonal_residuals(Xb, F, options, closing, barriers: bool = True, pre=None):
    """Rows of the isogonal start: the isogonal rows, the barriers (corner
    angles, straight hinge lines), and with ``closing`` the Moebius closure rows.
    ``barriers`` False: the corner-angle and rate barrier rows 0 (for a caller
    that knows none is active).  ``pre``: ``(sums, forms, tau)`` of these meshes
    (:func:`_admissible_parts`), not computed again."""
    sums, forms, tau = pre if pre is not None else (None, None, None)
    bar = (_barriers(Xb, F, options, sums, tau) if barriers
           else np.zeros((Xb.shape[0], _n_barriers(F)), dtype=Xb.dtype))
    parts = [options.isogonal_weight * isogonal_rows(Xb, options.isogonal_signs), bar]
    if options.barrier_straight > 0:
        parts.append(options.straight_weight * straight_rows(Xb, options.barrier_straight))
    if closing:
        parts.append(mobius_closure_rows(Xb, forms))
    return np.concatenate(parts, axis=1)


#: Isogonal rows ahead of the barrier rows in :func:`_isogonal_residuals` (two per central vertex).
_ISOGONAL_ROWS = 8
#: Coordinates of the 4 x 4 grid's vertices other than its four corners: the isogonal, straight-line and
#: Moebius rows depend on these only (the corners enter only the corner-angle barriers).
_CHAIN_COORDS = np.array([3 * v + k for v in range(16) if v not in (0, 3, 12, 15) for k in range(3)])


def _rows_jacobian(Xs, r, F, options, closing):
    """d rows / d coordinates (rows, 48) of :func:`_isogonal_residuals` at ``Xs`` (rows ``r``) by
    complex steps, one mesh of the batch per coordinate.  Where no barrier row is active at ``Xs``,
    the barrier rows and their derivatives are 0 (a complex step keeps the real parts, so the same
    rows are inactive) and the other rows do not depend on the four corner vertices: then only the
    36 other coordinates are stepped, with the barrier rows left 0 -- the same numbers (a coordinate
    that enters no row has an exactly zero complex step; tests/test_closure_starts.py)."""
    n = Xs.size
    E = np.eye(n).reshape(n, *Xs.shape) * (1j * _COMPLEX_STEP)
    if np.any(r[_ISOGONAL_ROWS:_ISOGONAL_ROWS + _n_barriers(F)]):
        return (_isogonal_residuals(Xs[None] + E, F, options, closing).imag / _COMPLEX_STEP).T
    J = np.zeros((r.size, n))
    rows = _isogonal_residuals(Xs[None] + E[_CHAIN_COORDS], F, options, False, barriers=False)
    if closing:
        rows = np.concatenate([rows, _stepped_mobius_rows(Xs)], axis=1)
    J[:, _CHAIN_COORDS] = (rows.imag / _COMPLEX_STEP).T
    return J


def _relation_coordinates():
    """Per vertex relation, the set of mesh coordinates its form reads (:meth:`_Forms.of_meshes`: the
    axes of its two edge faces, its vertex and its two outer vertices)."""
    out = []
    for k in range(4):
        verts = {int(_AXIS_FROM[_FACE_IN[k]]), int(_AXIS_TO[_FACE_IN[k]]), int(_AXIS_FROM[_FACE_OUT[k]]),
                 int(_AXIS_TO[_FACE_OUT[k]]), int(_VERTEX[k]), int(_OUTER_IN[k]), int(_OUTER_OUT[k])}
        out.append({3 * v + j for v in verts for j in range(3)})
    return out


def _colouring():
    """Complex-step meshes for the Moebius rows' Jacobian: ``steps`` (M, 48) (row 0 no step) stepping
    several coordinates at once where the relations they enter are disjoint, and ``source`` (36, 4):
    for each of :data:`_CHAIN_COORDS` and each relation, the row whose mesh carries that coordinate's
    step in that relation (0 where the coordinate does not enter it).  Greedy, the coordinates that
    enter most relations first: 36 coordinates in 15 meshes (the four central vertices' coordinates
    enter three relations each, the outer vertices' one)."""
    rel = _relation_coordinates()
    used, members = [], []
    source = np.zeros((len(_CHAIN_COORDS), 4), dtype=np.int64)
    enters = [{k for k in range(4) if int(c) in rel[k]} for c in _CHAIN_COORDS]
    for i in sorted(range(len(_CHAIN_COORDS)), key=lambda i: -len(enters[i])):
        c, ks = _CHAIN_COORDS[i], enters[i]
        for m, u in enumerate(used):
            if not (u & ks):
                break
        else:
            m = len(used)
            used.append(set())
            members.append([])
        used[m] |= ks
        members[m].append(int(c))
        for k in ks:
            source[i, k] = m + 1
    steps = np.zeros((len(used) + 1, 48))
    for m, cs in enumerate(members):
        steps[m + 1, cs] = 1.0
    return steps, source


_COLOUR_STEPS, _COLOUR_SOURCE = _colouring()


def _stepped_mobius_rows(Xs):
    """``mobius_closure_rows(Xs[None] + E[_CHAIN_COORDS])`` (E the complex steps of
    :func:`_rows_jacobian`), the same numbers from 16 meshes instead of 36: a vertex relation's map
    (:func:`_vertex_maps`) reads only its own coordinates, so the maps of a mesh stepped in several
    coordinates that enter disjoint relations are each that of the mesh stepped in one
    (:func:`_colouring`; a relation no step enters is that of the unstepped mesh, row 0), and only
    the product of the four maps is formed per coordinate.  The Moebius rows were 70 % of the closing
    stage's Jacobian (notes/close7.md)."""
    Xm = Xs[None] + (_COLOUR_STEPS * (1j * _COMPLEX_STEP)).reshape(-1, *Xs.shape)
    maps = _vertex_maps(_Forms.of_meshes(Xm))                               # (16, 4, 2, 2)
    return _closure_of(maps[_COLOUR_SOURCE, np.arange(4)])


#: True: :func:`_step_basis` takes the SVD of the rows that can be non-zero only (:func:`_active_jacobian`,
#: 17a's closure start 232 -> 185 ms, notes/close8.md); False (the default): the SVD of the whole
#: complex-step Jacobian (:func:`_rows_jacobian`), the code before close8 (tests compare the two).  Off
#: because it moves 17a's flexible mesh by rounding (6e-8 relative), and Table 1's rows 17b / 17c refine
#: that mesh: their capped Voss fits, chaotic in rounding (notes/vjac8.md), land elsewhere -- 17c's Voss net
#: 9.497e-2 -> 9.716e-2, which does not certify, so the route takes the translational net 1.33e-1 at N = 14
#: (2.1 -> 5.8 s CPU; the lead, eighth session).
_ACTIVE_ROWS = False


def _isogonal_jacobian(Xs, signs):
    """d :func:`isogonal_rows` / d coordinates (8, 16, 3) at one mesh ``Xs`` (16, 3), analytic: the
    derivative of ``c = e_a . e_b`` (unit edges ``e = d / |d|`` of a central vertex) is ``(e_b - c e_a)
    / |d_a|`` along the edge ``d_a`` and ``(e_a - c e_b) / |d_b|`` along ``d_b``; the centre moves both
    edges.  Equal to the complex step (:func:`_rows_jacobian`) to rounding (tests/test_closure_active.py)."""
    d = Xs[_STAR_NEIGHBOURS] - Xs[_STAR_CENTRES][:, None]                     # (4 stars, 4 edges, 3)
    ln = np.sqrt((d * d).sum(axis=2))[..., None]
    e = d / ln
    en = e[:, _NEXT_NEIGHBOUR]
    c = (e * en).sum(axis=2)[..., None]                                       # angle k: edges k, k + 1
    ga = (en - c * e) / ln                                                   # d c_k / d edge k
    gb = (e - c * en) / ln[:, _NEXT_NEIGHBOUR]                                # d c_k / d edge k + 1
    sg = -np.asarray(signs, dtype=np.float64)[:, None]
    # rows 0-3: c_0 - s c_2 (edges 0, 1 | 2, 3); rows 4-7: c_1 - s c_3 (edges 1, 2 | 3, 0), per star
    W = np.concatenate([np.stack([ga[:, 0], gb[:, 0], sg * ga[:, 2], sg * gb[:, 2]], axis=1),
                        np.stack([sg * gb[:, 3], ga[:, 1], gb[:, 1], sg * ga[:, 3]], axis=1)])   # (8, 4, 3)
    J = np.zeros((8, 16, 3))
    rows = np.arange(8)
    J[rows[:, None], np.concatenate([_STAR_NEIGHBOURS] * 2)] = W
    J[rows, np.concatenate([_STAR_CENTRES] * 2)] = -W.sum(axis=1)
    return J


def _active_jacobian(Xs, r, F, options, closing):
    """``(rows, J_a)``: the indices of the rows of :func:`_isogonal_residuals` at ``Xs`` (rows ``r``)
    that can have a non-zero derivative, and their derivatives (len(rows), 36) along
    :data:`_CHAIN_COORDS` -- or None where :func:`_rows_jacobian`'s general case holds (a barrier row
    active, or the straight-line barrier on).  Where no barrier row is active, :func:`_rows_jacobian`'s
    matrix is zero but on the 8 isogonal rows and (``closing``) the 3 Moebius rows, and zero on the four
    corner vertices' coordinates: the isogonal rows' derivatives analytic here (:func:`_isogonal_jacobian`),
    the Moebius rows' the same complex steps (:func:`_stepped_mobius_rows`)."""
    if options.barrier_straight > 0 or np.any(r[_ISOGONAL_ROWS:_ISOGONAL_ROWS + _n_barriers(F)]):
        return None
    Ja = options.isogonal_weight * _isogonal_jacobian(Xs, options.isogonal_signs).reshape(8, -1)[:, _CHAIN_COORDS]
    if not closing:
        return np.arange(_ISOGONAL_ROWS), Ja
    Jm = (_stepped_mobius_rows(Xs).imag / _COMPLEX_STEP).T                    # (3, 36)
    rows = np.concatenate([np.arange(_ISOGONAL_ROWS), np.arange(r.size - 3, r.size)])
    return rows, np.concatenate([Ja, Jm])


def _step_basis(Xs, r, F, options, closing):
    """``(sv, Vt, b)`` for :class:`_TrialSteps`: the SVD ``J = U diag(sv) Vt`` of the rows' Jacobian at
    ``Xs`` and ``b = U^T r``; None where the Jacobian is not finite.  With :data:`_ACTIVE_ROWS`, the SVD of
    the rows and columns that can be non-zero only (:func:`_active_jacobian`: 8-11 of 84-87 rows, 36 of 48
    columns; Vt padded with zero columns): the same singular values and right vectors up to rounding at a
    fifth of the LAPACK time (notes/close8.md); the dropped rows of ``r`` are zero barrier rows, which ``U``
    does not reach."""
    act = _active_jacobian(Xs, r, F, options, closing) if _ACTIVE_ROWS else None
    if act is None:
        J = _rows_jacobian(Xs, r, F, options, closing)
        if not np.all(np.isfinite(J)):
            return None
        U, sv, Vt = np.linalg.svd(J, full_matrices=False)
        return sv, Vt, U.T @ r
    rows, Ja = act
    if not np.all(np.isfinite(Ja)):
        return None
    U, sv, Va = np.linalg.svd(Ja, full_matrices=False)
    Vt = np.zeros((sv.size, Xs.size))
    Vt[:, _CHAIN_COORDS] = Va
    return sv, Vt, U.T @ r[rows]


def _solve_rows(Xs, F, options, closing, origin=None):
    """Min-norm Gauss-Newton (truncated SVD, backtracking) on the rows of
    :func:`_isogonal_residuals`; returns (Xs, largest row, iterations, reason).
    ``origin``: the mesh (scaled as ``Xs``) that ``options.max_move`` is measured from."""
    r = _isogonal_residuals(Xs[None], F, options, closing)[0]
    for it in range(options.max_iterations + 1):
        if not np.all(np.isfinite(r)):
            return Xs, np.inf, it, "a vertex map has no real branch at the mesh"
        rm = float(np.abs(r).max())
        if rm <= options.goal:
            return Xs, rm, it, ""
        if origin is not None and float(np.linalg.norm(Xs - origin, axis=1).max()) > options.max_move:
            return Xs, rm, it, f"moved farther than {options.max_move:.3f} bbox diagonals"
        if it == options.max_iterations:
            break
        basis = _step_basis(Xs, r, F, options, closing)
        if basis is None:
            return Xs, rm, it, "a vertex map of a nearby mesh has no real branch"
        sv, Vt, b = basis
        nr = float(np.linalg.norm(r))
        best = _first_descent(Xs, _TrialSteps(Xs.shape, options, sv, Vt, b), F, options, closing, nr)
        if best is None:
            return Xs, rm, it, f"no descent at largest row {rm:.1e}"
        Xs, r = best
    return Xs, rm, options.max_iterations, f"max iterations: largest row {rm:.1e}"


#: Isogonal rows at most this fraction of the Moebius rows for :func:`_hopeless` (the vertex maps are
#: then Moebius maps to well within the distance of their composition from the identity).
_HOPELESS_ISO_FRACTION = 1e-2


def _hopeless(Xs, signs) -> bool:
    """True when the chain of ``Xs`` cannot close to CLOSURE_ISOGONAL_GAP, judged from its rows alone:
    its central vertices isogonal (rows of ``signs`` at most :data:`_HOPELESS_ISO_FRACTION` of the
    Moebius rows) and the composed vertex map farther than CLOSURE_HOPELESS_ROWS from the identity
    (numeric.tolerances explains the margin).  Undecided (nan rows, a vertex map without a real branch):
    False, the chain is traced."""
    iso = float(np.abs(isogonal_rows(Xs[None], signs)).max())
    with np.errstate(invalid="ignore"):
        mob = float(np.abs(mobius_closure_rows(Xs[None])).max())
    return bool(np.isfinite(iso) and np.isfinite(mob) and mob > CLOSURE_HOPELESS_ROWS
                and iso <= _HOPELESS_ISO_FRACTION * mob)


def make_isogonal_flexible(X, F, grid_shape, options: ClosureOptions = ClosureOptions(),
                           measure_all: bool = True) -> ClosureResult:
    """A flexible mesh near ``X`` with isogonal central vertices (module
    docstring, "Isogonal start"): the vertices moved least-norm onto
    isogonality (opposite sector angles equal, or supplementary, per vertex
    whichever is nearer), then with the Moebius closure rows added, then the
    chain's closure gaps measured over ``options.half_range`` each way (cut to
    ``range_fraction`` of where the chain ends) as :func:`make_flexible` reports
    them.  ``X`` (16, 3).  ``measure_all`` False measures only as far as
    :func:`isogonal_start`'s decision needs: a start whose Gauss-Newton stopped
    short where its rows say the chain cannot close (:func:`_hopeless`) is
    returned untraced (gap inf, stretch 0), and the gaps are traced only up to
    the first above CLOSURE_ISOGONAL_GAP (gap inf then): the two traces of the
    measurement were a third of a failed start's time (17a of
    benchmarks/flex_table1.py: 10 failed starts before the one that closes)."""
    solved = _isogonal_solve(X, F, grid_shape, options, measure_all)
    return solved if isinstance(solved, ClosureResult) else _isogonal_measure([solved], measure_all)[0]


@dataclass(frozen=True)
class _Solved:
    """An isogonal start after its Gauss-Newton stages, before its chain is traced
    (:func:`_isogonal_solve`, :func:`_isogonal_measure`): the given mesh ``X0``, the solved mesh ``Xs``
    (over the bbox diagonal ``diag``), samples per side ``n``, the given mesh's gap ``g0``, the stages'
    iterations, why they stopped, the sign pattern (text) and the largest row at the end."""

    X0: np.ndarray
    Xs: np.ndarray
    diag: float
    n: int
    g0: float
    it1: int
    it2: int
    why: str
    signs: str
    rows: float
    options: ClosureOptions


def _isogonal_solve(X, F, grid_shape, options, measure_all):
    """The Gauss-Newton stages of :func:`make_isogonal_flexible`: a :class:`_Solved` to trace, or
    (``measure_all`` False, :func:`_hopeless`) the refused start's untraced ClosureResult."""
    X0, Xs, diag, n, g0, options = _solve_prologue(X, F, grid_shape, options)
    origin = Xs.copy()
    Xs, rm, it1, why = _solve_rows(Xs, F, options, closing=False, origin=origin)
    it2 = 0
    if not why:
        Xs, rm, it2, why = _solve_rows(Xs, F, options, closing=True, origin=origin)
    return _solve_epilogue(X0, Xs, diag, n, g0, it1, it2, why, rm, options, measure_all)


def _solve_prologue(X, F, grid_shape, options):
    """What :func:`_isogonal_solve` prepares before its Gauss-Newton stages: ``(X0, Xs, diag, n, g0,
    options)`` (the given mesh, it over its bbox diagonal, the samples per side, the given mesh's gap,
    the options with the sign pattern filled in)."""
    grid_cells(F, grid_shape)
    X0 = np.asarray(X, dtype=np.float64)
    if options.isogonal_signs is None:
        options = replace(options, isogonal_signs=tuple(float(v) for v in isogonal_signs(X0)))
    diag = float(np.linalg.norm(X0.max(0) - X0.min(0)))
    Xs = X0 / diag
    n = max(2, options.samples // 2)
    g0 = float(np.nanmax(np.abs(_stretch_gaps(Xs, options.half_range, n, options.range_fraction)[1])))
    return X0, Xs, diag, n, g0, options


def _solve_epilogue(X0, Xs, diag, n, g0, it1, it2, why, rm, options, measure_all):
    """:func:`_isogonal_solve`'s result after its Gauss-Newton stages: a :class:`_Solved`, or the refused
    start's untraced ClosureResult (``measure_all`` False, :func:`_hopeless`)."""
    signs = "".join("+" if v > 0 else "-" for v in options.isogonal_signs)
    if why and not measure_all and _hopeless(Xs, options.isogonal_signs):
        Xout = Xs * diag
        moved = float(np.linalg.norm(Xout - X0, axis=1).max() / diag)
        return ClosureResult(Xout, (0.0, 0.0), n, np.inf, g0, moved, it1 + it2, False,
                             f"isogonal start {signs} (Gauss-Newton {it1} + {it2}): {why}; "
                             "its rows say the chain cannot close (not traced)")
    return _Solved(X0, Xs, diag, n, g0, it1, it2, why, signs, rm, options)


def _isogonal_measure(solved, measure_all):
    """The ClosureResults of :func:`make_isogonal_flexible` for a list of :class:`_Solved` (any sign
    patterns and inputs with one ``n`` and stretch): their chains' branch lengths and closure gaps
    traced in one batch each (``_trace(..., each=True)``: every start's numbers as traced alone; one
    start's trace is Python-call bound, measured: 11 ms alone, 14.5 ms for 8 together)."""
    if not solved:
        return []
    o, n = solved[0].options, solved[0].n
    assert all(s.n == n and s.options.half_range == o.half_range and s.options.range_fraction == o.range_fraction
               for s in solved)
    Xb = np.stack([s.Xs for s in solved])
    H = np.array([_steps_of(b, f, o.half_range, n, o.range_fraction)
                  for b, f in _branch_lengths(Xb, o.half_range)])
    _, gaps = _trace(Xb, n, H, stop_above=None if measure_all else CLOSURE_ISOGONAL_GAP, each=True)
    gaps = np.delete(gaps, n, axis=1)
    out = []
    for s, h, g in zip(solved, H, gaps):
        h = (float(h[0]), float(h[1]))
        gap = float(np.max(np.abs(g))) if np.all(np.isfinite(g)) else np.inf
        why = s.why
        if why or n * (h[0] + h[1]) < s.options.accept_length:
            why = why or f"the chain of the isogonal mesh ends within {n * min(h):.3f} rad"
        Xout = s.Xs * s.diag
        moved = float(np.linalg.norm(Xout - s.X0, axis=1).max() / s.diag)
        out.append(ClosureResult(Xout, h, n, gap, s.g0, moved, s.it1 + s.it2, gap <= s.options.goal and not why,
                                 f"isogonal start {s.signs} (Gauss-Newton {s.it1} + {s.it2})"
                                 + (f": {why}" if why else "")))
    return out


def isogonal_sign_patterns(X):
    """The 16 isogonal variants (a sign per central vertex, :func:`isogonal_rows`),
    nearest to ``X`` first (sum of the absolute isogonal rows at ``X``)."""
    import itertools
    X = np.asarray(X, dtype=np.float64)
    pats = [tuple(p) for p in itertools.product((1.0, -1.0), repeat=4)]
    return sorted(pats, key=lambda p: float(np.abs(isogonal_rows(X[None], p)).sum()))


def isogonal_projections(X, F, grid_shape, options: ClosureOptions = ClosureOptions()):
    """``[(moved, signs), ...]`` for the 16 sign patterns, nearest first: ``moved``
    the largest vertex move (over the bbox diagonal) of the least-norm Gauss-Newton
    projection of ``X`` onto the isogonal rows of ``signs`` (the first stage of
    :func:`make_isogonal_flexible`, ~0.02 s each; inf when it fails).  A mesh of
    the pattern whose chain closes lies on that set, so its move is at least the
    projection's (to the accuracy of the least-norm steps: measured on seed 4 of
    benchmarks/interpolate_rate.py, projections 0.030-0.051, closing meshes of the
    same patterns 0.042-0.21): a lower bound that orders and prunes the starts
    (qmm.pipelines.interpolation)."""
    grid_cells(F, grid_shape)
    X0 = np.asarray(X, dtype=np.float64)
    Xs = X0 / float(np.linalg.norm(X0.max(0) - X0.min(0)))
    out = []
    for signs in isogonal_sign_patterns(X0):
        o = replace(options, isogonal_signs=tuple(signs), max_iterations=max(40, options.max_iterations))
        Y, _, _, why = _solve_rows(Xs, F, o, closing=False)
        out.append((np.inf if why else float(np.linalg.norm(Y - Xs, axis=1).max()), tuple(signs)))
    return sorted(out, key=lambda t: t[0])


def given_mesh_flexes(X, F, grid_shape, options: ClosureOptions = ClosureOptions()):
    """The ClosureResult of ``X`` itself ("the given mesh flexes", moved 0) when
    its chain closes to CLOSURE_ISOGONAL_GAP over at least ``options.accept_length``;
    else None."""
    grid_cells(F, grid_shape)
    X0 = np.asarray(X, dtype=np.float64)
    diag = float(np.linalg.norm(X0.max(0) - X0.min(0)))
    n = max(2, options.samples // 2)
    h, g = _stretch_gaps(X0 / diag, options.half_range, n, options.range_fraction)
    if np.all(np.isfinite(g)) and float(np.abs(g).max()) <= CLOSURE_ISOGONAL_GAP and n * sum(h) >= options.accept_length:
        return ClosureResult(X0, h, n, float(np.abs(g).max()), float(np.abs(g).max()), 0.0, 0, True,
                             "the given mesh flexes")
    return None


def isogonal_start(X, F, grid_shape, signs, damping: str = "truncate", options: ClosureOptions = ClosureOptions()):
    """The isogonal start of sign pattern ``signs`` with ``damping`` ("truncate"
    or "lm"; at least 40 iterations per stage) when its chain's own gap is at
    most CLOSURE_ISOGONAL_GAP over at least ``options.accept_length``
    (ClosureResult, ``converged``); else None.  A start whose Gauss-Newton stops
    where its rows say the chain cannot close is refused without tracing the
    chain (:func:`_hopeless`: the same refusals, measured in notes/flex6.md)."""
    r = make_isogonal_flexible(X, F, grid_shape, _start_options(options, signs, damping), measure_all=False)
    return _accepted(r, damping, options)


def _start_options(options, signs, damping):
    """The options of :func:`isogonal_start`'s pattern ``signs`` and ``damping``."""
    return replace(options, isogonal_signs=tuple(signs), damping=damping, max_iterations=max(40, options.max_iterations))


def _accepted(r, damping, options):
    """``r`` marked converged when :func:`isogonal_start` accepts it, else None."""
    if r.gap <= CLOSURE_ISOGONAL_GAP and r.n_steps * (r.step[0] + r.step[1]) >= options.accept_length:
        return replace(r, converged=True, reason=r.reason.replace("isogonal start", f"isogonal start ({damping})", 1))
    return None


#: :func:`_isogonal_starts` traces the deferred starts together once this many wait, or once a start's
#: Gauss-Newton ends with its largest row at most :data:`_PROMISING_ROWS` (likely to close: measured,
#: notes/flex6.md, the accepted starts end at rows <= 1.1e-11, the refused ones that are traced at
#: >= 2e-8).  Only the schedule: a start deferred behind one that closes costs its Gauss-Newton for nothing.
_DEFERRED_STARTS = 8
_PROMISING_ROWS = 1e-9


def _isogonal_starts(X, F, grid_shape, patterns, damping, options):
    """``(signs, isogonal_start(X, F, grid_shape, signs, damping, options))`` for each of ``patterns``
    in order (a generator), with the same numbers: each start's Gauss-Newton alone, the chains of the
    starts that need tracing traced together (:func:`_isogonal_measure`) when :data:`_DEFERRED_STARTS`
    wait or one looks likely to close (:data:`_PROMISING_ROWS`) -- a refused start's trace is Python-call
    bound (11 ms of 17a's ~25 ms per start; 8 together 14.5 ms, notes/close7.md)."""
    queue, waiting = [], []
    for k, signs in enumerate(patterns):
        solved = _isogonal_solve(X, F, grid_shape, _start_options(options, signs, damping), measure_all=False)
        if isinstance(solved, _Solved):
            queue.append((signs, len(waiting)))
            waiting.append(solved)
        else:
            queue.append((signs, solved))
        last = k == len(patterns) - 1
        if last or (waiting and (len(waiting) >= _DEFERRED_STARTS or
                                 (isinstance(solved, _Solved) and solved.rows <= _PROMISING_ROWS))):
            measured = _isogonal_measure(waiting, measure_all=False)
            for sg, r in queue:
                yield sg, _accepted(measured[r] if isinstance(r, int) else r, damping, options)
            queue, waiting = [], []


# ----------------------------------------------------------------------------- the starts in lockstep

#: True: :func:`flexible_candidates` runs the isogonal starts' Gauss-Newton stages in lockstep
#: (:func:`_lockstep_starts`: every unfinished start's residuals, Jacobian, SVD and trial points in one
#: batch per iteration); False: one start at a time (:func:`_isogonal_starts`).  The same numbers bit for
#: bit (each start's arithmetic as alone: tests/test_closure_lockstep.py), fewer Python calls.
_LOCKSTEP = True
#: Starts in flight at once in :func:`_lockstep_starts` (the next pattern enters when one finishes).  Only
#: the schedule: starts taken beyond the first accepted one cost their Gauss-Newton for nothing (measured on
#: 17a, 22 and six random skew 3x3: 4 in flight balances the batches' fixed cost, ~1 ms of Python calls per
#: iteration, against the wasted starts' ~0.5 ms each per iteration; notes/close9.md).
_LOCKSTEP_WIDTH = 4
_COLOUR_MESH_STEPS = (_COLOUR_STEPS * (1j * _COMPLEX_STEP)).reshape(-1, 16, 3)
#: The isogonal rows' complex steps from the same coloured meshes: row ``k`` and ``4 + k`` are of star ``k``
#: (:data:`CENTRAL_STARS`), which reads the coordinates of vertex relation ``k`` (the same five vertices), so
#: coordinate ``i``'s step in row ``r`` is carried by mesh ``_COLOUR_SOURCE[i, r % 4]`` (0: the unstepped
#: mesh, whose star ``k`` is that of every mesh stepped outside it: the same numbers).
_ISO_SOURCE = _COLOUR_SOURCE[:, np.arange(8) % 4]
assert all({3 * v + j for v in (p,) + nb for j in range(3)} == rel
           for (p, nb), rel in zip(CENTRAL_STARS, _relation_coordinates()))


class _Start:
    """One isogonal start's Gauss-Newton state in :func:`_lockstep_starts`: the stages of
    :func:`_isogonal_solve` (:func:`_solve_rows` with ``closing`` False, then True) as a state machine,
    :meth:`check` the top of :func:`_solve_rows`' loop.  ``r`` None: the rows of a new stage are due
    (``head``: the isogonal and barrier rows at the same mesh, kept from the stage before)."""

    def __init__(self, k, X, F, grid_shape, options):
        self.k = k
        self.X0, self.Xs, self.diag, self.n, self.g0, self.options = _solve_prologue(X, F, grid_shape, options)
        self.signs = np.asarray(self.options.isogonal_signs, dtype=np.float64)
        self.origin = self.Xs.copy()
        self.closing, self.r, self.head, self.it, self.it1, self.it2 = False, None, None, 0, 0, 0
        self.rm, self.why, self.done = np.inf, "", False

    def check(self) -> bool:
        """The checks at the top of an iteration; True when the start takes a step."""
        r, o = self.r, self.options
        if not np.all(np.isfinite(r)):
            return self.end(np.inf, "a vertex map has no real branch at the mesh")
        self.rm = rm = float(np.abs(r).max())
        if rm <= o.goal:
            return self.end(rm, "")
        if float(np.linalg.norm(self.Xs - self.origin, axis=1).max()) > o.max_move:
            return self.end(rm, f"moved farther than {o.max_move:.3f} bbox diagonals")
        if self.it == o.max_iterations:
            return self.end(rm, f"max iterations: largest row {rm:.1e}")
        return True

    def end(self, rm, why) -> bool:
        """The stage stops (``why`` empty: converged); the closing stage follows a converged projection."""
        self.rm, self.why = rm, why
        if not self.closing and not why:
            self.closing, self.head, self.r, self.it1, self.it = True, self.r, None, self.it, 0
            return False
        if self.closing:
            self.it2 = self.it
        else:
            self.it1 = self.it
        self.done = True
        return False

    def result(self):
        """:func:`_isogonal_solve`'s answer (a :class:`_Solved` or the untraced refusal)."""
        return _solve_epilogue(self.X0, self.Xs, self.diag, self.n, self.g0, self.it1, self.it2, self.why,
                               self.rm, self.options, measure_all=False)


def _isogonal_rows_of(Xb, S):
    """:func:`isogonal_rows` with a sign pattern per mesh, S (B, 4): the same arithmetic."""
    c = sector_cosines(Xb)
    return np.concatenate([c[:, :, 0] - S * c[:, :, 2], c[:, :, 1] - S * c[:, :, 3]], axis=1)


def _rows_of(Xb, F, options, S, closing, pre=None):
    """:func:`_isogonal_residuals` of meshes Xb (B, nV, 3) with sign patterns S (B, 4) and a ``closing``
    flag (B,) per mesh, as one batch: ``(head, R)``, head (B, 8 + barriers) and R the rows of the closing
    meshes with their Moebius rows ((C, head + 3), C = closing.sum()) -- each row as
    :func:`_isogonal_residuals` of that mesh alone (no straight-line barrier: the caller's)."""
    sums, forms, tau = pre if pre is not None else (None, None, None)
    head = np.concatenate([options.isogonal_weight * _isogonal_rows_of(Xb, S),
                           _barriers(Xb, F, options, sums, tau)], axis=1)
    ci = np.flatnonzero(closing)
    if ci.size == 0:
        return head, None
    if ci.size < Xb.shape[0]:
        Xb, forms = Xb[ci], None if forms is None else _Forms(forms.G[ci], forms.c[ci])
    return head, np.concatenate([head[ci], mobius_closure_rows(Xb, forms)], axis=1)


def _split_rows(head, R, closing):
    """Per mesh its rows (a view of ``head`` or of ``R``, :func:`_rows_of`)."""
    out, j = [], 0
    for i, c in enumerate(closing):
        if c:
            out.append(R[j])
            j += 1
        else:
            out.append(head[i])
    return out


def _fill_rows(starts, F):
    """The rows of the starts whose new stage begins (``r`` None) at their meshes, one batch; a closing
    stage keeps its isogonal and barrier rows from the stage before (the same mesh: the same numbers)."""
    o = starts[0].options
    keep = [st for st in starts if st.head is not None]
    new = [st for st in starts if st.head is None]
    if new:
        head, R = _rows_of(np.stack([st.Xs for st in new]), F, o, np.stack([st.signs for st in new]),
                           np.array([st.closing for st in new]))
        for st, r in zip(new, _split_rows(head, R, [st.closing for st in new])):
            st.r = r
    if keep:
        mob = mobius_closure_rows(np.stack([st.Xs for st in keep]))
        for st, m in zip(keep, mob):
            st.r, st.head = np.concatenate([st.head, m]), None


def _jacobians_of(starts, F):
    """:func:`_rows_jacobian` of each start at its mesh, the starts with no active barrier row in one
    batch (their 36 complex-step meshes each; the closing ones' Moebius rows from their 16 coloured meshes,
    :func:`_stepped_mobius_rows`), the others one by one (the general case)."""
    nb = _n_barriers(F)
    out = [None] * len(starts)
    plain = []
    for i, st in enumerate(starts):
        if np.any(st.r[_ISOGONAL_ROWS:_ISOGONAL_ROWS + nb]):
            out[i] = _rows_jacobian(st.Xs, st.r, F, st.options, st.closing)
        else:
            plain.append(i)
    if not plain:
        return out
    o = starts[0].options
    Xp = np.stack([starts[i].Xs for i in plain])
    Xc = (Xp[:, None] + _COLOUR_MESH_STEPS[None]).reshape(-1, 16, 3)         # (P * 16, 16, 3)
    S = np.repeat(np.stack([starts[i].signs for i in plain]), len(_COLOUR_MESH_STEPS), axis=0)
    iso = (o.isogonal_weight * _isogonal_rows_of(Xc, S)).reshape(len(plain), -1, 8)
    iso = iso[:, _ISO_SOURCE, np.arange(8)].imag / _COMPLEX_STEP                 # (P, 36, 8)
    ci = [j for j, i in enumerate(plain) if starts[i].closing]
    if ci:
        Xm = Xc.reshape((len(plain), -1, 16, 3))[ci].reshape(-1, 16, 3)
        maps = _vertex_maps(_Forms.of_meshes(Xm)).reshape((len(ci), -1) + (4, 2, 2))
        mob = _closure_of(maps[:, _COLOUR_SOURCE, np.arange(4)].reshape(-1, 4, 2, 2))
        mob = (mob.imag / _COMPLEX_STEP).reshape(len(ci), -1, 3)
    m = 0
    for j, i in enumerate(plain):
        st = starts[i]
        J = np.zeros((st.r.size, 48))
        J[:_ISOGONAL_ROWS, _CHAIN_COORDS] = iso[j].T
        if st.closing:
            J[-3:, _CHAIN_COORDS] = mob[m].T
            m += 1
        out[i] = J
    return out


def _bases_of(starts, F):
    """:func:`_step_basis` of each start (None where its Jacobian is not finite); the SVDs of the
    Jacobians of one shape in one stacked call (LAPACK's gesdd per matrix: the same numbers)."""
    Js = _jacobians_of(starts, F)
    out = [None] * len(starts)
    groups = {}
    for i, J in enumerate(Js):
        if np.all(np.isfinite(J)):
            groups.setdefault(J.shape, []).append(i)
    for idx in groups.values():
        U, sv, Vt = np.linalg.svd(np.stack([Js[i] for i in idx]), full_matrices=False)
        for j, i in enumerate(idx):
            out[i] = (sv[j], Vt[j], U[j].T @ starts[i].r)
    return out


def _descents_of(starts, steps, F, trials):
    """:func:`_first_descent` of each start for one part of its trial steps (``trials``: per start a list
    of steps, empty when it has none left), all trial meshes in one batch: per start ``(X, rows)`` or
    None (none of the part's trials is admissible and descends)."""
    o = starts[0].options
    owners = [i for i, t in enumerate(trials) for _ in t]
    out = [None] * len(starts)
    if not owners:
        return out
    Xb = np.concatenate([starts[i].Xs[None] + np.asarray(t) for i, t in enumerate(trials) if t])
    ok, sums, forms, tau = _admissible_parts(Xb, F, o)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return out
    if idx.size < Xb.shape[0]:
        sums, tau, forms = tuple(v[idx] for v in sums), tau[idx], _Forms(forms.G[idx], forms.c[idx])
    own = np.asarray(owners)[idx]
    closing = np.array([starts[i].closing for i in own])
    head, R = _rows_of(Xb[idx], F, o, np.stack([starts[i].signs for i in own]), closing, (sums, forms, tau))
    rows = _split_rows(head, R, closing)
    norms = np.empty(idx.size)
    ci = np.flatnonzero(closing)
    oi = np.flatnonzero(~closing)
    if ci.size:
        norms[ci] = np.linalg.norm(R, axis=1)
    if oi.size:
        norms[oi] = np.linalg.norm(head[oi], axis=1)
    for j in range(idx.size):
        i = own[j]
        if out[i] is None and np.all(np.isfinite(rows[j])) and norms[j] < steps[i][1]:
            out[i] = (Xb[idx[j]], rows[j])
    return out


def _lockstep_iteration(pool, F):
    """One iteration of :func:`_solve_rows` for every unfinished start of ``pool`` together (a start
    whose stage ends enters the next one at the same mesh, as :func:`_isogonal_solve` does)."""
    go, pending = [], [st for st in pool if not st.done]
    while pending:
        fresh = [st for st in pending if st.r is None]
        if fresh:
            _fill_rows(fresh, F)
        nxt = []
        for st in pending:
            if st.check():
                go.append(st)
            elif not st.done:
                nxt.append(st)
        pending = nxt
    if not go:
        return
    bases = _bases_of(go, F)
    live, steps = [], []
    for st, basis in zip(go, bases):
        if basis is None:
            st.end(st.rm, "a vertex map of a nearby mesh has no real branch")
            continue
        sv, Vt, b = basis
        live.append(st)
        steps.append((_TrialSteps(st.Xs.shape, st.options, sv, Vt, b), float(np.linalg.norm(st.r))))
    best = _descents_of(live, steps, F, [s.first() for s, _ in steps])
    left = [i for i, b in enumerate(best) if b is None]
    if left:
        more = _descents_of([live[i] for i in left], [steps[i] for i in left], F, [steps[i][0].rest() for i in left])
        for i, b in zip(left, more):
            best[i] = b
    for st, b in zip(live, best):
        if b is None:
            st.end(st.rm, f"no descent at largest row {st.rm:.1e}")
        else:
            st.Xs, st.r = b
            st.it += 1


def _lockstep_starts(X, F, grid_shape, patterns, damping, options):
    """:func:`_isogonal_starts` (the same pairs, in order, the same numbers) with the starts' Gauss-Newton
    in lockstep: one batched iteration for all starts in flight (:func:`_lockstep_iteration`), the next
    pattern entering when one finishes (up to :data:`_LOCKSTEP_WIDTH` in flight), none while a start likely
    to close (:data:`_PROMISING_ROWS`) waits for the patterns before it, and the starts of later patterns in
    flight wait too (from where they are, until it is refused): a start taken beyond the first accepted one
    costs its Gauss-Newton for nothing.  The solved starts' chains
    are traced together (:func:`_isogonal_measure`) once a start likely to close (:data:`_PROMISING_ROWS`)
    has all the patterns before it solved, or once all are; the answers are yielded in pattern order as
    soon as they and all before them are known."""
    todo, pool, res, solved, nxt, N = list(enumerate(patterns)), [], {}, {}, 0, len(patterns)
    while nxt < N:
        likely = (any(v.rows <= _PROMISING_ROWS for v in solved.values()) or
                  any(st.closing and st.rm <= _PROMISING_ROWS for st in pool))
        while todo and not likely and len(pool) < _LOCKSTEP_WIDTH:
            k, sg = todo.pop(0)
            pool.append(_Start(k, X, F, grid_shape, _start_options(options, sg, damping)))
        if pool:
            # a start likely to close holds the patterns after it (their Gauss-Newton is for nothing when it is
            # accepted; they go on from where they were when it is not): only the schedule, the same numbers
            hold = min([k for k, v in solved.items() if v.rows <= _PROMISING_ROWS] +
                       [st.k for st in pool if st.closing and st.rm <= _PROMISING_ROWS], default=N)
            _lockstep_iteration([st for st in pool if st.k <= hold], F)
            for st in pool:
                if st.done:
                    out = st.result()
                    (solved if isinstance(out, _Solved) else res)[st.k] = out
            pool = [st for st in pool if not st.done]
        ready = nxt
        while ready < N and (ready in res or ready in solved):
            ready += 1
        if solved and (ready == N or any(s.rows <= _PROMISING_ROWS for k, s in solved.items() if k < ready)):
            ks = sorted(solved)
            res.update(zip(ks, _isogonal_measure([solved[k] for k in ks], measure_all=False)))
            solved = {}
        while nxt in res:
            yield patterns[nxt], _accepted(res.pop(nxt), damping, options)
            nxt += 1
        assert pool or todo or solved or nxt in res or nxt == N, "lockstep starts: nothing left to do"


def flexible_candidates(X, F, grid_shape, options: ClosureOptions = ClosureOptions(),
                        starts: int = CLOSURE_ISOGONAL_STARTS, general: bool = True):
    """Flexible meshes near ``X`` (ClosureResults whose chain closes over the
    stretch), cheapest first: ``X`` itself when its chain closes already
    (:func:`given_mesh_flexes`), the isogonal starts (:func:`isogonal_start`)
    for up to ``starts`` sign patterns (nearest first), all with truncated
    steps, then those that failed with LM damping, then (with ``general``)
    :func:`make_flexible` if it reaches ``options.accept``.  A generator: the
    caller judges each (numeric.interpolation takes the first whose polish
    converges) and stops when satisfied.  Measured on 40 random skew 3x3
    (benchmarks/interpolate_rate.py, notes/interp3.md): an isogonal start takes
    ~1 s CPU, the first candidate moves the mesh 0.025 .. 0.4 (median 0.08)
    bbox diagonals; the general start takes 3-40 s.  qmm.pipelines.interpolation
    tries every pattern instead and keeps the certified one nearest the given
    pair (notes/clean4.md)."""
    here = given_mesh_flexes(X, F, grid_shape, options)
    if here is not None:
        yield here
    left = isogonal_sign_patterns(X)[:int(starts)]
    for damping in ("truncate", "lm"):
        failed = []
        # the lockstep batches the default path (no straight-line barrier; the whole SVD, not _ACTIVE_ROWS')
        lockstep = _LOCKSTEP and not _ACTIVE_ROWS and options.barrier_straight <= 0
        starts = _lockstep_starts if lockstep else _isogonal_starts
        for signs, r in starts(X, F, grid_shape, left, damping, options):
            if r is not None:
                yield r
            else:
                failed.append(signs)
        left = failed
    if general:
        r = make_flexible(X, F, grid_shape, options)
        if r.gap <= options.accept:
            yield r
