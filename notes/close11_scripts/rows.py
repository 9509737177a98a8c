"""python rows.py TREE R: least CPU of R runs of flex17a, flex22, t1_17a (solve + certified), and the closure start's first candidate."""
import os, sys, time, io, contextlib
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; R = int(sys.argv[2])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import flex_table1 as ft, table1 as t1
S = ft.starts()
def flex(row):
    kind, data = S[row]
    res = ft.run_row(kind, data)
    with contextlib.redirect_stderr(io.StringIO()):
        ft.certified_columns(row, kind, res)
def tab():
    r = t1._interpolation_row("17a", t1.interpolate(*t1._start_17a(), n_positions=4, tol=t1.PAPER["17a"][4]))
    with contextlib.redirect_stderr(io.StringIO()):
        t1.certify(r)
jobs = {"flex17a": lambda: flex("17a"), "flex22": lambda: flex("22"), "t1_17a": tab}
out = []
for name, f in jobs.items():
    ts = []
    for _ in range(R):
        _common.cold_caches()
        c = time.process_time(); f(); ts.append(time.process_time() - c)
    ts.sort()
    out.append(f"{name} {ts[0]*1e3:.0f}/{ts[len(ts)//2]*1e3:.0f}")
print(tree.split('/')[-1], " ".join(out), flush=True)
