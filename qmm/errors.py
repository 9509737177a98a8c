"""The exit-code contract of ``qmm`` (DESIGN.md section 7) and the command's own bad-input error.

Every command's ``run(args)`` returns one of the ``EXIT_*`` codes; bad input
raised as :class:`CommandError` (or a library's input error) becomes one line
``qmm: error: ...`` on stderr and :data:`EXIT_BAD_INPUT` (numeric.MeshError,
algebra.AlgebraInputError, proofs.ProofInputError, OSError; qmm.cli.main).
"""
from __future__ import annotations

__all__ = ["CommandError", "EXIT_OK", "EXIT_NOT_REACHED", "EXIT_BAD_INPUT"]

#: The work ran (for ``certify``, whatever the verdict).
EXIT_OK = 0
#: The work ran and did not reach its goal: a solver missed its goal (nothing
#: is written then) or a statement of ``qmm proofs`` was not established.
EXIT_NOT_REACHED = 1
#: Bad input: one line ``qmm: error: ...`` on stderr, no user file changed.
EXIT_BAD_INPUT = 2


class CommandError(Exception):
    """Raised by a command for bad input it detects itself (exit :data:`EXIT_BAD_INPUT`)."""
