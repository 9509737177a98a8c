import os, sys, pickle
sys.path.insert(0, "/work/wt/user10")
import numpy as np
exec(open("/tmp/user10/thrsearch.py").read().split("def rel(")[0].split("rec = []")[0])
import numeric.catalog as cat
def mesh(kind, p):
    if kind == "voss":
        q = cat.get("voss_net", rows=3, cols=3, seed=2, fold=p, n_positions=1)
    elif kind == "ffpert":
        q0 = cat.get("flat_foldable_3x3", seed=1, n_positions=1); q = cat.perturb(q0, p, vertex=6, seed=3)
    else:
        q = cat.get("t_net", rows=3, cols=3, seed=4, theta=p, n_positions=1)
    return np.asarray(q.positions, float), np.asarray(q.faces), q.grid_shape
found = pickle.load(open("/tmp/user10/bisect_found.pkl", "rb"))
cases = []
for kind, p in found:
    for dp in (0.0, np.spacing(p), -np.spacing(p), 1e-13, -1e-13, 1e-11):
        P, F, gs = mesh(kind, float(p) + dp)
        for sc, off in ((1.0, 0.0), (1e-6, 0.0), (1e6, 0.0), (1.0, 1e8)):
            cases.append((f"{kind} p={float(p)!r}{dp:+.1e} x{sc:g} +{off:g}", P * sc + off, F, gs))
pickle.dump(cases, open("/tmp/user10/thr_cases.pkl", "wb")); print(len(cases))
