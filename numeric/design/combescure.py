"""Combescure transforms of planar-faced grid meshes (paper 4.3.2).

A Combescure transform (parallel mesh) keeps every edge direction: the
sector angles, face normals and fold angles are unchanged, so a parallel
mesh of a flexible planar-faced mesh flexes as well (Schief, Bobenko,
Hoffmann 2008, Th. 3.1): its flexion is the parallel mesh of every position,
with the same factors.

:func:`combescure` fixes the transform by the factors of the edge vectors
along two transverse polylines, row ``i0`` (edges ``(i0, j)-(i0, j+1)``,
``n-1`` factors) and column ``j0`` (edges ``(i, j0)-(i+1, j0)``, ``m-1``
factors); every other vertex is where the two lines through its already
placed neighbours, parallel to the original edges, meet (inside the face's
plane).  The factor of every other edge (its signed length ratio) is then
determined; where one is not positive the face would turn over (or
degenerate), and the factors are refused with a :class:`MeshError` naming the
face.  The construction is explicit (no optimisation); on a mutually isometric
planar sequence the transformed positions are mutually isometric, since each
face is fixed by its angles and two adjacent edge lengths.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence

__all__ = ["CombescureResult", "combescure", "PLANAR_TOL", "MIN_RATIO"]

PLANAR_TOL = 1e-9     # largest accepted face planarity of the input (diagonal distance / mean diagonal)
MIN_RATIO = 1e-6      # smallest accepted edge length ratio (new / old): below it a face degenerates
LINE_TOL = 1e-8       # largest accepted gap (relative) between the two lines meeting at a vertex


@dataclass(frozen=True)
class CombescureResult:
    """sequence: the parallel mesh (every position); ratios: (m, n-1) row and
    (m-1, n) column edge length ratios new / old (equal over the positions);
    line_gap: the largest relative gap of the line intersections."""

    sequence: MeshSequence
    row_ratios: np.ndarray
    col_ratios: np.ndarray
    line_gap: float


def _factors(x, k, name):
    a = np.asarray(x, dtype=np.float64).ravel()
    if a.size == 1:
        a = np.full(k, float(a[0]))
    if a.shape != (k,) or not np.all(np.isfinite(a)):
        raise MeshError(f"{name} needs {k} finite factors (or one for all), got {np.asarray(x).tolist()}")
    if np.any(a <= 0):
        raise MeshError(f"{name} factors must be positive (a negative or zero factor turns an edge over)")
    return a


def _planarity(P, F):
    Q = P[..., F, :]
    n = np.cross(Q[..., 2, :] - Q[..., 0, :], Q[..., 3, :] - Q[..., 1, :])
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    dist = np.abs(np.sum((Q[..., 1, :] - Q[..., 0, :]) * n, axis=-1))
    diag = 0.5 * (np.linalg.norm(Q[..., 2, :] - Q[..., 0, :], axis=-1) + np.linalg.norm(Q[..., 3, :] - Q[..., 1, :], axis=-1))
    return float(np.max(dist / diag))


def _meet(a, da, b, db):
    """s, t with a + s da = b + t db (least squares, batched) and the gap."""
    A = np.stack([da, -db], axis=-1)                      # (..., 3, 2)
    rhs = b - a
    G = np.swapaxes(A, -1, -2) @ A
    h = np.swapaxes(A, -1, -2) @ rhs[..., None]
    st = np.linalg.solve(G, h)[..., 0]
    p1 = a + st[..., 0:1] * da
    p2 = b + st[..., 1:2] * db
    return st[..., 0], st[..., 1], 0.5 * (p1 + p2), np.linalg.norm(p1 - p2, axis=-1)


def combescure(seq: MeshSequence, row_factors, col_factors, *, row: int | None = None,
               col: int | None = None) -> CombescureResult:
    """Parallel mesh of every position of a planar-faced grid sequence (4.3.2).

    seq : MeshSequence with grid_shape (m, n) and planar faces.
    row_factors : (n-1,) or one factor for the edges of row polyline ``row``;
    col_factors : (m-1,) or one factor for column polyline ``col``
    (defaults: the middle row and column).  Raises MeshError for a non-grid or
    non-planar input, bad factors, or factors that turn a face over.
    """
    if seq.grid_shape is None:
        raise MeshError("a Combescure transform needs a regular grid mesh (grid_shape)")
    m, n = (int(v) for v in seq.grid_shape)
    i0 = m // 2 if row is None else int(row)
    j0 = n // 2 if col is None else int(col)
    if not (0 <= i0 < m and 0 <= j0 < n):
        raise MeshError(f"polylines row {i0}, column {j0} outside the {m} x {n} vertex grid")
    a = _factors(row_factors, n - 1, "row_factors")
    b = _factors(col_factors, m - 1, "col_factors")
    P = np.asarray(seq.positions, dtype=np.float64).reshape(-1, m, n, 3)
    pl = _planarity(P.reshape(P.shape[0], -1, 3), seq.faces)
    if pl > PLANAR_TOL:
        raise MeshError(f"faces are not planar (planarity {pl:.1e} > {PLANAR_TOL:.0e}): Combescure transforms "
                        "are defined for planar-faced meshes")
    Q = np.full_like(P, np.nan)
    Q[:, i0, j0] = P[:, i0, j0]
    for j in range(j0, n - 1):
        Q[:, i0, j + 1] = Q[:, i0, j] + a[j] * (P[:, i0, j + 1] - P[:, i0, j])
    for j in range(j0 - 1, -1, -1):
        Q[:, i0, j] = Q[:, i0, j + 1] - a[j] * (P[:, i0, j + 1] - P[:, i0, j])
    for i in range(i0, m - 1):
        Q[:, i + 1, j0] = Q[:, i, j0] + b[i] * (P[:, i + 1, j0] - P[:, i, j0])
    for i in range(i0 - 1, -1, -1):
        Q[:, i, j0] = Q[:, i + 1, j0] - b[i] * (P[:, i + 1, j0] - P[:, i, j0])
    scale = float(np.mean(np.linalg.norm(np.diff(P, axis=2), axis=-1)))
    gap = 0.0
    for di in (1, -1):
        for dj in (1, -1):
            irange = range(i0 + di, m if di > 0 else -1, di)
            for i in irange:
                for j in range(j0 + dj, n if dj > 0 else -1, dj):
                    s, t, q, g = _meet(Q[:, i - di, j], P[:, i, j] - P[:, i - di, j],
                                       Q[:, i, j - dj], P[:, i, j] - P[:, i, j - dj])
                    if np.any(s <= MIN_RATIO) or np.any(t <= MIN_RATIO) or not np.all(np.isfinite(q)):
                        fi, fj = min(i, i - di), min(j, j - dj)
                        raise MeshError(f"these factors turn face ({fi}, {fj}) over (an edge of vertex ({i}, {j}) "
                                        f"would get length ratio {float(np.min(np.minimum(s, t))):.3g} <= 0)")
                    gap = max(gap, float(np.max(g)) / scale)
                    Q[:, i, j] = q
    if gap > LINE_TOL:
        raise MeshError(f"the parallel lines do not meet (gap {gap:.1e}): faces not planar enough")
    rr = np.linalg.norm(np.diff(Q, axis=2), axis=-1) / np.linalg.norm(np.diff(P, axis=2), axis=-1)
    cr = np.linalg.norm(np.diff(Q, axis=1), axis=-1) / np.linalg.norm(np.diff(P, axis=1), axis=-1)
    meta = dict(seq.meta or {})
    meta.update(combescure=dict(row=i0, col=j0, row_factors=a.tolist(), col_factors=b.tolist()),
                name=f"combescure({meta.get('name', 'mesh')})")
    out = MeshSequence(Q.reshape(P.shape[0], m * n, 3), seq.faces, (m, n), meta=meta)
    return CombescureResult(out, rr[0], cr[0], gap)
