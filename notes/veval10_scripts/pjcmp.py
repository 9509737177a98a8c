"""positions_jacobian new vs oracle on captured z's: array_equal and bytes; ms each (alternating)."""
import pickle, sys, time
sys.path.insert(0, "tests")
import numpy as np
import numeric.voss_refine as vr
import voss_eval_reference10 as ref
zs = pickle.load(open("/tmp/veval10/zs.pkl", "rb"))
for key in [("16b",1),("23r",1),("16b",0),("23r",0),("17c",1)]:
    rec = zs[key]; cut, gs = rec["cut"], rec["gs"]
    Z = rec["jac"][::max(1, len(rec["jac"]) // 8)]
    eq = by = True
    for z in Z:
        a, b = vr.positions_jacobian(z, cut, gs), ref.positions_jacobian(z, cut, gs)
        eq &= np.array_equal(a, b); by &= a.tobytes() == b.tobytes()
    tn = to = 1e9
    for _ in range(7):
        t = time.process_time(); [ref.positions_jacobian(z, cut, gs) for z in Z]; to = min(to, (time.process_time() - t) / len(Z))
        t = time.process_time(); [vr.positions_jacobian(z, cut, gs) for z in Z]; tn = min(tn, (time.process_time() - t) / len(Z))
    print(key, gs, "equal", eq, "bytes", by, "old %.2f new %.2f ms" % (1e3 * to, 1e3 * tn))
