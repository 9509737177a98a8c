"""Time-discrete flexions (3.5): extrapolation, handle-driven flexion, interpolation.

Each method sets up one least-squares problem for a whole sequence of meshes
``M_0, ..., M_n`` (the same connectivity) and solves it by LM (numeric.lm):

- :func:`extrapolate` (3.5.1): from a 2nd order flexible ``M_0`` with
  derivatives, ``M_i = M(t_i)``, ``v_i(t) = v_i + t \\dot v_i + t^2/2 \\ddot v_i``,
  then all ``M_i`` optimised to be isometric to ``M_0``
  (``sum_i E_iso(M_0, M_i) + sum_i E_flex,k(M_i)``); ``M_0`` is held fixed
  unless ``fix_base=False``.
- :func:`handle_flexion` (3.5.2): two vertices not in one face; the
  constraint ``||v_i - v_j||^2 = d_k^2`` for a sweep of distances, every mesh
  free, ``sum_k E_iso(M_0, M_k) + sum_k E_flex,k(M_k)``.
- :func:`interpolate` (3.5.3): linear interpolation between two positions,
  every mesh free including the two given ones,
  ``E_iso(M_0, M_1) + ... + E_iso(M_0, M_n)`` (plus ``E_flex,k`` of every
  mesh when its weights are non-zero, as in Table 1).

The derivatives of every mesh are variables of the same problem (Table 1 uses
``lambda_fl,1 = lambda_fl,2 = lambda_fix = 1``); ``order=0`` leaves them out.
Each method returns a :class:`FlexionResult`: the sequence (with velocities
and accelerations when computed), the LM record, Table 1's isometry metrics
and ``success``, which holds only if ``E_max <= tol`` *and* the positions are
not all congruent (a trivial flexion, 2.2.3, is not success).

Problems are solved in units of the mean edge length of ``M_0`` (see
numeric.scenarios) and returned in the input's units.

Every sequence problem carries its partition into positions
(:func:`position_partition`, ``M_0`` first): ``E_iso(M_0, M_k)`` couples only
``M_0`` with ``M_k``, so the LM normal equations are block-arrow; numeric.linsolve
solves them by dense blocks for 16 vertices and by the multifrontal sparse
Cholesky (numeric.multifrontal: nested dissection inside every position,
position 0's vertex positions as a dense hub, the c_fl,norm (17) rows as a
low-rank term) above: the same equations either way, to rounding.
``planar=True`` (handle flexion, and the coarse-to-fine pipeline of
numeric.refine) adds the face normals of (20) as variables of every mesh.

Every stage rejects LM steps that shrink a vertex pair of a face, or flatten
a corner, below :data:`ADMISSIBLE_FRACTION` of its start value
(numeric.admissible: a collapsed face or a flat corner makes a sequence
isometric and flexible trivially) and stops when F stalls
(:data:`FLEXION_OPTIONS`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from .energies import Weights, e_flex, e_geom, e_handle, e_iso
from .errors import MeshError
from .lm import LMOptions, LMResult, levenberg_marquardt
from .mesh import MeshSequence, QuadMesh
from .admissible import ADMISSIBLE_FRACTION, non_degenerate
from .metrics import IsometryMetrics, face_pair_list, isometry_metrics, planarity, rigid_deviation
from .problem import Problem, VariableLayout
from .scenarios import initial_derivatives, mesh_scale

__all__ = ["FlexionResult", "extrapolate", "handle_flexion", "interpolate", "sequence_goal",
           "default_handle", "handle_distances", "MIN_MOTION", "MIN_PAIR_LENGTH", "GOAL_MARGIN", "FLEX_GOAL",
           "FLEXION_OPTIONS"]

#: Smallest rigid deviation (rms over bbox diagonal, metrics.rigid_deviation)
#: of some position from M_0 for a sequence to count as a non-trivial flexion.
MIN_MOTION = 1e-4

#: Default LM options of the flexions: Algorithm 3.16's defaults with at most
#: 100 iterations per stage, and a stage stops when F fell by less than 0.1 %
#: over 10 iterations (measured: row 17b crawled 76 iterations along the
#: admissible bound, ADMISSIBLE_FRACTION, without progress).
FLEXION_OPTIONS = LMOptions(max_iterations=100, stall_iterations=10)

#: Shortest admissible distance of two vertices of a face, in mean edge lengths
#: of the input: a flexion whose meshes collapse a pair below it is degenerate
#: (collapsing a face makes a mesh "flexible" trivially) and not a success.
MIN_PAIR_LENGTH = 1e-3

#: LM stops a flexion once ``E_max <= GOAL_MARGIN * tol`` (and the flex goal
#: holds).  The margin is for certification: a flexion is only as flexible as
#: it is isometric, and its flexibility defect is E_max amplified 10-100x
#: (tests/test_end_to_end.py certifies the 3.5.3 flexion of a skew 3x3 at
#: 1e-4 rad; with the margin 0.99 it is certified rigid).  numeric.refine
#: stops at its target itself (REFINE_GOAL_MARGIN).
GOAL_MARGIN = 0.25

#: The admissible set's fraction: numeric.admissible.ADMISSIBLE_FRACTION.

#: Stage (1) of the staged strategy stops at ``E_max <= POSITIONS_GOAL * GOAL_MARGIN * tol``.
POSITIONS_GOAL = 1.0

#: Iteration cap of stage (2) (derivatives of fixed positions: an initialisation).
DERIVATIVE_ITERATIONS = 10

#: Iteration cap of stage (3) (joint) of the staged strategy (Table 1 reports 10
#: iterations for every row); stage (4) restores isometry.
JOINT_ITERATIONS = 10

#: Largest ``|c_fl,m|`` (15), in units of the squared mean edge length, at which
#: the joint stage may stop early.
FLEX_GOAL = 1e-6


def _stage_callback(callback, name: str):
    """The progress callback for LM stage ``name``: ``callback.stage(name)`` when
    the callback offers it (``qmm.progress.Progress`` does: its lines then name
    the stage), else ``callback`` itself (called as ``callback(k, n, note)``)."""
    if callback is not None and callable(getattr(callback, "stage", None)):
        return callback.stage(name)
    return callback


@dataclass(frozen=True)
class FlexionResult:
    """A time-discrete flexion and how well it was reached.

    sequence : MeshSequence, positions in input units (velocities and
        accelerations of every position when ``order >= 1`` / ``2``); None
        when the solver produced a degenerate mesh (then ``success`` is False).
    positions : (N, nV, 3) the positions reached, valid meshes or not.
    lm : the last LM run (the joint one); ``meta["stages"]`` lists all runs,
        ``meta["cost_histories"]`` their cost histories by stage name and
        ``meta["iterations"]`` their total iterations.
    metrics : E_2 / E_max of Table 1 of every position against ``reference``.
    reference : index of M_0 in ``sequence`` (the mesh the E_iso terms use).
    motion : (N,) rigid deviation of each position from M_0 (0 = congruent).
    success : ``metrics.emax <= tol``, ``motion.max() >= MIN_MOTION`` and no
        pair of vertices of a face shorter than ``MIN_PAIR_LENGTH`` mean edge
        lengths (no degenerate mesh).
    """

    method: str
    sequence: Optional[MeshSequence]
    positions: np.ndarray
    lm: LMResult
    metrics: IsometryMetrics
    reference: int
    motion: np.ndarray
    tol: float
    success: bool
    time: float
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def iterations(self) -> int:
        """LM iterations of all stages."""
        return int(self.meta.get("iterations", self.lm.iterations))

    @property
    def reason(self) -> str:
        """Why ``success`` is False ('' when it is True)."""
        if self.success:
            return ""
        why = []
        if not self.metrics.emax <= self.tol:
            why.append(f"E_max {self.metrics.emax:.2e} > tol {self.tol:.0e}")
        if "invalid" in self.meta:
            why.append(f"degenerate mesh: {self.meta['invalid']}")
        if not self.motion.max() >= MIN_MOTION:
            why.append(f"positions are congruent to M_0 (motion {self.motion.max():.1e} < {MIN_MOTION:.0e})")
        return "; ".join(why) + f" ({self.lm.termination.message})"

    def summary(self) -> str:
        """One line: method, positions, iterations, E_2, E_max, time, verdict."""
        verdict = "ok" if self.success else "FAILED: " + self.reason
        return (f"{self.method}: {self.positions.shape[0]} positions, {self.iterations} iterations, "
                f"E_2 {self.metrics.e2:.2e}, E_max {self.metrics.emax:.2e}, {self.time:.2f} s, {verdict}")


def _check_common(N_positions, order, tol):
    if order not in (0, 1, 2):
        raise MeshError(f"order must be 0, 1 or 2, got {order}")
    if not (np.isfinite(tol) and tol > 0):
        raise MeshError(f"tol must be a positive number, got {tol}")


def _build(Ps, F, *, reference, fixed, order, fixed_face, weights, handle_s, D1, D2,
           fix_positions=False, normals=None):
    """Layout and blocks of one sequence problem (scaled units).

    ``normals`` (N, nF, 3): face-normal variables of every mesh, adding
    ``E_geom``'s c_planar and c_norm (20) with weights ``lambda_pl``,
    ``lambda_n,1`` (faces kept planar, Table 1 row 16d)."""
    N, nV = Ps.shape[0], Ps.shape[1]
    lay = VariableLayout()
    X = lay.add("X", Ps.reshape(-1, 3)).reshape(N, nV, 3)
    if fix_positions:
        lay.fix("X")
    else:
        for k in fixed:
            lay.fix("X", rows=np.arange(k * nV, (k + 1) * nV))
    blocks = []
    if not fix_positions:
        others = np.array([k for k in range(N) if k != reference], dtype=np.int64)
        blocks += e_iso(F, X[others], np.repeat(X[reference:reference + 1], others.size, axis=0),
                        weights)
        if handle_s is not None:
            blocks += e_handle(handle_s[0], handle_s[1], X, handle_s[2], weights)
    groups = [X]
    if normals is not None and not fix_positions:
        Nn = lay.add("N", np.asarray(normals, dtype=np.float64).reshape(-1, 3)).reshape(N, -1, 3)
        blocks += e_geom(F, X, weights, N=Nn)
        groups.append(Nn)
    if order >= 1:
        I1 = lay.add("D1", D1.reshape(-1, 3)).reshape(N, nV, 3)
        I2 = lay.add("D2", D2.reshape(-1, 3)).reshape(N, nV, 3) if order == 2 else None
        blocks += e_flex(F, X, I1, I2, order, fixed_face, weights)
        groups += [I1] + ([I2] if order == 2 else [])
    return lay, Problem(lay, blocks, partition=position_partition(groups, reference))


def face_normals(P, F) -> np.ndarray:
    """Unit face normals ``(v2 - v0) x (v3 - v1)`` normalised: (..., nF, 3) for
    positions (..., nV, 3) -- the start of the normal variables of (20)."""
    Q = np.asarray(P, dtype=np.float64)[..., np.asarray(F), :]
    n = np.cross(Q[..., 2, :] - Q[..., 0, :], Q[..., 3, :] - Q[..., 1, :])
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)


def position_partition(groups, reference: int):
    """The variables of each position (index arrays (N, nV, 3) of X, D1, D2
    stacked per position), position ``reference`` first: the block-arrow
    partition of a sequence problem (numeric.linsolve.BlockArrow)."""
    N = groups[0].shape[0]
    order = [reference] + [k for k in range(N) if k != reference]
    return [np.concatenate([g[k].ravel() for g in groups]) for k in order]


def _solve_sequence(P, F, grid_shape, *, reference: int, fixed: Sequence[int], order: int,
                    fixed_face: int, weights: Weights, options: LMOptions,
                    handle: Optional[Tuple[int, int, np.ndarray]], derivatives=None,
                    callback=None, method: str, tol: float, meta: dict,
                    strategy: str = "staged", goal_margin: float = GOAL_MARGIN,
                    flex_goal: float = FLEX_GOAL, planar: bool = False,
                    joint_iterations: int = JOINT_ITERATIONS,
                    normalise_derivatives: bool = False,
                    admissible_fraction: float = ADMISSIBLE_FRACTION) -> FlexionResult:
    """Optimise positions ``P`` (N, nV, 3) (input units) jointly; see module docstring.

    ``strategy="joint"`` minimises the whole energy from the start.
    ``strategy="staged"`` (default) first initialises, then minimises the
    same whole energy: (1) the positions alone (E_iso and the handle, no
    derivatives), (2) the derivatives of every position with the positions of
    (1) held fixed (E_flex,k), (3) everything jointly from there (at most
    ``JOINT_ITERATIONS``), and (4), only if (3) left ``E_max`` above its goal,
    the positions alone again from the result of (3), derivatives kept.  (1)
    and (2) give (3) a start near the solution set (the coupling of positions
    and derivatives in (15) makes the joint problem hard from afar); (4)
    restores isometry where the weighted sum of (3) settled for a compromise
    between E_iso and E_flex,k (the returned derivatives then fulfil (15)
    only to ``meta["max_fl"]``, which is measured at the returned positions).
    If (1) reached its goal but (3)-(4) end above it, the positions of (1)
    are returned with the derivatives of (2) (``meta["fallback"]``): an
    isometric sequence found is never lost.

    ``derivatives`` (velocities, accelerations in input units), when given,
    start the derivatives instead of numeric.scenarios.initial_derivatives
    (the coarse-to-fine pipeline passes the subdivided ones, rescaled to
    fulfil (17) when ``normalise_derivatives``).  ``admissible_fraction``:
    see :data:`ADMISSIBLE_FRACTION` (0 switches the test off).  ``planar``
    adds the face normals of (20) as variables of every stage that moves the
    positions (E_geom with ``lambda_pl``, ``lambda_n,1``); ``meta["planarity"]``
    is then the largest face planarity (Table 2) of the result.

    Goals: near solutions these problems converge linearly (the solution sets
    are singular: flexible meshes are special), so LM also stops as soon as
    the sequence is good enough (E_max and, with a handle, the relative error of
    the handle distances, below the goal).  Stage (1) stops when
    ``E_max <= POSITIONS_GOAL * goal_margin * tol``, stage (2) after at most
    ``DERIVATIVE_ITERATIONS`` iterations (it only initialises); the last stage when
    ``E_max <= goal_margin * tol`` and every ``|c_fl,m|`` (15) is at most
    ``flex_goal`` (units: mean edge length 1).  Otherwise the stopping tests
    of Algorithm 3.16 or ``options.max_iterations`` end each stage.
    """
    if strategy not in ("staged", "joint"):
        raise MeshError(f"strategy must be 'staged' or 'joint', got {strategy!r}")
    t0 = time.perf_counter()
    P = np.asarray(P, dtype=np.float64)
    N, nV = P.shape[0], P.shape[1]
    s = mesh_scale(P[reference], F)
    Ps = P / s
    handle_s = None if handle is None else (handle[0], handle[1], np.asarray(handle[2]) / s)
    common = dict(reference=reference, fixed=fixed, fixed_face=fixed_face, weights=weights,
                  handle_s=handle_s)
    target = goal_margin * tol

    def goal_for(lay, prob, emax_goal, with_flex):
        return sequence_goal(lay, prob, F, (N, nV), reference, emax_goal, with_flex, flex_goal, handle_s)

    inside = non_degenerate(F, Ps, admissible_fraction) if admissible_fraction else None

    def admissible_for(lay, prob):
        """The start's admissible set (numeric.admissible.non_degenerate: no
        face pair shorter, no corner flatter than ``admissible_fraction`` of
        its start value) on the positions of ``x``."""
        if inside is None:
            return None
        Xi = lay.index("X")
        return lambda x: inside(prob.full(x)[Xi].reshape(N, nV, 3))

    stages = []
    nrm = {"N": face_normals(Ps, F)} if planar else None
    isometric = None

    def build(Q, order_, d1_, d2_, **kw):
        return _build(Q, F, order=order_, D1=d1_, D2=d2_,
                      normals=None if nrm is None else nrm["N"], **common, **kw)

    def keep_normals(lay_, z):
        if nrm is not None:
            nrm["N"] = lay_.values(z, "N").reshape(N, -1, 3)

    if strategy == "staged" and order >= 1:
        lay, prob = build(Ps, 0, None, None)
        res = levenberg_marquardt(prob, options, callback=_stage_callback(callback, "positions"),
                                  goal=goal_for(lay, prob, target * POSITIONS_GOAL, False),
                                  admissible=admissible_for(lay, prob))
        stages.append(("positions", res))
        Ps = lay.values(res.z, "X").reshape(N, nV, 3)
        keep_normals(lay, res.z)
        if goal_for(lay, prob, target, False)(res.x):     # kept in case (3)-(4) lose it
            isometric = {"X": Ps.copy(), "N": None if nrm is None else nrm["N"].copy()}
    if order >= 1:
        if derivatives is None:
            d1, d2 = initial_derivatives(Ps, F, order, fixed_face, weights)
        else:
            d1 = np.asarray(derivatives[0], dtype=np.float64) / s
            d2 = np.asarray(derivatives[1], dtype=np.float64) / s
            if normalise_derivatives:
                d1, d2 = normalised_derivatives(d1, d2)
        if strategy == "staged" and order == 2:
            lay, prob = build(Ps, order, d1, d2, fix_positions=True)
            res = levenberg_marquardt(prob, replace(options, max_iterations=min(
                options.max_iterations, DERIVATIVE_ITERATIONS)), callback=_stage_callback(callback, "derivatives"))
            stages.append(("derivatives", res))
            d1 = lay.values(res.z, "D1").reshape(N, nV, 3)
            d2 = lay.values(res.z, "D2").reshape(N, nV, 3)
        if isometric is not None:
            isometric["D"] = (d1.copy(), None if d2 is None else d2.copy())
    else:
        d1 = d2 = None
    lay, prob = build(Ps, order, d1, d2)
    joint_opts = options if strategy == "joint" else replace(
        options, max_iterations=min(options.max_iterations, joint_iterations))
    res = levenberg_marquardt(prob, joint_opts, callback=_stage_callback(callback, "joint"),
                              goal=goal_for(lay, prob, target, order >= 1),
                              admissible=admissible_for(lay, prob))
    stages.append(("joint", res))
    Ps = lay.values(res.z, "X").reshape(N, nV, 3)
    keep_normals(lay, res.z)
    if order >= 1:
        d1 = lay.values(res.z, "D1").reshape(N, nV, 3)
        d2 = lay.values(res.z, "D2").reshape(N, nV, 3) if order == 2 else d1
    final = res
    if strategy == "staged" and order >= 1 and not goal_for(lay, prob, target, False)(res.x):
        lay0, prob0 = build(Ps, 0, None, None)
        final = levenberg_marquardt(prob0, options, callback=_stage_callback(callback, "isometry"),
                                    goal=goal_for(lay0, prob0, target, False),
                                    admissible=admissible_for(lay0, prob0))
        stages.append(("isometry", final))
        Ps = lay0.values(final.z, "X").reshape(N, nV, 3)
        keep_normals(lay0, final.z)
        if isometric is not None and not goal_for(lay0, prob0, target, False)(final.x):
            # (3)-(4) lost the isometric sequence of (1): return that one, with
            # the derivatives of (2) computed for exactly those positions
            Ps = isometric["X"]
            d1, d2 = isometric["D"]
            d2 = d1 if order < 2 else d2
            if nrm is not None:
                nrm["N"] = isometric["N"]
            meta = dict(meta, fallback="the joint and isometry stages did not reach E_max <= "
                        f"{target:.1e} ({final.termination.message}); returned the positions of "
                        "stage (1) with the derivatives of stage (2)")
    Pout = Ps * s
    vel = d1 * s if order >= 1 else None
    acc = d2 * s if order == 2 else None
    if order >= 1:      # (15) at the returned positions and derivatives
        _, probf = _build(Ps, F, order=order, D1=d1, D2=d2, fix_positions=True, **common)
        mc = probf.max_abs_constraint(probf.x0)
    else:
        mc = {}
    metrics = isometry_metrics(Pout, F, reference=reference)
    motion = rigid_deviation(Pout, reference=reference)
    meta = dict(meta, scale=s, stages=[(name, r.short_report()) for name, r in stages],
                cost_histories={name: r.cost_history for name, r in stages},
                iterations=sum(r.iterations for _, r in stages),
                max_fl=tuple(mc[k] for k in ("c_fl,1", "c_fl,2") if k in mc),
                base_change=float(np.abs(Pout[reference] - P[reference]).max()
                                  / np.linalg.norm(P[reference].max(0) - P[reference].min(0))))
    if planar:
        meta["planarity"] = max(planarity(Pout[k], F)[1] for k in range(N))
    if handle is not None:
        i, j, dist = handle
        got = np.linalg.norm(Pout[:, i] - Pout[:, j], axis=1)
        meta["handle_error"] = float(np.max(np.abs(got - dist) / dist))
    try:
        seq = MeshSequence(Pout, F, grid_shape, velocities=vel, accelerations=acc,
                           meta={"method": method, "reference": reference})
    except MeshError as exc:   # the solver produced a degenerate position: a failure, not bad input
        seq = None
        meta["invalid"] = str(exc)
    pairs = face_pair_list(F)
    shortest = float(np.linalg.norm(Pout[:, pairs[:, 0]] - Pout[:, pairs[:, 1]], axis=2).min())
    meta["shortest_pair"] = shortest / s
    degenerate = shortest < MIN_PAIR_LENGTH * s
    if degenerate and seq is not None:
        meta["invalid"] = (f"a vertex pair of a face shrank to {shortest / s:.1e} mean edge "
                           f"lengths (< {MIN_PAIR_LENGTH:.0e}): a degenerate mesh")
    ok = bool(seq is not None and not degenerate and final.termination.name != "NON_FINITE"
              and metrics.emax <= tol and motion.max() >= MIN_MOTION)
    return FlexionResult(method, seq, Pout, final, metrics, reference, motion, tol, ok,
                         time.perf_counter() - t0, meta)


def normalised_derivatives(d1: np.ndarray, d2: np.ndarray):
    """Derivatives ``(l d1, l^2 d2)`` of every position (N, nV, 3), scaled units,
    with ``l`` per position such that c_fl,norm (17) holds: the mean of
    ``|l d1_i|^2`` is 1.  (15) is homogeneous under this scaling
    (``c_fl,1 -> l c_fl,1``, ``c_fl,2 -> l^2 c_fl,2``), so a flexion stays a
    flexion; positions whose velocities vanish are left as they are."""
    m = np.mean(np.sum(d1 * d1, axis=2), axis=1)                 # (N,)
    lam = np.where(m > 0, 1.0 / np.sqrt(np.where(m > 0, m, 1.0)), 1.0)
    return d1 * lam[:, None, None], d2 * (lam * lam)[:, None, None]


def sequence_goal(lay, prob, F, shape, reference: int, emax_goal: float, with_flex: bool,
                  flex_goal: float = FLEX_GOAL, handle_s=None):
    """The LM goal of a sequence problem: ``x -> True`` when E_max (Table 1) of
    the positions ``X`` (``shape = (N, nV)``) against position ``reference``
    is at most ``emax_goal``, the handle distances (3.5.2, scaled
    ``handle_s``) are met to the same relative error, and, with
    ``with_flex``, every ``|c_fl,m|`` (15) is at most ``flex_goal``."""
    pairs = face_pair_list(F)
    Xi = lay.index("X")
    N, nV = shape

    def goal(x):
        X = prob.full(x)[Xi].reshape(N, nV, 3)
        L = np.linalg.norm(X[:, pairs[:, 0]] - X[:, pairs[:, 1]], axis=2)
        emax = float(np.max(np.abs(L - L[reference]) / L[reference]))
        if emax > emax_goal:
            return False
        if handle_s is not None:
            d = np.linalg.norm(X[:, handle_s[0]] - X[:, handle_s[1]], axis=1)
            if np.max(np.abs(d - handle_s[2]) / handle_s[2]) > emax_goal:
                return False
        if not with_flex:
            return True
        mc = prob.max_abs_constraint(x)
        return all(v <= flex_goal for k, v in mc.items() if k.startswith("c_fl,") and k != "c_fl,norm")
    return goal


def _sequence_input(mesh):
    if isinstance(mesh, MeshSequence):
        return mesh
    if isinstance(mesh, QuadMesh):
        return MeshSequence(mesh.V[None], mesh.F, mesh.grid_shape)
    raise MeshError(f"expected a QuadMesh or MeshSequence, got {type(mesh).__name__}")


def extrapolate(mesh, times, velocities=None, accelerations=None, *, order: int = 2,
                fix_base: bool = True, fixed_face: int = 0, weights: Weights = Weights(),
                options: LMOptions = FLEXION_OPTIONS, tol: float = 1e-6, strategy: str = "staged",
                callback: Optional[Callable] = None) -> FlexionResult:
    """Extrapolation from a 2nd order flexible mesh (3.5.1).

    Parameters
    ----------
    mesh : QuadMesh (or MeshSequence: its position 0 and its derivatives).
    times : (n,) float, the instants ``t_1, ..., t_n`` (non-zero); the result
        has ``n + 1`` positions ``M_0, M(t_1), ..., M(t_n)``, M_0 first.
    velocities, accelerations : (nV, 3) the derivatives of ``M_0`` (default:
        those stored in a MeshSequence; they are required).
    fix_base : hold ``M_0`` fixed (3.5.1: "all M_i are isometric to M_0");
        with ``False`` it is optimised too.
    """
    seq = _sequence_input(mesh)
    _check_common(None, order, tol)
    V, F = seq.positions[0], seq.faces
    if velocities is None:
        velocities = None if seq.velocities is None else seq.velocities[0]
    if accelerations is None:
        accelerations = None if seq.accelerations is None else seq.accelerations[0]
    if velocities is None:
        raise MeshError("extrapolate needs the velocities of M_0 (compute them with "
                        "scenarios.flexion_derivatives)")
    D1 = np.asarray(velocities, dtype=np.float64)
    D2 = np.zeros_like(D1) if accelerations is None else np.asarray(accelerations, dtype=np.float64)
    for name, D in (("velocities", D1), ("accelerations", D2)):
        if D.shape != V.shape or not np.all(np.isfinite(D)):
            raise MeshError(f"{name} must be a finite array of shape {V.shape}, got {D.shape}")
    t = np.asarray(times, dtype=np.float64).ravel()
    if t.size < 1 or not np.all(np.isfinite(t)) or np.any(t == 0):
        raise MeshError("times must be at least one finite, non-zero instant")
    P = np.concatenate([V[None], V + t[:, None, None] * D1 + 0.5 * t[:, None, None] ** 2 * D2])
    return _solve_sequence(P, F, seq.grid_shape, reference=0, fixed=[0] if fix_base else [],
                           order=order, fixed_face=fixed_face, weights=weights, options=options,
                           handle=None, callback=callback, method="extrapolate", tol=tol,
                           strategy=strategy,
                           meta={"times": np.concatenate([[0.0], t])})


def default_handle(F, V) -> Tuple[int, int]:
    """Two far-apart vertices sharing no face: the pair of largest distance in
    ``V`` (nV, 3) among vertex pairs not in a common face."""
    F = np.asarray(F)
    nV = V.shape[0]
    share = np.zeros((nV, nV), dtype=bool)
    for a in range(4):
        for b in range(4):
            share[F[:, a], F[:, b]] = True
    D = np.linalg.norm(V[:, None] - V[None], axis=2)
    D[share] = -1.0
    i, j = np.unravel_index(np.argmax(D), D.shape)
    if D[i, j] < 0:
        raise MeshError("every vertex pair shares a face: no handle pair exists")
    return (int(min(i, j)), int(max(i, j)))


def _check_handle(F, nV, i, j):
    for v in (i, j):
        if not 0 <= v < nV:
            raise MeshError(f"handle vertex {v} outside 0..{nV - 1}")
    if i == j:
        raise MeshError(f"handle vertices must differ, got ({i}, {j})")
    F = np.asarray(F)
    both = np.flatnonzero((F == i).any(axis=1) & (F == j).any(axis=1))
    if both.size:
        raise MeshError(f"handle vertices ({i}, {j}) lie in one face ({int(both[0])}): "
                        "their distance is fixed by that face (3.5.2)")


def handle_distances(d0: float, n_positions: int, rel_range: float) -> Tuple[np.ndarray, int]:
    """Sweep of handle distances around ``d0``: ``n_positions`` values from
    ``d0 (1 - rel_range)`` to ``d0 (1 + rel_range)``, one of them ``d0``
    itself (the given mesh).  Returns ``(distances ascending, index of d0)``."""
    if n_positions < 2:
        raise MeshError(f"handle-driven flexion needs at least 2 positions, got {n_positions}")
    if not (np.isfinite(rel_range) and 0 < rel_range < 1):
        raise MeshError(f"handle range must be in (0, 1), got {rel_range}")
    below = (n_positions - 1) // 2
    above = n_positions - 1 - below
    lo = d0 * (1 - rel_range * np.arange(below, 0, -1) / max(below, 1))
    hi = d0 * (1 + rel_range * np.arange(1, above + 1) / above)
    return np.concatenate([lo, [d0], hi]), below


def handle_flexion(mesh, handle: Optional[Tuple[int, int]] = None, n_positions: int = 20,
                   rel_range: float = 0.05, distances=None, *, order: int = 2,
                   fixed_face: int = 0, weights: Weights = Weights(),
                   options: LMOptions = FLEXION_OPTIONS, tol: float = 1e-6, init: str = "copies",
                   fix_base: bool = False, strategy: str = "staged", planar: bool = False,
                   callback: Optional[Callable] = None) -> FlexionResult:
    """Handle-driven flexion (3.5.2).

    Parameters
    ----------
    mesh : QuadMesh (or the first position of a MeshSequence): M_0.
    handle : (i, j) vertices not in one face (default :func:`default_handle`).
    n_positions, rel_range : the sweep of :func:`handle_distances` (M_0 among
        them at its own distance), unless ``distances`` (N,) gives the targets
        explicitly (then M_0 is added in front with its own distance).
    init : ``"copies"`` (default): every ``M_k = M_0`` (LM's first step moves
        them along infinitesimal flexions); ``"derivatives"``:
        ``M_k = M_0 + t_k \\dot v + t_k^2/2 \\ddot v`` with the derivatives of
        :func:`numeric.scenarios.initial_derivatives` and ``t_k`` solving the
        handle constraint to 2nd order (poor where the first-order flexion
        barely changes the handle distance, or is not unique).
    fix_base : hold M_0 at the given position (default False: every mesh is
        free, as in 3.5.2, so a mesh that is not flexible may be moved to a
        nearby flexible one -- ``meta["base_change"]`` says how far).  With
        ``True`` the given mesh itself must flex: the test of a rigid control.
    strategy : ``"staged"`` or ``"joint"``, see ``_solve_sequence``.
    planar : keep faces planar (face normals of (20) as variables; set
        ``weights.pl``, ``weights.n1``, e.g. ``Weights.planar_close().but(cl=0)``).

    The result orders positions by handle distance; ``result.reference`` is
    the index of M_0.  All meshes are free; the handle constraint holds for
    every one (M_0's target is its own distance).
    """
    seq = _sequence_input(mesh)
    _check_common(n_positions, order, tol)
    V, F = seq.positions[0], seq.faces
    nV = V.shape[0]
    i, j = default_handle(F, V) if handle is None else (int(handle[0]), int(handle[1]))
    _check_handle(F, nV, i, j)
    d0 = float(np.linalg.norm(V[i] - V[j]))
    if distances is None:
        dist, ref = handle_distances(d0, n_positions, rel_range)
    else:
        dd = np.asarray(distances, dtype=np.float64).ravel()
        if dd.size < 1 or not np.all(np.isfinite(dd)) or np.any(dd <= 0):
            raise MeshError("handle distances must be positive finite numbers")
        dist, ref = np.concatenate([[d0], dd]), 0
    N = dist.size
    if init == "copies":
        P = np.repeat(V[None], N, axis=0)
    elif init == "derivatives":
        s = mesh_scale(V, F)
        D1, D2 = initial_derivatives(V / s, F, 2, fixed_face, weights)
        D1, D2 = D1 * s, D2 * s
        e, de, dde = V[i] - V[j], D1[i] - D1[j], D2[i] - D2[j]
        a, b = de @ de + e @ dde, 2.0 * (e @ de)
        t = np.array([_small_root(a, b, d0 * d0 - d * d) for d in dist])
        P = V[None] + t[:, None, None] * D1 + 0.5 * t[:, None, None] ** 2 * D2
        P[ref] = V
    else:
        raise MeshError(f"init must be 'derivatives' or 'copies', got {init!r}")
    return _solve_sequence(P, F, seq.grid_shape, reference=ref, fixed=[ref] if fix_base else [],
                           order=order,
                           fixed_face=fixed_face, weights=weights, options=options,
                           handle=(i, j, dist), callback=callback, method="handle", tol=tol,
                           strategy=strategy, planar=planar,
                           meta={"handle": (i, j), "distances": dist})


def _small_root(a: float, b: float, c: float) -> float:
    """Root of ``a t^2 + b t + c`` of least modulus (linear root if none is real)."""
    if c == 0:
        return 0.0
    if abs(a) > 1e-14 * max(abs(b), 1e-300):
        disc = b * b - 4 * a * c
        if disc >= 0:
            r = np.roots([a, b, c]).real
            return float(r[np.argmin(np.abs(r))])
    return float(-c / b) if b != 0 else 0.0


def interpolate(first, last=None, n_positions: int = 20, *, order: int = 2, fixed_face: int = 0,
                weights: Weights = Weights(), options: LMOptions = FLEXION_OPTIONS, tol: float = 1e-6,
                strategy: str = "staged", callback: Optional[Callable] = None) -> FlexionResult:
    """Interpolation between two positions (3.5.3), all meshes free.

    Parameters
    ----------
    first, last : QuadMesh each, or ``first`` a MeshSequence whose first and
        last positions are used (``last`` omitted).
    n_positions : N >= 2; ``M_k = (1 - k/(N-1)) M + k/(N-1) M'`` initially,
        then ``E_iso(M_0, M_1) + ... + E_iso(M_0, M_{N-1})`` (+ ``E_flex,k`` of
        every mesh) minimised over all of them, the given two included.
    """
    if last is None:
        seq = _sequence_input(first)
        if seq.n_positions < 2:
            raise MeshError("interpolate needs two positions (the first and last of the input); got 1")
        A, B, F, gs = seq.positions[0], seq.positions[-1], seq.faces, seq.grid_shape
    else:
        sa, sb = _sequence_input(first), _sequence_input(last)
        if not np.array_equal(sa.faces, sb.faces):
            raise MeshError("interpolate: the two positions have different faces")
        A, B, F, gs = sa.positions[0], sb.positions[0], sa.faces, sa.grid_shape
    if int(n_positions) < 2:
        raise MeshError(f"interpolation needs N >= 2 positions, got {n_positions}")
    _check_common(n_positions, order, tol)
    lam = np.linspace(0.0, 1.0, int(n_positions))[:, None, None]
    P = (1 - lam) * A[None] + lam * B[None]
    return _solve_sequence(P, F, gs, reference=0, fixed=[], order=order, fixed_face=fixed_face,
                           weights=weights, options=options, handle=None, callback=callback,
                           method="interpolate", tol=tol, meta={}, strategy=strategy)
