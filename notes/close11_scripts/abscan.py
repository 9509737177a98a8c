import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; R = int(sys.argv[2])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numeric.closure as nc
import flex_table1 as ft, table1 as t1
S = ft.starts()
jobs = {"flex17a": lambda: ft.run_row(*S["17a"]), "flex22": lambda: ft.run_row(*S["22"]),
        "t1_17a": lambda: t1.interpolate(*t1._start_17a(), n_positions=4, tol=t1.PAPER["17a"][4])}
res = {(j, f): [] for j in jobs for f in (False, True)}
for r in range(R):
    for j, f in jobs.items():
        for flag in ((False, True) if r % 2 == 0 else (True, False)):
            nc._SCAN_AHEAD = flag
            _common.cold_caches()
            c = time.process_time(); f(); res[(j, flag)].append(time.process_time() - c)
for j in jobs:
    a, b = sorted(res[(j, False)]), sorted(res[(j, True)])
    print(f"{j}: old least/median {a[0]*1e3:.1f}/{a[len(a)//2]*1e3:.1f}  new {b[0]*1e3:.1f}/{b[len(b)//2]*1e3:.1f}")
