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

__all__ = ["PolishOutcome", "polish", "polish_available", "BASE_ROUNDING"]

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


def polish_available() -> bool:
    import importlib.util
    return importlib.util.find_spec("numeric.polish") is not None


def polish(seq, reference: int = 0, *, free_base: bool = False, free_shape: bool = False) -> PolishOutcome:
    """Polish ``seq`` (numeric.MeshSequence) to machine precision: positions, velocities,
    accelerations; position ``reference`` held unless ``free_base`` or ``free_shape``."""
    t0 = time.perf_counter()
    try:
        from numeric import polish as npolish
    except ImportError:
        return PolishOutcome(seq, 0, 0.0, False, "numeric.polish is not available", available=False)
    free = bool(free_base or free_shape)
    # M_0 held: the dense steps and derivatives through the pivoted QR where it certifies the SVD's rank
    # (numeric.minimum_norm; the same rank, the same results to rounding, a third of the time)
    res = npolish.polish_sequence(seq.positions, seq.faces, reference=reference, free_shape=free,
                                  velocities=seq.velocities, accelerations=seq.accelerations,
                                  options=npolish.PolishOptions(dense_qr=not free))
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
                           accelerations=res.accelerations, meta=dict(seq.meta, reference=int(reference)))
    except MeshError as exc:          # a degenerate polished position: keep the input
        return PolishOutcome(seq, int(res.iterations), time.perf_counter() - t0, False,
                             f"polished sequence invalid: {exc}")
    return PolishOutcome(out, int(res.iterations), time.perf_counter() - t0, bool(res.converged),
                         str(res.reason))
