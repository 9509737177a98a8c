"""Rigid 3x3 meshes given in several exactly isometric configurations (adversarial inputs).

A generic 3 x 3 quad mesh is rigid, but its configuration space (the real
solutions of the four vertex relations ``T1(z, w)``, ``T2(v, z)``, ``T3(u, v)``,
``T4(w, u)`` of (28), Appendix A; the real roots of ``H``) has several isolated
points.  Two configurations close to each other are the bistable snaps of
Fig. 9: the positions are mutually isometric to rounding, yet no continuous
flexion joins them.  A certifier that follows the chain through the given
positions finds this the hardest case (issue 10, item 1), so these meshes are
the soundness campaign's adversarial inputs (``benchmarks/soundness.py``).

Construction (numeric only; the vertex relation is :mod:`numeric.linkage`'s)
-----------------------------------------------------------------------------
Vertices of the 4 x 4 grid ``(i, j)`` at ``4 i + j``; the central face has the
corners 5, 6, 10, 9 and the central edges ``e0 = 5-6`` (top), ``e1 = 6-10``
(right), ``e2 = 9-10`` (bottom), ``e3 = 5-9`` (left).

- **planar faces** (:func:`planar_multiconfig`): unknowns are the 16 sector
  angles of the four interior vertices and the tan-half folds of the central
  edges in every configuration.  Equations: the vertex relation of each
  interior vertex in each configuration (normalised as in (28): the ``xy``
  coefficient is 2), the central face's angle sum ``2 pi``, and configuration
  ``k``'s top fold ``psi_0`` pinned to its target (the other folds free).  Newton with minimum-norm steps (``numpy.linalg.lstsq``) and
  backtracking solves this underdetermined system to rounding; the other
  folds follow from :func:`numeric.angle_mesh.vertex_stars`, and
  :func:`numeric.angle_mesh.planar_mesh_from_angles` realises every
  configuration with the same angles and lengths (hence exactly isometric).
- **more configurations** (:func:`extend_configurations`, used by
  :func:`sample_multiconfig` beyond 3-4): every real solution of the chain of
  vertex relations around the central face (:func:`chain_configurations`: 16
  root choices, zeros of the closure over a grid of the top fold, bisection),
  realised by hinge rotations of the edge faces and rigid motions of the
  corner faces (:func:`realise_configuration`).
- **skew faces** (:func:`skew_multiconfig`): unknowns are all vertex
  positions of every configuration; residuals are the squared distances of
  the 42 face vertex pairs (10) of configuration ``k`` against configuration
  0, the central face of every configuration kept at configuration 0's
  (gauge), configuration 0's central face and top fold kept at the start's,
  and configuration ``k``'s top fold pinned.  Gauss-Newton with minimum-norm
  steps from a random rigid skew grid (:func:`numeric.catalog.rigid_skew`).

Checks (every output; :class:`MeshError` when one fails)
---------------------------------------------------------
- ``E_max`` (Table 1) of all positions against position 0 at most
  ``ISO_TARGET`` (1e-13); faces keep their orientation (signed volumes of the
  skew faces' tetrahedra keep their sign);
- no degenerate vertex star (:func:`_pair_degeneracy`: Newton is drawn to
  flexible meshes with a hinge that stays flat), and the chain closes at every
  configuration itself (validates the check below);
- configurations distinct: consecutive configurations differ in some central
  fold by at least ``MIN_SEPARATION``;
- **not flexible**: :func:`chain_closure_gap`, the closure of the chain of
  local vertex relations around the central face, driven by the top edge's
  local dihedral and started from each configuration, is at least
  ``MIN_GAP`` at the midpoint between consecutive configurations (it
  vanishes identically on a flexion), and somewhere within 0.3 rad of the
  configurations it reaches ``MIN_MARGIN`` = 1e-3 or the branch ends (so a
  ``flexible`` verdict at tol <= 1e-4 is false).  The tests confirm rigidity
  independently with the certifier's normalised ``|H|`` (``algebra``).

Libraries: the solves are a few dozen unknowns; ``numpy.linalg.lstsq`` gives
the minimum-norm step directly (scipy.optimize.least_squares has no
minimum-norm mode for underdetermined systems and stops at its own tolerances,
above rounding).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .angle_mesh import planar_mesh_from_angles, vertex_stars
from .catalog import rigid_planar, rigid_skew
from .errors import MeshError
from .linkage import vertex_relation_coefficients
from .mesh import MeshSequence, grid_faces
from .metrics import face_pair_list, isometry_metrics

__all__ = ["MultiConfigOptions", "multiconfig", "planar_multiconfig", "skew_multiconfig",
           "chain_configurations", "realise_configuration", "extend_configurations",
           "sample_multiconfig", "central_chain", "chain_closure_gap", "chain_gap_profile", "random_spacings"]

GRID = (4, 4)
FACES = grid_faces(*GRID)
CENTRAL = (5, 6, 10, 9)                     # corners of the central face, in chain order
CENTRAL_EDGES = ((5, 6), (6, 10), (9, 10), (5, 9))   # e0 top, e1 right, e2 bottom, e3 left
# chain order: at vertex CENTRAL[v] the relation goes from edge CHAIN_IN[v] to CHAIN_OUT[v]
CHAIN_IN = (3, 0, 1, 2)
CHAIN_OUT = (0, 1, 2, 3)

MIN_COEF = 1e-2         # least |A22|, |A20|, |A02|, |A00| (normalised as in (28)): no degenerate star
                         # (Newton is otherwise drawn to flexible degenerate meshes, e.g. a flat hinge)
ISO_TARGET = 1e-13       # E_max every output must reach
MIN_SEPARATION = 5e-4    # radians: consecutive configurations differ at least this much in a central fold
MIN_GAP = 1e-10          # radians: chain closure gap between configurations (0 on a flexion)
MARGIN_WINDOW = 0.3      # radians beyond the configurations' top folds over which the margin is measured
MARGIN_SAMPLES = 121
MIN_MARGIN = 1e-3        # radians: the chain gap must reach this somewhere in the window (far from flexible
                         # at every tolerance the campaign uses, 1e-8 .. 1e-4)
SOLVE_TOL = 1e-15        # residual at which Newton stops
MAX_ITER = 80
FD_STEP = 1e-7


@dataclass(frozen=True)
class MultiConfigOptions:
    """n_configs : 2..6 configurations; spacings : (n_configs - 1,) radians
    between consecutive configurations' top folds (default
    :func:`random_spacings`); seed : start mesh and lengths; planar : faces."""

    n_configs: int = 2
    planar: bool = True
    seed: int = 0
    spacings: tuple = None


def random_spacings(rng, n: int, lo: float = 1e-3, hi: float = 0.3) -> np.ndarray:
    """``n`` spacings log-uniform in ``[lo, hi]`` radians."""
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


# ----------------------------------------------------------------------------- local chain (planar and skew)

def _cross(a, b):
    """np.cross for (..., 3) arrays without its per-call overhead (the solves call it often)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _ang(a, b):
    return np.arctan2(np.linalg.norm(_cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def _star(p):
    """Neighbours of interior vertex p of the 4 x 4 grid in cyclic order (right, down, left, up)."""
    return (p + 1, p + 4, p - 1, p - 4)


def _fold_stencil(p, q):
    """For edge p-q: the two faces' corner neighbours (a, b) at p and whether the
    first face traverses p -> q."""
    out = []
    for f in FACES:
        f = list(f)
        if p in f and q in f:
            k = f.index(p)
            out.append((f[k - 1], f[(k + 1) % 4]))
    return out, out[0][1] == q


_STENCILS = {}


def _local_fold(V, p, q):
    """Local dihedral at vertex p of edge p-q (the fold of the planar star at p,
    :mod:`numeric.linkage` convention: normals right-handed with the face order,
    edge direction as traversed by the first face).  For planar faces the fold.
    V : (..., 16, 3); returns (...,)."""
    if (p, q) not in _STENCILS:
        _STENCILS[(p, q)] = _fold_stencil(p, q)
    (fa, fb), (ga, gb) = _STENCILS[(p, q)][0]
    forward = _STENCILS[(p, q)][1]
    V = np.asarray(V, dtype=np.float64)
    nf = _unit(_cross(V[..., fb, :] - V[..., p, :], V[..., fa, :] - V[..., p, :]))
    ng = _unit(_cross(V[..., gb, :] - V[..., p, :], V[..., ga, :] - V[..., p, :]))
    d = _unit(V[..., q, :] - V[..., p, :]) * (1.0 if forward else -1.0)
    return np.arctan2(np.sum(_cross(nf, ng) * d, axis=-1), np.sum(nf * ng, axis=-1))


def central_chain(V):
    """The chain of local vertex relations around the central face of a 3 x 3.

    V : (16, 3) one position.  Returns ``(coef, folds, offsets)``: ``coef``
    (4, 5) the relation coefficients of :func:`numeric.linkage.vertex_relation_coefficients`
    at the central vertices (chain order, ``x`` = incoming edge, ``y`` =
    outgoing), ``folds`` (4, 2) the local dihedrals (in, out) at each vertex, and
    ``offsets`` (4,): local dihedral of edge ``e_k`` at its chain-later vertex
    minus at its earlier one (constant along a flexion: both local planes of a
    face turn with it).
    """
    V = np.asarray(V, dtype=np.float64)
    coef = np.zeros((4, 5))
    folds = np.zeros((4, 2))
    for v, p in enumerate(CENTRAL):
        nb = _star(p)
        ends = [q for e in (CHAIN_IN[v], CHAIN_OUT[v]) for q in CENTRAL_EDGES[e] if q != p]
        i, j = nb.index(ends[0]), nb.index(ends[1])
        s = (j - i) % 4
        order = [nb[(i + t * s) % 4] for t in range(4)]
        e = [V[q] - V[p] for q in order]
        a = [_ang(e[t], e[(t + 1) % 4]) for t in range(4)]
        coef[v] = vertex_relation_coefficients(*a)
        folds[v] = float(_local_fold(V, p, ends[0])), float(_local_fold(V, p, ends[1]))
    # edge e_k: outgoing at vertex k, incoming at vertex k+1
    offsets = np.array([folds[(k + 1) % 4, 0] - folds[k, 1] for k in range(4)])
    return coef, folds, offsets


def _solve_y(c, x):
    """Real roots y of the relation with coefficients c at x (tan-half folds)."""
    a = c[0] * x * x + c[2]
    b = c[3] * x
    d = c[1] * x * x + c[4]
    disc = b * b - 4 * a * d
    if disc < 0:
        return np.zeros(0)
    r = np.sqrt(disc)
    return np.array([(-b + r) / (2 * a), (-b - r) / (2 * a)])


def chain_closure_gap(V, psi_start, near=None):
    """Closure gap (radians) of the chain around the central face.

    Drive the outgoing local dihedral at central vertex 0 (edge ``e0``, top)
    to ``psi_start``, solve the relations at vertices 1, 2, 3, 0 in turn
    (choosing at each the real root nearest ``near`` (4, 2) local dihedrals, by
    default those of ``V``), and return ``|psi_end - psi_start|``, wrapped.
    0 on a flexion through ``V``; ``inf`` where a relation has no real root
    (no configuration there).
    """
    coef, folds, off = central_chain(V)
    ref = folds if near is None else np.asarray(near, dtype=np.float64)
    psi = float(psi_start)
    for step in (1, 2, 3, 0):
        psi_in = psi + off[(step - 1) % 4]
        ys = _solve_y(coef[step], np.tan(psi_in / 2))
        if ys.size == 0:
            return np.inf
        cand = 2 * np.arctan(ys)
        psi = float(cand[np.argmin(np.abs(np.angle(np.exp(1j * (cand - ref[step, 1])))))])
    return float(abs(np.angle(np.exp(1j * (psi - float(psi_start))))))


def chain_gap_profile(V, psi_values):
    """Closure gaps along the chain's branch through configuration V.

    psi_values : increasing (K,) local dihedrals of the top edge.  Marches from
    V's own value outwards in both directions, each step choosing the roots
    nearest the previous step's folds (:func:`chain_closure_gap`).  Returns
    (K,) gaps; ``inf`` from where the branch has no real root on.  On a flexion
    through V every gap is 0 to rounding.
    """
    psi_values = np.asarray(psi_values, dtype=np.float64)
    coef, folds, off = central_chain(V)
    psi0 = folds[0, 1]
    gaps = np.full(psi_values.shape, np.inf)
    for sel in (np.flatnonzero(psi_values >= psi0), np.flatnonzero(psi_values < psi0)[::-1]):
        ref = folds.copy()
        for idx in sel:
            g, ref_new = _march(coef, psi_values[idx], ref, off)
            if not np.isfinite(g):
                break
            gaps[idx], ref = g, ref_new
    return gaps


def _march(coef, psi_start, ref, off):
    new = ref.copy()
    psi = float(psi_start)
    new[0, 1] = psi
    for step in (1, 2, 3, 0):
        psi_in = psi + off[(step - 1) % 4]
        new[step, 0] = psi_in
        ys = _solve_y(coef[step], np.tan(psi_in / 2))
        if ys.size == 0:
            return np.inf, ref
        cand = 2 * np.arctan(ys)
        psi = float(cand[np.argmin(np.abs(np.angle(np.exp(1j * (cand - ref[step, 1])))))])
        if step:
            new[step, 1] = psi
    return float(abs(np.angle(np.exp(1j * (psi - float(psi_start)))))), new


def _pair_degeneracy(coef):
    """min over the four relations of max(|k_a|, |k_b|) / (k11 / 2) over the pairs
    (k02, k00), (k22, k20), (k20, k00), (k22, k02): a pair near 0 lets the
    relation hold for every value of one fold at a fold of 0 or pi of the other
    (a flat or folded-flat hinge: a flexible degenerate star)."""
    c = np.abs(coef) / (0.5 * np.abs(coef[:, 3:4]))
    k22, k20, k02, k00 = c[:, 0], c[:, 1], c[:, 2], c[:, 4]
    pairs = [np.maximum(k02, k00), np.maximum(k22, k20), np.maximum(k20, k00), np.maximum(k22, k02)]
    return float(np.min(pairs))


def _check_output(P, planar):
    """E_max, orientation, separation and rigidity checks; returns a meta dict."""
    iso = isometry_metrics(P, FACES).emax
    if not iso <= ISO_TARGET:
        raise MeshError(f"multiconfig: E_max {iso:.2e} above {ISO_TARGET:g}")
    if not planar:
        Q = P[:, FACES, :]
        vol = np.einsum("nfk,nfk->nf", _cross(Q[:, :, 1] - Q[:, :, 0], Q[:, :, 2] - Q[:, :, 0]),
                        Q[:, :, 3] - Q[:, :, 0])
        if np.any(np.sign(vol) != np.sign(vol[0])):
            raise MeshError("multiconfig: a face changed orientation between configurations")
    coef = central_chain(P[0])[0]
    small = _pair_degeneracy(coef)
    if small < MIN_COEF:
        raise MeshError(f"multiconfig: a vertex relation coefficient is {small:.1e} (normalised as in (28)): "
                        f"degenerate vertex star")
    folds = np.array([central_chain(p)[1] for p in P])          # (N, 4, 2)
    self_gap = max(chain_closure_gap(p, f[0, 1], f) for p, f in zip(P, folds))
    if not self_gap <= 1e-10:
        raise MeshError(f"multiconfig: the chain does not close at a configuration itself ({self_gap:.1e})")
    sep = np.max(np.abs(np.diff(folds, axis=0)), axis=(1, 2))
    if np.any(sep < MIN_SEPARATION):
        raise MeshError(f"multiconfig: configurations only {sep.min():.1e} rad apart")
    gaps = []
    for k in range(P.shape[0] - 1):
        mid = 0.5 * (folds[k, 0, 1] + folds[k + 1, 0, 1])
        near = 0.5 * (folds[k] + folds[k + 1])
        gaps.append(min(chain_closure_gap(P[k], mid, near), chain_closure_gap(P[k + 1], mid, near)))
    if min(gaps) < MIN_GAP:
        raise MeshError(f"multiconfig: chain closes between configurations (gap {min(gaps):.1e}): flexible?")
    top = folds[:, 0, 1]
    window = np.linspace(top.min() - MARGIN_WINDOW, top.max() + MARGIN_WINDOW, MARGIN_SAMPLES)
    margin = float(np.max(chain_gap_profile(P[0], window)))
    if margin < MIN_MARGIN:
        raise MeshError(f"multiconfig: chain gap below {MIN_MARGIN:g} over the whole window ({margin:.1e}): "
                        f"too close to a flexible mesh")
    return dict(e_max=iso, separations=sep, midpoint_gaps=np.array(gaps), central_folds=folds[:, :, 1],
                rigidity_margin=margin)


# ----------------------------------------------------------------------------- Newton, minimum norm

def _newton(residual, x, jacobian=None):
    """Minimum-norm Newton (lstsq) with backtracking on ||r||, Levenberg-Marquardt
    steps where backtracking fails; central-difference Jacobian unless given.
    Returns (x, ||r||_inf)."""
    r = residual(x)
    nr = np.linalg.norm(r)
    for _ in range(MAX_ITER):
        if np.max(np.abs(r)) <= SOLVE_TOL:
            break
        J = _fd_jacobian(residual, x) if jacobian is None else jacobian(residual, x)
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        xn, rn = _backtrack(residual, x, step, nr)
        mu = 1e-6 * np.linalg.norm(J, 2) ** 2
        while xn is None and mu < 1e6:      # Levenberg-Marquardt steps where Newton's fail
            step = -J.T @ np.linalg.solve(J @ J.T + mu * np.eye(r.size), r)
            xn, rn = _backtrack(residual, x, step, nr)
            mu *= 100
        if xn is None:
            break
        x, r, nr = xn, rn, np.linalg.norm(rn)
    return x, float(np.max(np.abs(r)))


def _fd_jacobian(residual, x):
    J = np.empty((residual(x).size, x.size))
    for i in range(x.size):
        dx = np.zeros_like(x)
        h = FD_STEP * max(1.0, abs(x[i]))
        dx[i] = h
        J[:, i] = (residual(x + dx) - residual(x - dx)) / (2 * h)
    return J


def _backtrack(residual, x, step, nr):
    t = 1.0
    while t > 1e-4:
        xn = x + t * step
        rn = residual(xn)
        if np.all(np.isfinite(rn)) and np.linalg.norm(rn) < nr:
            return xn, rn
        t *= 0.5
    return None, None


# ----------------------------------------------------------------------------- planar faces

# interior vertex (a, b) of angle_mesh; chain edges x = edge k, y = edge k+1 of (r, d, l, u)
_PLANAR_STARS = (((0, 0), 0, 0, 3), ((0, 1), 1, 1, 0), ((1, 1), 2, 2, 1), ((1, 0), 3, 3, 2))
# (vertex, k, central edge index of edge k, of edge k+1): e0 top, e1 right, e2 bottom, e3 left


def _planar_residual(theta, N, pins):
    S = theta[:16].reshape(2, 2, 4)
    X = theta[16:].reshape(N, 4)
    out = []
    for (a, b), k, ex, ey in _PLANAR_STARS:
        s = np.roll(S[a, b], -k)
        c = vertex_relation_coefficients(*s)
        c = c / (0.5 * c[3])
        x, y = X[:, ex], X[:, ey]
        out.append(c[0] * x * x * y * y + c[1] * x * x + c[2] * y * y + 2 * x * y + c[4])
    out.append(np.atleast_1d(S[0, 0, 0] + S[0, 1, 1] + S[1, 1, 2] + S[1, 0, 3] - 2 * np.pi))
    out.append(X[:, 0] - pins)
    return np.concatenate(out)


def _planar_start(seed):
    """Sector angles (2, 2, 4) and central tan-half folds (4,) of a random Q-net."""
    V = rigid_planar(3, 3, seed=seed, mode="single").positions[0]
    S = np.zeros((2, 2, 4))
    for a in range(2):
        for b in range(2):
            p = 4 * (a + 1) + b + 1
            e = [V[q] - V[p] for q in _star(p)]
            S[a, b] = [_ang(e[t], e[(t + 1) % 4]) for t in range(4)]
    folds = [_local_fold(V, *e) for e in CENTRAL_EDGES]
    return S, np.tan(np.array(folds) / 2)


def _planar_folds(S, X):
    """All interior folds (row_folds (N, 2, 3), col_folds (N, 3, 2)) from the central ones."""
    N = X.shape[0]
    RF, CF = np.zeros((N, 2, 3)), np.zeros((N, 3, 2))
    psi = 2 * np.arctan(X)
    RF[:, 0, 1], CF[:, 1, 1], RF[:, 1, 1], CF[:, 1, 0] = psi.T      # top, right, bottom, left
    outer = {(0, 0): ((RF, (0, 0)), (CF, (0, 0))), (0, 1): ((CF, (0, 1)), (RF, (0, 2))),
             (1, 1): ((RF, (1, 2)), (CF, (2, 1))), (1, 0): ((CF, (2, 0)), (RF, (1, 0)))}
    for (a, b), k, ex, ey in _PLANAR_STARS:
        st = vertex_stars(np.roll(S[a, b], -k), psi[:, ex], psi[:, ey])
        (A, ia), (B, ib) = outer[(a, b)]
        A[(slice(None),) + ia] = st["fold_left"]
        B[(slice(None),) + ib] = st["fold_up"]
    return RF, CF


def planar_multiconfig(n_configs: int = 2, *, seed: int = 0, spacings=None) -> MeshSequence:
    """A rigid planar-faced 3 x 3 in ``n_configs`` exactly isometric configurations.

    Configuration ``k`` has the top central fold ``psi_0 + sum(spacings[:k])``
    (default :func:`random_spacings` from ``seed``).  Raises :class:`MeshError`
    when the solve or a check of the module docstring fails (try another seed).
    """
    N, sp = _configs(n_configs, seed, spacings)
    S0, x0 = _planar_start(seed)
    psi_top = 2 * np.arctan(x0[0]) + np.concatenate([[0.0], np.cumsum(sp)])
    pins = np.tan(psi_top / 2)
    X0 = np.repeat(x0[None], N, axis=0)
    X0[:, 0] = pins

    def residual(theta):
        return _planar_residual(theta, N, pins)

    theta, res = _newton(residual, np.concatenate([S0.ravel(), X0.ravel()]))
    if not res <= 1e-14:
        raise MeshError(f"planar_multiconfig: the vertex relations did not close (residual {res:.1e}); "
                        f"try another seed")
    S, X = theta[:16].reshape(2, 2, 4), theta[16:].reshape(N, 4)
    if np.any(S <= 0.05) or np.any(S >= np.pi - 0.05):
        raise MeshError("planar_multiconfig: a sector angle left (0.05, pi - 0.05); try another seed")
    RF, CF = _planar_folds(S, X)
    rng = np.random.default_rng([seed, 2])
    lengths = {k: rng.uniform(0.85, 1.15, n) for k, n in
               (("row_lengths", 1), ("col_lengths", 1), ("top", 2), ("bottom", 2), ("left", 2), ("right", 2))}
    am = planar_mesh_from_angles(S, RF, CF, **lengths)
    closure = max(am.vertex_closure, am.frame_closure, am.ray_gap)
    if not closure <= 1e-12:
        raise MeshError(f"planar_multiconfig: realisation closure defect {closure:.1e}")
    return _sequence(am.positions, True, seed, sp, dict(sectors=S, residual=res, closure=closure))


def _configs(n_configs, seed, spacings):
    if isinstance(n_configs, bool) or not isinstance(n_configs, (int, np.integer)) or not 2 <= n_configs <= 6:
        raise MeshError(f"n_configs must be an integer in 2..6, got {n_configs!r}")
    N = int(n_configs)
    if spacings is None:
        sp = random_spacings(np.random.default_rng([seed, 1]), N - 1)
    else:
        sp = np.asarray(spacings, dtype=np.float64).ravel()
        if sp.shape != (N - 1,) or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
            raise MeshError(f"spacings must be {N - 1} positive numbers, got {sp.tolist()}")
    return N, sp


def _sequence(P, planar, seed, sp, extra):
    checks = _check_output(P, planar)
    meta = dict(name="rigid_multiconfig", flexible=False, planar=planar, seed=seed,
                spacings=np.asarray(sp), parameter=None, parameter_values=np.arange(P.shape[0], dtype=float),
                domain=None, **checks, **extra)
    return MeshSequence(P, FACES, GRID, meta=meta)


def multiconfig(options: MultiConfigOptions = MultiConfigOptions()) -> MeshSequence:
    """:func:`planar_multiconfig` or :func:`skew_multiconfig` per ``options``."""
    gen = planar_multiconfig if options.planar else skew_multiconfig
    return gen(options.n_configs, seed=options.seed, spacings=options.spacings)


# ----------------------------------------------------------------------------- skew faces

_PAIRS = face_pair_list(FACES)
_CENTRAL_FACE = 4


def _top_fold(X):
    """Local dihedral of the top central edge at vertex 5 for positions X (N, 16, 3)."""
    return _local_fold(X, 5, 6)


def _volumes(X):
    Q = X[..., FACES, :]
    return np.einsum("...fk,...fk->...f", _cross(Q[..., 1, :] - Q[..., 0, :], Q[..., 2, :] - Q[..., 0, :]),
                     Q[..., 3, :] - Q[..., 0, :])


def _skew_residual(z, N, X_start, targets):
    """Face pair squared distances and signed face volumes (orientation, (11)) of
    configuration k against 0, the central faces (gauge), the top folds."""
    X = z.reshape(N, 16, 3)
    L0 = np.sum((X[0, _PAIRS[:, 0]] - X[0, _PAIRS[:, 1]]) ** 2, axis=-1)
    Lk = np.sum((X[1:, _PAIRS[:, 0]] - X[1:, _PAIRS[:, 1]]) ** 2, axis=-1)
    vol = _volumes(X)
    cf = FACES[_CENTRAL_FACE]
    return np.concatenate([(Lk - L0).ravel(), (vol[1:] - vol[0]).ravel(), (X[1:, cf] - X[0, cf]).ravel(),
                           (X[0, cf] - X_start[cf]).ravel(), _top_fold(X) - targets])


def _skew_jacobian(residual, z, N):
    """Central-difference Jacobian in 2 x 48 sweeps instead of 48 N: a row of
    configuration k >= 1 depends on configurations k and 0 only, so one sweep
    perturbs configuration 0 and one perturbs 1..N-1 together (their rows are
    disjoint, :func:`_rows_of` picks them)."""
    n = 48
    r0 = residual(z)
    J = np.zeros((r0.size, z.size))
    for c in range(n):
        for ks in ([0], list(range(1, N))):
            dz = np.zeros_like(z)
            h = FD_STEP
            for k in ks:
                dz[k * n + c] = h
            d = (residual(z + dz) - residual(z - dz)) / (2 * h)
            for k in ks:
                J[:, k * n + c] = d * _rows_of(k, N, r0.size)
    return J


def _rows_of(k, N, m):
    """Mask of the residual rows that depend on configuration k (>= 1), or on 0."""
    npair, nf, ncf = len(_PAIRS), FACES.shape[0], 12
    mask = np.zeros(m)
    if k == 0:
        mask[:] = 1.0
        off = (N - 1) * (npair + nf + ncf)
        mask[off + ncf + 1:] = 0.0
        return mask
    mask[(k - 1) * npair:k * npair] = 1.0
    b = (N - 1) * npair
    mask[b + (k - 1) * nf:b + k * nf] = 1.0
    b += (N - 1) * nf
    mask[b + (k - 1) * ncf:b + k * ncf] = 1.0
    b += (N - 1) * ncf + ncf
    mask[b + k] = 1.0
    return mask


def skew_multiconfig(n_configs: int = 2, *, seed: int = 0, spacings=None) -> MeshSequence:
    """A rigid skew-faced 3 x 3 in ``n_configs`` exactly isometric configurations.

    Configuration ``k``'s top central edge has the local dihedral (at vertex
    5) ``psi_0 + sum(spacings[:k])``; start: :func:`numeric.catalog.rigid_skew`
    (``seed``).  Raises :class:`MeshError` when the solve or a check fails.
    """
    N, sp = _configs(n_configs, seed, spacings)
    V0 = rigid_skew(3, 3, seed=seed, mode="single").positions[0]
    targets = _top_fold(V0[None])[0] + np.concatenate([[0.0], np.cumsum(sp)])
    z, res = _newton(lambda z: _skew_residual(z, N, V0, targets), np.tile(V0.ravel(), N),
                     jacobian=lambda residual, z: _skew_jacobian(residual, z, N))
    if not res <= 1e-14:
        raise MeshError(f"skew_multiconfig: the face-rigid closure did not converge (residual {res:.1e}); "
                        f"try another seed")
    return _sequence(z.reshape(N, 16, 3), False, seed, sp, dict(residual=res))


# ----------------------------------------------------------------------------- all real configurations

# edge face of central edge e_k: its two vertices off the central face; corner faces: (free vertex,
# interior vertex, neighbour on one edge face, neighbour on the other)
_EDGE_FACE_VERTS = ((1, 2), (7, 11), (13, 14), (4, 8))
_CORNERS = ((0, 5, 1, 4), (3, 6, 2, 7), (15, 10, 11, 14), (12, 9, 8, 13))
ENUM_SAMPLES = 4001      # top-fold samples over (-pi, pi) when enumerating configurations


def _chain_end(coef, off, psi, bits):
    """Vectorised chain: psi (K,) -> (end (K,), folds (K, 4, 2)); nan where a root is not real."""
    folds = np.full(psi.shape + (4, 2), np.nan)
    folds[:, 0, 1] = psi
    cur = psi
    for n, step in enumerate((1, 2, 3, 0)):
        psi_in = cur + off[(step - 1) % 4]
        folds[:, step, 0] = psi_in
        x = np.tan(psi_in / 2)
        c = coef[step]
        a, b, d = c[0] * x * x + c[2], c[3] * x, c[1] * x * x + c[4]
        r = np.sqrt(np.where(b * b - 4 * a * d >= 0, b * b - 4 * a * d, np.nan))
        sgn = 1.0 if (bits >> n) & 1 else -1.0
        y = (-b + sgn * r) / (2 * a)
        cur = 2 * np.arctan(y)
        if step:
            folds[:, step, 1] = cur
    return cur, folds


def chain_configurations(V) -> np.ndarray:
    """Every real configuration of the 3 x 3 through V's sector angles and offsets.

    The real solutions of the four vertex relations (28) around the central
    face: for each of the 16 root choices of the chain, the zeros of the signed
    closure ``psi_end - psi_start`` over a grid of the top fold (``ENUM_SAMPLES``),
    refined by bisection to rounding.  Returns (K, 4, 2) local dihedrals (the
    ``folds`` of :func:`central_chain`), duplicates removed.  Zeros where a
    branch is tangent to the closure (a double root) can be missed.
    """
    from scipy.optimize import brentq
    coef, _, off = central_chain(V)
    grid = np.linspace(-np.pi + 1e-6, np.pi - 1e-6, ENUM_SAMPLES)
    found = []
    for bits in range(16):
        def gap(p):
            end, _ = _chain_end(coef, off, np.atleast_1d(p), bits)
            return np.angle(np.exp(1j * (end - p)))
        g = gap(grid)
        ok = np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.abs(g[:-1]) < 1) & (np.abs(g[1:]) < 1)
        for k in np.flatnonzero(ok & (np.sign(g[:-1]) != np.sign(g[1:]))):
            try:
                p = brentq(lambda t: float(gap(t)[0]), grid[k], grid[k + 1], xtol=1e-16, rtol=1e-15)
            except ValueError:     # the branch has no real root somewhere inside the bracket
                continue
            found.append(_chain_end(coef, off, np.array([p]), bits)[1][0])
    out = []
    for f in found:
        if all(np.max(np.abs(f - h)) > 1e-9 for h in out):
            out.append(f)
    return np.array(out).reshape(-1, 4, 2)


def realise_configuration(V, folds) -> np.ndarray:
    """Positions of the configuration with central local dihedrals ``folds`` (4, 2)
    of the 3 x 3 ``V`` (16, 3): the central face stays, each edge face turns about
    its central edge (the hinge rotation of :mod:`numeric.linkage`), each corner
    face follows its two edge-face neighbours (:func:`numeric.linkage.frame_motions`)."""
    from .linkage import frame_motions, rotation_matrices
    V = np.asarray(V, dtype=np.float64)
    W = V.copy()
    for k, (p, q) in enumerate(((5, 6), (6, 10), (10, 9), (9, 5))):
        target = folds[k, 1]
        delta = target - _local_fold(V, p, q)
        best = None
        for t in (delta, -delta):
            R = rotation_matrices(V[q] - V[p], t)
            U = W.copy()
            idx = list(_EDGE_FACE_VERTS[k])
            U[idx] = (V[idx] - V[p]) @ R.T + V[p]
            err = abs(np.angle(np.exp(1j * (_local_fold(U, p, q) - target))))
            if best is None or err < best[0]:
                best = (err, U[idx])
        W[list(_EDGE_FACE_VERTS[k])] = best[1]
    for free, c, a, b in _CORNERS:
        R, t = frame_motions(V[[c, a, b]], W[[c, a, b]])
        W[free] = R @ V[free] + t
    return W


def extend_configurations(seq: MeshSequence, n_configs: int) -> MeshSequence:
    """Add further real configurations of ``seq``'s mesh (:func:`chain_configurations`),
    nearest in central folds to the given ones, up to ``n_configs``; checked as
    every output (module docstring).  Raises :class:`MeshError` if the mesh has
    too few real configurations."""
    P = seq.positions
    have = np.array([central_chain(p)[1] for p in P])
    cand = [f for f in chain_configurations(P[0]) if np.min(np.max(np.abs(have - f), axis=(1, 2))) > 1e-6]
    need = n_configs - P.shape[0]
    if len(cand) < need:
        raise MeshError(f"extend_configurations: the mesh has {len(cand) + P.shape[0]} real configurations, "
                        f"{n_configs} asked")
    cand.sort(key=lambda f: float(np.min(np.max(np.abs(have - f), axis=(1, 2)))))
    new = np.array([realise_configuration(P[0], f) for f in cand[:need]])
    Q = np.concatenate([P, new])
    m = seq.meta
    extra = {k: m[k] for k in ("sectors", "residual", "closure") if k in m}
    extra["extended_from"] = P.shape[0]
    return _sequence(Q, m["planar"], m["seed"], m["spacings"], extra)


def sample_multiconfig(n_configs: int, *, planar: bool, seed: int, attempts: int = 8) -> MeshSequence:
    """A checked rigid 3 x 3 in ``n_configs`` (2..6) exactly isometric configurations.

    Up to 3 (4 for even seeds) configurations come from the Newton solve
    (:func:`planar_multiconfig` / :func:`skew_multiconfig`, close to each
    other); more are the mesh's further real configurations
    (:func:`extend_configurations`).  Seeds ``seed, seed + 100003, ...`` are
    tried until one passes every check; :class:`MeshError` after ``attempts``.
    """
    gen = planar_multiconfig if planar else skew_multiconfig
    N, _ = _configs(n_configs, seed, None)
    base = min(N, 4 if seed % 2 == 0 else 3)
    last = None
    for a in range(attempts):
        try:
            q = gen(base, seed=seed + 100003 * a)
            if N > base:
                q = extend_configurations(q, N)
        except (MeshError, np.linalg.LinAlgError) as exc:     # no mesh from this seed: next seed
            last = exc
            continue
        q.meta["attempts"] = a + 1
        return q
    raise MeshError(f"no {'planar' if planar else 'skew'} multiconfig mesh with {n_configs} configurations "
                    f"after {attempts} seeds: {last}")
