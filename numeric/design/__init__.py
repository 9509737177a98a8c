"""Design of flexible quad meshes (paper 4.3): 3x3 types from the classification
(4.3.1), Combescure transforms (4.3.2), and designed classes for the catalogue.
See notes/design.md and the module docstrings of ``types``, ``curve``, ``realise``."""
from .combescure import CombescureResult, combescure
from .named import ENTRIES, equimodular_3x3, isogonal_3x3, linear_conjugate_3x3, orthodiagonal_3x3, trapezoidal_3x3, tnet_3x3, voss_3x3, voss_net_3x3
from .realise import Design, DesignOptions, design_3x3, flexion_velocities
from .types import TYPES

__all__ = ["Design", "DesignOptions", "design_3x3", "flexion_velocities", "combescure", "CombescureResult",
           "TYPES", "ENTRIES", "voss_3x3", "isogonal_3x3", "linear_conjugate_3x3", "orthodiagonal_3x3", "equimodular_3x3",
           "trapezoidal_3x3", "voss_net_3x3", "tnet_3x3"]
