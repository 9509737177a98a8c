"""python split2.py TREE REPEAT: finer unprofiled split outside the closure start."""
import os, sys, time, io, contextlib, functools, importlib
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; R = int(sys.argv[2])
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import flex_table1 as ft, table1 as t1
S = ft.starts()
acc = {}
def wrap(modname, fname, label, gen=False, also=()):
    m = importlib.import_module(modname); f = getattr(m, fname)
    if gen:
        @functools.wraps(f)
        def g(*a, **k):
            it = f(*a, **k)
            while True:
                c = time.process_time()
                try: v = next(it)
                except StopIteration: acc[label] = acc.get(label, 0) + time.process_time() - c; return
                acc[label] = acc.get(label, 0) + time.process_time() - c
                yield v
    else:
        @functools.wraps(f)
        def g(*a, **k):
            c = time.process_time()
            try: return f(*a, **k)
            finally: acc[label] = acc.get(label, 0) + time.process_time() - c
    setattr(m, fname, g)
    for mn in also:
        setattr(importlib.import_module(mn), fname, g)
    return g
wrap("numeric.closure", "flexible_candidates", "closure start", gen=True, also=("numeric.interpolation",))
for fn in ("_stretch_towards", "polish_sequence", "make_result", "chain_positions", "_align_to", "stamp_sequence", "closure_interpolation", "_trace"):
    wrap("numeric.interpolation", fn, "ci." + fn)
import qmm.pipelines.certified as qc
for fn in ("certify_once", "_with_collisions", "polish", "_densified", "_count_first", "_result", "partial_motion", "input_distance", "isometry_metrics"):
    if hasattr(qc, fn): wrap("qmm.pipelines.certified", fn, "cp." + fn)
import qmm.pipelines.assess as qa
wrap("qmm.pipelines.certified", "A", "x") if False else None
def flex(row):
    kind, data = S[row]
    c = time.process_time()
    res = ft.run_row(kind, data)
    acc["solve"] = time.process_time() - c
    c = time.process_time()
    with contextlib.redirect_stderr(io.StringIO()):
        ft.certified_columns(row, kind, res)
    acc["certified_columns"] = time.process_time() - c
def tab():
    c = time.process_time()
    r = t1._interpolation_row("17a", t1.interpolate(*t1._start_17a(), n_positions=4, tol=t1.PAPER["17a"][4]))
    acc["solve"] = time.process_time() - c
    c = time.process_time()
    with contextlib.redirect_stderr(io.StringIO()):
        t1.certify(r)
    acc["certify"] = time.process_time() - c
jobs = {"flex17a": lambda: flex("17a"), "flex22": lambda: flex("22"), "t1_17a": tab}
for name, f in jobs.items():
    best, ba = 1e9, None
    for _ in range(R):
        _common.cold_caches(); acc.clear()
        c = time.process_time(); f(); cpu = time.process_time() - c
        if cpu < best: best, ba = cpu, dict(acc)
    print(f"{name}: {best*1e3:.0f} ms  " + ", ".join(f"{k} {v*1e3:.1f}" for k, v in ba.items()), flush=True)
