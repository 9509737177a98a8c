"""`qmm refine`: the coarse-to-fine pipeline of 4.2 (subdivide, restore isometry).

Writes OUT.npz (atomically) only when every round reaches E_max below --tol
with a non-trivial, non-degenerate sequence; otherwise exit 1 with the
achieved figures and nothing written.  An input that is not isometric to
--tol is refined all the same, with a warning giving its starting E_max.
Rounds that would not fit in memory are refused with the estimate (exit 2).
"""
from __future__ import annotations

import sys

from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser(
        "refine", help="refine a flexion by Catmull-Clark subdivision plus optimisation (paper 4.2)",
        description="Subdivide every position of a sequence of mutually isometric meshes "
                    "(Catmull-Clark) and re-optimise all positions jointly for isometry and "
                    "infinitesimal flexibility (paper 4.2), --rounds times; write the result "
                    "when E_max < --tol.")
    p.add_argument("input", metavar="INPUT", help=".npz, or a folder of .obj files (N >= 2 positions)")
    p.add_argument("--rounds", "-r", type=int, default=1, metavar="R",
                   help="rounds of subdivision plus optimisation (default 1)")
    p.add_argument("--out", "-o", required=True, metavar="OUT.npz", help="output file")
    p.add_argument("--tol", type=float, default=None,
                   help="largest accepted E_max after each round (default 1e-4, the level of "
                        "Table 1's refined rows)")
    p.add_argument("--planar", action="store_true",
                   help="keep faces planar (face normals as variables, lambda_pl = lambda_n1 = 1; "
                        "Table 1 row 16d)")
    p.add_argument("--reference", type=int, default=0,
                   help="position playing M_0 in the isometry terms (default 0)")
    p.add_argument("--iterations", type=int, default=None,
                   help="joint LM iterations per round (default 10, as in Table 1)")
    p.add_argument("--certify", action="store_true",
                   help="after success, certify the refined sequence: algebra's certificate for "
                        "regular (grid) meshes with tol = 10 x E_max; for irregular meshes the "
                        "isometry metrics and the infinitesimal analysis (Prop. 2.2 covers regular "
                        "meshes only)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from numeric import MeshError, read_sequence, write_npz
    from numeric.refine import REFINE_ITERATIONS, REFINE_TOL, refine_sequence
    from numeric.io import check_output_path
    check_output_path(args.out, [args.input])

    tol = REFINE_TOL if args.tol is None else args.tol
    if not (tol > 0):
        raise MeshError(f"--tol must be positive, got {tol}")
    if args.rounds < 1:
        raise MeshError(f"--rounds must be at least 1, got {args.rounds}")
    iterations = REFINE_ITERATIONS if args.iterations is None else args.iterations
    if iterations < 1:
        raise MeshError(f"--iterations must be at least 1, got {iterations}")
    seq = read_sequence(args.input)
    progress = Progress("refine", quiet=args.quiet)
    progress.say(f"refine {seq.n_positions} positions of {seq.n_vertices} vertices, "
                 f"{args.rounds} round(s)")
    res = refine_sequence(seq, args.rounds, reference=args.reference, planar=args.planar, tol=tol,
                          iterations=iterations, callback=progress)
    for w in res.warnings:
        print(f"qmm refine: warning: {w}", file=sys.stderr)
    for r in res.rounds:
        progress.say(r.summary())
    line = (f"qmm refine: {len(res.rounds)} round(s), {res.positions.shape[1]} vertices, "
            f"{res.positions.shape[0]} positions, {res.iterations} iterations, "
            f"E_2 {res.metrics.e2:.2e}, E_max {res.metrics.emax:.2e} "
            f"(input {res.start_metrics.emax:.2e}), {res.time:.2f} s")
    if not res.success:
        print(f"{line}: FAILED ({res.reason}); nothing written", file=sys.stderr)
        return 1
    write_npz(args.out, res.sequence, e2=res.metrics.e2, emax=res.metrics.emax,
              reference=res.reference, start_emax=res.start_metrics.emax)
    print(f"{line} -> {args.out}")
    if args.certify:
        for text in certification_lines(res.sequence, res.metrics.emax, progress):
            print(f"qmm refine: {text}")
    return 0


def certification_lines(seq, emax: float, progress=None) -> list:
    """What can be certified of a refined sequence (issue 5 item 6), as lines."""
    if seq.grid_shape is not None:
        from algebra import report
        from algebra.certificate import certify_sequence
        # an optimised sequence is only as flexible as it is isometric; its closure-gap defect is E_max
        # amplified by the mesh's angles (10-300x measured), so accept 1e-4 rad or 100 x E_max
        tol = max(1e-4, 100.0 * max(emax, 1e-12))
        cert = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=tol,
                                iso_tol=2.0 * max(emax, 1e-12), velocities=seq.velocities,
                                accelerations=seq.accelerations, progress=progress)
        return [f"certificate (tol {tol:.1e} rad = max(1e-4, 100 x E_max)): {report.summary_line(cert)}"] + \
            [f"  {r}" for r in cert.reasons]
    from numeric.infinitesimal import infinitesimal_flexibility
    from numeric.topology import irregular_vertices
    inf = infinitesimal_flexibility(seq.positions[0], seq.faces)
    irr = irregular_vertices(seq.faces, seq.n_vertices)
    return [f"irregular mesh ({len(irr)} irregular vertices): no algebraic certificate -- Prop. 2.2 "
            f"(flexible iff every 3x3 submesh is) covers regular meshes only",
            f"isometry: E_max {emax:.2e}; position 0 has {inf.n_nontrivial} non-trivial infinitesimal "
            f"flexion(s) (rigidity matrix (13) with volume rows, singular-value gap {inf.gap:.1e})"]
