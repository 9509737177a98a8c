"""The class route of Table 1's class-refined rows: each class fit's CPU and distance, the route's CPU and verdict.

Run:  python3 benchmarks/class_fits.py [--rows 16b,16d,...] [--inputs] [--fits-only] [--tree PATH] [--repeat 3]
      [--markdown] [--voss-jacobian complex|tangent]

Per row (Table 1's 16b, 16d, 17b, 17c, 18b, 18c, 23r: the coarse row of benchmarks/table1.py, refined as
``table1.class_route`` does, qmm.pipelines.class_refine.class_refinement with the paper's N), the CPU seconds
(time.process_time) of the whole class route and of each class fit (translational, voss, tnet, helical,
skew_vhedron), the distance of each fit to CC^r(M_0) over its bbox diagonal, the chosen class, its distance,
N, the verdict at tol 1e-8 and E_max.  ``--inputs`` adds inputs not in Table 1 (catalogue Voss nets, a T-net, a
translational net, perturbed nets).  ``--fits-only`` times the class fits without the certified loop.
``--tree`` imports the project from another checkout (before / after tables: run both, alternately, under the
same load).  Per row the least-CPU of ``--repeat`` runs (the solvers' caches emptied between runs).
"""
from __future__ import annotations

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository on sys.path)

if _common.tree_from_argv():
    _common.use_tree(_common.tree_from_argv())

import time  # noqa: E402

TABLE_ROWS = ("16b", "16d", "17b", "17c", "18b", "18c", "23r")
CLASSES = ("translational", "voss", "tnet", "helical", "skew_vhedron")


def table_rows(wanted):
    """``{row: (seq, rounds, reference, N)}``: the coarse rows of benchmarks/table1.py (its builders) and the
    rounds and N that table1.class_route uses."""
    import table1 as t
    from numeric.catalog import strip_2xn, voss_net  # noqa: F401
    from numeric.flexion import interpolate
    from numeric.starts import cylinder_moebius_grid
    out = {}
    if {"16b"} & wanted:
        r = t._handle_row("16a", strip_2xn(16, seed=0).mesh(0), 6, 0.05)
        out["16b"] = (r.seq, 2, r.reference, t.PAPER_N.get("16b", 6))
    if {"16d"} & wanted:
        r = t._handle_row("16c", strip_2xn(16, seed=0, planar=True).mesh(0), 6, 0.02, t.PLANAR)
        out["16d"] = (r.seq, 1, r.reference, t.PAPER_N.get("16d", 6))
    if {"17b", "17c"} & wanted:
        r = t._interpolation_row("17a", interpolate(*t._start_17a(), n_positions=4, tol=t.PAPER["17a"][4]))
        out["17b"], out["17c"] = (r.seq, 1, r.reference, 4), (r.seq, 2, r.reference, 4)
    if {"18b", "18c"} & wanted:
        r = t._voss_row()
        out["18b"], out["18c"] = (r.seq, 1, r.reference, 4), (r.seq, 2, r.reference, 4)
    if {"23r"} & wanted:
        r = t._handle_row("5/23l", cylinder_moebius_grid(), 5, 0.05)
        out["23r"] = (r.seq, 2, r.reference, t.PAPER_N.get("23r", 5))
    return {k: v for k, v in out.items() if k in wanted}


def other_inputs():
    """Inputs not in Table 1 (seq, rounds, reference, N)."""
    from numeric.catalog import perturb, t_net, translational_net, voss_net
    return {
        "voss_net(3,4,seed=5) r1": (voss_net(3, 4, seed=5, n_positions=4), 1, 0, 4),
        "voss_net(3,4,seed=5) r2": (voss_net(3, 4, seed=5, n_positions=4), 2, 0, 4),
        "t_net(3,4,seed=2) r1": (t_net(3, 4, seed=2, n_positions=4), 1, 0, 4),
        "translational_net(4,4,seed=3) r1": (translational_net(4, 4, seed=3, n_positions=4), 1, 0, 4),
        "voss_net(5,5,seed=2) r1": (voss_net(5, 5, seed=2, n_positions=4), 1, 0, 4),
        "perturb(voss_net(4,4,seed=1), 0.02) r1": (perturb(voss_net(4, 4, seed=1, n_positions=4), 0.02, seed=1), 1, 0, 4),
        "perturb(t_net(4,6,seed=1), 0.02) r1": (perturb(t_net(4, 6, seed=1, n_positions=4), 0.02, seed=4), 1, 0, 4),
    }


