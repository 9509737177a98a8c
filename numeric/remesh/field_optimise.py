"""Cross fields by optimisation (paper 3.2.2 for planar faces, 3.3 / (27) for skew faces).

Where the per-face pencil of :mod:`.cross_field` has no real solution, or is
noisy (the sampling grid nearly conjugate, where (25) collapses, see
:mod:`.fundamental_form`), the paper re-formulates the task as an
optimisation in which the vertices move too.  Variables (3.2.2's list):

- the vertices of two combinatorially equal quad meshes S, S' (start: the pair);
- unit normals ``n_f`` per face of each mesh carrying a form (planar case: S and
  S'; skew case: the difference mesh ``S' - S``, 3.3);
- the coordinates ``alpha, beta`` of ``r1, r2`` (24) per face of those meshes;
- the matrices ``Lambda_f`` (three entries) of their second fundamental forms;
- ``t_f, tbar_f`` per face in the coordinates of the basis (22) of S.

Residuals (each a constraint of 3.2.2, weighted, :class:`FieldWeights`):

- (8) per face, relative to the face's squared diagonal: S, S' checkerboard-isometric;
- ``<n_f, b1> = <n_f, b2> = 0``, ``|n_f|^2 = 1``, with b1, b2 of (22) (substituted);
- (23) = (24): ``n x (n_1 - n_-1) = alpha_1 b1 + alpha_2 b2`` and the same for r2
  (one-sided at the boundary, as :mod:`.fundamental_form`);
- (25): ``Pi_f(b1, r1) = Pi_f(b2, r2) = 0``, i.e. ``Lambda_f[0] . alpha = 0`` and
  ``Lambda_f[1] . beta = 0``, with ``|Lambda_f|_F = 1``.  Where b1, b2 are not
  conjugate these determine (25)'s matrix up to its factor lambda, which the paper
  calls irrelevant; the normalisation fixes it and, unlike (25) written out, does not
  collapse to 0 on a (nearly) conjugate grid, where the two conditions coincide and
  the smoothness terms decide;
- (26): ``t^T Lambda_f tbar = t^T Lambda_f' tbar = 0`` (planar); (27): ``t^T G_f tbar
  = 0`` with the Gram matrix of (22) and ``t^T Lambda_f' tbar = 0`` on the
  difference mesh (skew);
- ``|t|^2 = |tbar|^2 = 1`` (lengths on S);
- smoothness (3.2.2 "with smoothness"): ``t`` (and ``tbar``) as 3-vectors of
  neighbouring faces equal, after combing (:mod:`.combing`); ``Lambda_f`` of
  neighbours equal (weak);
- proximity of S, S' to the given pair (not in the paper's list: without it the
  vertices drift to a flat, form-less pair; Jiang et al. keep closeness too).

Solved by the project's LM (numeric.lm, Madsen et al.) on one residual block
whose Jacobian is a finite difference on the structural sparsity pattern,
columns grouped (:mod:`.fdblock`; about 50 residual evaluations per Jacobian,
0.13 s for 64 faces).  Analytic Jacobians for the eleven constraint types
would be faster per iteration but are a lot of hand code; scipy's
``least_squares`` (trf, LSMR steps, same sparse finite differences) was
measured first: it hit 400 evaluations without converging (61 s for 64 faces),
LM with exact sparse steps converges in tens of iterations.

Outcome per face: the relative residual of (26) / (27) on the optimised
meshes, and ``unsolved`` faces where it stays above ``CONJUGACY_TOL`` or
where ``t`` and ``tbar`` nearly coincide (``|sin| < CROSS_SIN_MIN``), or
whose parallelogram degenerated (``PARALLELOGRAM_MIN``): no real conjugate
pair near the given surfaces (negative curvature without Prop. 2.8's
condition), named by :meth:`FieldResult.message`.

Measured (7 x 7 pairs, ``tests/test_remesh_field_optimise.py``): the planar
case converges on a sphere pair, sheared or on its conjugate grid, to (26)
~1e-13 on both surfaces in about 23 LM iterations, the surfaces moving 1.4 %
of the bbox diagonal; on the catenoid / helicoid pair it meets (26) only by
collapsing the cross (|sin| 1e-6): unsolved, as Prop. 2.8 predicts.  The skew
case is weaker: the difference mesh is small, the vertices drift (12 % of the
diagonal after 160 iterations, or a degenerated difference face), so the
pipeline uses the skew pencil, which 3.3 shows always solvable, and calls
this only for faces where the pencil is degenerate.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import MeshError
from .combing import comb_cross_field
from .fdblock import FDBlock
from .cross_field import _ranges, conjugate_cross_field, skew_cross_field
from .fundamental_form import checkerboard_second_form, face_neighbours
from .pairs import SurfacePair

__all__ = ["FieldWeights", "FieldResult", "optimise_cross_field", "CONJUGACY_TOL", "CROSS_SIN_MIN"]

#: Relative residual of (26) / (27) (|Pi(t, tbar)| / (|Lambda| |t| |tbar|)) accepted as conjugate.
CONJUGACY_TOL = 1e-6
#: |sin| of the angle between t and tbar below this: the cross has collapsed to a line.
CROSS_SIN_MIN = 0.2
#: Factor of the smoothness weights in the second solve (the first selects a smooth field; the
#: second, started there, meets the constraints per face: measured, any smoothness left makes the
#: optimum a compromise with (26) at 1e-6).
SHARPEN = 0.0
#: Factor of the proximity weight in the second solve.  Measured: any proximity left makes
#: the optimum a compromise with (8) (the sampled pair is isometric to O(h^2) only) and LM
#: converge linearly; without it the constraints form a consistent system, LM converges
#: (26) to 1e-13 in about 20 iterations and the damped steps keep the vertices near the
#: first solve's (displacement reported: 1.4 % of the bbox diagonal on a 7 x 7 sphere pair).
SHARPEN_PROXIMITY = 0.0
#: A face whose inscribed parallelogram (of S, S' or the difference mesh) shrank below this
#: fraction of its start area has degenerated: its form means nothing, the face is unsolved.
PARALLELOGRAM_MIN = 1e-3
#: Floor of the residual scales of (23)-(25) (median |r|, |alpha|; mean edge length 1, where
#: they are about twice the curvature times the edge).  Measured: a flat mesh (a plane, |r| = 0)
#: with the old floor 1e-8 weighted (23) by 1e8 and LM stalled at (26) 5e-5.
SCALE_FLOOR = 1e-2
#: LM iterations of the first (smoothing) solve; measured: it stalls after about 6.
SMOOTH_ITERATIONS = 15
#: LM iterations of the second solve.
MAX_ITERATIONS = 200


@dataclass(frozen=True)
class FieldWeights:
    """Weights of the residual groups (module docstring), squared-residual weights."""

    iso: float = 1.0
    frame: float = 1.0
    r: float = 1.0
    form: float = 1.0
    conj: float = 1.0
    unit: float = 1.0
    smooth: float = 0.1
    form_smooth: float = 0.01
    proximity: float = 0.1


@dataclass(frozen=True)
class FieldResult:
    """t, tbar : (nF, 2) coordinates in the basis (22) of S; vectors, vectors_bar :
    (nF, 3) on S; V0, V1 : the optimised S, S'; residual : (nF, 2) relative residual
    of (26) (planar) or (27) (skew) on S, S' with the optimised forms; cross_sin : (nF,)
    |sin| of the angle between t and tbar; isometry : max relative residual of (8);
    displacement : largest vertex move over the pair's bbox diagonal; unsolved : (nF,)
    bool; skew : the case; evaluations (LM iterations), seconds, status (LM's message)."""

    t: np.ndarray
    tbar: np.ndarray
    vectors: np.ndarray
    vectors_bar: np.ndarray
    V0: np.ndarray
    V1: np.ndarray
    residual: np.ndarray
    cross_sin: np.ndarray
    isometry: float
    displacement: float
    unsolved: np.ndarray
    skew: bool
    evaluations: int
    seconds: float
    status: str

    @property
    def solved(self) -> bool:
        return not bool(self.unsolved.any())

    def message(self) -> str:
        """One line naming the faces without a real conjugate pair ('' when none)."""
        bad = np.flatnonzero(self.unsolved)
        if not bad.size:
            return ""
        eq = "(27)" if self.skew else "(26)"
        why = ("" if self.skew else " (as with negative curvature without Prop. 2.8's condition)")
        return (f"{bad.size} of {self.unsolved.size} faces: no real cross field satisfies {eq} near the given "
                f"surfaces{why}: faces {_ranges(bad)} (max residual {np.nanmax(self.residual):.1e}, "
                f"min |sin(t, tbar)| {self.cross_sin.min():.2f}, surfaces moved {self.displacement:.1e} "
                f"of the bbox diagonal)")


class _Layout:
    """Slices of the flat variable vector."""

    def __init__(self, nV, nF, n_forms):
        self.nV, self.nF, self.n_forms = nV, nF, n_forms
        self.size = 0
        self.X = [self._take(nV * 3).reshape(nV, 3) for _ in range(2)]
        self.N = [self._take(nF * 3).reshape(nF, 3) for _ in range(n_forms)]
        self.AB = [self._take(nF * 4).reshape(nF, 4) for _ in range(n_forms)]
        self.L = [self._take(nF * 3).reshape(nF, 3) for _ in range(n_forms)]
        self.T = self._take(nF * 4).reshape(nF, 4)

    def _take(self, n):
        idx = np.arange(self.size, self.size + n)
        self.size += n
        return idx


def _basis(Y, F):
    v0, v1, v2, v3 = (Y[F[:, k]] for k in range(4))
    return 0.5 * ((v2 - v3) + (v1 - v0)), 0.5 * ((v3 - v0) + (v2 - v1))


def _sym(L):
    """(nF, 3) entries -> (nF, 2, 2)."""
    M = np.empty((L.shape[0], 2, 2))
    M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1] = L[:, 0], L[:, 1], L[:, 1], L[:, 2]
    return M


