"""Partial-class constraints as energies of the LM (paper 4.3.3, Figs. 19 and 23).

4.3.3: design a mesh that "fulfills some, but not all of the constraints that
define a flexible mesh class", then restore flexibility by optimising a
sequence of positions (3.5.2).  This module is the first half: residual blocks
of :mod:`numeric.residuals`' kind (analytic sparse Jacobians, batched) for the
partial-class constraints, and :func:`constrain_mesh`, an LM solve
(:func:`numeric.lm.levenberg_marquardt`) that moves a grid mesh as little as
it can until they hold:

- ``planar``: planar faces, c_planar and c_norm of (20) with the face normals
  as variables (:class:`numeric.residuals.CPlanar`, ``CNorm``);
- ``vertical="rows"`` or ``"cols"``: every polyline of one family lies in a
  vertical plane (:class:`CVerticalPolylines`; with planar faces "about half
  of the conditions needed for a T-net", Fig. 19);
- ``close``: closeness to a reference surface, c_close of (19)
  (:class:`numeric.residuals.CClose`; Fig. 23);
- always a point-to-point anchor to the start (:class:`numeric.residuals.CAnchor`)
  with a small weight, in two rounds (the second anchored to the first's
  result with a far smaller weight), so the result is a near-projection of
  the input onto the constraints rather than a drift.

:func:`tnet_conditions` checks the conditions of a T-net (planar faces, every
face a trapezoid with the edges of one family parallel; Sauer 1970, Graf and
Sauer) on a mesh and names those that fail (Fig. 19: "a flexible quad mesh
which is not a T-net").
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import MeshError
from ..face_geometry import face_normals
from ..lm import LMOptions, levenberg_marquardt
from ..problem import Problem, VariableLayout
from ..residuals import CAnchor, CClose, CNorm, CPlanar, ResidualBlock

__all__ = ["grid_sector_angles", "CVerticalPolylines", "PartialConstraints", "PartialResult", "constrain_mesh", "grid_polylines",
           "tnet_conditions", "TNetReport", "TNET_TOL"]

#: A T-net condition holds when its measure (radians, or planarity over the mean diagonal) is below this.
TNET_TOL = 1e-6
ANCHOR_WEIGHTS = (1e-3, 1e-8)      # the two rounds of constrain_mesh
CONSTRAINT_GOAL = 1e-12            # LM stops when every partial constraint is below this


def grid_polylines(grid_shape, family: str) -> np.ndarray:
    """Vertex indices (k, n) of the row (``"rows"``: constant i) or column (``"cols"``) polylines."""
    rows, cols = (int(v) for v in grid_shape)
    idx = np.arange(rows * cols).reshape(rows, cols)
    if family == "rows":
        return idx
    if family == "cols":
        return idx.T.copy()
    raise MeshError(f"polyline family must be 'rows' or 'cols', got {family!r}")


class CVerticalPolylines(ResidualBlock):
    """Every polyline of one family in a vertical plane: for consecutive vertices
    ``p0, p1, p2`` the z-component of ``(p1 - p0) x (p2 - p0)`` (the horizontal
    projections are collinear).  Parameters: ``lines`` (k, n) vertex indices,
    ``X`` (nV, 3) index array."""

    name = "c_vertical"

    def __init__(self, lines, X, weight: float = 1.0):
        self.weight = float(weight)
        L = np.asarray(lines, dtype=np.int64)
        if L.shape[1] < 3:
            raise MeshError("vertical polylines need at least 3 vertices per polyline")
        X = np.asarray(X, dtype=np.int64)
        t = np.stack([L[:, :-2], L[:, 1:-1], L[:, 2:]], axis=-1).reshape(-1, 3)
        self.I = X[t]                                  # (m, 3 vertices, 3 coordinates)
        self._pattern(self.I.reshape(-1, 9))

    def evaluate(self, z, jacobian=False):
        P = z[self.I]
        a, b = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
        c = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        if not jacobian:
            return c, None
        zero = np.zeros_like(c)
        d1 = np.stack([b[:, 1], -b[:, 0], zero], axis=1)
        d2 = np.stack([-a[:, 1], a[:, 0], zero], axis=1)
        return c, np.concatenate([-(d1 + d2), d1, d2], axis=1).ravel()


@dataclass(frozen=True)
class PartialConstraints:
    """Which partial-class constraints (module docstring); ``reference``: (V, F) of the
    reference surface of ``close`` (None: the input mesh itself); ``close_weight``: its lambda
    (Table 1's lambda_cl = 0.01)."""

    planar: bool = False
    vertical: Optional[str] = None
    close: bool = False
    reference: Optional[tuple] = None
    close_weight: float = 0.01

    def names(self) -> tuple:
        out = (["planar"] if self.planar else []) + ([f"vertical-{self.vertical}"] if self.vertical else [])
        return tuple(out + (["close"] if self.close else []))


@dataclass(frozen=True)
class PartialResult:
    """The constrained mesh ``V`` (nV, 3), the largest |c| of every block, the distance moved
    (largest vertex displacement over the bbox diagonal) and the LM records of both rounds."""

    V: np.ndarray
    max_constraints: dict
    moved: float
    lm: tuple


def _blocks(lay, F, grid_shape, c: PartialConstraints, V, anchor_to, anchor_w):
    X = lay.add("X", V)
    blocks = [CAnchor(X, anchor_to, weight=anchor_w)]
    if c.planar:
        N = lay.add("N", face_normals(V, F))
        blocks += [CPlanar(F, X, N), CNorm(N)]
    if c.vertical:
        blocks.append(CVerticalPolylines(grid_polylines(grid_shape, c.vertical), X))
    if c.close:
        rv, rf = c.reference if c.reference is not None else (V, F)
        blocks.append(CClose(X, rv, rf, weight=c.close_weight))
    return X, blocks


def constrain_mesh(V, F, grid_shape, constraints: PartialConstraints,
                   options: LMOptions = LMOptions(max_iterations=200)) -> PartialResult:
    """Move the grid mesh (V, F) onto the partial-class constraints by LM (module docstring)."""
    V = np.asarray(V, dtype=np.float64)
    if grid_shape is None:
        raise MeshError("partial-class constraints need a regular grid mesh (grid_shape)")
    if constraints.vertical and min(grid_shape) < 3:
        raise MeshError("vertical polylines need a grid with at least 3 vertices per polyline")
    if not (constraints.planar or constraints.vertical or constraints.close):
        raise MeshError("no constraint chosen (planar, vertical-rows / vertical-cols, close)")
    cur, records, maxc = V, [], {}
    for w in ANCHOR_WEIGHTS:
        lay = VariableLayout()
        X, blocks = _blocks(lay, F, grid_shape, constraints, cur, cur.copy(), w)
        prob = Problem(lay, blocks)
        names = [b.name for b in blocks if b.name not in ("c_anchor", "c_close")]

        def goal(x, prob=prob, names=names):
            m = prob.max_abs_constraint(x)
            return all(m[n] < CONSTRAINT_GOAL for n in names)
        res = levenberg_marquardt(prob, options, goal=goal)
        records.append(res)
        cur = prob.values(res.x, "X")
        maxc = {k: v for k, v in prob.max_abs_constraint(res.x).items() if k != "c_anchor"}
    diag = float(np.linalg.norm(V.max(0) - V.min(0))) or 1.0
    return PartialResult(cur, maxc, float(np.max(np.linalg.norm(cur - V, axis=1)) / diag), tuple(records))


@dataclass(frozen=True)
class TNetReport:
    """Measures of the T-net conditions (module docstring): ``planarity`` (largest distance
    between the face diagonals over their mean length), ``row_parallel`` / ``col_parallel``
    (largest angle, radians, between the two row / column edges of a face), ``vertical_rows`` /
    ``vertical_cols`` (largest angle of a polyline's horizontal steps with its first step);
    ``is_tnet`` and ``failed`` (the names of the failing conditions)."""

    planarity: float
    row_parallel: float
    col_parallel: float
    vertical_rows: float
    vertical_cols: float
    is_tnet: bool
    failed: tuple


def _angle(u, v):
    cr = np.linalg.norm(np.cross(u, v), axis=-1)
    return np.arctan2(cr, np.abs(np.sum(u * v, axis=-1)))


def _vertical(P, lines):
    D = P[lines[:, 1:]] - P[lines[:, :-1]]
    D[..., 2] = 0.0
    ref = D[:, :1]
    return float(np.max(_angle(np.broadcast_to(ref, D.shape), D)))


def tnet_conditions(V, grid_shape, tol: float = TNET_TOL) -> TNetReport:
    """The T-net conditions of a grid mesh (module docstring), with the failing ones named.

    A T-net has planar faces and trapezoidal faces whose parallel edges belong to one family
    (all faces: the row edges parallel, or all the column edges)."""
    from ..metrics import planarity
    from ..mesh import grid_faces
    rows, cols = (int(v) for v in grid_shape)
    P = np.asarray(V, dtype=np.float64).reshape(rows, cols, 3)
    pl = planarity(P.reshape(-1, 3), grid_faces(rows, cols))[1]
    rp = float(np.max(_angle(P[:-1, 1:] - P[:-1, :-1], P[1:, 1:] - P[1:, :-1])))
    cp = float(np.max(_angle(P[1:, :-1] - P[:-1, :-1], P[1:, 1:] - P[:-1, 1:])))
    flat = P.reshape(-1, 3)
    vr, vc = _vertical(flat, grid_polylines(grid_shape, "rows")), _vertical(flat, grid_polylines(grid_shape, "cols"))
    failed = []
    if pl > tol:
        failed.append(f"planar faces (planarity {pl:.2e})")
    if rp > tol and cp > tol:
        failed.append(f"trapezoidal faces: neither family of opposite edges is parallel (largest angle "
                      f"between row edges {np.degrees(rp):.3g} deg, between column edges {np.degrees(cp):.3g} deg)")
    return TNetReport(pl, rp, cp, vr, vc, not failed, tuple(failed))


def grid_sector_angles(V, grid_shape=(4, 4)) -> np.ndarray:
    """Sector angles (16,) of the four interior vertices of a 4x4-vertex grid mesh, in the order of
    :mod:`numeric.design.stars` (the design variables of 4.3.1)."""
    if tuple(int(v) for v in grid_shape) != (4, 4):
        raise MeshError(f"sector angles of a 3x3 mesh need a 4x4 vertex grid, got {tuple(grid_shape)}")
    P = np.asarray(V, dtype=np.float64).reshape(4, 4, 3)
    out = np.zeros((2, 2, 4))
    for a in range(2):
        for b in range(2):
            c = P[a + 1, b + 1]
            e = [P[a + 1, b + 2] - c, P[a + 2, b + 1] - c, P[a + 1, b] - c, P[a, b + 1] - c]
            for k in range(4):
                x, y = e[k], e[(k + 1) % 4]
                out[a, b, k] = np.arccos(np.clip(np.dot(x, y) / np.linalg.norm(x) / np.linalg.norm(y), -1, 1))
    return out.ravel()
