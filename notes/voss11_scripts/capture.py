"""Capture the fit_voss_net calls of the Voss candidate of Table 1 rows (args pickled)."""
import os, sys, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, "benchmarks")
import class_fits as cf
import numeric.voss_refine as vr
from qmm.pipelines import class_refine as cr
from qmm.pipelines.flexion import subdivided_reference
rows = cf.table_rows(set(sys.argv[1].split(",")))
calls = {}
orig = vr.fit_voss_net
for name, (seq, rounds, ref, n) in rows.items():
    rec = []
    def wrapped(target, grid_shape, _rec=rec, **kw):
        _rec.append(dict(target=target.copy(), grid_shape=tuple(grid_shape), kw=dict(kw)))
        return orig(target, grid_shape, **kw)
    vr.fit_voss_net = wrapped
    target = subdivided_reference(seq, rounds, ref)
    c = cr._candidate("voss", seq, rounds, ref, target, None, {})
    print(name, repr(c.distance), [(r["grid_shape"], r["kw"].get("stop_stalled"), r["kw"].get("max_evaluations")) for r in rec])
    calls[name] = rec
vr.fit_voss_net = orig
pickle.dump(calls, open("/tmp/voss11/calls.pkl", "wb"))
