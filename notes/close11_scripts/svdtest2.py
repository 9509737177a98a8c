import os, sys, time, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np
Js = pickle.load(open("/tmp/close11/Js.pkl", "rb"))
C = [J for J in Js if J.shape[0] == 87 and not np.any(J[8:84])][:1500]
print(len(C))
ref = [np.linalg.svd(J, full_matrices=False) for J in C]
for pos in (8, 44, 45, 48, 52, 56, 60, 64, 68, 72, 76, 80):
    m = pos + 3
    if m < 48: continue
    eq = [0, 0, 0]
    for J, (U, s, Vt) in zip(C, ref):
        K = np.zeros((max(m, 48), 48)); K[:8] = J[:8]; K[pos:pos + 3] = J[84:]
        U2, s2, Vt2 = np.linalg.svd(K, full_matrices=False)
        eq[0] += s.tobytes() == s2.tobytes(); eq[1] += Vt.tobytes() == Vt2.tobytes()
        eq[2] += (U[:8].tobytes() == U2[:8].tobytes()) and (U[84:].tobytes() == U2[pos:pos+3].tobytes())
    print("moebius at", pos, "m", max(m, 48), "sv/Vt/U eq", eq, flush=True)
