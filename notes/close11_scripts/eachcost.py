import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
M = ft.starts()["17a"][1][0]
cap = {}
om = nc._branch_lengths
def bl(Xb, L, h=0.02):
    cap["Xb"] = Xb.copy(); return om(Xb, L, h)
nc._branch_lengths = bl
next(nc.flexible_candidates(M.V, M.F, M.grid_shape, nc.ClosureOptions()))
Xb = cap["Xb"]; print(Xb.shape)
def T(f, R=7):
    best = 1e9
    for _ in range(R):
        c = time.process_time(); f(); best = min(best, time.process_time() - c)
    return best*1e3
print("7 each=True: %.2f" % T(lambda: nc._trace(Xb, 50, 0.02, each=True)))
print("7 each=False: %.2f" % T(lambda: nc._trace(Xb, 50, 0.02)))
print("1 each=False (x7): %.2f" % T(lambda: [nc._trace(Xb[i:i+1], 50, 0.02) for i in range(7)]))
print("1 each=False: %.2f" % T(lambda: nc._trace(Xb[6:7], 50, 0.02)))
cnt = {"n": 0, "masked": 0}
oc = nc._correct_each
nc._Forms_rel = nc._Forms.relations
def rel(self, t, ks=(0,1,2,3), jacobian=False):
    cnt["n"] += 1; return nc._Forms_rel(self, t, ks, jacobian)
nc._Forms.relations = rel
nc._trace(Xb, 50, 0.02, each=True); print("each relations evals", cnt)
cnt["n"] = 0
for i in range(7): nc._trace(Xb[i:i+1], 50, 0.02)
print("singles relations evals", cnt)
