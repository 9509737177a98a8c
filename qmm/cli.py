"""Entry point ``qmm``: sub-command dispatch and the exit-code contract.

Every sub-command lives in ``qmm/commands/<name>.py`` with two functions,
``add_parser(subparsers)`` and ``run(args) -> int``.  Bad input from any
library (``numeric.MeshError``, ``algebra.AlgebraInputError``, ...) and
unreadable files become one line ``qmm: error: ...`` on stderr and exit code 2.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

# Small dense LAPACK calls (the solver's block factorisations) run up to 25x slower with two OpenBLAS
# threads when another process holds a core; one thread is never slower here.  Users can override it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

COMMANDS = ["demo", "certify", "flex", "refine", "design", "export", "catalog", "proofs"]

EXIT_OK = 0
EXIT_SOLVER_FAILED = 1
EXIT_BAD_INPUT = 2


class CommandError(Exception):
    """Raised by a command for bad input it detects itself (exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, like every other bad input
        self.exit(EXIT_BAD_INPUT, f"qmm: error: {message}\n")


def _bad_input_types():
    types = [CommandError, OSError]
    for mod, name in (("numeric.errors", "MeshError"), ("algebra.errors", "AlgebraInputError"),
                      ("proofs.errors", "ProofInputError")):
        try:
            types.append(getattr(importlib.import_module(mod), name))
        except (ImportError, AttributeError):
            pass
    return tuple(types)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    p = _Parser(prog="qmm", description="Quad mesh mechanisms: flex, refine, certify, prove.")
    p.add_argument("--version", action="version", version=f"qmm {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"qmm.commands.{name}")
        except ImportError:
            continue
        mod.add_parser(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    bad = _bad_input_types()
    try:
        return int(args.run(args) or 0)
    except BrokenPipeError:          # output piped into e.g. `head`: not an error of the input
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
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
