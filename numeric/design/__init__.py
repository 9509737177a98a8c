"""Design of flexible quad meshes (paper 4.3): 3x3 types from the classification
(4.3.1) and Combescure transforms (4.3.2).  See notes/design.md."""
from .realise import Design, DesignOptions, design_3x3

__all__ = ["Design", "DesignOptions", "design_3x3"]
