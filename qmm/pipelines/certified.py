"""Certify in the loop (issue 9 item 3; paper Fig. 8 and Theorem 3.2).

:func:`certified_sequence` takes a sequence of positions (a flexion computed by
numeric.flexion, a refinement, a catalogue flexion) and runs

    polish -> certify -> [add positions -> polish -> certify] ... up to a limit

The certificate is ``algebra.certificate.certify_sequence`` at the options'
``tol`` (by default the certifier's DEFAULT, 1e-8 rad) with the sequence's
velocities and accelerations.  After each certificate :func:`assess`
(qmm.pipelines.assess) decides: done (flexible, Theorem 3.2's premises hold),
rests on the defect (flexible; a degenerate class such as Miura-ori or a
T-net, whose genericity the certificate does not certify: more positions do
not help), add positions (flexible, but the generic submeshes are below the
count of Theorem 3.2: densify to the count, numeric.densify, or ask the
``producer`` of an exact flexion for more), polish again, or not flexible
(rigid / inconclusive with polished data: the loop stops and says so).

The result (:class:`PipelineResult`) never says ``flexible`` unless the
certificate did; a sequence that cannot be certified is returned as the best
one reached, with the verdict it got.  Irregular meshes (interior vertices of
valence != 4) have no algebraic certificate (Prop. 2.2 covers regular meshes
only): the result carries the infinitesimal count of numeric.infinitesimal
instead and the verdict ``not certified``.
"""
from __future__ import annotations

import time
from typing import Callable, Optional

import numpy as np

from numeric.densify import densify
from numeric.metrics import isometry_metrics
from numeric.motion import partial_motion
from numeric.topology import irregular_vertices

from . import assess as A
from .options import PIPELINE_OPTIONS, PipelineOptions
from .polishing import polish
from .records import NOT_CERTIFIED, PipelineResult, Round, StageTime

__all__ = ["certified_sequence", "certify_once", "input_distance"]


def _is_irregular(seq) -> bool:
    return seq.grid_shape is None and irregular_vertices(seq.faces, seq.n_vertices).size > 0


def certify_once(seq, options: PipelineOptions = PIPELINE_OPTIONS, reference: int = 0, progress=None):
    """One certificate of ``seq``: ``(certificate or None, infinitesimal dict or None)``.
    Regular meshes: algebra.certificate at ``options.tol`` / ``options.iso_tol``;
    irregular ones: the infinitesimal count of position ``reference`` (Prop. 2.2 n/a)."""
    if _is_irregular(seq):
        from numeric.infinitesimal import infinitesimal_flexibility
        inf = infinitesimal_flexibility(seq.positions[reference], seq.faces)
        n_irr = int(irregular_vertices(seq.faces, seq.n_vertices).size)
        return None, {"n_nontrivial": int(inf.n_nontrivial), "gap": float(inf.gap),
                      "irregular_vertices": n_irr,
                      "note": f"irregular mesh ({n_irr} irregular vertices): no algebraic certificate, "
                              f"Prop. 2.2 (flexible iff every 3x3 submesh is) covers regular meshes only; "
                              f"position {reference} has {inf.n_nontrivial} non-trivial infinitesimal "
                              f"flexion(s) (rigidity matrix (13), singular-value gap {inf.gap:.1e})"}
    from algebra.certificate import certify_sequence
    cert = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=options.tol,
                            iso_tol=options.iso_tol, velocities=seq.velocities,
                            accelerations=seq.accelerations, progress=progress)
    return cert, None


def input_distance(seq, reference: int, base) -> tuple:
    """``(base_distance, input_length_error)`` of ``seq`` against the input mesh ``base``
    (nV, 3) (``base`` None: no input mesh to compare with; ``(None, E_max)``): the largest vertex distance of position ``reference`` from it over its
    bounding-box diagonal, and the largest relative face-pair length error (10) of any
    position against it."""
    if base is None:
        return None, float(isometry_metrics(seq.positions, seq.faces, reference=reference).emax)
    B = np.asarray(base, dtype=np.float64)
    diag = float(np.linalg.norm(B.max(0) - B.min(0)))
    dist = float(np.abs(seq.positions[reference] - B).max()) / diag
    P = np.concatenate([B[None], seq.positions])
    return dist, float(isometry_metrics(P, seq.faces, reference=0).emax)