def run_route(seq, rounds, ref, n, fits_only):
    """One run: ``(cpu, wall, candidates, chosen, pipeline)``."""
    from qmm.pipelines import class_refine as cr
    from qmm.pipelines.flexion import subdivided_reference
    t0, c0 = time.perf_counter(), time.process_time()
    if fits_only:
        target = subdivided_reference(seq, rounds, ref)
        earlier = {}
        for c in CLASSES:
            earlier[c] = cr._candidate(c, seq, rounds, ref, target, None, earlier)
        cands = tuple(earlier[c] for c in CLASSES)
        fitted = [c for c in cands if c.distance is not None]
        chosen, pipe = (min(fitted, key=lambda c: c.distance) if fitted else None), None
    else:
        run = cr.class_refinement(seq, rounds, reference=ref, n_positions=n)
        cands, chosen, pipe = run.solver.candidates, run.solver.chosen, run.pipeline
    return time.process_time() - c0, time.perf_counter() - t0, cands, chosen, pipe


def main():
    ap = _common.parser(__doc__, repeat=1)
    ap.add_argument("--rows", default=",".join(TABLE_ROWS))
    ap.add_argument("--inputs", action="store_true", help="add inputs not in Table 1")
    ap.add_argument("--fits-only", action="store_true", help="the class fits only (no certified loop)")
    ap.add_argument("--tree", default=None, help="import the project from this checkout")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--voss-jacobian", choices=("complex", "tangent"), default=None,
                    help="numeric.voss_refine.JACOBIAN_METHOD for the Voss fits (default: the tree's own)")
    args = ap.parse_args()
    if args.voss_jacobian:
        import numeric.voss_refine as vr
        if not hasattr(vr, "JACOBIAN_METHOD"):
            ap.error(f"--voss-jacobian: the tree {args.tree or '.'} has no numeric.voss_refine.JACOBIAN_METHOD")
        vr.JACOBIAN_METHOD = args.voss_jacobian
    unknown = sorted(set(r for r in args.rows.split(",") if r) - set(TABLE_ROWS))
    if not any(args.rows.split(",")) and not args.inputs:
        ap.error(f"--rows: no rows given (and no --inputs); choose from {', '.join(TABLE_ROWS)}")
    if unknown:
        ap.error(f"unknown rows {', '.join(unknown)}; choose from {', '.join(TABLE_ROWS)}")
    n_mod = _common.warm_imports()
    rows = table_rows(set(args.rows.split(","))) if args.rows else {}
    if args.inputs:
        rows.update(other_inputs())
    print(_common.header("class_fits" + (" (fits only)" if args.fits_only else ""), repeat=args.repeat,
                         extra=((f"the project imported from {args.tree} (its commit: {_common.commit(args.tree)}; "
                                 "the header's commit is this script's checkout)") if args.tree else
                                "the project of this checkout",
                                f"{n_mod} modules imported before timing")
                         + ((f"Voss Jacobian {args.voss_jacobian}",) if args.voss_jacobian else ())) + "\n")
    head = ["row", "route CPU [s]", "wall [s]", "fits CPU [s]"] + [f"{c} distance (CPU s)" for c in CLASSES] + [
        "chosen", "distance", "N", "verdict", "E_max"]
    lines = []
    for name, (seq, rounds, ref, n) in rows.items():
        best = None
        for _ in range(max(1, args.repeat)):
            _common.cold_caches()
            res = run_route(seq, rounds, ref, n, args.fits_only)
            if best is None or res[0] < best[0]:
                best = res
        cpu, wall, cands, chosen, pipe = best
        by = {c.name: c for c in cands}
        cells = [name, f"{cpu:.2f}", f"{wall:.2f}", f"{sum(c.cpu_seconds for c in cands):.2f}"]
        for c in CLASSES:
            k = by.get(c)
            lb = getattr(k, "lower_bound", None)
            cells.append("-" if k is None else (f">= {lb:.3e} (not fitted)" if lb is not None else "no fit"
                                                if k.distance is None else f"{k.distance:.6e}")
                         + ("" if k is None else f" ({k.cpu_seconds:.2f})"))
        cells += ["-" if chosen is None else chosen.name, "-" if chosen is None else f"{chosen.distance:.6e}",
                  "-" if pipe is None else str(pipe.n_positions), "-" if pipe is None else pipe.verdict,
                  "-" if pipe is None else f"{pipe.e_max:.1e}"]
        lines.append(cells)
        print("  " + " | ".join(cells), file=sys.stderr, flush=True)
    _common.print_rows(head, lines, args.markdown)


if __name__ == "__main__":
    main()
