"""``qmm proofs``: run the executable Appendix A/B statements (proofs/).

Prints a table (statement, status, seconds) on stdout; ``--json OUT`` writes
the records, ``--report OUT.md`` a Markdown report with the formulas.  Exit 0
when every statement is established or a documented erratum, 1 otherwise, 2
for bad input (an unknown ``--only`` key).
"""
from __future__ import annotations

import json
import os
import platform

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    p = subparsers.add_parser("proofs", help="reproduce the Appendix A/B statements of the paper",
                              description="Run the executable statements of proofs/ and report their status.")
    p.add_argument("--only", default="", help="comma-separated statement keys (F-shape,A.1,H-degree,N-table,A.4,A.4-2,B,"
                                              "classes,2.2); default: all")
    p.add_argument("--json", metavar="OUT", help="write the records as JSON")
    p.add_argument("--report", metavar="OUT.md", help="write a Markdown report")
    p.add_argument("--reduced", action="store_true", help="smaller instances (as the tests use)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    import proofs
    from proofs.report import markdown_report, status_table

    from numeric.io import check_distinct_outputs, check_output_path, write_text
    from qmm.progress import Progress
    for out, opt in ((args.json, "--json"), (args.report, "--report")):
        if out:
            check_output_path(out, option=opt)
    check_distinct_outputs((args.json, args.report), ("--json", "--report"))
    keys = [k for k in args.only.split(",") if k.strip()] if args.only else None
    proofs.resolve_keys(keys)          # bad keys -> ProofInputError -> exit 2 before any work
    prog = Progress("proofs", every=0.0, quiet=args.quiet)
    records = proofs.run_all(keys, reduced=args.reduced, progress=lambda k, n, key: prog(k, n, key))
    print(status_table(records))
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    if args.json:
        write_text(args.json, json.dumps({"machine": machine, "records": [r.as_dict() for r in records]},
                                         indent=2) + "\n")
    if args.report:
        write_text(args.report, markdown_report(records, machine))
    return 0 if all(proofs.is_success(r.status) for r in records) else 1
