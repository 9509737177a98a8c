"""Fig. 23 (paper 4.3.3): skew-faced mechanisms approximating one bending surface, through the route of
``qmm design explore`` (closeness to a reference surface as an LM energy, then the handle-driven flexion
with the certificate in the loop: held first, every mesh free when the held mesh is rigid).

The bending surface: a discrete surface of revolution (numeric.catalog.t_net, a flexible T-net), inverted
about a far centre (an inversion keeps the cyclic trapezoids planar) and twisted by ``z += TWIST x y /
diag`` (the faces become skew); the reference of the closeness term is that twisted surface itself.  One
row per grid size: the partial-class LM, the flexion solve (its E_max, the distance the base moved), the
certificate (verdict, defect, E_max, planarity of the certified base, its closeness to the reference),
wall and CPU seconds.  Nothing is tuned per row.

``--route class`` (default; notes/skew4.md): paper 4.3.3's closeness to a reference surface met *inside*
a flexible class, every class of qmm.pipelines.class_refine fitted and the nearest one's exact flexion
certified with the fitted mesh held (qmm.pipelines.class_refine.class_fit).  Two bending surfaces:

- ``twisted``: the surface above (an inverted, twisted surface of revolution; not a bending surface of
  any class here): the distance of each class's nearest mesh, the chosen one certified;
- ``cylinder``: a circular cylinder under its isometric bending (rolled onto other radii), the one bending
  surface for which a skew-faced flexible class of every size is known here (numeric.helical_refine): the
  n x n-face mesh samples one sheared developed patch (CYL_PATCH, the same patch for every n, so the meshes
  approximate the same surface and the faces are skew), and the closeness along the flexion is the largest
  vertex distance of position k from the smooth bending of the patch onto the cylinder of the same radius,
  the patch turned in the developed plane by the best angle (after the best rigid alignment), over the bbox
  diagonal (:func:`bending_closeness`).

``--route explore``: the handle route above.  Usage: python benchmarks/fig23.py [--route class|explore]
[SIZES ...] (default 5 20 for class, 5 for explore)
"""
from __future__ import annotations

import os
import sys
import time

import _common  # noqa: I001  (benchmarks/_common.py: the repository on sys.path)

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from numeric import catalog  # noqa: E402
from numeric.design.partial import PartialConstraints  # noqa: E402
from numeric.mesh import MeshSequence  # noqa: E402
from numeric.metrics import planarity  # noqa: E402
from qmm.design_explore import ExploreRequest, explore_design  # noqa: E402

TWIST = 0.08
N_POSITIONS = 8
RANGE = 0.02


def bending_surface(n: int, seed: int = 0):
    """The twisted, inverted n x n T-net (module docstring): (V, F, grid_shape)."""
    s = catalog.t_net(n, n, seed=seed, n_positions=2, velocities=False)
    V = s.positions[0].copy()
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    c = V.mean(0) + np.array([4.0, -3.0, 5.0]) * diag
    d = V - c
    V = c + d * (25.0 * diag ** 2 / np.sum(d * d, axis=1))[:, None]
    V *= diag / float(np.linalg.norm(V.max(0) - V.min(0)))
    V = V - V.mean(0)
    V[:, 2] += TWIST * V[:, 0] * V[:, 1] / diag
    return V, s.faces, s.grid_shape


def row(n: int) -> str:
    V, F, gs = bending_surface(n)
    pl0 = planarity(V, F)[1]
    seq = MeshSequence(V[None], F, gs)
    req = ExploreRequest(PartialConstraints(close=True, reference=(V, F)), n_positions=N_POSITIONS, range=RANGE)
    t0, c0 = time.perf_counter(), time.process_time()
    run = explore_design(seq, req)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sol = run.solver
    emax = sol.metrics.emax if hasattr(sol, "metrics") and sol.metrics is not None else float("nan")
    moved = sol.meta.get("base_change") if hasattr(sol, "meta") else None
    route = "held" if any("held: certified" in x for x in run.notes) else "free"
    if run.pipeline is None:
        reason = " ".join(str(sol.reason).split())[:160]
        return (f"| {n}x{n} | {pl0:.1e} | {route} | {emax:.1e} | {moved if moved is None else f'{moved:.1e}'} | "
                f"solver did not reach its goal: {reason} | - | - | - | - | {wall:.0f} | {cpu:.0f} |")
    pr = run.pipeline
    B = pr.sequence.positions[pr.reference]
    diag = float(np.linalg.norm(V.max(0) - V.min(0)))
    close = float(np.sqrt(np.mean(np.sum((B - V) ** 2, axis=1)))) / diag
    return (f"| {n}x{n} | {pl0:.1e} | {route} | {emax:.1e} | {moved if moved is None else f'{moved:.1e}'} | "
            f"{pr.verdict} | {pr.certificate.flexibility_defect:.1e} | {pr.e_max:.1e} | "
            f"{planarity(B, F)[1]:.1e} | {close:.1e} | {wall:.0f} | {cpu:.0f} |")


