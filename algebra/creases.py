"""Straight hinge lines: the trivial mechanism of folding along a straight line.

An *edge line* of a quad mesh is a chain of edges that continues through
every interior vertex of valence 4 by the opposite edge (a grid row or column
of a regular mesh).  If every vertex along a line that separates the mesh has
its two line edges collinear, the two sides can turn about that straight line
as two rigid bodies: a non-trivial flexion, whatever the rest of the mesh
looks like (a flat sheet folds about any straight row of edges).  Such
flexions move some 3x3 submeshes only rigidly, so Prop. 2.2's "only if" (a
flexible mesh has flexible 3x3 submeshes) does not cover them: a certificate
must look for them before calling a mesh rigid.  They are the only way a part
of a mesh can stay still while the rest moves: a moving face hinged on the
still part along two non-collinear edges cannot move, and two moving faces
hinged on it along edges meeting at a vertex move their shared edge on two
circles that meet in isolated points unless the two hinges are collinear; so
the moving part is attached along a straight line.

:func:`straight_lines` lists the separating edge lines and how far each is
from straight (the largest angle, in radians, by which consecutive line edges
fail to be collinear); exact data are decided exactly (:func:`exact_straight_lines`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .submeshes import vertex_one_rings

__all__ = ["EdgeLine", "edge_lines", "straight_lines", "exact_straight_lines"]


@dataclass(frozen=True)
class EdgeLine:
    """A separating edge line: its vertices in order, and ``deviation`` (radians):
    the largest ``pi - angle`` between consecutive edges at its interior vertices."""

    vertices: tuple
    deviation: float


def edge_lines(F, nV):
    """Edge lines as vertex lists (each starting and ending at a boundary
    vertex, passing interior valence-4 vertices through opposite edges)."""
    F = np.asarray(F)
    stars = {p: qs for p, (qs, _) in vertex_one_rings(F, nV).items()}
    opposite = {}
    for p, qs in stars.items():
        for k in range(4):
            opposite[(p, qs[k])] = qs[(k + 2) % 4]
    und = {tuple(sorted(e)) for f in F.tolist() for e in zip(f, f[1:] + f[:1])}
    seen = set()
    lines = []
    for a, b in sorted(und):
        if (a, b) in seen:
            continue
        # extend both ways from the edge a-b
        chain = [a, b]
        seen.add((a, b))
        for _ in range(2):
            while True:
                p, q = chain[-2], chain[-1]
                nxt = opposite.get((q, p))
                if nxt is None or nxt == chain[0]:
                    break
                e = tuple(sorted((q, nxt)))
                if e in seen:
                    break
                seen.add(e)
                chain.append(nxt)
            chain.reverse()
        lines.append(chain)
    return lines, stars


class _FaceGraph:
    """Faces joined across shared edges (``scipy.sparse.csgraph``): whether
    removing a set of edges splits the faces is one connected-components call
    (linear in the faces), not a Python union-find per line (measured: 15 CPU s
    for the 198 lines of a 10^4-vertex grid before, minutes at 10^5)."""

    def __init__(self, F):
        F = np.asarray(F)
        nf = F.shape[0]
        e = np.stack([F, np.roll(F, -1, axis=1)], -1).reshape(-1, 2)          # (4 nf, 2) directed edges
        e = np.sort(e, axis=1)
        face = np.repeat(np.arange(nf), F.shape[1])
        order = np.lexsort((e[:, 1], e[:, 0]))
        e, face = e[order], face[order]
        same = (e[1:] == e[:-1]).all(1)                                       # interior edges: two faces
        self.nf = nf
        self.a, self.b = face[:-1][same], face[1:][same]
        self.key = e[:-1][same]
        self._index = {(int(x), int(y)): k for k, (x, y) in enumerate(self.key.tolist())}

    def separates(self, line) -> bool:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        cut = [self._index.get(tuple(sorted((int(p), int(q))))) for p, q in zip(line, line[1:])]
        keep = np.ones(self.a.size, bool)
        keep[[k for k in cut if k is not None]] = False
        g = coo_matrix((np.ones(int(keep.sum())), (self.a[keep], self.b[keep])), shape=(self.nf, self.nf))
        return connected_components(g, directed=False)[0] > 1


def _separates(F, line, graph=None):
    """Whether removing the line's edges splits the faces into two or more parts."""
    return (graph or _FaceGraph(F)).separates(line)


def _deviation(V, line) -> float:
    """Largest ``pi - angle`` between consecutive line edges (radians), vectorised:
    ``atan2(|e1 x e2|, -e1.e2)``, accurate near a straight line, where
    ``pi - arccos(cos)`` is not (arccos near -1 loses half the digits: a line straight to
    rounding read 1.5e-8 .. 2.1e-8 rad, above the default tol 1e-8; notes/refine1.md)."""
    L = np.asarray(line)
    e1 = V[L[:-2]] - V[L[1:-1]]
    e2 = V[L[2:]] - V[L[1:-1]]
    d = np.arctan2(np.linalg.norm(np.cross(e1, e2), axis=1), -np.einsum("ij,ij->i", e1, e2))
    return float(np.max(np.nan_to_num(d, nan=np.inf)))


def straight_lines(V, F, max_deviation=np.inf, limit=None):
    """Separating edge lines of positions ``V`` (nV, 3) with their deviation
    from straight (radians), those with deviation <= ``max_deviation``,
    straightest first; ``limit``: at most that many (the straightest), so that
    only as many lines as needed are tested for separating the mesh."""
    V = np.asarray(V, float)
    F = np.asarray(F)
    lines, _ = edge_lines(F, V.shape[0])
    cand = sorted(((_deviation(V, line), k) for k, line in enumerate(lines) if len(line) >= 3))
    graph = _FaceGraph(F)
    out = []
    for dev, k in cand:
        if not dev <= max_deviation or (limit is not None and len(out) >= limit):
            break
        if graph.separates(lines[k]):
            out.append(EdgeLine(tuple(int(x) for x in lines[k]), dev))
    return out


def exact_straight_lines(vertices, F):
    """Separating edge lines whose edges are exactly collinear (rational
    coordinates: cross products exactly zero, dot products negative)."""
    F = np.asarray(F)
    lines, _ = edge_lines(F, len(vertices))
    out = []
    for line in lines:
        if len(line) < 3:
            continue
        ok = True
        for a, p, b in zip(line, line[1:], line[2:]):
            e1 = [vertices[a][k] - vertices[p][k] for k in range(3)]
            e2 = [vertices[b][k] - vertices[p][k] for k in range(3)]
            cr = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
            dt = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2]
            if any(c != 0 for c in cr) or not dt < 0:
                ok = False
                break
        if ok and _separates(F, line):
            out.append(EdgeLine(tuple(int(x) for x in line), 0.0))
    return out
