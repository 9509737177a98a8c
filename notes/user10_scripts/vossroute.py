"""Class routes on inputs not in Table 1; dump the candidates and the choice (tree argv[1], out argv[2])."""
import os, sys, json, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; sys.path.insert(0, tree)
import numpy as np
import numeric, qmm
assert numeric.__file__.startswith(tree) and qmm.__file__.startswith(tree)
from numeric.catalog import perturb, t_net, translational_net, voss_net
from numeric import MeshSequence, QuadMesh
from numeric.helical_refine import helical_positions
from qmm.pipelines import class_refine as cr
only = sys.argv[3].split(",") if len(sys.argv) > 3 else None

def helical(rows, cols, noise, seed):
    base = t_net(rows, cols, seed=0, n_positions=1)
    V = helical_positions(1.0, 0.35, 0.12, 0.08, 0.3, 0.1, 0.0, base.grid_shape)
    q = QuadMesh(V, base.faces, base.grid_shape)
    return perturb(q, noise, seed=seed) if noise else q

def inputs():
    out = {}
    for s, noise in ((1, 1e-3), (2, 1e-2), (3, 5e-2)):
        out[f"perturb(voss_net(6,6,seed={s}),{noise:g}) r1"] = ("route", perturb(voss_net(6, 6, seed=s, n_positions=4), noise, seed=s), 1)
        out[f"perturb(t_net(5,6,seed={s}),{noise:g}) r1"] = ("route", perturb(t_net(5, 6, seed=s, n_positions=4), noise, seed=s + 10), 1)
    out["perturb(translational_net(6,6,seed=4),1e-2) r1"] = ("route", perturb(translational_net(6, 6, seed=4, n_positions=4), 1e-2, seed=4), 1)
    out["perturb(voss_net(3,3,seed=6),2e-2) r2"] = ("route", perturb(voss_net(3, 3, seed=6, n_positions=4), 2e-2, seed=6), 2)
    # class_fit (no subdivision) on meshes above 100 vertices
    out["fit perturb(voss_net(10,10,seed=7),1e-2)"] = ("fit", perturb(voss_net(10, 10, seed=7, n_positions=1), 1e-2, seed=7).mesh(0), 0)
    out["fit perturb(voss_net(12,9,seed=8),5e-2)"] = ("fit", perturb(voss_net(12, 9, seed=8, n_positions=1), 5e-2, seed=8).mesh(0), 0)
    out["fit perturb(t_net(10,11,seed=3),3e-3)"] = ("fit", perturb(t_net(10, 11, seed=3, n_positions=1), 3e-3, seed=3).mesh(0), 0)
    out["fit helical(10,10)+1e-2"] = ("fit", helical(10, 10, 1e-2, 5), 0)
    out["fit helical(12,12)+1e-3"] = ("fit", helical(12, 12, 1e-3, 6), 0)
    return out

def inputs2():
    from numeric.catalog import strip_2xn
    out = {}
    out["strip_2xn(16,seed=1) r1"] = ("route", strip_2xn(16, seed=1, n_positions=4), 1)
    out["strip_2xn(12,seed=2) r2"] = ("route", strip_2xn(12, seed=2, n_positions=4), 2)
    out["strip_2xn(16,seed=3,planar) r1"] = ("route", strip_2xn(16, seed=3, planar=True, n_positions=4), 1)
    out["perturb(strip_2xn(16,seed=4),1e-2) r1"] = ("route", perturb(strip_2xn(16, seed=4, n_positions=4), 1e-2, seed=4), 1)
    out["perturb(strip_2xn(10,seed=5),3e-2) r2"] = ("route", perturb(strip_2xn(10, seed=5, n_positions=4), 3e-2, seed=5), 2)
    out["perturb(voss_net(6,6,seed=4),0.1) r1"] = ("route", perturb(voss_net(6, 6, seed=4, n_positions=4), 0.1, seed=4), 1)
    out["perturb(voss_net(4,8,seed=5),3e-2) r1"] = ("route", perturb(voss_net(4, 8, seed=5, n_positions=4), 3e-2, seed=5), 1)
    out["fit perturb(strip_2xn(50,seed=6),1e-2)"] = ("fit", perturb(strip_2xn(50, seed=6, n_positions=1), 1e-2, seed=6).mesh(0), 0)
    return out

if os.environ.get("SET2"):
    inputs = inputs2
import pickle
if os.environ.get("MAKE"):
    pickle.dump({**inputs(), **inputs2()}, open(os.environ["MAKE"], "wb")); sys.exit(0)
res = {}
for name, (kind, x, rounds) in pickle.load(open(os.environ["INPUTS"], "rb")).items():
    if only and not any(o in name for o in only):
        continue
    c0 = time.process_time()
    try:
        run = cr.class_refinement(x, rounds, n_positions=4) if kind == "route" else cr.class_fit(x, n_positions=4)
        ch = run.solver.chosen
        d = {"chosen": None if ch is None else ch.name, "distance": None if ch is None else repr(ch.distance),
             "verdict": None if run.pipeline is None else run.pipeline.verdict,
             "N": None if run.pipeline is None else getattr(run.pipeline, "n_positions", None),
             "cands": {c.name: [None if c.distance is None else repr(c.distance), c.evaluations, c.note[:80]] for c in run.solver.candidates}}
    except Exception as e:
        d = {"error": f"{type(e).__name__}: {e}"}
    d["cpu"] = time.process_time() - c0
    res[name] = d
    print(name, json.dumps(d), flush=True)
    json.dump(res, open(sys.argv[2], "w"), indent=1)
