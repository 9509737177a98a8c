import pickle, time, sys, numpy as np
import numeric.voss_refine as vr, numeric.angle_mesh as am
from numeric.rigid_motion import aligned_onto_derivative, proper_rigid_motion, _vertex_mean, _rows_times
from numeric.catalog.voss import voss_sectors_tangents
d = pickle.load(open("/tmp/voss11/zs.pkl", "rb"))
def tm(f, reps=7):
    b = 1e9
    for _ in range(reps):
        t = time.process_time(); r = f(); b = min(b, time.process_time() - t)
    return 1e3 * b, r
for key in [("16b", 1), ("16b", 0), ("23r", 1)]:
    c = d[key]; T = c["target"]; m, n = c["gs"]
    z, cut = c["zs"][len(c["zs"]) // 2]
    ar, ac, x, y, L = vr._unpack(z, cut)
    from numeric.catalog.voss import voss_sectors
    S = voss_sectors(ar, ac, x, y)
    rf, cf = vr._folds(x, y, m, n, 0.0)
    X = am.planar_mesh_from_angles(S, rf[0], cf[0], **L).positions
    tj, P = tm(lambda: vr.positions_jacobian(z, cut, (m, n)))
    tk, dA = tm(lambda: aligned_onto_derivative(X, P, T))
    # pieces of positions_jacobian
    na = int(cut[3])
    dar, dac, dx, dy = np.split(np.eye(na), cut[:3], axis=1)
    dac = np.concatenate([dar[:, :1], dac], axis=1)
    ts, (S2, dS) = tm(lambda: voss_sectors_tangents(ar, ac, x, y, dar, dac, dx, dy, sectors=S))
    g = 2 / (1 + x * x), 2 / (1 + y * y)
    drf = np.repeat((dx * g[0])[:, :, None], n - 1, axis=2)
    dcf = np.repeat((dy * g[1])[:, None, :], m - 1, axis=1)
    lengths = [L[k] for k in vr._LENGTH_KEYS]
    sizes = [v.size for v in lengths]
    dL = np.split(np.diag(np.concatenate(lengths)), np.cumsum(sizes)[:-1], axis=1)
    tg, (vals, tans) = tm(lambda: am._glue_tangents(S, rf[0][:, 1:], cf[0][1:, :], dS, drf[:, :, 1:], dcf[:, 1:, :]))
    tp, _ = tm(lambda: am._place_tangents(vals, tans, lengths, dL, m, n))
    # J^T J
    J = dA.reshape(z.size, -1).T.copy()
    tn, _ = tm(lambda: J.T @ J)
    # kabsch parts
    R, _ = proper_rigid_motion(X, T)
    Ac = X - X.mean(0); Bc = T - T.mean(0)
    tmn, mu = tm(lambda: _vertex_mean(P))
    tsub, dAc = tm(lambda: P - mu)
    tein, _ = tm(lambda: np.einsum("kvi,vj->kij", dAc, Bc))
    tmat, _ = tm(lambda: dAc @ R.T)
    dR = np.zeros((z.size, 3, 3))
    trt, _ = tm(lambda: _rows_times(Ac, dR + R, dAc @ R.T))
    print(key, P.shape, f"jac {tj:.2f} = sect {ts:.2f} glue {tg:.2f} place {tp:.2f}; kabsch {tk:.2f} (mean {tmn:.2f} sub {tsub:.2f} einsum {tein:.2f} matRT {tmat:.2f} rows_times+mat {trt:.2f}); JTJ {tn:.2f}")
