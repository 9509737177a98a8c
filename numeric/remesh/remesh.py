"""Step 2 of the remeshing pipeline (paper 4.1; 3.2 planar faces, 3.3 skew faces): from a
checkerboard-isometric pair Phi, Phi' to two combinatorially equal quad meshes M, M'.

1. Planar faces: Prop. 2.8's check on the rotation diagram (:mod:`.rotation`, grid
   pairs only) and the conjugate cross field (26) by the per-face pencil
   (:func:`.cross_field.conjugate_cross_field`).  Skew faces: the field of (27)
   (:func:`.cross_field.skew_cross_field`).
2. Where a face has no pencil solution (COMPLEX or DEGENERATE) or, planar case, an
   ill-conditioned one (noisy: the sampling grid nearly conjugate there), the
   optimisation of 3.2.2 / 3.3 (:func:`.field_optimise.optimise_cross_field`) instead;
   M, M' are then extracted from its surfaces S, S' (exactly checkerboard-isometric,
   carrying the field; they moved about 1 % of the diagonal).  Faces it leaves unsolved
   make the outcome ``REMESH_IMPOSSIBLE`` with the message naming them (and Prop.
   2.8's verdict).  Measured: 17 x 17 sphere pair (20 ill-conditioned faces of 256):
   solved to (26) 4e-16 in 51 LM iterations, 15 s CPU.
3. Combing and a weighted smoothing of the field (:mod:`.combing`: faces whose pencil
   is ill-conditioned follow their neighbours; 3.2.2's "with smoothness"),
   least-squares parametrisation and integer-grid extraction with barycentric
   transfer to Phi' (:mod:`.extract`).

Never raises for a pair that cannot be remeshed: :class:`RemeshResult` carries the
outcome and its one-line reason.  Bad arguments raise MeshError.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import MeshError
from .combing import comb_cross_field, smooth_cross_field
from .cross_field import OK, conjugate_cross_field, skew_cross_field
from .extract import ExtractedGrid, extract_grid, parametrise
from .field_optimise import optimise_cross_field
from .pairs import SurfacePair
from .rotation import prop28_check

__all__ = ["RemeshOptions", "RemeshResult", "remesh_pair", "REMESHED", "REMESH_IMPOSSIBLE", "MIN_GRID"]

REMESHED = "remeshed"
REMESH_IMPOSSIBLE = "remeshing impossible"
#: Fewest vertices a side of M for a 3x3 submesh (the certifier's unit, Prop. 2.2).
MIN_GRID = 4
#: Default spacing: the middle side of Phi's bounding box over this (measured: a fifth gave a
#: 3 x 3 grid on a plane / cylinder pair whose field is turned against the patch).
DEFAULT_DIVISIONS = 8


@dataclass(frozen=True)
class RemeshOptions:
    """skew : 3.3 (27) instead of 3.2 (26); spacing : edge length of M (input units;
    None: the middle side of Phi's bounding box over DEFAULT_DIVISIONS); optimise : 'auto' (only where the pencil fails),
    'always' or 'never'."""

    skew: bool = False
    spacing: Optional[float] = None
    optimise: str = "auto"

    def __post_init__(self):
        if self.spacing is not None and not (np.isfinite(self.spacing) and self.spacing > 0):
            raise MeshError(f"--spacing must be positive, got {self.spacing}")
        if self.optimise not in ("auto", "always", "never"):
            raise MeshError(f"optimise must be auto, always or never, got {self.optimise!r}")


@dataclass(frozen=True)
class RemeshResult:
    """outcome (REMESHED or REMESH_IMPOSSIBLE), reason ('' when remeshed), grid (the
    :class:`ExtractedGrid` M, M' or None), field_source ('pencil' or 'optimisation'),
    prop28 (Prop. 2.8's message or ''), n_faces_unsolved, field_residual (max relative
    residual of (26) / (27) of the field used), spacing, seconds."""

    outcome: str
    reason: str
    grid: Optional[ExtractedGrid]
    field_source: str
    prop28: str
    n_faces_unsolved: int
    field_residual: float
    spacing: float
    seconds: float

    @property
    def ok(self) -> bool:
        return self.outcome == REMESHED


def default_spacing(pair: SurfacePair) -> float:
    ext = np.sort(pair.V0.max(0) - pair.V0.min(0))
    return float(ext[1] / DEFAULT_DIVISIONS)


def _needs_optimisation(cf, opts) -> bool:
    """'auto': planar faces where a face has no pencil solution or an ill-conditioned one
    (noisy, 3.2.2); skew faces only where the pencil fails (the skew optimisation drifts,
    see field_optimise, while the skew pencil is real wherever it is defined)."""
    if opts.optimise != "auto":
        return opts.optimise == "always"
    if not cf.solvable:
        return True
    return not opts.skew and bool(cf.ill_conditioned.any())


def _field(pair, opts):
    """(t, tbar (nF, 3), weights (nF,), source, residual, unsolved message, number of unsolved
    faces, (V0, V1) the surfaces that carry the field)."""
    cf = (skew_cross_field if opts.skew else conjugate_cross_field)(pair)
    if not _needs_optimisation(cf, opts):
        if not cf.solvable:
            return (None, None, None, "pencil", float("nan"), cf.message(), int(np.sum(cf.status != OK)),
                    (pair.V0, pair.V1))
        q = np.minimum(cf.form.grid_conjugacy, cf.form_prime.grid_conjugacy) * np.sqrt(np.clip(cf.discriminant, 0, None))
        res = float(np.nanmax(cf.conjugacy_residual()))
        return cf.vectors, cf.vectors_bar, q / q.max(), "pencil", res, "", 0, (pair.V0, pair.V1)
    fr = optimise_cross_field(pair, skew=opts.skew)
    res = float(np.nanmax(fr.residual))
    if not fr.solved:
        return None, None, None, "optimisation", res, fr.message(), int(fr.unsolved.sum()), (fr.V0, fr.V1)
    return (fr.vectors, fr.vectors_bar, np.ones(pair.F.shape[0]), "optimisation", res, "", 0, (fr.V0, fr.V1))


def remesh_pair(pair: SurfacePair, options: RemeshOptions = RemeshOptions()) -> RemeshResult:
    """M, M' from ``pair`` (module docstring)."""
    t0 = time.perf_counter()
    h = default_spacing(pair) if options.spacing is None else float(options.spacing)
    p28 = ""
    if not options.skew and pair.grid_shape is not None and min(pair.grid_shape) >= 4:
        p28 = prop28_check(pair).message()
    t, tb, w, source, res, why, n_bad, (S0, S1) = _field(pair, options)
    if t is None:
        reason = why + (f"; {p28}" if p28 else "")
        return RemeshResult(REMESH_IMPOSSIBLE, reason, None, source, p28, n_bad, res, h, time.perf_counter() - t0)
    normals = np.cross(*_basis(S0, pair.F))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    comb = comb_cross_field(pair.F, pair.V0.shape[0], t, tb, normals, w)
    ts, tbs = smooth_cross_field(pair.F, pair.V0.shape[0], comb.t, comb.tbar, normals, w,
                                 orthogonal=options.skew)
    try:
        uv = parametrise(S0, pair.F, ts, tbs, h)
        grid = extract_grid(uv, S0, S1, pair.F)
    except MeshError as exc:
        return RemeshResult(REMESH_IMPOSSIBLE, str(exc), None, source, p28, 0, res, h, time.perf_counter() - t0)
    if min(grid.grid_shape) < MIN_GRID:
        return RemeshResult(REMESH_IMPOSSIBLE, f"the extracted grid is {grid.grid_shape[0]} x {grid.grid_shape[1]} "
                            f"vertices, fewer than {MIN_GRID} a side (no 3x3 submesh): lower --spacing below {h:.3g}",
                            grid, source, p28, 0, res, h, time.perf_counter() - t0)
    return RemeshResult(REMESHED, "", grid, source, p28, 0, res, h, time.perf_counter() - t0)


def _basis(V, F):
    v0, v1, v2, v3 = (V[F[:, k]] for k in range(4))
    return 0.5 * ((v2 - v3) + (v1 - v0)), 0.5 * ((v3 - v0) + (v2 - v1))
