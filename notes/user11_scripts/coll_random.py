"""user11 item 3b: random crumpled grids (3x3 .. 3x4 faces), one or two positions, brute force vs the report."""
import sys; sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
from coll_brute import run
from numeric.mesh import grid_faces
rng = np.random.default_rng(2400)
bad = 0
for k in range(120):
    m, n = (4, 4) if k % 2 else (4, 5)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    V = np.stack([i, j, np.zeros_like(i)], -1).reshape(-1, 3).astype(float)
    amp = [0.2, 0.5, 0.9][k % 3]
    P = np.stack([V + amp * rng.normal(size=V.shape) for _ in range(1 + k % 2)])
    sc = [1.0, 1e-6, 1e6, 1.0][k % 4]; sh = 1e8 if k % 4 == 3 else 0.0
    bad += len(run(f"rand{k} amp={amp} sc={sc:g} sh={sh:g}", P * sc + sh, grid_faces(m, n)))
print("BAD total", bad)
