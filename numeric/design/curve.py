"""The configuration curve of a planar-faced 3x3 mesh, followed exactly (4.3.1).

A planar-faced 3x3 mesh with given sector angles flexes iff its configuration
space (fold angles of the 12 interior edges with every vertex star closed) has
a curve through the given configuration.  Driven by the fold ``psi_z`` of the
top central edge ``(1,1)-(1,2)`` (the "17th parameter" of Fig. 15), the other
central folds follow from the vertex relations (:mod:`.stars`), each a
quadratic with two roots:

- vertex (1,1), edges right/down: ``z -> w`` (left central edge ``(1,1)-(2,1)``);
- vertex (1,2), edges down/left: ``z -> v`` (right central edge ``(1,2)-(2,2)``);
- vertex (2,1), edges up/right:  ``w -> u`` (bottom central edge ``(2,1)-(2,2)``);
- vertex (2,2), edges left/up: the relation of ``(u, v)`` must vanish: the
  closure residual.  The mesh flexes where it vanishes on a whole branch.

(``w, z, v, u`` are the central folds of Appendix A and DESIGN.md 5.)  The
outer folds follow from each star (two roots, the one that closes the star).
A branch is followed by continuity in small steps of ``psi_z`` (the root
nearest the previous one); every position is then an exact configuration (to
rounding) and :func:`numeric.angle_mesh.planar_mesh_from_angles` realises it.
Nothing is fitted.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..angle_mesh import vertex_stars
from ..errors import MeshError
from .stars import pair_coefficients, solve_x, solve_y

__all__ = ["CurveOptions", "central_candidates", "closure_residuals", "all_folds", "follow_curve",
           "Branch"]


@dataclass(frozen=True)
class CurveOptions:
    """closure_tol: largest |closure residual| (normalised relation at vertex
    (2,2)) on the curve; step: largest step of psi_z (radians) while following;
    max_fold: largest |fold| (radians) allowed on the curve; span: half width of
    the followed interval of psi_z around the start."""

    closure_tol: float = 1e-9
    step: float = 0.01
    max_fold: float = np.radians(160.0)
    span: float = 0.6


def _coefs(S):
    S = np.asarray(S, dtype=np.float64).reshape(2, 2, 4)
    return S, _pair_table(S.tobytes())


@lru_cache(maxsize=16)
def _pair_table(key: bytes) -> dict:
    """The 16 pair relations of the sectors with these bytes (cached: a curve is followed in some
    hundred steps with one set of angles; the entries are read, never written)."""
    S = np.frombuffer(key, dtype=np.float64).reshape(2, 2, 4)
    return {(a, b, k): pair_coefficients(S[a, b], k) for a in (0, 1) for b in (0, 1) for k in range(4)}


def central_candidates(S, z):
    """All 8 root combinations of (w, v, u) at tan-half z: (..., 8, 3) and the
    closure residual (..., 8) at vertex (2,2) (relation of (u, v), normalised
    by the sum of |coefficients| times (1 + u^2)(1 + v^2))."""
    S, c = _coefs(S)
    z = np.asarray(z, dtype=np.float64)
    W = solve_y(c[0, 0, 0], z)                       # (..., 2)
    Vv = solve_x(c[0, 1, 1], z)                      # (..., 2)
    U = solve_y(c[1, 0, 3], W)                       # (..., 2, 2)
    cand, res = [], []
    for i in range(2):
        for j in range(2):
            for k in range(2):
                w, v, u = W[..., i], Vv[..., j], U[..., i, k]
                cand.append(np.stack([w, v, u], axis=-1))
                res.append(closure_residuals(c[1, 1, 2], u, v))
    return np.stack(cand, axis=-2), np.stack(res, axis=-1)


def closure_residuals(coef, x, y):
    """Normalised pair relation value (invariant under scaling the coefficients)."""
    k22, k20, k02, k11, k00 = np.moveaxis(np.asarray(coef), -1, 0)
    val = k22 * x * x * y * y + k20 * x * x + k02 * y * y + k11 * x * y + k00
    scale = (np.abs(k22) + np.abs(k20) + np.abs(k02) + np.abs(k11) + np.abs(k00)) * (1 + x * x) * (1 + y * y)
    return val / scale


def _closing_root(S, known, roots, which):
    """Of two candidate folds, the one that closes the star: ``which`` in
    ('right', 'down') is the unknown passed to vertex_stars, ``known`` the
    other (fold angle), checked against the star's implied (left or up)."""
    best, err = None, np.inf
    for r in roots:
        if not np.isfinite(r):
            continue
        f = 2 * np.arctan(r)
        if which == "right":          # known = (down, left)
            st = vertex_stars(S, f, known[0])
            e = abs(np.angle(np.exp(1j * (st["fold_left"] - known[1]))))
        else:                         # known = (right, up)
            st = vertex_stars(S, known[0], f)
            e = abs(np.angle(np.exp(1j * (st["fold_up"] - known[1]))))
        if abs(st["gap"]) + e < err:
            best, err = f, abs(float(st["gap"])) + e
    return best, err


