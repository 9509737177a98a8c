"""Minimax axial T-net near a row's target (notes/small10.md section 2): SLSQP on the epigraph form from the
least-squares fit (numeric.tnet_refine), over a rigid motion and every lambda_i, P_j, mu_i.  An upper bound on
the class's minimax distance.  Run from the repository: python notes/small10_scripts/tnet_minimax.py 17b,18b"""
import sys, numpy as np
sys.path.insert(0, "benchmarks"); sys.path.insert(0, ".")
import class_fits as cf
from qmm.pipelines.flexion import subdivided_reference
from qmm.pipelines.class_refine import _candidate, aligned_distance
from numeric.tnet_refine import fit_axial_tnet_grid, axial_profiles
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation
rows = sys.argv[1].split(",")
data = cf.table_rows(set(rows))
for r in rows:
    seq, rounds, ref, n = data[r]
    target = subdivided_reference(seq, rounds, ref)
    T = target.V; m, nn = target.grid_shape
    diag = np.linalg.norm(T.max(0) - T.min(0))
    fit = fit_axial_tnet_grid(T, target.grid_shape)
    print(r, "LS fit distance", fit.distance, "rms", fit.rms, "transposed", fit.transposed)
    G = T.reshape(m, nn, 3)
    if fit.transposed: G = G.transpose(1, 0, 2)
    mm, n2 = G.shape[:2]
    lam, P, mu = fit.scales, fit.profile, fit.heights
    R0, o0 = fit.R, fit.origin
    def unpack(z):
        w, t = z[:3], z[3:6]; k = 6
        l = z[k:k+mm]; k += mm
        p = z[k:k+2*n2].reshape(n2, 2); k += 2*n2
        h = z[k:k+mm]
        C = np.concatenate([l[:, None, None]*p[None], np.broadcast_to(h[:, None, None], (mm, n2, 1))], axis=-1)
        R = R0 @ Rotation.from_rotvec(w).as_matrix()
        return (C @ R.T + o0 + t).reshape(-1, 3)
    z0 = np.concatenate([np.zeros(6), lam, P.ravel(), mu])
    Gf = G.reshape(-1, 3)
    print(" start max", np.linalg.norm(unpack(z0) - Gf, axis=1).max() / diag)
    z = z0.copy()
    # epigraph SLSQP
    x0 = np.concatenate([z, [np.linalg.norm(unpack(z0) - Gf, axis=1).max() / diag]])
    cons = {"type": "ineq", "fun": lambda x: x[-1]**2 - np.sum((unpack(x[:-1]) - Gf)**2, axis=1) / diag**2}
    res = minimize(lambda x: x[-1], x0, constraints=[cons], method="SLSQP", options=dict(maxiter=2000, ftol=1e-12))
    X = unpack(res.x[:-1])
    print(" minimax", res.x[-1], "actual", np.linalg.norm(X - Gf, axis=1).max()/diag, res.message)
