"""The polish stage: numeric.polish (Gauss-Newton to machine precision) behind one call.

:func:`polish` takes a sequence and returns a :class:`PolishOutcome`; the
certified driver (qmm.pipelines.certified) calls it before every certificate.
It holds the reference position (the user's mesh) fixed unless ``free_base``
or ``free_shape`` says otherwise.  When numeric.polish is not available the
outcome says so (``available=False``) and the sequence is returned unchanged.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

__all__ = ["PolishOutcome", "polish", "polish_available", "already_polished", "BASE_ROUNDING"]

#: A held reference position that moved by at most this (relative to its bounding-box
#: diagonal) in the polish moved by the rounding of its scaled units only.
BASE_ROUNDING = 1e-14


@dataclass(frozen=True)
class PolishOutcome:
    """sequence (polished, or the input when the polish was not run), iterations,
    seconds, ``ok`` (the polish reached its targets), ``note`` (why not), ``available``."""

    sequence: object
    iterations: int
    seconds: float
    ok: bool
    note: str
    available: bool = True
    reused: bool = False      # the input was already polished (:func:`already_polished`): not repeated


def polish_available() -> bool:
    import importlib.util
    return importlib.util.find_spec("numeric.polish") is not None


def already_polished(seq, reference: int, options, free: bool) -> str:
    """Why ``seq`` needs no polish with ``options`` (numeric.polish.PolishOptions), reference
    ``reference`` and the shape free or not, or "" (polish it).  Only when the solver that built
    ``seq`` stamped it (numeric.polish.stamp_sequence: numeric.flexion's handle continuation,
    numeric.interpolation's closure interpolation) after a polish with the *same* options,
    reference and freedom (a handle constraint of 3.5.2 only adds rows) that converged; when the
    digest of ``seq``'s positions, velocities and accelerations is the stamp's (the arrays are
    those the polish returned, nothing changed them since: any densify, edit or other solver
    gives another digest); and when the polish's targets hold on the arrays as given (E_max,
    (13), (15) -- the goals the stamped polish met before its output was rescaled to input units).
    A repeat would stop its positions stage at iteration 0 (positions the same bits, measured on
    the flex rows) and re-project the derivatives from the given ones (rounding only: 2e-16 ..
    2.4e-14 relative on flex 17a / 22 / 5/23l, notes/dup8.md) -- what the skip does not do."""
    st = seq.meta.get("polish_stamp") if isinstance(getattr(seq, "meta", None), dict) else None
    if st is None or not st.converged or st.options != options or st.free_shape != bool(free):
        return ""
    if st.reference != int(reference) % seq.n_positions:
        return ""
    from numeric import polish as npolish
    if st.digest != npolish.array_digest(seq.positions, seq.velocities, seq.accelerations):
        return ""
    if options.order >= 1 and (seq.velocities is None or (options.order == 2 and seq.accelerations is None)):
        return ""
    from numeric.metrics import isometry_metrics
    emax = float(isometry_metrics(seq.positions, seq.faces, reference=reference).emax)
    r13, r15 = npolish.flex_residuals(seq.positions, seq.faces, seq.velocities,
                                      seq.accelerations if options.order == 2 else None)
    if not (emax <= options.emax_goal and (options.order < 1 or r13 <= options.flex_goal)
            and (options.order < 2 or r15 <= options.flex_goal)):
        return ""
    held = "the shape free" if free else f"M_0 = position {st.reference} held"
    return (f"input already polished by the solver's own polish (same options, {held}"
            f"{', plus its handle constraint' if st.handle else ''}; converged; arrays unchanged since: "
            f"the same digest; as given E_max {emax:.1e}, (13) {r13:.1e}"
            + (f", (15) {r15:.1e}" if options.order == 2 else "") + "): not repeated")


def polish(seq, reference: int = 0, *, free_base: bool = False, free_shape: bool = False,
           reuse: bool = False) -> PolishOutcome:
    """Polish ``seq`` (numeric.MeshSequence) to machine precision: positions, velocities,
    accelerations; position ``reference`` held unless ``free_base`` or ``free_shape``.
    ``reuse``: return ``seq`` unchanged (``reused=True``, the reason in ``note``) where
    :func:`already_polished` says it is the output of a polish with these options."""
    t0 = time.perf_counter()
    try:
        from numeric import polish as npolish
    except ImportError:
        return PolishOutcome(seq, 0, 0.0, False, "numeric.polish is not available", available=False)
    free = bool(free_base or free_shape)
    # M_0 held: the dense steps and derivatives through the pivoted QR where it certifies the SVD's rank
    # (numeric.minimum_norm; the same rank, the same results to rounding, a third of the time)
    popts = npolish.PolishOptions(dense_qr=not free)
    if reuse:
        why = already_polished(seq, reference, popts, free)
        if why:
            return PolishOutcome(seq, 0, time.perf_counter() - t0, True, why, reused=True)
    res = npolish.polish_sequence(seq.positions, seq.faces, reference=reference, free_shape=free,
                                  velocities=seq.velocities, accelerations=seq.accelerations,
                                  options=popts)
    from numeric import MeshError, MeshSequence
    from numeric.metrics import isometry_metrics
    P = np.array(res.positions, dtype=np.float64)
    if not (free_base or free_shape):
        # the polish holds M_0 but works in scaled units: put back the given coordinates bitwise
        # when they moved by rounding only, so that "base = input" is exact
        ref0 = np.asarray(seq.positions[reference])
        diag = float(np.linalg.norm(ref0.max(0) - ref0.min(0)))
        if float(np.abs(P[reference] - ref0).max()) <= BASE_ROUNDING * diag:
            P[reference] = ref0
    from numeric.metrics import rigid_deviation
    from numeric.tolerances import MIN_MOTION
    moved_before = float(rigid_deviation(seq.positions, reference).max())
    moved_after = float(rigid_deviation(P, reference).max())
    if moved_after < MIN_MOTION <= moved_before:
        return PolishOutcome(seq, int(res.iterations), time.perf_counter() - t0, False,
                             f"the polish made the positions congruent (rigid deviation {moved_before:.1e} -> "
                             f"{moved_after:.1e} < {MIN_MOTION:.0e}: a trivial flexion, 2.2.3); kept the "
                             f"unpolished sequence")
    if free_base or free_shape:
        from numeric.motion import partial_motion
        pm = partial_motion(P, seq.grid_shape)
        pm0 = partial_motion(seq.positions, seq.grid_shape)
        if pm is not None and pm.partial and not pm0.partial:
            # the free shape let the polish make rigid blocks that turn about straight hinge segments: a
            # mechanism of blocks, not of the mesh (numeric.motion); never accepted
            return PolishOutcome(seq, int(res.iterations), time.perf_counter() - t0, False,
                                 f"the polish collapsed onto a {pm.summary()}: not a flexion of the whole mesh; "
                                 f"kept the unpolished sequence")
    before = float(isometry_metrics(seq.positions, seq.faces, reference=reference).emax)
    after = float(isometry_metrics(P, seq.faces, reference=reference).emax)
    if not res.converged and after > before:
        return PolishOutcome(seq, int(res.iterations), time.perf_counter() - t0, False,
                             f"{res.reason}; E_max {before:.1e} -> {after:.1e}: kept the unpolished sequence")
    try:
        out = MeshSequence(P, seq.faces, seq.grid_shape, velocities=res.velocities,
                           accelerations=res.accelerations,
                           # a solver's stamp describes the arrays it returned, not these
                           meta={**{k: v for k, v in seq.meta.items() if k != "polish_stamp"},
                                 "reference": int(reference)})
    except MeshError as exc:          # a degenerate polished position: keep the input
        return PolishOutcome(seq, int(res.iterations), time.perf_counter() - t0, False,
                             f"polished sequence invalid: {exc}")
    return PolishOutcome(out, int(res.iterations), time.perf_counter() - t0, bool(res.converged),
                         str(res.reason))
