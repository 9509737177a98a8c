import numpy as np
from numeric.helical_refine import helical_positions, HelicalFit, fit_distances, helical_family
import sys
sys.path.insert(0, "tests")
from test_helical_reach11 import _fit, BOTH_END, CROSSING, NEAR_TURN
for params in [(1.0, 0.35, 0.12, 0.08, 0.3), BOTH_END, CROSSING[0], NEAR_TURN]:
    fit = _fit(params, (5, 6))
    st = fit._stretch()
    ts = np.linspace(0, st, 6)
    X, D = fit._positions(ts)
    for h in (1e-3, 1e-4, 1e-5, 1e-6):
        # 4-point stencil for higher accuracy
        f = lambda s: fit._positions(ts + s)[0] if True else None
        try:
            fd = (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)
        except Exception as e:
            print(params[:2], h, "err", e); continue
        print(f"{str(params[:2]):45s} stretch {st:+.3f} h={h:g} rel err {np.abs(fd - D).max() / np.abs(D).max():.2e}")
