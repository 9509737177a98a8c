"""Capture z's of positions_jacobian and of residuals (trust_region_lsq fun) per fit, pickled."""
import os, sys, pickle
import numpy as np
import numeric.voss_refine as vr
calls = pickle.load(open("/tmp/veval10/calls.pkl", "rb"))
out = {}
orig_tr, orig_pj = vr.trust_region_lsq, vr.positions_jacobian
for row in sys.argv[1].split(","):
    for i, c in enumerate(calls[row]):
        rec = dict(resid=[], jac=[], call=c)
        def tr(fun, jac, x0, **kw):
            def f(x): rec["resid"].append(np.copy(x)); return fun(x)
            return orig_tr(f, jac, x0, **kw)
        def pj(z, cut, gs, method=None):
            rec["jac"].append(np.copy(z)); rec["cut"] = cut; rec["gs"] = gs
            return orig_pj(z, cut, gs, method)
        vr.trust_region_lsq, vr.positions_jacobian = tr, pj
        fit = vr.fit_voss_net(c["target"], c["grid_shape"], max_evaluations=c["max_evaluations"], reference=c["reference"])
        out[(row, i)] = rec
        print(row, i, len(rec["resid"]), len(rec["jac"]), fit.distance)
vr.trust_region_lsq, vr.positions_jacobian = orig_tr, orig_pj
pickle.dump(out, open("/tmp/veval10/zs.pkl", "wb"))
