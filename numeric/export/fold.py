"""FOLD files (``.fold``): read and write a mesh sequence.

FOLD is the JSON format of Origami Simulator and the FOLD toolkit
(https://github.com/edemaine/fold, ``doc/spec.md``, file_spec 1.1).  Written
here:

- the key frame (frame 0) at the top level: ``vertices_coords`` of position 0,
  ``faces_vertices`` (the quads, in their orientation), ``edges_vertices``,
  ``edges_assignment`` ("B" boundary, "M" mountain, "V" valley, "F" flat, from
  position 0) and ``edges_foldAngle`` (degrees, see ``numeric.export.edges``);
- ``file_frames``: positions 1..N-1, each with ``frame_parent: 0``,
  ``frame_inherit: true``, its own ``vertices_coords``, ``edges_foldAngle``
  and ``edges_assignment``;
- custom keys ``qmm:grid_shape`` (when the mesh is a grid) -- the spec's
  namespaced extension mechanism.

:func:`read_fold` accepts any FOLD file whose frames carry 3D (or 2D)
``vertices_coords`` and whose key frame has quad ``faces_vertices``; frames
that inherit their coordinates from the key frame repeat it.  Vertex numbers
in FOLD are 0-based.  The library measured: the FOLD toolkit is JavaScript
(no Python package on PyPI reads or writes ``file_frames``), and the format
is plain JSON, so the standard ``json`` module does the work.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence
from ._files import atomic_write_bytes
from .edges import FLAT_DEGREES, edge_fold_angles, mesh_edges

__all__ = ["fold_dict", "write_fold", "read_fold", "sequence_from_fold"]

FILE_SPEC = 1.1


def _assignment(angles, EF):
    a = np.where(angles > FLAT_DEGREES, "V", np.where(angles < -FLAT_DEGREES, "M", "F"))
    a[EF[:, 1] < 0] = "B"
    return a.tolist()


def fold_dict(seq: MeshSequence, title: str = "") -> dict:
    """The FOLD object (a dict ready for ``json.dump``) of a sequence."""
    P, F = np.asarray(seq.positions), np.asarray(seq.faces)
    E, EF = mesh_edges(F)
    ang = [edge_fold_angles(P[k], F, E, EF) for k in range(P.shape[0])]
    d = {"file_spec": FILE_SPEC, "file_creator": "qmm (quad-mesh-mechanisms)",
         "file_classes": ["singleModel", "animation"] if P.shape[0] > 1 else ["singleModel"],
         "frame_title": title or "position 0",
         "frame_classes": ["foldedForm"], "frame_attributes": ["3D", "manifold", "orientable"],
         "vertices_coords": P[0].tolist(), "faces_vertices": F.tolist(),
         "edges_vertices": E.tolist(), "edges_assignment": _assignment(ang[0], EF),
         "edges_foldAngle": ang[0].tolist()}
    if seq.grid_shape is not None:
        d["qmm:grid_shape"] = [int(x) for x in seq.grid_shape]
    d["file_frames"] = [{"frame_title": f"position {k}", "frame_parent": 0, "frame_inherit": True,
                         "frame_classes": ["foldedForm"], "vertices_coords": P[k].tolist(),
                         "edges_foldAngle": ang[k].tolist(), "edges_assignment": _assignment(ang[k], EF)}
                        for k in range(1, P.shape[0])]
    return d


def write_fold(path, seq: MeshSequence, title: str = "") -> Path:
    """Write ``seq`` as one ``.fold`` file (atomic); returns the path."""
    text = json.dumps(fold_dict(seq, title), separators=(",", ":"), allow_nan=False)
    atomic_write_bytes(path, text.encode("utf-8"))
    return Path(path)


def _coords(frame, where, nV=None):
    try:
        X = np.asarray(frame["vertices_coords"], dtype=np.float64)
    except (TypeError, ValueError):
        raise MeshError(f"{where}: vertices_coords is not a rectangular numeric array") from None
    if X.ndim != 2 or X.shape[1] not in (2, 3):
        raise MeshError(f"{where}: vertices_coords must be [x, y, z] (or [x, y]) per vertex, got shape {X.shape}")
    if X.shape[1] == 2:
        X = np.concatenate([X, np.zeros((X.shape[0], 1))], axis=1)
    if nV is not None and X.shape[0] != nV:
        raise MeshError(f"{where}: {X.shape[0]} vertices, the key frame has {nV}")
    return X


def sequence_from_fold(d: dict, where: str = "FOLD") -> MeshSequence:
    """A :class:`MeshSequence` from a FOLD object (key frame plus ``file_frames``)."""
    if not isinstance(d, dict) or "vertices_coords" not in d:
        raise MeshError(f"{where}: no vertices_coords in the key frame")
    faces = d.get("faces_vertices")
    if not faces:
        raise MeshError(f"{where}: no faces_vertices in the key frame")
    sizes = {len(f) for f in faces}
    if sizes != {4}:
        raise MeshError(f"{where}: faces_vertices must be quads, got faces of {sorted(sizes)} vertices")
    X0 = _coords(d, where)
    P = [X0]
    for i, fr in enumerate(d.get("file_frames") or [], 1):
        if not isinstance(fr, dict):
            raise MeshError(f"{where}: file_frames[{i - 1}] is not an object")
        if "faces_vertices" in fr and fr["faces_vertices"] != faces:
            raise MeshError(f"{where}: frame {i} has other faces_vertices (mixed connectivity)")
        P.append(_coords(fr, f"{where} frame {i}", X0.shape[0]) if "vertices_coords" in fr else X0)
    gs = d.get("qmm:grid_shape")
    try:
        return MeshSequence(np.stack(P), np.asarray(faces, dtype=np.int64), tuple(gs) if gs else None)
    except MeshError as exc:
        raise MeshError(f"{where}: {exc}") from None


def read_fold(path) -> MeshSequence:
    """Read a ``.fold`` file (see :func:`sequence_from_fold`)."""
    path = Path(path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MeshError(f"{path}: not a JSON (FOLD) file ({exc})") from None
    return sequence_from_fold(d, str(path))
