import sys, time, hashlib, numpy as np
tree = sys.argv[1]; which = sys.argv[2].split(",") if len(sys.argv) > 2 else ["tnet"]
reps = int(sys.argv[3]) if len(sys.argv) > 3 else 5
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import class_fits as cf
import numeric
assert numeric.__file__.startswith(tree if tree != "." else "/work/wt/small10") or tree == ".", numeric.__file__
from qmm.pipelines.flexion import subdivided_reference
from numeric.tnet_refine import fit_axial_tnet_grid
from numeric.translational_refine import fit_translational_net
from numeric.helical_refine import fit_helical_lattice
F = {"tnet": fit_axial_tnet_grid, "trans": fit_translational_net, "helical": fit_helical_lattice}
cases = dict(cf.table_rows(set(cf.TABLE_ROWS))); cases.update(cf.other_inputs())
tot = {w: 0.0 for w in which}
for name, (seq, rounds, ref, n) in cases.items():
    t = subdivided_reference(seq, rounds, ref)
    for w in which:
        best = 9
        for k in range(reps):
            c0 = time.process_time(); fit = F[w](t.V, t.grid_shape); best = min(best, time.process_time() - c0)
        h = hashlib.sha256()
        for f in ("positions", "R", "origin", "scales", "profile", "heights"):
            if hasattr(fit, f): h.update(np.asarray(getattr(fit, f)).tobytes())
        h.update(repr((fit.distance, fit.rms, fit.evaluations)).encode())
        tot[w] += best
        print(f"{name:40s} {w:7s} {best:.4f} {fit.distance!r:24} {h.hexdigest()[:16]}", flush=True)
print("total", {w: round(v, 4) for w, v in tot.items()})
