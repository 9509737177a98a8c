"""Catalogue of known flexible quad meshes with exact flexions, and rigid controls.

Like PyRigi's ``frameworkDB``: named generators of reference data for the
solver and the certifier (DESIGN.md section 4; paper 1.2, 3.4.1, 4.3.2).  Every
generator returns a :class:`numeric.MeshSequence` of N positions of a
**closed-form or exactly constructed** flexion (no optimisation): the
positions are mutually isometric with rigid faces to rounding (all six vertex
distances of every face, (10)), orientation preserving (11), and planar where
the class has planar faces.  Grid meshes have ``grid_shape`` and the faces of
:func:`numeric.mesh.grid_faces`; sizes are given in *faces* (``rows x cols``
faces = ``(rows+1) x (cols+1)`` vertices).

Each sequence carries ``meta`` with ``name``, ``flexible``, ``planar``,
``parameter`` (what the flexion parameter is), ``parameter_values`` (N,),
``domain`` (the open interval of the parameter on which the closed form
exists), ``seed`` and class-specific construction data; and, unless
``velocities=False``, ``velocities`` = d positions / d parameter: exact for
the explicit closed forms (Miura-ori, translational nets, T-nets), otherwise
Richardson-extrapolated five-point differences of the exact construction
(error ~1e-12 relative); so they are 1st-order infinitesimal flexions (15) to
that accuracy.  Self-intersection of the surface is never checked.

Registry: :func:`names`, :func:`entries`, :func:`get`; rigid controls for
certification: ``rigid_planar`` and ``rigid_skew``; :func:`perturb` moves
vertices for calibration tests.

Classes (parameter; where the closed form stops existing)
---------------------------------------------------------
``miura_ori``
    Miura-ori of congruent parallelograms (sides ``a``, ``b``, angle
    ``gamma``).  ``V(i, j) = A_i + B_j`` with zigzag profiles
    ``A_{i+1} - A_i = (a cos psi, 0, (-1)^i a sin psi)`` (xz-plane) and
    ``B_{j+1} - B_j = ((-1)^j s, v, 0)``, ``s = b cos(gamma) / cos(psi)``,
    ``v = sqrt(b^2 - s^2)``: parameter ``psi`` (elevation of the a-edges),
    domain ``(0, gamma)`` (flat at 0, folded flat at ``gamma``).  Every vertex
    has sectors ``(g, g, pi - g, pi - g)`` going round: flat-foldable, opposite
    sectors supplementary; reversing one edge of each vertex star makes it
    isogonal, the sense in which Miura-ori is a (degenerate) Voss net.
``translational_net``
    ``V(i, j) = a_i + b_j`` with ``a`` in the xz-plane and ``b`` in the
    yz-plane (parallelogram faces; Miura-ori is the case of zigzag profiles with
    the common axis along x).  Increments ``(p_i, 0, z_i)`` and ``(0, q_j, w_j)``;
    the flexion keeps ``|a_{i+1} - a_i|``, ``|b_{j+1} - b_j|`` and every
    product ``z_i w_j`` (the face angles): ``z -> lambda z``,
    ``w -> w / lambda``, ``p, q`` recomputed with their signs.  Parameter
    ``log(lambda)``, domain ``lambda in (max_j |w_j|/|db_j|, min_i |da_i|/|z_i|)``
    (an increment turns vertical at either end).
``t_net``
    Discrete surface of revolution ``V(i, j) = (r_i cos j theta, r_i sin j
    theta, z_i)`` of isosceles trapezoids, each fixed by its bases (chords
    ``2 r_i sin(theta/2)``) and legs.  Parameter ``theta``; domain
    ``2 asin(max_i |c_{i+1} - c_i| / (2 l_i)) < theta < pi`` (a leg turns
    horizontal at the lower end).
``voss_net``
    Discrete Voss net (planar faces, every interior vertex isogonal: opposite
    sector angles equal), not a Miura-ori, built by
    :func:`numeric.angle_mesh.planar_mesh_from_angles`.  At an isogonal vertex
    with sectors ``(alpha, beta, alpha, beta)`` opposite folds are equal and
    ``P = tan(psi/2) tan(phi/2)`` of a row and a column edge solves
    ``sin(alpha-beta) P^2 + 2 sin(beta) P - sin(alpha+beta) = 0`` (the vertex
    relation of :mod:`numeric.linkage` with ``a1 = a3``, ``a2 = a4``).  So the
    folds are constant along every polyline (``psi_i`` on row ``i``,
    ``phi_j`` on column ``j``) and the flexion is
    ``tan(psi_i/2) -> tau tan(psi_i/2)``, ``tan(phi_j/2) -> tan(phi_j/2)/tau``.
    Parameter ``log(tau)``, domain the whole real line (folds tend to 0 or
    pi at the ends).  The angles are marched from smooth data around the
    egg-box net (congruent parallelograms, alternately elliptic and hyperbolic
    vertices) through the face closure ``alpha + beta' + alpha'' + beta''' =
    2 pi``; sizes up to about 20 x 20 faces with the default shape amplitude.
``flat_foldable_3x3``
    A flexible planar 3 x 3 of another type, from sector angles: every inner
    vertex flat-foldable (``alpha, beta, pi - alpha, pi - beta``), so the
    vertex relations are linear in the tan-half folds and the flexion is
    ``tan(psi_e / 2) = kappa_e t`` on every edge; one angle is solved so that
    the factors close around the central face.  Parameter ``t``, domain the
    real line (flat at 0).
``strip_2xn``
    ``2 x n`` faces, skew or planar: each interior vertex is a spherical 4-bar;
    fixing the first face and turning the hinge between the first two faces
    by ``t`` (radians), the next middle vertex is where two circles on a sphere
    meet (:func:`numeric.linkage.sphere_circle_intersection`, the branch of the
    reference) and the next two faces follow by rigid motions.  Domain: the
    interval around 0 where every intersection exists (found by scanning).
``vertex_star``
    One interior vertex of valence ``n`` (4..8) with ``n`` quads (planar or
    skew): not a grid (``grid_shape`` None).  A spherical n-bar has
    ``n - 3`` degrees of freedom; the flexion turns ``n - 3`` hinges by
    ``t * drive`` and closes the last one by a circle intersection.
``rigid_planar``, ``rigid_skew``
    Generic rigid controls (not flexible): a random Q-net (planar faces,
    each vertex projected onto the plane of the other three vertices of its
    face) and a random skew grid.  ``mode="noisy"`` (default): N positions,
    each built from independently perturbed data (NOT isometric, E_max of
    order ``noise``); ``"rigid_motions"``: N copies of one mesh under random
    rigid motions (exactly isometric, but a trivial flexion: fold angles
    constant); ``"single"``: one position.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from scipy.optimize import brentq

from .angle_mesh import planar_mesh_from_angles, vertex_stars
from .errors import MeshError
from .face_geometry import face_normals, mean_edge_length
from .linkage import frame_motions, rotation_matrices, sphere_circle_intersection, vertex_relation_coefficients
from .mesh import MeshSequence, QuadMesh, grid_faces
from .tolerances import (CANDIDATE_CONVEXITY_MIN, CLOSURE_DEFECT_MAX, CONVEXITY_MIN, DERIVATIVE_STEP,
                         ROOT_RESIDUAL_MAX, ROOT_XTOL, SECTOR_ANGLE_MARGIN)

__all__ = ["CatalogEntry", "names", "entries", "get", "perturb", "miura_ori", "translational_net",
           "t_net", "voss_net", "flat_foldable_3x3", "strip_2xn", "vertex_star", "rigid_planar", "rigid_skew",
           "voss_angles"]

_H = DERIVATIVE_STEP  # step of the Richardson-extrapolated five-point derivative


# ----------------------------------------------------------------------------- helpers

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


# ----------------------------------------------------------------------------- Miura-ori

def _miura_positions(rows, cols, a, b, gamma, psi, deriv=False):
    """Miura-ori positions (N, nV, 3) at psi (N,), or their exact psi-derivatives."""
    psi = np.asarray(psi, dtype=np.float64)[:, None, None]
    i = np.arange(rows + 1)[None, :, None]
    j = np.arange(cols + 1)[None, None, :]
    s = b * np.cos(gamma) / np.cos(psi)
    v = np.sqrt(b * b - s * s)
    if not deriv:
        x = i * a * np.cos(psi) + s * (j % 2)
        y = j * v + 0 * i
        z = a * np.sin(psi) * (i % 2) + 0 * j
    else:
        ds = s * np.tan(psi)
        x = -i * a * np.sin(psi) + ds * (j % 2)
        y = -j * s * ds / v + 0 * i
        z = a * np.cos(psi) * (i % 2) + 0 * j
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1).reshape(psi.shape[0], -1, 3)


def miura_ori(rows: int = 4, cols: int = 4, *, a: float = 1.0, b: float = 1.0,
              gamma: float = np.pi / 3, n_positions: int = 20, t_range=None,
              velocities: bool = True) -> MeshSequence:
    """Miura-ori with ``rows x cols`` faces (any sizes >= 1), closed form in ``psi``.

    Parallelogram faces with sides ``a`` (the zigzag direction i) and ``b``,
    angle ``gamma`` in (0, pi/2) between them.  Parameter ``psi`` in
    ``(0, gamma)``: the angle of the a-edges with the xy-plane (see the module
    docstring).  Default ``t_range = (0.2 gamma, 0.8 gamma)``.
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    a, b, gamma = _positive(a, "a"), _positive(b, "b"), _positive(gamma, "gamma")
    if gamma >= np.pi / 2:
        raise MeshError(f"gamma must lie in (0, pi/2), got {gamma}")
    domain = (0.0, gamma)
    ts = _parameters(t_range, n_positions, domain, (0.2 * gamma, 0.8 * gamma), "psi")
    return _sequence("miura_ori", lambda t: _miura_positions(rows, cols, a, b, gamma, t), ts,
                     grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="psi: elevation of the a-edges (rad)",
                          a=a, b=b, gamma=gamma, seed=None),
                     deriv=lambda t: _miura_positions(rows, cols, a, b, gamma, t, deriv=True))


