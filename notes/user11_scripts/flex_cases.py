"""user11 item 4: numeric.flexion.handle_flexion, free base and held, on meshes not in the tests; the records
to compare between trees (python flex_cases.py OUT.json; also writes /tmp/user11/fx_*.npz inputs for the CLI)."""
import hashlib, json, sys, time
import numpy as np
from numeric import QuadMesh
from numeric.catalog import perturb, t_net, voss_net, miura_ori, translational_net, flat_foldable_3x3
from numeric.flexion import handle_flexion

def first(seq, sc=1.0, sh=0.0):
    return QuadMesh(np.asarray(seq.positions[0]) * sc + sh, seq.faces, seq.grid_shape)

cases = [("voss4x4_p1e-4", perturb(first(voss_net(4, 4, seed=5, n_positions=1)), 1e-4, seed=1)),
         ("voss4x5_p1e-2", perturb(first(voss_net(4, 5, seed=6, n_positions=1)), 1e-2, seed=2)),
         ("tnet4x5_p1e-3", perturb(first(t_net(4, 5, seed=7, n_positions=1)), 1e-3, seed=3)),
         ("miura5x4_p1e-3", perturb(first(miura_ori(5, 4, n_positions=1)), 1e-3, seed=4)),
         ("ff3x3_p1e-3", perturb(first(flat_foldable_3x3(seed=8, n_positions=1)), 1e-3, seed=5)),
         ("trans4x4_x1e-6", first(translational_net(4, 4, seed=3, n_positions=1), 1e-6)),
         ("trans4x4_x1e6", first(translational_net(4, 4, seed=3, n_positions=1), 1e6)),
         ("trans4x4_sh1e8", first(translational_net(4, 4, seed=3, n_positions=1), 1.0, 1e8)),
         ("voss3x3_p1e-3_x1e6", perturb(first(voss_net(3, 3, seed=9, n_positions=1), 1e6), 1e-3, seed=6))]
out = {}
for name, mesh in cases:
    np.savez(f"/tmp/user11/fx_{name}.npz", positions=np.asarray(mesh.V)[None], faces=mesh.F,
             grid_shape=np.array(mesh.grid_shape))
    for free in (True, False):
        t = time.process_time()
        try:
            r = handle_flexion(mesh, n_positions=12, free_base=free)
            rec = dict(success=bool(r.success), emax=float(r.metrics.emax), N=int(r.positions.shape[0]),
                       iters=int(r.iterations), base_change=r.meta.get("base_change"),
                       sha=hashlib.sha1(np.ascontiguousarray(r.positions).tobytes()).hexdigest()[:12],
                       start=r.meta.get("start_accelerations"))
        except Exception as e:
            rec = dict(error=f"{type(e).__name__}: {e}")
        rec["cpu"] = time.process_time() - t
        out[f"{name}_{'free' if free else 'held'}"] = rec
        print(name, "free" if free else "held", json.dumps(rec, default=str), flush=True)
json.dump(out, open(sys.argv[1], "w"), indent=1, default=str)
