"""Atomic file writing for the exporters (a writer never leaves a partial file).

Thin wrappers over ``numeric.io.atomic_write`` (temporary file in the target
folder, renamed into place, mode as for any new file under the umask).
"""
from __future__ import annotations

from pathlib import Path

from ..errors import MeshError
from ..io import atomic_write

__all__ = ["atomic_write_bytes", "atomic_write_with", "check_out_folder"]


def check_out_folder(path) -> Path:
    """``path`` as a Path whose folder exists (else :class:`MeshError`)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MeshError(f"{path}: folder {folder} does not exist")
    return path


def atomic_write_with(path, writer) -> None:
    """Call ``writer(tmp)`` on a temporary file beside ``path``, then rename it into place."""
    atomic_write(check_out_folder(path), writer)


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    def writer(tmp):
        with open(tmp, "wb") as fh:
            fh.write(data)
    atomic_write_with(path, writer)
