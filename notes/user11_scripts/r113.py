import sys; sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
from coll_brute import brute
from numeric.mesh import grid_faces
from algebra.collisions import check_collisions
rng = np.random.default_rng(2400)
for k in range(120):
    m, n = (4, 4) if k % 2 else (4, 5)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    V = np.stack([i, j, np.zeros_like(i)], -1).reshape(-1, 3).astype(float)
    amp = [0.2, 0.5, 0.9][k % 3]
    P = np.stack([V + amp * rng.normal(size=V.shape) for _ in range(1 + k % 2)])
    sc = [1.0, 1e-6, 1e6, 1.0][k % 4]; sh = 1e8 if k % 4 == 3 else 0.0
    if k == 113:
        P = P * sc; F = grid_faces(m, n)
        np.savez("/tmp/user11/r113.npz", positions=P, faces=F)
        rep = check_collisions(P, F)
        E = P[0][F] - P[0][np.roll(F, -1, axis=1)]; s = np.linalg.norm(E, axis=2).mean()
        print(rep.summary, rep.closest_approach, [ (brute(X, F)[0] / s, brute(X, F)[1]) for X in P])
