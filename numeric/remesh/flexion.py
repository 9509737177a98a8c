"""Step 3 of the remeshing pipeline (paper 4.1, 3.5.3): interpolation of M, M' plus
optimisation of all meshes, with closeness to the given surfaces.

``M_k = (1 - k/n) M + (k/n) M'`` for k = 0..n, then, every mesh free (3.5.3: "we
cannot keep the initial meshes fixed"), the energy

    sum_k E_iso(M_0, M_k) + sum_k E_geom(M_k) + sum_k E_flex,2(M_k)

of (21), with E_geom's closeness c_close (19) of M_0 to Phi and of M_n to Phi'
(closest points recomputed every iteration, numeric.residuals.CClose) and, for
planar faces, c_planar and c_norm (20) on every mesh.  The closeness terms keep the
sequence near the given surfaces and, because Phi and Phi' differ, exclude the
trivial solution (every mesh congruent to M_0) that plain interpolation slides to
(numeric.interpolation).  Weights: Table 1, row 12 (planar: pl = n1 = 1, cl = 0.01)
and row 13 (skew: pl = n1 = 0, cl = 0.01), all others 1.

Stages (as numeric.sequence.solve): (1) positions only (order 0), (2) start
derivatives of 3.1 (numeric.scenarios.initial_derivatives), (3) everything jointly,
``joint_iterations`` LM iterations (Table 1: 10).  The problem is built with
numeric.sequence.build.build_problem plus the two CClose blocks, solved by
numeric.lm; the exact polish and certificate follow in qmm.pipelines.remesh.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from ..energies import Weights
from ..errors import MeshError
from ..face_geometry import face_normals
from ..lm import LMOptions, levenberg_marquardt
from ..metrics import isometry_metrics
from ..problem import Problem, position_partition
from ..residuals import CClose
from ..scenarios import initial_derivatives, mesh_scale
from ..sequence.build import build_problem

__all__ = ["RemeshFlexOptions", "RemeshFlexion", "interpolate_close", "PLANAR_WEIGHTS", "SKEW_WEIGHTS"]

#: Stage (2)'s dense-SVD limit (numeric.scenarios.initial_derivatives): above 1000 columns (333
#: vertices) the shift-invert eigsh, 170x faster on a 24 x 24 grid (measured, DENSE_SVD_COLUMNS there).
DENSE_SVD_COLUMNS = 1000
#: Table 1, row 12 (Fig. 12, planar faces).
PLANAR_WEIGHTS = Weights(pl=1.0, n1=1.0, cl=0.01)
#: Table 1, row 13 (Fig. 13, skew faces).
SKEW_WEIGHTS = Weights(pl=0.0, n1=0.0, cl=0.01)


@dataclass(frozen=True)
class RemeshFlexOptions:
    """n_positions : N (>= 2); planar : c_planar / c_norm on; weights : the lambdas of (21)
    (None: PLANAR_WEIGHTS or SKEW_WEIGHTS); position_iterations, joint_iterations : LM caps
    of stages (1) and (3)."""

    n_positions: int = 20
    planar: bool = True
    weights: Optional[Weights] = None
    position_iterations: int = 100
    joint_iterations: int = 10

    def __post_init__(self):
        if int(self.n_positions) < 2:
            raise MeshError(f"--positions must be at least 2, got {self.n_positions}")

    @property
    def lambdas(self) -> Weights:
        if self.weights is not None:
            return self.weights
        return PLANAR_WEIGHTS if self.planar else SKEW_WEIGHTS


@dataclass(frozen=True)
class RemeshFlexion:
    """positions, velocities, accelerations : (N, nV, 3) input units; normals : (N, nF, 3)
    or None; e_max, e2 : Table 1's isometry of the result; iterations; seconds; stages :
    ((name, LMResult), ...)."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    normals: Optional[np.ndarray]
    e_max: float
    e2: float
    iterations: int
    seconds: float
    stages: tuple


def _problem(Ps, F, w, order, D1, D2, normals, refs):
    lay, prob = build_problem(Ps, F, reference=0, fixed=(), order=order, fixed_face=0, weights=w, handle_s=None,
                              D1=D1, D2=D2, normals=normals)
    N, nV = Ps.shape[:2]
    X = lay.index("X").reshape(N, nV, 3)
    close = [CClose(X[[k]], V, Fr, w.cl) for k, (V, Fr) in refs.items()]
    groups = [X] + ([lay.index("N").reshape(N, -1, 3)] if normals is not None else [])
    if order >= 1:
        groups += [lay.index("D1").reshape(N, nV, 3)] + ([lay.index("D2").reshape(N, nV, 3)] if order == 2 else [])
    return lay, Problem(lay, prob.blocks + close, partition=position_partition(groups, 0))


def interpolate_close(M0, M1, F, reference0, reference1, options: RemeshFlexOptions = RemeshFlexOptions(),
                      callback=None) -> RemeshFlexion:
    """The interpolation of the module docstring from ``M0``, ``M1`` (nV, 3) with faces ``F``,
    close to ``reference0 = (V, F)`` (Phi) and ``reference1`` (Phi')."""
    t0 = time.perf_counter()
    F = np.asarray(F, dtype=np.int64)
    N = int(options.n_positions)
    s = mesh_scale(M0, F)
    lam = np.linspace(0.0, 1.0, N)[:, None, None]
    Ps = ((1 - lam) * M0[None] + lam * M1[None]) / s
    refs = {0: (np.asarray(reference0[0]) / s, reference0[1]), N - 1: (np.asarray(reference1[0]) / s, reference1[1])}
    w = options.lambdas
    normals = face_normals(Ps, F) if options.planar else None
    lm = LMOptions(max_iterations=int(options.position_iterations), stall_iterations=10)
    stages, total = [], 0
    lay, prob = _problem(Ps, F, w, 0, None, None, normals, refs)
    res = levenberg_marquardt(prob, lm, callback=callback)
    stages.append(("positions", res))
    total += int(res.iterations)
    z = prob.full(res.x)
    Ps = z[lay.index("X")].reshape(Ps.shape)
    if normals is not None:
        normals = z[lay.index("N")].reshape(normals.shape)
    D1, D2 = initial_derivatives(Ps, F, 2, 0, w, dense_limit=DENSE_SVD_COLUMNS)
    lay, prob = _problem(Ps, F, w, 2, D1, D2, normals, refs)
    res = levenberg_marquardt(prob, replace(lm, max_iterations=int(options.joint_iterations)), callback=callback)
    stages.append(("joint", res))
    total += int(res.iterations)
    z = prob.full(res.x)
    Ps = z[lay.index("X")].reshape(Ps.shape)
    D1 = z[lay.index("D1")].reshape(Ps.shape)
    D2 = z[lay.index("D2")].reshape(Ps.shape)
    if normals is not None:
        normals = z[lay.index("N")].reshape(normals.shape)
    m = isometry_metrics(Ps, F)
    return RemeshFlexion(Ps * s, D1 * s, D2 * s, normals, float(m.emax), float(m.e2), total,
                         time.perf_counter() - t0, tuple(stages))
