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


#: Fields of a collision report's ``closest_approach`` added after the frozen copies (the lead, session 11: what the
#: broad phase proves of the pairs it does not keep); compared without them, tested in test_collisions_closest11.
CLOSEST_BOUND_FIELDS = ("exact", "at_least", "reach")


def without_closest_bound(d):
    """A collision report's dict ``d`` without :data:`CLOSEST_BOUND_FIELDS` (a copy)."""
    d = dict(d)
    d["closest_approach"] = {k: v for k, v in d["closest_approach"].items() if k not in CLOSEST_BOUND_FIELDS}
    return d


def same_collision_reports(check_new, check_old, P, F, options=None):
    """Run two collision checks (algebra.collisions.check_collisions and a frozen copy of an older module's) on
    the same positions ``P`` and faces ``F``; assert their reports equal without the clocks (and without the
    fields the old module did not have); the new report."""
    new, old = check_new(P, F, options), check_old(P, F, options)
    a, b = without_times(without_closest_bound(new.to_dict())), without_times(old.to_dict())
    assert a == b, (a, b)
    return new
