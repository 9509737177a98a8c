import numpy as np, sys
sys.path.insert(0, "tests")
from test_helical_reach11 import _fit, BOTH_END, CROSSING, NEAR_TURN, _face_distances
from numeric.helical_refine import _invariants, helical_family
for params in [(1.0, 0.35, 0.12, 0.08, 0.3), BOTH_END, *CROSSING, NEAR_TURN]:
    fit = _fit(params, (5, 6))
    for n in (4, 8, 21):
        seq = fit.flexion(n)
        d0 = _face_distances(seq.positions[0], seq.faces)
        iso = max(np.abs(_face_distances(X, seq.faces) - d0).max() for X in seq.positions) / d0.max()
        fam, _ = helical_family(*params, seq.meta["parameter_values"])
        c0 = _invariants(*params)
        inv = max(np.abs(_invariants(*p) - c0).max() for p in fam) / np.abs(c0).max()
        print(f"{str(params[:2]):45s} n={n:2d} iso {iso:.1e} inv {inv:.1e} end {seq.meta['parameter_values'][-1]:+.3f}")
