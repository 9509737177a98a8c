"""PyRigi framework of a quad mesh's body-hinge structure (for cross-checks).

Every face is a rigid body; as a bar-joint framework that is a bar between
every pair of vertices of a face (the six pairs of c_len (10)), so hinges are
the edges two faces share.  :func:`body_hinge_bars` gives the bars (plain
numpy, no PyRigi needed); :func:`body_hinge_framework` builds the
``pyrigi.Framework`` (PyRigi 1.x, an optional dependency: ``pip install
pyrigi``) with vertex ``i`` at ``V[i]``.

Planar faces: four coplanar points with six bars are *not* infinitesimally
rigid in space (a vertex may move normal to the plane to first order), so the
bar framework of a mesh with planar faces has spurious flexes beyond the
rigid-face motions (12) (measured: 9 for a generic planar 3x3 mesh, 12 for a
4x4 Miura-ori); its count corresponds to the plain matrix (13) of
``numeric.infinitesimal`` (``rigid_faces=False``).  With ``apex=True`` each
face also gets an apex vertex off its mean plane (centroid plus the mean edge
length along the normal) with bars to its four vertices: the face plus apex is
a rigid body even when planar, so that framework is the true body-hinge
structure and corresponds to ``rigid_faces=True`` ((13) plus the volume rows
(11)).  Apex vertices are numbered ``nV + f`` for face ``f``.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import validate_faces

__all__ = ["body_hinge_bars", "body_hinge_framework", "face_apexes"]

_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def body_hinge_bars(F) -> np.ndarray:
    """Bars (nB, 2) int, ``a < b``, sorted and unique: all vertex pairs within a face."""
    F = np.asarray(F, dtype=np.int64)
    B = np.concatenate([F[:, [i, j]] for i, j in _PAIRS])
    return np.unique(np.sort(B, axis=1), axis=0)


def face_apexes(V, F) -> np.ndarray:
    """Apex points (nF, 3): face centroid plus the mean edge length along the
    normal ``(q2 - q0) x (q3 - q1)`` (see the module docstring)."""
    Q = np.asarray(V, dtype=np.float64)[np.asarray(F)]
    n = np.cross(Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 1])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    L = np.linalg.norm(Q - np.roll(Q, -1, axis=1), axis=2).mean()
    return Q.mean(axis=1) + L * n


def body_hinge_framework(V, F, *, apex: bool = False):
    """The ``pyrigi.Framework`` of the mesh ``(V, F)``: vertices ``0..nV-1`` at
    ``V`` (floats), a bar per vertex pair within a face; ``apex=True`` adds a
    rigidifying apex per face (vertices ``nV..nV+nF-1``)."""
    try:
        from pyrigi import Framework, Graph
    except ImportError:
        raise MeshError("PyRigi is not installed (pip install pyrigi)") from None
    V = np.asarray(V, dtype=np.float64)
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"V must have shape (nV, 3), got {V.shape}")
    F = validate_faces(F, V.shape[0])
    bars = [(int(a), int(b)) for a, b in body_hinge_bars(F)]
    pts = {i: [float(x) for x in V[i]] for i in range(V.shape[0])}
    if apex:
        nV = V.shape[0]
        for f, A in enumerate(face_apexes(V, F)):
            pts[nV + f] = [float(x) for x in A]
            bars += [(int(q), nV + f) for q in F[f]]
    G = Graph(bars)
    G.add_nodes_from(range(len(pts)))
    return Framework(G, pts)
