"""Adversarial certificate cases; dump to_dict (no timings) of each with the tree in argv[1]."""
import os, sys, json, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; sys.path.insert(0, tree)
import numpy as np
import algebra, numeric
assert algebra.__file__.startswith(tree) and numeric.__file__.startswith(tree), (algebra.__file__, numeric.__file__)
import numeric.catalog as cat
from algebra.certificate import certify_sequence
only = sys.argv[3] if len(sys.argv) > 3 else None

def base_meshes():
    out = []
    for s in range(3):
        for n in (1, 3):
            out.append((f"voss s{s} N{n}", cat.get("voss_net", rows=3, cols=3, seed=s, n_positions=n)))
            out.append((f"tnet s{s} N{n}", cat.get("t_net", rows=3, cols=3, seed=s, n_positions=n)))
            out.append((f"trans s{s} N{n}", cat.get("translational_net", rows=3, cols=3, seed=s, n_positions=n)))
            out.append((f"ff s{s} N{n}", cat.get("flat_foldable_3x3", seed=s, n_positions=n)))
            out.append((f"rigidp s{s} N{n}", cat.get("rigid_planar", rows=3, cols=3, seed=s, mode="single" if n == 1 else "noisy", n_positions=n)))
            out.append((f"rigids s{s} N{n}", cat.get("rigid_skew", rows=3, cols=3, seed=s, mode="single" if n == 1 else "noisy", n_positions=n)))
    # near a node: tiny folds (near the flat state) and near-degenerate Miura
    for fold in (1e-2, 1e-4, 1e-6):
        out.append((f"voss fold {fold:g}", cat.get("voss_net", rows=3, cols=3, seed=1, fold=fold, n_positions=1)))
    for g in (1e-3, np.pi / 2 - 1e-6, 1.0):
        out.append((f"miura gamma {g:g} N1", cat.get("miura_ori", rows=3, cols=3, gamma=g, n_positions=1)))
    for tr in ((0.0, 1e-3), (-1e-4, 1e-4), (0.0, 1e-7)):
        try:
            out.append((f"ff s0 trange {tr}", cat.get("flat_foldable_3x3", seed=0, n_positions=2, t_range=tr)))
        except Exception as e:
            print("skip ff trange", tr, e, file=sys.stderr)
    return out

def variants(name, q):
    P = np.asarray(q.positions, float)
    yield name, P
    yield name + " x1e-6", P * 1e-6
    yield name + " x1e6", P * 1e6
    yield name + " +1e8", P + np.array([1e8, -3e8, 2e8])
    yield name + " x1e-6 +1e3", P * 1e-6 + 1e3
    if P.shape[0] == 1:
        for eps in (1e-3, 1e-6, 1e-9):
            yield name + f" pert{eps:g}", np.asarray(cat.perturb(q, eps, vertex=5, seed=1).positions, float)
        # rank-deficient: collapse a corner face towards a line
        Q = P.copy(); Q[:, 0] = Q[:, 1] + 1e-7 * (Q[:, 0] - Q[:, 1]); yield name + " collapsed", Q
        for d in (1e-4, 1e-8):
            Q = P.copy(); a, b = Q[0, 5], Q[0, 4]; r = np.linalg.norm(Q[0, 1] - a)
            u = (b - a) / np.linalg.norm(b - a); w = np.cross(u, Q[0, 6] - a); w /= np.linalg.norm(w)
            Q[0, 1] = a + r * u + d * r * w; yield name + f" degenerate angle {d:g}", Q

res = {}
for name, q in base_meshes():
    for vname, P in variants(name, q):
        if only and only not in vname:
            continue
        for tol in (1e-8, 1e-4):
            key = f"{vname} tol {tol:g}"
            c0 = time.process_time()
            try:
                c = certify_sequence(P, q.faces, q.grid_shape, tol=tol)
                d = c.to_dict(); d.pop("timings", None)
            except Exception as e:
                d = {"error": f"{type(e).__name__}: {e}"}
            res[key] = json.loads(json.dumps(d, default=str))
            print(key, d.get("verdict"), d.get("proof"), d.get("error", ""), f"{time.process_time()-c0:.2f}s", file=sys.stderr)
json.dump(res, open(sys.argv[2], "w"), indent=0, sort_keys=True)
print("cases", len(res))
