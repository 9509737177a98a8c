"""positions_jacobian + Kabsch of this tree against /tmp/voss11_base (main), bytes, and CPU alternating."""
import pickle, sys, time, importlib, numpy as np
d = pickle.load(open("/tmp/voss11/zs.pkl", "rb"))
def load(root):
    for k in list(sys.modules):
        if k == "numeric" or k.startswith("numeric."):
            del sys.modules[k]
    sys.path.insert(0, root)
    import numeric.voss_refine as vr, numeric.rigid_motion as rm, numeric.angle_mesh as am
    from numeric.catalog.voss import voss_sectors
    sys.path.pop(0)
    return vr, rm, am, voss_sectors
mods = {"old": load("/tmp/voss11_base"), "new": load("/work/wt/voss11")}
assert mods["old"][0].__file__.startswith("/tmp/voss11_base") and mods["new"][0].__file__.startswith("/work/wt/voss11")
def jacobian(M, z, cut, gs, T):
    vr, rm, am, vs = M
    m, n = gs
    ar, ac, x, y, L = vr._unpack(z, cut)
    rf, cf = vr._folds(x, y, m, n, 0.0)
    X = am.planar_mesh_from_angles(vs(ar, ac, x, y), rf[0], cf[0], **L).positions
    P = vr.positions_jacobian(z, cut, gs)
    return P, rm.aligned_onto_derivative(X, P, T)
reps = int(sys.argv[1]) if len(sys.argv) > 1 else 3
for key in d:
    c = d[key]
    tt = {"old": 1e9, "new": 1e9}; same = True
    for r in range(reps):
        for name in ("old", "new"):
            t = time.process_time()
            outs = [jacobian(mods[name], z, cut, c["gs"], c["target"]) for z, cut in c["zs"]]
            tt[name] = min(tt[name], time.process_time() - t)
            if r == 0:
                if name == "old": ref = outs
                else: same = all(a.tobytes() == b.tobytes() for o1, o2 in zip(ref, outs) for a, b in zip(o1, o2))
    k = len(c["zs"])
    print(key, c["gs"], "same bytes", same, f"old {1e3*tt['old']/k:.2f} new {1e3*tt['new']/k:.2f} ms per (P, dA)")
