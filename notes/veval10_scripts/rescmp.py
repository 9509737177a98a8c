"""planar_mesh_from_angles / voss_sectors: base tree module (oracle, loaded from /tmp/veval10_base) vs current."""
import pickle, sys, time, importlib.util
import numpy as np
import numeric.voss_refine as vr, numeric.angle_mesh as am
from numeric.catalog import voss as cv
def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path, submodule_search_locations=None)
    mod = importlib.util.module_from_spec(spec); mod.__package__ = name.rsplit(".", 1)[0]; sys.modules[name] = mod; spec.loader.exec_module(mod); return mod
old_am = load("numeric._old_angle_mesh", "/tmp/veval10_base/numeric/angle_mesh.py")
old_cv = load("numeric.catalog._old_voss", "/tmp/veval10_base/numeric/catalog/voss.py")
zs = pickle.load(open("/tmp/veval10/zs.pkl", "rb"))
for key in [("16b",1),("23r",1),("16b",0),("23r",0),("17c",1)]:
    rec = zs[key]; cut, gs = rec["cut"], rec["gs"]; m, n = gs
    Z = rec["resid"][::max(1, len(rec["resid"]) // 10)]
    args = []
    for z in Z:
        ar, ac, xx, yy, L = vr._unpack(z, cut)
        rf, cf = vr._folds(xx, yy, m, n, 0.0)
        args.append(((ar, ac, xx, yy), (rf[0], cf[0]), L))
    ok = True
    for (d, f, L) in args:
        s1, s2 = cv.voss_sectors(*d), old_cv.voss_sectors(*d)
        ok &= s1.tobytes() == s2.tobytes()
        try: r1 = am.planar_mesh_from_angles(s1, *f, **L)
        except Exception as e: r1 = repr(e)
        try: r2 = old_am.planar_mesh_from_angles(s1, *f, **L)
        except Exception as e: r2 = repr(e)
        if isinstance(r1, str) or isinstance(r2, str): ok &= r1 == r2; continue
        ok &= r1.positions.tobytes() == r2.positions.tobytes() and (r1.vertex_closure, r1.frame_closure, r1.ray_gap) == (r2.vertex_closure, r2.frame_closure, r2.ray_gap)
    def run(cvm, amm):
        for (d, f, L) in args:
            s = cvm.voss_sectors(*d)
            try: amm.planar_mesh_from_angles(s, *f, **L)
            except Exception: pass
    tn = to = 1e9
    for _ in range(7):
        t = time.process_time(); run(old_cv, old_am); to = min(to, (time.process_time() - t) / len(args))
        t = time.process_time(); run(cv, am); tn = min(tn, (time.process_time() - t) / len(args))
    print(key, gs, "same bits", ok, "old %.2f new %.2f ms" % (1e3 * to, 1e3 * tn))
