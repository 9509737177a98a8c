"""tests/data/veval10_voss_targets.npz from /tmp/veval10/zs.pkl (capz.py): Table 1 rows 16b / 23r's Voss targets and
parameter vectors their fits evaluated (first, middle, last, and the barrier-active ones: an edge below e_b)."""
import pickle
import numpy as np
import numeric.voss_refine as vr
from numeric.mesh import grid_faces
zs = pickle.load(open("/tmp/veval10/zs.pkl", "rb"))
out = {}
for name, key in (("16b_r2", ("16b", 1)), ("23r_r2", ("23r", 1)), ("23r_r1", ("23r", 0))):
    rec = zs[key]; c = rec["call"]; cut, gs = rec["cut"], rec["gs"]; m, n = gs
    T = c["target"]
    e_min = float(vr._edges(T, grid_faces(m, n)).min())
    E = vr._grid_edges(m, n)
    act = []
    for i, z in enumerate(rec["jac"]):
        ar, ac, xx, yy, L = vr._unpack(z, cut)
        rf, cf = vr._folds(xx, yy, m, n, 0.0)
        X = vr.planar_mesh_from_angles(vr.voss_sectors(ar, ac, xx, yy), rf[0], cf[0], **L).positions
        if np.any(vr._barrier(X, E, vr.BARRIER_FRACTION * e_min, vr.MIN_EDGE_FRACTION * e_min)[0] > 0):
            act.append(i)
    J = len(rec["jac"])
    pick = sorted(set([0, J // 2, J - 1] + act[:2]))
    print(name, gs, "jacobians", J, "barrier active at", act[:10], "picked", pick)
    out[name + "_target"] = T
    out[name + "_grid"] = np.array(gs)
    out[name + "_cut"] = np.asarray(cut)
    out[name + "_cap"] = np.array(c["max_evaluations"])
    if c["reference"] is not None:
        out[name + "_reference"] = c["reference"]
    out[name + "_z"] = np.stack([rec["jac"][i] for i in pick])
    out[name + "_zres"] = np.stack([rec["resid"][i] for i in (0, len(rec["resid"]) // 3, len(rec["resid"]) - 1)])
np.savez_compressed("tests/data/veval10_voss_targets.npz", **out)