class _Loop:
    """State of one run: stage times, rounds, the best sequence so far."""

    def __init__(self, options, progress):
        self.options, self.progress = options, progress
        self.stages = {k: StageTime() for k in ("solve", "polish", "certify", "densify")}
        self.rounds, self.notes = [], []
        self.stalls = []          # per polish: it did not reach its targets
        self.polished_n = []      # per polish: the number of positions polished
        self.best = None          # (rank, seq, reference, cert, inf, assessment); ties keep the earlier

    def say(self, text):
        if self.progress is not None and hasattr(self.progress, "say"):
            self.progress.say(text)

    def polish(self, seq, reference):
        o = self.options
        out = polish(seq, reference, free_base=o.free_base, free_shape=o.free_shape, reuse=o.reuse_polish)
        if not out.available:
            if out.note not in self.notes:
                self.notes.append(out.note)
            return seq, False
        self.stages["polish"] = self.stages["polish"].plus(out.seconds, out.iterations)
        self.stalls.append(not out.ok)
        self.polished_n.append(seq.n_positions)
        if not out.ok:
            self.notes.append(f"polish at N = {seq.n_positions}: {out.note or 'did not reach its targets'}")
        elif out.reused:
            self.notes.append(f"polish at N = {seq.n_positions}: {out.note}")
        self.say(f"polish N = {seq.n_positions}: {out.iterations} iterations, {out.seconds:.2f} s"
                 + ("" if out.ok else f" ({out.note})"))
        return out.sequence, True

    def certify(self, seq, reference):
        t0 = time.perf_counter()
        cert, inf = certify_once(seq, self.options, reference)
        self.stages["certify"] = self.stages["certify"].plus(time.perf_counter() - t0)
        return cert, inf

    def keep(self, seq, reference, cert, inf, a):
        # with the shape free, a partial motion (rigid blocks turning about straight hinge segments,
        # numeric.motion) is the solver's collapse, not a flexion of the mesh: ranked below a whole
        # motion of the same verdict among isometric sequences, else a tie-break only
        whole = 1
        if self.options.free_shape or self.options.free_base:
            pm = partial_motion(seq.positions, seq.grid_shape)
            whole = int(pm is None or not pm.partial)
        if cert is None:
            rank = (0, 0, 0, 0, 0, 0.0, 0.0, whole)         # the same length as below
        else:
            iso = cert.isometry
            isometric = int(iso["E_max"] <= iso["iso_tol"])
            rank = (int(cert.verdict == "flexible"), isometric, whole * isometric,
                    int(bool(cert.theorem_3_2.get("premises_hold"))), int(a.generic_premises),
                    # the defect of positions that disagree says little: then the smaller E_max first
                    -float(cert.flexibility_defect if isometric else iso["E_max"]), -float(iso["E_max"]), whole)
        if self.best is None or rank > self.best[0]:
            self.best = (rank, seq, reference, cert, inf, a)


def _densified(seq, reference, n, producer, options):
    if producer is not None:
        out = producer(int(n))
        return out, int(out.meta.get("reference", 0))
    # a free shape leaves every position in its own frame (numeric.refine, free-base LM): align first
    out = densify(seq, int(n), reference=reference, mode=options.densify,
                  align=bool(options.free_shape or options.free_base))
    return out, int(out.meta["reference"])


