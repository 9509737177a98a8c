"""Parametrised cases that run only with ``python -m pytest -m slow``.

Each case marked here keeps a fast sibling through the same code path in the default suite
(notes/suite6.md lists them, with the CPU seconds measured).
"""
import pytest

# Catalogue classes built by a seeded 3x3 design flexed by continuation: 1.4-5 s CPU each for
# catalog.get (measured, nice 5, loaded 2-core VM), paid again by every test that builds them.  The fast
# suite builds each of them in test_catalog.test_registry and certifies each in
# test_design.test_named_designed_classes; the per-class CLI and PyRigi checks run on the other classes.
SLOW_CATALOGUE = frozenset({"conjugate_3x3", "orthodiagonal_anti_3x3", "tnet_3x3", "elliptic_chimera_3x3",
                            "trivial_3x3"})


def slow_if(values, slow):
    """``values`` as parametrize arguments, those in ``slow`` marked ``slow``."""
    return [pytest.param(v, marks=pytest.mark.slow) if v in slow else v for v in values]
