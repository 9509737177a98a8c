import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
M, Mp = ft.starts()["17a"][1]
cl = next(nc.flexible_candidates(M.V, M.F, M.grid_shape, nc.ClosureOptions()))
X = cl.positions
cnt = {"rel": 0, "relj": 0, "solve": 0}
orel = nc._Forms.relations
def T(f, R=7):
    best = 1e9
    for _ in range(R):
        c = time.process_time(); f(); best = min(best, time.process_time() - c)
    return best*1e3
print("scan trace 100 steps: %.2f ms" % T(lambda: nc._trace(X[None], 100, 0.01)))
print("branch 50 steps: %.2f ms" % T(lambda: nc._trace(X[None], 50, 0.02)))
def rel(self, t, ks=(0,1,2,3), jacobian=False):
    cnt["relj" if jacobian else "rel"] += 1
    return orel(self, t, ks, jacobian)
nc._Forms.relations = rel
osq = nc._solve_quiet
def sq(A, b):
    cnt["solve"] += 1; return osq(A, b)
nc._solve_quiet = sq
nc._trace(X[None], 100, 0.01)
print(cnt)
nc._Forms.relations = orel; nc._solve_quiet = osq
f = nc._Forms.of_meshes(X[None]).tile(2)
t = np.zeros((2, 4)) + 0.1
print("relations jac: %.1f us" % (T(lambda: [f.relations(t, (0,1,2), jacobian=True) for _ in range(1000)])))
A = np.random.rand(2, 4, 4); b = np.random.rand(2, 4)
print("solve: %.1f us" % (T(lambda: [nc._solve_quiet(A, b) for _ in range(1000)])))
J = np.random.rand(2, 3, 4)
print("tangent: %.1f us" % (T(lambda: [nc._tangent(J, t) for _ in range(1000)])))
print("concat: %.1f us" % (T(lambda: [np.concatenate([J, t[:, None, :]], axis=1) for _ in range(1000)])))