class _Problem:
    """Residuals and their sparsity for one pair (scaled units: mean edge length 1)."""

    def __init__(self, V0, V1, F, skew, weights: FieldWeights, start):
        self.F, self.skew, self.w = F, skew, weights
        nV, nF = V0.shape[0], F.shape[0]
        self.lay = _Layout(nV, nF, 1 if skew else 2)
        self.nb = face_neighbours(F, nV)
        self.V0i, self.V1i = V0.copy(), V1.copy()
        d1, d2 = V0[F[:, 0]] - V0[F[:, 2]], V0[F[:, 1]] - V0[F[:, 3]]
        self.s2 = 0.5 * (np.einsum("ij,ij->i", d1, d1) + np.einsum("ij,ij->i", d2, d2))
        e = np.array([(f, g) for f in range(nF) for g in self.nb[f] if g > f])
        self.edges = e.reshape(-1, 2)
        self.lam_sign = start["lam_sign"]
        self.rho = start["rho"]
        self.rscale = start["rscale"]
        self.x0 = start["x"]

    def meshes(self, x):
        X0, X1 = x[self.lay.X[0]], x[self.lay.X[1]]
        return X0, X1, ([X1 - X0] if self.skew else [X0, X1])

    def residuals(self, x):
        return np.concatenate(self.groups(x))

    def groups(self, x):
        """The weighted residual groups in order (iso, then per form: frame, r1, r2,
        form, form smoothness; conjugacy per form; unit; smoothness; proximity)."""
        F, w, lay = self.F, self.w, self.lay
        X0, X1, forms = self.meshes(x)
        out = []
        g0, g1 = _invariants(X0, F), _invariants(X1, F)
        out.append(np.sqrt(w.iso) * ((g0 - g1) / self.s2[:, None]).ravel())
        T = x[lay.T]
        t, tb = T[:, :2], T[:, 2:]
        b1, b2 = _basis(X0, F)
        Lams = []
        if self.skew:
            G = np.stack([np.stack([_dot(b1, b1), _dot(b1, b2)], 1), np.stack([_dot(b1, b2), _dot(b2, b2)], 1)], 1)
            Lams.append(G / np.linalg.norm(G.reshape(-1, 4), axis=1)[:, None, None])
        for k, Y in enumerate(forms):
            n, ab, L = x[lay.N[k]], x[lay.AB[k]], x[lay.L[k]]
            c1, c2 = _basis(Y, F)
            nb1 = np.sqrt(_dot(c1, c1))
            out.append(np.sqrt(w.frame) * np.concatenate([_dot(n, c1) / nb1, _dot(n, c2) / nb1, _dot(n, n) - 1]))
            for j, (p, m) in enumerate(((0, 1), (2, 3))):
                npl = np.where((self.nb[:, p] >= 0)[:, None], n[np.maximum(self.nb[:, p], 0)], n)
                nmi = np.where((self.nb[:, m] >= 0)[:, None], n[np.maximum(self.nb[:, m], 0)], n)
                r = np.cross(n, npl - nmi)
                co = ab[:, 2 * j:2 * j + 2]
                out.append(np.sqrt(w.r) * (r - co[:, :1] * c1 - co[:, 1:] * c2).ravel() / self.rscale[k])
            al, be = ab[:, :2], ab[:, 2:]
            out.append(np.sqrt(w.form) * np.concatenate([(L[:, 0] * al[:, 0] + L[:, 1] * al[:, 1]) / self.rho[k],
                                                         (L[:, 1] * be[:, 0] + L[:, 2] * be[:, 1]) / self.rho[k],
                                                         L[:, 0] ** 2 + 2 * L[:, 1] ** 2 + L[:, 2] ** 2 - 1]))
            Ls = L * self.lam_sign[k][:, None]
            out.append(np.sqrt(w.form_smooth) * (Ls[self.edges[:, 0]] - Ls[self.edges[:, 1]]).ravel())
            Lams.append(_sym(L))
        for M in Lams:
            out.append(np.sqrt(w.conj) * np.einsum("fi,fij,fj->f", t, M, tb))
        tv = t[:, :1] * b1 + t[:, 1:] * b2
        tbv = tb[:, :1] * b1 + tb[:, 1:] * b2
        out.append(np.sqrt(w.unit) * np.concatenate([_dot(tv, tv) - 1, _dot(tbv, tbv) - 1]))
        e0, e1 = self.edges[:, 0], self.edges[:, 1]
        out.append(np.sqrt(w.smooth) * np.concatenate([(tv[e0] - tv[e1]).ravel(), (tbv[e0] - tbv[e1]).ravel()]))
        out.append(np.sqrt(w.proximity) * np.concatenate([(X0 - self.V0i).ravel(), (X1 - self.V1i).ravel()]))
        return out

    def sparsity(self):
        """The structural pattern of the Jacobian (rows of residuals(), columns of x)."""
        F, lay, nb, nF = self.F, self.lay, self.nb, self.F.shape[0]
        rows = []
        both = np.concatenate([lay.X[0][F].reshape(nF, -1), lay.X[1][F].reshape(nF, -1)], axis=1)
        rows.append(np.repeat(both, 3, axis=0))
        for k in range(lay.n_forms):
            verts = both if self.skew else lay.X[k][F].reshape(nF, -1)
            nf = lay.N[k]
            rows += [np.concatenate([verts, nf], 1)] * 3
            nbr = np.concatenate([nf[np.where(nb[:, j] >= 0, nb[:, j], np.arange(nF))] for j in range(4)], 1)
            dep = np.concatenate([verts, nf, nbr, lay.AB[k]], 1)
            rows += [np.repeat(dep, 3, axis=0)] * 2
            dl = np.concatenate([lay.L[k], lay.AB[k]], 1)
            rows += [dl] * 3
            le = np.concatenate([lay.L[k][self.edges[:, 0]], lay.L[k][self.edges[:, 1]]], 1)
            rows.append(np.repeat(le, 3, axis=0))
        tx = np.concatenate([lay.T, lay.X[0][F].reshape(nF, -1)], 1)
        if self.skew:
            rows.append(tx)
        for k in range(lay.n_forms):
            rows.append(np.concatenate([lay.T, lay.L[k]], 1))
        rows += [tx] * 2
        te = np.concatenate([tx[self.edges[:, 0]], tx[self.edges[:, 1]]], 1)
        rows += [np.repeat(te, 3, axis=0)] * 2
        rows.append(np.concatenate([lay.X[0].ravel(), lay.X[1].ravel()])[:, None])
        return _pattern(rows, lay.size)


