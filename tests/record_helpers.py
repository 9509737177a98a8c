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
