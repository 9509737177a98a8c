"""Run the captured fits with the tree on sys.path; dump (distance, positions bytes, z) per fit and CPU."""
import os, sys, pickle, time, hashlib
import numpy as np
import numeric.voss_refine as vr
calls = pickle.load(open("/tmp/veval10/calls.pkl", "rb"))
out = {}
for row in sys.argv[1].split(","):
    for i, c in enumerate(calls[row]):
        t = time.process_time()
        fit = vr.fit_voss_net(c["target"], c["grid_shape"], max_evaluations=c["max_evaluations"], reference=c["reference"])
        T = time.process_time() - t
        h = hashlib.sha1(fit.positions.tobytes() + b"".join(a.positions.tobytes() for a in fit.alternatives)).hexdigest()[:12]
        print(f"{row} {i} {c['grid_shape']} cpu {T:.3f} evals {fit.evaluations} dist {fit.distance!r} hash {h}", flush=True)
