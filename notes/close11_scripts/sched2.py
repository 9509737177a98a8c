import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree, row = sys.argv[1], sys.argv[2]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numeric.closure as nc
import flex_table1 as ft
M, Mp = ft.starts()[row][1]
orig = nc._lockstep_iteration
log = []
def it(pool, F):
    log.append([(st.k, "c" if st.closing else "p", f"{st.rm:.0e}") for st in pool if not st.done])
    return orig(pool, F)
nc._lockstep_iteration = it
om = nc._isogonal_measure
def meas(s, measure_all):
    log.append(("measure", [x.signs for x in s], [f"{x.rows:.0e}" for x in s]))
    return om(s, measure_all)
nc._isogonal_measure = meas
g = nc.flexible_candidates(M.V, M.F, M.grid_shape, nc.ClosureOptions())
first = next(g)
for i, l in enumerate(log): print(i, l)
