"""Minimax (largest vertex distance over the bbox diagonal) flexible translational net near a row's target:
SLSQP from the least-squares fit, over the frame (3), origin (3) and profiles P, Q, Z, W (net origin +
R (P_i, Q_j, Z_i + W_j)).  An upper bound on the class's minimax distance (the net it returns is one)."""
import sys, numpy as np
sys.path.insert(0, "benchmarks"); sys.path.insert(0, ".")
import class_fits as cf
from qmm.pipelines.flexion import subdivided_reference
from numeric.translational_refine import fit_translational_net
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation
rows = sys.argv[1].split(",")
data = cf.table_rows(set(rows))
for r in rows:
    seq, rounds, ref, n = data[r]
    t = subdivided_reference(seq, rounds, ref)
    T = t.V; m, nn = t.grid_shape
    diag = np.linalg.norm(T.max(0) - T.min(0))
    fit = fit_translational_net(T, t.grid_shape)
    def X(z):
        R = fit.R @ Rotation.from_rotvec(z[:3]).as_matrix(); o = fit.origin + z[3:6]; k = 6
        P = z[k:k + m]; k += m; Q = z[k:k + nn]; k += nn; Z = z[k:k + m]; k += m; W = z[k:k + nn]
        C = np.stack([np.broadcast_to(P[:, None], (m, nn)), np.broadcast_to(Q[None, :], (m, nn)), Z[:, None] + W[None, :]], -1)
        return (C @ R.T + o).reshape(-1, 3)
    z0 = np.concatenate([np.zeros(6), fit.P, fit.Q, fit.Z, fit.W])
    d0 = np.linalg.norm(X(z0) - T, axis=1).max() / diag
    x0 = np.concatenate([z0, [d0]])
    cons = {"type": "ineq", "fun": lambda x: x[-1] ** 2 - np.sum((X(x[:-1]) - T) ** 2, axis=1) / diag ** 2}
    res = minimize(lambda x: x[-1], x0, constraints=[cons], method="SLSQP", options=dict(maxiter=3000, ftol=1e-12))
    print(r, "translational LS fit", fit.distance, "start", d0, "minimax", np.linalg.norm(X(res.x[:-1]) - T, axis=1).max() / diag, res.message)
