"""The catalogue's registry: named classes (:func:`names`, :func:`entries`, :func:`get`),
like PyRigi's ``frameworkDB``.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable, Optional

from ..errors import MeshError
from ..mesh import MeshSequence
from .flat_foldable import flat_foldable_3x3
from .miura import miura_ori
from .revolution import t_net
from .rigid import rigid_planar, rigid_skew
from .star import vertex_star
from .strip import strip_2xn
from .translational import translational_net
from .voss import voss_net


@dataclass(frozen=True)
class CatalogEntry:
    """One named class: ``generator(**kw) -> MeshSequence``."""

    name: str
    generator: Callable[..., MeshSequence]
    description: str
    flexible: bool
    planar: Optional[bool]
    grid: bool


_ENTRIES = (
    CatalogEntry("miura_ori", miura_ori, "Miura-ori of congruent parallelograms, closed form in the "
                 "fold parameter psi", True, True, True),
    CatalogEntry("voss_net", voss_net, "non-Miura discrete Voss net (planar, isogonal vertices) "
                 "from sector angles, folds tan(psi/2) scaled by tau and 1/tau", True, True, True),
    CatalogEntry("flat_foldable_3x3", flat_foldable_3x3, "flexible planar 3 x 3 with flat-foldable "
                 "vertices from sector angles, tan-half folds proportional to t", True, True, True),
    CatalogEntry("translational_net", translational_net, "translational net a_i + b_j, profiles in the "
                 "xz- and yz-planes, z-increments scaled by lambda and 1/lambda", True, True, True),
    CatalogEntry("t_net", t_net, "discrete surface of revolution (T-net of isosceles trapezoids), "
                 "meridian angle theta changes", True, True, True),
    CatalogEntry("strip_2xn", strip_2xn, "2 x n strip (skew or planar), exact 4-bar propagation "
                 "vertex by vertex", True, None, True),
    CatalogEntry("vertex_star", vertex_star, "one interior vertex with n quads (not a grid), exact "
                 "spherical n-bar flexion", True, None, False),
    CatalogEntry("rigid_planar", rigid_planar, "control: generic rigid Q-net (planar faces), N "
                 "non-isometric positions / rigid motions / single", False, True, True),
    CatalogEntry("rigid_skew", rigid_skew, "control: generic rigid skew grid, N non-isometric "
                 "positions / rigid motions / single", False, False, True),
)


_BY_NAME = {e.name: e for e in _ENTRIES}


def names() -> tuple:
    """Names of the catalogue's classes, in catalogue order."""
    return tuple(e.name for e in _ENTRIES)


def entries() -> tuple:
    """All :class:`CatalogEntry` records (name, generator, description, flexible, planar, grid).

    ``planar`` is None where the generator has a ``planar`` switch.
    """
    return _ENTRIES


def get(name: str, **kw) -> MeshSequence:
    """Generate the named class: ``get("miura_ori", rows=3, cols=5)``."""
    if name not in _BY_NAME:
        raise MeshError(f"unknown catalogue class {name!r}; known: {', '.join(names())}")
    gen = _BY_NAME[name].generator
    try:
        inspect.signature(gen).bind(**kw)
    except TypeError as exc:
        raise MeshError(f"{name}: {exc}") from None
    return gen(**kw)
