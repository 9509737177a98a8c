"""Inputs whose chain points sit at the node test's threshold: bisect a mesh parameter on the sign of
(s - thr) at one chain point (merged tree), then certify those inputs with both trees (certcmp)."""
import os, sys, json, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, "/work/wt/user10")
import numpy as np
import algebra.defect as D
import numeric.catalog as cat
from algebra.certificate import certify_sequence
rec = []
orig = D._sigma_decided
def spy(Jn, thr):
    a, b = orig(Jn, thr)
    s = np.linalg.svd(Jn, compute_uv=False)[:, -1] if Jn.shape[0] else np.zeros(0)
    fro = np.linalg.norm(Jn, axis=(1, 2))
    rec.append(((s - thr) / np.maximum(fro, 1e-300), thr, a, b, s))
    assert not np.any(a & ~(s >= thr)) and not np.any(b & ~(s < thr)), "WRONG DECISION"
    return a, b
D._sigma_decided = spy

def mesh(kind, p):
    if kind == "voss":
        q = cat.get("voss_net", rows=3, cols=3, seed=2, fold=p, n_positions=1)
        return q.positions, q.faces, q.grid_shape
    if kind == "ffpert":   # flat-foldable near its flat state, one vertex moved by p
        q = cat.get("flat_foldable_3x3", seed=1, n_positions=1)
        return cat.perturb(q, p, vertex=6, seed=3).positions, q.faces, q.grid_shape
    if kind == "tnet":
        q = cat.get("t_net", rows=3, cols=3, seed=4, theta=p, n_positions=1)
        return q.positions, q.faces, q.grid_shape

def rel(kind, p):
    rec.clear()
    P, F, gs = mesh(kind, p)
    c = certify_sequence(P, F, gs, tol=1e-8)
    return np.concatenate([r[0] for r in rec]) if rec else np.zeros(0)

found = []
for kind, grid in (("voss", np.linspace(0.05, 1.4, 28)), ("ffpert", np.geomspace(1e-6, 3e-2, 28)), ("tnet", np.linspace(0.2, 1.4, 25))):
    prev = None
    for p in grid:
        try:
            r = rel(kind, p)
        except Exception as e:
            print(kind, p, "error", e); prev = None; continue
        if prev is not None and prev[1].size == r.size and r.size:
            flips = np.flatnonzero(np.sign(prev[1]) != np.sign(r))
            if flips.size:
                i = flips[0]; a, b = prev[0], p; ra = prev[1][i]
                for _ in range(50):
                    m = 0.5 * (a + b); rm = rel(kind, m)
                    if rm.size != r.size: break
                    if np.sign(rm[i]) == np.sign(ra): a = m
                    else: b = m
                    if abs(rm[i]) < 1e-13: break
                print(kind, "point", i, "param", repr(m), "rel", rm[i] if rm.size == r.size else None, flush=True)
                found.append((kind, m))
        prev = (p, r)
pickle.dump(found, open("/tmp/user10/bisect_found.pkl", "wb"))
print("found", len(found))
