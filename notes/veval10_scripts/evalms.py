"""Per-evaluation CPU of the Voss fit's residual and Jacobian closures (timed inside trust_region_lsq's calls)."""
import os, sys, pickle, time
import numpy as np
import numeric.voss_refine as vr
calls = pickle.load(open("/tmp/veval10/calls.pkl", "rb"))
orig = vr.trust_region_lsq
acc = {}
def tr(fun, jac, x0, **kw):
    def f(x):
        t = time.process_time(); r = fun(x); acc["f"] += time.process_time() - t; acc["nf"] += 1; return r
    def j(x):
        t = time.process_time(); r = jac(x); acc["j"] += time.process_time() - t; acc["nj"] += 1; return r
    return orig(f, j, x0, **kw)
vr.trust_region_lsq = tr
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 1
for row in sys.argv[1].split(","):
    for i, c in enumerate(calls[row]):
        best = None
        for _ in range(reps):
            acc.update(f=0.0, j=0.0, nf=0, nj=0)
            t = time.process_time()
            fit = vr.fit_voss_net(c["target"], c["grid_shape"], max_evaluations=c["max_evaluations"], reference=c["reference"])
            T = time.process_time() - t
            r = (T, 1e3 * acc["f"] / acc["nf"], 1e3 * acc["j"] / acc["nj"], T - acc["f"] - acc["j"], acc["nf"], acc["nj"])
            best = r if best is None or r[0] < best[0] else best
        print(f"{row} {i} {c['grid_shape']} fit {best[0]:.3f} s | resid {best[1]:.2f} ms x{best[4]} | jac {best[2]:.2f} ms x{best[5]} | rest {best[3]:.3f} s | dist {fit.distance!r}", flush=True)
