"""python chaos.py ROW N_TRIALS  -- the Voss candidate of ROW with the complex-step Jacobian perturbed by a
relative 1e-15 (seeded per trial), the forward-mode one, and the unperturbed complex one."""
import sys, time
sys.path.insert(0, "benchmarks"); sys.path.insert(0, ".")
import numpy as np
import class_fits as cf, _common
_common.warm_imports()
import numeric.voss_refine as vr
from qmm.pipelines import class_refine as cr
from qmm.pipelines.flexion import subdivided_reference
row, N = sys.argv[1], int(sys.argv[2])
OI = cf.other_inputs()
seq, rounds, ref, n = cf.table_rows({row})[row] if row in cf.TABLE_ROWS else OI[row]
target = subdivided_reference(seq, rounds, ref)
orig = vr.positions_jacobian
def run(label, jac):
    vr.positions_jacobian = jac
    c0 = time.process_time()
    k = cr._candidate("voss", seq, rounds, ref, target, None, {})
    print("%-6s %-22s distance %r  cpu %.2f  ev %s" % (row, label, k.distance, time.process_time() - c0, k.evaluations), flush=True)
    vr.positions_jacobian = orig
run("complex", lambda z, c, g: orig(z, c, g, method="complex"))
run("tangent", lambda z, c, g: orig(z, c, g))
for t in range(N):
    rng = np.random.default_rng(1000 + t)
    def pj(z, c, g, rng=rng):
        J = orig(z, c, g, method="complex")
        return J * (1 + 1e-15 * rng.standard_normal(J.shape))
    run("complex*(1+1e-15 r%d)" % t, pj)
