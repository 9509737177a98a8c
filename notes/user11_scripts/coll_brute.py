"""user11 item 3: algebra.collisions' closest approach against an independent brute force over every pair of
triangles of different faces that is not a hinge (own closed-form point-triangle / segment-segment minima and a
Moller-Trumbore crossing test; nothing from algebra.collisions).  python coll_brute.py"""
import sys
import numpy as np
from algebra.collisions import check_collisions, CollisionOptions

def pt_seg(p, a, b):
    ab = b - a; t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0, 1)
    return np.linalg.norm(p - (a + t * ab))

def pt_tri(p, a, b, c):
    n = np.cross(b - a, c - a); nn = np.dot(n, n)
    if nn > 0:
        q = p - np.dot(p - a, n) / nn * n
        # barycentric of q
        v0, v1, v2 = b - a, c - a, q - a
        d00, d01, d11, d20, d21 = v0 @ v0, v0 @ v1, v1 @ v1, v2 @ v0, v2 @ v1
        den = d00 * d11 - d01 * d01
        v = (d11 * d20 - d01 * d21) / den; w = (d00 * d21 - d01 * d20) / den
        if v >= 0 and w >= 0 and v + w <= 1:
            return abs(np.dot(p - a, n)) / np.sqrt(nn)
    return min(pt_seg(p, a, b), pt_seg(p, b, c), pt_seg(p, c, a))

def seg_seg(p1, q1, p2, q2):
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, b, c, f = d1 @ d1, d2 @ d2, d1 @ d2, d1 @ r, d2 @ r
    best = min(pt_seg(p1, p2, q2), pt_seg(q1, p2, q2), pt_seg(p2, p1, q1), pt_seg(q2, p1, q1))
    den = a * e - b * b
    if den > 1e-30 * a * e:
        s = (b * f - c * e) / den; t = (a * f - b * c) / den
        if 0 <= s <= 1 and 0 <= t <= 1:
            best = min(best, np.linalg.norm(p1 + s * d1 - p2 - t * d2))
    return best

def seg_crosses_tri(p, q, a, b, c):
    d = q - p; e1, e2 = b - a, c - a
    h = np.cross(d, e2); det = e1 @ h
    if abs(det) < 1e-300: return False
    s = p - a; u = (s @ h) / det
    if u < 0 or u > 1: return False
    qq = np.cross(s, e1); v = (d @ qq) / det
    if v < 0 or u + v > 1: return False
    t = (e2 @ qq) / det
    return 0 <= t <= 1

def seg_tri(p, q, a, b, c):
    if seg_crosses_tri(p, q, a, b, c): return 0.0
    return min(pt_tri(p, a, b, c), pt_tri(q, a, b, c), seg_seg(p, q, a, b), seg_seg(p, q, b, c), seg_seg(p, q, c, a))

def tri_tri(A, B):
    for X, Y in ((A, B), (B, A)):
        for k in range(3):
            if seg_crosses_tri(X[k], X[(k + 1) % 3], *Y): return 0.0
    d = min(min(pt_tri(A[k], *B) for k in range(3)), min(pt_tri(B[k], *A) for k in range(3)))
    for k in range(3):
        for l in range(3):
            d = min(d, seg_seg(A[k], A[(k + 1) % 3], B[l], B[(l + 1) % 3]))
    return d

def brute(X, F):
    T = np.concatenate([F[:, [0, 1, 2]], F[:, [0, 2, 3]]]); tf = np.concatenate([np.arange(len(F))] * 2)
    best = (np.inf, None)
    for i in range(len(T)):
        for j in range(i + 1, len(T)):
            if tf[i] == tf[j]: continue
            sh = [v for v in T[i] if v in T[j]]
            if len(sh) >= 2: continue
            if len(sh) == 0:
                g = tri_tri(X[T[i]], X[T[j]])
            else:
                v = sh[0]; oi = [u for u in T[i] if u != v]; oj = [u for u in T[j] if u != v]
                g = min(seg_tri(X[oi[0]], X[oi[1]], *X[T[j]]), seg_tri(X[oj[0]], X[oj[1]], *X[T[i]]))
            if g < best[0]: best = (g, (int(tf[i]), int(tf[j])))
    return best

def run(name, P, F, continuous=True):
    P = np.asarray(P, float); F = np.asarray(F)
    rep = check_collisions(P, F, CollisionOptions(continuous=continuous))
    ca = rep.closest_approach
    E = P[0][F] - P[0][np.roll(F, -1, axis=1)]; scale = np.linalg.norm(E, axis=2).mean()
    upto = P.shape[0] if rep.first is None else rep.first["position"] + 1
    per = [brute(X, F) for X in P]
    bmin_all = min(g for g, _ in per) / scale
    bmin_upto = min(g for g, _ in per[:upto]) / scale
    bad = []
    if ca["at_least"] > bmin_upto * (1 + 1e-12) + 1e-300: bad.append("at_least > brute (computed range)")
    if ca["at_least"] > bmin_all * (1 + 1e-12) + 1e-300: bad.append("at_least > brute (all positions)")
    if ca["exact"] and abs(ca["gap"] - bmin_upto) > 1e-9 * max(bmin_upto, ca['reach']): bad.append("exact gap != brute")
    if np.isfinite(ca["gap"]) and ca["gap"] < bmin_upto * (1 - 1e-9) - 1e-300: bad.append("gap < true min")
    print(f"{name:32s} {rep.status:15s} first={None if rep.first is None else (rep.first['position'], round(rep.first['parameter'],4), rep.first['kind'])} "
          f"gap={ca['gap']:.6g} exact={ca['exact']} at_least={ca['at_least']:.3g} reach={ca['reach']:.3g} "
          f"brute={bmin_upto:.6g} brute_all={bmin_all:.6g} {'BAD: ' + '; '.join(bad) if bad else 'ok'}", flush=True)
    return bad