def _pattern(rows, n_cols):
    """Sparse 0/1 pattern from a list of (n_res, k) dependency arrays, stacked in the
    order of :meth:`_Problem.residuals` (a group raveled face by face repeats its rows,
    a group concatenated component by component lists them once per component)."""
    r, c = [], []
    off = 0
    for dep in rows:
        dep = np.asarray(dep)
        n = dep.shape[0]
        r.append(np.repeat(np.arange(off, off + n), dep.shape[1]))
        c.append(dep.ravel())
        off += n
    r, c = np.concatenate(r), np.concatenate(c)
    return sp.csr_matrix((np.ones(r.size), (r, c)), shape=(off, n_cols))


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _invariants(V, F):
    d1, d2 = V[F[:, 0]] - V[F[:, 2]], V[F[:, 1]] - V[F[:, 3]]
    return np.stack([_dot(d1, d1), _dot(d2, d2), _dot(d1, d2)], axis=1)


def _sign_walk(L, nb):
    """+-1 per face so that neighbouring normalised forms agree in sign (Frobenius product)."""
    from collections import deque
    nF = L.shape[0]
    sign = np.zeros(nF)
    for seed in range(nF):
        if sign[seed]:
            continue
        sign[seed] = 1.0
        queue = deque([seed])
        while queue:
            f = queue.popleft()
            for g in nb[f]:
                if g >= 0 and not sign[g]:
                    dot = float(np.dot(L[f] * [1, 2, 1], L[g])) * sign[f]
                    sign[g] = 1.0 if dot >= 0 else -1.0
                    queue.append(g)
    return sign


