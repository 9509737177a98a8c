import sys; sys.path.insert(0, __file__.rsplit("/", 1)[0])
import numpy as np
from coll_brute import run
from numeric.catalog import miura_ori, voss_net, t_net, flat_foldable_3x3, translational_net
F2 = np.array([[0, 1, 2, 3], [4, 5, 6, 7]])
sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
bads = 0
# two parallel squares at d x edge, offsets; scalings and shifts
for d in (0.5e-9, 1.2e-9, 1.9e-9, 2.1e-9, 3e-9, 1e-6, 0.3):
    for sc, sh in ((1.0, 0.0), (1e-6, 0.0), (1e6, 0.0), (1.0, 1e8), (1e-6, 1e3)):
        for off in (np.array([0.3, 0.2, d]), np.array([1.0 + d, 0.0, 0.0]), np.array([1 + d * 0.6, 1 + d * 0.8, 0.0])):
            X = np.concatenate([sq, sq + off]) * sc + sh
            bads += len(run(f"2sq d={d:g} sc={sc:g} sh={sh:g} o={off[0]:.2g}", X[None], F2, continuous=False))
# a moving pair: approach then leave (3 positions)
for d in (1.5e-9, 5e-9):
    P = np.stack([np.concatenate([sq, sq + [0.2, 0.1, z]]) for z in (0.5, d, 0.5)])
    bads += len(run(f"2sq moving d={d:g}", P, F2))
# catalogue flexions, scaled / shifted
for name, seq in (("miura4x4", miura_ori(4, 4, n_positions=5)), ("voss4x4", voss_net(4, 4, seed=2, n_positions=4)),
                  ("tnet4x5", t_net(4, 5, seed=1, n_positions=4)), ("ff3x3", flat_foldable_3x3(seed=3, n_positions=5)),
                  ("trans4x4", translational_net(4, 4, seed=1, n_positions=4))):
    for sc, sh in ((1.0, 0.0), (1e-6, 0.0), (1e6, 0.0), (1.0, 1e8)):
        bads += len(run(f"{name} sc={sc:g} sh={sh:g}", np.asarray(seq.positions) * sc + sh, seq.faces))
# Miura folded nearly shut (gamma near pi/2?) over a wide range
try:
    seq = miura_ori(4, 4, n_positions=6, t_range=(0.05, 3.1))
    bads += len(run("miura4x4 fold to near flat", seq.positions, seq.faces))
except Exception as e:
    print("miura wide:", e)
print("BAD total", bads)
