"""LM 10 iterations (eps 0) on the lm_iteration systems; save x, history; or compare two files."""
import sys, os
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if sys.argv[1] == "compare":
    import numpy as np
    a, b = np.load(sys.argv[2]), np.load(sys.argv[3])
    for k in a.files:
        x, y = a[k], b[k]
        same = np.array_equal(x, y)
        d = float(np.max(np.abs(x - y) / np.maximum(np.abs(x), 1e-300))) if x.shape == y.shape else float("nan")
        print(k, "identical" if same else f"DIFFER max rel {d:.2e}")
    sys.exit()
tree, out = sys.argv[1], sys.argv[2]
sys.path.insert(0, "/work/wt/lmk7/benchmarks")
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import numpy as np
import lm_iteration as li
from numeric.lm import LMOptions, levenberg_marquardt
import numeric; print(numeric.__file__)
res = {}
sizes = sys.argv[3].split(",") if len(sys.argv) > 3 else ["16", "49", "169"]
for pb in ("joint", "positions"):
    for N in (4, 20):
        for nv in map(int, sizes):
            prob, _ = li.build(nv, N, pb)
            r = levenberg_marquardt(prob, LMOptions(max_iterations=10, eps1=0.0, eps2=0.0))
            res[f"{pb}_{N}_{nv}_x"] = r.x
            res[f"{pb}_{N}_{nv}_F"] = r.cost_history
np.savez(out, **res)