def _start_form(Y, F):
    """n, (alpha, beta), normalised Lambda entries and the scale rho of r, for mesh Y."""
    sf = checkerboard_second_form(Y, F)
    L = np.stack([sf.Lambda[:, 0, 0], sf.Lambda[:, 0, 1], sf.Lambda[:, 1, 1]], axis=1)
    norm = np.sqrt(L[:, 0] ** 2 + 2 * L[:, 1] ** 2 + L[:, 2] ** 2)
    small = ~(norm > 1e-300) | sf.degenerate
    L = np.where(small[:, None], np.array([1.0, 0.0, 1.0]) / np.sqrt(2), L / np.where(small, 1.0, norm)[:, None])
    ab = np.concatenate([sf.alpha, sf.beta], axis=1)
    rho = float(np.median(np.linalg.norm(ab, axis=1)))
    rscale = float(np.median(np.linalg.norm(sf.r, axis=2)))
    return sf, sf.normals, ab, L, max(rho, SCALE_FLOOR), max(rscale, SCALE_FLOOR)


def _coords(vec, basis):
    """Coordinates of 3-vectors (nF, 3) in the basis (nF, 2, 3) (least squares)."""
    G = np.einsum("fik,fjk->fij", basis, basis)
    return np.linalg.solve(G, np.einsum("fik,fk->fi", basis, vec)[..., None])[..., 0]


