"""Sizes of a mesh after rounds of Catmull-Clark subdivision, from its combinatorics alone.

Per round (paper 4.2; numeric.subdivision does the subdivision itself):
``nV' = nV + nE + nF``, ``nE' = 2 nE + 4 nF``, ``nF' = 4 nF``; boundary edges
double, old vertices keep their valence, edge and face points get valence 4
(3 on the boundary).  The nonzeros of the subdivision matrix ``S`` of a round
(``V_fine = S @ V``): ``4 nF + 6 nE_int + 2 nE_bnd + 2 sum(valence of the
interior vertices) + nV_int + 3 nV_bnd + nV_corner``.  No subdivision is run, so any number of rounds is counted (in
Python integers: no overflow).  tests/test_memory.py checks every count
against numeric.subdivision.catmull_clark.
"""
from __future__ import annotations

from dataclasses import dataclass

from .topology import connectivity

__all__ = ["LevelCounts", "subdivision_counts"]


@dataclass(frozen=True)
class LevelCounts:
    """Sizes at subdivision level ``level`` (0: the input mesh); ``nnz_S``
    the nonzeros of the subdivision matrix that produced it (0 at level 0;
    exact unless two faces share two edges, then an upper bound)."""

    level: int
    n_vertices: int
    n_faces: int
    n_edges: int
    nnz_S: int


def subdivision_counts(F, n_vertices: int, rounds: int) -> tuple:
    """:class:`LevelCounts` of levels ``0 .. rounds`` for the faces ``F``
    (nF, 4) on ``n_vertices`` vertices (checked: manifold, see
    :func:`numeric.topology.connectivity`)."""
    c = connectivity(F, n_vertices)
    nV, nF = int(c.n_vertices), int(c.F.shape[0])
    e_bnd = int((c.edge_faces == 1).sum())
    e_int = int(c.edges.shape[0]) - e_bnd
    interior = ~c.is_boundary
    n_int, val_int = int(interior.sum()), int(c.valence[interior].sum())
    n_corner = int(c.is_corner.sum())
    n_bnd = int(c.is_boundary.sum()) - n_corner
    levels = []
    nnz_S = 0
    for level in range(int(rounds) + 1):
        if level:
            nnz_S = 4 * nF + 6 * e_int + 2 * e_bnd + 2 * val_int + n_int + 3 * n_bnd + n_corner
            nV, n_int, val_int, n_bnd = (nV + e_int + e_bnd + nF, n_int + e_int + nF,
                                         val_int + 4 * (e_int + nF), n_bnd + e_bnd)
            e_int, e_bnd, nF = 2 * e_int + 4 * nF, 2 * e_bnd, 4 * nF
        levels.append(LevelCounts(level=level, n_vertices=nV, n_faces=nF, n_edges=e_int + e_bnd,
                                  nnz_S=nnz_S))
    return tuple(levels)
