"""Make a user's pair checkerboard-isometric: the energy of (8) on the project's LM
(paper 3.2 step 1, "e.g., using the method of Jiang et al. 2020"; 2.2.1).

Minimises, over the vertices of ``M'`` with ``M`` held fixed,

    E = sum_f sum_{k=1..3} (c_f,k / s^2)^2  +  lambda_prox * sum_i (|v'_i - v'_i,0| / s)^2

where ``c_f`` are the three differences of (8) (``|v0 - v2|^2``, ``|v1 - v3|^2`` and
``<v0 - v2, v1 - v3>``, M minus M'), ``s^2`` the mean squared face diagonal of M
and ``v'_i,0`` the given M'.  The proximity term is a plain regulariser that
keeps M' near its input.  With ``polish`` a second LM run from the result drops
the proximity, closeness and fairness terms, so (8) can be met to rounding.

Jiang et al. 2020's terms (options ``closeness``, ``fairness``, ``move_both``):
they optimise both meshes of the pair, each kept close to its reference
surface and fair:

    + lambda_close * sum_i (<v_i - v_i*, n_i*> / s)^2          (both meshes, (19))
    + lambda_fair  * sum_(a, b, c) (|v_a - 2 v_b + v_c| / s)^2  (both meshes)

with ``v_i*`` the closest point of the *given* mesh (Phi for M, Phi' for M';
numeric.residuals.CClose, recomputed every iterate) and ``(a, b, c)`` the
consecutive vertices of the mesh polylines through every regular interior
vertex (valence 4: the two pairs of opposite neighbours, :func:`polyline_triples`).
``move_both`` frees M as well (else M is held, as above).  The closeness lets a
vertex glide along its surface, which a proximity term forbids; fairness keeps
the gliding from crumpling the polylines.

Default: no proximity term (one run).  Measured (plane / cylinder, grid turned
0.3, M' perturbed by 0.1 h per coordinate, benchmarks/remesh_foundations.py):
with lambda_prox = 1e-4, 1e-2 or 0.1 the first run hits LM's 100-iteration limit
(2.5 / 15 / 32 s at 9 / 17 / 33 vertices a side) and the final displacement is
the same as without it (0.25-0.32 face diagonals); without it LM converges in
8 / 15 / 28 iterations (0.05 / 0.4 / 3.0 s).  LM's damped steps from the given
M' already stay near it (the problem has about as many unknowns, 3 nV, as
conditions, 3 nF).  Solved by :func:`numeric.lm.levenberg_marquardt`
(Madsen et al. 2004) with analytic sparse Jacobians.  The result says whether
(8) was reached (``max_relative`` of the residual at most the target), never
assumes it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from ..lm import LMOptions, LMResult, levenberg_marquardt
from ..problem import Problem, VariableLayout
from ..residuals import ResidualBlock
from .isometry import IsometryResidual, checkerboard_residual
from .pairs import SurfacePair

__all__ = ["CCheckerboard", "CFair", "IsometrizeOptions", "IsometrizeResult", "make_checkerboard_isometric",
           "polyline_triples"]


class CCheckerboard(ResidualBlock):
    """The three conditions (8) per face, scaled by ``1 / scale2``.

    F : (nF, 4) int; X, Y : (nV, 3) int index arrays of M and M' into z.
    Residual order: face-major, then (|v0 - v2|^2, |v1 - v3|^2, <v0 - v2, v1 - v3>).
    """

    name = "c_cb"

    def __init__(self, F, X, Y, scale2: float, weight: float = 1.0):
        self.weight = float(weight)
        self.F = np.asarray(F, dtype=np.int64)
        self.X, self.Y = np.asarray(X), np.asarray(Y)
        self.inv = 1.0 / float(scale2)
        cols = np.concatenate([self.X[self.F].reshape(-1, 12), self.Y[self.F].reshape(-1, 12)], axis=1)
        self._pattern(np.repeat(cols[:, None, :], 3, axis=1))

    def evaluate(self, z, jacobian=False):
        x = z[self.X[self.F]]  # (nF, 4, 3)
        y = z[self.Y[self.F]]
        e, g = x[:, 0] - x[:, 2], x[:, 1] - x[:, 3]
        f, h = y[:, 0] - y[:, 2], y[:, 1] - y[:, 3]
        dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
        c = np.stack([dot(e, e) - dot(f, f), dot(g, g) - dot(h, h), dot(e, g) - dot(f, h)], axis=1) * self.inv
        if not jacobian:
            return c.ravel(), None
        nF, zero = self.F.shape[0], np.zeros_like(e)
        J = np.empty((nF, 3, 8, 3))
        J[:, 0] = np.stack([2 * e, zero, -2 * e, zero, -2 * f, zero, 2 * f, zero], axis=1)
        J[:, 1] = np.stack([zero, 2 * g, zero, -2 * g, zero, -2 * h, zero, 2 * h], axis=1)
        J[:, 2] = np.stack([g, e, -g, -e, -h, -f, h, f], axis=1)
        return c.ravel(), (J * self.inv).ravel()


class _Proximity(ResidualBlock):
    """``(z[cols] - target) / scale``: keeps M' near its input."""

    name = "c_prox"

    def __init__(self, Y, target, scale: float, weight: float):
        self.weight = float(weight)
        self.cols = np.asarray(Y, dtype=np.int64).ravel()
        self.rows = np.arange(self.cols.size, dtype=np.int64)
        self.n_residuals = self.cols.size
        self.target = np.asarray(target, dtype=np.float64).ravel()
        self.inv = 1.0 / float(scale)

    def evaluate(self, z, jacobian=False):
        c = (z[self.cols] - self.target) * self.inv
        return c, (np.full(c.size, self.inv) if jacobian else None)


