"""What every script of benchmarks/ shares: the repository on ``sys.path``, the header line each table
starts with (machine, commit, load, repeats), best-of-R timing and the argparse boilerplate.

A script imports it first (``python benchmarks/x.py`` puts benchmarks/ on the path):

    import _common  # noqa: F401,I001  (the repository on sys.path)
    from numeric import ...

then prints ``_common.header("what this table measures", repeat=args.repeat)`` and times with
``_common.best_of(fn, args.repeat)``.  The benchmarks print tables; nothing here asserts a time
(STYLE: performance is measured by scripts, never by timed assertions).  The load and the CPU time
(``time.process_time``) are given beside wall times because the machine is shared (BRIEF).
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = ROOT / "benchmarks"
for _p in (str(ROOT), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

__all__ = ["ROOT", "HERE", "commit", "load", "machine", "header", "best_of", "parser", "use_tree",
           "warm_imports", "cold_caches"]


def commit(root=ROOT) -> str:
    """The short commit of the checkout ``root``'s HEAD (default: this repository), "unknown" outside a
    git checkout (e.g. a frozen ``git archive`` copy)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True, cwd=root).stdout.strip() or "unknown"
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def load() -> float:
    """The 1-minute load average (nan where the platform has none)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def machine(libraries: bool = False) -> str:
    """``"x86_64, 2 cores, Python 3.11.7"`` (with ``libraries``: numpy and scipy versions too)."""
    text = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    if libraries:
        import numpy
        import scipy
        text += f", numpy {numpy.__version__}, scipy {scipy.__version__}"
    return text


def header(title: str, *, repeat=None, extra=(), libraries: bool = False, date: bool = True) -> str:
    """The first line of a table: ``# title (date, machine, commit, load[, best of R][, extra...])``."""
    parts = ([time.strftime("%Y-%m-%d %H:%M")] if date else []) + [machine(libraries), f"commit {commit()}",
                                                                   f"load {load():.1f}"]
    if repeat is not None:
        parts.append(f"best of {int(repeat)}")
    parts += [str(e) for e in extra if e]
    return f"# {title} ({', '.join(parts)})"


def best_of(fn, repeat: int = 3):
    """``(result, wall, cpu)``: ``fn()`` run ``repeat`` times, the least wall and the least CPU
    seconds (time.process_time) over the runs, and the last run's result."""
    wall, cpu, out = float("inf"), float("inf"), None
    for _ in range(max(1, int(repeat))):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return out, wall, cpu


def parser(doc: str, repeat=None, **kw) -> argparse.ArgumentParser:
    """An ArgumentParser described by the first line of ``doc`` (the script's docstring), with
    ``--repeat R`` (runs per case, the best shown) when ``repeat`` is a default."""
    ap = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0] if doc else None, **kw)
    if repeat is not None:
        ap.add_argument("--repeat", type=positive_int, default=int(repeat),
                        help=f"runs per case, the best shown (default {int(repeat)})")
    return ap


def positive_int(text: str) -> int:
    """``--repeat``'s type: an integer >= 1 (0 or fewer runs would time nothing)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def tree_from_argv(argv=None):
    """The checkout after ``--tree`` in ``argv`` (default sys.argv), or None: read before argparse, so that
    ``use_tree`` can run before ``numeric`` is imported."""
    argv = sys.argv if argv is None else argv
    if "--tree" in argv and argv.index("--tree") + 1 < len(argv):
        return argv[argv.index("--tree") + 1]
    return None


def print_rows(head, lines, markdown: bool) -> None:
    """Print a benchmark's table (flex_table1's plain / Markdown layout) and the load average at the end."""
    from flex_table1 import _table
    _table(head, lines, markdown)
    print(f"\nload average {load():.1f} at the end")


def use_tree(tree) -> Path:
    """Put another checkout ``tree`` (and its benchmarks/) first on ``sys.path``, for before/after tables
    (``--tree``); call it before ``numeric`` or ``algebra`` is imported.  Returns the resolved path.  A
    folder without the project's ``numeric`` and ``algebra`` packages is refused before any work: one
    line ``<script>: error: ...`` on stderr, exit 2 (argparse's convention), nothing imported from it."""
    tree = Path(tree).resolve()
    if not all((tree / pkg / "__init__.py").is_file() for pkg in ("numeric", "algebra")):
        print(f"{Path(sys.argv[0]).name}: error: --tree {tree}: not a checkout of the project "
              f"(no numeric/ and algebra/ packages there)", file=sys.stderr)
        raise SystemExit(2)
    for p in (str(tree / "benchmarks"), str(tree)):
        sys.path.insert(0, p)
    return tree


def warm_imports(packages=("numeric", "algebra", "qmm", "proofs")) -> int:
    """Import every module of ``packages`` once, so that a timed row does not pay for Python's module
    loading (scipy.optimize, python-flint, the catalogue: ~1 s of the first row's CPU otherwise).  The
    paper's times are those of the optimisation, not of a program start; a table that calls this says
    so in its header.  Modules that fail to import (an optional dependency missing) are skipped.
    Returns the number of modules imported."""
    import importlib
    import pkgutil
    n = 0
    for name in packages:
        try:
            pkg = importlib.import_module(name)
        except ImportError:
            continue
        n += 1
        for info in pkgutil.walk_packages(pkg.__path__, prefix=name + "."):
            if info.name.endswith("__main__"):
                continue
            try:
                importlib.import_module(info.name)
                n += 1
            except Exception:           # noqa: BLE001 -- an optional backend; the row will say so
                continue
    return n


def cold_caches(packages=("numeric", "algebra", "qmm")) -> int:
    """Empty the project's in-process caches (the sparse solvers' symbolic analyses, every functools
    cache of ``packages``), so that the second and third run of a best-of-3 pay what the first did
    rather than reusing its analyses.  Returns the number of caches emptied."""
    import functools
    import gc
    n = 0
    try:
        from numeric.sparse.base import AnalysisCache
    except ImportError:
        AnalysisCache = ()
    for obj in gc.get_objects():
        if AnalysisCache and isinstance(obj, AnalysisCache):
            obj._items.clear()
            n += 1
        elif isinstance(obj, functools._lru_cache_wrapper) and \
                str(getattr(obj, "__module__", "")).split(".")[0] in packages:
            obj.cache_clear()
            n += 1
    return n
