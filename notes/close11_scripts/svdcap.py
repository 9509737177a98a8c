import os, sys, time, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
from numeric.starts import random_skew_grid
caps = []
osvd = np.linalg.svd
def svd(A, full_matrices=True, **k):
    caps.append(np.array(A)); return osvd(A, full_matrices=full_matrices, **k)
np.linalg.svd = svd
ins = {r: ft.starts()[r][1][0].V for r in ("17a", "22")}
F = ft.starts()["17a"][1][0].F
for s in range(12):
    ins[f"skew{s}"] = random_skew_grid(3, 3, seed=s).V
for name, V in ins.items():
    g = nc.flexible_candidates(V, F, (4, 4), nc.ClosureOptions(), general=False)
    for k, c in enumerate(g):
        if k == 1: break
np.linalg.svd = osvd
Js = [J for A in caps for J in (A if A.ndim == 3 else A[None])]
print(len(Js), {J.shape for J in Js})
pickle.dump(Js, open("/tmp/close11/Js.pkl", "wb"))
