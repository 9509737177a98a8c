"""python vfits.py TREE [rows...]: the Voss candidate (class_refine._candidate) of Table 1's class rows, class_fits'
--inputs and more inputs; repr(distance), CPU, evaluations, positions_jacobian calls and their CPU."""
import sys, time
tree = sys.argv[1]
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import numpy as np
import class_fits as cf, _common
_common.warm_imports()
import numeric.voss_refine as vr
import os
if os.environ.get('VJ'): vr.JACOBIAN_METHOD = os.environ['VJ']
from numeric.catalog import perturb, t_net, voss_net
from qmm.pipelines import class_refine as cr
from qmm.pipelines.flexion import subdivided_reference
calls = [0, 0.0]
f = vr.positions_jacobian
def g(*a, **k):
    c = time.process_time(); J = f(*a, **k); calls[0] += 1; calls[1] += time.process_time() - c; return J
vr.positions_jacobian = g
inputs = dict(cf.other_inputs())
inputs.update({
    "voss_net(4,6,seed=3) r1": (voss_net(4, 6, seed=3, n_positions=4), 1, 0, 4),
    "voss_net(4,6,seed=3) r2": (voss_net(4, 6, seed=3, n_positions=4), 2, 0, 4),
    "voss_net(3,3,seed=4) r1": (voss_net(3, 3, seed=4, n_positions=4), 1, 0, 4),
    "voss_net(6,4,seed=7) r1": (voss_net(6, 4, seed=7, n_positions=4), 1, 0, 4),
    "perturb(voss_net(5,5,seed=4), 0.05) r1": (perturb(voss_net(5, 5, seed=4, n_positions=4), 0.05, seed=2), 1, 0, 4),
    "t_net(4,6,seed=1) r1": (t_net(4, 6, seed=1, n_positions=4), 1, 0, 4),
})
rows = sys.argv[2:] or (list(cf.TABLE_ROWS) + list(inputs))
for row in rows:
    seq, rounds, ref, n = cf.table_rows({row})[row] if row in cf.TABLE_ROWS else inputs[row]
    target = subdivided_reference(seq, rounds, ref)
    calls[:] = [0, 0.0]
    c0 = time.process_time()
    k = cr._candidate("voss", seq, rounds, ref, target, None, {})
    print("%-40s %-24r cpu %6.2f  ev %s  jac %d calls %.2f s" % (row, k.distance, time.process_time() - c0, k.evaluations,
                                                               calls[0], calls[1]), flush=True)
