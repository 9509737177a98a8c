"""OBJ export of a sequence: one ``.obj`` file per position (``numeric.io`` format).

Files carry the quads as they are (never triangulated) with 1-based vertex
numbers, a ``# position k`` comment and ``# qmm grid_shape R C`` for grids, so
``numeric.io.read_sequence`` reads the folder (or the list) back.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import MeshError
from ..io import write_obj, write_obj_folder
from ..mesh import MeshSequence, QuadMesh

__all__ = ["write_obj_sequence", "obj_paths"]


def obj_paths(path, n_positions: int) -> list:
    """The files :func:`write_obj_sequence` writes for ``path``: ``path`` itself
    for one position, else ``<stem>_000.obj`` ... beside it."""
    path = Path(path)
    if n_positions == 1:
        return [path]
    width = max(3, len(str(n_positions - 1)))
    return [path.with_name(f"{path.stem}_{k:0{width}d}.obj") for k in range(n_positions)]


def write_obj_sequence(path, seq: MeshSequence) -> list:
    """Write every position of ``seq`` as OBJ; returns the paths written.

    ``path`` ending in ``.obj``: see :func:`obj_paths`.  Otherwise ``path`` is a
    folder (created if its parent exists) holding ``position_000.obj`` ...
    """
    path = Path(path)
    if path.suffix.lower() != ".obj":
        if path.exists() and not path.is_dir():
            raise MeshError(f"{path}: not a folder (OBJ export writes a folder or NAME.obj files)")
        if not path.parent.is_dir():
            raise MeshError(f"{path}: folder {path.parent} does not exist")
        return list(write_obj_folder(path, seq))
    paths = obj_paths(path, seq.n_positions)
    for k, p in enumerate(paths):
        write_obj(p, QuadMesh(seq.positions[k], seq.faces, seq.grid_shape), comment=f"position {k}")
    return paths
