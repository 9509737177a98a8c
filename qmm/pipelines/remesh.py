"""The remeshing pipeline of 4.1, certified (issue 15; Figs. 12, 13).

1. the pair Phi, Phi' (checkerboard-isometric, numeric.remesh.pairs);
2. remeshing (numeric.remesh.remesh: cross field of 3.2 / 3.3, parametrisation,
   integer-grid extraction, barycentric transfer) gives M, M';
3. interpolation plus optimisation (numeric.remesh.flexion: 3.5.3, every weight of
   (21), closeness (19) of M_0 to Phi and M_n to Phi');
4. the certified loop the other pipelines use (qmm.pipelines.certified:
   shape-free polish, certificate at the default tol, densify while Theorem 3.2
   needs positions).

Outcomes (measured and named, never a traceback; 4.1 admits each):
``REMESH_IMPOSSIBLE`` (no real cross field, e.g. Prop. 2.8's condition fails; or
the parametrisation folds; or too coarse a grid), ``NOT_CONVERGING`` (the
interpolation's E_max above ``REMESH_SOLVER_TOL``), ``FAR_FROM_PHI`` (the
certified M_0 farther from Phi than ``max_distance`` of the bounding-box
diagonal), ``DONE`` (the work ran: the verdict says what the certificate found).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from numeric import MeshSequence
from numeric.errors import MeshError
from numeric.metrics import closeness, planarity
from numeric.remesh.flexion import RemeshFlexOptions, interpolate_close
from numeric.remesh.remesh import REMESH_IMPOSSIBLE, RemeshOptions, remesh_pair

from .certified import certified_sequence
from .options import PIPELINE_OPTIONS, PipelineOptions
from .records import StageTime

__all__ = ["RemeshRequest", "RemeshRun", "certified_remesh", "DONE", "REMESH_IMPOSSIBLE", "NOT_CONVERGING",
           "FAR_FROM_PHI", "REMESH_SOLVER_TOL", "MAX_DISTANCE"]

DONE = "done"
NOT_CONVERGING = "interpolation not converging"
FAR_FROM_PHI = "far from Phi"
#: E_max (Table 1) the interpolation must reach before the polish: the refined rows of Table 1
#: (1e-4; Fig. 12 reports 6.0e-5).
REMESH_SOLVER_TOL = 1e-4
#: Largest accepted distance of the certified M_0 from Phi over Phi's bbox diagonal (Table 2's
#: closeness maxima: 2.6e-3 with lambda_cl = 0.01, 6.6e-3 with lambda_cl = 0).
MAX_DISTANCE = 1e-2


@dataclass(frozen=True)
class RemeshRequest:
    """skew (3.3) or planar (3.2); spacing (edge length of M, None: default); n_positions N;
    max_distance (FAR_FROM_PHI above it); weights (None: Table 1 rows 12 / 13)."""

    skew: bool = False
    spacing: Optional[float] = None
    n_positions: int = 20
    max_distance: float = MAX_DISTANCE
    weights: object = None

    def check(self) -> None:
        RemeshOptions(skew=self.skew, spacing=self.spacing)
        RemeshFlexOptions(n_positions=self.n_positions, planar=not self.skew)
        if not (np.isfinite(self.max_distance) and self.max_distance > 0):
            raise MeshError(f"--max-distance must be positive, got {self.max_distance}")


@dataclass(frozen=True)
class RemeshRun:
    """outcome (module docstring), reason (one line, '' for DONE), remesh (RemeshResult),
    flexion (RemeshFlexion or None), pipeline (PipelineResult or None), metrics (dict:
    closeness to Phi / Phi', planarity, E_max, verdict)."""

    outcome: str
    reason: str
    remesh: object
    flexion: object
    pipeline: object
    metrics: dict

    @property
    def success(self) -> bool:
        return self.outcome == DONE

    @property
    def solver(self):
        """The interpolation's record (what qmm.html_report reads as the solver's)."""
        return self.flexion


def _metrics(P, F, pair):
    """Fig. 12 / 13's figures of a sequence P (N, nV, 3): closeness of M_0 to Phi and M_n to
    Phi' (rms, max over the bbox diagonal), planarity over all positions (rms, max)."""
    c0 = closeness(P[0], pair.V0, pair.F)
    c1 = closeness(P[-1], pair.V1, pair.F)
    pl = [planarity(Pk, F) for Pk in P]
    return {"closeness_phi": {"rms": c0[0], "max": c0[1]}, "closeness_phi_prime": {"rms": c1[0], "max": c1[1]},
            "planarity": {"rms": float(np.sqrt(np.mean([p[0] ** 2 for p in pl]))), "max": float(max(p[1] for p in pl))}}


def certified_remesh(pair, req: RemeshRequest = RemeshRequest(), options: PipelineOptions = PIPELINE_OPTIONS,
                     progress=None) -> RemeshRun:
    """The pipeline of the module docstring on ``pair`` (numeric.remesh.SurfacePair)."""
    req.check()
    say = getattr(progress, "say", lambda s: None)
    rm = remesh_pair(pair, RemeshOptions(skew=req.skew, spacing=req.spacing))
    if not rm.ok:
        return RemeshRun(REMESH_IMPOSSIBLE, rm.reason, rm, None, None, {})
    g = rm.grid
    say(f"remeshed: {g.grid_shape[0]} x {g.grid_shape[1]} vertices (cross field by {rm.field_source}, "
        f"{rm.seconds:.2f} s)")
    fo = RemeshFlexOptions(n_positions=req.n_positions, planar=not req.skew, weights=req.weights)
    fx = interpolate_close(g.V0, g.V1, g.F, (pair.V0, pair.F), (pair.V1, pair.F), fo, callback=progress)
    m = dict(_metrics(fx.positions, g.F, pair), E_max=fx.e_max, E_2=fx.e2)
    say(f"interpolation: E_max {fx.e_max:.1e}, {fx.iterations} LM iterations, {fx.seconds:.2f} s")
    if not (np.isfinite(fx.e_max) and fx.e_max <= REMESH_SOLVER_TOL):
        return RemeshRun(NOT_CONVERGING, f"the interpolation of {req.n_positions} positions reached E_max "
                         f"{fx.e_max:.1e} > {REMESH_SOLVER_TOL:.0e} ({fx.iterations} LM iterations)", rm, fx, None,
                         {"interpolation": m})
    seq = MeshSequence(fx.positions, g.F, g.grid_shape, velocities=fx.velocities, accelerations=fx.accelerations)
    out = certified_sequence(seq, replace(options, free_shape=True), reference=0, base=None,
                             solve=StageTime(float(fx.seconds), int(fx.iterations), 1), progress=progress)
    P = out.sequence.positions
    mc = dict(_metrics(P, g.F, pair), E_max=float(out.e_max), verdict=out.verdict)
    metrics = {"interpolation": m, "certified": mc, "grid_shape": list(g.grid_shape), "spacing": rm.spacing,
               "field_source": rm.field_source, "prop28": rm.prop28}
    far = mc["closeness_phi"]["max"]
    if far > req.max_distance:
        return RemeshRun(FAR_FROM_PHI, f"the certified M_0 lies {far:.1e} (of the bbox diagonal) from Phi, above "
                         f"{req.max_distance:.0e}; verdict {out.verdict}", rm, fx, out, metrics)
    return RemeshRun(DONE, "", rm, fx, out, metrics)