def certified_sequence(seq, options: PipelineOptions = PIPELINE_OPTIONS, *, reference: int = 0,
                       base=None, producer: Optional[Callable[[int], object]] = None,
                       solve: Optional[StageTime] = None, progress=None) -> PipelineResult:
    """Polish, certify and densify ``seq`` until certified (module docstring).

    Parameters
    ----------
    seq : numeric.MeshSequence, positions in the order of the configuration curve.
    options : :class:`PipelineOptions` (tolerances, limits, free base / shape).
    reference : index of the user's mesh M_0 in ``seq``.
    base : (nV, 3) the input mesh as the user gave it (for the distance to the input;
        None: the reference position is the input).
    producer : ``n -> MeshSequence`` of ``n`` exact positions (a catalogue flexion), used
        instead of numeric.densify to add positions.
    solve : the time and iterations of the stage that produced ``seq`` (recorded as "solve").
    progress : optional object with ``say(text)``.
    """
    loop = _Loop(options, progress)
    if solve is not None:
        loop.stages["solve"] = solve
    cur, ref = seq, int(reference)
    can_polish = False
    if options.polish and options.certify:
        cur, can_polish = loop.polish(cur, ref)
    polished = True     # polished now, or nothing more can be done to the data
    if options.count_first and options.certify and producer is None and can_polish:
        cur, ref = _count_first(loop, cur, ref)
    if not options.certify:
        return _result(loop, cur, ref, None, None, None, "not certified (certification skipped)", base)
    stop = ""
    from algebra.errors import AlgebraInputError
    for k in range(options.max_rounds + 1):
        try:
            cert, inf = loop.certify(cur, ref)
        except AlgebraInputError as exc:     # a solver's degenerate output, not the user's input
            loop.notes.append(f"certificate refused the sequence of N = {cur.n_positions}: {exc}")
            stop = f"stop: the certifier refused the sequence of N = {cur.n_positions} ({exc})"
            if loop.best is None:
                loop.keep(cur, ref, None, None, None)
            break
        if cert is None:
            loop.keep(cur, ref, None, inf, None)
            stop = "irregular mesh: no algebraic certificate (Prop. 2.2)"
            break
        a = A.assess(cert, polished, free_shape=options.polish and (options.free_shape or options.free_base))
        loop.keep(cur, ref, cert, inf, a)
        action = _next_action(a, cur, k, options, can_densify=producer is not None or can_polish)
        if action.startswith("densify") and producer is None and loop.stalls[-2:] == [True, True]:
            action = (f"stop: {a.kind}, but the polish stalled at the last two sizes (N = "
                      f"{loop.polished_n[-2]} and {loop.polished_n[-1]}): more positions do not bring an "
                      f"exact solution nearer")
        loop.rounds.append(Round(k, cur.n_positions, float(cert.isometry["E_max"]), cert.verdict,
                                 float(cert.flexibility_defect), cert.theorem_3_2.get("premises_hold"),
                                 f"{a.kind}: {a.detail}", action))
        loop.say(f"certificate {k}: {cert.verdict}, N = {cur.n_positions}, defect "
                 f"{cert.flexibility_defect:.1e}: {a.kind}; {action}")
        if not action.startswith(("densify", "polish")):
            stop = action
            break
        if action.startswith("polish"):
            cur, _ = loop.polish(cur, ref)
            polished = True
            continue
        t0 = time.perf_counter()
        cur, ref = _densified(cur, ref, max(a.n_needed, cur.n_positions + 1), producer, options)
        loop.stages["densify"] = loop.stages["densify"].plus(time.perf_counter() - t0)
        if producer is None and options.polish:
            cur, _ = loop.polish(cur, ref)
    else:
        stop = f"round limit ({options.max_rounds}) reached"
    _, bseq, bref, bcert, binf, ba = loop.best
    if bcert is not None and options.collisions:
        bcert = _with_collisions(bcert, bseq, progress)
    return _result(loop, bseq, bref, bcert, binf, ba, stop, base)


