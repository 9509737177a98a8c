"""`qmm remesh`: the remeshing pipeline of 4.1 (two isometric surfaces to a certified flexion).

The work is qmm.pipelines.remesh.certified_remesh.  This module parses, calls, prints
and sets the exit code:

- 0: the pipeline ran to its certificate; OUT.npz, OUT.certificate.json and
  OUT.report.html are written whatever the verdict (the summary states it);
- 1: a named outcome of 4.1's limitations (remeshing impossible, interpolation not
  converging, far from Phi): one line saying which and why; nothing written;
- 2: bad input, ``qmm: error: ...``; nothing written.
"""
from __future__ import annotations

import sys

from ..exit_codes import EXIT_OK, EXIT_SOLVER_FAILED
from ..progress import Progress


#: --in-class values: qmm.pipelines.remesh.IN_CLASS_MODES (spelled here so that the parser does not
#: import the pipeline; tests/test_remesh_pipeline.py checks that the two agree).
IN_CLASS_CHOICES = ("auto", "never", "revolution", "translational", "voss", "tnet", "helical", "ruled")


def add_parser(subparsers):
    p = subparsers.add_parser(
        "remesh", help="remesh two isometric surfaces into a certified quad mesh mechanism (paper 4.1)",
        description="From a checkerboard-isometric pair PAIR (Phi, Phi'; paper 2.2.1) compute conjugate "
                    "(--planar, 3.2) or orthogonal-conjugate (--skew, 3.3) cross fields, extract quad meshes "
                    "M, M' along them, interpolate and optimise N positions (3.5.3, weights of Table 1, "
                    "closeness to Phi and Phi'), polish and certify them (Theorem 3.2).  Writes OUT.npz, "
                    "OUT.certificate.json and OUT.report.html.")
    p.add_argument("pair", metavar="PAIR", nargs="+",
                   help=".npz with 2 positions, a folder of two .obj files, or two .obj files (Phi then Phi')")
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--planar", action="store_true", help="planar faces (3.2, conjugate cross fields (26))")
    mode.add_argument("--skew", action="store_true", help="skew faces (3.3, constraint (27))")
    p.add_argument("--spacing", type=float, default=None, metavar="H",
                   help="edge length of the extracted mesh in PAIR's units (default: an eighth of the "
                        "bounding box's middle side)")
    p.add_argument("--positions", "-n", type=int, default=20, metavar="N",
                   help="positions of the interpolation (default 20, as the paper; the certificate may add more, and "
                        "the in-class flexion carried on beyond Phi / Phi' adds N - 1)")
    p.add_argument("--out", "-o", required=True, metavar="OUT.npz", help="output file")
    p.add_argument("--max-distance", type=float, default=None, metavar="D",
                   help="largest accepted distance of M_0 from Phi over the bbox diagonal (default 1e-2)")
    p.add_argument("--in-class", choices=IN_CLASS_CHOICES, default="auto",
                   help="step 4, the flexible mesh: auto (default): fit every flexible class (discrete surface of "
                        "revolution, translational net, Voss net, axial T-net (tnet), helical lattice (skew faces), "
                        "ruled helical lattice (planar faces on a cylinder's rulings)) to the interpolation and flex "
                        "it exactly to the net nearest M_n; certify those with both ends within --max-distance of "
                        "Phi and Phi' (and not slid along them), the classes with the faces asked for (--skew: "
                        "skew, --planar: planar) first, nearest first, and keep the first that certifies flexible; "
                        "none near: polish with the shape free; a class name: that class only; never: always the "
                        "shape-free polish")
    p.add_argument("--field", choices=("auto", "pencil", "optimise"), default="auto",
                   help="cross field: auto (default: the per-face pencil, the optimisation of 3.2.2 where a face "
                        "has no solution or, planar, an ill-conditioned one), pencil (never optimise: measured "
                        "0.2 s against 228 s CPU on a 33 x 33 sphere pair), optimise (always)")
    p.add_argument("--no-extension", action="store_true",
                   help="certify the in-class flexion between Phi and Phi' only (default: carried on beyond them "
                        "along the same exact flexion, which fine nets need for a certified stretch)")
    p.add_argument("--no-collisions", action="store_true", help="skip the collision check")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


#: The held base of a remeshing is the mesh it extracted from the surfaces (and fitted in a class), never a
#: mesh the user gave: the summary says "base = the remeshed M_0" (was "base = input"), the JSON "base" the same.
REMESHED_BASE = "the remeshed M_0"


def run(args) -> int:
    from dataclasses import replace
    from numeric.io import write_text
    from numeric.remesh import read_pair
    from numeric.export import write_sequence
    from ..html_report import write_pipeline_report
    from ..pipelines.options import PipelineOptions
    from ..pipelines.output import checked_outputs, pipeline_json
    from ..pipelines.remesh import MAX_DISTANCE, RemeshRequest, certified_remesh

    if len(args.pair) > 2:
        from numeric.errors import MeshError
        raise MeshError(f"PAIR is one .npz / folder or two .obj files, got {len(args.pair)} paths")
    src = args.pair[0] if len(args.pair) == 1 else list(args.pair)
    cpath, hpath = checked_outputs(args.out, list(args.pair))   # before any work (a write probe too)
    req = RemeshRequest(skew=bool(args.skew), spacing=args.spacing, n_positions=args.positions,
                        max_distance=MAX_DISTANCE if args.max_distance is None else args.max_distance,
                        in_class=args.in_class, extend=not args.no_extension,
                        optimise={"auto": "auto", "pencil": "never", "optimise": "always"}[args.field])
    req.check()
    pair = read_pair(src)
    progress = Progress("remesh", quiet=args.quiet)
    kind = "skew" if args.skew else "planar"
    progress.say(f"remesh ({kind}) a pair of {pair.V0.shape[0]} vertices, {args.positions} positions")
    run_ = certified_remesh(pair, req, PipelineOptions(collisions=not args.no_collisions), progress=progress)
    if not run_.success:
        print(f"qmm remesh: {run_.outcome}: {run_.reason}; nothing written", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    pr, m = run_.pipeline, run_.metrics["certified"]
    pr = replace(pr, meta={**pr.meta, "base_label": REMESHED_BASE})
    write_sequence(args.out, pr.sequence, emax=pr.e_max, reference=pr.reference, verdict=pr.verdict)
    write_text(cpath, pipeline_json(pr, {"command": "remesh", "mode": kind, "input": " ".join(args.pair),
                                         "remesh": run_.metrics}))
    written = write_pipeline_report(hpath, pr, f"qmm remesh --{kind}: {' '.join(args.pair)}", run_)
    g = run_.remesh.grid.grid_shape
    c0, c1 = m["closeness_phi"], m["closeness_phi_prime"]
    at = "" if (m["phi_index"], m["phi_prime_index"]) == (0, pr.sequence.n_positions - 1) else \
        f" (positions {m['phi_index']} and {m['phi_prime_index']} of {pr.sequence.n_positions})"
    print(f"qmm remesh: {kind}, {g[0]} x {g[1]} vertices, {run_.metrics['flexible_mesh']}; closeness to Phi max "
          f"{c0['max']:.1e} mean {c0['rms']:.1e}, to Phi' max {c1['max']:.1e}{at}; planarity max "
          f"{m['planarity']['max']:.1e}; {pr.summary()} -> {args.out}, {cpath.name}{written}")
    return EXIT_OK
