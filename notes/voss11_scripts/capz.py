import pickle, numpy as np
import numeric.voss_refine as vr
calls = pickle.load(open("/tmp/voss11/calls.pkl", "rb"))
orig = vr.positions_jacobian
out = {}
for row in ["16b", "23r", "17c"]:
    for i, c in enumerate(calls[row]):
        rec = []
        def pj(z, cut, gs, method=None, _r=rec):
            _r.append((z.copy(), tuple(cut)))
            return orig(z, cut, gs, method)
        vr.positions_jacobian = pj
        fit = vr.fit_voss_net(c["target"], c["grid_shape"], **c["kw"])
        vr.positions_jacobian = orig
        out[(row, i)] = dict(target=c["target"], gs=c["grid_shape"], zs=rec[::max(1, len(rec)//6)])
        print(row, i, len(rec))
pickle.dump(out, open("/tmp/voss11/zs.pkl", "wb"))
