"""The design's sector angles as the exact 'sector_angles' JSON input of the certifier.

Format (``algebra.exact``'s docstring, written here as a plain dict so that
``numeric`` imports nothing of ``algebra``): ``corner_tan_half[f][k]`` is
``tan(angle/2)`` of face ``f`` (grid order) at its ``k``-th vertex, ``None``
at boundary vertices.  Values are passed through ``str`` (integers, Fractions,
flint fmpq, or "p/q" strings: exact rationals).
"""
from __future__ import annotations

from ..mesh import grid_faces

__all__ = ["sector_angles_json"]

_SLOT = {(0, 0): 0, (0, -1): 1, (-1, -1): 2, (-1, 0): 3}   # face offset from the vertex -> rd, dl, lu, ur


def sector_angles_json(tan_halves) -> dict:
    """16 rational tan-halves (order of :mod:`numeric.design.stars`) -> exact JSON dict (4x4 grid)."""
    t = list(tan_halves)
    if len(t) != 16:
        from ..errors import MeshError
        raise MeshError(f"need 16 tan-halves, got {len(t)}")
    rows = []
    for f, quad in enumerate(grid_faces(4, 4)):
        fi, fj = divmod(f, 3)
        row = []
        for vid in quad:
            i, j = divmod(int(vid), 4)
            if 1 <= i <= 2 and 1 <= j <= 2:
                blk = 2 * (i - 1) + (j - 1)
                row.append(str(t[4 * blk + _SLOT[(fi - i, fj - j)]]))
            else:
                row.append(None)
        rows.append(row)
    return {"format": "qmm-exact", "kind": "sector_angles", "grid_shape": [4, 4], "corner_tan_half": rows}