# ----------------------------------------------------------------------------- translational nets

def _translational_positions(pa, za, qb, wb, t, deriv=False):
    """Translational-net positions (N, nV, 3) at t = log(lambda) (N,), or exact t-derivatives."""
    lam = np.exp(np.asarray(t, dtype=np.float64))[:, None]
    la = np.hypot(pa, za)
    lb = np.hypot(qb, wb)
    z = lam * za
    w = wb / lam
    p = np.sign(pa) * np.sqrt(np.maximum(la * la - z * z, 0.0))
    q = np.sign(qb) * np.sqrt(np.maximum(lb * lb - w * w, 0.0))
    if deriv:  # dz/dt = z, dw/dt = -w, p dp = -z dz, q dq = -w dw
        p, q, z, w = -z * z / p, w * w / q, z, -w
    zero = np.zeros((lam.shape[0], 1))
    P = np.concatenate([zero, np.cumsum(p, axis=1)], axis=1)
    Z = np.concatenate([zero, np.cumsum(z, axis=1)], axis=1)
    Q = np.concatenate([zero, np.cumsum(q, axis=1)], axis=1)
    W = np.concatenate([zero, np.cumsum(w, axis=1)], axis=1)
    x = np.broadcast_to(P[:, :, None], (lam.shape[0], P.shape[1], Q.shape[1]))
    y = np.broadcast_to(Q[:, None, :], x.shape)
    zz = Z[:, :, None] + W[:, None, :]
    return np.stack([x, y, zz], axis=-1).reshape(lam.shape[0], -1, 3)


