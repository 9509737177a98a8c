"""Nested dissection of a sparse graph: the fill-reducing ordering of numeric.sparse.multifrontal.

The LM normal matrices of the flexion problems (3.5, 4.2) are mesh-structured:
a variable couples only with variables of vertices that share a face with its
vertex.  A sparse Cholesky of such a matrix is cheap when the variables are
ordered by *nested dissection* (George 1973): split the graph by a small
vertex separator, order the two halves first (recursively the same way) and
the separator last.  Separators then become dense fronts of the supernodal
factorisation and the halves are independent.

:func:`nested_dissection` takes a symmetric adjacency (the compressed graph of
a matrix: one node per group of variables with the same sparsity, node weights
= group sizes) and returns a :class:`DissectionTree`: supernodes (arrays of
graph nodes) in postorder (every supernode after its children) and the parent
of each (-1 for a root; one root per connected component).

Separators come from rooted level structures (George & Liu 1979, "automatic
nested dissection"): a breadth-first search from a pseudo-peripheral node
numbers the levels; among the levels whose preceding weight lies in
``[BALANCE, 1 - BALANCE]`` of the component's weight the lightest is taken,
and only its nodes that touch the next level are kept (a minimal separator of
that level structure).  Components of at most ``leaf_weight`` total weight,
and components without a proper separator (diameter <= 2), are leaves.  The
ordering depends only on the pattern, so it is computed once per problem.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

__all__ = ["DissectionTree", "nested_dissection", "BALANCE"]

#: Smallest share of a component's weight on either side of its separator level.
BALANCE = 0.25


@dataclass(frozen=True)
class DissectionTree:
    """Supernodes of a nested dissection, children before parents.

    supernodes : list of int64 arrays, the graph nodes of each supernode
        (postorder: every supernode after all of its descendants).
    parent : (n_supernodes,) int64, index of the parent supernode, -1 for a root.
    """

    supernodes: tuple
    parent: np.ndarray

    @property
    def order(self) -> np.ndarray:
        """The graph nodes in elimination order (supernodes concatenated)."""
        return np.concatenate(self.supernodes) if self.supernodes else np.zeros(0, np.int64)


def nested_dissection(adjacency: sp.spmatrix, node_weight=None, leaf_weight: int = 64) -> DissectionTree:
    """Nested dissection ordering of a symmetric graph (module docstring).

    Parameters
    ----------
    adjacency : (n, n) sparse, symmetric pattern (values and the diagonal are ignored).
    node_weight : (n,) int, optional
        Weight of each node (the number of variables it stands for); default 1.
    leaf_weight : int
        Components of at most this weight are not split further.

    Returns a :class:`DissectionTree` covering every node exactly once.
    """
    G = sp.csr_matrix(adjacency, dtype=np.float64, copy=True)
    n = G.shape[0]
    G.setdiag(0.0)
    G.eliminate_zeros()
    G.data[:] = 1.0
    w = np.ones(n, dtype=np.int64) if node_weight is None else np.asarray(node_weight, dtype=np.int64)
    supernodes: List[np.ndarray] = []
    parent: List[int] = []

    def add(nodes, children):
        supernodes.append(np.asarray(nodes, dtype=np.int64))
        parent.append(-1)
        k = len(supernodes) - 1
        for c in children:
            parent[c] = k
        return k

    def dissect(nodes: np.ndarray) -> int:
        """Order the connected node set ``nodes``; return its root supernode."""
        if int(w[nodes].sum()) <= leaf_weight or nodes.size <= 2:
            return add(nodes, [])
        sub = G[nodes][:, nodes]
        sep = _separator(sub, w[nodes])
        if sep is None:
            return add(nodes, [])
        keep = np.ones(nodes.size, dtype=bool)
        keep[sep] = False
        rest = np.flatnonzero(keep)
        ncomp, label = connected_components(sub[rest][:, rest], directed=False)
        children = [dissect(nodes[rest[label == c]]) for c in range(ncomp)]
        return add(nodes[sep], children)

    ncomp, label = connected_components(G, directed=False)
    for c in range(ncomp):
        dissect(np.flatnonzero(label == c))
    return DissectionTree(tuple(supernodes), np.asarray(parent, dtype=np.int64))


def _levels(sub: sp.csr_matrix, start: int) -> np.ndarray:
    return dijkstra(sub, directed=False, unweighted=True, indices=start).astype(np.int64)


def _separator(sub: sp.csr_matrix, w: np.ndarray):
    """Local indices of a separator of the connected graph ``sub`` (module
    docstring), or None when it has none worth taking."""
    deg = np.diff(sub.indptr)
    root = int(np.argmin(deg))
    lev = _levels(sub, root)
    for _ in range(4):                       # pseudo-peripheral node (George & Liu)
        far = np.flatnonzero(lev == lev.max())
        cand = int(far[np.argmin(deg[far])])
        lev2 = _levels(sub, cand)
        if lev2.max() <= lev.max():
            break
        root, lev = cand, lev2
    depth = int(lev.max())
    if depth < 2:
        return None
    wl = np.bincount(lev, weights=w, minlength=depth + 1)
    before = np.concatenate([[0.0], np.cumsum(wl)[:-1]])
    total = float(wl.sum())
    # a level that has nodes both before and after it
    ok = np.arange(depth + 1)
    ok = ok[(ok >= 1) & (ok <= depth - 1)]
    bal = ok[(before[ok] >= BALANCE * total) & (before[ok] + wl[ok] <= (1 - BALANCE) * total)]
    cand = bal if bal.size else ok
    if not bal.size:                         # no balanced level: the middle one by weight
        cand = ok[[int(np.argmin(np.abs(before[ok] + 0.5 * wl[ok] - 0.5 * total)))]]
    lvl = int(cand[np.argmin(wl[cand])])
    # keep the nodes of that level that touch the next level
    rows = np.repeat(np.arange(sub.shape[0]), deg)
    touch = (lev[rows] == lvl) & (lev[sub.indices] == lvl + 1)
    sep = np.unique(rows[touch])
    return sep if sep.size else None
