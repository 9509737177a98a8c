import sys, pickle, time
sys.path.insert(0,".")
import numpy as np
import numeric.voss_refine as vr
d=pickle.load(open("/tmp/voss7/base_all.pkl","rb"))
seen=set(); worst=0
for z,cut,gs,h in d["jacs"]:
    if gs in seen and len(sys.argv)<2: continue
    seen.add(gs)
    Jc=vr.positions_jacobian(z,cut,gs,method="complex"); Jt=vr.positions_jacobian(z,cut,gs,method="tangent")
    e=np.abs(Jc-Jt).max()/np.abs(Jc).max(); worst=max(worst,e)
    # per-column relative
    col=(np.abs(Jc-Jt).reshape(len(z),-1).max(1)/np.maximum(np.abs(Jc).reshape(len(z),-1).max(1),1e-300)).max()
    print(gs, "max rel %.2e  worst column rel %.2e"%(e,col))
print("worst",worst)
