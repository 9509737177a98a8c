import os, sys, time, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np
Js = pickle.load(open("/tmp/close11/Js.pkl", "rb"))
stats = {}
for J in Js:
    m = J.shape[0]
    nz = np.flatnonzero(np.any(J != 0, axis=1))
    key = (m, "trailing" if nz.max() < 48 else f"last nz {nz.max()}")
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    ok = None
    if nz.max() < 48:
        U2, s2, Vt2 = np.linalg.svd(J[:48], full_matrices=False)
        ok = (s.tobytes() == s2.tobytes(), Vt.tobytes() == Vt2.tobytes(), U[:48].tobytes() == U2.tobytes(), not np.any(U[48:]))
    stats.setdefault(key, []).append(ok)
for k, v in stats.items():
    if v[0] is None:
        print(k, len(v)); continue
    arr = np.array(v)
    print(k, len(v), "sv eq", arr[:, 0].sum(), "Vt eq", arr[:, 1].sum(), "U eq", arr[:, 2].sum(), "U tail zero", arr[:, 3].sum())
# timing
P = [J for J in Js if J.shape[0] == 84][:400]
A = np.stack(P).reshape(-1, 4, 84, 48)
for name, X in (("84x48", A), ("48x48", np.ascontiguousarray(A[:, :, :48]))):
    best = 1e9
    for _ in range(5):
        c = time.process_time()
        for blk in X: np.linalg.svd(blk, full_matrices=False)
        best = min(best, time.process_time() - c)
    print(name, f"{best/len(P)*1e3:.3f} ms per matrix")
