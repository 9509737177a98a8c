"""Skew-faced V-hedra: isogonal quad meshes with skew faces that flex (issue 9 item 5, Nawratil 2023).

Derivation (checked step by step with the certifier; notes/skew5.md).  At an interior vertex ``v`` of a
grid mesh the four edge directions ``u_E, u_N, u_W, u_S`` (row ``i``: E = (i, j+1), N = (i+1, j), ...)
span the four *corner planes* of its faces; they form a spherical 4-bar whose sides are the corner angles
and whose joint angles are the signed dihedral angles between corner planes,
``theta_E = dih(u_E; u_N -> u_S)``, ``theta_N = dih(u_N; u_W -> u_E)``, ``theta_W = dih(u_W; u_S -> u_N)``,
``theta_S = dih(u_S; u_E -> u_W)``.  With folds ``phi = theta - pi`` and ``y = tan(phi / 2)``:

1. *Isogram* (opposite corner angles equal, ``c_EN = c_WS``, ``c_NW = c_SE``): on each branch of the 4-bar
   ``y_E y_N = Q_v`` is constant and ``y_W = sigma_v y_E``, ``y_S = sigma'_v y_N`` with signs ``sigma`` fixed
   (measured: /tmp-style check in notes/skew5.md, and tests/test_skew_vhedra.py).  In PGL(2, R) acting on
   ``y``: ``y_N = J(Q) y_E`` with ``J(Q) = [[0, Q], [1, 0]]`` (an inversion), ``y_W = D(sigma) y_E``.
2. *Skew faces*: along an edge the dihedral angle measured at its two ends (corner planes of the same two
   faces, same axis orientation) differs by a constant ``delta_e`` (the faces are rigid, so the relative
   rotation about the edge changes both by the same amount); planar faces: ``delta_e = 0``.  In ``y``:
   a rotation ``R(delta) = [[cos delta/2, sin delta/2], [-sin delta/2, cos delta/2]]``.
3. *Flexion*: the folds of all edges follow one parameter iff around every face whose four vertices are
   interior the two paths from the fold ``y_E`` at its corner ``v = (i, j)`` to the fold ``y_W`` at the
   opposite corner ``c = (i+1, j+1)`` are the same Moebius map (w = (i, j+1), n = (i+1, j)):

       M_A = D(s_c) J(Q_c) D(s'_c) R(d_wc) J(Q_w) D(s_w) R(d_vw)
       M_B = R(d_nc) J(Q_n) D(s'_n) R(d_vn) J(Q_v),        C_f = M_B^-1 M_A  ~  I.

   ``C_f`` always fixes the present fold (the mesh exists), so ``C_f ~ I`` is two conditions per face
   (three residuals of rank two).  Planar faces: all ``R = I``, ``C_f`` is diagonal with a fixed point,
   hence ``I``: every V-hedron flexes (Sauer and Graf).  Skew faces: a real condition.
   Then every position of the flexion follows from the folds: each face rigid, the relative rotation of
   two faces about their common edge by the change of its fold (BFS over the faces).

Counting (m x n faces): ``3 (m+1)(n+1) - 6`` shape unknowns, ``2 (m-1)(n-1)`` isogram conditions,
``2 (m-2)(n-2)`` closures: ``-mn + 9m + 9n - 13`` when independent (a lower bound for every component);
measured ranks in notes/skew5.md.

Solving: the paper's regularised Newton (4.3.1): minimum-norm steps ``x <- x - J^+ F(x)`` (numpy lstsq)
from the target itself, so the result is a nearby member (not the nearest: :func:`fit_skew_vhedron` then
takes tangent steps towards the target with the constraint held).  Jacobian by finite differences over a
vertex colouring (each residual depends on vertices at grid distance <= 2 of its vertex or face, so
vertices whose indices agree mod 5 are perturbed together: 75 evaluations at any size).  No library
solves these constraints (scipy.optimize.least_squares would minimise a weighted sum of distance and
residual, not hold the residual at rounding); numpy.linalg.lstsq gives the minimum-norm step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MeshError
from .fitted_net import FittedNet, fit_distances, grid_target

__all__ = ["vhedron_residuals", "vertex_data", "closure_matrices", "project_to_class", "fit_skew_vhedron",
           "SkewVhedronFit", "vhedron_positions", "planarity"]

#: Residual (radians / normalised matrix entries) at which a member is accepted.
MEMBER_TOL = 1e-12
#: Newton iterations of a projection; tangent rounds of a fit.
NEWTON_ITERATIONS = 40
#: Colour period of the finite-difference Jacobian (residual stencils reach grid distance 2).
COLOUR = 5
FD_STEP = 1e-6
#: Largest |fold| on the default stretch of a flexion (rad), as the other class fits.
FOLD_LIMIT = 2.0 * np.pi / 3.0
FLEXION_STRETCH = 1.0
MAX_STEP = 0.01


def _unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _dih(u, p, q):
    """Signed angle about axis u from the projection of p to that of q (all (..., 3))."""
    u = _unit(u)
    P = p - np.sum(p * u, -1, keepdims=True) * u
    Q = q - np.sum(q * u, -1, keepdims=True) * u
    return np.arctan2(np.sum(np.cross(P, Q) * u, -1), np.sum(P * Q, -1))


def _angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, -1))


def vertex_data(G):
    """Per interior vertex (m-2, n-2): corner angles ``c`` (..., 4) in the order EN, NW, WS, SE and the
    dihedral angles ``theta`` (..., 4) in the order E, N, W, S (module docstring)."""
    v = G[1:-1, 1:-1]
    uE, uN, uW, uS = G[1:-1, 2:] - v, G[2:, 1:-1] - v, G[1:-1, :-2] - v, G[:-2, 1:-1] - v
    c = np.stack([_angle(uE, uN), _angle(uN, uW), _angle(uW, uS), _angle(uS, uE)], -1)
    th = np.stack([_dih(uE, uN, uS), _dih(uN, uW, uE), _dih(uW, uS, uN), _dih(uS, uE, uW)], -1)
    return c, th


def _folds(th):
    """y = tan(phi / 2), phi = theta - pi wrapped to (-pi, pi]."""
    return np.tan(0.5 * np.angle(np.exp(1j * (th - np.pi))))


def _mats(kind, a):
    a = np.asarray(a, dtype=np.float64)
    M = np.zeros(a.shape + (2, 2))
    if kind == "J":
        M[..., 0, 1], M[..., 1, 0] = a, 1.0
    elif kind == "D":
        M[..., 0, 0], M[..., 1, 1] = a, 1.0
    else:
        c, s = np.cos(0.5 * a), np.sin(0.5 * a)
        M[..., 0, 0], M[..., 0, 1], M[..., 1, 0], M[..., 1, 1] = c, s, -s, c
    return M


def _signs(x):
    return np.where(x >= 0, 1.0, -1.0)


def closure_matrices(G, signs=None):
    """``C_f`` (m-3, n-3, 2, 2) of every face with four interior vertices (module docstring, step 3),
    normalised to unit Frobenius norm and positive trace, and the branch signs used ``(sigma, sigma')``
    (m-2, n-2) each (measured from ``G`` when ``signs`` is None)."""
    _, th = vertex_data(G)
    y = _folds(th)
    Q = y[..., 0] * y[..., 1]
    if signs is None:
        s, s2 = y[..., 2] / y[..., 0], y[..., 3] / y[..., 1]
    else:
        s, s2 = signs
    d_row = th[:, 1:, 2] - th[:, :-1, 0]            # (m-2, n-3): edge (i, j) -> (i, j+1), W at end minus E
    d_col = th[1:, :, 3] - th[:-1, :, 1]            # (m-3, n-2): edge (i, j) -> (i+1, j), S at end minus N
    J, D, R = (lambda a: _mats("J", a)), (lambda a: _mats("D", a)), (lambda a: _mats("R", a))
    sl_v, sl_w, sl_n, sl_c = (np.s_[:-1, :-1], np.s_[:-1, 1:], np.s_[1:, :-1], np.s_[1:, 1:])
    MA = (D(s[sl_c]) @ J(Q[sl_c]) @ D(s2[sl_c]) @ R(d_col[:, 1:]) @ J(Q[sl_w]) @ D(s[sl_w])
          @ R(d_row[:-1, :]))
    MB = R(d_row[1:, :]) @ J(Q[sl_n]) @ D(s2[sl_n]) @ R(d_col[:, :-1]) @ J(Q[sl_v])
    adj = np.stack([np.stack([MB[..., 1, 1], -MB[..., 0, 1]], -1),
                    np.stack([-MB[..., 1, 0], MB[..., 0, 0]], -1)], -2)     # MB^-1 up to its determinant
    C = adj @ MA
    C = C / np.linalg.norm(C, axis=(-2, -1), keepdims=True)
    C = C * _signs(C[..., 0, 0] + C[..., 1, 1])[..., None, None]
    return C, signs


def vhedron_residuals(G, signs=None):
    """Residuals of the class at grid G (m, n, 3): isogram ``c_EN - c_WS``, ``c_NW - c_SE`` per interior
    vertex, then ``(C12, C21, C11 - C22)`` per closure face (module docstring), flattened."""
    c, _ = vertex_data(G)
    iso = np.stack([c[..., 0] - c[..., 2], c[..., 1] - c[..., 3]], -1).ravel()
    if G.shape[0] < 4 or G.shape[1] < 4:
        return iso
    C, _ = closure_matrices(G, signs)
    clo = np.stack([C[..., 0, 1], C[..., 1, 0], C[..., 0, 0] - C[..., 1, 1]], -1).ravel()
    return np.concatenate([iso, clo])


def _jacobian(G, signs=None, f0=None):
    """Central-difference Jacobian (len(F), m n 3) by vertex colouring (module docstring): vertices whose
    indices agree mod COLOUR are perturbed together; a residual row depends only on vertices within grid
    distance 2 of its owner (vertex or face centre), and that box holds at most one vertex of a colour."""
    m, n, _ = G.shape
    f0 = vhedron_residuals(G, signs) if f0 is None else f0
    h = FD_STEP * float(np.mean(np.linalg.norm(G[:, 1:] - G[:, :-1], axis=-1)))
    Jm = np.zeros((f0.size, m * n * 3))
    ii, jj = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    for (a, b), (rows, cols) in _colour_table(m, n).items():
        mask = (ii % COLOUR == a) & (jj % COLOUR == b)
        for k in range(3):
            Gp, Gm = G.copy(), G.copy()
            Gp[mask, k] += h
            Gm[mask, k] -= h
            df = (vhedron_residuals(Gp, signs) - vhedron_residuals(Gm, signs)) / (2 * h)
            Jm[rows, cols * 3 + k] = df[rows]
    return Jm


_TABLES: dict = {}


def _colour_table(m, n):
    """Per colour (a, b): residual rows and the vertex (flat index) of that colour in each row's stencil
    box (rows without one are left out: they do not depend on that colour)."""
    key = (m, n)
    if key in _TABLES:
        return _TABLES[key]
    oi, oj, rows = [], [], []
    r = 0
    for i in range(1, m - 1):
        for j in range(1, n - 1):
            oi += [i, i]; oj += [j, j]; rows += [r, r + 1]
            r += 2
    if m >= 4 and n >= 4:
        for i in range(1, m - 2):
            for j in range(1, n - 2):
                oi += [i + 0.5] * 3; oj += [j + 0.5] * 3; rows += [r, r + 1, r + 2]
                r += 3
    oi, oj, rows = np.array(oi), np.array(oj), np.array(rows)
    out = {}
    for a in range(COLOUR):
        for b in range(COLOUR):
            lo_i, lo_j = np.ceil(oi - 2).astype(int), np.ceil(oj - 2).astype(int)
            vi = lo_i + np.mod(a - lo_i, COLOUR)
            vj = lo_j + np.mod(b - lo_j, COLOUR)
            ok = (np.abs(vi - oi) <= 2) & (np.abs(vj - oj) <= 2) & (vi >= 0) & (vi < m) & (vj >= 0) & (vj < n)
            if ok.any():
                out[(a, b)] = (rows[ok], vi[ok] * n + vj[ok])
    _TABLES[key] = out
    return out


def planarity(G, interior: bool = False):
    """Largest face planarity of grid G (m, n, 3): distance of a vertex from the plane of the other three
    over the mean edge (numeric.helical_refine's ``skew``).  ``interior``: the four corner faces left out --
    a corner vertex enters no vertex relation, so moving it off its face's plane keeps any member a member
    (a trivial skewness: 4 of the class's directions at every Voss net, notes/skew5.md)."""
    a, b, c, d = G[:-1, :-1], G[:-1, 1:], G[1:, 1:], G[1:, :-1]
    nrm = np.cross(b - a, d - a)
    h = np.abs(np.sum((c - a) * nrm, -1)) / np.maximum(np.linalg.norm(nrm, axis=-1), 1e-300)
    e = np.linalg.norm(b - a, axis=-1).mean()
    if interior:
        h = h.copy()
        h[0, 0] = h[0, -1] = h[-1, 0] = h[-1, -1] = 0.0
    return float(h.max() / e)


def project_to_class(G, signs=None, iterations: int = NEWTON_ITERATIONS, tol: float = MEMBER_TOL):
    """A member of the class near grid G (m, n, 3) by minimum-norm Newton steps (module docstring):
    ``(G_member, signs, residual, iterations)``; ``residual`` the largest |residual| reached (the caller
    decides: no member is claimed above ``tol``)."""
    G = np.array(G, dtype=np.float64)
    f = vhedron_residuals(G, signs)
    it = 0
    for it in range(1, iterations + 1):
        if np.max(np.abs(f)) <= tol:
            break
        J = _jacobian(G, signs, f)
        step = np.linalg.lstsq(J, f, rcond=None)[0]
        for _ in range(20):
            Gn = G - step.reshape(G.shape)
            fn = vhedron_residuals(Gn, signs)
            if np.all(np.isfinite(fn)) and np.max(np.abs(fn)) < np.max(np.abs(f)):
                break
            step = 0.5 * step
        else:
            break
        G, f = Gn, fn
    if signs is None and G.shape[0] >= 3 and G.shape[1] >= 3:
        _, th = vertex_data(G)
        y = _folds(th)
        signs = (_signs(y[..., 0] * y[..., 2]), _signs(y[..., 1] * y[..., 3]))
    return G, signs, float(np.max(np.abs(f))), it


def _rot(axis, angle):
    """Rotation matrices (..., 3, 3) about unit axes (..., 3) by angles (...)."""
    a = _unit(axis)
    K = np.zeros(a.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -a[..., 2], a[..., 1], -a[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _mobius(M, y):
    return (M[..., 0, 0] * y + M[..., 0, 1]) / (M[..., 1, 0] * y + M[..., 1, 1])


def _dmobius(M, y):
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    return det / (M[..., 1, 0] * y + M[..., 1, 1]) ** 2


def _vertex_maps(G, signs):
    """Moebius maps A (m-2, n-2, 2, 2) from y_E at interior vertex (1, 1) to y_E at every interior vertex:
    along interior row 1, then up every column (module docstring, steps 1-2)."""
    _, th = vertex_data(G)
    y = _folds(th)
    Q = y[..., 0] * y[..., 1]
    s, s2 = signs
    d_row = th[:, 1:, 2] - th[:, :-1, 0]
    d_col = th[1:, :, 3] - th[:-1, :, 1]
    I, Jn = Q.shape
    A = np.zeros((I, Jn, 2, 2))
    A[0, 0] = np.eye(2)
    for j in range(1, Jn):
        A[0, j] = _mats("D", s[0, j]) @ _mats("R", d_row[0, j - 1]) @ A[0, j - 1]
    for i in range(1, I):
        step = (_mats("J", Q[i]) @ _mats("D", s2[i]) @ _mats("R", d_col[i - 1]) @ _mats("J", Q[i - 1]))
        A[i] = step @ A[i - 1]
    A = A / np.linalg.norm(A, axis=(-2, -1), keepdims=True)
    return A, y, Q, th


def _edge_fold_changes(G, signs, ts):
    """Fold changes (K, m-1 ... ) of every row edge (m, n-1) and column edge (m-1, n) at parameters ``ts``
    (K,) (change of the fold y_E at vertex (1, 1), radians), and their derivatives d/dt.  Row edge (i, j)
    joins (i, j) and (i, j+1), column edge (i, j) joins (i, j) and (i+1, j); edges on the boundary get 0.
    Raises MeshError where a fold reaches pi (a Moebius image at infinity)."""
    m, n, _ = G.shape
    A, y, Q, th = _vertex_maps(G, signs)
    s, s2 = signs
    phi0 = 2 * np.arctan(y[0, 0, 0])
    K = len(ts)
    dR, dC = np.zeros((K, m, n - 1)), np.zeros((K, m - 1, n))
    vR, vC = np.zeros_like(dR), np.zeros_like(dC)
    for k, t in enumerate(ts):
        y0 = np.tan(0.5 * (phi0 + t))
        dy0 = 0.5 * (1 + y0 * y0)
        yE = _mobius(A, y0)
        dyE = _dmobius(A, y0) * dy0
        if not np.all(np.isfinite(yE)) or np.any(np.abs(yE) > 1e8):
            raise MeshError("the skew V-hedron's flexion leaves its domain (a fold reaches pi)")
        yN, dyN = Q / yE, -Q / (yE * yE) * dyE
        yW, yS = s * yE, s2 * yN
        folds = np.stack([yE, yN, yW, yS], -1)
        dfolds = np.stack([dyE, dyN, s * dyE, s2 * dyN], -1)
        if np.any(~np.isfinite(folds)) or np.any(np.abs(folds) > 1e8):
            raise MeshError("the skew V-hedron's flexion leaves its domain (a fold reaches pi)")
        ph = 2 * np.arctan(folds)
        dph = 2 * dfolds / (1 + folds * folds)
        ph0 = np.angle(np.exp(1j * (th - np.pi)))
        chg = np.angle(np.exp(1j * (ph - ph0)))
        # row edges: from the E fold of the left end where interior, else the W fold of the right end
        dR[k, 1:-1, 1:] = chg[..., 2]
        dR[k, 1:-1, :-1] = chg[..., 0]
        vR[k, 1:-1, 1:] = dph[..., 2]
        vR[k, 1:-1, :-1] = dph[..., 0]
        dC[k, 1:, 1:-1] = chg[..., 3]
        dC[k, :-1, 1:-1] = chg[..., 1]
        vC[k, 1:, 1:-1] = dph[..., 3]
        vC[k, :-1, 1:-1] = dph[..., 1]
    return dR, dC, vR, vC


def vhedron_positions(G, signs, ts):
    """Positions (K, m n, 3), velocities (K, m n, 3) and the largest vertex mismatch between the faces of
    one vertex (the closure defect of the reconstruction) of the flexion of member G at ``ts``: every face
    rigid, face (a, b+1) turned against face (a, b) about their column edge by its fold change, face
    (a+1, b) against (a, b) about their row edge by minus its fold change (module docstring)."""
    m, n, _ = G.shape
    dR, dC, vR, vC = _edge_fold_changes(G, signs, ts)
    X, D, worst = [], [], 0.0
    for k in range(len(ts)):
        Rf = np.zeros((m - 1, n - 1, 3, 3))
        tf = np.zeros((m - 1, n - 1, 3))
        wf = np.zeros((m - 1, n - 1, 3))          # angular velocity (world)
        cf = np.zeros((m - 1, n - 1, 3))          # velocity of the world origin moved with the face
        Rf[0, 0] = np.eye(3)

        def child(Rp, tp, wp, cp, p, q, ang, dang):
            a = _unit(q - p)
            Rl = _rot(a, np.array(ang))
            R = Rp @ Rl
            t = Rp @ (p - Rl @ p) + tp
            aw = Rp @ a
            pw = Rp @ p + tp
            w = wp + dang * aw
            c = cp - dang * np.cross(aw, pw)
            return R, t, w, c

        for b in range(1, n - 1):
            Rf[0, b], tf[0, b], wf[0, b], cf[0, b] = child(Rf[0, b - 1], tf[0, b - 1], wf[0, b - 1], cf[0, b - 1],
                                                           G[0, b], G[1, b], dC[k, 0, b], vC[k, 0, b])
        for a in range(1, m - 1):
            for b in range(n - 1):
                Rf[a, b], tf[a, b], wf[a, b], cf[a, b] = child(Rf[a - 1, b], tf[a - 1, b], wf[a - 1, b],
                                                               cf[a - 1, b], G[a, b], G[a, b + 1],
                                                               -dR[k, a, b], -vR[k, a, b])
        P = np.zeros((m, n, 3))
        V = np.zeros((m, n, 3))
        cnt = np.zeros((m, n, 1))
        first = np.full((m, n, 3), np.nan)
        for a in range(m - 1):
            for b in range(n - 1):
                for (i, j) in ((a, b), (a, b + 1), (a + 1, b + 1), (a + 1, b)):
                    x = Rf[a, b] @ G[i, j] + tf[a, b]
                    if np.isnan(first[i, j, 0]):
                        first[i, j] = x
                    worst = max(worst, float(np.linalg.norm(x - first[i, j])))
                    P[i, j] += x
                    V[i, j] += np.cross(wf[a, b], x) + cf[a, b]
                    cnt[i, j] += 1
        X.append((P / cnt).reshape(-1, 3))
        D.append((V / cnt).reshape(-1, 3))
    return np.array(X), np.array(D), worst


#: Relative singular value below which a direction counts as free (the pseudo-inverse's cut, 4.3.1).
RANK_TOL = 1e-8
#: Residual at which a trial step of the fit counts as back on the class (the final polish goes lower).
STEP_TOL = 1e-9
#: Chord-Newton corrections of a trial step (Jacobian frozen at the step's base).
CHORD_ITERATIONS = 30
#: Shortest fraction of a tangent step tried, and Newton iterations of a step the chord did not carry back.
LAMBDA_MIN = 1e-4
NEWTON_FALLBACK = 12
#: Default budget of a fit by grid size: (largest vertex count, tangent rounds, Newton fallback iterations).
#: Measured on row 17b (49 vertices, load ~10, CPU s): 10 rounds with the fallback 7.7e-2 in 67 s, 20
#: rounds without it 8.1e-2 in 5 s (Voss start 1.0e-1); the fallback's fresh Jacobians and least squares
#: dominate, so larger grids go without it and with fewer rounds.
FIT_BUDGET = ((100, 20, NEWTON_FALLBACK), (200, 20, 0), (None, 6, 0))
#: Evaluations (residual vectors; a Jacobian counts 151) after which the tangent descent stops with what it
#: has (checked before each round and each trial step; one trial may overshoot it by at most
#: 1 + CHORD_ITERATIONS + 151 * NEWTON_FALLBACK).  Above the largest count of the existing callers (the tests:
#: 6,177; benchmarks/class_fits.py --inputs fits none, all beyond 5 x 5 faces) and of Voss / translational
#: targets up to 5 x 5 faces (at most 8,778; notes/skewcap9.md), so those fits are unchanged.  It bounds the
#: fits whose steps the chord never carries back (T-net targets: every trial then runs the Newton fallback,
#: ~25,000 evaluations a round; the 2 x 2-face T-net refined once ran > 400 s, t_net(3, 3) 169,338 in 85 s);
#: ~9 s CPU on a 5 x 5-vertex grid.
FIT_EVALUATIONS = 10_000
#: The Voss-net start on grids above VOSS_START_FULL vertices stops after VOSS_START_EVALUATIONS
#: evaluations (qmm.pipelines.class_refine's cap of the Voss fit, for the same reason).
VOSS_START_FULL, VOSS_START_EVALUATIONS = 100, 20


def _pinv_apply(U, s, Vt, k):
    inv = 1.0 / s[:k]
    return lambda f: Vt[:k].T @ (inv * (U[:, :k].T @ f))


def _chord(G, signs, apply, tol):
    """Chord-Newton corrections of G back onto the class (Jacobian pseudo-inverse ``apply`` frozen):
    ``(G, residual, evaluations)``."""
    f = vhedron_residuals(G, signs)
    ev = 1
    for _ in range(CHORD_ITERATIONS):
        r = float(np.max(np.abs(f))) if np.all(np.isfinite(f)) else np.inf
        if r <= tol or not np.isfinite(r):
            return G, r, ev
        Gn = G - apply(f).reshape(G.shape)
        fn = vhedron_residuals(Gn, signs)
        ev += 1
        if not np.all(np.isfinite(fn)) or np.max(np.abs(fn)) >= r:
            return G, r, ev
        G, f = Gn, fn
    r = float(np.max(np.abs(f)))
    return G, r, ev


def _voss_start(T, grid_shape):
    from .voss_refine import fit_voss_net
    cap = {} if T.shape[0] <= VOSS_START_FULL else {"max_evaluations": VOSS_START_EVALUATIONS}
    return fit_voss_net(T, grid_shape, **cap).positions


def _tangent_descent(G, signs, Tg, rounds, fallback=NEWTON_FALLBACK, budget=FIT_EVALUATIONS):
    """Tangent steps of member G towards the target grid Tg, each corrected back onto the class (chord
    Newton with the round's Jacobian, then Newton with fresh ones): every round tries the whole step to the
    target's projection on the tangent space first, then halves it (a long step projected back goes
    farther along the curved class than short ones: 17b's fit reached 7.0e-2 so and stalled at 8.1e-2 with a
    trust region grown from small steps, measured).  Stops with what it has once ``budget`` evaluations are
    spent (FIT_EVALUATIONS): ``(G, evaluations, rounds done, stopped on the budget)``."""
    ev, done, stopped = 0, 0, False
    for done in range(1, rounds + 1):
        if ev >= budget:
            stopped, done = True, done - 1
            break
        f = vhedron_residuals(G, signs)
        J = _jacobian(G, signs, f)
        ev += 1 + 150
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        k = int(np.sum(s > RANK_TOL * s[0]))
        g = (Tg - G).ravel()
        step = (g - Vt[:k].T @ (Vt[:k] @ g)).reshape(G.shape)
        apply = _pinv_apply(U, s, Vt, k)
        d0 = float(np.linalg.norm(Tg - G))
        lam, moved = 1.0, False
        while lam >= LAMBDA_MIN:
            if ev >= budget:
                stopped = True
                break
            trial = G + lam * step
            Gn, r, e = _chord(trial, signs, apply, STEP_TOL)
            ev += e
            if r > STEP_TOL and fallback > 0:    # the frozen Jacobian did not carry it back: Newton
                Gn, _, r, e = project_to_class(trial, signs, iterations=fallback, tol=STEP_TOL)
                ev += e * 151
            if r <= STEP_TOL and np.linalg.norm(Tg - Gn) < d0:
                G, moved = Gn, True
                break
            lam *= 0.5
        if not moved:
            break
    return G, ev, done, stopped


@dataclass(frozen=True)
class SkewVhedronFit(FittedNet):
    """The fitted skew-faced V-hedron (module docstring): FittedNet's fields, ``signs`` (the branch signs
    of its vertices), ``residual`` (largest |residual| of the class at the fitted net), ``skew`` (largest
    face planarity over the mean edge), ``start_distance`` (the Voss-net start's distance to the target),
    ``rounds`` (tangent steps taken), ``skew_interior`` (the same without the four corner faces: above
    rounding only when the net is skew beyond its free corners), ``stopped_on_budget`` (the tangent descent
    stopped on FIT_EVALUATIONS before its rounds or its step halvings ran out)."""

    signs: tuple = ()
    residual: float = 0.0
    skew: float = 0.0
    start_distance: float = 0.0
    rounds: int = 0
    skew_interior: float = 0.0
    stopped_on_budget: bool = False

    def flexion(self, n_positions: int, t_range=None):
        """N exact positions (numeric.MeshSequence, exact velocities) of the fitted net; position 0 is the
        net.  Parameter: the change of the fold of edge E at interior vertex (1, 1) (radians); default
        stretch FLEXION_STRETCH on the side the flexion reaches, shortened to keep every fold within
        FOLD_LIMIT."""
        from .mesh import MeshSequence, grid_faces
        m, n = self.grid_shape
        G = self.positions.reshape(m, n, 3)
        if t_range is None:
            t_range = (0.0, _stretch(G, self.signs))
        ts = np.linspace(float(t_range[0]), float(t_range[1]), int(n_positions))
        X, D, worst = vhedron_positions(G, self.signs, ts)
        meta = dict(name="skew_vhedron_fit", flexible=True, planar=False, parameter="fold change at vertex "
                    "(1, 1), edge E (rad)", parameter_values=ts, reconstruction_defect=worst)
        return MeshSequence(X, grid_faces(m, n), (m, n), velocities=D, meta=meta)


def _stretch(G, signs):
    """The default end of the flexion's parameter: of the two sides (+-FLEXION_STRETCH), the one whose
    reachable stretch (every fold within FOLD_LIMIT, no fold at pi) moves the folds most."""
    from .linkage import fold_angles
    from .mesh import grid_faces
    F = grid_faces(G.shape[0], G.shape[1])
    best = (0.0, 0.0)
    for side in (FLEXION_STRETCH, -FLEXION_STRETCH):
        ts = np.linspace(0.0, side, 41)[1:]
        try:
            X, _, _ = vhedron_positions(G, signs, np.concatenate([[0.0], ts]))
        except MeshError:
            X = None
        if X is None:          # the domain ends on this side: sample by sample
            X = [vhedron_positions(G, signs, [0.0])[0][0]]
            for t in ts:
                try:
                    X.append(vhedron_positions(G, signs, [t])[0][0])
                except MeshError:
                    break
            X = np.array(X)
        _, psi = fold_angles(X, F)
        within = np.all(np.abs(psi) <= FOLD_LIMIT, axis=1)
        k = X.shape[0] - 1 if within.all() else int(np.argmin(within)) - 1
        if k >= 2:
            motion = float(np.max(np.abs(psi[k] - psi[0])))
            if motion > best[1]:
                best = (float(np.concatenate([[0.0], ts])[k]), motion)
    if best[1] == 0.0:
        raise MeshError("the skew V-hedron's flexion has no stretch within the fold limit")
    return best[0]


def _budget(n_vertices):
    for top, rounds, fallback in FIT_BUDGET:
        if top is None or n_vertices <= top:
            return rounds, fallback
    return FIT_BUDGET[-1][1:]


def fit_skew_vhedron(target, grid_shape, start=None, rounds=None, fallback=None) -> SkewVhedronFit:
    """A skew-faced V-hedron near ``target`` (nV, 3) on a ``grid_shape`` vertex grid: from ``start`` (nV, 3;
    default the nearest Voss net, numeric.voss_refine, itself a member with planar faces) by trust-region
    tangent steps towards the target with the class held, then Newton polish (module docstring).  Not the
    nearest member in general: a local descent from the start.  ``rounds`` / ``fallback``: tangent steps
    and Newton iterations of a step the chord does not carry back (default FIT_BUDGET by grid size).  Raises MeshError for a grid below 4 x 4
    vertices or a start that is not (and cannot be projected onto) a member."""
    m, n, T, Tg, diag = grid_target(target, grid_shape, "a skew V-hedron fit")
    if m < 4 or n < 4:
        raise MeshError("a skew V-hedron fit needs at least 4 x 4 vertices (one face with interior corners)")
    S = _voss_start(T, (m, n)) if start is None else np.asarray(start, dtype=np.float64)
    G, signs, res, it = project_to_class(S.reshape(m, n, 3), tol=STEP_TOL)
    if res > STEP_TOL:
        raise MeshError(f"the skew V-hedron fit's start is not a member (residual {res:.1e})")
    d_start = fit_distances(G.reshape(-1, 3), T)[0]
    b_rounds, b_fallback = _budget(m * n)
    rounds = b_rounds if rounds is None else int(rounds)
    fallback = b_fallback if fallback is None else int(fallback)
    G, ev, done, stopped = _tangent_descent(G, signs, Tg, rounds, fallback)
    G, _, res, it2 = project_to_class(G, signs, iterations=8, tol=MEMBER_TOL)
    X = G.reshape(-1, 3)
    dist, rms = fit_distances(X, T)
    return SkewVhedronFit((m, n), X, dist, rms, int(ev + it + it2), signs, res, planarity(G), d_start, done,
                          planarity(G, interior=True), stopped)
