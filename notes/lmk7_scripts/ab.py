"""LM CPU ms per iteration (10 iterations, eps 0), best of 3, per system; tree = sys.argv[1]."""
import sys, os, time, json
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, "/work/wt/lmk7/benchmarks")
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import lm_iteration as li
from numeric.lm import LMOptions, levenberg_marquardt
out = {}
for pb in ("joint", "positions"):
    for N in (4, 20):
        for nv in (16, 49, 169):
            prob, _ = li.build(nv, N, pb)
            levenberg_marquardt(prob, LMOptions(max_iterations=2))
            opts = LMOptions(max_iterations=10, eps1=0.0, eps2=0.0)
            best = bw = 1e9
            for _ in range(3):
                c, w = time.process_time(), time.perf_counter()
                r = levenberg_marquardt(prob, opts)
                best = min(best, 1e3 * (time.process_time() - c) / r.iterations)
                bw = min(bw, 1e3 * (time.perf_counter() - w) / r.iterations)
            out[f"{pb}/{N}/{nv}"] = (best, bw, r.linear_solver)
print(json.dumps({"tree": tree, "load": os.getloadavg()[0], "t": time.strftime("%H:%M"), "ms": out}))
