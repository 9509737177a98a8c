import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
from numeric.starts import random_skew_grid
ins = {r: ft.starts()[r][1][0] for r in ("17a", "22")}
F = ins["17a"].F
Vs = {k: m.V for k, m in ins.items()}
for s in (2, 3, 5, 7, 8, 11):
    Vs[f"skew{s}"] = random_skew_grid(3, 3, seed=s).V
cnt = {}
oi = nc._lockstep_iteration
def it(pool, F):
    cnt["L"] = cnt.get("L", 0) + 1
    cnt["S"] = cnt.get("S", 0) + sum(1 for st in pool if not st.done)
    return oi(pool, F)
nc._lockstep_iteration = it
for thr in [float(x) for x in sys.argv[2].split(",")]:
    nc._PROMISING_ROWS = thr
    tot = 0
    line = []
    for name, V in Vs.items():
        best = 1e9
        for rep in range(3):
            _common.cold_caches(); cnt.clear()
            c = time.process_time()
            first = next(nc.flexible_candidates(V, F, (4, 4), nc.ClosureOptions()))
            best = min(best, time.process_time() - c)
        tot += best
        line.append(f"{name} {best*1e3:.0f} ({cnt['L']}/{cnt['S']})")
    print(f"thr {thr:.0e}: total {tot*1e3:.0f} ms | " + ", ".join(line), flush=True)
