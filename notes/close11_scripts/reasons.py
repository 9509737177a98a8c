import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft
S = ft.starts()
for row in ("17a", "22"):
    m = S[row][1][0]
    F = m.F
    o = nc.ClosureOptions()
    pats = nc.isogonal_sign_patterns(m.V)[:nc.CLOSURE_ISOGONAL_STARTS]
    print(row, "npat", len(pats))
    for k, p in enumerate(pats):
        r = nc.make_isogonal_flexible(m.V, F, (4, 4), nc._start_options(o, p, "truncate"), measure_all=False)
        iso = float(np.abs(nc.isogonal_rows((m.V / np.linalg.norm(m.V.max(0)-m.V.min(0)))[None], p)).sum())
        print(k, p, f"gap {r.gap:.2e} moved {r.moved:.3f} it {r.iterations} iso0 {iso:.3e}", r.reason)