#: The cylinder's developed patch: radius, and the patch's two edge vectors (arc length, height) of the
#: whole n x n-face mesh (sheared, so that the faces are skew).
CYL_RADIUS = 1.0
CYL_PATCH = ((2.4, 0.5), (-0.6, 2.2))


def cylinder_patch(n: int):
    """The n x n-face mesh sampling CYL_PATCH on the cylinder of radius CYL_RADIUS: (V, F, grid_shape,
    developed (nV, 2))."""
    from numeric.mesh import grid_faces
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    U, W = np.asarray(CYL_PATCH[0]), np.asarray(CYL_PATCH[1])
    D = (i[..., None] * U + j[..., None] * W).reshape(-1, 2) / n
    t = D[:, 0] / CYL_RADIUS
    V = np.stack([CYL_RADIUS * np.cos(t), CYL_RADIUS * np.sin(t), D[:, 1]], axis=1)
    return V, grid_faces(n + 1, n + 1), (n + 1, n + 1), D


def bending_closeness(seq, fit, D):
    """Largest over positions of the distance of position k from the cylinder's isometric bending onto
    position k's radius: the developed patch D turned by the angle omega that fits best (every turn of the
    patch in the developed plane is an isometric bending of the cylinder too; the lattice's flexion turns
    it, measured: without the turn the distance stays 2.6e-2 for 5x5 and 20x20), rolled onto the cylinder,
    aligned; largest vertex distance over the bbox diagonal."""
    from scipy.optimize import minimize_scalar
    from qmm.pipelines.class_refine import aligned_distance
    worst = 0.0
    for X in seq.positions:
        Z = (X - fit.origin) @ fit.R
        r = float(np.mean(np.hypot(Z[:, 0], Z[:, 1])))

        def dist(w, r=r, X=X):
            c, s_ = np.cos(w), np.sin(w)
            E = D @ np.array([[c, s_], [-s_, c]])
            t = E[:, 0] / r
            return aligned_distance(X, np.stack([r * np.cos(t), r * np.sin(t), E[:, 1]], axis=1))[0]

        grid = np.linspace(-0.5, 0.5, 41)
        w0 = grid[int(np.argmin([dist(w) for w in grid]))]
        res = minimize_scalar(dist, bounds=(w0 - 0.025, w0 + 0.025), method="bounded", options=dict(xatol=1e-10))
        worst = max(worst, float(min(res.fun, dist(w0))))
    return worst


def class_row(n: int, surface: str) -> str:
    from numeric import QuadMesh
    from qmm.pipelines.class_refine import aligned_distance, class_fit, faces_label
    if surface == "cylinder":
        V, F, gs, D = cylinder_patch(n)
    else:
        V, F, gs = bending_surface(n)
        D = None
    t0, c0 = time.perf_counter(), time.process_time()
    run = class_fit(QuadMesh(V, F, gs), n_positions=N_POSITIONS)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    cands = "; ".join(f"{c.name} " + (f"{c.distance:.1e}" if c.distance is not None
                                          else f">= {c.lower_bound:.1e} (not fitted)"
                                          if getattr(c, "lower_bound", None) is not None else "no fit")
                      for c in run.solver.candidates)
    head = f"| {n}x{n} | {surface} | {planarity(V, F)[1]:.1e} | {cands} |"
    if run.pipeline is None:
        return head + f" none fits | - | - | - | - | - | - | {wall:.0f} | {cpu:.0f} |"
    pr, ch = run.pipeline, run.solver.chosen
    B = pr.sequence.positions[pr.reference]
    pl = max(planarity(X, F)[1] for X in pr.sequence.positions)
    faces = faces_label(ch).split()[0]
    bend = f"{bending_closeness(pr.sequence, ch.fit, D):.1e}" if D is not None and ch.name == "helical" else "-"
    held = aligned_distance(B, ch.fit.positions)[0]
    return (head + f" {ch.name} ({faces}, planarity {pl:.1e}) | {ch.distance:.1e} | {pr.verdict} (N = "
            f"{pr.n_positions}) | {pr.defect:.1e} | {pr.e_max:.1e} | {bend} | {held:.0e} | "
            f"{wall:.0f} | {cpu:.0f} |")


def main(argv):
    route = "class"
    if argv[:1] == ["--route"]:
        route, argv = argv[1], argv[2:]
    if route not in ("class", "explore"):
        raise SystemExit(f"fig23: error: --route is class or explore, got {route!r}")
    sizes = [int(a) for a in argv] or ([5, 20] if route == "class" else [5])
    print(_common.header(f"Fig. 23 route {route}"))
    if route == "class":
        print("| faces | bending surface | its planarity | distance of each class's nearest mesh / diag | chosen "
              "(faces) | its distance | verdict at tol 1e-8 | defect (rad) | E_max | closeness to the bending "
              "along the flexion / diag | certified M_0 vs the fitted mesh (aligned) | wall s | CPU s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for surface in ("cylinder", "twisted"):
            for n in sizes:
                print(class_row(n, surface), flush=True)
        return
    print("| faces | planarity of the input | route | solve E_max | base moved | verdict | defect (rad) | "
          "E_max certified | planarity certified | closeness rms / diag | wall s | CPU s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        print(row(n), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
