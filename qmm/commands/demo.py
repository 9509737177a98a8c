"""`qmm demo`: the main job on an embedded example.

A known flexible mesh (Miura-ori, 3x3 faces), its computed handle-driven flexion
(3.5.2, N = 20 positions), the certificate (once `algebra` has
`certify_sequence`) and a picture of a few positions, written to a folder.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..progress import Progress


def add_parser(subparsers):
    p = subparsers.add_parser("demo", help="flex and picture a known flexible mesh",
                              description="Compute the flexion of a known flexible 3x3 mesh and "
                                          "write mesh, flexion, certificate and picture.")
    p.add_argument("--out", default="qmm-demo", metavar="DIR",
                   help="output folder (default ./qmm-demo)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)
    return p


def _known_flexible_mesh():
    """Miura-ori 3x3 from numeric.catalog (the catalogue of known flexible classes)."""
    from numeric.catalog import miura_ori
    return miura_ori(3, 3).mesh(0)


def _certify(seq, out_dir, emax, cost_history=None):
    """Certify ``seq`` with ``algebra`` and write certificate.json / .md into
    ``out_dir``; returns the one-line summary.  The tolerance (radians of
    flexibility defect accepted) is 1e-4: an optimised flexion is only as
    flexible as it is isometric, and a relative isometry error ``E_max`` shows
    up in the closure gap amplified by the mesh's angles (typically 10-100x);
    the certificate reports the defect itself, so a stricter reader can apply
    their own tolerance."""
    from algebra import report
    from algebra.certificate import certify_sequence
    tol = max(1e-4, 100.0 * float(emax))
    cert = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=tol,
                            velocities=seq.velocities, accelerations=seq.accelerations)
    from numeric.io import write_text
    write_text(Path(out_dir) / "certificate.json", report.to_json(cert))
    write_text(Path(out_dir) / "certificate.md", report.to_markdown(cert, "qmm demo certificate"))
    from ..html_report import write_html_report
    write_html_report(Path(out_dir) / "report.html", seq.positions, seq.faces, cert, title="qmm demo: Miura-ori 3x3",
                      cost_history=cost_history)
    return report.summary_line(cert) + f" [tol {tol:.1e} rad]"


def run(args) -> int:
    from numeric import MeshSequence, write_npz, write_obj_folder
    from numeric.flexion import handle_flexion
    from numeric.io import check_output_path
    check_output_path(args.out, kind="folder")

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress("demo", quiet=args.quiet)
    mesh = _known_flexible_mesh()
    write_npz(out / "mesh.npz", MeshSequence(mesh.V[None], mesh.F, mesh.grid_shape))
    progress.say(f"Miura-ori 3x3 ({mesh.n_vertices} vertices): handle-driven flexion, 20 positions")
    res = handle_flexion(mesh, n_positions=20, rel_range=0.15, callback=progress)
    line = (f"qmm demo: flexion of 20 positions, {res.iterations} iterations, E_2 {res.metrics.e2:.2e}, "
            f"E_max {res.metrics.emax:.2e} (against position {res.reference}, the input), {res.time:.2f} s")
    if not res.success:
        print(f"{line}: FAILED ({res.reason})", file=sys.stderr)
        return 1
    write_npz(out / "flexion.npz", res.sequence, e2=res.metrics.e2, emax=res.metrics.emax)
    write_obj_folder(out / "flexion_obj", res.sequence)
    _picture(res, out / "flexion.png")
    progress.say("certify the flexion (algebra)")
    verdict = _certify(res.sequence, out, res.metrics.emax, res.meta.get("cost_histories"))
    print(line)
    print(f"qmm demo: wrote {out}/mesh.npz, flexion.npz, flexion_obj/, flexion.png, certificate.json, certificate.md, report.html")
    print(f"qmm demo: certificate: {verdict}")
    return 0


def _picture(res, path):
    """Four positions side by side, faces shaded by their normal's z component."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    P, F = res.sequence.positions, res.sequence.faces
    d = res.meta["distances"]
    i, j = res.meta["handle"]
    last = P.shape[0] - 1
    picks = np.unique([0, res.reference // 2, res.reference, last])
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
        tag = " (input)" if k == res.reference else ""
        ax.set_title(f"position {k}{tag}\nhandle distance {d[k]:.3f}", fontsize=11)
    fig.suptitle(f"Miura-ori 3x3: handle-driven flexion (paper 3.5.2), {P.shape[0]} positions, "
                 f"E_max {res.metrics.emax:.1e}  (red: handle vertices {i}, {j})", fontsize=12)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.80, wspace=0.02)
    fig.savefig(path, dpi=110)
    plt.close(fig)
