"""Helpers the pipeline tests share to compare records: certificates without their clocks."""

#: Certificate fields that are clocks, not results.
TIMES = ("timings", "time")


def without_times(d):
    """``d`` (a record as nested dicts / lists, e.g. ``dataclasses.asdict(certificate)``) without the clock
    fields :data:`TIMES`, at any depth."""
    if isinstance(d, dict):
        return {k: without_times(v) for k, v in d.items() if k not in TIMES}
    if isinstance(d, (list, tuple)):
        return [without_times(v) for v in d]
    return d


def same_collision_reports(check_new, check_old, P, F, options=None):
    """Run two collision checks (algebra.collisions.check_collisions and a frozen copy of an older module's) on
    the same positions ``P`` and faces ``F``; assert their reports equal without the clocks; the new report."""
    new, old = check_new(P, F, options), check_old(P, F, options)
    a, b = without_times(new.to_dict()), without_times(old.to_dict())
    assert a == b, (a, b)
    return new
