"""glTF 2.0 (``.gltf``, one JSON file with the buffer embedded) and GLB
(``.glb``, binary): a mesh sequence as one mesh with one morph target per
position and an animation over them, for Blender and three.js.

Layout (glTF 2.0 specification, sections 3.6-3.7 and 3.11):

- one node, one mesh, one triangle primitive: each quad ``(a, b, c, d)``
  becomes the triangles ``(a, b, c), (a, c, d)`` (glTF has no quads; the
  reader pairs them back).  ``POSITION`` is position 0 (float32).
- ``targets[k].POSITION`` = position k minus position 0, for every k (target 0
  is zero), names in ``mesh.extras.targetNames`` (read by Blender's importer
  as shape-key names).
- an animation ``flexion`` with one LINEAR sampler on the node's ``weights``:
  at time ``k / fps`` the weights are the k-th unit vector, so the animation
  plays position 0, 1, ..., N-1.
- ``asset.extras``: ``qmm_grid_shape`` when the mesh is a grid.

Every accessor of a vertex attribute carries ``min``/``max`` (required by the
specification for POSITION); buffer views are 4-byte aligned.  Coordinates are
float32 (about 7 significant digits): use ``.npz`` or ``.obj`` to keep the
float64 positions that a certificate needs.

Written with ``json`` and ``struct`` rather than a glTF library: pygltflib
(measured: it mirrors the JSON as dataclasses and leaves the buffers,
accessors, alignment and min/max to the caller) would save no code here and
would become a dependency of ``qmm export``; trimesh writes glTF scenes but no
morph-target animation.  The tests read the files back with pygltflib and, when
it is installed, the Khronos glTF-Validator, so the writer is checked by code
it shares nothing with.
"""
from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence
from ._files import atomic_write_bytes

__all__ = ["gltf_document", "write_gltf", "read_gltf", "DEFAULT_FPS"]

DEFAULT_FPS = 10.0
_FLOAT, _UINT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


def _triangles(F):
    F = np.asarray(F, dtype=np.uint32)
    return np.stack([F[:, [0, 1, 2]], F[:, [0, 2, 3]]], axis=1).reshape(-1, 3)


