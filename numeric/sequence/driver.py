"""The sequence solver's driver: the stages of numeric.sequence in one pass.

input and scaling (:mod:`.inputs`) -> the LM solve (:mod:`.solve`, which
takes its start from :mod:`.start` and its problems from :mod:`.build`) ->
the polish (numeric.polish, its own stage) -> the result record
(:mod:`.result`).  numeric.flexion's methods and numeric.interpolation call
:func:`solve_sequence`; it only sequences the stages.
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable, Optional, Tuple

import numpy as np

from ..polish import polish_sequence
from .inputs import prepare_input
from .options import SequenceOptions
from .result import FlexionResult, Solution, make_result
from .solve import solve_lm

__all__ = ["solve_sequence"]


def solve_sequence(P, F, grid_shape, options: SequenceOptions = SequenceOptions(), *,
                   handle: Optional[Tuple[int, int, np.ndarray]] = None, derivatives=None,
                   anchors=None, callback: Optional[Callable] = None, method: str = "sequence",
                   meta: Optional[dict] = None) -> FlexionResult:
    """Optimise positions ``P`` (N, nV, 3) (input units) jointly: the stages of
    numeric.sequence in one pass (module docstring).

    handle : ``(i, j, distances (N,))`` of 3.5.2; derivatives :
    ``(velocities, accelerations)`` (N, nV, 3) to start from (default 3.1's);
    anchors : ``(indices, targets (k, nV, 3))`` pulled towards with weight
    ``options.anchor_weight`` (numeric.residuals.CAnchor).
    The polish (``options.polish``) replaces the LM sequence only when it
    converged; otherwise ``meta["polish"]`` says why not and the LM sequence
    is returned."""
    t0 = time.perf_counter()
    inp = prepare_input(P, F, grid_shape, options, handle, derivatives, anchors)
    lm = solve_lm(inp, options, callback)
    Ps, d1, d2 = lm.Ps, lm.d1, lm.d2
    meta = dict(meta or {})
    if lm.fallback:
        meta["fallback"] = lm.fallback
    if lm.rigid:
        meta["rigid_stop"] = lm.rigid
    pol = None
    if options.polish is not None:
        pol = _polish_stage(inp, Ps, options)
        meta["polish"] = pol.summary()
        if pol.converged:
            Ps = pol.positions / inp.scale
            d1 = None if pol.velocities is None else pol.velocities / inp.scale
            d2 = None if pol.accelerations is None else pol.accelerations / inp.scale
    sol = Solution(Ps, d1, d2, held={k: inp.P[k] for k in options.fixed}, lm=lm.final,
                   stages=lm.stages, polish=pol)
    return make_result(method, inp.P[options.reference], inp.F, grid_shape, inp.scale, options, sol,
                       handle=handle, meta=meta, elapsed=time.perf_counter() - t0)


def _polish_stage(inp, Ps, options: SequenceOptions):
    """numeric.polish on the LM result (input units); the shape is free
    exactly when no position is held."""
    po = replace(options.polish, order=options.order, fixed_face=options.fixed_face)
    s = inp.scale
    Pin = Ps * s
    for k in options.fixed:
        Pin[k] = inp.P[k]
    handle = None if inp.handle_s is None else (inp.handle_s[0], inp.handle_s[1], inp.handle_s[2] * s)
    return polish_sequence(Pin, inp.F, reference=options.reference, free_shape=options.free_shape,
                           handle=handle, options=po)
