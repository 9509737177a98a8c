"""Remeshing from isometric surface pairs (paper 2.2.1, 3.2; issue 15).

Modules (one job each):

- :mod:`.pairs`: the :class:`SurfacePair` input (two combinatorially equal quad
  meshes), reading it from npz / OBJ, and generators of pairs known to be
  isometric (catenoid / helicoid family, developable bending, surfaces of
  revolution and their isometric deformations).
- :mod:`.isometry`: the checkerboard-isometry residual of equation (8).
- :mod:`.isometrize`: making a user's pair checkerboard-isometric, the energy
  of (8) on ``numeric.lm`` (3.2 step 1).
- :mod:`.fundamental_form`: the checkerboard second fundamental form of 3.2.1,
  equations (22)-(25).
- :mod:`.cross_field`: conjugate cross fields of 3.2.2 (planar case) by the
  generalised eigenvalue problem ``det(lambda Lambda_f + mu Lambda_f') = 0``.

``numeric.remesh`` imports nothing of ``algebra``.
"""
from .pairs import (SurfacePair, read_pair, catenoid_helicoid_pair, cylinder_bending_pair,
                    revolution_deformation_pair, sphere_cap_plane_pair)
from .isometry import checkerboard_residual, IsometryResidual
from .fundamental_form import face_neighbours, checkerboard_second_form, SecondForm
from .cross_field import conjugate_cross_field, CrossField
from .isometrize import IsometrizeOptions, IsometrizeResult, make_checkerboard_isometric

__all__ = ["SurfacePair", "read_pair", "catenoid_helicoid_pair", "cylinder_bending_pair",
           "revolution_deformation_pair", "sphere_cap_plane_pair", "checkerboard_residual",
           "IsometryResidual", "face_neighbours", "checkerboard_second_form", "SecondForm",
           "conjugate_cross_field", "CrossField", "IsometrizeOptions", "IsometrizeResult",
           "make_checkerboard_isometric"]
