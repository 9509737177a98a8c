"""python cs.py TREE ROW REPEAT: the closure start to the first candidate, split (unprofiled)."""
import os, sys, time, functools
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree, row, R = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import flex_table1 as ft
import numpy as np
import numeric.closure as nc
M, Mp = ft.starts()[row][1]
acc = {}
def wrap(name):
    f = getattr(nc, name)
    @functools.wraps(f)
    def g(*a, **k):
        c = time.process_time()
        try: return f(*a, **k)
        finally: acc[name] = acc.get(name, 0) + time.process_time() - c
    setattr(nc, name, g)
names = sys.argv[4].split(",") if len(sys.argv) > 4 else ["_bases_of", "_jacobians_of", "_descents_of", "_fill_rows", "_isogonal_measure", "_branch_lengths", "_trace", "given_mesh_flexes", "isogonal_sign_patterns", "_Start", "_stretch_gaps"]
svd = np.linalg.svd
def svdw(*a, **k):
    c = time.process_time()
    try: return svd(*a, **k)
    finally: acc["svd"] = acc.get("svd", 0) + time.process_time() - c
best = 1e9
for rep in range(R + 1):
    _common.cold_caches(); acc.clear()
    if rep == 1:
        for n in names: wrap(n)
        np.linalg.svd = svdw
    c = time.process_time()
    g = nc.flexible_candidates(M.V, M.F, M.grid_shape, nc.ClosureOptions())
    first = next(g)
    cpu = time.process_time() - c
    if rep == 0:
        print("unwrapped:", f"{cpu*1e3:.1f} ms", first.reason)
        best0 = cpu; continue
    if cpu < best: best, ba = cpu, dict(acc)
print(f"wrapped {best*1e3:.1f} ms: " + ", ".join(f"{k} {v*1e3:.1f}" for k, v in ba.items()))
