"""Count the node test's decisions (merged tree) over the certcases; list cases with 'near' or 'below' items."""
import os, sys, json
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, "/work/wt/user10")
import numpy as np
import algebra.defect as D
stats = {"above": 0, "below": 0, "near": 0, "anchor": 0, "minrel": np.inf}
orig = D._sigma_decided
def spy(Jn, thr):
    a, b = orig(Jn, thr)
    stats["above"] += int(a.sum()); stats["below"] += int(b.sum()); stats["near"] += int((~(a | b)).sum())
    if Jn.shape[0]:
        s = np.linalg.svd(Jn, compute_uv=False)[:, -1]
        fro = np.linalg.norm(Jn, axis=(1, 2))
        rel = np.abs(s - thr) / np.maximum(fro, 1e-300)
        stats["minrel"] = min(stats["minrel"], float(rel.min()))
        assert not np.any(a & ~(s >= thr)) and not np.any(b & ~(s < thr)), "WRONG DECISION"
    return a, b
D._sigma_decided = spy
exec(open("/tmp/user10/certcases.py").read().replace('tree = sys.argv[1]; sys.path.insert(0, tree)', 'tree = "/work/wt/user10"')
     .replace('res[key] = json.loads', 'print("STATS", key, dict(stats), file=sys.stderr); [stats.__setitem__(k, 0) for k in ("above","below","near")]; stats["minrel"]=np.inf; res[key] = json.loads'))