def translational_net(rows: int = 4, cols: int = 4, *, seed: int = 0, profile_a=None,
                      profile_b=None, n_positions: int = 20, t_range=None,
                      velocities: bool = True) -> MeshSequence:
    """Translational net ``V(i, j) = a_i + b_j``, profiles in orthogonal planes.

    profile_a : (rows, 2) increments ``(p_i, z_i)`` of ``a`` (xz-plane);
    profile_b : (cols, 2) increments ``(q_j, w_j)`` of ``b`` (yz-plane); every
    ``p_i`` and ``q_j`` nonzero.  Default: random (``seed``) with
    ``p, q in [0.8, 1.2]`` and ``z, w`` smooth in about ``[-0.8, 0.8]``.
    Parameter ``log(lambda)`` (module docstring); default ``t_range`` is 70 %
    of the domain on either side of 0 (capped at +-1).
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    rng = np.random.default_rng(seed)
    if profile_a is None:
        profile_a = np.stack([rng.uniform(0.8, 1.2, rows),
                              _smooth(rng, rows, 1.0) + rng.uniform(-0.2, 0.2, rows)], axis=1)
    if profile_b is None:
        profile_b = np.stack([rng.uniform(0.8, 1.2, cols),
                              _smooth(rng, cols, 1.0) + rng.uniform(-0.2, 0.2, cols)], axis=1)
    A = np.asarray(profile_a, dtype=np.float64)
    B = np.asarray(profile_b, dtype=np.float64)
    if A.shape != (rows, 2) or B.shape != (cols, 2):
        raise MeshError(f"profile_a must have shape ({rows}, 2) and profile_b ({cols}, 2), "
                        f"got {A.shape} and {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))) or np.any(A[:, 0] == 0) or np.any(B[:, 0] == 0):
        raise MeshError("profile increments must be finite with p_i != 0 and q_j != 0")
    pa, za = A[:, 0], A[:, 1]
    qb, wb = B[:, 0], B[:, 1]
    lo = np.max(np.abs(wb) / np.hypot(qb, wb))
    hi = np.min(np.where(za != 0, np.hypot(pa, za) / np.where(za != 0, np.abs(za), 1.0), np.inf))
    domain = (float(np.log(lo)) if lo > 0 else -np.inf, float(np.log(hi)))
    default = (max(0.7 * domain[0], -1.0), min(0.7 * domain[1], 1.0))
    ts = _parameters(t_range, n_positions, domain, default, "log(lambda)")
    return _sequence("translational_net", lambda t: _translational_positions(pa, za, qb, wb, t), ts,
                     grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="log(lambda): z-increments of a times "
                          "lambda, of b divided by lambda", profile_a=A, profile_b=B, seed=seed),
                     deriv=lambda t: _translational_positions(pa, za, qb, wb, t, deriv=True))


# ----------------------------------------------------------------------------- T-nets

def _revolution_positions(chords, legs, signs, z0, cols, theta, deriv=False):
    """Surface-of-revolution positions (N, nV, 3) at theta (N,), or exact theta-derivatives."""
    th = np.asarray(theta, dtype=np.float64)[:, None]
    r = chords[None, :] / (2 * np.sin(th / 2))
    dr = np.diff(r, axis=1)
    dz = signs[None, :] * np.sqrt(np.maximum(legs[None, :] ** 2 - dr * dr, 0.0))
    ang = np.arange(cols + 1)[None, None, :] * th[:, :, None]
    if not deriv:
        z = z0 + np.concatenate([np.zeros((th.shape[0], 1)), np.cumsum(dz, axis=1)], axis=1)
        x = r[:, :, None] * np.cos(ang)
        y = r[:, :, None] * np.sin(ang)
    else:  # dr/dtheta = -r cot(theta/2) / 2, dz ddz = -dr ddr
        r_t = -0.5 * r / np.tan(th / 2)
        dz_t = -dr * np.diff(r_t, axis=1) / dz
        z = np.concatenate([np.zeros((th.shape[0], 1)), np.cumsum(dz_t, axis=1)], axis=1)
        jj = np.arange(cols + 1)[None, None, :]
        x = r_t[:, :, None] * np.cos(ang) - r[:, :, None] * jj * np.sin(ang)
        y = r_t[:, :, None] * np.sin(ang) + r[:, :, None] * jj * np.cos(ang)
    zz = np.broadcast_to(z[:, :, None], x.shape)
    return np.stack([x, y, zz], axis=-1).reshape(th.shape[0], -1, 3)


def t_net(rows: int = 4, cols: int = 6, *, seed: int = 0, profile=None, theta: Optional[float] = None,
          n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """Discrete surface of revolution (a T-net): ``rows x cols`` isosceles trapezoids.

    profile : (rows+1, 2) meridian points ``(r_i, z_i)`` with ``r_i > 0`` and
    ``z_{i+1} != z_i``; default random (``seed``).  theta : the reference angle
    between meridians (default ``pi / cols``, half a turn).  Parameter
    ``theta``; default ``t_range`` from ``0.75 theta_0`` (or just inside the
    domain) to ``min(1.5 theta_0, 2 pi / cols)`` (no overlap).
    """
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    rng = np.random.default_rng(seed)
    if profile is None:
        k = np.arange(rows + 1)
        r = 2.0 + _smooth(rng, rows + 1, 1.2) + rng.uniform(-0.1, 0.1, rows + 1)
        z = 0.8 * k + rng.uniform(-0.15, 0.15, rows + 1)
        profile = np.stack([r, z], axis=1)
    prof = np.asarray(profile, dtype=np.float64)
    if prof.shape != (rows + 1, 2) or not np.all(np.isfinite(prof)):
        raise MeshError(f"profile must be finite with shape ({rows + 1}, 2), got {prof.shape}")
    if np.any(prof[:, 0] <= 0) or np.any(np.diff(prof[:, 1]) == 0):
        raise MeshError("profile needs r_i > 0 and z_{i+1} != z_i")
    theta0 = np.pi / cols if theta is None else _positive(theta, "theta")
    if theta0 >= np.pi:
        raise MeshError(f"theta must lie in (0, pi), got {theta0}")
    chords = 2 * prof[:, 0] * np.sin(theta0 / 2)
    legs = np.hypot(np.diff(prof[:, 0]), np.diff(prof[:, 1]))
    signs = np.sign(np.diff(prof[:, 1]))
    sig = float(np.max(np.abs(np.diff(chords)) / (2 * legs)))
    domain = (2 * np.arcsin(min(sig, 1.0)), np.pi)
    lo = max(0.75 * theta0, domain[0] + 0.2 * (theta0 - domain[0]))
    hi = min(1.5 * theta0, 2 * np.pi / cols, theta0 + 0.8 * (np.pi - theta0))
    ts = _parameters(t_range, n_positions, domain, (lo, hi), "theta")
    return _sequence("t_net", lambda t: _revolution_positions(chords, legs, signs, prof[0, 1], cols, t),
                     ts, grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), velocities, domain,
                     dict(flexible=True, planar=True, parameter="theta: angle between meridians (rad)",
                          profile=prof, theta0=theta0, chords=chords, legs=legs, seed=seed),
                     deriv=lambda t: _revolution_positions(chords, legs, signs, prof[0, 1], cols, t, deriv=True))


# ----------------------------------------------------------------------------- Voss nets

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


def _isogonal_beta(alpha, P):
    """beta in (0, pi) with sin(alpha-beta) P^2 + 2 sin(beta) P - sin(alpha+beta) = 0."""
    return np.mod(np.arctan2(np.sin(alpha) * (1 - P * P), 2 * P - np.cos(alpha) * (1 + P * P)), np.pi)


def voss_angles(rows: int, cols: int, *, seed: int = 0, fold: float = 0.6,
                shape: Optional[float] = None):
    """Sector angles and folds of a discrete Voss net with ``rows x cols`` faces.

    Returns ``(sectors, x, y)``: sectors (rows-1, cols-1, 4) ``(alpha, beta,
    alpha, beta)`` at the interior vertices (order of
    :mod:`numeric.angle_mesh`), ``x`` (rows-1,) = tan(psi_i / 2) of the row
    polylines 1..rows-1 and ``y`` (cols-1,) = tan(phi_j / 2) of the column
    polylines.  The signs of x and y alternate (the egg-box pattern) with
    magnitudes ``tan(fold/2)`` times a smooth factor in ``1 +- 2 shape``;
    ``alpha`` on row 1 and column 1 is the egg-box value ``pi/2 - P`` plus a
    smooth term of amplitude ``shape`` (default ``0.1 min(1, 8 / max(rows,
    cols))``; 0.3..0.7 periods over ``max(rows, cols, 8)`` steps, so small nets
    get proportionally small changes per step); the other alphas follow from the face closure, beta from the
    vertex relation.  Raises :class:`MeshError` when an angle leaves
    ``(0.05, pi - 0.05)``.
    """
    rows, cols = _int(rows, "rows", 2), _int(cols, "cols", 2)
    fold = _positive(fold, "fold")
    if fold >= 2.0:
        raise MeshError(f"fold must lie in (0, 2), got {fold}")
    if shape is None:
        shape = 0.1 * min(1.0, 8.0 / max(rows, cols))
    shape = float(shape)
    if not np.isfinite(shape) or shape < 0 or shape > 0.5:
        raise MeshError(f"shape must lie in [0, 0.5], got {shape}")
    rng = np.random.default_rng(seed)
    I, J = rows - 1, cols - 1
    span = max(rows, cols, 8)
    X = np.tan(fold / 2) * (1 + 2 * _smooth(rng, I, shape, span=span))
    Y = np.tan(fold / 2) * (1 + 2 * _smooth(rng, J, shape, span=span))
    x = (-1.0) ** np.arange(I) * X
    y = (-1.0) ** np.arange(J) * Y
    P = x[:, None] * y[None, :]
    al = np.zeros((I, J))
    be = np.zeros((I, J))
    row = _smooth(rng, J, shape, span=span)
    col = _smooth(rng, I, shape, span=span)
    al[0, :] = np.pi / 2 - P[0, :] + row
    al[:, 0] = np.pi / 2 - P[:, 0] + col - col[0] + row[0]
    be[0, :] = _isogonal_beta(al[0, :], P[0, :])
    be[:, 0] = _isogonal_beta(al[:, 0], P[:, 0])
    for a in range(1, I):
        for b in range(1, J):
            al[a, b] = 2 * np.pi - al[a - 1, b - 1] - be[a - 1, b] - be[a, b - 1]
            be[a, b] = _isogonal_beta(al[a, b], P[a, b])
    lo, hi = SECTOR_ANGLE_MARGIN, np.pi - SECTOR_ANGLE_MARGIN
    if np.any(al <= lo) or np.any(al >= hi) or np.any(be <= lo) or np.any(be >= hi):
        raise MeshError(f"the Voss angles of a {rows} x {cols} net left ({lo}, pi - {lo}); "
                        f"use a smaller fold or shape")
    return np.stack([al, be, al, be], axis=-1), x, y


def _convexity(P, F):
    """min over faces and corners of <(q_k - q_{k-1}) x (q_{k+1} - q_k), n> / |.||.|."""
    Q = P[..., F, :]
    e = np.roll(Q, -1, axis=-2) - Q
    c = np.cross(np.roll(e, 1, axis=-2), e)
    n = face_normals(P, F)
    den = np.linalg.norm(np.roll(e, 1, axis=-2), axis=-1) * np.linalg.norm(e, axis=-1)
    return float(np.min(np.sum(c * n[..., None, :], axis=-1) / den))


def voss_net(rows: int = 4, cols: int = 4, *, seed: int = 0, fold: float = 0.6,
             shape: Optional[float] = None, n_positions: int = 20, t_range=None,
             velocities: bool = True) -> MeshSequence:
    """A non-Miura discrete Voss net with ``rows x cols`` faces (rows, cols >= 2).

    Angles from :func:`voss_angles`; edge lengths of row 1, column 1 and the
    border random in [0.85, 1.15] (``seed``); positions from
    :func:`numeric.angle_mesh.planar_mesh_from_angles`.  Parameter
    ``log(tau)`` (module docstring); default ``t_range`` keeps every fold
    within 120 degrees.  Raises :class:`MeshError` if a face comes out
    non-convex or a closure defect exceeds 1e-9 (construction failed: use a
    smaller ``shape``).
    """
    sectors, x, y = voss_angles(rows, cols, seed=seed, fold=fold, shape=shape)
    m, n = rows + 1, cols + 1
    lengths = _random_lengths(np.random.default_rng([seed, 1]), m, n)

    def folds(t):
        tau = np.exp(np.asarray(t, dtype=np.float64))[:, None]
        psi = 2 * np.arctan(x[None, :] * tau)
        phi = 2 * np.arctan(y[None, :] / tau)
        return np.repeat(psi[:, :, None], n - 1, axis=2), np.repeat(phi[:, None, :], m - 1, axis=1)

    T = 0.8 * min(np.log(np.tan(np.pi / 3) / np.max(np.abs(x))), np.log(np.tan(np.pi / 3) / np.max(np.abs(y))))
    domain = (-np.inf, np.inf)
    ts = _parameters(t_range, n_positions, domain, (-T, T), "log(tau)")
    seq = _angle_sequence("voss_net", sectors, folds, lengths, ts, domain, velocities,
                          dict(flexible=True, planar=True, parameter="log(tau): tan(psi_i/2) times tau, "
                               "tan(phi_j/2) divided by tau", x=x, y=y, seed=seed))
    if _convexity(seq.positions[0], seq.faces) <= CONVEXITY_MIN:
        raise MeshError("voss_net: a face came out non-convex; use a smaller shape or fold")
    return seq


# ----------------------------------------------------------------------------- flat-foldable 3 x 3

def _star_ratios(S, sign):
    """Flat-foldable vertex stars: tan-half folds (right, down, left, up) = right * (1, rd, rl, ru).

    S : (..., 4) sectors with s_rd + s_lu = s_dl + s_ur = pi, so the vertex relation is the
    quadratic form k20 x^2 + k11 x y + k02 y^2 = 0: two lines, the branch
    ``rd = (-k11 + sign sqrt(k11^2 - 4 k02 k20)) / (2 k02)``; rl, ru from the star.
    """
    k = vertex_relation_coefficients(S[..., 0], S[..., 1], S[..., 2], S[..., 3])
    disc = np.sqrt(np.maximum(k[..., 3] ** 2 - 4 * k[..., 2] * k[..., 1], 0.0))
    rd = (-k[..., 3] + sign * disc) / (2 * k[..., 2])
    tau = 0.3
    st = vertex_stars(S, np.full(rd.shape, 2 * np.arctan(tau)), 2 * np.arctan(rd * tau))
    return rd, np.tan(st["fold_left"] / 2) / tau, np.tan(st["fold_up"] / 2) / tau


_INNER = ((0, 0), (0, 1), (1, 0), (1, 1))


def _flat_foldable_candidates(rng, attempts=200):
    """Sectors (2, 2, 4) of flexible flat-foldable 3 x 3 meshes and their fold ratios.

    Starts from Miura-ori angles (alpha = beta = g or pi - g by column) moved by up
    to 0.2 rad, picks at each vertex the branch continuous with Miura's (the one
    with |rd| nearer 1), and solves the central closure for beta at (2, 2).
    """
    for _ in range(attempts):
        g = rng.uniform(0.9, 1.2)
        base = np.array([[g, np.pi - g], [g, np.pi - g]])
        al = base + rng.uniform(-0.2, 0.2, (2, 2))
        be = base + rng.uniform(-0.2, 0.2, (2, 2))
        al[1, 1] = al[0, 0] + be[0, 1] - be[1, 0]           # central face angles sum to 2 pi

        def sectors(b22):
            b = np.broadcast_to(be, np.shape(b22) + (2, 2)).copy()
            b[..., 1, 1] = b22
            a = np.broadcast_to(al, b.shape)
            return np.stack([a, b, np.pi - a, np.pi - b], axis=-1)

        S0 = sectors(be[1, 1])
        sg = np.ones((2, 2))
        for v in _INNER:
            rp = _star_ratios(S0[v[0], v[1]], 1.0)[0]
            rm = _star_ratios(S0[v[0], v[1]], -1.0)[0]
            sg[v] = 1.0 if abs(np.log(abs(rp))) <= abs(np.log(abs(rm))) else -1.0

        def closure(b22):
            S = sectors(b22)
            r = {v: _star_ratios(S[..., v[0], v[1], :], sg[v]) for v in _INNER}
            # T = 1 on the top central edge; Lc = rd(11), Rc = rd(12)/rl(12), B = Lc/ru(21)
            B = r[0, 0][0] / r[1, 0][2]
            return r[1, 1][2] / r[1, 1][1] * B - r[0, 1][0] / r[0, 1][1]

        grid = be[1, 1] + np.linspace(-0.35, 0.35, 41)
        with np.errstate(divide="ignore", invalid="ignore"):
            vals = closure(grid)
        for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
            b22 = brentq(lambda b: float(closure(np.array(b))), grid[k], grid[k + 1],
                         xtol=ROOT_XTOL, rtol=ROOT_XTOL, maxiter=200)
            if abs(closure(np.array(b22))) > ROOT_RESIDUAL_MAX:      # a pole, not a root
                continue
            S = sectors(np.array(b22))
            ratios = {v: _star_ratios(S[v[0], v[1]], sg[v]) for v in _INNER}
            mags = np.abs(np.array([r for r in ratios.values()], dtype=float))
            if mags.min() > 0.2 and mags.max() < 5:    # keep away from degenerate stars
                yield S, ratios


def _flat_foldable_folds(ratios, t):
    """Row (N, 2, 3) and column (N, 3, 2) folds of the 3 x 3 at tan-half t of the top central edge."""
    t = np.asarray(t, dtype=np.float64)
    r11, r12, r21, r22 = ratios[0, 0], ratios[0, 1], ratios[1, 0], ratios[1, 1]
    T = t
    Lc = r11[0] * T
    R12 = T / r12[1]                      # right (spoke) of (1, 2): its left edge is T
    Rc = r12[0] * R12
    B = Lc / r21[2]                       # (2, 1): its up edge is Lc, right edge B
    R22 = B / r22[1]                      # (2, 2): its left edge is B
    rows = np.stack([np.stack([r11[1] * T, T, R12], -1), np.stack([r21[1] * B, B, R22], -1)], -2)
    cols = np.stack([np.stack([r11[2] * T, r12[2] * R12], -1), np.stack([Lc, Rc], -1),
                     np.stack([r21[0] * B, r22[0] * R22], -1)], -2)
    return 2 * np.arctan(rows), 2 * np.arctan(cols)


def flat_foldable_3x3(*, seed: int = 0, n_positions: int = 20, t_range=None,
                      velocities: bool = True) -> MeshSequence:
    """A flexible planar 3 x 3 with flat-foldable vertices, from sector angles (4.3.2).

    Every inner vertex has sectors ``(alpha, beta, pi - alpha, pi - beta)``
    (developable and flat-foldable), so its vertex relation degenerates to two
    lines: on a branch all tan-half folds are proportional.  Around the central
    face the four proportionality factors must multiply to one: one angle (beta
    at vertex (2, 2)) is solved for by Brent's method to rounding, the others are
    Miura-ori angles moved at random by up to 0.2 rad (``seed``), so the mesh is
    a non-Miura perturbation of a Miura 3 x 3 (faces not parallelograms);
    candidates with a degenerate star or a non-convex face are skipped.  Then every fold is
    ``2 atan(kappa_e t)`` with ``t = tan(psi/2)`` of the top central edge, and
    positions come from :func:`numeric.angle_mesh.planar_mesh_from_angles`.
    Parameter ``t``; domain the real line (flat at t = 0, a bifurcation point);
    default ``t_range`` from 0.2 times to 1 times the value where the largest
    fold reaches 120 degrees.  Like Miura-ori its vertices violate the genericity (29)
    (no x^2 y^2 and constant terms).
    """
    rng = np.random.default_rng(seed)
    F = grid_faces(4, 4)
    for S, ratios in _flat_foldable_candidates(rng):
        lengths = _random_lengths(rng, 4, 4)
        try:
            P = planar_mesh_from_angles(S, *_flat_foldable_folds(ratios, np.array([0.3])), **lengths).positions
        except MeshError:
            continue
        if _convexity(P[0], F) > CANDIDATE_CONVEXITY_MIN:
            break
    else:
        raise MeshError(f"flat_foldable_3x3: no flexible convex angle data found for seed {seed}")
    RF1, CF1 = _flat_foldable_folds(ratios, np.array([1.0]))
    kmax = max(np.max(np.abs(np.tan(RF1 / 2))), np.max(np.abs(np.tan(CF1 / 2))))
    hi = np.tan(np.pi / 3) / kmax
    domain = (-np.inf, np.inf)
    ts = _parameters(t_range, n_positions, domain, (0.2 * hi, hi), "t")
    return _angle_sequence("flat_foldable_3x3", S, lambda t: _flat_foldable_folds(ratios, t), lengths, ts,
                           domain, velocities, dict(flexible=True, planar=True,
                                                    parameter="t: tan(psi/2) of the top central edge",
                                                    seed=seed))


# ----------------------------------------------------------------------------- 2 x n strips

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


def _strip_positions(Vr, t, *, strict=True):
    """Exact flexion of a 2 x n strip: Vr (3, n+1, 3), t (N,) -> ((N, 3(n+1), 3), min disc (N,))."""
    t = np.asarray(t, dtype=np.float64)
    N, ncol = t.shape[0], Vr.shape[1]
    cur = np.zeros((N,) + Vr.shape)
    cur[:, :2, :2] = Vr[:2, :2]
    M1 = Vr[1, 1]
    Rt = rotation_matrices(Vr[1, 0] - Vr[1, 1], t)       # face (0, 0) traverses (1,1) -> (1,0)
    cur[:, 2, :2] = M1 + np.einsum("nij,kj->nki", Rt, Vr[2, :2] - M1)
    dmin = np.full(N, np.inf)
    for j in range(1, ncol - 1):
        Mj, T, B = cur[:, 1, j], cur[:, 0, j], cur[:, 2, j]
        e = Vr[1, j + 1] - Vr[1, j]
        r = np.linalg.norm(e)
        a1r, a2r = Vr[0, j] - Vr[1, j], Vr[2, j] - Vr[1, j]
        c1 = np.dot(a1r, e) / (np.linalg.norm(a1r) * r)
        c2 = np.dot(a2r, e) / (np.linalg.norm(a2r) * r)
        sgn = np.sign(np.dot(e, np.cross(a1r, a2r)))
        A1 = (T - Mj) / np.linalg.norm(T - Mj, axis=-1, keepdims=True)
        A2 = (B - Mj) / np.linalg.norm(B - Mj, axis=-1, keepdims=True)
        u, disc = sphere_circle_intersection(A1, np.full(N, c1), A2, np.full(N, c2), np.full(N, sgn))
        dmin = np.minimum(dmin, np.where(np.isnan(disc), -np.inf, disc))
        Mn = Mj + r * u
        for row, other in ((0, T), (2, B)):
            tri_ref = np.stack([Vr[1, j], Vr[row, j], Vr[1, j + 1]])
            R, tt = frame_motions(np.broadcast_to(tri_ref, (N, 3, 3)), np.stack([Mj, other, Mn], axis=1))
            cur[:, row, j + 1] = np.einsum("nij,j->ni", R, Vr[row, j + 1]) + tt
        cur[:, 1, j + 1] = Mn
    if strict and np.any(~(dmin > 0)):
        raise MeshError("strip_2xn: the flexion does not exist at some parameter (circle intersection lost)")
    return cur.reshape(N, -1, 3), dmin


def strip_2xn(n: int = 4, *, seed: int = 0, planar: bool = False, roughness: float = 0.15,
              n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """A random ``2 x n`` strip (2 rows of faces, any n >= 1) with its exact flexion.

    Reference: a gently curved sheet of unit squares folded into a valley
    along the middle row (about 60 degrees, away from the singular flat
    state) with jitter ``roughness`` (``seed``); ``planar=True`` makes it a Q-net (planar faces),
    otherwise the faces are skew.  Parameter ``t``: the change of the hinge
    angle between faces (0, 0) and (1, 0) (radians, hinge convention of
    :mod:`numeric.linkage`).  Default ``t_range``: 80 % of the domain on either
    side, capped at +-1 rad.
    """
    n = _int(n, "n", 1)
    roughness = float(roughness)
    if not np.isfinite(roughness) or roughness < 0 or roughness > 0.3:
        raise MeshError(f"roughness must lie in [0, 0.3], got {roughness}")
    rng = np.random.default_rng(seed)
    T = _wavy_grid(rng, 3, n + 1, roughness)
    T[[0, 2], :, 2] += 0.6           # a valley along the middle row: away from the flat state
    Vr = _qnet(T) if planar else T
    if n == 1:
        domain = (-np.pi, np.pi)
    else:
        domain = _scan_domain(lambda t: _strip_positions(Vr, t, strict=False)[1] > 0, np.pi)
    default = (max(0.8 * domain[0], -1.0), min(0.8 * domain[1], 1.0))
    ts = _parameters(t_range, n_positions, domain, default, "t")
    return _sequence("strip_2xn", lambda t: _strip_positions(Vr, t)[0], ts, grid_faces(3, n + 1),
                     (3, n + 1), velocities, domain,
                     dict(flexible=True, planar=bool(planar), parameter="t: hinge rotation between "
                          "faces (0,0) and (1,0) (rad)", reference=Vr.reshape(-1, 3), seed=seed))


# ----------------------------------------------------------------------------- vertex stars

def _star_reference(n, rng, planar):
    phi = 2 * np.pi * (np.arange(n) + rng.uniform(-0.15, 0.15, n)) / n
    elev = 0.35 * np.cos(2 * phi + rng.uniform(0, 2 * np.pi)) + rng.uniform(-0.2, 0.2) \
        + rng.uniform(-0.08, 0.08, n)
    e = np.stack([np.cos(elev) * np.cos(phi), np.cos(elev) * np.sin(phi), np.sin(elev)], axis=1)
    lengths = rng.uniform(0.8, 1.2, n)
    en = np.roll(e, -1, axis=0)
    q = rng.uniform(0.8, 1.05, n)[:, None] * (lengths[:, None] * e + np.roll(lengths, -1)[:, None] * en)
    if not planar:
        nrm = np.cross(e, en)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        q = q + rng.uniform(-0.2, 0.2, n)[:, None] * nrm
    return e, lengths, q


def _star_positions(e, lengths, q, drive, t, *, strict=True):
    """Exact flexion of a vertex star (centre at the origin): ((N, 2n+1, 3), min disc (N,))."""
    t = np.asarray(t, dtype=np.float64)
    N, n = t.shape[0], e.shape[0]
    sect = np.arccos(np.clip(np.sum(e * np.roll(e, -1, axis=0), axis=1), -1, 1))
    R = np.zeros((N, n, 3, 3))
    R[:, 0] = np.eye(3)
    R[:, n - 1] = rotation_matrices(e[0], drive[0] * t)           # face F_0 traverses c -> p_0
    for k in range(1, n - 3):                                      # F_k turns about -e_k from F_{k-1}
        R[:, k] = R[:, k - 1] @ rotation_matrices(-e[k], drive[k] * t)
    E = np.zeros((N, n, 3))
    E[:, 0], E[:, 1] = e[0], e[1]
    for k in range(2, n - 2):
        E[:, k] = np.einsum("nij,j->ni", R[:, k - 1], e[k])
    E[:, n - 1] = np.einsum("nij,j->ni", R[:, n - 1], e[n - 1])
    sgn = np.sign(np.dot(e[n - 2], np.cross(e[n - 3], e[n - 1])))
    u, disc = sphere_circle_intersection(E[:, n - 3], np.full(N, np.cos(sect[n - 3])), E[:, n - 1],
                                         np.full(N, np.cos(sect[n - 2])), np.full(N, sgn))
    if strict and np.any(~(disc > 0)):
        raise MeshError("vertex_star: the flexion does not exist at some parameter (circle intersection lost)")
    E[:, n - 2] = u
    zero = np.zeros(3)
    for k in (n - 3, n - 2):
        ref = np.stack([zero, e[k], e[k + 1]])
        cur = np.stack([np.zeros((N, 3)), E[:, k], E[:, k + 1]], axis=1)
        R[:, k], _ = frame_motions(np.broadcast_to(ref, (N, 3, 3)), cur)
    P = np.zeros((N, 2 * n + 1, 3))
    P[:, 1:n + 1] = lengths[None, :, None] * E
    P[:, n + 1:] = np.einsum("nkij,kj->nki", R, q)
    return P, np.where(np.isnan(disc), -np.inf, disc)


def vertex_star(n: int = 5, *, seed: int = 0, planar: bool = True, drive=None,
                n_positions: int = 20, t_range=None, velocities: bool = True) -> MeshSequence:
    """A vertex star of ``n`` quads (4 <= n <= 8) around one interior vertex, exact flexion.

    Vertices: 0 the centre, ``1 + k`` the far end ``p_k`` of radial edge k,
    ``1 + n + k`` the corner ``q_k`` of face k = ``(0, p_k, q_k, p_{k+1})``.
    Random geometry (``seed``): edge directions around a saddle/cone, faces
    planar (``planar=True``) or skew.  ``drive`` (n-3,) weights: the hinges
    at edges ``0, 1, ..., n-4`` turn by ``t * drive`` (default random in
    [0.6, 1.0]); edge ``n-2`` closes the linkage.  A random reference whose
    domain does not reach 0.2 on both sides of 0 (close to a singular
    position) is redrawn.  Parameter ``t`` (rad); default ``t_range``: 80 % of
    the domain, capped at +-0.8.
    """
    n = _int(n, "n", 4)
    if n > 8:
        raise MeshError(f"n must lie in 4..8, got {n}")
    rng = np.random.default_rng(seed)
    given = drive
    if given is not None:
        given = np.asarray(given, dtype=np.float64).ravel()
        if given.shape != (n - 3,) or not np.all(np.isfinite(given)) or not np.any(given != 0):
            raise MeshError(f"drive must be {n - 3} finite weights, not all zero")
    for _ in range(50):   # redraw a reference that sits too close to a singular configuration
        e, lengths, q = _star_reference(n, rng, planar)
        drive = rng.uniform(0.6, 1.0, n - 3) if given is None else given
        domain = _scan_domain(lambda t: _star_positions(e, lengths, q, drive, t, strict=False)[1] > 0, np.pi)
        if min(-domain[0], domain[1]) > 0.2:
            break
    else:
        raise MeshError(f"vertex_star: no reference star away from singular positions for seed {seed}")
    default = (max(0.8 * domain[0], -0.8), min(0.8 * domain[1], 0.8))
    ts = _parameters(t_range, n_positions, domain, default, "t")
    F = np.stack([np.zeros(n, dtype=np.int64), 1 + np.arange(n), 1 + n + np.arange(n),
                  1 + (np.arange(n) + 1) % n], axis=1)
    return _sequence("vertex_star", lambda t: _star_positions(e, lengths, q, drive, t)[0], ts, F, None,
                     velocities, domain,
                     dict(flexible=True, planar=bool(planar), parameter="t: hinges 0..n-4 turn by "
                          "t * drive (rad)", drive=drive, seed=seed))


# ----------------------------------------------------------------------------- rigid controls

def _random_rotations(rng, N):
    A = rng.standard_normal((N, 3, 3))
    Qm, Rm = np.linalg.qr(A)
    Qm = Qm * np.sign(np.diagonal(Rm, axis1=1, axis2=2))[:, None, :]
    Qm[np.linalg.det(Qm) < 0, :, 0] *= -1
    return Qm


def _rigid_control(name, planar, rows, cols, seed, mode, n_positions, noise):
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    N = _int(n_positions, "n_positions", 1)
    noise = float(noise)
    if not np.isfinite(noise) or noise < 0:
        raise MeshError(f"noise must be a finite number >= 0, got {noise}")
    modes = ("noisy", "rigid_motions", "single")
    if mode not in modes:
        raise MeshError(f"mode must be one of {modes}, got {mode!r}")
    rng = np.random.default_rng(seed)
    T = _wavy_grid(rng, rows + 1, cols + 1, 0.2 if planar else 0.3)

    def build(targets):
        return (_qnet(targets) if planar else targets).reshape(-1, 3)

    if mode == "single":
        P = build(T)[None]
    elif mode == "noisy":
        P = np.stack([build(T + (noise * rng.uniform(-1, 1, T.shape) if k else 0.0)) for k in range(N)])
    else:
        V = build(T)
        c = V.mean(axis=0)
        Qm = _random_rotations(rng, N)
        Qm[0] = np.eye(3)
        shift = rng.uniform(-1, 1, (N, 3))
        shift[0] = 0.0
        P = np.einsum("nij,kj->nki", Qm, V - c) + c + shift[:, None, :]
        P[0] = V
    meta = dict(name=name, flexible=False, planar=planar, mode=mode, noise=noise, seed=seed,
                parameter=None, parameter_values=np.arange(P.shape[0], dtype=float), domain=None)
    return MeshSequence(P, grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), meta=meta)


def rigid_planar(rows: int = 3, cols: int = 3, *, seed: int = 0, mode: str = "noisy",
                 n_positions: int = 20, noise: float = 0.02) -> MeshSequence:
    """Generic rigid control with planar faces: a random Q-net (``rows x cols`` faces).

    Position 0 is the Q-net of random targets on a wavy sheet; the other
    positions depend on ``mode`` (module docstring): ``"noisy"`` rebuilds the
    Q-net from targets moved by up to ``noise`` (each position planar, not
    isometric), ``"rigid_motions"`` moves position 0 rigidly, ``"single"``
    returns one position.  Generic, hence rigid: no non-trivial flexion and
    (for 3 x 3 faces and more) no non-trivial infinitesimal flexion.
    """
    return _rigid_control("rigid_planar", True, rows, cols, seed, mode, n_positions, noise)


def rigid_skew(rows: int = 3, cols: int = 3, *, seed: int = 0, mode: str = "noisy",
               n_positions: int = 20, noise: float = 0.02) -> MeshSequence:
    """Generic rigid control with skew faces: a randomly jittered wavy grid.

    Modes as :func:`rigid_planar` (``"noisy"``: position k = position 0's
    targets moved by up to ``noise``; not isometric).
    """
    return _rigid_control("rigid_skew", False, rows, cols, seed, mode, n_positions, noise)


# ----------------------------------------------------------------------------- perturbation

def perturb(x, eps: float, vertex: Optional[int] = None, seed: int = 0):
    """Move one vertex (or every vertex) by ``eps`` times the mean edge length.

    x : :class:`QuadMesh` or :class:`MeshSequence`.  The mean edge length is
    that of position 0.  ``vertex`` given: that vertex moves by a random unit
    direction times ``eps * L``; ``vertex=None``: every vertex moves by its own
    random unit direction times ``eps * L``.  A sequence gets the same
    world-space displacement in every position (so a flexion is no longer
    isometric); velocities are dropped.  Returns the same type.  For the
    certifier's calibration (a flexible mesh moved by eps gives a defect of
    order eps).
    """
    if isinstance(x, QuadMesh):
        P, F, gs = x.V[None], x.F, x.grid_shape
    elif isinstance(x, MeshSequence):
        P, F, gs = x.positions, x.faces, x.grid_shape
    else:
        raise MeshError(f"perturb needs a QuadMesh or a MeshSequence, got {type(x).__name__}")
    try:
        eps = float(eps)
    except (TypeError, ValueError):
        raise MeshError(f"eps must be a number, got {eps!r}") from None
    if not np.isfinite(eps) or eps < 0:
        raise MeshError(f"eps must be finite and >= 0, got {eps}")
    nV = P.shape[1]
    rng = np.random.default_rng(seed)
    L = mean_edge_length(P[0], F)
    if vertex is None:
        d = rng.standard_normal((nV, 3))
    else:
        if isinstance(vertex, bool) or not isinstance(vertex, (int, np.integer)) or not 0 <= vertex < nV:
            raise MeshError(f"vertex must be an index in 0..{nV - 1}, got {vertex!r}")
        d = np.zeros((nV, 3))
        d[vertex] = rng.standard_normal(3)
    nrm = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, nrm, out=np.zeros_like(d), where=nrm > 0) * (eps * L)
    Q = P + d[None]
    if isinstance(x, QuadMesh):
        return QuadMesh(Q[0], F, gs)
    meta = dict(x.meta)
    meta.update(perturbed=dict(eps=eps, vertex=vertex, seed=seed, mean_edge=L))
    return MeshSequence(Q, F, gs, meta=meta)


# ----------------------------------------------------------------------------- registry

@dataclass(frozen=True)
class CatalogEntry:
    """One named class: ``generator(**kw) -> MeshSequence``."""

    name: str
    generator: Callable[..., MeshSequence]
    description: str
    flexible: bool
    planar: Optional[bool]
    grid: bool


_ENTRIES = (
    CatalogEntry("miura_ori", miura_ori, "Miura-ori of congruent parallelograms, closed form in the "
                 "fold parameter psi", True, True, True),
    CatalogEntry("voss_net", voss_net, "non-Miura discrete Voss net (planar, isogonal vertices) "
                 "from sector angles, folds tan(psi/2) scaled by tau and 1/tau", True, True, True),
    CatalogEntry("flat_foldable_3x3", flat_foldable_3x3, "flexible planar 3 x 3 with flat-foldable "
                 "vertices from sector angles, tan-half folds proportional to t", True, True, True),
    CatalogEntry("translational_net", translational_net, "translational net a_i + b_j, profiles in the "
                 "xz- and yz-planes, z-increments scaled by lambda and 1/lambda", True, True, True),
    CatalogEntry("t_net", t_net, "discrete surface of revolution (T-net of isosceles trapezoids), "
                 "meridian angle theta changes", True, True, True),
    CatalogEntry("strip_2xn", strip_2xn, "2 x n strip (skew or planar), exact 4-bar propagation "
                 "vertex by vertex", True, None, True),
    CatalogEntry("vertex_star", vertex_star, "one interior vertex with n quads (not a grid), exact "
                 "spherical n-bar flexion", True, None, False),
    CatalogEntry("rigid_planar", rigid_planar, "control: generic rigid Q-net (planar faces), N "
                 "non-isometric positions / rigid motions / single", False, True, True),
    CatalogEntry("rigid_skew", rigid_skew, "control: generic rigid skew grid, N non-isometric "
                 "positions / rigid motions / single", False, False, True),
)
_BY_NAME = {e.name: e for e in _ENTRIES}


def names() -> tuple:
    """Names of the catalogue's classes, in catalogue order."""
    return tuple(e.name for e in _ENTRIES)


def entries() -> tuple:
    """All :class:`CatalogEntry` records (name, generator, description, flexible, planar, grid).

    ``planar`` is None where the generator has a ``planar`` switch.
    """
    return _ENTRIES


def get(name: str, **kw) -> MeshSequence:
    """Generate the named class: ``get("miura_ori", rows=3, cols=5)``."""
    if name not in _BY_NAME:
        raise MeshError(f"unknown catalogue class {name!r}; known: {', '.join(names())}")
    gen = _BY_NAME[name].generator
    try:
        inspect.signature(gen).bind(**kw)
    except TypeError as exc:
        raise MeshError(f"{name}: {exc}") from None
    return gen(**kw)
