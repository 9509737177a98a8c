"""Replay captured Voss fits; CPU per part (wrapped module globals of numeric.voss_refine)."""
import os, sys, pickle, time, collections
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np
import numeric.voss_refine as vr
import numeric.trust_region as tr
calls = pickle.load(open("/tmp/veval10/calls.pkl", "rb"))
acc = collections.defaultdict(float); cnt = collections.Counter()
def wrap(mod, name):
    f = getattr(mod, name)
    def w(*a, **k):
        t = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[name] += time.process_time() - t; cnt[name] += 1
    setattr(mod, name, w)
for name in ["positions_jacobian", "aligned_onto_derivative", "_barrier_jacobian", "planar_mesh_from_angles",
             "voss_sectors", "aligned_onto", "_barrier", "_edges", "_unpack", "_folds", "_angle_start"]:
    wrap(vr, name)
wrap(tr, "_step")
for row in sys.argv[1].split(","):
    for c in calls[row]:
        acc.clear(); cnt.clear()
        t = time.process_time()
        fit = vr.fit_voss_net(c["target"], c["grid_shape"], max_evaluations=c["max_evaluations"], reference=c["reference"])
        T = time.process_time() - t
        print(f"{row} {c['grid_shape']} total {T:.3f} s evals {fit.evaluations} dist {fit.distance!r}")
        for k in sorted(acc, key=lambda k: -acc[k]):
            print(f"   {k:28s} {acc[k]:7.3f} s  {cnt[k]:5d} calls  {1e3*acc[k]/cnt[k]:8.3f} ms/call")
