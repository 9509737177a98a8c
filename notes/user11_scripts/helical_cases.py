"""user11 item 2: class_fit on near-helical and other meshes; run in a tree: python helical_cases.py OUT.json.
Records choice / distances / verdict / N; for the chosen helical net: face-distance isometry of the positions
(own check) and the velocities against central finite differences of the family (own check)."""
import json, sys, time
import numpy as np
from numeric import QuadMesh
from numeric.catalog import perturb, t_net, voss_net, miura_ori, translational_net
from numeric.mesh import grid_faces
from numeric.helical_refine import helical_positions
from qmm.pipelines.class_refine import class_fit

def fd6(X, F):
    P = X[F]
    return np.stack([np.linalg.norm(P[:, a] - P[:, b], axis=1)
                     for a, b in ((0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3))], axis=1)

def lattice(p, shape, noise, seed, scale=1.0, shift=0.0):
    V = helical_positions(*p, shape)
    R = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    V = V @ R.T
    m = QuadMesh(V, grid_faces(*shape), shape)
    if noise:
        m = perturb(m, noise, seed=seed)
    return QuadMesh(np.asarray(m.V) * scale + shift, m.F, shape)

cases = []
P = [(1.0, 0.35, 0.12, 0.08, 0.3, 0.1, 0.0), (2.0, 0.2, -0.25, 0.5, 0.1, 0.0, 1.0),
     (1.0, 0.6, 0.05, 0.02, 0.4, 0.3, 0.0), (0.5, -0.3, 0.4, 0.2, -0.15, 1.0, 0.0)]
for pi, p in enumerate(P):
    for shape in ((4, 5), (6, 6), (7, 9)):
        for noise in (0.0, 1e-6, 1e-3, 1e-2):
            cases.append((f"hel{pi}_{shape[0]}x{shape[1]}_n{noise:g}", lattice(p, shape, noise, 10 + pi)))
for sc, sh in ((1e-6, 0.0), (1e6, 0.0), (1.0, 1e8)):
    cases.append((f"hel0_6x6_n1e-3_s{sc:g}_t{sh:g}", lattice(P[0], (6, 6), 1e-3, 10, sc, sh)))
# other inputs (choice must not change)
def first(seq):
    return QuadMesh(seq.positions[0], seq.faces, seq.grid_shape)
for seed in (3, 4):
    cases.append((f"tnet6x7_s{seed}_p1e-3", perturb(first(t_net(6, 7, seed=seed, n_positions=1)), 1e-3, seed=seed)))
    cases.append((f"voss5x6_s{seed}_p1e-3", perturb(first(voss_net(5, 6, seed=seed, n_positions=1)), 1e-3, seed=seed)))
cases.append(("miura5x5_p1e-2", perturb(first(miura_ori(5, 5, n_positions=1)), 1e-2, seed=1)))
cases.append(("trans5x6_p1e-2", perturb(first(translational_net(5, 6, seed=2, n_positions=1)), 1e-2, seed=2)))

only = sys.argv[2].split(",") if len(sys.argv) > 2 else None
out = {}
for name, mesh in cases:
    if only and name not in only:
        continue
    t = time.process_time()
    try:
        run = class_fit(mesh, n_positions=6)
    except Exception as e:
        out[name] = dict(error=f"{type(e).__name__}: {e}"); print(name, out[name]); continue
    sol = run.solver
    rec = dict(chosen=sol.chosen.name if sol.chosen else None,
               cands={c.name: (c.distance, c.note[:60]) for c in sol.candidates},
               verdict=run.pipeline.verdict if run.pipeline else None,
               N=run.pipeline.sequence.n_positions if run.pipeline else None, cpu=time.process_time() - t)
    if sol.chosen and sol.chosen.name == "helical":
        fit = sol.chosen.fit
        seq = run.pipeline.sequence
        d0 = fd6(seq.positions[0], seq.faces)
        rec["iso"] = float(max(np.abs(fd6(X, seq.faces) - d0).max() for X in seq.positions) / np.abs(d0).max())
        ts = np.asarray(seq.meta["parameter_values"])
        h = 1e-6
        Xp, _ = fit._positions(ts + h); Xm, _ = fit._positions(ts - h)
        _, D = fit._positions(ts)
        fd = (Xp - Xm) / (2 * h)
        rec["vel_err"] = float(np.abs(fd - D).max() / max(np.abs(D).max(), 1e-300))
        rec["pos_vs_seq"] = float(np.abs(fit._positions(ts)[0] - seq.positions).max())
        rec["t_end"] = float(ts[-1])
    out[name] = rec
    print(name, json.dumps(rec, default=str)[:400], flush=True)
json.dump(out, open(sys.argv[1], "w"), indent=1, default=str)
