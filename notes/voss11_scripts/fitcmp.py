"""Every Voss fit of the captured calls: this tree against /tmp/voss11_base, returned nets' bytes; CPU alternating."""
import pickle, sys, time, hashlib, resource, numpy as np
calls = pickle.load(open("/tmp/voss11/calls.pkl", "rb"))
def load(root):
    for k in list(sys.modules):
        if k == "numeric" or k.startswith("numeric."):
            del sys.modules[k]
    sys.path.insert(0, root)
    import numeric.voss_refine as vr
    sys.path.pop(0)
    assert vr.__file__.startswith(root)
    return vr
mods = {"old": load("/tmp/voss11_base"), "new": load("/work/wt/voss11")}
def digest(fit):
    h = hashlib.sha1()
    for f in (fit,) + tuple(fit.alternatives):
        h.update(np.asarray(f.positions).tobytes()); h.update(repr((f.distance, f.evaluations, f.status)).encode())
    return h.hexdigest()[:12]
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 2
flt = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for row in sys.argv[1].split(","):
    for i, c in enumerate(calls[row]):
        tt = {"old": [], "new": []}; dg = {}; fl = {}
        for r in range(reps):
            for name in (("old", "new") if r % 2 == 0 else ("new", "old")):
                f0 = flt(); t = time.process_time()
                fit = mods[name].fit_voss_net(c["target"], c["grid_shape"], **c["kw"])
                tt[name].append(time.process_time() - t); fl[name] = flt() - f0
                dg.setdefault(name, set()).add(digest(fit))
        print(f"{row} {i} {c['grid_shape']} same {dg['old'] == dg['new']} {dg['new']} old {min(tt['old']):.3f} new {min(tt['new']):.3f} s (faults {fl['old']} / {fl['new']}) dist {fit.distance!r} ev {fit.evaluations}", flush=True)
