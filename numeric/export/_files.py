"""Atomic file writing for the exporters (a writer never leaves a partial file).

The same rule as ``numeric.io`` (write a temporary file in the target folder,
rename it into place); kept here so the exporters depend only on the public
names of ``numeric.io``.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import MeshError

__all__ = ["atomic_write_bytes", "atomic_write_with", "check_out_folder"]


def check_out_folder(path) -> Path:
    """``path`` as a Path whose folder exists (else :class:`MeshError`)."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MeshError(f"{path}: folder {folder} does not exist")
    return path


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    def writer(tmp):
        with open(tmp, "wb") as fh:
            fh.write(data)
    atomic_write_with(path, writer)


def atomic_write_with(path, writer) -> None:
    """Call ``writer(tmp)`` on a temporary file beside ``path``, then rename it
    into place (mode as for a new file under the umask); nothing is left on failure."""
    path = check_out_folder(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-" + path.name, suffix=path.suffix)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
