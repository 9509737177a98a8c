"""`qmm refine`: the coarse-to-fine pipeline of 4.2 (subdivide, restore isometry).

Refines (numeric.refine), then polishes with the shape free, certifies at the
certifier's default tol and adds positions while Theorem 3.2 needs more
(qmm.pipelines.flexion.certified_refinement).  Writes OUT.npz and
OUT.certificate.json (atomically) when every round reaches E_max below --tol
with a non-trivial, non-degenerate sequence, whatever the verdict (which the
summary states; exit 0); otherwise exit 1 with the achieved figures and
nothing written.  An input that is not isometric to
--tol is refined all the same, with a warning giving its starting E_max.
Rounds that would not fit in memory are refused with the estimate (exit 2).
``--shape-first`` refines M_0 alone and flexes it held; ``--in-class`` refines in a flexible class
(qmm.pipelines.class_refine; ``--voss`` is kept as an alias of ``--in-class voss``); both exit 1
with nothing written when the refined mesh does not flex / no class fits.
"""
from __future__ import annotations

import sys

from ..exit_codes import EXIT_OK, EXIT_SOLVER_FAILED
from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser(
        "refine", help="refine a flexion by Catmull-Clark subdivision plus optimisation (paper 4.2)",
        description="Subdivide every position of a sequence of mutually isometric meshes "
                    "(Catmull-Clark) and re-optimise all positions jointly for isometry and "
                    "infinitesimal flexibility (paper 4.2), --rounds times; polish and certify "
                    "the result; write it and OUT.certificate.json when E_max < --tol.")
    p.add_argument("input", metavar="INPUT", help=".npz, .fold, .gltf/.glb or a folder of .obj files (N >= 2 positions)")
    p.add_argument("--rounds", "-r", type=int, default=1, metavar="R",
                   help="rounds of subdivision plus optimisation (default 1)")
    p.add_argument("--out", "-o", required=True, metavar="OUT.npz",
                   help="output file; the certificate goes to OUT.certificate.json beside it")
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
    p.add_argument("--rigid-stop", action="store_true",
                   help="end a round after its positions stage where every position is proved first-order "
                        "rigid (numeric.refine, rigid_stop): the joint stage's flex goal is then reported "
                        "NOT reached; off by default (the paper's stopping rule)")
    p.add_argument("--no-collisions", action="store_true",
                   help="skip the collision check of the certified sequence (algebra.collisions; on by default)")
    p.add_argument("--no-certify", action="store_true",
                   help="skip the polish (shape free) and the certificate; by default the refined "
                        "sequence is polished to machine precision and certified at the certifier's "
                        "default tol, adding positions where Theorem 3.2 needs more (irregular meshes: "
                        "the infinitesimal count instead, Prop. 2.2 covers regular meshes only); the "
                        "certificate goes to OUT.certificate.json")
    p.add_argument("--shape-first", action="store_true",
                   help="refine the first position (M_0) alone and flex the refined mesh with it held "
                        "(continuation in a handle distance), instead of refining every position and "
                        "re-optimising; exact where subdivision keeps the mesh in a flexible class "
                        "(translational nets, T-nets); exit 1 when the refined mesh does not flex")
    p.add_argument("--in-class", nargs="?", const="translational,voss,tnet,helical,skew_vhedron", default=None, metavar="CLASSES",
                   help="refine M_0 in a flexible class instead: the nearest mesh of each class "
                        "(comma-separated among translational, voss, tnet (axial T-nets), helical (skew-faced "
                        "helical lattices on a cylinder), skew_vhedron (skew-faced V-hedra reached from the "
                        "nearest Voss net); default all five; also the designed types' nets "
                        "isogonal, orthodiagonal, linear_conjugate, equimodular) to the Catmull-Clark "
                        "refinement of M_0, the nearest one's exact flexion certified with it held; the "
                        "summary gives its distance to the refinement; the other positions of the input are "
                        "tried in turn when no class fits the reference's; exit 1 when none fits")
    p.add_argument("--voss", action="store_true",
                   help="the same as --in-class voss (kept for existing scripts): per round the discrete Voss "
                        "net closest to the Catmull-Clark refinement (numeric.voss_refine), its exact flexion "
                        "certified")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from numeric import MeshError
    from numeric.export import read_any
    from ..grid_input import with_grid
    from numeric.io import write_text
    from numeric.refine import REFINE_ITERATIONS, REFINE_TOL
    from ..pipelines.class_refine import ALL_CLASSES as CLASSES
    from ..pipelines.flexion import certified_refinement
    from ..pipelines.options import PipelineOptions
    from ..html_report import write_pipeline_report
    from ..pipelines.output import checked_outputs, pipeline_json

    routes = [name for name, on in (("--shape-first", args.shape_first), ("--voss", args.voss),
                                    ("--in-class", args.in_class is not None)) if on]
    if len(routes) > 1:
        raise MeshError(f"{' and '.join(routes)} are different refinement routes: give one"
                        + (" (--voss is --in-class voss)" if args.voss and args.in_class is not None else ""))
    if args.rigid_stop and routes:
        raise MeshError(f"--rigid-stop applies to the default LM route, not to {routes[0]}")
    if args.voss:
        args.in_class = "voss"
    tol = REFINE_TOL if args.tol is None else args.tol
    if not (tol > 0):
        raise MeshError(f"--tol must be positive, got {tol}")
    if args.rounds < 1:
        raise MeshError(f"--rounds must be at least 1, got {args.rounds}")
    if args.in_class is not None:
        bad = [c for c in args.in_class.split(",") if c not in CLASSES]
        if bad or not args.in_class:
            raise MeshError(f"--in-class takes classes among {', '.join(CLASSES)}, got {args.in_class!r}")
    iterations = REFINE_ITERATIONS if args.iterations is None else args.iterations
    if iterations < 1:
        raise MeshError(f"--iterations must be at least 1, got {iterations}")
    from numeric.export import write_sequence
    cpath, hpath = checked_outputs(args.out, [args.input])   # before any work
    seq, grid_note = with_grid(read_any([args.input]))
    if grid_note and not args.quiet:
        print(f"qmm refine: note: {grid_note}", file=sys.stderr)
    progress = Progress("refine", quiet=args.quiet)
    progress.say(f"refine {seq.n_positions} positions of {seq.n_vertices} vertices, "
                 f"{args.rounds} round(s)")
    opts = PipelineOptions(certify=not args.no_certify, polish=not args.no_certify, collisions=not args.no_collisions)
    if args.in_class is not None:
        return _in_class(args, seq, opts, progress, cpath, hpath)
    if args.shape_first:
        return _shape_first(args, seq, opts, progress, cpath, hpath)
    run_ = certified_refinement(seq, args.rounds, opts, progress=progress, reference=args.reference,
                                planar=args.planar, tol=tol, iterations=iterations,
                                rigid_stop=args.rigid_stop)
    res = run_.solver
    for w in res.warnings:
        print(f"qmm refine: warning: {w}", file=sys.stderr)
    for r in res.rounds:
        progress.say(r.summary())
        if r.stopped:
            print(f"qmm refine: note: round {r.level} stopped: {r.stopped}", file=sys.stderr)
    line = (f"qmm refine: {len(res.rounds)} round(s), {res.positions.shape[1]} vertices, "
            f"{res.iterations} iterations, E_max {res.metrics.emax:.2e} "
            f"(input {res.start_metrics.emax:.2e}), {res.time:.2f} s")
    if not run_.success:
        print(f"{line}: FAILED ({res.reason}); nothing written", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    pr = run_.pipeline
    write_sequence(args.out, pr.sequence, emax=pr.e_max, reference=pr.reference,
                   start_emax=res.start_metrics.emax, verdict=pr.verdict)
    write_text(cpath, pipeline_json(pr, {"command": "refine", "rounds": args.rounds, "input": str(args.input)}))
    written = write_pipeline_report(hpath, pr, f"qmm refine: {args.input}", run_)
    print(f"{line}: {pr.summary()} -> {args.out}, {cpath.name}{written}")
    for n in pr.notes:
        print(f"qmm refine: note: {n}")
    return EXIT_OK


def _shape_first(args, seq, opts, progress, cpath, hpath) -> int:
    """``--shape-first``: qmm.pipelines.flexion.shape_first_refinement, written like the default path."""
    from ..pipelines.flexion import shape_first_refinement
    run_ = shape_first_refinement(seq, args.rounds, opts, reference=args.reference, progress=progress)
    res = run_.solver
    head = f"qmm refine: shape first, M_0 refined {args.rounds}x"
    if not run_.success:
        print(f"{head}: the refined mesh does not flex ({res.reason}); nothing written", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    return _write_route(args, run_, cpath, hpath, "--shape-first", {"shape_first": True},
                        f"{head} to {run_.pipeline.sequence.n_vertices} vertices, flexed with it held "
                        f"({res.iterations} iterations, {res.time:.2f} s)")


def _in_class(args, seq, opts, progress, cpath, hpath) -> int:
    """``--in-class`` (and its alias ``--voss``): qmm.pipelines.class_refine.class_refinement_any_position,
    written like the default path."""
    from ..pipelines.class_refine import class_refinement_any_position, faces_label
    run_ = class_refinement_any_position(seq, args.rounds, opts, classes=tuple(args.in_class.split(",")),
                                         reference=args.reference, progress=progress)
    res = run_.solver
    head = f"qmm refine: in a flexible class, M_0 refined {args.rounds}x"
    if not run_.success:
        print(f"{head}: {res.summary()}; nothing written", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    return _write_route(args, run_, cpath, hpath, "--in-class",
                        {"in_class": res.chosen.name, "candidates": [c.to_dict() for c in res.candidates]},
                        f"{head} to {run_.pipeline.sequence.n_vertices} vertices: {res.chosen.name} net "
                        f"({faces_label(res.chosen)} faces) at distance {res.chosen.distance:.1e} of the bbox diagonal from the Catmull-Clark "
                        f"refinement")


def _write_route(args, run_, cpath, hpath, flag: str, extra: dict, line: str) -> int:
    """Write a refinement route's certified sequence, its JSON certificate (``extra`` added) and its
    HTML report, and print ``line``, the summary and the notes."""
    from numeric.export import write_sequence
    from numeric.io import write_text
    from ..html_report import write_pipeline_report
    from ..pipelines.output import pipeline_json
    pr = run_.pipeline
    write_sequence(args.out, pr.sequence, emax=pr.e_max, reference=pr.reference, verdict=pr.verdict)
    write_text(cpath, pipeline_json(pr, {"command": "refine", "rounds": args.rounds, "input": str(args.input),
                                         **extra}))
    written = write_pipeline_report(hpath, pr, f"qmm refine {flag}: {args.input}", run_)
    print(f"{line}: {pr.summary()} -> {args.out}, {cpath.name}{written}")
    for n in tuple(run_.notes) + tuple(pr.notes):
        print(f"qmm refine: note: {n}")
    return EXIT_OK
