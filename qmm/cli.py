"""Entry point ``qmm``: sub-command dispatch and the exit-code contract.

Every sub-command lives in ``qmm/commands/<name>.py`` with two functions,
``add_parser(subparsers)`` and ``run(args) -> int`` (an exit code of
qmm.exit_codes), and is registered in :data:`COMMANDS` by name: a command that
does not import is an error of qmm, never skipped.  Bad input from any
library (``numeric.MeshError``, ``algebra.AlgebraInputError``,
``proofs.ProofInputError``), :class:`qmm.errors.CommandError` and unreadable
files become one line ``qmm: error: ...`` on stderr and exit code 2.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys

# Small dense LAPACK calls (the solver's block factorisations) run up to 25x slower with two OpenBLAS
# threads when another process holds a core; one thread is never slower here.  Users can override it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .commands import catalog, certify, demo, design, explore, export, flex, proofs, refine, remesh  # noqa: E402

#: The sub-commands, registered explicitly (an ImportError in one is a bug to see, not to skip).
COMMANDS = {"demo": demo, "certify": certify, "flex": flex, "refine": refine, "design": design, "explore": explore,
            "export": export, "catalog": catalog,
            "proofs": proofs, "remesh": remesh}

# CommandError lives in qmm.errors: a command raising it needs no import of this dispatcher
from .errors import CommandError  # noqa: E402
from .exit_codes import EXIT_BAD_INPUT, EXIT_OK  # noqa: E402


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other bad input
        self.exit(EXIT_BAD_INPUT, f"qmm: error: {message}\n")


def _bad_input_types():
    """The exceptions that mean bad input (imported here, not at start-up:
    ``qmm --help`` needs no numpy; a missing one is an error of qmm, not skipped)."""
    from algebra.errors import AlgebraInputError
    from numeric.errors import MeshError
    from proofs.errors import ProofInputError
    return (CommandError, OSError, MeshError, AlgebraInputError, ProofInputError)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    p = _Parser(prog="qmm", description="Quad mesh mechanisms: flex, refine, certify, prove.")
    p.add_argument("--version", action="version", version=f"qmm {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for mod in COMMANDS.values():
        mod.add_parser(sub)
    return p


def _stdout_is_an_output(args) -> bool:
    """Whether a path argument names this process's standard output (numeric.io.writes_own_stdout): the
    file written there must not be mixed with the command's printed lines."""
    from numeric.io import writes_own_stdout
    for value in vars(args).values():
        for v in value if isinstance(value, (list, tuple)) else (value,):
            if isinstance(v, (str, os.PathLike)) and writes_own_stdout(v):
                return True
    return False


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    bad = _bad_input_types()
    try:
        if _stdout_is_an_output(args):     # e.g. --json /dev/stdout | jq: the JSON alone on stdout, the
            with contextlib.redirect_stdout(sys.stderr):        # summary lines on stderr
                return int(args.run(args) or EXIT_OK)
        return int(args.run(args) or EXIT_OK)
    except BrokenPipeError:          # output piped into e.g. `head`: not an error of the input
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK
    except bad as exc:
        msg = str(exc) if not isinstance(exc, OSError) else f"{exc.filename or ''}: {exc.strerror or exc}".lstrip(": ")
        msg = " ".join(msg.split())  # one line
        print(f"qmm: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("qmm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
