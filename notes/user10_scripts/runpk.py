import os, sys, json, pickle
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]; sys.path.insert(0, tree)
import algebra; assert algebra.__file__.startswith(tree)
from algebra.certificate import certify_sequence
res = {}
for name, P, F, gs in pickle.load(open(sys.argv[2], "rb")):
    for tol in (1e-8, 1e-4):
        try:
            d = certify_sequence(P, F, gs, tol=tol).to_dict(); d.pop("timings", None)
        except Exception as e:
            d = {"error": f"{type(e).__name__}: {e}"}
        res[f"{name} tol {tol:g}"] = json.loads(json.dumps(d, default=str))
json.dump(res, open(sys.argv[3], "w"), indent=0, sort_keys=True); print(len(res))
