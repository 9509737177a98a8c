"""Interpolation of a 3x3 pair judged by the certificate (3.5.3; issue 9 item 4).

numeric.interpolation.closure_candidates yields two-phase interpolations, one
per flexible mesh near the first given position (numeric.closure: isogonal
starts nearest first, then the general Gauss-Newton start).  numeric cannot
tell which of them the certifier accepts (``numeric`` never imports
``algebra``); here each is certified (qmm.pipelines.certified.certify_once, the
certifier's DEFAULT tol unless the options say otherwise) and the first
``flexible`` one is kept.  A flexible mesh the certifier cannot judge (its
chain stops near a node, a fold angle near +-pi, Theorem 3.2's premises
undecided) is passed over, not argued with: the certificate's verdict logic
is untouched.  When no candidate is certified flexible within ``max_tries``
the anchored interpolation of numeric.flexion.interpolate (every mesh free) is
the fallback, with the verdict it gets.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from .certified import certify_once
from .options import PIPELINE_OPTIONS, PipelineOptions

__all__ = ["JudgedInterpolation", "judged_interpolation", "MAX_CANDIDATES"]

#: Candidates certified at most before the anchored fallback (each ~2-4 s CPU: phase 1 of an
#: isogonal start, the trace and the polish with the shape held, the certificate).
MAX_CANDIDATES = 8


@dataclass(frozen=True)
class JudgedInterpolation:
    """result: the numeric.sequence FlexionResult kept; certificate: its certificate (None
    when not certified: the solver did not reach its goal); tried: verdicts of the candidates
    certified, in order (``"isogonal start +-+- : inconclusive"``, ...); phase: "closure"
    (a candidate was kept) or "anchored" (the fallback)."""

    result: object
    certificate: Optional[object]
    tried: tuple
    phase: str

    @property
    def flexible(self) -> bool:
        return self.certificate is not None and self.certificate.verdict == "flexible"


def _certify(res, options):
    if not res.success or res.sequence is None:
        return None
    cert, _ = certify_once(res.sequence, options, int(res.reference))
    return cert


def judged_interpolation(first, last, n_positions: int = 20, *, options: PipelineOptions = PIPELINE_OPTIONS,
                         max_tries: int = MAX_CANDIDATES, order: int = 2, fallback: bool = True,
                         options_lm=None, **interp_kw) -> JudgedInterpolation:
    """Interpolate the 3x3 pair ``first``, ``last`` (numeric.QuadMesh each) through
    ``n_positions`` meshes: the first two-phase candidate the certificate calls
    ``flexible`` (module docstring), else the anchored interpolation (``fallback``).
    MeshError for input that is not a 3x3 pair (before any work).  ``interp_kw`` go to
    numeric.flexion.interpolate for the fallback, ``options_lm`` (numeric.lm.LMOptions) as
    its ``options``."""
    from algebra.errors import AlgebraInputError
    from numeric.closure import is_3x3
    from numeric.errors import MeshError
    from numeric.flexion import FLEXION_OPTIONS, interpolate
    from numeric.interpolation import closure_candidates
    from numeric.polish import PolishOptions
    from numeric.sequence.options import SequenceOptions
    from numeric.tolerances import FLEXION_TOL
    if not np.array_equal(np.asarray(first.F), np.asarray(last.F)):
        raise MeshError("interpolate: the two positions have different faces")
    if not is_3x3(first.F, first.grid_shape):
        raise MeshError("judged interpolation needs a 3x3 mesh (4 x 4 vertices)")
    if int(n_positions) < 2:
        raise MeshError(f"interpolation needs N >= 2 positions, got {n_positions}")
    lm = FLEXION_OPTIONS if options_lm is None else options_lm
    opts = SequenceOptions(reference=0, fixed=(), order=order, fixed_face=0, lm=lm,
                           tol=float(interp_kw.get("tol", FLEXION_TOL)), polish=PolishOptions())
    A, B = np.asarray(first.V, dtype=np.float64), np.asarray(last.V, dtype=np.float64)
    tried, best = [], None
    for k, (res, cl) in enumerate(closure_candidates(A, B, first.F, first.grid_shape, int(n_positions), opts)):
        if k >= int(max_tries):
            break
        try:
            cert = _certify(res, options)
        except AlgebraInputError as exc:          # a degenerate candidate, not the user's input
            tried.append(f"{cl.reason}: refused ({exc})")
            continue
        verdict = "not certified" if cert is None else cert.verdict
        tried.append(f"{cl.reason}: {verdict}")
        if cert is not None and cert.verdict == "flexible":
            return JudgedInterpolation(res, cert, tuple(tried), "closure")
        if best is None and cert is not None:
            best = (res, cert)
    if not fallback and best is not None:
        return JudgedInterpolation(best[0], best[1], tuple(tried), "closure")
    if options_lm is not None:
        interp_kw = dict(interp_kw, options=options_lm)
    res = interpolate(first, last, n_positions=int(n_positions), order=order, start="anchored", **interp_kw)
    try:
        cert = _certify(res, options)
    except AlgebraInputError as exc:
        tried.append(f"anchored: refused ({exc})")
        cert = None
    if best is not None and (cert is None or cert.verdict != "flexible"):
        return JudgedInterpolation(best[0], best[1], tuple(tried), "closure")
    return JudgedInterpolation(res, cert, tuple(tried), "anchored")
