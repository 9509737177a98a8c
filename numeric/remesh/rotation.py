"""The rotation diagram of a surface pair and Prop. 2.8's condition (paper 2.2.1, 2.3, Fig. 7).

For a checkerboard-isometric pair ``M, M'`` the inscribed parallelograms of
corresponding faces are congruent (8), so (16) holds for their vertices, the
edge midpoints ``m_ij``: with the middle mesh ``m^avg = (m + m')/2`` and the
difference ``dm = m' - m``, there are ``c_f, cbar_f`` with
``dm_ij = cbar_f + c_f x m^avg_ij``.  Subtracting the vertex ``m_01`` leaves
``dm_ij - dm_01 = c_f x (m^avg_ij - m^avg_01)``: two independent edges of the
parallelogram, six linear equations in the three entries of ``c_f`` (solved
by least squares per face; the residual measures how far (8) is from exact).
The ``c_f`` are the vertices of the rotation diagram (a mesh on the faces of
M, its dual; 2.2.1, Fig. 7).

Prop. 2.8: if the pair has planar faces, the rotation diagram has negative
curvature (planar vertex stars).  So a smooth isometric pair whose rotation
surface has ``K > 0`` somewhere cannot be approximated there by a pair of
isometric planar-quad meshes: remeshing (3.2) fails (4.1, "one has to check if
the condition of Prop. 2.8 is fulfilled").  :func:`prop28_check` evaluates
the sign of the rotation surface's Gaussian curvature on a regular grid pair by
central differences of the dual grid ``c[i, j]`` (face ``(i, j)``):
``sign(det II)`` with ``II = [[c_uu.n, c_uv.n], [c_uv.n, c_vv.n]]``, ``n`` the
unit normal of ``c_u x c_v``.  The value is reported relative
(``det II / (|c_uu| |c_vv| + |c_uv|^2)``, in [-1, 1] up to rounding); values
within ``CURVATURE_SIGN_TOL`` of 0, and points where ``c_u x c_v`` vanishes
(the diagram degenerates to a curve or a point), count as undecided.

Written with numpy (a 6 x 3 least-squares per face, finite differences on a
grid): no library computes this discrete rotation diagram.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError
from .pairs import SurfacePair

__all__ = ["RotationDiagram", "rotation_diagram", "Prop28Check", "prop28_check", "CURVATURE_SIGN_TOL",
           "DEGENERATE_DIAGRAM_TOL"]

#: |relative det II| below this: the curvature sign of the rotation surface is undecided.
CURVATURE_SIGN_TOL = 1e-3  # measured: plane/cylinder (K = 0 exactly) gives |K_rel| <= 1.7e-6; true signs >= 0.45
#: |c_u x c_v| / (|c_u| |c_v|) below this (or |c_u|, |c_v| below it relative to the diagram's
#: size): the rotation diagram is degenerate there (a curve or a point), no sign.
DEGENERATE_DIAGRAM_TOL = 1e-8


@dataclass(frozen=True)
class RotationDiagram:
    """c : (nF, 3) the rotation vectors c_f of (16) for the parallelograms of (8);
    cbar : (nF, 3) the translations; residual : (nF,) the least-squares residual of
    the six equations over the face's parallelogram size (0 for an exact
    checkerboard isometry)."""

    c: np.ndarray
    cbar: np.ndarray
    residual: np.ndarray


def rotation_diagram(pair: SurfacePair) -> RotationDiagram:
    """The rotation diagram of ``pair`` (module docstring), one vector per face."""
    V0, V1, F = pair.V0, pair.V1, pair.F
    mid = lambda V: 0.5 * (V[F] + V[np.roll(F, -1, axis=1)])   # (nF, 4, 3): m01, m12, m23, m30
    m0, m1 = mid(V0), mid(V1)
    avg, dm = 0.5 * (m0 + m1), m1 - m0
    e = avg[:, 1:3] - avg[:, :1]                                # (nF, 2, 3) two parallelogram edges
    d = dm[:, 1:3] - dm[:, :1]
    # c x e = -[e]_x c: rows of -[e]_x for each edge
    ex = np.zeros(e.shape[:2] + (3, 3))
    ex[..., 0, 1], ex[..., 0, 2] = e[..., 2], -e[..., 1]
    ex[..., 1, 0], ex[..., 1, 2] = -e[..., 2], e[..., 0]
    ex[..., 2, 0], ex[..., 2, 1] = e[..., 1], -e[..., 0]
    A = ex.reshape(-1, 6, 3)
    b = d.reshape(-1, 6)
    AtA = np.einsum("fki,fkj->fij", A, A)
    c = np.linalg.solve(AtA, np.einsum("fki,fk->fi", A, b)[..., None])[..., 0]
    res = np.linalg.norm(np.einsum("fki,fi->fk", A, c) - b, axis=1)
    size = np.linalg.norm(e, axis=(1, 2))
    cbar = dm[:, 0] - np.cross(c, avg[:, 0])
    return RotationDiagram(c, cbar, res / size)


@dataclass(frozen=True)
class Prop28Check:
    """Sign of the rotation surface's Gaussian curvature at the interior dual vertices.

    curvature : (rows - 3, cols - 3) relative det II (module docstring), nan where
    degenerate; n_positive, n_negative, n_undecided : counts; faces_positive : the
    face indices (of M) at the centres of the points with K > 0.
    """

    curvature: np.ndarray
    n_positive: int
    n_negative: int
    n_undecided: int
    faces_positive: np.ndarray

    @property
    def holds(self):
        """True: K < 0 wherever decided and nowhere K > 0 (planar remeshing is not
        ruled out); False: K > 0 somewhere (Prop. 2.8 rules planar faces out there);
        None: no point decided."""
        if self.n_positive:
            return False
        return True if self.n_negative else None

    def message(self) -> str:
        from .cross_field import _ranges
        total = self.n_positive + self.n_negative + self.n_undecided
        if self.n_positive:
            return (f"Prop. 2.8: the rotation diagram has positive curvature at {self.n_positive} of {total} "
                    f"interior points (faces {_ranges(np.sort(self.faces_positive))}): no pair of isometric "
                    f"planar-quad meshes approximates the pair there")
        if not self.n_negative:
            return f"Prop. 2.8: the rotation diagram's curvature sign is undecided at all {total} points"
        return (f"Prop. 2.8: the rotation diagram has negative curvature at {self.n_negative} of {total} "
                f"interior points ({self.n_undecided} undecided)")


def prop28_check(pair: SurfacePair, diagram: RotationDiagram = None) -> Prop28Check:
    """Prop. 2.8's condition on a regular grid pair (module docstring).  MeshError
    when the pair has no grid shape or fewer than 4 x 4 faces."""
    if pair.grid_shape is None:
        raise MeshError("Prop. 2.8 check needs a regular grid pair (grid_shape)")
    rows, cols = pair.grid_shape[0] - 1, pair.grid_shape[1] - 1
    if rows < 3 or cols < 3:
        raise MeshError(f"Prop. 2.8 check needs at least 3 x 3 faces, got {rows} x {cols}")
    dg = rotation_diagram(pair) if diagram is None else diagram
    c = dg.c.reshape(rows, cols, 3)
    cu = 0.5 * (c[2:, 1:-1] - c[:-2, 1:-1])
    cv = 0.5 * (c[1:-1, 2:] - c[1:-1, :-2])
    cuu = c[2:, 1:-1] - 2 * c[1:-1, 1:-1] + c[:-2, 1:-1]
    cvv = c[1:-1, 2:] - 2 * c[1:-1, 1:-1] + c[1:-1, :-2]
    cuv = 0.25 * (c[2:, 2:] - c[2:, :-2] - c[:-2, 2:] + c[:-2, :-2])
    n = np.cross(cu, cv)
    nn = np.linalg.norm(n, axis=2)
    size = float(np.linalg.norm(dg.c.max(0) - dg.c.min(0))) or 1.0
    lu, lv = np.linalg.norm(cu, axis=2), np.linalg.norm(cv, axis=2)
    degenerate = (nn <= DEGENERATE_DIAGRAM_TOL * lu * lv) | (np.minimum(lu, lv) <= DEGENERATE_DIAGRAM_TOL * size)
    n = n / np.where(nn > 0, nn, 1.0)[..., None]
    L, M, N = (np.einsum("ijk,ijk->ij", x, n) for x in (cuu, cuv, cvv))
    den = np.linalg.norm(cuu, axis=2) * np.linalg.norm(cvv, axis=2) + np.linalg.norm(cuv, axis=2) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        K = (L * N - M * M) / den
    K[degenerate | ~np.isfinite(K)] = np.nan
    pos = K > CURVATURE_SIGN_TOL
    neg = K < -CURVATURE_SIGN_TOL
    ii, jj = np.nonzero(pos)
    faces = (ii + 1) * cols + (jj + 1)
    return Prop28Check(K, int(pos.sum()), int(neg.sum()), int(K.size - pos.sum() - neg.sum()), faces)