def all_folds(S, z, w, v, u):
    """Row folds (2, 3) and column folds (3, 2) (:mod:`numeric.angle_mesh` order)
    from the four central tan-halves, and the worst star closure mismatch."""
    S, c = _coefs(S)
    fz, fw, fv, fu = (2 * np.arctan(t) for t in (z, w, v, u))
    s11 = vertex_stars(S[0, 0], fz, fw)
    # (1,2): knows down v and left z; right from the (right, down) relation
    r12, e1 = _closing_root(S[0, 1], (fv, fz), solve_x(c[0, 1, 0], v), "right")
    s12 = vertex_stars(S[0, 1], r12, fv)
    # (2,1): knows right u and up w; down from the (right, down) relation
    d21, e2 = _closing_root(S[1, 0], (fu, fw), solve_y(c[1, 0, 0], u), "down")
    s21 = vertex_stars(S[1, 0], fu, d21)
    # (2,2): knows left u and up v; right from the (up, right) relation, then down
    best = (None, None, np.inf)
    for r in solve_y(c[1, 1, 3], v):
        if not np.isfinite(r):
            continue
        for dd in solve_y(c[1, 1, 0], r):
            if not np.isfinite(dd):
                continue
            st = vertex_stars(S[1, 1], 2 * np.arctan(r), 2 * np.arctan(dd))
            e = (abs(float(st["gap"])) + abs(np.angle(np.exp(1j * (st["fold_left"] - fu))))
                 + abs(np.angle(np.exp(1j * (st["fold_up"] - fv)))))
            if e < best[2]:
                best = (2 * np.arctan(r), 2 * np.arctan(dd), e)
    r22, d22, e3 = best
    if r12 is None or d21 is None or r22 is None:
        raise MeshError("a vertex star does not close at this configuration")
    rows = np.array([[float(s11["fold_left"]), fz, r12], [float(s21["fold_left"]), fu, r22]])
    cols = np.array([[float(s11["fold_up"]), float(s12["fold_up"])], [fw, fv], [d21, d22]])
    err = max(e1, e2, e3, abs(float(s11["gap"])))
    return rows, cols, err


@dataclass(frozen=True)
class Branch:
    """A followed stretch of the configuration curve: ``psi`` (K,) drive folds
    (increasing), ``central`` (K, 4) tan-halves (w, z, v, u), ``residual`` (K,)
    closure residuals, and the interval actually reached."""

    psi: np.ndarray
    central: np.ndarray
    residual: np.ndarray


def _walk(S, psi0, state, target, opts):
    """Follow from (psi0, state=(w, v, u)) towards target; returns the list of
    (psi, (w, v, u), residual) reached before the curve leaves the allowed set."""
    out = []
    n = max(1, int(np.ceil(abs(target - psi0) / opts.step)))
    prev = np.asarray(state, dtype=np.float64)
    for psi in np.linspace(psi0, target, n + 1)[1:]:
        cand, res = central_candidates(S, np.tan(psi / 2))
        ang = 2 * np.arctan(cand)
        dist = np.where(np.all(np.isfinite(ang), axis=-1),
                        np.max(np.abs(ang - 2 * np.arctan(prev)), axis=-1), np.inf)
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]) or abs(res[k]) > opts.closure_tol or \
                np.max(np.abs(ang[k])) > opts.max_fold or dist[k] > 20 * opts.step + 0.2:
            break
        prev = cand[k]
        out.append((psi, prev.copy(), float(res[k])))
    return out


def follow_curve(S, psi0, opts: CurveOptions = CurveOptions()) -> Branch:
    """The branch through the drive fold ``psi0`` on which the closure holds.

    Picks, at ``psi0``, among the root combinations whose closure residual is
    below ``closure_tol`` (none: :class:`MeshError`, the angles do not flex
    there) and whose folds are below ``max_fold``, the least degenerate one
    (largest smallest |fold|: a branch keeping one edge flat is a last
    resort), then walks both ways up to ``opts.span`` (or until a root
    turns complex, a fold exceeds ``max_fold`` or the residual grows: the
    curve's end within the allowed set).
    """
    if abs(psi0) >= opts.max_fold or psi0 == 0:
        raise MeshError(f"the drive fold must be nonzero and below {np.degrees(opts.max_fold):.0f} degrees")
    cand, res = central_candidates(S, np.tan(psi0 / 2))
    ang = np.abs(2 * np.arctan(cand))
    ok = np.all(np.isfinite(cand), axis=-1) & np.all(ang < opts.max_fold, axis=-1)
    r = np.where(ok, np.abs(res), np.inf)
    closing = np.flatnonzero(r <= opts.closure_tol)
    if closing.size == 0:
        raise MeshError(f"no configuration closes at psi_z = {psi0:.4g} (best closure residual "
                        f"{np.min(r):.2e}): the angles do not flex there")
    # several branches may close (e.g. a component with one edge kept flat): take the least degenerate
    k = int(closing[np.argmax(np.min(ang[closing], axis=-1))])
    start = (psi0, cand[k].copy(), float(res[k]))
    lo = _walk(S, psi0, cand[k], psi0 - opts.span, opts)
    hi = _walk(S, psi0, cand[k], psi0 + opts.span, opts)
    pts = lo[::-1] + [start] + hi
    psi = np.array([p[0] for p in pts])
    central = np.array([[p[1][0], np.tan(p[0] / 2), p[1][1], p[1][2]] for p in pts])
    return Branch(psi, central, np.array([p[2] for p in pts]))
