"""Bad input a ``qmm`` command detects itself (DESIGN.md section 7).

Apart from qmm.cli so that a command can raise it without importing the
dispatcher that imports the command (no import cycle).
"""
from __future__ import annotations

__all__ = ["CommandError"]


class CommandError(Exception):
    """Raised by a command for bad input it detects itself: one line
    ``qmm: error: ...`` on stderr, exit code qmm.exit_codes.EXIT_BAD_INPUT."""
