"""Exports of mesh sequences for the field's tools (issue 13).

- OBJ, one file per position (:func:`write_obj_sequence`);
- glTF 2.0 / GLB, one morph target per position and an animation over them
  (:func:`write_gltf`, read back by :func:`read_gltf`);
- FOLD with ``file_frames`` for the positions (:func:`write_fold`,
  :func:`read_fold`);
- animated GIF (:func:`write_gif`);
- :func:`read_any` reads any of them that holds positions (npz, obj, fold, gltf, glb);
- the PyRigi framework of a mesh's body-hinge structure
  (``numeric.export.pyrigi.body_hinge_framework``, needs PyRigi).

:func:`write_sequence` picks the writer by the suffix of the path (what
``qmm flex/refine --out`` and ``qmm export`` call); :func:`check_sequence_path`
checks such a path before any long work.  All writers are atomic per file.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import MeshError
from ..mesh import MeshSequence
from .fold import read_fold, write_fold
from .gif import write_gif
from .gltf import read_gltf, write_gltf
from .obj import write_obj_sequence

__all__ = ["write_sequence", "check_sequence_path", "read_any", "FORMATS", "SUFFIXES", "write_obj_sequence",
           "write_gltf", "read_gltf", "write_fold", "read_fold", "write_gif"]

FORMATS = ("npz", "obj", "gltf", "glb", "fold", "gif")
SUFFIXES = tuple("." + f for f in FORMATS)


def read_any(src) -> MeshSequence:
    """Read a sequence from what ``numeric.io.read_sequence`` reads (.npz, .obj,
    a folder or list of .obj) or from one ``.fold`` / ``.gltf`` / ``.glb`` file."""
    from ..io import read_sequence
    if isinstance(src, (list, tuple)):
        if len(src) != 1:
            return read_sequence(list(src))
        src = src[0]
    suf = Path(src).suffix.lower()
    if suf == ".fold":
        return read_fold(src)
    if suf in (".gltf", ".glb"):
        return read_gltf(src)
    return read_sequence(src)


def check_sequence_path(path) -> str:
    """The format (one of :data:`FORMATS`) that :func:`write_sequence` would
    write to ``path``; :class:`MeshError` for an unknown suffix or a missing
    folder.  Call it before long work."""
    path = Path(path)
    suf = path.suffix.lower()
    if suf not in SUFFIXES:
        raise MeshError(f"{path}: unknown output format {suf or '(no suffix)'!r}; "
                        f"use one of {', '.join(SUFFIXES)}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MeshError(f"{path}: folder {folder} does not exist")
    return suf[1:]


def write_sequence(path, seq: MeshSequence, **extra) -> list:
    """Write ``seq`` in the format named by the suffix of ``path``; returns the paths written.

    ``.npz`` (``numeric.io.write_npz``; ``extra`` arrays such as ``e2``, ``emax``,
    ``reference`` are stored with it), ``.obj`` (one file per position: ``path``
    for one position, else ``<stem>_000.obj`` ... beside it), ``.gltf`` /
    ``.glb``, ``.fold``, ``.gif``.  ``extra`` is ignored by formats other than npz.
    """
    fmt = check_sequence_path(path)
    path = Path(path)
    if fmt == "npz":
        from ..io import write_npz
        write_npz(path, seq, **extra)
        return [path]
    if fmt == "obj":
        return write_obj_sequence(path, seq)
    if fmt in ("gltf", "glb"):
        return [write_gltf(path, seq)]
    if fmt == "fold":
        return [write_fold(path, seq)]
    return [write_gif(path, seq)]
