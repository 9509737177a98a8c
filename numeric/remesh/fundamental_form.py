"""The checkerboard second fundamental form of Ceballos Inza et al. 2023 (paper 3.2.1).

Per face ``f = v0 v1 v2 v3`` (equations (22)-(25)):

- basis (22): ``b1 = ((v2 - v3) + (v1 - v0)) / 2``, ``b2 = ((v3 - v0) + (v2 - v1)) / 2``
  (the diagonals of the inscribed parallelogram of edge midpoints);
- unit normal ``n = b1 x b2 / |b1 x b2|`` (as 3.2.2 initialises it);
- neighbours: ``f1`` across edge ``v1 v2`` (the direction of b1), ``f-1`` across
  ``v3 v0``, ``f2`` across ``v2 v3`` (the direction of b2), ``f-2`` across ``v0 v1``;
- (23): ``r1 = n x (n1 - n-1)``, ``r2 = n x (n2 - n-2)``; (24): their coordinates
  ``alpha``, ``beta`` in the basis ``{b1, b2}`` (r1, r2 are orthogonal to n, so
  this is exact);
- (25): ``Lambda_f = [[a2 b2, -a1 b2], [-a1 b2, a1 b1]]`` (factor lambda = 1), so
  that ``Pi_f(b1, r1) = Pi_f(b2, r2) = 0``.

Conventions.  Coordinates are w.r.t. ``{b1, b2}``.  Lambda's overall factor and
sign are not meaningful (the paper only tests Pi_f = 0); ``det Lambda_f`` has the
sign of the Gaussian curvature whatever the factor.  Boundary faces: where one
neighbour across a direction is missing, the difference is one-sided (``n1 - n``
or ``n - n-1``; the form is homogeneous in r1 and in r2, so the halved step
changes nothing but the accuracy, which drops to first order); where both are
missing, r is 0 and the face is flagged.  A face whose r1 and r2 are parallel
(a developable, e.g. a cylinder) has ``det Lambda_f = 0`` exactly.

Conditioning (measured, not in the paper).  (25) determines the form from the
two conditions ``Pi(b1, r1) = Pi(b2, r2) = 0``.  When the grid directions b1,
b2 are themselves (nearly) conjugate, r1 is (nearly) parallel to b2 and r2 to
b1, so ``alpha_1`` and ``beta_2`` vanish and every entry of Lambda_f with
them: the two conditions coincide and (25) gives 0, or noise of relative size
(discretisation error) / ``grid_conjugacy``.  This happens on every grid of
lines of curvature (surfaces of revolution on meridians and parallels, the
catenoid on its (u, v) grid), on every orthogonal grid of a sphere, on a grid
line along a ruling, and on flat faces (r = 0).  ``grid_conjugacy`` =
``min(|alpha_1| |b1| / |r1|, |beta_2| |b2| / |r2|)`` (0 where r vanishes) measures
it; faces with ``grid_conjugacy <= GRID_CONJUGACY_TOL`` are ``degenerate``.  On a
sphere sampled on a near-orthogonal 9 x 9 grid the form is 11% off the smooth
one (1 - |cos| of the angle between the matrices) and does not improve under
refinement; on a sheared grid it converges at second order
(``tests/test_remesh_form.py``).

Written here (numpy, vectorised): libigl / gpytoolbox offer smooth-surface
curvature on triangle meshes, not this checkerboard form of quad meshes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError

__all__ = ["SecondForm", "face_neighbours", "checkerboard_second_form", "GRID_CONJUGACY_TOL",
           "FLAT_NORMAL_TOL"]

GRID_CONJUGACY_TOL = 1e-8  # grid_conjugacy at or below this: (25) determines no form
FLAT_NORMAL_TOL = 1e-12    # |r_k| (a difference of unit normals) below this counts as 0: flat


@dataclass(frozen=True)
class SecondForm:
    """The checkerboard second fundamental form per face (3.2.1).

    basis : (nF, 2, 3) b1, b2 of (22); normals : (nF, 3); r : (nF, 2, 3) r1, r2
    of (23); alpha, beta : (nF, 2) coordinates of r1, r2 of (24); Lambda :
    (nF, 2, 2) of (25); one_sided : (nF, 2) bool, r1 / r2 from a one-sided
    difference (boundary); grid_conjugacy : (nF,) float, see the module
    docstring (about 1 for a grid far from conjugate, 0 for a conjugate one);
    degenerate : (nF,) bool, (25) determines no form.
    """

    basis: np.ndarray
    normals: np.ndarray
    r: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    Lambda: np.ndarray
    one_sided: np.ndarray
    grid_conjugacy: np.ndarray
    degenerate: np.ndarray

    def evaluate(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``Pi_f(a, b) = a^T Lambda_f b`` for coordinates a, b : (nF, 2)."""
        return np.einsum("fi,fij,fj->f", a, self.Lambda, b)


