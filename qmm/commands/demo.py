"""`qmm demo`: the main job on an embedded example.

A known flexible mesh (Miura-ori, 3x3 faces), the handle-driven flexion of
that very mesh (3.5.2, N = 20 positions, the given mesh kept), polished and
certified at the certifier's default tol (qmm.pipelines), and a picture of a
few positions, written to a folder.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..exit_codes import EXIT_OK, EXIT_SOLVER_FAILED
from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser("demo", help="flex and picture a known flexible mesh",
                              description="Compute the flexion of a known flexible 3x3 mesh (the given "
                                          "mesh kept), polish and certify it at the default tol, and "
                                          "write mesh.npz, flexion.npz, flexion_obj/, flexion.png, "
                                          "certificate.json and certificate.md into DIR.")
    p.add_argument("--out", default="qmm-demo", metavar="DIR",
                   help="output folder (default ./qmm-demo)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


#: Positions of the demo's flexion and the relative change of the handle distance each way.
DEMO_POSITIONS = 20
#: The demo's Miura-ori at fold parameter psi = 0.5 (domain (0, pi/3)).
DEMO_FOLD = 0.5
DEMO_RANGE = 0.05


def _known_flexible_mesh():
    """Miura-ori 3x3 from numeric.catalog (the catalogue of known flexible classes), at the fold
    parameter DEMO_FOLD: the default handle's distance then changes by more than DEMO_RANGE both
    ways along the flexion (at psi near 0, the flat end, it has a maximum)."""
    from numeric.catalog import miura_ori
    return miura_ori(3, 3, t_range=(DEMO_FOLD, DEMO_FOLD), n_positions=1, velocities=False).mesh(0)


def run(args) -> int:
    from numeric import MeshSequence, write_npz, write_obj_folder
    from numeric.io import write_text
    from ..pipelines.flexion import FlexRequest, certified_flexion
    from ..pipelines.output import pipeline_json, pipeline_markdown
    from numeric.io import check_output_path
    check_output_path(args.out, kind="folder")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress("demo", quiet=args.quiet)
    mesh = _known_flexible_mesh()
    seq_in = MeshSequence(mesh.V[None], mesh.F, mesh.grid_shape)
    write_npz(out / "mesh.npz", seq_in)
    progress.say(f"Miura-ori 3x3 ({mesh.n_vertices} vertices): handle-driven flexion, {DEMO_POSITIONS} "
                 f"positions, the given mesh kept")
    run_ = certified_flexion(seq_in, FlexRequest("handle", DEMO_POSITIONS, range=DEMO_RANGE), progress=progress)
    res = run_.solver
    line = (f"qmm demo: flexion of {DEMO_POSITIONS} positions, {res.iterations} iterations, "
            f"E_max {res.metrics.emax:.2e} (against position {res.reference}), {res.time:.2f} s")
    if not run_.success:
        print(f"{line}: FAILED ({res.reason})", file=sys.stderr)
        return EXIT_SOLVER_FAILED
    pr = run_.pipeline
    write_npz(out / "flexion.npz", pr.sequence, emax=pr.e_max, reference=pr.reference, verdict=pr.verdict)
    write_obj_folder(out / "flexion_obj", pr.sequence)
    _picture(pr, res.meta["handle"], out / "flexion.png")
    write_text(out / "certificate.json", pipeline_json(pr, {"command": "demo", "mesh": "Miura-ori 3x3"}))
    write_text(out / "certificate.md", pipeline_markdown(pr, "qmm demo certificate"))
    if pr.certificate is not None:
        from ..html_report import write_html_report
        write_html_report(out / "report.html", pr.sequence.positions, pr.sequence.faces, pr.certificate,
                          title="qmm demo: Miura-ori 3x3", cost_history=res.meta.get("cost_histories"))
    print(line)
    print(f"qmm demo: wrote {out}/mesh.npz, flexion.npz, flexion_obj/, flexion.png, certificate.json, certificate.md"
          + (", report.html" if pr.certificate is not None else ""))
    print(f"qmm demo: {pr.summary()}")
    return EXIT_OK


def _picture(pr, handle, path):
    """Four positions side by side, faces shaded by their normal's z component.  The
    reference position is labelled "input" only when it is the input (base kept)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    P, F = pr.sequence.positions, pr.sequence.faces
    i, j = handle
    d = np.linalg.norm(P[:, i] - P[:, j], axis=1)
    ref, last = pr.reference, P.shape[0] - 1
    picks = np.unique([0, ref // 2, ref, last])
    lo, hi = P.reshape(-1, 3).min(0), P.reshape(-1, 3).max(0)
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 1.02
    fig = plt.figure(figsize=(4.2 * len(picks), 3.6))
    cmap = plt.get_cmap("viridis")
    for n, k in enumerate(picks):
        ax = fig.add_subplot(1, len(picks), n + 1, projection="3d")
        Q = P[k][F]
        nrm = np.cross(Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 1])
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        shade = 0.35 + 0.55 * np.abs(nrm @ np.array([0.3, -0.4, 0.87]))
        ax.add_collection3d(Poly3DCollection(Q, facecolors=cmap(shade), edgecolors="k",
                                             linewidths=0.8, alpha=0.95))
        ax.plot(*P[k][[i, j]].T, "r--", lw=1.5)
        ax.scatter(*P[k][[i, j]].T, color="r", s=25, depthshade=False)
        ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
        ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
        ax.set_zlim(mid[2] - half[2], mid[2] + half[2])
        ax.set_box_aspect(tuple(half), zoom=1.05)
        ax.view_init(elev=28, azim=-60)
        ax.set_axis_off()
        tag = ""
        if k == ref:
            tag = f" (moved base, distance {pr.base_distance:.1e})" if pr.base_moved else " (input)"
        ax.set_title(f"position {k}{tag}\nhandle distance {d[k]:.3f}", fontsize=11)
    fig.suptitle(f"Miura-ori 3x3: handle-driven flexion (paper 3.5.2), {P.shape[0]} positions, "
                 f"{pr.verdict}, E_max {pr.e_max:.1e}  (red: handle vertices {i}, {j})", fontsize=12)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.80, wspace=0.02)
    fig.savefig(path, dpi=110)
    plt.close(fig)
