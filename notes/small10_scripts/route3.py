import sys, time
tree = sys.argv[1]; rows = sys.argv[2].split(","); reps = int(sys.argv[3])
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import _common, class_fits as cf
from qmm.pipelines.class_refine import class_refinement
data = cf.table_rows(set(rows))
for r in rows:
    seq, rounds, ref, n = data[r]
    best = None
    for k in range(reps):
        _common.cold_caches()
        c0 = time.process_time()
        run = class_refinement(seq, rounds, reference=ref, n_positions=n)
        tot = time.process_time() - c0
        if best is None or tot < best[0]:
            best = (tot, {c.name: c.cpu_seconds for c in run.solver.candidates})
    print(tree.split("/")[-1], r, f"{best[0]:.3f}", " ".join(f"{k[:5]} {v:.3f}" for k, v in best[1].items()), run.solver.chosen.name, repr(run.solver.chosen.distance), run.pipeline.verdict, flush=True)
