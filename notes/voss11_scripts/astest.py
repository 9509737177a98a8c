import pickle, time, numpy as np, scipy.optimize as so
import numeric.voss_refine as vr
from numeric.trust_region import trust_region_lsq
calls = pickle.load(open("/tmp/voss11/calls.pkl", "rb"))
orig_ls = so.least_squares
rec = {}
def tr_ls(fun, x0, jac=None, **kw):
    return trust_region_lsq(fun, jac, x0)
orig = vr._angle_start
def w(*a):
    t = time.process_time(); r = orig(*a); t1 = time.process_time() - t
    so.least_squares = tr_ls
    t = time.process_time(); r2 = orig(*a); t2 = time.process_time() - t
    so.least_squares = orig_ls
    za, zb = np.concatenate(r), np.concatenate(r2)
    print(f"   angle start scipy {t1:.3f} s, normal {t2:.3f} s, max |dz| {np.max(np.abs(za-zb)):.3e} (|z| {np.max(np.abs(za)):.2f})")
    return r
vr._angle_start = w
for row in ["16b", "23r", "17c", "16d", "17b"]:
    for i, c in enumerate(calls[row]):
        print(row, i, c["grid_shape"])
        vr.fit_voss_net(c["target"], c["grid_shape"], **c["kw"])