def _start_field(pair, skew, form0):
    """Combed unit 3-vectors (t, tbar) on S from the per-face pencil; where no face
    has a real pair, the principal directions of S (orthogonal and conjugate on S)."""
    cf = (skew_cross_field if skew else conjugate_cross_field)(pair)
    tv, tbv = cf.vectors, cf.vectors_bar
    quality = np.minimum(cf.form.grid_conjugacy, cf.form_prime.grid_conjugacy) * np.sqrt(np.clip(np.nan_to_num(cf.discriminant), 0, None))
    if not np.any(cf.status == 0):
        G = np.einsum("fik,fjk->fij", form0.basis, form0.basis)
        Lg = np.linalg.solve(G, form0.Lambda)          # G^-1 Lambda: its eigenvectors are principal
        w, v = np.linalg.eig(Lg)
        v = np.real(v)
        tv = np.einsum("fi,fik->fk", v[:, :, 0], form0.basis)
        tbv = np.einsum("fi,fik->fk", v[:, :, 1], form0.basis)
        tv /= np.linalg.norm(tv, axis=1)[:, None]
        tbv /= np.linalg.norm(tbv, axis=1)[:, None]
        quality = form0.grid_conjugacy
    comb = comb_cross_field(pair.F, pair.V0.shape[0], tv, tbv, form0.normals, quality)
    return cf, comb