def polyline_triples(F, nV: int) -> np.ndarray:
    """(k, 3) int: consecutive vertices ``(a, b, c)`` of the mesh polylines through each regular
    interior vertex b (4 faces, 4 neighbours): its two pairs of opposite neighbours.  Any quad
    mesh (irregular vertices and the boundary are skipped)."""
    F = np.asarray(F, dtype=np.int64)
    nxt = {}
    for f in F:                                   # around vertex v, face f goes from f's next to f's prev
        for k in range(4):
            nxt.setdefault(int(f[k]), {})[int(f[(k + 1) % 4])] = int(f[(k + 3) % 4])
    out = []
    for b in range(int(nV)):
        ring = nxt.get(b, {})
        if len(ring) != 4:
            continue
        start = next(iter(ring))
        cyc = [start]
        while len(cyc) < 5 and ring.get(cyc[-1]) is not None:
            cyc.append(ring[cyc[-1]])
        if len(cyc) == 5 and cyc[4] == start and len(set(cyc[:4])) == 4:
            out += [(cyc[0], b, cyc[2]), (cyc[1], b, cyc[3])]
    return np.array(out, dtype=np.int64).reshape(-1, 3)


class CFair(ResidualBlock):
    """Fairness: ``(v_a - 2 v_b + v_c) / scale`` per triple and coordinate (Jiang et al. 2020).

    X : (nV, 3) int index array of the mesh into z; triples : (k, 3) int (:func:`polyline_triples`)."""

    name = "c_fair"

    def __init__(self, X, triples, scale: float, weight: float = 1.0):
        self.weight = float(weight)
        X = np.asarray(X, dtype=np.int64)
        self.idx = X[np.asarray(triples, dtype=np.int64)]            # (k, 3 vertices, 3 coords)
        self.inv = 1.0 / float(scale)
        cols = np.transpose(self.idx, (0, 2, 1))                     # (k, coord, vertex)
        self._pattern(cols)
        self._J = np.tile(np.array([1.0, -2.0, 1.0]) * self.inv, self.n_residuals)

    def evaluate(self, z, jacobian=False):
        v = z[self.idx]                                              # (k, 3, 3)
        c = ((v[:, 0] - 2 * v[:, 1] + v[:, 2]) * self.inv).ravel()
        return c, (self._J if jacobian else None)


