"""Input checks and the 3x3 submeshes of a regular quad mesh (Prop. 2.2).

``algebra`` takes plain arrays and checks them itself (it shares no code with
``numeric``).  A 3x3 submesh is a central face whose four vertices are
interior vertices of valence 4, together with its eight neighbouring faces;
its 16 vertices are returned in the local order of ``algebra.bricard``
(``Q[a][b]`` at index ``4a + b``, central face ``Q11 Q12 Q22 Q21`` in the
mesh's orientation).  Prop. 2.2 (a regular mesh is flexible iff all its 3x3
submeshes are) needs every interior vertex to have valence 4.

Without a stated ``grid_shape``, :func:`infer_grid` recovers the grid of a
quad mesh from its connectivity alone (any vertex and face order, any
rotation or reflection of the grid), so that submeshes get grid origins.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from .errors import AlgebraInputError
from .tolerances import COORDINATE_MAX, DEGENERATE_REL

__all__ = ["check_faces", "check_positions", "check_mesh_sequence", "as_real_array", "Submeshes", "find_submeshes", "infer_grid",
           "interior_vertices",
           "vertex_one_rings"]


def check_faces(faces, n_vertices: int) -> np.ndarray:
    """Faces as (nF, 4) int64 after checking shape, indices, repeated
    vertices, orientation and manifoldness (one-line errors)."""
    try:
        F = np.asarray(faces)
    except Exception:
        raise AlgebraInputError("faces are not a rectangular array") from None
    if F.dtype == object or F.ndim != 2:
        raise AlgebraInputError(f"faces must have shape (nF, 4), got {getattr(F, 'shape', '?')}")
    if F.shape[1] != 4:
        raise AlgebraInputError(f"faces must be quads: got {F.shape[1]} vertices per face")
    if F.shape[0] == 0:
        raise AlgebraInputError("mesh has no faces")
    if not np.issubdtype(F.dtype, np.integer):
        if np.issubdtype(F.dtype, np.floating) and np.isfinite(F).all() and (F == np.round(F)).all():
            F = F.astype(np.int64)
        else:
            raise AlgebraInputError(f"faces must be integer vertex indices, got {F.dtype}")
    F = F.astype(np.int64)
    if F.min() < 0 or F.max() >= n_vertices:
        f = int(np.flatnonzero((F < 0).any(1) | (F >= n_vertices).any(1))[0])
        raise AlgebraInputError(f"face {f} has a vertex index outside 0..{n_vertices - 1}")
    s = np.sort(F, axis=1)
    rep = np.flatnonzero((s[:, 1:] == s[:, :-1]).any(1))
    if rep.size:
        raise AlgebraInputError(f"face {int(rep[0])} repeats a vertex: {F[rep[0]].tolist()}")
    a = F.ravel()
    b = np.roll(F, -1, axis=1).ravel()
    key = a * n_vertices + b
    order = np.argsort(key, kind="stable")
    ks = key[order]
    dup = np.flatnonzero(ks[1:] == ks[:-1])
    if dup.size:
        k = order[dup[0]]
        raise AlgebraInputError(f"inconsistent orientation: edge ({a[k]}, {b[k]}) is traversed in the "
                                f"same direction by two faces")
    und = np.sort(np.stack([a, b], 1), axis=1)
    _, cnt = np.unique(und[:, 0] * n_vertices + und[:, 1], return_counts=True)
    if cnt.max() > 2:
        raise AlgebraInputError("non-manifold mesh: an edge is shared by more than two faces")
    return F


def as_real_array(x, name: str) -> np.ndarray:
    """``x`` as a float64 array; complex, text, bytes and booleans are errors (numpy
    would drop imaginary parts, parse strings as numbers, or read booleans as 0/1)."""
    try:
        A = np.asarray(x)
    except Exception:
        raise AlgebraInputError(f"{name} are not a rectangular numeric array") from None
    if A.dtype.kind in "cUSbMmV":
        raise AlgebraInputError(f"{name} must be real numbers, got an array of {A.dtype}")
    try:
        return A.astype(np.float64)
    except (TypeError, ValueError, OverflowError):
        raise AlgebraInputError(f"{name} are not a numeric array") from None


def check_positions(positions, faces: np.ndarray) -> np.ndarray:
    """Positions as (N, nV, 3) float64; NaN/inf, zero-length edges and
    degenerate faces (collinear corner triangles) are errors."""
    P = as_real_array(positions, "positions")
    if P.ndim == 2:
        P = P[None]
    if P.ndim != 3 or P.shape[2] != 3 or P.shape[0] == 0:
        raise AlgebraInputError(f"positions must have shape (N, nV, 3), got {P.shape}")
    if not np.isfinite(P).all():
        k, i, _ = np.argwhere(~np.isfinite(P))[0]
        raise AlgebraInputError(f"position {k}, vertex {i}: NaN or inf coordinate")
    if np.abs(P).max() > COORDINATE_MAX:
        raise AlgebraInputError(f"positions reach {np.abs(P).max():.1e}: beyond {COORDINATE_MAX:.0e} squared "
                                f"lengths overflow binary64 (rescale the mesh)")
    Q = P[:, faces]                       # (N, nF, 4, 3)
    e = np.roll(Q, -1, axis=2) - Q
    el = np.linalg.norm(e, axis=3)
    scale = np.abs(P).max(axis=(1, 2), keepdims=True)[..., 0]     # the user's unit: no absolute floor
    tiny = el <= DEGENERATE_REL * scale[:, :, None]
    if tiny.any():
        k, f, j = np.argwhere(tiny)[0]
        raise AlgebraInputError(f"position {k}: zero-length edge ({faces[f, j]}, {faces[f, (j + 1) % 4]}) "
                                f"in face {f}")
    cr = np.linalg.norm(np.cross(e, -np.roll(e, 1, axis=2)), axis=3)  # corner triangle areas x2
    lp = el * np.roll(el, 1, axis=2)
    deg = cr <= DEGENERATE_REL * lp
    if deg.any():
        k, f, j = np.argwhere(deg)[0]
        raise AlgebraInputError(f"position {k}: degenerate face {f} (its corner at vertex {faces[f, j]} "
                                f"has collinear edges)")
    return P



def check_mesh_sequence(positions, faces):
    """``(P, F)``: positions (N, nV, 3) float64 (one position (nV, 3) becomes N = 1) and faces
    (nF, 4) int64, checked by :func:`as_real_array`, :func:`check_faces` and
    :func:`check_positions` (one-line :class:`AlgebraInputError`); the one input check of the
    certificate and the collision check."""
    P = as_real_array(positions, "positions")
    if P.ndim == 2:
        P = P[None]
    if P.ndim != 3:
        raise AlgebraInputError(f"positions must have shape (N, nV, 3), got {P.shape}")
    F = check_faces(faces, P.shape[1])
    return check_positions(P, F), F

def interior_vertices(F: np.ndarray, n_vertices: int):
    """``(interior_mask, valence)``: vertices on no boundary edge, and the
    number of faces at each vertex."""
    a = F.ravel()
    b = np.roll(F, -1, axis=1).ravel()
    und = np.sort(np.stack([a, b], 1), axis=1)
    keys, cnt = np.unique(und[:, 0] * n_vertices + und[:, 1], return_counts=True)
    bkeys = keys[cnt == 1]
    boundary = np.zeros(n_vertices, dtype=bool)
    boundary[bkeys // n_vertices] = True
    boundary[bkeys % n_vertices] = True
    valence = np.bincount(F.ravel(), minlength=n_vertices)
    used = valence > 0
    return used & ~boundary, valence


@dataclass(frozen=True)
class Submeshes:
    """The 3x3 submeshes of a mesh.

    ``index`` : (nS, 16) int, mesh vertex of local vertex ``4a + b``;
    ``central_face`` : (nS,) int; ``origin`` : (nS, 2) int, for a grid mesh
    (stated ``grid_shape`` or :func:`infer_grid`) the grid position ``(i, j)``
    of local vertex ``Q[0][0]`` (else ``(central_face, -1)``);
    ``n_interior`` : number of interior vertices; ``grid_vertices`` : the grid
    (rows, cols) of mesh vertices, or None."""

    index: np.ndarray
    central_face: np.ndarray
    origin: np.ndarray
    n_interior: int
    grid_shape: Optional[tuple]
    grid_vertices: Optional[np.ndarray] = None   # (rows, cols): mesh vertex at grid position (i, j)

    def __len__(self):
        return int(self.index.shape[0])


def _other_neighbour(face, p, q):
    """The neighbour of ``p`` in the quad ``face`` (a list) other than ``q``."""
    k = face.index(p)
    a, b = face[(k + 1) % 4], face[(k - 1) % 4]
    return b if a == q else a


def infer_grid(faces, n_vertices: int) -> Optional[np.ndarray]:
    """The vertex grid of a quad mesh from its connectivity alone, or ``None``.

    A mesh is a grid when its faces form a ``rows x cols`` rectangle of quads:
    every vertex is used, lies in at most 4 faces, and the faces can be laid
    out so that face ``(i, j)`` has the grid vertices ``(i, j), (i, j+1),
    (i+1, j+1), (i+1, j)``.  The walk starts at the corner (a vertex of one
    face) of smallest index, runs along one side through the faces across
    edges, then row by row, and checks at the end that every face was met
    once and every vertex got one grid position.  Returns ``G`` (rows, cols)
    int with ``G[i, j]`` the mesh vertex at grid position ``(i, j)``
    (``rows``, ``cols`` counting vertices).  The result is one of the grid's
    eight symmetries (the side walked first is the one towards the smaller
    neighbour index of the corner)."""
    F = np.asarray(faces)
    if F.ndim != 2 or F.shape[1] != 4 or F.shape[0] == 0:
        return None
    count = np.bincount(F.ravel(), minlength=n_vertices)
    if count.size != n_vertices or (count == 0).any() or (count > 4).any():
        return None
    corners = np.flatnonzero(count == 1)
    if corners.size != 4:
        return None
    FL = F.tolist()
    across = {}
    for fi, f in enumerate(FL):
        for k in range(4):
            across.setdefault(frozenset((f[k], f[(k + 1) % 4])), []).append(fi)

    def next_face(fi, u, v):
        other = [g for g in across.get(frozenset((u, v)), ()) if g != fi]
        return other[0] if other else None

    c0 = int(corners[0])
    f0 = int(np.flatnonzero((F == c0).any(1))[0])
    k = FL[f0].index(c0)
    a, b = sorted((FL[f0][(k + 1) % 4], FL[f0][(k - 1) % 4]))
    top = [c0, a]                                   # grid row 0
    below = [b, _other_neighbour(FL[f0], a, c0)]    # grid row 1
    row_faces = [f0]
    while True:                                     # walk along row 0 of faces
        g = next_face(row_faces[-1], top[-1], below[-1])
        if g is None:
            break
        if g in row_faces:
            return None
        top.append(_other_neighbour(FL[g], top[-1], below[-1]))
        below.append(_other_neighbour(FL[g], below[-1], top[-2]))
        row_faces.append(g)
    rows_v, used = [top, below], set(row_faces)
    while True:                                     # the rows below
        up = rows_v[-1]
        nxt = [next_face(f, up[j], up[j + 1]) for j, f in enumerate(row_faces)]
        if all(g is None for g in nxt):
            break
        if any(g is None for g in nxt) or used.intersection(nxt) or len(set(nxt)) != len(nxt):
            return None
        new = []
        for j, g in enumerate(nxt):
            left = _other_neighbour(FL[g], up[j], up[j + 1])
            if j == 0:
                new.append(left)
            elif new[j] != left:
                return None
            new.append(_other_neighbour(FL[g], up[j + 1], up[j]))
        used.update(nxt)
        rows_v.append(new)
        row_faces = nxt
    G = np.array(rows_v, dtype=np.int64)
    if len(used) != F.shape[0] or G.size != n_vertices or np.unique(G).size != n_vertices:
        return None
    quads = np.stack([G[:-1, :-1], G[:-1, 1:], G[1:, 1:], G[1:, :-1]], -1).reshape(-1, 4)
    if not np.array_equal(np.unique(np.sort(quads, 1), axis=0), np.unique(np.sort(F, 1), axis=0)):
        return None
    return G


def _rotated_to_min(Q):
    """Each row of the int array ``Q`` (n, k) rotated to start at its (first) smallest entry, as tuples:
    ``tuple(np.roll(q, -argmin(q)))`` of every row in one gather."""
    Q = np.asarray(Q)
    k = Q.shape[1]
    start = np.argmin(Q, axis=1)
    rolled = Q[np.arange(Q.shape[0])[:, None], (np.arange(k)[None, :] + start[:, None]) % k]
    return [tuple(r) for r in rolled.tolist()]


def _grid_submeshes(F, G):
    rows, cols = G.shape
    if rows < 4 or cols < 4:
        return np.zeros((0, 16), np.int64), np.zeros(0, np.int64), np.zeros((0, 2), np.int64)
    i, j = np.meshgrid(np.arange(rows - 3), np.arange(cols - 3), indexing="ij")
    i = i.ravel()
    j = j.ravel()
    a, b = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    idx = G[i[:, None] + a.ravel()[None], j[:, None] + b.ravel()[None]]
    # the orientation of the grid decides which way the local grid runs
    c = idx[:, [5, 6, 10, 9]]
    fkey = {f: n for n, f in enumerate(_rotated_to_min(F))}
    if _rotated_to_min(c[:1])[0] in fkey:
        cf = [fkey[x] for x in _rotated_to_min(c)]
    else:   # faces run the other way: mirror the local grid (swap a and b)
        idx = idx.reshape(-1, 4, 4).transpose(0, 2, 1).reshape(-1, 16)
        c = idx[:, [5, 6, 10, 9]]
        try:
            cf = [fkey[x] for x in _rotated_to_min(c)]
        except KeyError:
            raise AlgebraInputError("faces do not match grid_shape") from None
    return idx, np.asarray(cf, np.int64), np.stack([i, j], 1)


def find_submeshes(faces, n_vertices: int, grid_shape=None, require_regular: bool = True) -> Submeshes:
    """All 3x3 submeshes (see the module docstring).

    Raises :class:`AlgebraInputError` if ``require_regular`` and an interior
    vertex has valence other than 4."""
    F = check_faces(faces, n_vertices)
    interior, valence = interior_vertices(F, n_vertices)
    if require_regular:
        bad = np.flatnonzero(interior & (valence != 4))
        if bad.size:
            raise AlgebraInputError(
                f"vertex {int(bad[0])} is interior with valence {int(valence[bad[0]])}: 3x3 submeshes and "
                f"Prop. 2.2 need a regular mesh (every interior vertex of valence 4)")
    if grid_shape is not None:
        try:
            gs = tuple(int(x) for x in np.asarray(grid_shape, dtype=object).ravel()
                       if float(x) == int(x))
        except (TypeError, ValueError, OverflowError):
            raise AlgebraInputError(f"grid_shape must be two integers (rows, cols), got {grid_shape!r}") from None
        if len(gs) != 2 or min(gs) < 2:
            raise AlgebraInputError(f"grid_shape must be two integers (rows, cols) >= 2, got {grid_shape!r}")
        if gs[0] * gs[1] != n_vertices:
            raise AlgebraInputError(f"grid_shape {grid_shape} does not match {n_vertices} vertices")
        G = np.arange(n_vertices, dtype=np.int64).reshape(gs)
    else:
        G = infer_grid(F, n_vertices)
    if G is not None:
        idx, cf, org = _grid_submeshes(F, G)
        return Submeshes(idx, cf, org, int(interior.sum()), tuple(int(x) for x in G.shape), G)
    central = np.flatnonzero(interior[F].all(axis=1) & (valence[F] == 4).all(axis=1))
    nS = central.size
    idx = np.zeros((nS, 16), np.int64)
    if nS:
        a = F.ravel()
        b = np.roll(F, -1, axis=1).ravel()
        key = a * n_vertices + b
        order = np.argsort(key)
        skey = key[order]

        def lookup(x, y):
            k = x * n_vertices + y
            pos = np.searchsorted(skey, k)
            pos = np.minimum(pos, skey.size - 1)
            ok = skey[pos] == k
            if not ok.all():
                raise AlgebraInputError("mesh connectivity around a 3x3 submesh is not a regular grid")
            he = order[pos]
            return he // 4, he % 4          # face, slot of x in it

        C = F[central]                       # (nS, 4): c0..c3
        s = np.zeros((nS, 4), np.int64)
        t = np.zeros((nS, 4), np.int64)
        corner = np.zeros((nS, 4), np.int64)
        mid = np.zeros((nS, 4), np.int64)
        for k in range(4):
            f, slot = lookup(C[:, (k + 1) % 4], C[:, k])       # side face holds c_{k+1} -> c_k
            s[:, k] = F[f, (slot + 2) % 4]
            t[:, k] = F[f, (slot + 3) % 4]
        for k in range(4):
            f, slot = lookup(s[:, k], C[:, k])                  # corner face holds s_k -> c_k
            mid[:, k] = F[f, (slot + 2) % 4]
            corner[:, k] = F[f, (slot + 3) % 4]
        if not np.array_equal(mid, np.roll(t, 1, axis=1)):
            raise AlgebraInputError("mesh connectivity around a 3x3 submesh is not a regular grid")
        # local positions (see the derivation in the module docstring of algebra.bricard)
        L = {5: C[:, 0], 6: C[:, 1], 10: C[:, 2], 9: C[:, 3],
             1: s[:, 0], 2: t[:, 0], 7: s[:, 1], 11: t[:, 1],
             14: s[:, 2], 13: t[:, 2], 8: s[:, 3], 4: t[:, 3],
             0: corner[:, 0], 3: corner[:, 1], 15: corner[:, 2], 12: corner[:, 3]}
        for q, col in L.items():
            idx[:, q] = col
        srt = np.sort(idx, axis=1)
        if (srt[:, 1:] == srt[:, :-1]).any():
            raise AlgebraInputError("a 3x3 submesh has repeated vertices (the mesh closes up too tightly)")
    org = np.stack([central, -np.ones_like(central)], 1)
    return Submeshes(idx, central.astype(np.int64), org, int(interior.sum()), None)


def vertex_one_rings(F, n_vertices, vertices=None):
    """One-rings (combinatorics only) of valence-4 vertices: ``{p: (q, f)}`` with the neighbours
    ``q`` (4,) and faces ``f`` (4,) in cyclic order, ``f[k]`` having
    ``nxt = q[k]`` and ``prv = q[k+1]`` at ``p`` (so ``q[k+2]`` is opposite
    ``q[k]``).  Vertices whose faces do not close around them are left out."""
    F = np.asarray(F)
    he = {}
    first = {}
    for fi, face in enumerate(F.tolist()):
        for s in range(4):
            he[(face[s], face[(s + 1) % 4])] = (fi, s)
            first.setdefault(face[s], (fi, s))
    valence = np.bincount(F.ravel(), minlength=n_vertices)
    todo = range(n_vertices) if vertices is None else vertices
    out = {}
    for p in todo:
        p = int(p)
        if valence[p] != 4 or p not in first:
            continue
        fi, s = first[p]
        qs, fs = [], []
        for _ in range(4):
            face = F[fi]
            prv = int(face[(s - 1) % 4])
            qs.append(int(face[(s + 1) % 4]))
            fs.append(int(fi))
            if (p, prv) not in he:
                break
            fi, s = he[(p, prv)]
        if len(fs) == 4 and fi == fs[0] and len(set(qs)) == 4:
            out[p] = (qs, fs)
    return out