def _count_first(loop, seq, ref):
    """``(seq, reference)`` densified and polished to Theorem 3.2's count before the first
    certificate (``PipelineOptions.count_first``): ``samples_required(faces, order, generic=True)``
    for the face kind and the infinitesimal order of the certificate's own setup stage
    (``algebra.certificate.certificate_setup`` at ``iso_tol`` and the default planarity tolerance, the
    function ``certify_sequence`` runs first) -- the count :func:`assess` asks for when every sample of a
    generic submesh is good.  Unchanged when already at the count, above ``max_positions``, for an
    irregular mesh or one without a 3x3 submesh.  The densify and its reason go into the notes."""
    from algebra.certificate import certificate_setup
    from algebra.errors import AlgebraInputError
    from algebra.theorem32 import samples_required
    o = loop.options
    if _is_irregular(seq):
        return seq, ref
    try:
        inp = certificate_setup(seq.positions, seq.faces, seq.grid_shape, iso_tol=o.iso_tol,
                                velocities=seq.velocities, accelerations=seq.accelerations)
    except AlgebraInputError:       # the certificate says why (the loop records its refusal)
        return seq, ref
    if len(inp.sub) == 0:
        return seq, ref
    bound = samples_required(inp.faces_kind, int(inp.order), generic=True)
    n0 = seq.n_positions
    if n0 >= bound.N or bound.N > o.max_positions:
        return seq, ref
    t0 = time.perf_counter()
    out, ref = _densified(seq, ref, bound.N, None, o)
    loop.stages["densify"] = loop.stages["densify"].plus(time.perf_counter() - t0)
    loop.notes.append(f"densified N = {n0} -> {bound.N} before the first certificate (count first): "
                      f"{bound.statement}; a certificate at N = {n0} could not meet it")
    loop.say(f"count first: densify N = {n0} -> {bound.N} ({bound.statement})")
    if o.polish:
        out, _ = loop.polish(out, ref)
    return out, ref


def _with_collisions(cert, seq, progress=None):
    """The final certificate with the collision check of the sequence it certifies
    (algebra.collisions: faces meeting at a position or between consecutive ones); run
    once per pipeline, not per densify round.  The verdict is unchanged: a flexion whose
    faces meet is still a flexion of the linkage, the record says where they meet."""
    from dataclasses import replace
    from algebra.collisions import check_collisions
    say = getattr(progress, "say", None)
    if say is not None:
        say(f"collision check over {seq.n_positions} positions")
    return replace(cert, collisions=check_collisions(seq.positions, seq.faces).to_dict())


def _next_action(a, seq, k, options, can_densify: bool) -> str:
    if a.kind == A.DONE:
        if a.detail.startswith("no 3x3 submesh"):
            return f"stop: certified flexible ({a.detail})"
        return "stop: certified flexible, Theorem 3.2's premises hold"
    if a.kind == A.DEGENERATE:
        return f"stop: certified flexible, the verdict rests on the defect ({a.rests_on})"
    if a.kind == A.NOT_FLEXIBLE:
        return f"stop: {a.detail}"
    if k >= options.max_rounds:
        return f"stop: round limit ({options.max_rounds}) reached ({a.kind})"
    if a.kind == A.POLISH:
        return "polish"
    if not can_densify:
        return f"stop: {a.kind} ({a.detail}), but no polish to make added positions isometric"
    n = max(a.n_needed, seq.n_positions + 1)
    if n > options.max_positions:
        return f"stop: {n} positions needed, above the limit {options.max_positions}"
    return f"densify to N = {n}"


def _result(loop, seq, ref, cert, inf, a, stop, base) -> PipelineResult:
    dist, lerr = input_distance(seq, ref, base)
    pm = partial_motion(seq.positions, seq.grid_shape)
    motion = None if pm is None else pm.to_dict()
    if pm is not None and pm.partial:
        loop.notes.append(pm.summary() + (": the solver's collapse with the shape free, not a flexion of the "
                                          "whole mesh" if loop.options.free_shape or loop.options.free_base
                                          else ""))
    emax = float(isometry_metrics(seq.positions, seq.faces, reference=ref).emax)
    if cert is None:
        notes = tuple(loop.notes) + ((inf["note"],) if inf else ())
        return PipelineResult(seq, None, NOT_CERTIFIED, None, seq.n_positions, float("nan"), None, None,
                              "", stop, tuple(loop.rounds), dict(loop.stages), ref, dist, lerr, emax,
                              infinitesimal=inf, notes=notes, motion=motion)
    return PipelineResult(seq, cert, cert.verdict, cert.proof, cert.n_positions,
                          float(cert.flexibility_defect), bool(cert.theorem_3_2.get("premises_hold")),
                          bool(a.generic_premises), a.rests_on if cert.verdict == "flexible" else "",
                          stop, tuple(loop.rounds), dict(loop.stages), ref, dist, lerr,
                          float(cert.isometry["E_max"]),
                          notes=tuple(loop.notes), motion=motion)
