"""python abmod.py TREE BASE R: the closure start to the first candidate, this tree's numeric.closure against
BASE's closure.py loaded as a second module in the same process, alternating (least / median CPU ms)."""
import os, sys, time, importlib.util
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree, base, R = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric, numeric.closure as nc
spec = importlib.util.spec_from_file_location("numeric._closure_base", base + "/numeric/closure.py")
bc = importlib.util.module_from_spec(spec); sys.modules["numeric._closure_base"] = bc; spec.loader.exec_module(bc)
import flex_table1 as ft
from numeric.starts import random_skew_grid
ins = {r: ft.starts()[r][1][0].V for r in ("17a", "22")}
F = ft.starts()["17a"][1][0].F
for s in (3, 11):
    ins[f"skew{s}"] = random_skew_grid(3, 3, seed=s).V
res = {}
for r in range(R):
    for name, V in ins.items():
        for mod in ((bc, nc) if r % 2 == 0 else (nc, bc)):
            _common.cold_caches()
            c = time.process_time()
            first = next(mod.flexible_candidates(V, F, (4, 4), mod.ClosureOptions()))
            res.setdefault((name, mod is nc), []).append(time.process_time() - c)
            res.setdefault((name, mod is nc, "h"), first.positions.tobytes())
for name in ins:
    a, b = sorted(res[(name, False)]), sorted(res[(name, True)])
    same = res[(name, False, "h")] == res[(name, True, "h")]
    print(f"{name}: base {a[0]*1e3:.1f}/{a[len(a)//2]*1e3:.1f}  new {b[0]*1e3:.1f}/{b[len(b)//2]*1e3:.1f}  same mesh {same}")
