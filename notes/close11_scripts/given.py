import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
for row in ("17a", "22"):
    M, Mp = ft.starts()[row][1]
    X0 = M.V; diag = float(np.linalg.norm(X0.max(0) - X0.min(0))); Xs = X0 / diag
    def T(f, R=7):
        best = 1e9
        for _ in range(R):
            c = time.process_time(); f(); best = min(best, time.process_time() - c)
        return best*1e3
    cnt = {"relj": 0, "solve": 0}
    orel = nc._Forms.relations
    def rel(self, t, ks=(0,1,2,3), jacobian=False):
        if jacobian: cnt["relj"] += 1
        return orel(self, t, ks, jacobian)
    print(row, "branch_length: %.2f ms" % T(lambda: nc.branch_length(Xs, 1.0)), nc.branch_length(Xs, 1.0))
    h = nc._stage_steps(Xs, 1.0, 10, 0.5)
    print(row, "steps", h, "closure_gaps: %.2f ms" % T(lambda: nc.closure_gaps(Xs, 10, h)))
    nc._Forms.relations = rel
    nc.branch_length(Xs, 1.0); print(" branch relj", cnt); cnt["relj"] = 0
    nc.closure_gaps(Xs, 10, h); print(" gaps relj", cnt)
    nc._Forms.relations = orel
