"""The certificate's internals as they were before cert9's speed-ups (main fd58708: algebra/certificate.py's ``_submesh_records``, algebra/submeshes.py's ``_grid_submeshes``, algebra/defect.py's
the class ``_Kept``, ``_float_inverse``, ``_krawczyk_core``, ``_krawczyk``, ``_tube``, ``_chain_point`` and ``_links``), verbatim.

tests/test_certify_identity9.py installs these in place of the current ones and checks that every
certificate comes out the same, as a dict: the bisections of the certified tubes (``_links``) run one
level at a time as one batch (the recursion's batches kept as groups for the whole-batch fallbacks of
the float inverse and the Newton solves) change no number and no record.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from algebra.certificate import RELATION_NAMES, SubmeshCertificate, VANISHING_ABS, VANISHING_REL
from algebra.genericity import tri_name
from algebra.ball64 import Ball
from algebra.bricard import _nested, poly_basis, relation_form
from algebra.continuation import batched_pinv, batched_solve
from algebra.defect import _XV, _YV, _chunks, _chord_frames, _gather_float, _krawczyk_balls, _system_float, _tube_balls
from algebra.errors import AlgebraInputError
from algebra.tolerances import KRAWCZYK_INFLATION, TUBE_BISECTIONS

def _float_inverse(Mf, kept, m, slice_dir, J0=None):
    """Float inverse of the system's Jacobian at ``m`` (the Krawczyk preconditioner).  ``J0``: that
    Jacobian (``_system_float(Mf, kept, m, slice_dir, m)[1]``), if the caller has it already."""
    if J0 is None:
        _, J0 = _system_float(Mf, kept, m, slice_dir, m)
    with np.errstate(all="ignore"):
        J0 = np.where(np.isfinite(J0), J0, 0.0)
        try:
            Y = np.linalg.inv(J0)
        except np.linalg.LinAlgError:
            Y = batched_pinv(J0)
    return np.where(np.isfinite(Y), Y, 0.0)


def _krawczyk_core(Mb: Ball, kept, m, r, slice_dir, g: Ball, J0=None):
    """One Krawczyk test of the kept relations plus the slice
    ``slice_dir . x = const`` on the boxes ``X = m +- r`` ((P, 4) floats).

    ``g`` (Ball (P,)) encloses the slice residual at ``m`` for every slice
    offset considered (0 for a single slice through ``m``; an interval for a
    tube).  With ``Y`` the float inverse of the Jacobian at ``m``,
    ``K = m - Y F(m) + (I - Y J(X)) (X - m)``; ``K`` inside the interior of
    ``X`` proves, for every slice offset in ``g``, exactly one solution in
    ``X``, and every Jacobian in ``J(X)`` nonsingular (Krawczyk 1969, Rump
    1983).  ``J0``: the float Jacobian of the system at ``m``, if the caller has it (else computed).
    Returns (inside (P,), K Ball (P, 4))."""
    P = m.shape[0]
    Y = _float_inverse(Mb.mid, kept, m, slice_dir, J0)  # (for the whole batch: a singular item's fallback)
    inside = np.zeros(P, bool)
    Km, Kr = np.empty((P, 4)), np.empty((P, 4))
    for c in _chunks(P):
        inside[c], K = _krawczyk_balls(Mb[c], kept[c], m[c], r[c], slice_dir[c], g[c], Y[c])
        Km[c], Kr[c] = K.mid, K.rad
    return inside, Ball(Km, Kr)


def _krawczyk(Mb: Ball, kept, xt, slice_dir, gathered=None):
    """Krawczyk test around ``xt`` (P, 4) for the kept relations + slice
    ``slice_dir . (x - xt) = 0``, at rising box sizes.  Returns (ok (P,), box
    Ball (P, 4)): a unique chain point on the slice in each certified box.
    ``gathered``: :func:`_gather_float` of ``(Mb.mid, kept)``, if the caller took it."""
    P = xt.shape[0]
    ok = np.zeros(P, bool)
    box = Ball(xt.copy(), np.full((P, 4), np.inf))
    scale = 1.0 + np.abs(xt).max(1)
    f0, J0 = _system_float(Mb.mid, kept, xt, slice_dir, xt, gathered)
    with np.errstate(all="ignore"):
        newton = np.abs(batched_solve(J0, f0)).max(1)
    for factor in KRAWCZYK_INFLATION:
        idx = np.flatnonzero(~ok)
        if idx.size == 0:
            break
        r = np.maximum(factor * newton[idx], 1e-13 * factor * scale[idx])
        r = np.minimum(r, 1e-3 * scale[idx])
        # J0[idx]: the Jacobian at xt[idx] (elementwise: the rows of evaluating it for those items)
        inside, K = _krawczyk_core(Mb[idx], kept[idx], xt[idx], np.repeat(r[:, None], 4, 1), slice_dir[idx],
                                   Ball(np.zeros(idx.size)), J0[idx])
        good = idx[inside]
        ok[good] = True
        box.mid[good] = K.mid[inside]
        box.rad[good] = K.rad[inside]
    return ok, box


def _tube(Mb: Ball, kept, boxa: Ball, boxb: Ball, xa):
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
        try:
            Y = np.linalg.inv(np.where(np.isfinite(J0), J0, 0.0))
        except np.linalg.LinAlgError:   # (for the whole batch, as before: the chunks below share it)
            Y = batched_pinv(J0)
    Y = np.where(np.isfinite(Y), Y, 0.0)
    done = np.zeros(idx.size, bool)
    for c in _chunks(idx.size):
        done[c] = _tube_balls(Mb[c], kept[c], boxa[c], boxb[c], xa[c], h[c], t[c], Q[c], m[c], Y[c])
    ok[idx] = done
    return ok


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
    ok, box = _krawczyk(Mb, kept, x, slice_dir, gathered)
    return x, ok, box


def _links(Mb: Ball, kept, xa, boxa: Ball, xb, boxb: Ball, depth: int = TUBE_BISECTIONS):
    """Whether consecutive certified points ``a``, ``b`` are joined by
    certified tubes: one tube, or (where it fails) a certified midpoint and
    two half tubes, bisecting up to ``depth`` times (as an adaptive certified
    path tracker halves its step).  Returns ok (P,)."""
    ok = _tube(Mb, kept, boxa, boxb, xa)
    bad = np.flatnonzero(~ok & np.isfinite(boxa.rad).all(1) & np.isfinite(boxb.rad).all(1))
    if depth == 0 or bad.size == 0:
        return ok
    chord = boxb.mid[bad] - boxa.mid[bad]
    nrm = np.linalg.norm(chord, axis=1, keepdims=True)
    xm, okm, boxm = _chain_point(Mb[bad], kept[bad], 0.5 * (xa[bad] + xb[bad]), chord / np.where(nrm > 0, nrm, 1.0))
    first = _links(Mb[bad], kept[bad], xa[bad], boxa[bad], xm, boxm, depth - 1)
    second = _links(Mb[bad], kept[bad], xm, boxm, xb[bad], boxb[bad], depth - 1)
    ok[bad] = okm & first & second
    return ok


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
            a = np.arange(kept.shape[0])
            rel = (_nested(Mb[a[None, :], kept.T]), _XV[kept.T], _YV[kept.T])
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
        Jm[a, r3, self.ix] += dx.mid
        Jr[a, r3, self.ix] += dx.rad
        Jm[a, r3, self.iy] += dy.mid
        Jr[a, r3, self.iy] += dy.rad
        return Jm, Jr


def _grid_submeshes(F, G):
    rows, cols = G.shape
    if rows < 4 or cols < 4:
        return np.zeros((0, 16), np.int64), np.zeros(0, np.int64), np.zeros((0, 2), np.int64)
    i, j = np.meshgrid(np.arange(rows - 3), np.arange(cols - 3), indexing="ij")
    i = i.ravel()
    j = j.ravel()
    a, b = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    idx = G[i[:, None] + a.ravel()[None], j[:, None] + b.ravel()[None]]
    # the orientation of the grid decides which way the local grid runs
    c = idx[:, [5, 6, 10, 9]]
    fkey = {tuple(np.roll(f, -int(np.argmin(f)))): n for n, f in enumerate(F.tolist())}
    f0 = tuple(np.roll(c[0], -int(np.argmin(c[0]))).tolist())
    if f0 in fkey:
        cf = [fkey[tuple(np.roll(x, -int(np.argmin(x))).tolist())] for x in c]
    else:   # faces run the other way: mirror the local grid (swap a and b)
        idx = idx.reshape(-1, 4, 4).transpose(0, 2, 1).reshape(-1, 16)
        c = idx[:, [5, 6, 10, 9]]
        try:
            cf = [fkey[tuple(np.roll(x, -int(np.argmin(x))).tolist())] for x in c]
        except KeyError:
            raise AlgebraInputError("faces do not match grid_shape") from None
    return idx, np.asarray(cf, np.int64), np.stack([i, j], 1)


def _submesh_records(inp, co, checks, h_report, gen, dres, opts) -> list:
    """One :class:`SubmeshCertificate` per 3x3 submesh."""
    sub, N, tol = inp.sub, inp.n_positions, opts.tol
    self_res, bres = checks
    hdeg, hsize, hodd = h_report
    below = (dres.upper_branch < tol) & (dres.estimate_range < tol)
    status = np.where(below & ~dres.short, "below_tol", np.where(dres.lower > tol, "above_tol",
                                                                  np.where(below, "short", "undecided")))
    status = np.where(co.degenerate, "degenerate", status)
    subs = []
    for b in range(len(sub)):
        g = {k: tri_name(v[b]) for k, v in gen.mesh_cond.items()}
        g["samples (30) (33) (34)"] = f"{int(gen.n_good[b])} of {N} certified"
        small = [nm for nm, v in gen.coef_sizes.items() if v[b] <= VANISHING_REL * gen.delta + VANISHING_ABS]
        if small:
            g["vanishing to data precision"] = ", ".join(small)
        subs.append(SubmeshCertificate(
            origin=tuple(int(x) for x in sub.origin[b]), central_face=int(sub.central_face[b]),
            vertices=tuple(int(x) for x in sub.index[b]),
            defect=float(dres.upper[b]), defect_lower=float(dres.lower[b]),
            defect_estimate=float(dres.estimate[b]), defect_status=str(status[b]),
            dropped_relation=RELATION_NAMES[int(dres.dropped[b])],
            chain={"range": [float(x) for x in dres.length[b]], "reach": [float(x) for x in dres.reach[b]],
                   "stop": list(dres.stop_reasons(b)), "points": int(dres.n_points[b]),
                   "certified": int(dres.n_certified[b]),
                   "certified_stretch": [float(x) for x in dres.stretch[b]]},
            bricard_residual=float(bres[b]), self_check=float(self_res[b]),
            property_A=tri_name(gen.property_A[b]), genericity=g, n_good_samples=int(gen.n_good[b]),
            H={"degree_bound": 32, "degree": int(hdeg[b]), "normalized_size": float(hsize[b]),
               "odd_part_relative": float(hodd[b])},
            note=(f"degenerate vertex star (|sin| of a sector angle {co.sins[:, b].min():.1e} < {co.deg_thr:.0e}): "
                  f"a face can turn about a straight hinge, which the vertex relations do not describe"
                  if co.degenerate[b] else dres.note[b])))
    return subs
