"""Quad mesh extraction for disk-like patches (paper 3.2.2, 3.3: "we extract a quad mesh M
whose edges follow the cross field"; the paper uses QEx, Ebke et al. 2013).

For a disk-like patch without singularities the seamless parametrisation QEx
works on is a global one, ``(u, v)`` per vertex, and the extracted mesh is the
preimage of the integer grid:

1. :func:`parametrise`: least-squares integration of the combed cross field.
   Per face the dual frame ``g_u, g_v`` of ``(t, tbar)`` in the face's tangent
   plane (``<g_u, t> = <g_v, tbar> = 1``, ``<g_u, tbar> = <g_v, t> = 0``) scaled by
   ``1 / spacing`` gives the wanted change of ``u`` and ``v`` along each of the
   face's six vertex pairs (four edges, two diagonals); the sum of squared
   misfits, weighted per face, is minimised (sparse normal equations, one vertex
   pinned).  Edges of the integer grid then run along t (v constant) and tbar
   (u constant), ``spacing`` apart.
2. :func:`extract_grid`: each input quad is split into two triangles; a
   parametrisation that folds (a triangle of opposite orientation in the (u, v)
   plane) is refused.  Every integer point ``(a, b)`` in the image is located in
   its triangle; its barycentric coordinates give the vertex of M on Phi and,
   through the checkerboard correspondence (the same vertex indices), of M' on
   Phi' (the barycentric transfer of 3.2.2).  The largest rectangle of integer
   points all inside the image is kept, so M is a regular grid (the certifier's
   3x3 submeshes need one).

Libraries measured: libigl's Python bindings (2.6.3) have ``comb_cross_field``,
``grad`` and ``isolines`` but not MIQ or QEx (CoMISo is not bound); gpytoolbox
(0.3.8) has gradient operators but no parametrisation or quad extraction;
pymeshlab offers no field-aligned quad extraction.  For disk patches the global
parametrisation needs no seams, cones or integer rounding, and its
integration is one sparse least-squares solve (scipy), so this module is
written here; surfaces with singularities of the cross field or holes are out
of its scope (the combing reports mismatched faces, and the fold test refuses
the parametrisation).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import MeshError
from ..mesh import grid_faces

__all__ = ["parametrise", "extract_grid", "ExtractedGrid", "FOLD_TOL", "INSIDE_TOL"]

#: A (u, v) triangle whose signed area is below -FOLD_TOL times the mean |area| is a fold.
FOLD_TOL = 1e-12
#: Barycentric coordinates >= -INSIDE_TOL count as inside a triangle.
INSIDE_TOL = 1e-10
_PAIRS = ((0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3))


def _dual_frame(t, tb):
    """g_u, g_v (nF, 3) in span(t, tbar) with <g_u, t> = <g_v, tb> = 1, cross terms 0."""
    G = np.stack([np.stack([np.einsum("ij,ij->i", t, t), np.einsum("ij,ij->i", t, tb)], 1),
                  np.stack([np.einsum("ij,ij->i", t, tb), np.einsum("ij,ij->i", tb, tb)], 1)], 1)
    Gi = np.linalg.inv(G)
    gu = Gi[:, 0, :1] * t + Gi[:, 0, 1:] * tb
    gv = Gi[:, 1, :1] * t + Gi[:, 1, 1:] * tb
    return gu, gv


def parametrise(V, F, t, tbar, spacing: float, weights: Optional[np.ndarray] = None) -> np.ndarray:
    """(nV, 2) ``(u, v)`` per vertex of ``(V, F)`` integrating the combed field ``(t, tbar)``
    (nF, 3) at edge length ``spacing`` (step 1 of the module docstring); ``weights`` (nF,)
    per face (default 1).  MeshError for a non-positive spacing or a degenerate cross."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if not (np.isfinite(spacing) and spacing > 0):
        raise MeshError(f"spacing must be positive, got {spacing}")
    sin = np.linalg.norm(np.cross(t, tbar), axis=1) / (np.linalg.norm(t, axis=1) * np.linalg.norm(tbar, axis=1))
    if not np.all(sin > 1e-6):
        raise MeshError(f"face {int(np.argmin(sin))}: t and tbar are parallel, the cross field has no dual frame")
    gu, gv = _dual_frame(np.asarray(t, float), np.asarray(tbar, float))
    w = np.ones(F.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    nF, nV = F.shape[0], V.shape[0]
    i = np.concatenate([F[:, a] for a, _ in _PAIRS])
    j = np.concatenate([F[:, b] for _, b in _PAIRS])
    f = np.tile(np.arange(nF), len(_PAIRS))
    d = V[j] - V[i]
    target = np.stack([np.einsum("ij,ij->i", d, gu[f]), np.einsum("ij,ij->i", d, gv[f])], 1) / spacing
    m = i.size
    sw = np.sqrt(w[f])
    A = sp.csr_matrix((np.concatenate([-sw, sw]), (np.tile(np.arange(m), 2), np.concatenate([i, j]))),
                      shape=(m, nV))
    # pin vertex 0: a tiny Tikhonov term on it alone keeps the normal equations definite
    pin = sp.csr_matrix(([1.0], ([0], [0])), shape=(1, nV))
    N = (A.T @ A + pin.T @ pin).tocsc()
    uv = spla.splu(N).solve(A.T @ (sw[:, None] * target))
    return uv - uv.min(axis=0)


@dataclass(frozen=True)
class ExtractedGrid:
    """V0, V1 : (rows * cols, 3) M on Phi and M' on Phi' (barycentric transfer); F :
    grid faces; grid_shape : (rows, cols); uv_index : (rows * cols, 2) the integer (a, b)
    of each vertex; n_points : integer points found inside the image; folds : number
    of folded (u, v) triangles (0 for an accepted parametrisation)."""

    V0: np.ndarray
    V1: np.ndarray
    F: np.ndarray
    grid_shape: tuple
    uv_index: np.ndarray
    n_points: int
    folds: int


def _triangles(F):
    return np.concatenate([F[:, [0, 1, 2]], F[:, [0, 2, 3]]], axis=0)


def fold_count(uv, F) -> int:
    """Number of (u, v) triangles of the quads' split whose orientation differs from the majority."""
    T = _triangles(np.asarray(F))
    p = uv[T]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    s = np.sign(np.sum(area))
    return int(np.sum(s * area < -FOLD_TOL * np.mean(np.abs(area))))


def _largest_rectangle(mask):
    """(r0, r1, c0, c1) inclusive of the largest all-True rectangle of a 2D bool array
    (histogram method), by vertex count."""
    R, C = mask.shape
    height = np.zeros(C, dtype=np.int64)
    best = (0, None)
    for r in range(R):
        height = np.where(mask[r], height + 1, 0)
        stack = []
        for c in range(C + 1):
            hc = height[c] if c < C else 0
            start = c
            while stack and stack[-1][1] >= hc:
                s, hs = stack.pop()
                area = hs * (c - s)
                if area > best[0]:
                    best = (area, (r - hs + 1, r, s, c - 1))
                start = s
            stack.append((start, hc))
    return best[1]


def extract_grid(uv, V0, V1, F) -> ExtractedGrid:
    """Step 2 of the module docstring.  MeshError when the parametrisation folds or
    the image holds no 2 x 2 block of integer points."""
    F = np.asarray(F, dtype=np.int64)
    folds = fold_count(uv, F)
    if folds:
        raise MeshError(f"the parametrisation folds over in {folds} triangles: the cross field is not "
                        f"integrable on this patch (singularities or too strong a twist)")
    T = _triangles(F)
    p = uv[T]                                                   # (nT, 3, 2)
    lo, hi = np.ceil(uv.min(0) - INSIDE_TOL).astype(int), np.floor(uv.max(0) + INSIDE_TOL).astype(int)
    a, b = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
    Q = np.stack([a.ravel(), b.ravel()], 1).astype(np.float64)   # (K, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    d = Q[:, None, :] - p[None, :, 0]                             # (K, nT, 2)
    l1 = (d[..., 0] * e2[None, :, 1] - d[..., 1] * e2[None, :, 0]) / det[None]
    l2 = (e1[None, :, 0] * d[..., 1] - e1[None, :, 1] * d[..., 0]) / det[None]
    l0 = 1 - l1 - l2
    inside = (l0 >= -INSIDE_TOL) & (l1 >= -INSIDE_TOL) & (l2 >= -INSIDE_TOL)
    found = inside.any(axis=1)
    tri = np.argmax(inside, axis=1)
    k = np.arange(Q.shape[0])
    bary = np.stack([l0[k, tri], l1[k, tri], l2[k, tri]], 1)
    mask = found.reshape(a.shape)
    rect = _largest_rectangle(mask)
    if rect is None or rect[1] - rect[0] < 1 or rect[3] - rect[2] < 1:
        raise MeshError(f"the parametrisation's image holds no 2 x 2 block of grid points "
                        f"({int(found.sum())} points): the spacing is too large for the patch")
    r0, r1, c0, c1 = rect
    sel = np.zeros(a.shape, dtype=bool)
    sel[r0:r1 + 1, c0:c1 + 1] = True
    idx = np.flatnonzero(sel.ravel())                             # row-major over (a, b)
    Tv = T[tri[idx]]
    w = bary[idx]
    X0 = np.einsum("ki,kij->kj", w, np.asarray(V0)[Tv])
    X1 = np.einsum("ki,kij->kj", w, np.asarray(V1)[Tv])
    rows, cols = int(r1 - r0 + 1), int(c1 - c0 + 1)
    return ExtractedGrid(X0, X1, grid_faces(rows, cols), (rows, cols), Q[idx].astype(np.int64),
                         int(found.sum()), 0)