@dataclass(frozen=True)
class IsometrizeOptions:
    """proximity : lambda_prox; closeness : lambda_close of both meshes to their given
    surfaces; fairness : lambda_fair of both meshes' polylines; move_both : M free too
    (Jiang et al. 2020; module docstring); polish : a second run with (8) alone;
    target : the relative residual of (8) called reached; lm : LMOptions (each run)."""

    proximity: float = 0.0
    closeness: float = 0.0
    fairness: float = 0.0
    move_both: bool = False
    polish: bool = True
    target: float = 1e-8
    lm: LMOptions = LMOptions(max_iterations=100)

    def __post_init__(self):
        for name in ("proximity", "closeness", "fairness"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise MeshError(f"{name} must be finite and >= 0, got {v!r}")

    @property
    def regularised(self) -> bool:
        return self.proximity > 0 or self.closeness > 0 or self.fairness > 0


@dataclass(frozen=True)
class IsometrizeResult:
    """pair : the pair with the optimised M'; before, after : residuals of (8);
    reached : ``after.max_relative <= options.target``; displacement : max
    |v' - v'_0| over the mean face diagonal of M; lm : the LM record."""

    pair: SurfacePair
    before: IsometryResidual
    after: IsometryResidual
    reached: bool
    displacement: float
    lm: LMResult
    polish_lm: "LMResult | None" = None
    closeness: tuple = (0.0, 0.0)
    fairness: tuple = (0.0, 0.0)
    note: str = ""


def make_checkerboard_isometric(pair: SurfacePair, options: IsometrizeOptions = IsometrizeOptions()
                                ) -> IsometrizeResult:
    """Move M' (``pair.V1``; and M with ``move_both``) to satisfy (8) (module docstring)."""
    from ..metrics import closeness as _closeness
    d1 = pair.V0[pair.F[:, 0]] - pair.V0[pair.F[:, 2]]
    d2 = pair.V0[pair.F[:, 1]] - pair.V0[pair.F[:, 3]]
    scale2 = float(np.mean(0.5 * (np.sum(d1 * d1, axis=1) + np.sum(d2 * d2, axis=1))))
    triples = polyline_triples(pair.F, pair.V0.shape[0]) if options.fairness > 0 else None
    V0, V1, res = _solve(pair, pair.V0, pair.V1, scale2, options, triples)
    polish = None
    if options.polish and options.regularised:
        V0, V1, polish = _solve(pair, V0, V1, scale2, IsometrizeOptions(move_both=options.move_both, lm=options.lm),
                                None)
    note = ""
    try:
        out = SurfacePair(V0, V1, pair.F, pair.grid_shape, pair.params, pair.name)
    except MeshError as exc:         # a solver outcome (the regularised stage glided a face flat), not bad input
        note = f"the optimised pair is degenerate ({exc}); the given pair is returned"
        out, V0, V1 = pair, pair.V0, pair.V1
    after = checkerboard_residual(out)
    s = np.sqrt(scale2)
    disp = float(max(np.max(np.linalg.norm(V1 - pair.V1, axis=1)), np.max(np.linalg.norm(V0 - pair.V0, axis=1))) / s)
    close = (_closeness(V0, pair.V0, pair.F)[1], _closeness(V1, pair.V1, pair.F)[1])
    tr = polyline_triples(pair.F, pair.V0.shape[0])
    fair = lambda A, B: float(np.sqrt(np.mean(np.concatenate([                       # noqa: E731
        np.sum((X[tr[:, 0]] - 2 * X[tr[:, 1]] + X[tr[:, 2]]) ** 2, 1) for X in (A, B)])))) / s if tr.size else 0.0
    return IsometrizeResult(out, checkerboard_residual(pair), after, not note and after.max_relative <= options.target,
                            disp, res, polish, close, (fair(pair.V0, pair.V1), fair(V0, V1)), note)


def _solve(pair, V0_start, V1_start, scale2, options, triples):
    """One LM run: (8), plus the options' proximity / closeness / fairness terms; ``(V0, V1, LMResult)``."""
    from ..residuals import CClose
    layout = VariableLayout()
    X = layout.add("X", V0_start)
    Y = layout.add("Y", V1_start)
    if not options.move_both:
        layout.fix("X")
    s = np.sqrt(scale2)
    blocks = [CCheckerboard(pair.F, X, Y, scale2)]
    if options.proximity > 0:
        blocks.append(_Proximity(Y, pair.V1, s, options.proximity))
    for idx, ref in ((X, pair.V0), (Y, pair.V1)) if options.move_both else ((Y, pair.V1),):
        if options.closeness > 0:
            blocks.append(CClose(idx, ref, pair.F, options.closeness / scale2))
        if triples is not None and triples.size:
            blocks.append(CFair(idx, triples, s, options.fairness))
    res = levenberg_marquardt(Problem(layout, blocks), options.lm)
    return layout.values(res.z, "X"), layout.values(res.z, "Y"), res
