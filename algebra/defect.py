"""The flexibility defect of a 3x3 submesh: a calibrated, rigorously bounded
distance from flexing, in radians.

Definition (the closure gap)
----------------------------
Drop one of the four vertex relations, ``T_d``; the other three leave a
one-parameter curve ``C`` (the chain around three vertices of the central
face).  Follow the branch of ``C`` through the actual configuration (the fold
angles of the anchor position) by pseudo-arclength continuation
(``algebra.continuation``).  At each point ``p`` of the chain the *closure
gap* is the distance, in radians in the plane of the two fold angles that
``T_d`` relates, from ``p`` to the real curve ``T_d = 0``.  The defect is the
largest closure gap over the certified chain points of the stretch below.

- Moving a vertex of a flexible mesh by ``eps`` times the edge length moves
  the chain and the curve ``T_d = 0`` by ``O(eps)``: the defect is of order
  ``eps`` (slope 1 on a log-log plot; ``benchmarks/calibration.py``).  The
  distance to the curve, not the distance along one fold angle to a root of
  ``T_d(., u)``, keeps this true near points where ``dT_d/dw = 0``.
- The plain size of the resultant H has no such calibration (near a flexible
  mesh F and G nearly share a factor and ``|H|`` falls like ``eps^2`` or
  faster); H is reported separately.

The dropped relation is the one whose removal leaves the best-conditioned
chain at the configuration (largest normalised 3x3 minor).

Why a flexible mesh has gap 0 along the whole branch
----------------------------------------------------
The relations are polynomials in the half-angle sines and cosines
(``algebra.continuation``), so ``C`` is a real algebraic curve on the torus
of fold angles.  Let ``p0`` be a smooth point of ``C`` (the kept relations'
Jacobian has rank 3; otherwise the chain cannot leave it and nothing is
certified).  Near ``p0``, ``C`` is one real-analytic arc.  A flexion is a
continuous, non-constant path of configurations through ``p0``; it lies in
``C`` (it satisfies all four relations), so it covers a piece of that arc
with ``p0`` at its end, and ``T_d`` vanishes on that piece.  ``T_d``
restricted to the arc is a real-analytic function of the arc's parameter,
zero on an interval, hence zero on the whole connected arc of smooth points
of ``C`` through ``p0``: the gap is 0 from ``p0`` up to the first singular
point of ``C`` in each direction (or all the way round a closed loop).  At a
singular point (a node where branches of ``C`` cross, a cusp) continuation may
turn onto another branch, which may lie in another irreducible component of
``C`` on which ``T_d`` does not vanish; so the argument, and the stretch,
stop there.  Conversely, for a rigid submesh ``T_d`` is not zero on the arc,
and its zeros on it (the configurations) are isolated.

The stretch (why it does not shrink with the data)
---------------------------------------------------
Near two isolated configurations ``d`` apart on the arc the gap is of order
``d^2`` between them, so a stretch as short as the data's proves nothing
(a rigid mesh in two close configurations, the bistable snaps of Fig. 9).
The defect is therefore measured over a stretch fixed in advance, whatever
the positions (and then along the whole branch, below): ``DEFAULT_LENGTH`` (1.5 rad) each way for one position,
``SEQUENCE_LENGTH`` (1 rad) each way for N > 1 positions, extended to cover
the stretch the positions occupy (their nearest chain points, padded by 5 %,
at least ``MIN_PAD``).  It stops short of nodes: of the curve ``T_d = 0`` and
of the chain itself, detected where the tested relation's gradient or the
chain's conditioning falls below ``NODE_FRACTION`` of its value at the anchor
(there a perturbation splits the crossing and the gap grows like the square
root of the perturbation, not like it), and at the first chain point or tube
that is not certified (below).  The *certified stretch* is what remains; the
rigid meshes in close configurations then show gaps of order (arclength)^2,
far above any useful tolerance (``tests/test_defect.py``).

The branch (what "flexible within tol" means)
---------------------------------------------
A fixed stretch still shrinks relative to the curve: a rigid mesh whose
configurations lie close together and whose ``|H|`` is small (normalised
1e-7 .. 1e-4) has a gap that grows slowly away from them, and 7 of 494 such
planar meshes of the soundness campaign kept it below 1e-4 over +-1 rad
(seed 112: 7.8e-5), so they were ``flexible`` at tol 1e-4 with a certified
stretch of more than ``MIN_STRETCH``.  The bounds that *withhold* ``flexible``
are therefore taken over the chain's whole branch through the anchor: it is
followed ``BRANCH_LENGTH`` (3.5 rad, more than a full turn of the half-angle
tangents) each way, sampled at the step of the data's stretch (a twelfth of
it), unless it ends sooner, where its own geometry ends it:

- it closes into a loop (the two directions meet, ``STOP_CLOSED`` in
  ``algebra.continuation``): the whole compact branch has been seen;
- a fold angle reaches +-pi (two faces folded onto each other: a flexion of
  the mesh as a physical object ends there, and ``tan(psi/2)`` has a pole);
- it comes near a node of the chain or of the tested curve (above), or the
  continuation's step collapses (a singular point);
- a chain point or tube fails certification: the certified branch ends
  there, and the float chain beyond it still counts as evidence
  (``estimate_range``: a gap above ``tol`` there withholds ``flexible``).

The defect reported (``upper``, the calibrated figure of
``benchmarks/calibration.py``) stays the fixed stretch's; ``upper_branch``
bounds the gap over the whole certified branch and is what ``flexible``
needs below ``tol``.  Cost: the branch beyond the fixed stretch is certified
only when every submesh's float gap on the fixed stretch is below the
caller's ``tol`` (``certify_below``; otherwise no ``flexible`` is possible and
the float chain beyond suffices), so rigid and undecided meshes cost what
they did; a flexible one costs about twice (notes/soundbranch.md).

So ``flexible`` within ``tol`` means: for every submesh, the branch of its
chain through the anchor's configuration was followed ``BRANCH_LENGTH`` each
way or to its own end (loop closed, fold angle +-pi, node, singular point);
the closure gap is certifiably below ``tol`` at every certified point of the
connected smooth arc certified from the anchor (points and tubes unbroken,
at least ``MIN_STRETCH`` long, as far as the certified tubes reach), and the
float chain along the rest of the branch shows no gap above ``tol``.  A
flexible mesh passes (gap 0 on the whole arc, by the analytic argument above;
rounding and data error move it by ``O(eps)``, ``benchmarks/calibration.py``);
a rigid one passes only if it is within ``tol`` of closing all along its
branch, a continuous family of configurations each within ``tol``: that is
what the tolerance accepts, whatever the data's own stretch.  What the rule
cannot refute is a rigid mesh whose gap stays below ``tol`` over the whole
branch (within ``tol`` of a flexible mesh everywhere): it is flexible within
``tol`` by this definition, and the calibration says how far that is in
vertex positions.  Measured: campaign seed 228 (planar, 5 exactly isometric
configurations, E_max 1.2e-15, normalised |H| 4.2e-7), gap at most 4.1e-4
rad along its whole branch (3.5 rad one way, to a fold angle of +-pi the
other), so ``flexible`` at tol 1e-3 by the defect.
Where the data state a precision finer than that, the certificate does not
leave it there: ``algebra.certificate``'s *algebraic veto* ("The algebraic
veto" there) withholds such a ``flexible`` when the resultant H is
certifiably nonzero for every mesh within the data's precision (no mesh
there flexes), answering ``rigid`` (proof ``algebraic``) with this gap
reported beside it.  The defect's meaning is unchanged; what ``flexible``
needs is the defect below ``tol`` *and* no certified rigidity at the data's
precision.

Where the certified stretch is shorter than ``MIN_STRETCH`` (0.75 rad in all;
``short``), or the caller's ``length`` cut the range below ``BRANCH_LENGTH``
before the branch ended, the defect alone supports no ``flexible``:
``algebra.certificate`` then requires Theorem 3.2's premises (N mutually
isometric generic positions above the bound, which a rigid mesh cannot have),
and otherwise answers ``inconclusive``.  The lower bound that supports
``rigid`` is taken over the data's own stretch (``lower``; for one position
+-``DEFAULT_LENGTH``), as before, so ``rigid`` is no easier to earn: a gap
beyond it (``lower_beyond``, over the whole branch) only withholds
``flexible`` (an approximate flexion of limited range, or isolated
configurations).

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
function enters the bounds.

Certified tubes: between consecutive certified points a parametric Krawczyk
test on the chord's slab (:func:`_tube`, as in certified homotopy tracking:
Duff and Lee's Krawczyk-based tracker, HomotopyContinuation.jl's
certification) proves that for every slice offset along the chord the chain
has exactly one point in a thin box around the chord, with every Jacobian
there nonsingular: one smooth arc joins the two points, with no singular
point and no other branch of the chain in the box.  A failed tube is halved
(a certified midpoint and two half tubes) up to ``TUBE_BISECTIONS`` times,
as an adaptive tracker halves its step; a tube that still fails ends the
certified stretch there.  So what is reported is one connected smooth arc of
the chain through the anchor's configuration, and a branch jump of the float
continuation between points cannot enter it (``tests/test_defect.py`` builds
one).

What is numerical: the gap is bounded at the certified points, not between
them (the sampling of the arc, at most ``length / 12`` apart); the choice of
the stretch and the node thresholds are judgements (``algebra.tolerances``);
and "flexible within tol" is the calibrated, first-order meaning above, not a
proof that a flexing mesh lies within ``tol``.  A point whose certification
fails ends the stretch (never rounds towards a claim).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .ball64 import Ball, ball_dot_rows, ball_dot_rows_exact
from .bricard import X_VAR, Y_VAR, evaluate_relation, poly_basis, relation_form
from .domains import BALL64
from .tolerances import (BRANCH_LENGTH, DEFAULT_LENGTH, FOLLOW_SPAN_FACTOR, KRAWCZYK_INFLATION, MAX_FOLLOW, MIN_PAD, MIN_STRETCH,
                         NODE_FRACTION, SEQUENCE_LENGTH, STILL_SPAN, SVD_VALUE_MARGIN, TUBE_BISECTIONS, TUBE_INFLATE, TUBE_ITERATIONS,
                         TUBE_MARGIN)
from .continuation import (STOP_NAMES, STOP_REACHED, _finite, _solve, batched_pinv, batched_solve, chain_jacobian,
                           follow_chain, pair_positions, put_pairs, relation_value_grad)

__all__ = ["DefectResult", "flexibility_defect", "choose_dropped", "DEFAULT_LENGTH", "SEQUENCE_LENGTH", "MIN_STRETCH",
           "BRANCH_LENGTH"]

_XV = np.asarray(X_VAR)
_YV = np.asarray(Y_VAR)


@dataclass(frozen=True)
class DefectResult:
    """Flexibility defects of a batch of submeshes (radians).

    ``lower``/``upper``: rigorous bounds over the certified branch within
    the fixed stretch (the calibrated defect, ``upper = inf`` where nothing
    was certified); ``upper_branch``: the upper bound over the whole
    certified branch (beyond the fixed stretch only where ``certify_below``
    let it be certified; what ``flexible`` needs below tol); ``estimate``:
    floating-point value; ``dropped``: index 0..3 of the relation tested
    (T1..T4); ``length`` (B, 2): the arclength range wanted (from, to; the
    anchor at 0), after stopping short of nodes of the tested curve;
    ``reach`` (B, 2): arclength followed backwards / forwards; ``stop``
    (B, 2): why each direction stopped; ``n_points``/``n_certified``: chain
    points in the range and how many are on the certified branch (point and
    tube certificates unbroken from the anchor); ``stretch`` (B, 2): the
    certified branch's arclength range; ``short`` (B,): that stretch is
    shorter than ``MIN_STRETCH`` (the defect alone then supports no
    ``flexible``); ``note``: per submesh, why (empty when all is well);
    ``lower`` is taken over the data's own stretch (the whole range for one
    position), ``lower_beyond`` over the whole certified stretch;
    ``estimate_range`` (B,): the floating-point gap over EVERY chain point in
    the measured range, certified or not (a point or tube that failed
    certification cuts the certified branch, but what the float chain shows
    beyond the cut is still evidence: ``flexible`` may not ignore it)."""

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
    stretch: np.ndarray
    short: np.ndarray
    lower_beyond: np.ndarray
    estimate_range: np.ndarray
    upper_branch: np.ndarray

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


def _gather_float(Mf, kept):
    """The three kept relations' float coefficients, stacked over the relations (nested 3 x 3, each
    (3, P), contiguous), and their variable indices (3, P) each, for :func:`_system_float` (gathered
    once where a Newton loop evaluates them again)."""
    if isinstance(Mf, _RowsMid):                        # (3, 3, 3, P): the same values, coefficient-major
        M = Mf.kept_coefficients(kept)
        return [[M[i, j] for j in range(3)] for i in range(3)], _XV[kept.T], _YV[kept.T]
    rows = np.arange(kept.shape[0])
    M = Mf[rows[None, :], kept.T]                       # (3, P, 3, 3): relation rr of item p at [rr, p]
    return ([[np.ascontiguousarray(M[..., i, j]) for j in range(3)] for i in range(3)], _XV[kept.T], _YV[kept.T])


def _system_float(Mf, kept, x, slice_dir, x_ref, gathered=None):
    """Kept relations + slice in tangent coordinates: values (P, 4), Jacobian (P, 4, 4).
    ``gathered``: :func:`_gather_float` of ``(Mf, kept)``, if already taken.  The three relations
    are evaluated as one stack (elementwise: each relation's own bits, a third of the calls)."""
    P = x.shape[0]
    rows = np.arange(P)
    M, ix, iy = _gather_float(Mf, kept) if gathered is None else gathered
    f = np.empty((P, 4))
    J = np.zeros((P, 4, 4))
    v, dx, dy = _rel_float(M, x[rows[None, :], ix], x[rows[None, :], iy])     # (3, P) each
    f[:, :3] = v.T
    # one x and one other y column per relation: the sums 0 + d of an accumulation
    put_pairs(J, pair_positions(J.shape, rows[None, :], np.arange(3)[:, None], ix, iy), dx, dy)
    f[:, 3] = np.einsum("pi,pi->p", slice_dir, x - x_ref)
    J[:, 3, :] = slice_dir
    return f, J


class _RowsMid:
    """The midpoints of :class:`_Rows`: ``R.mid[rows2, ...]`` is ``T.mid[rows][rows2, ...]``."""

    __slots__ = ("mid", "rows", "by_coefficient")

    def __init__(self, mid, rows, by_coefficient):
        self.mid, self.rows, self.by_coefficient = mid, rows, by_coefficient

    def __getitem__(self, key):
        return self.mid[(self.rows[key[0]],) + tuple(key[1:])]

    def kept_coefficients(self, kept):
        """``self[a[None, :], kept.T]`` (``a = arange(P)``: each item's kept relations) with the two
        coefficient axes first: (3, 3, 3, P), C-contiguous, ``[i, j]`` the (3, P) coefficients ``M_ij``
        of the three relations (the values of ``np.moveaxis(self[...], (2, 3), (0, 1))``, gathered from
        :class:`_Rows`' coefficient-major copy of ``T``)."""
        return self.by_coefficient("mid")[:, :, self.rows[None, :], kept.T]


class _Rows:
    """The coefficient balls of the items ``rows`` of ``T`` (Ball (B, 4, 3, 3), one per submesh), for
    the certification of chain points and tubes, which used ``T[rows]`` (a (P, 4, 3, 3) copy, and a
    copy again for every batch, group and chunk of items).  ``R[idx]`` is the items ``rows[idx]``
    (no copy); ``R[rows2, k]`` and ``R.mid[rows2, k]`` (a tuple: items, then relation indices, the
    gathers of :class:`_Kept`, :func:`_gather_float` and :func:`_gap_bounds`) are ``T[rows][rows2, k]``
    and its midpoints, gathered from ``T`` directly (a gather copies the values: the same balls).
    ``T`` must have finite midpoints and no NaN radius (as ``Ball`` makes them: indexing a Ball checks
    that, so ``T[rows]`` had the values of ``T`` itself); :func:`_rows_of` checks it once.

    :meth:`kept_coefficients` (and ``R.mid.kept_coefficients``) gathers the kept relations' balls
    coefficient-major for :class:`_Kept` and :func:`_gather_float` from a copy of ``T`` with the two
    coefficient axes first ((3, 3, B, 4), made once per :func:`_rows_of` and shared by the ``R[idx]``
    derived from it): the same values as gathering ``T[rows][a, kept.T]`` and moving the axes (cert11;
    that gather, its Ball check and the moved copy were ~0.8 ms per batch of 2048 items)."""

    __slots__ = ("T", "rows", "mid", "_by_coefficient")

    def __init__(self, T: Ball, rows, by_coefficient=None):
        self.T, self.rows = T, rows
        self._by_coefficient = {} if by_coefficient is None else by_coefficient
        self.mid = _RowsMid(T.mid, rows, self.by_coefficient)

    def by_coefficient(self, part):
        """``T.mid`` or ``T.rad`` (``part``) with the coefficient axes first, (3, 3, B, 4) C-contiguous."""
        c = self._by_coefficient.get(part)
        if c is None:
            c = self._by_coefficient[part] = np.ascontiguousarray(np.moveaxis(getattr(self.T, part), (2, 3), (0, 1)))
        return c

    def __getitem__(self, key):
        if isinstance(key, tuple):
            return self.T[(self.rows[key[0]],) + key[1:]]
        return _Rows(self.T, self.rows[key], self._by_coefficient)

    def kept_coefficients(self, kept):
        """(mid, rad), each as :meth:`_RowsMid.kept_coefficients`."""
        idx = (slice(None), slice(None), self.rows[None, :], kept.T)
        return self.by_coefficient("mid")[idx], self.by_coefficient("rad")[idx]


def _rows_of(T: Ball, rows) -> _Rows:
    """:class:`_Rows` of ``T`` (non-finite midpoints and NaN radii mapped as ``Ball`` maps them, once)."""
    return _Rows(Ball(T.mid, T.rad), np.asarray(rows))


class _Kept:
    """The three kept relations of a batch, their coefficients taken out of
    ``Mb`` (Ball (P, 4, 3, 3)) once, stacked over the relations: the nested
    3x3 coefficient balls (3, P) and the indices of the two variables of each
    (3, P) (a gather is exact), for the callers that evaluate the same
    relations at several boxes (a Krawczyk test, the iterations of a tube).
    :meth:`values` and :meth:`jacobian` compute only what the caller uses,
    each entry by the operations of ``algebra.bricard.evaluate_relation``, the
    three relations in one stack (elementwise ball operations: each relation's
    own bits, a third of the Python-level operations; tests/
    test_certify_identity.py checks the balls against the evaluator of
    earlier versions, bit for bit)."""

    __slots__ = ("M", "ix", "iy", "n")

    def __init__(self, Mb: Ball, kept, rel=None):
        if rel is None:
            if isinstance(Mb, _Rows):                       # the same values, gathered coefficient-major
                mid, rad = Mb.kept_coefficients(kept)
            else:
                a = np.arange(kept.shape[0])
                G = Mb[a[None, :], kept.T]                  # Ball (3, P, 3, 3), checked as Ball() checks
                # each coefficient's (3, P) balls contiguous (the values of ``_nested(G)``'s strided views:
                # the same elementwise operations on them, fewer cache lines)
                mid = np.ascontiguousarray(np.moveaxis(G.mid, (2, 3), (0, 1)))
                rad = np.ascontiguousarray(np.moveaxis(G.rad, (2, 3), (0, 1)))
            rel = ([[Ball._new(mid[i, j], rad[i, j]) for j in range(3)] for i in range(3)], _XV[kept.T], _YV[kept.T])
        self.M, self.ix, self.iy = rel
        self.n = self.ix.shape[1]

    def take(self, idx) -> "_Kept":
        """The relations of the items ``idx``."""
        return _Kept(None, None, ([[c[:, idx] for c in row] for row in self.M], self.ix[:, idx], self.iy[:, idx]))

    def _args(self, X: Ball):
        a = np.arange(self.n)[None, :]
        return X[a, self.ix], X[a, self.iy]                 # (3, P) each

    def values(self, X: Ball) -> Ball:
        """Values of the kept relations at the ball points ``X`` (P, 4): Ball (P, 3)."""
        x, y = self._args(X)
        bx, _ = poly_basis(x)
        by, _ = poly_basis(y)
        v = relation_form(self.M, bx, by)
        return Ball(np.ascontiguousarray(v.mid.T), np.ascontiguousarray(v.rad.T))

    def jacobian(self, X: Ball):
        """The Jacobian's three relation rows at the ball points ``X`` (P, 4):
        mid, rad (P, 4, 4), the fourth row zero."""
        P = self.n
        a = np.arange(P)[None, :]
        r3 = np.arange(3)[:, None]
        x, y = self._args(X)
        bx, dbx = poly_basis(x)
        by, dby = poly_basis(y)
        dx = relation_form(self.M, dbx, by)
        dy = relation_form(self.M, bx, dby)
        Jm, Jr = np.zeros((P, 4, 4)), np.zeros((P, 4, 4))
        # the accumulations 0 + d into distinct entries (the x and the y column of each relation row)
        pos = pair_positions(Jm.shape, a, r3, self.ix, self.iy)
        put_pairs(Jm, pos, dx.mid, dy.mid)
        put_pairs(Jr, pos, dx.rad, dy.rad)
        return Jm, Jr


def _groups(bounds, n):
    """The group bounds of a batch of ``n`` items: ``bounds``, or one group."""
    return np.array([0, n]) if bounds is None else np.asarray(bounds)


def _grouped_inverse(J0, bounds=None):
    """Float inverses of the finite stack ``J0`` (P, 4, 4), as each group ``J0[bounds[g]:bounds[g + 1]]``
    was inverted alone before (one batch per group): ``numpy.linalg.inv`` of the group, or where it has a
    singular item (``LinAlgError`` for the whole group) ``batched_pinv`` of the group.  One call where no
    item is singular (each item's inverse is its own LAPACK solve: the bits of its group's call)."""
    with np.errstate(all="ignore"):
        try:
            return np.linalg.inv(J0)
        except np.linalg.LinAlgError:
            pass
        bounds = _groups(bounds, J0.shape[0])
        Y = np.zeros(J0.shape[:-2] + (J0.shape[-1], J0.shape[-2]))
        for a, b in zip(bounds[:-1], bounds[1:]):
            if b > a:
                try:
                    Y[a:b] = np.linalg.inv(J0[a:b])
                except np.linalg.LinAlgError:
                    Y[a:b] = batched_pinv(J0[a:b])
        return Y


def _grouped_solve(A, b, bounds=None):
    """``batched_solve(A, b)`` of each group of items (``bounds`` as in :func:`_grouped_inverse`; its
    per-item fallback takes the whole group): one gufunc call where every item's solution is finite
    (then each group's call would return its items' gufunc solutions too), else the groups one by one."""
    if bounds is None or len(bounds) <= 2:
        return batched_solve(A, b)
    try:
        x = _solve(_finite(A), _finite(b)[..., None])[..., 0]
        if np.isfinite(x).all():
            return x
    except np.linalg.LinAlgError:
        pass
    out = np.zeros(np.shape(b))
    for a0, b0 in zip(bounds[:-1], bounds[1:]):
        if b0 > a0:
            out[a0:b0] = batched_solve(A[a0:b0], b[a0:b0])
    return out


def _float_inverse(Mf, kept, m, slice_dir, J0=None, bounds=None):
    """Float inverse of the system's Jacobian at ``m`` (the Krawczyk preconditioner).  ``J0``: that
    Jacobian (``_system_float(Mf, kept, m, slice_dir, m)[1]``), if the caller has it already.
    ``bounds``: the groups of items inverted as separate batches before (:func:`_grouped_inverse`)."""
    if J0 is None:
        _, J0 = _system_float(Mf, kept, m, slice_dir, m)
    with np.errstate(all="ignore"):
        J0 = np.where(np.isfinite(J0), J0, 0.0)
    Y = _grouped_inverse(J0, bounds)
    return np.where(np.isfinite(Y), Y, 0.0)


def _krawczyk_core(Mb: Ball, kept, m, r, slice_dir, g: Ball, J0=None, bounds=None):
    """One Krawczyk test of the kept relations plus the slice
    ``slice_dir . x = const`` on the boxes ``X = m +- r`` ((P, 4) floats).

    ``g`` (Ball (P,)) encloses the slice residual at ``m`` for every slice
    offset considered (0 for a single slice through ``m``; an interval for a
    tube).  With ``Y`` the float inverse of the Jacobian at ``m``,
    ``K = m - Y F(m) + (I - Y J(X)) (X - m)``; ``K`` inside the interior of
    ``X`` proves, for every slice offset in ``g``, exactly one solution in
    ``X``, and every Jacobian in ``J(X)`` nonsingular (Krawczyk 1969, Rump
    1983).  ``J0``: the float Jacobian of the system at ``m``, if the caller has it (else computed).
    ``bounds``: groups of items (:func:`_grouped_inverse`).  Returns (inside (P,), K Ball (P, 4))."""
    P = m.shape[0]
    # (for each group as a whole: a singular item's fallback)
    Y = _float_inverse(Mb.mid, kept, m, slice_dir, J0, bounds)
    inside = np.zeros(P, bool)
    Km, Kr = np.empty((P, 4)), np.empty((P, 4))
    for c in _chunks(P):
        inside[c], K = _krawczyk_balls(Mb[c], kept[c], m[c], r[c], slice_dir[c], g[c], Y[c])
        Km[c], Kr[c] = K.mid, K.rad
    return inside, Ball(Km, Kr)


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
    YJ = ball_dot_rows_exact(Yb, Ball(Jm, Jr), exact_a=True)
    I_YJ = Ball(np.eye(4)[None] - YJ.mid, YJ.rad)
    d = Ball(np.zeros((P, 4, 1)), r[:, :, None])
    K = (Ball(m[..., None]) - ball_dot_rows_exact(Yb, fb.reshape(P, 4, 1), exact_a=True)
         + ball_dot_rows(I_YJ, d)).reshape(P, 4)
    hi = np.nextafter(m + r, -np.inf)
    lo = np.nextafter(m - r, np.inf)
    return (K.upper() < hi).all(1) & (K.lower() > lo).all(1), K


def _krawczyk(Mb: Ball, kept, xt, slice_dir, gathered=None, bounds=None):
    """Krawczyk test around ``xt`` (P, 4) for the kept relations + slice
    ``slice_dir . (x - xt) = 0``, at rising box sizes.  Returns (ok (P,), box
    Ball (P, 4)): a unique chain point on the slice in each certified box.
    ``gathered``: :func:`_gather_float` of ``(Mb.mid, kept)``, if the caller took it; ``bounds``:
    groups of items tested as separate batches before (:func:`_grouped_inverse`): each item's box
    is the one of testing its group alone."""
    P = xt.shape[0]
    ok = np.zeros(P, bool)
    box = Ball(xt.copy(), np.full((P, 4), np.inf))
    scale = 1.0 + np.abs(xt).max(1)
    f0, J0 = _system_float(Mb.mid, kept, xt, slice_dir, xt, gathered)
    with np.errstate(all="ignore"):
        newton = np.abs(_grouped_solve(J0, f0, bounds)).max(1)
    bounds = _groups(bounds, P)
    for factor in KRAWCZYK_INFLATION:
        idx = np.flatnonzero(~ok)
        if idx.size == 0:
            break
        r = np.maximum(factor * newton[idx], 1e-13 * factor * scale[idx])
        r = np.minimum(r, 1e-3 * scale[idx])
        # J0[idx]: the Jacobian at xt[idx] (elementwise: the rows of evaluating it for those items)
        inside, K = _krawczyk_core(Mb[idx], kept[idx], xt[idx], np.repeat(r[:, None], 4, 1), slice_dir[idx],
                                   Ball(np.zeros(idx.size)), J0[idx], np.searchsorted(idx, bounds))
        good = idx[inside]
        ok[good] = True
        box.mid[good] = K.mid[inside]
        box.rad[good] = K.rad[inside]
    return ok, box


# ----------------------------------------------------------- certified tubes between chain points
def _chord_frames(t):
    """Orthonormal frames (P, 4, 4) (float) whose first column is the unit chord ``t``."""
    P = t.shape[0]
    big = np.argmax(np.abs(t), axis=1)
    others = np.array([[j for j in range(4) if j != k] for k in range(4)])[big]      # (P, 3)
    A = np.zeros((P, 4, 4))
    A[:, :, 0] = t                               # t replaces the unit vector it is closest to
    A[np.arange(P)[:, None], others, np.arange(1, 4)[None, :]] = 1.0
    Q, _ = np.linalg.qr(A)
    return Q * np.where(np.einsum("pi,pi->p", Q[:, :, 0], t) < 0, -1.0, 1.0)[:, None, None]


def _frame_coordinates(Q, V: Ball, frame=None) -> Ball:
    """Enclosure of ``Q^-1 v`` for ``v`` in the balls ``V`` (P, 4): ``Q^T v``
    widened by ``|E| |Q^T v| / (1 - |E|)``, ``E = I - Q^T Q`` (infinity norms;
    ``Q`` is orthogonal up to rounding).  ``frame``: :func:`_frame_bound` of
    ``Q``, if already computed (it depends on ``Q`` only)."""
    R, e = _frame_bound(Q) if frame is None else frame
    y = ball_dot_rows_exact(R, V.reshape(V.shape[0], 4, 1), exact_a=True).reshape(V.shape[0], 4)
    with np.errstate(all="ignore"):
        extra = np.where(e < 0.5, e * y.mag().max(1) / (1 - e), np.inf)
    return Ball(y.mid, np.nextafter((y.rad + extra[:, None]) * (1 + 4e-16), np.inf))


def _frame_bound(Q):
    """``(Q^T`` as exact balls, ``|I - Q^T Q|_inf`` bounded above) for :func:`_frame_coordinates`."""
    R = Ball(np.swapaxes(Q, 1, 2))
    E = Ball(np.eye(4)[None]) - ball_dot_rows_exact(R, Ball(Q), exact_a=True, exact_b=True)
    return R, E.mag().sum(2).max(1)


def _tube(Mb: Ball, kept, boxa: Ball, boxb: Ball, xa, bounds=None):
    """Krawczyk test of the tube between two certified chain points (boxes
    ``boxa``, ``boxb``; ``xa`` the float point of ``a``), in the chord's frame.

    With ``t`` the unit chord and ``Q`` an orthonormal frame whose first axis
    is ``t``, the unknowns are ``y`` with ``x = m + Q y`` (``m`` the chord's
    midpoint); the slice ``t . (x - xa) = sigma`` has ``sigma`` running over an
    interval ``S`` that encloses both boxes' offsets.  The box ``Y`` is long
    along the chord (it holds ``S``) and thin across it (the arc's bow), its
    thickness found by epsilon-inflation (a few Krawczyk iterates).  Success
    (``K(Y)`` inside ``Y``) proves: for every ``sigma`` in ``S`` the chain has
    exactly one point in ``m + Q Y`` on that slice, and every Jacobian there
    is nonsingular, so these points form one smooth arc (the implicit
    function theorem); ``a`` and ``b`` (their boxes inside, their offsets in
    ``S``) lie on it: no branch jump and no singular point between them.
    ``bounds``: groups of items tested as separate batches before (:func:`_grouped_inverse`).
    Returns ok (P,)."""
    P = xa.shape[0]
    chord = boxb.mid - boxa.mid
    h = np.linalg.norm(chord, axis=1)
    ok = np.zeros(P, bool)
    idx = np.flatnonzero((h > 0) & np.isfinite(boxa.rad).all(1) & np.isfinite(boxb.rad).all(1))
    if idx.size == 0:
        return ok
    Mb, kept, boxa, boxb, xa, h = Mb[idx], kept[idx], boxa[idx], boxb[idx], xa[idx], h[idx]
    t = chord[idx] / h[:, None]
    Q = _chord_frames(t)
    m = 0.5 * (boxa.mid + boxb.mid)
    J0 = np.einsum("pij,pjk->pik", _system_float(Mb.mid, kept, m, t, m)[1], Q)
    with np.errstate(all="ignore"):
        J0 = np.where(np.isfinite(J0), J0, 0.0)
    # (a singular item's fallback for its whole group, as before: the chunks below share it)
    Y = _grouped_inverse(J0, np.searchsorted(idx, _groups(bounds, P)))
    Y = np.where(np.isfinite(Y), Y, 0.0)
    done = np.zeros(idx.size, bool)
    for c in _chunks(idx.size):
        done[c] = _tube_balls(Mb[c], kept[c], boxa[c], boxb[c], xa[c], h[c], t[c], Q[c], m[c], Y[c])
    ok[idx] = done
    return ok


#: Items per batch of the ball arithmetic of the tubes and point tests: every item is
#: independent there (elementwise ball operations and batched 4x4 products), so a batch
#: gives each item exactly the balls of one big batch; batches of this size keep the
#: temporaries in the processor's caches and out of fresh pages (measured, notes/kern4.md).
BALL_BATCH = 2048


def _chunks(n: int, size: int = BALL_BATCH):
    """Slices covering ``range(n)`` in batches of ``size``."""
    return [slice(a, min(a + size, n)) for a in range(0, n, size)] if n else []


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
    slice_row = ball_dot_rows_exact(tb.reshape(-1, 1, 4), Qb, exact_a=True, exact_b=True).reshape(-1, 4)  # t^T Q
    Yb = Ball(Y)
    YF = ball_dot_rows_exact(Yb, Fm.reshape(-1, 4, 1), exact_a=True).reshape(-1, 4)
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
        JQ = ball_dot_rows_exact(Ball(Jm, Jr), Qb if full else Qb[act], exact_b=True)
        sr = slice_row if full else slice_row[act]
        JQ = Ball(np.concatenate([JQ.mid[:, :3], sr.mid[:, None]], 1),
                  np.concatenate([JQ.rad[:, :3], sr.rad[:, None]], 1))
        YJ = ball_dot_rows_exact(Yb if full else Yb[act], JQ, exact_a=True)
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


def _chain_point(Mb: Ball, kept, x0, slice_dir, bounds=None):
    """Float chain point on the slice through ``x0`` with normal ``slice_dir``
    (Newton), and its point certificate: (x, ok, box).  ``bounds``: groups of items
    computed as separate batches before (:func:`_grouped_inverse`, :func:`_grouped_solve`)."""
    x = x0.copy()
    gathered = _gather_float(Mb.mid, kept)
    for _ in range(4):
        f, J = _system_float(Mb.mid, kept, x, slice_dir, x0, gathered)
        with np.errstate(all="ignore"):
            dx = _grouped_solve(J, f, bounds)
        x = x - np.where(np.isfinite(dx), dx, 0.0)
    ok, box = _krawczyk(Mb, kept, x, slice_dir, gathered, bounds)
    return x, ok, box


def _links(Mb: Ball, kept, xa, boxa: Ball, xb, boxb: Ball, depth: int = TUBE_BISECTIONS, bounds=None):
    """Whether consecutive certified points ``a``, ``b`` are joined by
    certified tubes: one tube, or (where it fails) a certified midpoint and
    two half tubes, bisecting up to ``depth`` times (as an adaptive certified
    path tracker halves its step).  Returns ok (P,).

    One level of bisection at a time, as one batch: the midpoints of every failed tube of the
    level, then all their half tubes (first halves and second halves of each group side by
    side).  Every item's tubes and points are those of bisecting it alone (elementwise ball
    operations, per-item LAPACK solves); the batches the recursion over halves used to make are
    kept as groups (``bounds``: items ``bounds[g]:bounds[g + 1]``) for the two fallbacks that act on
    a whole batch (a singular item's pseudo-inverse, a non-finite Newton solve's least squares:
    :func:`_grouped_inverse`, :func:`_grouped_solve`), so the records are the recursion's
    (tests/test_certify_identity9.py)."""
    bounds = _groups(bounds, xa.shape[0])
    ok = _tube(Mb, kept, boxa, boxb, xa, bounds)
    bad = np.flatnonzero(~ok & np.isfinite(boxa.rad).all(1) & np.isfinite(boxb.rad).all(1))
    if depth == 0 or bad.size == 0:
        return ok
    bb = np.searchsorted(bad, bounds)                 # group g's failed tubes: bad[bb[g]:bb[g + 1]]
    chord = boxb.mid[bad] - boxa.mid[bad]
    nrm = np.linalg.norm(chord, axis=1, keepdims=True)
    xm, okm, boxm = _chain_point(Mb[bad], kept[bad], 0.5 * (xa[bad] + xb[bad]), chord / np.where(nrm > 0, nrm, 1.0),
                                 bb)
    # the next level: per group with failed tubes its first halves (a, m), then its second halves (m, b)
    nb = bad.size
    spans = [(lo, hi) for lo, hi in zip(bb[:-1].tolist(), bb[1:].tolist()) if hi > lo]
    order = np.concatenate([np.r_[lo:hi, nb + lo:nb + hi] for lo, hi in spans])
    nbounds = np.concatenate([[0], np.cumsum([hi - lo for lo, hi in spans for _ in range(2)])])
    src = bad[order % nb]
    ba, bm, bz = boxa[bad], boxm, boxb[bad]
    xa2 = np.concatenate([xa[bad], xm])[order]
    xb2 = np.concatenate([xm, xb[bad]])[order]
    boxa2 = Ball._new(np.concatenate([ba.mid, bm.mid])[order], np.concatenate([ba.rad, bm.rad])[order])
    boxb2 = Ball._new(np.concatenate([bm.mid, bz.mid])[order], np.concatenate([bm.rad, bz.rad])[order])
    sub = _links(Mb[src], kept[src], xa2, boxa2, xb2, boxb2, depth - 1, nbounds)
    at = np.empty(2 * nb, int)
    at[order] = np.arange(2 * nb)
    ok[bad] = okm & sub[at[:nb]] & sub[at[nb:]]
    return ok


def _on_branch(item, arclength, ok_point, ok_link):
    """Points on the certified branch through the anchor: the anchor point
    (arclength 0) and every point whose chain of certified points and tubes
    back to the anchor is unbroken.  ``ok_link[p]``: the tube from the
    previous point towards the anchor to ``p``.  Points must be sorted by
    (item, arclength)."""
    side = np.sign(arclength).astype(int)
    key = item * 3 + side + 1
    rank = np.abs(arclength)
    good = ok_point & (ok_link | (side == 0))
    first_bad = np.full(int(key.max()) + 1 if key.size else 1, np.inf)
    np.minimum.at(first_bad, key[~good], rank[~good])
    anchor_bad = np.zeros(int(item.max()) + 1 if item.size else 1, bool)
    anchor_bad[item[(side == 0) & ~good]] = True
    return (rank < first_bad[key]) & ~anchor_bad[item]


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
    # the nine float coefficients as contiguous (P,) copies, not strided views of (P, 3, 3): the same
    # elementwise operations on the same values in the nine evaluations below (cert11: 4.5 -> 3.1 ms each
    # at 33k points)
    Mf = [[np.ascontiguousarray(M.mid[:, i, j]) for j in range(3)] for i in range(3)]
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
        vnaive, gx, gy = _rel_ball(M[i], Bp, Bq)
        vbox = vc + gx * Ball(np.zeros(i.size), dp) + gy * Ball(np.zeros(i.size), dq)
        excl = (vbox.is_nonzero() | vnaive.is_nonzero()) & good
        cp = (Ball(dp) * 2.0) / ((Ball(np.abs(xp[i])) + (dp + rp[i])).sqr() + 1.0)
        cq = (Ball(dq) * 2.0) / ((Ball(np.abs(xq[i])) + (dq + rq[i])).sqr() + 1.0)
        lb = np.minimum(cp.lower(), cq.lower())
        lower[i[excl]] = np.maximum(lb[excl], 0.0)
    return lower, upper, est


def _target_range(cs, B, psi0, targets, min_pad, margin):
    """Arclength range per submesh: the hull of 0 and the chain parameters of
    the nearest chain points to the other positions, padded on each side by
    ``margin`` of its length, at least ``min_pad``.

    The nearest point of each submesh to each position over all submeshes at once, one position at a
    time (a segmented first minimum: ``np.minimum.at`` of the distances, then of the indices of the
    points at that minimum), not a loop over submeshes: the same distances (``np.linalg.norm`` of the
    same 4-vectors) and the first point at the minimum in the points' order, as ``np.argmin`` of each
    submesh's points in that order chose it (cert11: 10 -> 8 ms on 16b's 32866 points; a loop over
    the submeshes where a distance is not finite, whose ``argmin`` treats NaN its own way)."""
    lo = np.zeros(B)
    hi = np.zeros(B)
    if targets is not None and len(targets):
        item = cs.item
        P = item.size
        pos = np.arange(P)
        first = np.empty((len(targets), B), np.intp)
        for n in range(len(targets)):
            d = np.linalg.norm(cs.psi - targets[n][item], axis=1)
            if not np.isfinite(d).all():
                return _target_range_by_submesh(cs, B, targets, min_pad, margin)
            dmin = np.full(B, np.inf)
            np.minimum.at(dmin, item, d)
            f = np.full(B, P)
            np.minimum.at(f, item, np.where(d == dmin[item], pos, P))
            first[n] = f
        sk = cs.arclength[first]                            # (N, B); every submesh has its anchor point
        kmin, kmax = sk.min(0), sk.max(0)
        lo = np.where(kmin < 0.0, kmin, 0.0)                # min(0.0, x), max(0.0, x) of Python floats
        hi = np.where(kmax > 0.0, kmax, 0.0)
    width = hi - lo
    pad = np.maximum(margin * width, min_pad)
    return lo - pad, hi + pad


def _target_range_by_submesh(cs, B, targets, min_pad, margin):
    """:func:`_target_range` submesh by submesh (``np.argmin`` of each one's distances)."""
    lo = np.zeros(B)
    hi = np.zeros(B)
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


def _normalised_chain_jacobians(Tf, cs, kept):
    """The kept relations' Jacobian (angle coordinates) at every chain point, each row scaled by its
    relation's coefficient size, non-finite entries 0: (P, 3, 4).  The Jacobian is the one
    :func:`~algebra.continuation.follow_chain` evaluated at each point (``cs.jacobian``, the same bits as
    evaluating it again), if it kept it."""
    k = kept[cs.item]
    J = chain_jacobian(Tf[cs.item], cs.psi, k)[1] if cs.jacobian is None else cs.jacobian
    # each relation's coefficient size once per submesh, then gathered (the norm of the same 3x3 block,
    # reduced alike: the bits of the norm of the gathered copies, a tenth of the work)
    scale = np.linalg.norm(Tf, axis=(2, 3))[cs.item[:, None], k]
    Jn = J / np.maximum(scale[:, :, None], 1e-300)
    return np.where(np.isfinite(Jn), Jn, 0.0)


def _smallest_singular_values(Jn):
    """LAPACK's smallest singular value of each item of ``Jn`` (numpy.linalg.svd: one LAPACK call per
    item, so an item's value does not depend on the batch it is in), None where the SVD fails."""
    try:
        return np.linalg.svd(Jn, compute_uv=False)[:, -1]
    except np.linalg.LinAlgError:
        return None


def _chain_conditioning(Tf, cs, kept):
    """Smallest singular value of the kept relations' Jacobian (angle
    coordinates, each row scaled by its relation's coefficient size) at every
    chain point: it vanishes at a singular point of the chain (a node, where
    branches of the chain cross) and is small near one that a perturbation
    has split.  (:func:`_node_limits` compares it with its value at the anchor through
    :func:`_conditioning_low`, which takes the SVD only where it is needed.)"""
    s = _smallest_singular_values(_normalised_chain_jacobians(Tf, cs, kept))
    return np.zeros(cs.item.size) if s is None else s


#: Unit roundoff of binary64 and an absolute term for underflow in the a-priori bounds below.
_U = 2.0 ** -53
_UNDERFLOW = 1e-300


def _gamma(n):
    return n * _U / (1 - n * _U)


def _minor_signs(G, t, positive: bool):
    """(P,) bool for symmetric float Gram matrices ``G`` (``G[i][j]`` (P,) arrays, ``G[i][j] is
    G[j][i]``) and shifts ``t`` (P,): with ``positive``, where ``G - t I`` is certainly positive
    definite (its three leading principal minors certainly positive: Sylvester); otherwise where it
    certainly has a negative eigenvalue (a leading minor certainly negative: ``d1`` or ``d2 < 0`` by
    interlacing, ``d3 < 0`` as the product of the eigenvalues).  In floating point with a-priori error
    bounds: ``A = fl(G - s I)`` is within ``u (|G_ii| + |s|)`` of ``G - s I`` on its diagonal (so within
    that in the 2-norm), so ``s`` is ``t`` moved outwards by twice that for each test; a minor of ``A``
    evaluated by cofactors (at most 5 roundings on a path) is within ``gamma_6`` x its absolute-value
    expression (+ an underflow term) of the exact one (Higham, Accuracy and Stability, 3.1).
    (One test per call: the callers use one of the two at each shift; cert11: until bbcd02e both were
    computed and one dropped, the same operations for the one kept.)"""
    with np.errstate(all="ignore"):
        eta = np.nextafter(4 * _U * (np.maximum(np.maximum(np.abs(G[0][0]), np.abs(G[1][1])), np.abs(G[2][2]))
                                     + np.abs(t)), np.inf)
        shift = np.nextafter(t + eta, np.inf) if positive else np.nextafter(t - eta, -np.inf)
        a = [[G[i][j] - shift if i == j else G[i][j] for j in range(3)] for i in range(3)]
        b = [[np.abs(x) for x in row] for row in a]
        g = 1.0 + 16 * _U                     # the bounds' own rounding (sums and products of non-negatives)
        d1 = a[0][0]
        d2 = a[0][0] * a[1][1] - a[0][1] * a[1][0]
        e2 = (_gamma(3) * (b[0][0] * b[1][1] + b[0][1] * b[1][0]) + _UNDERFLOW) * g
        c = (a[1][1] * a[2][2] - a[1][2] * a[2][1], a[1][0] * a[2][2] - a[1][2] * a[2][0],
             a[1][0] * a[2][1] - a[1][1] * a[2][0])
        cb = (b[1][1] * b[2][2] + b[1][2] * b[2][1], b[1][0] * b[2][2] + b[1][2] * b[2][0],
              b[1][0] * b[2][1] + b[1][1] * b[2][0])
        d3 = a[0][0] * c[0] - a[0][1] * c[1] + a[0][2] * c[2]
        e3 = (_gamma(6) * (b[0][0] * cb[0] + b[0][1] * cb[1] + b[0][2] * cb[2]) + _UNDERFLOW) * g
        if positive:
            return (d1 > 0) & (d2 > e2) & (d3 > e3)
        return (d1 < 0) | (d2 < -e2) | (d3 < -e3)


def _sigma_decided(Jn, thr):
    """``(above, below)`` (P,) bool: where LAPACK's smallest singular value ``s`` of ``Jn`` (P, 3, 4) is
    certainly ``>= thr`` / ``< thr`` without computing it.  With ``sigma`` the exact smallest singular
    value, ``|s - sigma| <= e = SVD_VALUE_MARGIN |Jn|_F`` (LAPACK's error bound, with a wide margin:
    ``algebra.tolerances``); ``sigma^2`` is the smallest eigenvalue of the Gram matrix ``Jn Jn^T``
    (3x3), whose float value ``G`` (symmetric: each entry computed once) is within
    ``gamma_4 |Jn|_F^2`` of it in the 2-norm (Weyl: so are the eigenvalues).  So ``s >= thr`` where
    ``sigma > thr + 2e``, i.e. ``G - t I`` certainly positive definite for
    ``t >= (thr + 2e)^2 + gamma_4 |Jn|_F^2``, and ``s < thr`` where ``sigma < thr - 2e``, i.e.
    ``G - t I`` certainly not positive semidefinite for ``t <= (thr - 2e)^2 - gamma_4 |Jn|_F^2``
    (:func:`_minor_signs`).  Neither where that decides nothing (within about ``2e`` of the
    threshold, or non-finite): those items take the SVD."""
    with np.errstate(all="ignore"):
        R = np.ascontiguousarray(np.moveaxis(Jn, 0, 2))             # (3, 4, P): contiguous rows of items
        G = [[None] * 3 for _ in range(3)]
        for i in range(3):
            for j in range(i, 3):
                G[i][j] = G[j][i] = ((R[i, 0] * R[j, 0] + R[i, 1] * R[j, 1]) + R[i, 2] * R[j, 2]) + R[i, 3] * R[j, 3]
        fro2 = np.nextafter((G[0][0] + G[1][1] + G[2][2]) * (1 + 8 * _U), np.inf)      # >= |Jn|_F^2
        e = np.nextafter(SVD_VALUE_MARGIN * np.sqrt(fro2), np.inf)
        eta = np.nextafter(8 * _U * fro2, np.inf)                                     # >= gamma_4 |Jn|_F^2
        hi = np.nextafter(thr + 2.0 * e, np.inf)
        lo = np.nextafter(thr - 2.0 * e, -np.inf)
        t_hi = np.nextafter(np.nextafter(hi * hi, np.inf) + eta, np.inf)
        t_lo = np.nextafter(np.nextafter(lo * lo, -np.inf) - eta, -np.inf)
        above = _minor_signs(G, t_hi, True)
        # the negative test only where it can count (not above: the answer is ``below & ~above``);
        # elementwise, so an item's answer is the one of testing every item
        below = np.zeros(above.shape, bool)
        rest = np.flatnonzero(~above)
        if rest.size:
            below[rest] = _minor_signs([[x[rest] for x in row] for row in G], t_lo[rest], False)
        ok = np.isfinite(fro2) & np.isfinite(thr)
    return above & ok, below & ok & (lo > 0) & ~above


def _conditioning_low(Tf, cs, kept, B, at0):
    """Where :func:`_chain_conditioning` ``g`` is below ``NODE_FRACTION`` x ``g0``, the largest ``g`` at
    each submesh's anchor points (``at0``), the same comparisons as computing ``g`` everywhere: LAPACK's
    SVD at the anchor points and at the points :func:`_sigma_decided` leaves undecided (near the
    threshold), the rest decided by the balls.  Where an SVD fails (``LinAlgError``, as it would for
    the batch of every point) no point is below (``g`` all 0, as :func:`_chain_conditioning` returns).
    Measured: the SVD of every point was 14 / 46 / 54 ms of the 18c / 23r / 16b certificates."""
    Jn = _normalised_chain_jacobians(Tf, cs, kept)
    low = np.zeros(cs.item.size, bool)
    anchors = np.flatnonzero(at0)
    g_anchor = _smallest_singular_values(Jn[anchors])
    if g_anchor is None:
        return low
    g0 = np.zeros(B)
    np.maximum.at(g0, cs.item[anchors], g_anchor)
    thr = NODE_FRACTION * g0[cs.item]
    low[anchors] = g_anchor < thr[anchors]
    rest = np.flatnonzero(~at0)
    above, below = _sigma_decided(Jn[rest], thr[rest])
    low[rest[below]] = True
    near = rest[~(above | below)]
    if near.size:
        g_near = _smallest_singular_values(Jn[near])
        if g_near is None:
            return np.zeros(cs.item.size, bool)
        low[near] = g_near < thr[near]
    return low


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
    g = np.hypot(ga, gb) / np.maximum(np.linalg.norm(M, axis=(1, 2)), 1e-300)
    g0 = np.zeros(B)
    np.maximum.at(g0, cs.item[at0], g[at0])
    low = g < NODE_FRACTION * g0[cs.item]
    low |= _conditioning_low(Tf, cs, kept, B, at0)
    lim_lo = np.full(B, -np.inf)
    lim_hi = np.full(B, np.inf)
    neg = low & (cs.arclength < 0)
    pos = low & (cs.arclength > 0)
    np.maximum.at(lim_lo, cs.item[neg], cs.arclength[neg])
    np.minimum.at(lim_hi, cs.item[pos], cs.arclength[pos])
    return lim_lo, lim_hi


def _measured_range(Tf, psi0, kept, length, targets, min_pad, margin, max_step=None):
    """Follow the chains and choose the arclength range measured (module
    docstring, "The stretch" and "The branch"): ``(cs, r_lo, r_hi, b_lo,
    b_hi, h_lo, h_hi, follow)``; ``h_lo, h_hi`` the data's own stretch (for
    one position +-``DEFAULT_LENGTH``), the window of the lower bound behind
    ``rigid``; ``b_lo, b_hi`` the fixed stretch (at least
    +-``SEQUENCE_LENGTH`` for a sequence), always certified; ``r_lo, r_hi``
    the whole branch followed (``BRANCH_LENGTH`` each way, sampled at the
    step of the data's stretch), the range of every bound that withholds
    ``flexible``."""
    B = psi0.shape[0]
    if length is not None:
        follow = np.broadcast_to(np.asarray(length, float), (B,)).copy()
        cs = follow_chain(Tf, psi0, kept, follow, max_step=max_step)
        return cs, -follow, follow, -follow, follow, -follow, follow, follow
    if targets is not None and len(targets) > 1:
        span = np.linalg.norm(targets - psi0[None], axis=2).max(0)
        base = np.maximum(SEQUENCE_LENGTH, np.minimum(FOLLOW_SPAN_FACTOR * span + 2 * min_pad, MAX_FOLLOW))
    else:
        targets = None
        base = np.full(B, DEFAULT_LENGTH)
    step = np.maximum(base / 12.0, 1e-4) if max_step is None else max_step
    follow = np.maximum(base, BRANCH_LENGTH)
    cs = follow_chain(Tf, psi0, kept, follow, max_step=step)
    if targets is None:
        return cs, -follow, follow, -base, base, -base, base, follow
    # the data's own stretch; a submesh whose fold angles do not move while others do gets +-(the
    # largest span), and a sequence that does not move at all the fixed stretch (as one position)
    still = ~(span > STILL_SPAN)
    moving = span[~still]
    still_len = DEFAULT_LENGTH if moving.size == 0 else max(float(moving.max()) * (1 + margin), min_pad)
    h_lo, h_hi = _target_range(cs, B, psi0, targets, min_pad, margin)
    h_lo = np.where(still, -still_len, h_lo)
    h_hi = np.where(still, still_len, h_hi)
    b_lo, b_hi = np.minimum(h_lo, -SEQUENCE_LENGTH), np.maximum(h_hi, SEQUENCE_LENGTH)
    return cs, np.minimum(h_lo, -follow), np.maximum(h_hi, follow), b_lo, b_hi, h_lo, h_hi, follow


def _sorted_points(cs, keep):
    """Chain points in the range, sorted by (submesh, arclength)."""
    idx = np.flatnonzero(keep)
    order = np.lexsort((cs.arclength[idx], cs.item[idx]))
    idx = idx[order]
    return cs.item[idx], cs.psi[idx], cs.tangent[idx], cs.arclength[idx]


def _certified_branch(T: Ball, kept, item, psi_pts, tang, s):
    """Certify the points (tangent coordinates) and the tubes between
    consecutive ones; returns (x, ok_point, box, on_branch)."""
    xt = np.tan(0.5 * psi_pts)
    slice_dir = tang * (1.0 + xt * xt) * 0.5
    sn = np.linalg.norm(slice_dir, axis=1, keepdims=True)
    slice_dir = slice_dir / np.where(sn > 0, sn, 1.0)
    Mb = _rows_of(T, item)                       # T[item], not copied (:class:`_Rows`)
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
    _, _, est = _gap_bounds(_rows_of(T, item[i]), dropped[item[i]], Ball(np.tan(0.5 * psi_pts[i])),
                            np.zeros(i.size, bool))
    worst = np.zeros(B)
    np.maximum.at(worst, item[i], np.where(np.isfinite(est), est, np.inf))
    return bool((worst < tol).all())


def _certify_some(T: Ball, kept, item, psi_pts, tang, s, todo):
    """:func:`_certified_branch` on the points ``todo`` (for each submesh and
    direction a run from the anchor outwards); the others are not certified
    (they end the certified branch) and get the float point as their box."""
    n = item.size
    ok = np.zeros(n, bool)
    branch = np.zeros(n, bool)
    box = Ball(np.tan(0.5 * psi_pts))
    i = np.flatnonzero(todo)
    if i.size:
        _, ok_i, box_i, br_i = _certified_branch(T, kept, item[i], psi_pts[i], tang[i], s[i])
        ok[i], branch[i] = ok_i, br_i
        box[i] = box_i
    # ``todo`` holds, for each submesh and direction, a run from the anchor: the branch certified on it is the
    # branch of all points (a point outside ``todo`` is not certified, so the branch ends before it)
    return ok, box, branch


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
    lo, hi, est = _gap_bounds(_rows_of(T, item), dropped[item], box, ok & branch)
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


def _notes(cs, B, stretch, short, broken, at_node, n_points, n_cert, upper):
    notes = []
    for b in range(B):
        why = []
        if n_points[b] <= 1 and stretch[b] == 0:
            why.append("the chain cannot leave the configuration: it is a singular point of the vertex relations "
                       "(e.g. a flat state where two branches cross)")
        elif short[b]:
            stops = "; ".join(STOP_NAMES[int(x)] for x in cs.stop[b])
            if broken[b]:
                stops = (f"{n_points[b] - n_cert[b]} of {n_points[b]} chain points or tubes not certified "
                         f"(a singular point or a branch jump); " + stops)
            if at_node[b]:
                stops = "near a node of the tested relation's curve; " + stops
            why.append(f"certified stretch of the chain only {stretch[b]:.3g} rad < {MIN_STRETCH} rad ({stops})")
        elif not np.isfinite(upper[b]):
            why.append("no certified point of the tested relation's curve near the chain")
        notes.append("; ".join(why))
    return notes
