import pickle, sys
sys.path.insert(0, "/tmp/veval10")
import stmtprof as sp
import numpy as np
import numeric.voss_refine as vr, numeric.angle_mesh as am
zs = pickle.load(open("/tmp/veval10/zs.pkl", "rb"))
key = (sys.argv[1], int(sys.argv[2]))
rec = zs[key]; cut, gs = rec["cut"], rec["gs"]
for nm in sys.argv[3].split(","):
    import numeric.catalog.voss as cv
    mod = am if hasattr(am, nm) else cv if hasattr(cv, nm) else vr
    sp.instrument(mod, nm)
Z = rec["jac"][:10]
for z in Z: vr.positions_jacobian(z, cut, gs)
sp.report(45, len(Z))
