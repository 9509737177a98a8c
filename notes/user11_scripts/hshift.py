import sys, numpy as np
sys.path.insert(0, __file__.rsplit("/", 1)[0])
from numeric.helical_refine import fit_helical_lattice, helical_positions
from numeric import QuadMesh
from numeric.catalog import perturb
from numeric.mesh import grid_faces
p = (1.0, 0.35, 0.12, 0.08, 0.3, 0.1, 0.0); shape = (6, 6)
V = helical_positions(*p, shape) @ np.linalg.qr(np.random.default_rng(10).normal(size=(3, 3)))[0].T
m = perturb(QuadMesh(V, grid_faces(*shape), shape), 1e-3, seed=10)
for sh in (0.0, 1e3, 1e5, 1e6, 1e7, 1e8):
    T = np.asarray(m.V) + sh
    f = fit_helical_lattice(T, shape)
    c = T.mean(0)
    g = fit_helical_lattice(T - c, shape)
    print(f"shift {sh:g}: distance {f.distance:.3e} evals {f.evaluations}; centred {g.distance:.3e} evals {g.evaluations}")
