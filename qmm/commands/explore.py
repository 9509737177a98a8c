"""`qmm explore SPEC.json --out DIR [--scheduler ADDRESS] [--workers K]`: a Dask sweep of
design-and-certify tasks (issue 14 item 6; :mod:`qmm.explore`).  Resumable; progress on stderr.
Exit 0 when the sweep ran (failed tasks are recorded in the catalogue), 2 for bad input."""
from __future__ import annotations

import json
from pathlib import Path

from ..exit_codes import EXIT_OK
from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser("explore", help="sweep design-and-certify tasks on Dask",
                              description="Run types x seeds of `qmm design 3x3`, or a grid of Combescure factors, "
                                          "with certification on Dask and write DIR/catalogue.jsonl (resumable).")
    p.add_argument("spec", metavar="SPEC.json",
                   help='{"types": [...], "seeds": [...] or {"start": 0, "count": K}, "positions": N}, or '
                        '{"combescure": {"input": "mesh.npz", "row": [factors], "col": [factors]}}')
    p.add_argument("--out", "-o", required=True, metavar="DIR", help="catalogue folder (created)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing dask.distributed scheduler")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--format", choices=["jsonl", "parquet"], default="jsonl",
                   help="catalogue format: JSON lines (default; always written, resumable) or also "
                        "DIR/catalogue.parquet at the end (needs pyarrow: the 'parquet' extra)")
    p.add_argument("--quiet", "-q", action="store_true")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from ..errors import CommandError
    from ..explore import parse_spec, run_sweep
    try:
        data = json.loads(Path(args.spec).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CommandError(f"{args.spec}: not JSON ({exc.msg}, line {exc.lineno})") from None
    except UnicodeDecodeError:
        raise CommandError(f"{args.spec}: not a JSON text file") from None
    tasks = parse_spec(data)
    if args.format == "parquet":
        try:
            import pyarrow  # noqa: F401  (checked before any work)
        except ImportError:
            raise CommandError("--format parquet needs pyarrow, which is not installed: "
                               "pip install 'quad-mesh-mechanisms[parquet]'") from None
    if args.workers is not None and args.workers < 1:
        raise CommandError("--workers must be at least 1")
    from numeric.io import check_output_path
    out = check_output_path(args.out, [args.spec], kind="folder")
    progress = Progress("explore", quiet=args.quiet)
    progress.say(f"explore: {len(tasks)} tasks on {'scheduler ' + args.scheduler if args.scheduler else 'a local cluster'}")
    c = run_sweep(tasks, out, scheduler=args.scheduler, n_workers=args.workers, progress=progress)
    rate = (c["ok"] + c["failed"]) / c["seconds"] if c["seconds"] else 0.0
    extra = ""
    if args.format == "parquet":
        from ..explore import write_parquet
        extra = f", {write_parquet(out).name}"
    print(f"qmm explore: {c['ok']} ok, {c['failed']} failed, {c['skipped']} skipped (already in the catalogue), "
          f"{c['seconds']:.1f} s ({rate:.2f} tasks/s) -> {out / 'catalogue.jsonl'}{extra}")
    return EXIT_OK