class _Buffer:
    """Accumulates 4-byte aligned buffer views and their accessors."""

    def __init__(self):
        self.blob = bytearray()
        self.views, self.accessors = [], []

    def add(self, array, component, kind, target=None, bounds=False) -> int:
        data = np.ascontiguousarray(array).tobytes()
        while len(self.blob) % 4:
            self.blob.append(0)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.blob += data
        self.views.append(view)
        count = array.shape[0]
        acc = {"bufferView": len(self.views) - 1, "componentType": component, "count": int(count), "type": kind}
        if bounds:
            a = np.asarray(array, dtype=np.float64).reshape(count, -1)
            acc["min"], acc["max"] = a.min(axis=0).tolist(), a.max(axis=0).tolist()
            if kind == "SCALAR" and component == _UINT:
                acc["min"], acc["max"] = [int(x) for x in acc["min"]], [int(x) for x in acc["max"]]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def gltf_document(seq: MeshSequence, fps: float = DEFAULT_FPS):
    """The glTF JSON (dict) and its binary buffer (bytes) for ``seq``."""
    if not (fps > 0):
        raise MeshError(f"fps must be positive, got {fps}")
    P = np.asarray(seq.positions, dtype=np.float64)
    N = P.shape[0]
    buf = _Buffer()
    idx = buf.add(_triangles(seq.faces).ravel(), _UINT, "SCALAR", _ELEMENT_ARRAY_BUFFER, bounds=True)
    pos = buf.add(P[0].astype(np.float32), _FLOAT, "VEC3", _ARRAY_BUFFER, bounds=True)
    targets = [{"POSITION": buf.add((P[k] - P[0]).astype(np.float32), _FLOAT, "VEC3", _ARRAY_BUFFER, bounds=True)}
               for k in range(N)]
    mesh = {"name": "qmm mesh", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "mode": 4,
                                                 "targets": targets}],
            "weights": [0.0] * N, "extras": {"targetNames": [f"position {k}" for k in range(N)]}}
    doc = {"asset": {"version": "2.0", "generator": "qmm (quad-mesh-mechanisms)"},
           "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "qmm mesh"}], "meshes": [mesh]}
    if seq.grid_shape is not None:
        doc["asset"]["extras"] = {"qmm_grid_shape": [int(x) for x in seq.grid_shape]}
    if N >= 2:
        times = (np.arange(N) / float(fps)).astype(np.float32)
        t = buf.add(times, _FLOAT, "SCALAR", bounds=True)
        w = buf.add(np.eye(N, dtype=np.float32).ravel(), _FLOAT, "SCALAR")
        doc["animations"] = [{"name": "flexion", "samplers": [{"input": t, "output": w, "interpolation": "LINEAR"}],
                              "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]
    doc["bufferViews"], doc["accessors"] = buf.views, buf.accessors
    doc["buffers"] = [{"byteLength": len(buf.blob)}]
    return doc, bytes(buf.blob)


def _glb(doc: dict, blob: bytes) -> bytes:
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    blob = blob + b"\0" * (-len(blob) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    return (struct.pack("<III", _GLB_MAGIC, 2, total) + struct.pack("<II", len(js), _JSON_CHUNK) + js
            + struct.pack("<II", len(blob), _BIN_CHUNK) + blob)


def write_gltf(path, seq: MeshSequence, fps: float = DEFAULT_FPS) -> Path:
    """Write ``.gltf`` (buffer as a base64 data URI) or ``.glb`` by the suffix (atomic)."""
    path = Path(path)
    doc, blob = gltf_document(seq, fps)
    suf = path.suffix.lower()
    if suf == ".glb":
        atomic_write_bytes(path, _glb(doc, blob))
    elif suf == ".gltf":
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
        atomic_write_bytes(path, json.dumps(doc, indent=1).encode("utf-8"))
    else:
        raise MeshError(f"{path}: a glTF file ends in .gltf or .glb")
    return path


def _load(path: Path):
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        _, _, total = struct.unpack_from("<III", raw, 0)
        n, kind = struct.unpack_from("<II", raw, 12)
        if kind != _JSON_CHUNK:
            raise MeshError(f"{path}: GLB without a JSON chunk first")
        doc = json.loads(raw[20:20 + n])
        blob = b""
        off = 20 + n
        if off + 8 <= total:
            m, kind = struct.unpack_from("<II", raw, off)
            blob = raw[off + 8:off + 8 + m] if kind == _BIN_CHUNK else b""
        return doc, blob
    doc = json.loads(raw.decode("utf-8"))
    uri = doc["buffers"][0].get("uri", "")
    if uri.startswith("data:"):
        return doc, base64.b64decode(uri.split(",", 1)[1])
    return doc, (path.parent / uri).read_bytes()


def _read_accessor(doc, blob, i):
    acc = doc["accessors"][i]
    view = doc["bufferViews"][acc["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3}[acc["type"]]
    dtype = {_FLOAT: np.float32, _UINT: np.uint32}[acc["componentType"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    a = np.frombuffer(blob, dtype=dtype, count=acc["count"] * width, offset=start)
    return a.reshape(acc["count"], width) if width > 1 else a


def read_gltf(path) -> MeshSequence:
    """Read a file written by :func:`write_gltf`: positions (float32 precision)
    from the base POSITION plus each morph target, quads from triangle pairs."""
    path = Path(path)
    try:
        doc, blob = _load(path)
        prim = doc["meshes"][0]["primitives"][0]
        base = _read_accessor(doc, blob, prim["attributes"]["POSITION"]).astype(np.float64)
        tri = _read_accessor(doc, blob, prim["indices"]).reshape(-1, 6).astype(np.int64)
        targets = prim.get("targets") or [{"POSITION": None}]
        P = np.stack([base if t["POSITION"] is None else base + _read_accessor(doc, blob, t["POSITION"])
                      for t in targets])
    except (OSError, KeyError, IndexError, ValueError, struct.error) as exc:
        raise MeshError(f"{path}: not a glTF file written by qmm ({exc})") from None
    if not (np.array_equal(tri[:, 0], tri[:, 3]) and np.array_equal(tri[:, 2], tri[:, 4])):
        raise MeshError(f"{path}: triangles do not pair into quads (a, b, c), (a, c, d)")
    F = tri[:, [0, 1, 2, 5]]
    gs = (doc.get("asset", {}).get("extras") or {}).get("qmm_grid_shape")
    return MeshSequence(P, F, tuple(gs) if gs else None)
