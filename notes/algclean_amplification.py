"""Defect amplification of optimised flexions: certified defect / E_max on the solver's sequences.

Run from the repository root: ``python notes/algclean_amplification.py`` (about 25 s).  Sequences: the 3.5.3
interpolation of random skew 3x3 grids (seeds 4..13, those the solver finishes) and 3.5.2 handle flexions of
catalogue meshes, each N = 20, certified at tol 1e-4 rad.  Output of 2026-12-17 is in notes/algclean.md.
"""
import sys
sys.path.insert(0, ".")
import numeric.catalog as cat
from algebra.certificate import certify_sequence
from numeric.flexion import handle_flexion, interpolate
from numeric.starts import random_skew_grid, second_position
def cert(seq):
    return certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=1e-4, velocities=seq.velocities,
                            accelerations=seq.accelerations)
rows = []
for seed in range(4, 14):
    M, Mp, _ = second_position(random_skew_grid(3, 3, seed=seed), t=0.6)
    res = interpolate(M, Mp, n_positions=20)
    if not res.success: print("seed", seed, "no success"); continue
    c = cert(res.sequence)
    rows.append((f"interpolate skew 3x3 seed {seed}", c.verdict, c.isometry["E_max"], c.flexibility_defect_lower, c.flexibility_defect))
for name, m in (("miura 3x3", cat.miura_ori(3, 3, n_positions=2).mesh(0)), ("miura 4x4", cat.miura_ori(4, 4, n_positions=2).mesh(0)), ("voss 3x3", cat.voss_net(3, 3, n_positions=2).mesh(0)), ("tnet 3x3", cat.t_net(3, 3, n_positions=2).mesh(0))):
    res = handle_flexion(m, n_positions=20, rel_range=0.05)
    c = cert(res.sequence)
    rows.append((f"handle {name}", c.verdict, c.isometry["E_max"], c.flexibility_defect_lower, c.flexibility_defect))
for r in rows:
    print(f"{r[0]:32s} {r[1]:10s} E_max {r[2]:.2e} defect [{r[3]:.2e}, {r[4]:.2e}]  ratio {r[3]/max(r[2],1e-300):.0f}-{r[4]/max(r[2],1e-300):.0f}")
