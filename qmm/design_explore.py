"""Optimisation-driven exploration (paper 4.3.3, Figs. 19 and 23), certified.

Joins numeric (the partial-class LM of :mod:`numeric.design.partial`, the
handle-driven flexion of 3.5.2) and algebra (the certificate, through
:func:`qmm.pipelines.certified.certified_sequence`), so it lives in ``qmm``;
``qmm design explore`` parses and calls :func:`explore_design`.

1. The input grid mesh is moved onto the chosen partial-class constraints
   (planar faces, one family of polylines in vertical planes, closeness to a
   reference surface) by LM: "some, but not all of the constraints that define
   a flexible mesh class" (4.3.3).  Such a mesh is in general rigid.
2. Flexibility is "restored by optimization": first the handle-driven flexion
   of 3.5.2 with the constrained mesh held (a mesh that already flexes is
   certified as it is: :func:`_held_flexion`); where that stops (the mesh is
   rigid), the flexion with every mesh free (the base moves: ``free_base``),
   planar faces kept when ``planar`` was asked, then polished and certified in
   the loop (qmm.pipelines).  The certificate says whether a mechanism was found; the
   distance the base moved from the constrained mesh is reported.
3. The T-net conditions are checked on the certified base mesh and the failing
   ones named (Fig. 19: "a flexible quad mesh which is not a T-net").
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

__all__ = ["ExploreRequest", "ExploreRun", "explore_design", "parse_constraints", "explore_record", "tnet_summary"]

EXPLORE_SOLVER_TOL = 1e-6        # E_max of the LM solve before the polish (numeric.flexion's default)
EXPLORE_HANDLE_RANGE = 0.02      # relative change of the handle distance each way


@dataclass(frozen=True)
class ExploreRequest:
    """constraints: numeric.design.partial.PartialConstraints; n_positions (N >= 2); handle (i, j)
    or None (numeric.flexion's default); range (relative); iterations (LM per stage); restore:
    ``"handle"`` (the handle-driven flexion, any grid) or a type of numeric.design.TYPES (planar
    3x3 only: the nearest angles of that type by the regularised Newton of 4.3.1 from the
    constrained mesh's sector angles, then the exact flexion; :func:`_restore_by_type`)."""

    constraints: object
    n_positions: int = 10
    handle: Optional[tuple] = None
    range: float = EXPLORE_HANDLE_RANGE
    iterations: int = 200
    solver_tol: float = EXPLORE_SOLVER_TOL
    restore: str = "handle"


@dataclass(frozen=True)
class ExploreRun:
    """partial: the constrained mesh (PartialResult); solver: the flexion's record; pipeline: the
    certified result (None when the solver did not reach its goal); tnet: TNetReport of the
    certified base (None without one); constrained_tnet: TNetReport of the constrained mesh."""

    partial: object
    solver: object
    pipeline: object
    tnet: object
    constrained_tnet: object
    notes: tuple = ()

    @property
    def success(self) -> bool:
        return self.pipeline is not None


def parse_constraints(text: str, reference=None):
    """``"planar,vertical-cols,close"`` -> PartialConstraints (MeshError on an unknown name)."""
    from numeric.design.partial import PartialConstraints
    from numeric.errors import MeshError
    names = [t.strip() for t in str(text).split(",") if t.strip()]
    known = {"planar", "vertical-rows", "vertical-cols", "close"}
    bad = [n for n in names if n not in known]
    if bad or not names:
        raise MeshError(f"unknown constraints {bad or [text]}; known: {', '.join(sorted(known))}")
    vertical = [n.split("-")[1] for n in names if n.startswith("vertical-")]
    if len(vertical) > 1:
        raise MeshError("choose one family of vertical polylines (vertical-rows or vertical-cols)")
    return PartialConstraints(planar="planar" in names, vertical=vertical[0] if vertical else None,
                              close="close" in names, reference=reference)


def explore_design(seq, req: ExploreRequest, options=None, progress=None) -> ExploreRun:
    """Steps 1-3 of the module docstring on the first position of ``seq`` (a grid MeshSequence)."""
    from numeric.design.partial import constrain_mesh, tnet_conditions
    from numeric.energies import Weights
    from numeric.errors import MeshError
    from numeric.flexion import FLEXION_OPTIONS
    from numeric.mesh import QuadMesh

    from .pipelines.certified import certified_sequence
    from .pipelines.flexion import handle_within_reach
    from .pipelines.options import PipelineOptions
    from .pipelines.records import StageTime
    if seq.grid_shape is None:
        raise MeshError("qmm design explore needs a regular grid mesh (grid_shape)")
    if int(req.n_positions) < 2:
        raise MeshError(f"--positions must be at least 2, got {req.n_positions}")
    c = req.constraints
    if progress:
        progress.say(f"partial-class constraints {', '.join(c.names())} (LM, 4.3.3)")
    part = constrain_mesh(seq.positions[0], seq.faces, seq.grid_shape, c)
    before = tnet_conditions(part.V, seq.grid_shape)
    if req.restore != "handle":
        return _restore_by_type(part, before, seq, req, options, progress)
    mesh = QuadMesh(part.V, seq.faces, grid_shape=seq.grid_shape)
    held = _held_flexion(mesh, part, before, seq, req, options, progress)
    if held is not None:
        return held
    w = Weights(pl=1.0, n1=1.0) if c.planar else Weights()
    if progress:
        progress.say(f"handle-driven flexion (3.5.2), every mesh free, {req.n_positions} positions")
    res, note = handle_within_reach(mesh, req.handle, int(req.n_positions), float(req.range), free_base=True,
                                    planar=bool(c.planar), weights=w, tol=req.solver_tol,
                                    options=replace(FLEXION_OPTIONS, max_iterations=int(req.iterations)),
                                    callback=progress)
    notes = (HELD_RIGID_NOTE,) + ((note,) if note else ())
    if not res.success:
        return ExploreRun(part, res, None, None, before, notes)
    opts = replace(options or PipelineOptions(), free_base=True)
    out = certified_sequence(res.sequence, opts, reference=int(res.reference), base=part.V,
                             solve=StageTime(float(res.time), int(res.iterations), 1), progress=progress)
    after = tnet_conditions(out.sequence.positions[out.reference], seq.grid_shape)
    return ExploreRun(part, res, out, after, before, notes)


HELD_RIGID_NOTE = ("the constrained mesh does not flex with it held (the continuation of 3.5.2 stopped); "
                   "every mesh freed")


def _held_flexion(mesh, part, before, seq, req, options, progress):
    """The handle-driven flexion with the constrained mesh held (continuation, numeric.flexion), certified
    with the base held; the ExploreRun when the constrained mesh already flexes, else None.

    Tried first because the free-base LM and the shape-free polish move a mesh that already flexes off
    the flexible set (notes/design2.md: a flexible 5x5 T-net came back inconclusive, base moved 1.2e-3,
    planarity 2.3e-4); a constrained mesh that is rigid (the usual case: "we cannot expect
    flexibility", Fig. 19) stops the continuation at its first step, and the free route runs."""
    from dataclasses import replace as _replace

    from numeric.design.partial import tnet_conditions
    from numeric.flexion import FLEXION_OPTIONS

    from .pipelines.certified import certified_sequence
    from .pipelines.flexion import handle_within_reach
    from .pipelines.options import PipelineOptions
    from .pipelines.records import StageTime
    if progress:
        progress.say(f"handle-driven flexion (3.5.2) with the constrained mesh held, {req.n_positions} positions")
    res, note = handle_within_reach(mesh, req.handle, int(req.n_positions), float(req.range), free_base=False,
                                    tol=req.solver_tol, callback=progress,
                                    options=_replace(FLEXION_OPTIONS, max_iterations=int(req.iterations)))
    if not res.success:
        return None
    opts = _replace(options or PipelineOptions(), free_base=False, free_shape=False)
    out = certified_sequence(res.sequence, opts, reference=int(res.reference), base=part.V,
                             solve=StageTime(float(res.time), int(res.iterations), 1), progress=progress)
    if out.verdict != "flexible":
        return None
    after = tnet_conditions(out.sequence.positions[out.reference], seq.grid_shape)
    notes = ("the constrained mesh flexes with it held: certified without moving it",) + ((note,) if note else ())
    return ExploreRun(part, res, out, after, before, notes)


def _restore_by_type(part, before, seq, req, options, progress) -> ExploreRun:
    """Restoration in the angles (planar 3x3): the design type's Newton from the constrained
    mesh's sector angles (the minimum-norm steps land on the type's variety near them), the
    exact flexion, certified (qmm.pipelines, base held: the positions are exact)."""
    from numeric.design import design_3x3
    from numeric.design.partial import grid_sector_angles, tnet_conditions
    from numeric.errors import MeshError

    from .pipelines.certified import certified_sequence
    from .pipelines.options import PipelineOptions
    from .pipelines.records import StageTime
    if not req.constraints.planar:
        raise MeshError(f"--restore {req.restore} works in the sector angles: it needs planar faces (add 'planar')")
    X = grid_sector_angles(part.V, seq.grid_shape)
    if progress:
        progress.say(f"restore flexibility in the angles: nearest {req.restore} design (4.3.1 Newton)")
    try:
        d = design_3x3(req.restore, angles=X, n_positions=int(req.n_positions))
    except MeshError as exc:
        return ExploreRun(part, _Failed(str(exc)), None, None, before, ())
    out = certified_sequence(d.sequence, options or PipelineOptions(), reference=0, base=None,
                             solve=StageTime(0.0, int(d.newton.iterations), 1), progress=progress)
    after = tnet_conditions(out.sequence.positions[out.reference], seq.grid_shape)
    note = (f"restored in the angles as type {req.restore} {d.params}: largest sector change "
            f"{float(abs(d.sectors.ravel() - X).max()):.3g} rad")
    return ExploreRun(part, _Failed(""), out, after, before, (note,))


@dataclass(frozen=True)
class _Failed:
    """A solver record for the angle restoration (success when ``reason`` is empty)."""

    reason: str

    @property
    def success(self) -> bool:
        return not self.reason

    @property
    def meta(self) -> dict:
        return {}


def tnet_summary(rep) -> str:
    """One line: 'a T-net' or 'not a T-net: <failed conditions>'."""
    if rep is None:
        return "T-net conditions not checked"
    return "a T-net" if rep.is_tnet else "not a T-net: " + "; ".join(rep.failed)


def tnet_dict(rep) -> Optional[dict]:
    if rep is None:
        return None
    return dict(is_tnet=bool(rep.is_tnet), failed=list(rep.failed), planarity=rep.planarity,
                row_parallel_rad=rep.row_parallel, col_parallel_rad=rep.col_parallel,
                vertical_rows_rad=rep.vertical_rows, vertical_cols_rad=rep.vertical_cols)


def explore_record(run: ExploreRun) -> dict:
    """A JSON-ready record of the run (beside the pipeline's certificate)."""
    p = run.partial
    return dict(constraints=dict(max_constraints=p.max_constraints, moved=p.moved),
                constrained_tnet=tnet_dict(run.constrained_tnet), certified_tnet=tnet_dict(run.tnet),
                notes=list(run.notes), solver=dict(success=bool(run.solver.success), reason=str(run.solver.reason),
                                                   base_change=run.solver.meta.get("base_change")),
                verdict=None if run.pipeline is None else run.pipeline.verdict,
                tnet_note=tnet_summary(run.tnet))
