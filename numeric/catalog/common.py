"""Helpers shared by the catalogue's generators: argument checks, parameter samples,
the MeshSequence with exact or Richardson-extrapolated velocities, domain scans,
smooth random data, sequences built from sector angles (numeric.angle_mesh), face
convexity, Q-net projection and wavy target grids.
"""
from __future__ import annotations

import numpy as np

from ..angle_mesh import planar_mesh_from_angles
from ..errors import MeshError
from ..face_geometry import face_normals
from ..mesh import MeshSequence, grid_faces
from ..tolerances import CLOSURE_DEFECT_MAX, DERIVATIVE_STEP


_H = DERIVATIVE_STEP  # step of the Richardson-extrapolated five-point derivative


def _int(x, name, lo):
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)) or x < lo:
        raise MeshError(f"{name} must be an integer >= {lo}, got {x!r}")
    return int(x)


def _positive(x, name):
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise MeshError(f"{name} must be a number, got {x!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise MeshError(f"{name} must be positive and finite, got {x!r}")
    return x


def _parameters(t_range, n_positions, domain, default, what):
    """Parameter samples: n_positions values evenly spaced from t_range[0] to t_range[1]
    (either order), all inside the open domain."""
    N = _int(n_positions, "n_positions", 1)
    lo_d, hi_d = domain
    if t_range is None:
        t_range = default
    try:
        lo, hi = (float(v) for v in t_range)
    except (TypeError, ValueError):
        raise MeshError(f"t_range must be two numbers (lo, hi), got {t_range!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise MeshError(f"t_range must be two finite numbers, got {t_range!r}")
    if min(lo, hi) <= lo_d or max(lo, hi) >= hi_d:
        raise MeshError(f"t_range ({lo:.6g}, {hi:.6g}) leaves the domain ({lo_d:.6g}, {hi_d:.6g}) "
                        f"of {what} where the closed form exists")
    return np.linspace(lo, hi, N)


def _five_point(fn, ts, h):
    return (fn(ts - 2 * h) - 8 * fn(ts - h) + 8 * fn(ts + h) - fn(ts + 2 * h)) / (12 * h)


def _sequence(name, fn, ts, F, grid_shape, velocities, domain, meta, deriv=None):
    """Positions fn(ts) (N, nV, 3) as a MeshSequence, with velocities d fn / dt.

    deriv : the exact derivative where the class has one in closed form;
    otherwise Richardson-extrapolated five-point differences (steps _H and
    _H/2, error O(h^6), about 1e-12 relative on the catalogue).
    """
    P = fn(ts)
    D = None
    if velocities and deriv is not None:
        D = deriv(ts)
    elif velocities:
        lo, hi = domain
        if np.any(ts - 2 * _H <= lo) or np.any(ts + 2 * _H >= hi):
            raise MeshError(f"{name}: t_range is within {2 * _H} of the end of the domain; "
                            f"the velocities need room (pass velocities=False)")
        D = (16 * _five_point(fn, ts, _H / 2) - _five_point(fn, ts, _H)) / 15
    meta = dict(meta)
    meta.update(name=name, parameter_values=np.asarray(ts), domain=tuple(float(x) for x in domain))
    return MeshSequence(P, F, grid_shape, velocities=D, meta=meta)


def _scan_domain(ok, limit, step=0.01):
    """Largest interval around 0 (within +-limit) where ok(t) holds, by scan and 32-section.

    ok : vectorised predicate on an array of parameters.  The scan uses
    ``step``; a failure narrower than the step may be missed (documented).
    """
    bounds = []
    for sgn in (-1.0, 1.0):
        ts = sgn * np.arange(step, limit + step / 2, step)
        good = ok(ts)
        if good.all():
            bounds.append(sgn * limit)
            continue
        k = int(np.argmin(good))
        a = 0.0 if k == 0 else ts[k - 1]
        b = ts[k]
        for _ in range(8):                        # 32-section: |b - a| = step / 32^8 < 1e-14
            tt = np.linspace(a, b, 33)
            g = ok(tt)
            k = int(np.argmin(g[1:])) + 1 if not g[1:].all() else 32
            a, b = tt[k - 1], tt[k]
        bounds.append(a)
    return bounds[0], bounds[1]


def _smooth(rng, k, amp, periods=(0.3, 0.7), span=1):
    """A smooth random function on 0..k-1 (sum of two sines, |value| <= amp).

    It makes 0.3..0.7 periods over max(k - 1, span) steps, so ``span`` bounds the
    change per step when k is small."""
    x = np.arange(k) / max(k - 1, span)
    out = np.zeros(k)
    for _ in range(2):
        w = 2 * np.pi * rng.uniform(*periods)
        out += 0.5 * amp * np.sin(w * x + rng.uniform(0, 2 * np.pi))
    return out


def _random_lengths(rng, m, n):
    """The free edge lengths of :func:`planar_mesh_from_angles`, random in [0.85, 1.15]."""
    k = dict(row_lengths=n - 3, col_lengths=m - 3, top=n - 2, bottom=n - 2, left=m - 2, right=m - 2)
    return {name: rng.uniform(0.85, 1.15, size) for name, size in k.items()}


def _angle_sequence(name, sectors, folds, lengths, ts, domain, velocities, meta):
    """MeshSequence of planar_mesh_from_angles(sectors, *folds(t), **lengths) over ts.

    folds(t) -> (row_folds (N, m-2, n-1), col_folds (N, m-1, n-2)).  Every
    construction must close to rounding (closure defects <= 1e-9, else
    MeshError); the largest defect goes to ``meta["closure_defect"]``.
    """
    m, n = sectors.shape[0] + 2, sectors.shape[1] + 2
    worst = [0.0]

    def fn(t):
        res = planar_mesh_from_angles(sectors, *folds(t), **lengths)
        w = max(res.vertex_closure, res.frame_closure, res.ray_gap)
        if w > CLOSURE_DEFECT_MAX:
            raise MeshError(f"{name}: construction closure defect {w:.2e} (expected rounding)")
        worst[0] = max(worst[0], w)
        return res.positions

    seq = _sequence(name, fn, ts, grid_faces(m, n), (m, n), velocities, domain,
                    dict(meta, sectors=sectors, **lengths))
    seq.meta["closure_defect"] = worst[0]
    return seq


def _convexity(P, F):
    """min over faces and corners of <(q_k - q_{k-1}) x (q_{k+1} - q_k), n> / |.||.|."""
    Q = P[..., F, :]
    e = np.roll(Q, -1, axis=-2) - Q
    c = np.cross(np.roll(e, 1, axis=-2), e)
    n = face_normals(P, F)
    den = np.linalg.norm(np.roll(e, 1, axis=-2), axis=-1) * np.linalg.norm(e, axis=-1)
    return float(np.min(np.sum(c * n[..., None, :], axis=-1) / den))


def _qnet(T):
    """Q-net from target points T (r, c, 3): vertex (i, j) >= (1, 1) projected onto the
    plane of the other three vertices of face (i-1, j-1).  Planar faces to rounding."""
    V = np.array(T, dtype=np.float64)
    for i in range(1, V.shape[0]):
        for j in range(1, V.shape[1]):
            a, b, d = V[i - 1, j - 1], V[i - 1, j], V[i, j - 1]
            nrm = np.cross(b - a, d - a)
            nrm /= np.linalg.norm(nrm)
            V[i, j] = V[i, j] - np.dot(V[i, j] - a, nrm) * nrm
    return V


def _wavy_grid(rng, r, c, roughness):
    """Targets on a gently curved sheet with random jitter: (r, c, 3)."""
    i, j = np.meshgrid(np.arange(r), np.arange(c), indexing="ij")
    a1, a2 = rng.uniform(0.15, 0.3, 2)
    ph = rng.uniform(0, 2 * np.pi, 2)
    z = a1 * np.sin(0.9 * j + ph[0]) + a2 * np.cos(0.8 * i + ph[1])
    T = np.stack([j.astype(float), i.astype(float), z], axis=-1)
    return T + roughness * rng.uniform(-1, 1, T.shape)
