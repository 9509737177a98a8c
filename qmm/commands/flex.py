"""`qmm flex`: time-discrete flexions of 3.5 (handle-driven, interpolation, extrapolation).

Writes OUT.npz (atomically) only when the solver reports success (E_max below
--tol and a non-trivial, non-degenerate sequence); otherwise exit 1 with the
achieved figures and nothing written.  Bad input: `qmm: error: ...`, exit 2.
"""
from __future__ import annotations

import sys

from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser(
        "flex", help="compute a time-discrete flexion (paper 3.5)",
        description="Compute N mutually isometric positions of a quad mesh (paper 3.5) and write "
                    "them to an .npz file when E_max < --tol.")
    p.add_argument("input", metavar="INPUT", help=".npz, .obj or a folder of .obj files")
    p.add_argument("--method", choices=["handle", "interpolate", "extrapolate"], required=True,
                   help="handle: sweep the distance of a vertex pair (3.5.2); interpolate: between "
                        "the first and last position of INPUT (3.5.3); extrapolate: from the "
                        "2nd order derivatives of the first position (3.5.1)")
    p.add_argument("--positions", "-n", type=int, default=20, metavar="N",
                   help="number of positions N of the output (default 20)")
    p.add_argument("--out", "-o", required=True, metavar="OUT.npz", help="output file")
    p.add_argument("--handle", type=int, nargs=2, metavar=("I", "J"),
                   help="handle vertices (default: two far-apart vertices sharing no face)")
    p.add_argument("--range", type=float, default=None, metavar="R",
                   help="handle: relative change of the handle distance each way (default 0.05); "
                        "extrapolate: last time t_N (mean edge length 1, mean |velocity|^2 = 1; "
                        "default 0.5)")
    p.add_argument("--tol", type=float, default=1e-6, help="largest accepted E_max (default 1e-6)")
    p.add_argument("--iterations", type=int, default=100,
                   help="LM iteration limit per stage (default 100)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    import numpy as np

    from numeric import MeshError, read_sequence, write_npz
    from dataclasses import replace

    from numeric.flexion import FLEXION_OPTIONS, extrapolate, handle_flexion, interpolate
    from numeric.scenarios import flexion_derivatives
    from numeric.io import check_output_path
    check_output_path(args.out, [args.input])

    if args.iterations < 1:
        raise MeshError(f"--iterations must be at least 1, got {args.iterations}")
    if not (args.tol > 0):
        raise MeshError(f"--tol must be positive, got {args.tol}")
    seq = read_sequence(args.input)
    progress = Progress(f"flex {args.method}", quiet=args.quiet)
    options = replace(FLEXION_OPTIONS, max_iterations=args.iterations)
    n = args.positions
    if args.method == "handle":
        if n < 2:
            raise MeshError(f"--positions must be at least 2 for handle, got {n}")
        progress.say(f"handle-driven flexion of {seq.n_vertices} vertices, {n} positions")
        res = handle_flexion(seq.mesh(0), handle=args.handle, n_positions=n,
                             rel_range=0.05 if args.range is None else args.range,
                             options=options, tol=args.tol, callback=progress)
    elif args.method == "interpolate":
        if seq.n_positions < 2:
            raise MeshError(f"{args.input}: interpolate needs two positions (first and last), got 1")
        if n < 2:
            raise MeshError(f"--positions must be at least 2 for interpolate, got {n}")
        progress.say(f"interpolation between positions 0 and {seq.n_positions - 1}, {n} positions")
        res = interpolate(seq.mesh(0), seq.mesh(seq.n_positions - 1), n_positions=n,
                          options=options, tol=args.tol, callback=progress)
    else:
        if n < 2:
            raise MeshError(f"--positions must be at least 2 for extrapolate, got {n}")
        T = 0.5 if args.range is None else args.range
        if not (np.isfinite(T) and T > 0):
            raise MeshError(f"--range must be a positive time for extrapolate, got {T}")
        progress.say("2nd order derivatives of position 0 (3.1)")
        der = flexion_derivatives(seq.mesh(0), order=2, init="first_order", options=options)
        times = T * np.arange(1, n) / (n - 1)
        progress.say(f"extrapolation to {n - 1} times up to t = {T}")
        res = extrapolate(seq.mesh(0), times, der.velocities, der.accelerations,
                          options=options, tol=args.tol, callback=progress)
    line = (f"qmm flex: {args.method}, {res.positions.shape[0]} positions, {res.iterations} iterations, "
            f"E_2 {res.metrics.e2:.2e}, E_max {res.metrics.emax:.2e}, {res.time:.2f} s")
    if not res.success:
        print(f"{line}: FAILED ({res.reason}); nothing written", file=sys.stderr)
        return 1
    write_npz(args.out, res.sequence, e2=res.metrics.e2, emax=res.metrics.emax,
              reference=res.reference)
    print(f"{line} -> {args.out}")
    return 0