def face_neighbours(F: np.ndarray, n_vertices: int) -> np.ndarray:
    """(nF, 4) int: the faces ``f1, f-1, f2, f-2`` across the edges ``v1v2, v3v0,
    v2v3, v0v1`` of each face, -1 on the boundary.  MeshError on an edge with
    more than two faces."""
    F = np.asarray(F, dtype=np.int64)
    nF = F.shape[0]
    edges = [(1, 2), (3, 0), (2, 3), (0, 1)]
    a = np.concatenate([F[:, i] for i, _ in edges])
    b = np.concatenate([F[:, j] for _, j in edges])
    key = np.minimum(a, b) * n_vertices + np.maximum(a, b)
    face = np.tile(np.arange(nF), 4)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    _, start, count = np.unique(ks, return_index=True, return_counts=True)
    if np.any(count > 2):
        e = ks[start[count > 2][0]]
        raise MeshError(f"edge ({e // n_vertices}, {e % n_vertices}) belongs to more than two faces")
    out = np.full(4 * nF, -1, dtype=np.int64)
    pairs = start[count == 2]
    i0, i1 = order[pairs], order[pairs + 1]
    out[i0], out[i1] = face[i1], face[i0]
    return out.reshape(4, nF).T


def _normal_differences(normals, nb):
    """n_{+} - n_{-} per direction, one-sided where a neighbour is missing."""
    d = np.zeros((normals.shape[0], 2, 3))
    one_sided = np.zeros((normals.shape[0], 2), dtype=bool)
    for k in range(2):
        plus, minus = nb[:, 2 * k], nb[:, 2 * k + 1]
        n_plus = np.where((plus >= 0)[:, None], normals[np.maximum(plus, 0)], normals)
        n_minus = np.where((minus >= 0)[:, None], normals[np.maximum(minus, 0)], normals)
        d[:, k] = n_plus - n_minus
        one_sided[:, k] = (plus < 0) | (minus < 0)
    return d, one_sided


def checkerboard_second_form(V: np.ndarray, F: np.ndarray) -> SecondForm:
    """Equations (22)-(25) for every face of the quad mesh ``(V, F)``.

    V : (nV, 3) float; F : (nF, 4) int.  Returns a :class:`SecondForm`.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    v0, v1, v2, v3 = (V[F[:, k]] for k in range(4))
    b1 = 0.5 * ((v2 - v3) + (v1 - v0))
    b2 = 0.5 * ((v3 - v0) + (v2 - v1))
    cross = np.cross(b1, b2)
    area = np.linalg.norm(cross, axis=1)
    scale2 = 0.5 * (np.einsum("ij,ij->i", b1, b1) + np.einsum("ij,ij->i", b2, b2))
    if np.any(area <= 1e-14 * scale2):
        raise MeshError(f"face {int(np.argmax(area <= 1e-14 * scale2))}: inscribed parallelogram is degenerate")
    n = cross / area[:, None]
    d, one_sided = _normal_differences(n, face_neighbours(F, V.shape[0]))
    r = np.cross(n[:, None, :], d)
    B = np.stack([b1, b2], axis=2)  # (nF, 3, 2)
    G = np.einsum("fki,fkj->fij", B, B)
    coords = np.linalg.solve(G, np.einsum("fki,frk->fir", B, r))  # (nF, 2, 2): [:, :, 0] alpha
    alpha, beta = coords[:, :, 0], coords[:, :, 1]
    L = np.empty((F.shape[0], 2, 2))
    L[:, 0, 0] = alpha[:, 1] * beta[:, 1]
    L[:, 0, 1] = L[:, 1, 0] = -alpha[:, 0] * beta[:, 1]
    L[:, 1, 1] = alpha[:, 0] * beta[:, 0]
    rn = np.linalg.norm(r, axis=2)  # (nF, 2)
    bn = np.stack([np.linalg.norm(b1, axis=1), np.linalg.norm(b2, axis=1)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.abs(np.stack([alpha[:, 0], beta[:, 1]], axis=1)) * bn / rn
    ratio[rn <= FLAT_NORMAL_TOL] = 0.0
    conj = ratio.min(axis=1)
    degenerate = conj <= GRID_CONJUGACY_TOL
    return SecondForm(np.stack([b1, b2], axis=1), n, r, alpha, beta, L, one_sided, conj, degenerate)