def optimise_cross_field(pair: SurfacePair, *, skew: bool = False, weights: FieldWeights = FieldWeights(),
                         max_iterations: int = MAX_ITERATIONS) -> FieldResult:
    """The optimisation of 3.2.2 (``skew=False``, constraint (26)) or 3.3 (``skew=True``,
    (27)) for ``pair``, started from the per-face pencil (module docstring).

    Two solves: with ``weights`` (smoothness selects a smooth field), then from there
    with the smoothness weights times SHARPEN and the proximity times
    SHARPEN_PROXIMITY, so that the constraints hold to the solver's precision
    wherever a conjugate field exists near the given surfaces; the result reports
    how far the surfaces moved (``displacement``).
    """
    t0 = time.perf_counter()
    F = pair.F
    E = pair.V0[F] - pair.V0[np.roll(F, -1, axis=1)]
    h = float(np.mean(np.linalg.norm(E, axis=2)))
    if not h > 0:
        raise MeshError("the pair's first mesh has zero mean edge length")
    V0, V1 = pair.V0 / h, pair.V1 / h
    form0 = checkerboard_second_form(V0, F)
    cf, comb = _start_field(SurfacePair(V0, V1, F, pair.grid_shape), skew, form0)
    meshes = [V1 - V0] if skew else [V0, V1]
    starts = [_start_form(Y, F) for Y in meshes]
    nb = face_neighbours(F, V0.shape[0])
    lay = _Layout(V0.shape[0], F.shape[0], len(meshes))
    x = np.zeros(lay.size)
    x[lay.X[0]], x[lay.X[1]] = V0, V1
    for k, (_, n, ab, L, _, _) in enumerate(starts):
        x[lay.N[k]], x[lay.AB[k]], x[lay.L[k]] = n, ab, L
    x[lay.T] = np.concatenate([_coords(comb.t, form0.basis), _coords(comb.tbar, form0.basis)], axis=1)
    start = {"lam_sign": [_sign_walk(st[3], nb) for st in starts], "rho": [st[4] for st in starts],
             "rscale": [st[5] for st in starts], "x": x}
    prob = _Problem(V0, V1, F, skew, weights, start)
    block = FDBlock(prob.residuals, prob.sparsity())
    nfev, status = 0, ""
    for w, its in ((weights, SMOOTH_ITERATIONS), (_sharpen(weights), max_iterations)):
        prob.w = w
        x, res = block.solve(x, its)
        nfev, status = nfev + int(res.iterations), res.message
    return _result(prob, x, pair, h, skew, nfev, time.perf_counter() - t0, status)


def _sharpen(w: FieldWeights) -> FieldWeights:
    from dataclasses import replace
    return replace(w, smooth=w.smooth * SHARPEN, form_smooth=w.form_smooth * SHARPEN,
                   proximity=w.proximity * SHARPEN_PROXIMITY)


def _result(prob, x, pair, h, skew, nfev, seconds, status) -> FieldResult:
    lay, F = prob.lay, prob.F
    X0, X1, forms = prob.meshes(x)
    T = x[lay.T]
    t, tb = T[:, :2], T[:, 2:]
    b1, b2 = _basis(X0, F)
    Ms = []
    if skew:
        Ms.append(np.stack([np.stack([_dot(b1, b1), _dot(b1, b2)], 1), np.stack([_dot(b1, b2), _dot(b2, b2)], 1)], 1))
    Ms += [_sym(x[lay.L[k]]) for k in range(len(forms))]
    res = []
    for M in Ms:
        num = np.abs(np.einsum("fi,fij,fj->f", t, M, tb))
        res.append(num / (np.linalg.norm(M.reshape(-1, 4), axis=1) * np.linalg.norm(t, axis=1)
                          * np.linalg.norm(tb, axis=1)))
    res = np.stack(res, axis=1)
    tv = t[:, :1] * b1 + t[:, 1:] * b2
    tbv = tb[:, :1] * b1 + tb[:, 1:] * b2
    tv /= np.linalg.norm(tv, axis=1)[:, None]
    tbv /= np.linalg.norm(tbv, axis=1)[:, None]
    sin = np.linalg.norm(np.cross(tv, tbv), axis=1)
    g0, g1 = _invariants(X0, F), _invariants(X1, F)
    iso = float(np.max(np.abs(g0 - g1).max(1) / prob.s2))
    diag = float(np.linalg.norm(pair.V0.max(0) - pair.V0.min(0)))
    disp = float(max(np.linalg.norm(X0 * h - pair.V0, axis=1).max(), np.linalg.norm(X1 * h - pair.V1, axis=1).max())) / diag
    collapsed = np.zeros(F.shape[0], dtype=bool)
    for Y, Y0 in zip(forms, [prob.V1i - prob.V0i] if skew else [prob.V0i, prob.V1i]):
        area = np.linalg.norm(np.cross(*_basis(Y, F)), axis=1)
        collapsed |= area < PARALLELOGRAM_MIN * np.linalg.norm(np.cross(*_basis(Y0, F)), axis=1)
    unsolved = (res.max(axis=1) > CONJUGACY_TOL) | (sin < CROSS_SIN_MIN) | ~np.isfinite(res.max(axis=1)) | collapsed
    return FieldResult(t, tb, tv, tbv, X0 * h, X1 * h, res, sin, iso, disp, unsolved, skew, nfev, seconds, status)
