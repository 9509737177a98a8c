"""python campaign.py TREE: sha256 of the first two closure candidates on 20 inputs and of the three rows'
outputs (solver sequence, certified sequence and records)."""
import os, sys, hashlib, io, contextlib, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
tree = sys.argv[1]
sys.path.insert(0, tree); sys.path.insert(0, tree + "/benchmarks"); os.chdir(tree)
import _common; _common.warm_imports()
import numpy as np
import numeric.closure as nc
import flex_table1 as ft, table1 as t1
from numeric.starts import random_skew_grid
from numeric.catalog.rigid import rigid_skew, rigid_planar
from numeric.design.named import chimera_3x3, orthodiagonal_3x3
def H(*a):
    h = hashlib.sha256()
    for x in a: h.update(np.ascontiguousarray(x).tobytes() if isinstance(x, np.ndarray) else repr(x).encode())
    return h.hexdigest()[:16]
inputs = {k: v[1][0] for k, v in ft.starts().items() if k != "5/23l"}
inputs = {k: m.V for k, m in inputs.items()}
F = ft.starts()["17a"][1][0].F
for s in range(12):
    inputs[f"skew{s}"] = random_skew_grid(3, 3, seed=s).V
for s in (100, 101):
    inputs[f"skewj{s}"] = random_skew_grid(3, 3, seed=s, jitter=0.15, height=0.5).V
def first(m):
    return m.positions[0] if hasattr(m, "positions") else m.V
inputs["rigid_skew7"] = first(rigid_skew(seed=7))
inputs["rigid_planar3"] = first(rigid_planar(seed=3))
rng = np.random.default_rng(3)
for name, f in (("chimera3", chimera_3x3), ("orthodiagonal3", orthodiagonal_3x3)):
    V = first(f(seed=3)); inputs[name] = V + 0.03 * rng.normal(size=V.shape) * np.linalg.norm(V.max(0) - V.min(0)) / 10
c0 = time.process_time()
for name, V in inputs.items():
    out = []
    for k, cl in enumerate(nc.flexible_candidates(V, F, (4, 4), general=False)):
        out.append(H(cl.positions, cl.step, cl.n_steps, cl.gap, cl.gap_start, cl.moved, cl.iterations, cl.converged, cl.reason))
        if k == 1: break
    print(name, out, flush=True)
print("candidates CPU", round(time.process_time() - c0, 2))
S = ft.starts()
for row in ("17a", "22", "5/23l"):
    kind, data = S[row]
    res = ft.run_row(kind, data)
    from qmm.pipelines import PipelineOptions, StageTime, certified_sequence
    free = not res.exact and (kind == "interpolate" or res.meta.get("input_position", 0) is None)
    pr = certified_sequence(res.sequence, PipelineOptions(free_base=free), reference=int(res.reference))
    sq, cs = res.sequence, pr.sequence
    print(row, H(sq.positions, sq.velocities, sq.accelerations, res.metrics.emax, res.meta.get("closure"), res.meta.get("max_fl")),
          H(cs.positions, cs.velocities, pr.verdict, pr.n_positions, pr.defect, pr.e_max, pr.notes), pr.verdict, pr.n_positions, f"{pr.e_max:.2e} {pr.defect:.2e}")
r = t1._interpolation_row("17a", t1.interpolate(*t1._start_17a(), n_positions=4, tol=t1.PAPER["17a"][4]))
with contextlib.redirect_stderr(io.StringIO()):
    pr, cols = t1.certify(r)
print("t1_17a", H(r.seq.positions, r.seq.velocities, r.seq.accelerations), H(pr.sequence.positions, pr.sequence.velocities, pr.verdict, pr.defect, pr.e_max, pr.notes), [cols[0]] + cols[4:])
