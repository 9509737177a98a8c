"""Minimax helical lattice near a row's target (notes/small10.md section 2): SLSQP on the epigraph form from each
start's least-squares end point (numeric.helical_refine's 11 parameters).  An upper bound on the class's minimax
distance.  Run from the repository: python notes/small10_scripts/helical_minimax.py 17b"""
import sys, numpy as np
sys.path.insert(0, "benchmarks"); sys.path.insert(0, ".")
import class_fits as cf
from qmm.pipelines.flexion import subdivided_reference
import numeric.helical_refine as hr
from numeric.lockstep_lm import lockstep_least_squares
from numeric.fitted_net import grid_target
from scipy.optimize import minimize
rows = sys.argv[1].split(",")
data = cf.table_rows(set(rows))
for r in rows:
    seq, rounds, ref, n = data[r]
    t = subdivided_reference(seq, rounds, ref)
    m, n_, T, G, diag = grid_target(t.V, t.grid_shape, "x")
    c = T.mean(axis=0)
    starts = [hr._start(G, ax) for ax in np.linalg.svd(T - c, full_matrices=False)[2]]
    R0s, o0s = np.stack([s[0] for s in starts]), np.stack([s[1] for s in starts])
    Z0 = np.stack([np.concatenate([np.zeros(4), s[2]]) for s in starts])
    sol = lockstep_least_squares(hr._start_residuals(T, diag, R0s, o0s, (m, n_)), Z0, max_nfev=2000, xtol=1e-15, ftol=1e-15, gtol=1e-15, secant=False, method="trust")
    print(r, "bound", hr.helical_distance_lower_bound(t.V, t.grid_shape))
    for b in range(3):
        def X(z): return hr._placed(z[None], R0s[b:b+1], o0s[b:b+1], (m, n_))[0][0]
        d0 = np.linalg.norm(X(sol.x[b]) - T, axis=1).max() / diag
        x0 = np.concatenate([sol.x[b], [d0]])
        cons = {"type": "ineq", "fun": lambda x: x[-1]**2 - np.sum((X(x[:-1]) - T)**2, axis=1) / diag**2}
        res = minimize(lambda x: x[-1], x0, constraints=[cons], method="SLSQP", options=dict(maxiter=3000, ftol=1e-12))
        print(" start", b, "LS cost", sol.cost[b], "LS max", d0, "minimax", np.linalg.norm(X(res.x[:-1]) - T, axis=1).max() / diag, res.message)
