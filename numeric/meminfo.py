"""The memory this machine has free: MemAvailable of /proc/meminfo.

Asked by the refinement pipeline before it starts (numeric.memory.check_memory)
and by the sparse solvers' choice of backend (numeric.sparse.linsolve.auto_backend).
"""
from __future__ import annotations

import os
from pathlib import Path

from .errors import MeshError

__all__ = ["available_memory_bytes"]


def available_memory_bytes(meminfo: str = "/proc/meminfo") -> int:
    """MemAvailable of ``meminfo`` in bytes (MemFree if the kernel has no
    MemAvailable; physical memory from ``os.sysconf`` without /proc).
    Raises :class:`MeshError` for a file without either line."""
    try:
        text = Path(meminfo).read_text()
    except OSError:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    fields = {}
    for line in text.splitlines():
        parts = line.replace(":", " ").split()
        if len(parts) >= 2 and parts[1].isdigit():
            scale = 1024 if len(parts) > 2 and parts[2].lower() == "kb" else 1
            fields[parts[0]] = int(parts[1]) * scale
    for key in ("MemAvailable", "MemFree"):
        if key in fields:
            return fields[key]
    raise MeshError(f"{meminfo}: no MemAvailable or MemFree line")
