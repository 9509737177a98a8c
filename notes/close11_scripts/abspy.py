import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; R = int(sys.argv[2])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree + "/tests"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import closure_reference11 as ref
import flex_table1 as ft
from numeric.starts import random_skew_grid
tot = {}
def spy(name, new, old):
    def g(*a):
        outs = []
        for k in range(R):
            for label, f in ((("new", new), ("old", old)) if k % 2 == 0 else (("old", old), ("new", new))):
                c = time.process_time(); o = f(*a); dt = time.process_time() - c
                tot.setdefault((name, label), []).append(dt)
                outs.append((label, o))
        return [o for l, o in outs if l == "new"][0]
    return g
nc._bases_of = spy("bases", nc._bases_of, ref._bases_of)
nc._descents_of = spy("descents", nc._descents_of, ref._descents_of)
ins = {r: ft.starts()[r][1][0] for r in ("17a", "22")}
for name, M in ins.items():
    tot.clear()
    next(nc.flexible_candidates(M.V, M.F, M.grid_shape, nc.ClosureOptions()))
    # per call the least of its R runs, summed
    for fn in ("bases", "descents"):
        for label in ("old", "new"):
            xs = np.array(tot[(fn, label)]).reshape(-1, R)
            print(name, fn, label, "sum of per-call least %.1f ms" % (xs.min(axis=1).sum() * 1e3), "sum of medians %.1f" % (np.median(xs, axis=1).sum() * 1e3))
