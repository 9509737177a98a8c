import sys, numpy as np
sys.path.insert(0, "benchmarks"); sys.path.insert(0, ".")
import class_fits as cf
from qmm.pipelines.flexion import subdivided_reference
cases = dict(cf.table_rows(set(cf.TABLE_ROWS))); cases.update(cf.other_inputs())
def bound(T, gs):
    m, n = gs; G = T.reshape(m, n, 3); diag = np.linalg.norm(T.max(0) - T.min(0))
    best = 0.0
    for H in (G, G.transpose(1, 0, 2)):
        for s in range(1, H.shape[1]):
            E = H[:, s:] - H[:, :-s]                   # spans of s edges along rows: equal in every row
            D = np.linalg.norm(E[:, None] - E[None, :], axis=-1)
            best = max(best, D.max() / 4)
    return best / diag
for name, (seq, rounds, ref, n) in cases.items():
    t = subdivided_reference(seq, rounds, ref)
    print(f"{name:40s} translational bound {bound(t.V, t.grid_shape):.4e}")
