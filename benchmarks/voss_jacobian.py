"""CPU per call of the Voss fit's Jacobian (numeric.voss_refine.positions_jacobian) by method, at the grid sizes
of Table 1's Voss fits.

Run:  python3 benchmarks/voss_jacobian.py [--sizes 9x65,21x21,...] [--methods complex,tangent] [--calls 5]
      [--repeat 3] [--tree PATH] [--markdown]

Per grid (vertices m x n: 16b's rounds 5 x 33 and 9 x 65, 23r's 11 x 11 and 21 x 21, 17b/17c/18b/18c's 7 x 7
and 13 x 13) the Voss data measured on a catalogue Voss net of that size (numeric.catalog.voss_net, off the
net by a seeded 1e-3), and per method the least CPU (time.process_time) per call over ``--repeat`` rounds of
``--calls`` calls, the methods alternating within each round; the relative difference of the methods'
Jacobians (largest per column, over the column's largest entry).  ``--tree`` imports another checkout (one
without numeric.voss_refine.JACOBIAN_METHOD times its one method, "default").
"""
from __future__ import annotations

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository on sys.path)

if _common.tree_from_argv():
    _common.use_tree(_common.tree_from_argv())

import time  # noqa: E402

SIZES = ("9x65", "5x33", "21x21", "11x11", "13x13", "7x7")


def voss_data(m, n, seed=0):
    """``(z, cut, (m, n))`` of numeric.voss_refine measured on ``voss_net(m - 1, n - 1)``, moved by 1e-3."""
    import numpy as np
    from numeric import voss_refine as vr
    from numeric.catalog import voss_net
    s = voss_net(m - 1, n - 1, seed=seed, n_positions=3)
    G = s.positions[1].reshape(m, n, 3)
    ar, ac, x, y, L = vr._measured(G, *vr._calibrated_signs())
    z = np.concatenate([ar, ac[1:], x, y] + [np.log(L[k]) for k in vr._LENGTH_KEYS])
    cut = np.cumsum([len(ar), len(ac) - 1, len(x), len(y)] + [len(L[k]) for k in vr._LENGTH_KEYS])[:-1]
    return z + 1e-3 * np.random.default_rng(seed).normal(size=z.size), cut, (m, n)


def main():
    ap = _common.parser(__doc__, repeat=3)
    ap.add_argument("--sizes", default=",".join(SIZES))
    ap.add_argument("--methods", default="complex,tangent")
    ap.add_argument("--calls", type=int, default=5)
    ap.add_argument("--tree", default=None, help="import the project from this checkout")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    try:
        sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",") if s]
    except ValueError:
        ap.error(f"--sizes: m x n vertex grids such as 9x65, got {args.sizes!r}")
    if any(len(s) != 2 or min(s) < 3 for s in sizes):
        ap.error(f"--sizes: m x n vertex grids with m, n >= 3, got {args.sizes!r}")
    import numpy as np
    from numeric import voss_refine as vr
    methods = [m for m in args.methods.split(",") if m]
    if not hasattr(vr, "JACOBIAN_METHODS"):
        methods = ["default"]
    elif set(methods) - set(vr.JACOBIAN_METHODS):
        ap.error(f"--methods: choose from {', '.join(vr.JACOBIAN_METHODS)}")
    n_mod = _common.warm_imports()
    print(_common.header("voss_jacobian", repeat=args.repeat,
                         extra=(f"{args.calls} calls per round, methods alternating",
                                (f"the project imported from {args.tree} (its commit: {_common.commit(args.tree)})"
                                 if args.tree else "the project of this checkout"),
                                f"{n_mod} modules imported before timing")) + "\n")
    head = ["vertices", "parameters"] + [f"{m} CPU ms" for m in methods] + (
        ["ratio"] if len(methods) == 2 else []) + (["column rel. difference"] if len(methods) > 1 else [])
    lines = []
    for m, n in sizes:
        z, cut, gs = voss_data(m, n)

        def call(method):
            return vr.positions_jacobian(z, cut, gs) if method == "default" else \
                vr.positions_jacobian(z, cut, gs, method=method)
        Js = {meth: call(meth) for meth in methods}            # warm, and the Jacobians compared
        best = {meth: float("inf") for meth in methods}
        for _ in range(max(1, args.repeat)):
            for meth in methods:
                c0 = time.process_time()
                for _ in range(max(1, args.calls)):
                    call(meth)
                best[meth] = min(best[meth], (time.process_time() - c0) / max(1, args.calls))
        cells = [f"{m} x {n}", str(z.size)] + [f"{best[meth] * 1e3:.1f}" for meth in methods]
        if len(methods) == 2:
            cells.append(f"{best[methods[0]] / best[methods[1]]:.2f}")
        if len(methods) > 1:
            A, B = (Js[meth].reshape(z.size, -1) for meth in methods[:2])
            cells.append(f"{float((np.abs(A - B).max(axis=1) / np.abs(A).max(axis=1)).max()):.1e}")
        lines.append(cells)
        print("  " + " | ".join(cells), file=sys.stderr, flush=True)
    _common.print_rows(head, lines, args.markdown)


if __name__ == "__main__":
    main()
