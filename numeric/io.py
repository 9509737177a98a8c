"""Reading and writing mesh sequences (DESIGN.md section 3).

Formats
-------
- ``.npz`` with ``positions`` (N, nV, 3) (or ``V`` (nV, 3) for one position),
  ``faces`` (nF, 4), optional ``grid_shape`` (2,), ``velocities`` and
  ``accelerations`` (N, nV, 3).
- ``.obj``: one position per file, ``v x y z`` and ``f a b c d`` lines (quads
  kept, never triangulated; ``a/b/c`` index forms and negative indices are
  accepted).  A comment ``# qmm grid_shape ROWS COLS`` records the grid.
- ``.ply`` (ASCII or binary, as MeshLab, Blender or Open3D write it): one position, its
  ``vertex`` element's x, y, z and its ``face`` element's quads (read with the maintained
  ``plyfile`` package, the ``ply`` extra; no hand-written parser).
- a folder of ``.obj`` files (natural sort order of their names), or a list of
  paths, all with identical faces: one position each.

Writers never leave a partial file: they write to a temporary file in the
target folder and rename it into place (:func:`atomic_write`; the file gets
the umask's mode, or that of the file it replaces).  Commands check their
output paths before any work with :func:`check_output_path`.  Exact (rational) input is a JSON
format read by ``algebra`` (see ``algebra.exact_input``), not here.
"""
from __future__ import annotations

import os
import re
import shutil
import stat
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Iterable, Sequence, Union

import numpy as np

from .errors import MeshError
from .mesh import MeshSequence, QuadMesh, check_geometry, validate_faces

__all__ = ["read_sequence", "read_obj", "read_ply", "write_npz", "write_obj", "write_obj_folder",
           "read_npz", "write_text", "atomic_write", "check_output_path", "check_distinct_outputs",
           "writes_own_stdout"]

PathLike = Union[str, os.PathLike]


def _short(text: str, n: int = 60) -> str:
    """``text`` cut to ``n`` characters (error messages stay one short line)."""
    return text if len(text) <= n else text[:n - 3] + "..."


def _natural_key(p: Path):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", p.name)]


def _obj_lines(path: Path):
    """``(line number, stripped line)`` of an OBJ file, blank lines left out.

    What other tools write and the OBJ format allows: a UTF-8 byte-order mark, CRLF
    line ends, a backslash that continues a line on the next, and names or comments
    in another encoding than UTF-8 (kept as escapes: only the numbers are parsed).
    A NUL byte means a binary file."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if b"\x00" in data:
        raise MeshError(f"{path}: not a text .obj file")
    text = data.decode("utf-8-sig", errors="surrogateescape")
    pending, start = "", 0
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if line.endswith("\\"):
            start = start or lineno
            pending += line[:-1] + " "
            continue
        line, first = (pending + line).strip(), start or lineno
        pending, start = "", 0
        if line:
            yield first, line
    if pending.strip():
        yield start, pending.strip()


def read_obj(path: PathLike) -> QuadMesh:
    """Read one quad mesh from a Wavefront ``.obj`` file."""
    path = Path(path)
    V, F = [], []
    grid_shape = None
    for lineno, line in _obj_lines(path):
        if line.startswith("#"):
            m = re.match(r"#\s*qmm\s+grid_shape\s+(\d+)\s+(\d+)", line)
            if m:
                grid_shape = (int(m.group(1)), int(m.group(2)))
            continue
        tok = line.split("#", 1)[0].split()          # a comment may end any line
        if not tok:
            continue
        if tok[0] == "v":
            if len(tok) < 4:
                raise MeshError(f"{path}:{lineno}: vertex line needs 3 coordinates: {_short(repr(line))}")
            try:
                V.append([float(t) for t in tok[1:4]])
            except ValueError:
                raise MeshError(f"{path}:{lineno}: cannot parse vertex: {_short(repr(line))}") from None
        elif tok[0] == "f":
            idx = []
            for t in tok[1:]:
                head = t.split("/")[0]
                try:
                    k = int(head)
                except ValueError:
                    raise MeshError(f"{path}:{lineno}: cannot parse face index {_short(repr(t))}") from None
                if k == 0:
                    raise MeshError(f"{path}:{lineno}: face index 0 (obj indices start at 1)")
                idx.append(k - 1 if k > 0 else len(V) + k)
            if len(idx) != 4:
                raise MeshError(f"{path}:{lineno}: face with {len(idx)} vertices; only quads are supported")
            F.append(idx)
        # vn, vt, o, g, s, usemtl, mtllib ... are ignored
    if not V:
        raise MeshError(f"{path}: no vertices")
    if not F:
        raise MeshError(f"{path}: no faces")
    try:
        V, F = np.array(V), np.array(F, dtype=np.int64)
        check_geometry(V, validate_faces(F, V.shape[0], base=1), base=1)    # messages number as the file does
        return QuadMesh(V, F, grid_shape)
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None


def read_ply(path: PathLike) -> QuadMesh:
    """Read one quad mesh from a ``.ply`` file (``plyfile``; 0-based face indices)."""
    path = Path(path)
    try:
        from plyfile import PlyData
    except ImportError:
        raise MeshError(f"{path}: reading .ply needs the plyfile package "
                        f"(pip install 'quad-mesh-mechanisms[ply]')") from None
    try:
        ply = PlyData.read(str(path))
        names = [e.name for e in ply.elements]
        if "vertex" not in names or "face" not in names:
            raise MeshError(f"{path}: a .ply mesh needs 'vertex' and 'face' elements (has {names})")
        vert, face = ply["vertex"], ply["face"]
        V = np.stack([np.asarray(vert[c], dtype=np.float64) for c in "xyz"], axis=1)
        key = next((p.name for p in face.properties if p.name in ("vertex_indices", "vertex_index")), None)
        if key is None:
            raise MeshError(f"{path}: the face element has no vertex_indices list")
        lists = face[key]
    except MeshError:
        raise
    except Exception as exc:                 # plyfile raises PlyParseError, ValueError, KeyError, EOFError ...
        raise MeshError(f"{path}: not a readable .ply file ({_short(str(exc) or type(exc).__name__)})") from None
    sizes = sorted({len(f) for f in lists})
    if sizes != [4]:
        raise MeshError(f"{path}: faces of {sizes} vertices; only quads are supported")
    try:
        F = np.array([np.asarray(f, dtype=np.int64) for f in lists])
        check_geometry(V, validate_faces(F, V.shape[0]))
        return QuadMesh(V, F)
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None


def read_npz(path: PathLike) -> MeshSequence:
    """Read a sequence from ``.npz`` (see the module docstring)."""
    path = Path(path)
    if path.is_file() and not zipfile.is_zipfile(path):
        raise MeshError(f"{path}: not a readable .npz file (not a zip archive of arrays)")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise MeshError(f"{path}: not a readable .npz file ({exc})") from None
    if "positions" in data:
        P = data["positions"]
    elif "V" in data:
        P = data["V"][None]
    else:
        raise MeshError(f"{path}: no 'positions' array (keys: {sorted(data)})")
    if "faces" in data:
        F = data["faces"]
    elif "F" in data:
        F = data["F"]
    else:
        raise MeshError(f"{path}: no 'faces' array (keys: {sorted(data)})")
    gs = data.get("grid_shape")
    if gs is not None and np.asarray(gs).size == 0:
        gs = None
    try:
        return MeshSequence(P, F, None if gs is None else tuple(np.asarray(gs).ravel()),
                            velocities=data.get("velocities"), accelerations=data.get("accelerations"))
    except MeshError as exc:
        raise MeshError(f"{path}: {exc}") from None


def read_sequence(src: Union[PathLike, Sequence[PathLike]]) -> MeshSequence:
    """Read a :class:`MeshSequence` from an ``.npz``, one ``.obj``, a folder of
    ``.obj`` files, or a list of ``.obj`` paths."""
    if isinstance(src, (list, tuple)):
        paths = [Path(p) for p in src]
        if len(paths) == 1:
            return read_sequence(paths[0])
        for p in paths:
            if p.suffix.lower() != ".obj":
                raise MeshError(f"{p}: a list of inputs must be .obj files")
        return _stack_objs(paths)
    path = Path(src)
    if not path.exists():
        raise MeshError(f"{path}: no such file or folder")
    if path.is_dir():
        objs = sorted((p for p in path.iterdir() if p.suffix.lower() == ".obj"), key=_natural_key)
        if not objs:
            raise MeshError(f"{path}: folder holds no .obj file")
        return _stack_objs(objs)
    suf = path.suffix.lower()
    if suf == ".npz":
        return read_npz(path)
    if suf in (".obj", ".ply"):
        m = read_obj(path) if suf == ".obj" else read_ply(path)
        return MeshSequence(m.V[None], m.F, m.grid_shape)
    raise MeshError(f"{path}: unknown format {suf or '(no suffix)'!r} (expected .npz, .obj, .ply or a folder of .obj)")


def _oriented_quads(F) -> np.ndarray:
    """The faces as oriented cycles, each started at its smallest vertex, in sorted order: equal for
    two face lists that differ only in face order and starting vertex (what exporters may change)."""
    F = np.asarray(F)
    k = np.argmin(F, axis=1)
    R = np.stack([np.roll(f, -int(s)) for f, s in zip(F, k)]) if len(F) else F
    return R[np.lexsort(R.T[::-1])]


def _stack_objs(paths: Iterable[Path]) -> MeshSequence:
    meshes = [read_obj(p) for p in paths]
    F0 = meshes[0].F
    for p, m in zip(paths, meshes):
        if m.F.shape != F0.shape or not (np.array_equal(m.F, F0)
                                         or np.array_equal(_oriented_quads(m.F), _oriented_quads(F0))):
            raise MeshError(f"{p}: faces differ from those of {paths[0]} (mixed connectivity; face order and "
                            f"starting vertex may differ, the oriented quads may not)")
    gs = meshes[0].grid_shape
    return MeshSequence(np.stack([m.V for m in meshes]), F0, gs)


def _new_file_mode() -> int:
    """The mode a new file gets from ``open()``: ``0o666`` minus the umask.
    Read from /proc (Linux >= 4.7) where possible, so that the process umask is
    never changed, else by setting and restoring it."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: PathLike, writer) -> None:
    """Write ``path`` atomically: ``writer(tmp)`` fills a temporary file in the
    target folder, which is then renamed into place, so a reader never sees a
    partial file and a failed write leaves the old file untouched.

    The file gets the mode any other tool would give it: that of the file it
    replaces, else ``0o666`` minus the umask (``tempfile`` alone would leave
    0600).  Raises :class:`MeshError` if the folder does not exist."""
    path = Path(path)
    if _is_special_file(path):
        return _write_special(path, writer)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise MeshError(f"{path}: folder {folder} does not exist")
    if path.is_dir():
        raise MeshError(f"{path}: is a folder, not a file")
    try:
        mode = path.stat().st_mode & 0o7777
    except OSError:
        mode = _new_file_mode()
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-" + path.name, suffix=path.suffix)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _is_special_file(path: Path) -> bool:
    """Whether ``path`` exists (symbolic links followed) and is neither a regular file nor a folder: a
    device (/dev/null, /dev/full), a pipe (/dev/stdout in a pipeline, a FIFO) or a socket.  Renaming a
    temporary file onto it would replace the device node or link itself (as root: ``qmm certify ...
    --json /dev/full`` left a regular file at /dev/full and exited 0; user10)."""
    try:
        st = path.stat()
    except OSError:
        return False
    return not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)) or _is_descriptor_link(path)


def _is_descriptor_link(path: Path) -> bool:
    """Whether ``path`` is, or links through, an open descriptor's entry ``/proc/<pid>/fd/<n>``
    (/dev/stdout, /dev/fd/1, /proc/self/fd/1): its target may be a regular file (``... --json /dev/stdout >
    out.json``), but renaming onto the path would replace the link (/dev/stdout itself, as root), not
    write the file the descriptor has open."""
    return _descriptor_entry(path) is not None


def _descriptor_entry(path: Path):
    """``(pid, n)`` of the entry ``/proc/<pid>/fd/<n>`` that ``path`` is or links through, else None."""
    p = os.path.abspath(path)
    for _ in range(40):                                   # the kernel's own limit on a chain of links
        m = re.fullmatch(r"/proc/(\d+)/fd", os.path.realpath(os.path.dirname(p)))
        if m and os.path.basename(p).isdigit():
            return int(m.group(1)), int(os.path.basename(p))
        if not os.path.islink(p):
            return None
        p = os.path.join(os.path.dirname(p), os.readlink(p))
    return None


def writes_own_stdout(path: PathLike) -> bool:
    """Whether writing ``path`` writes this process's standard output (``/dev/stdout``, ``/dev/fd/1``,
    ``/proc/self/fd/1``, a link to one of them): :func:`atomic_write` then writes through descriptor 1, so
    a command line keeps its human-readable lines off it (qmm.cli)."""
    try:
        entry = _descriptor_entry(Path(path))
    except (OSError, ValueError):
        return False
    return entry == (os.getpid(), 1)


def _write_special(path: Path, writer) -> None:
    """``writer`` fills a temporary file (same name, in a private temporary folder), whose bytes are then
    written into the special file ``path`` itself (not atomic: a device or pipe has no old content to
    keep).  A write error (ENOSPC on /dev/full, a closed pipe) is a one-line :class:`MeshError`."""
    with tempfile.TemporaryDirectory(prefix=".qmm-special-") as d:
        tmp = os.path.join(d, path.name or "out")
        writer(tmp)
        entry = _descriptor_entry(path)
        try:
            if entry is not None and entry[0] == os.getpid():     # our own descriptor: write through it (its
                with open(tmp, "rb") as src:                       # offset, after what was printed to it)
                    data = src.read()
                for stream in (sys.stdout, sys.stderr):
                    stream.flush()
                view = memoryview(data)
                while view:
                    view = view[os.write(entry[1], view):]
            else:
                with open(tmp, "rb") as src, open(path, "wb") as dst:
                    shutil.copyfileobj(src, dst)
        except OSError as exc:
            raise MeshError(f"{path}: cannot write ({exc.strerror or exc})") from None


def _input_paths(inputs) -> set:
    """Resolved paths of every file (and folder) an input names: a folder
    input stands for itself and each ``.obj`` file in it."""
    out = set()
    if inputs is None:
        return out
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    for src in inputs:
        p = Path(src).resolve()
        out.add(p)
        if p.is_dir():
            out.update(q.resolve() for q in p.iterdir() if q.suffix.lower() == ".obj")
    return out


def check_output_path(path: PathLike, inputs=(), kind: str = "file", option: str = "--out") -> Path:
    """Check an output path before any work (DESIGN.md section 7); returns it.

    ``kind="file"``: ``path`` must not be a folder, its folder must exist and
    be writable.  ``kind="folder"``: ``path`` must not be a file; the nearest
    existing folder on its way must be writable (missing folders are
    created by the writer).  In both cases neither ``path`` nor (for a folder)
    anything in it may be one of ``inputs`` (files or folders of ``.obj``;
    resolved paths are compared, so ``./a.npz`` and ``a.npz`` are the same).
    Raises a one-line :class:`MeshError` naming ``option``."""
    if kind not in ("file", "folder"):
        raise ValueError(f"kind must be 'file' or 'folder', got {kind!r}")
    if path is None or str(path) == "":
        raise MeshError(f"{option}: empty output path")
    p = Path(path)
    target = p.resolve()
    ins = _input_paths(inputs)
    if kind == "file":
        if p.is_dir():
            raise MeshError(f"{option} {path}: is an existing folder (give a file name)")
        if _is_special_file(p):                 # a device or pipe: written in place (atomic_write)
            if not os.access(p, os.W_OK):
                raise MeshError(f"{option} {path}: is not writable")
            return p
        folder = target.parent
        if not folder.is_dir():
            raise MeshError(f"{option} {path}: folder {p.parent} does not exist")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise MeshError(f"{option} {path}: folder {p.parent} is not writable")
        _probe_writable(folder, f"{option} {path}")
        if target in ins:
            raise MeshError(f"{option} {path}: would overwrite the input (choose another output name)")
        return p
    if p.exists() and not p.is_dir():
        raise MeshError(f"{option} {path}: is an existing file, not a folder")
    base = target
    while not base.exists():
        base = base.parent
    if not base.is_dir():
        raise MeshError(f"{option} {path}: {base} is a file, cannot create a folder in it")
    if not os.access(base, os.W_OK | os.X_OK):
        raise MeshError(f"{option} {path}: folder {base} is not writable")
    _probe_writable(base, f"{option} {path}")
    clash = sorted(q for q in ins if q == target or target in q.parents)
    if clash:
        raise MeshError(f"{option} {path}: would write over the input {clash[0]}")
    return p


def _probe_writable(folder: Path, what: str) -> None:
    """A temporary file created and removed in ``folder``: ``os.access`` says yes to root for folders
    where writing fails (/proc, /sys, read-only mounts), and a pipeline's minutes of work would then
    end in the write's error (measured: ``qmm refine ... --out /proc/o.npz`` after the whole refinement)."""
    import tempfile
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".qmm-probe-"):
            pass
    except OSError as exc:
        raise MeshError(f"{what}: cannot write in folder {folder} (creating a test file there failed: "
                        f"{exc.strerror or exc})") from None


def check_distinct_outputs(paths, options) -> None:
    """One-line :class:`MeshError` if two output options name the same file."""
    seen = {}
    for path, opt in zip(paths, options):
        if path is None:
            continue
        r = Path(path).resolve()
        if r in seen:
            raise MeshError(f"{seen[r]} and {opt} name the same file {path}")
        seen[r] = opt


def write_text(path: PathLike, text: str) -> None:
    """Write a text file atomically (a report, a certificate)."""
    def writer(tmp):
        Path(tmp).write_text(text, encoding="utf-8")
    atomic_write(path, writer)


def write_npz(path: PathLike, seq: MeshSequence, **extra) -> None:
    """Write a sequence to ``.npz`` (atomic).  ``extra`` arrays are stored too."""
    data = {"positions": np.asarray(seq.positions), "faces": np.asarray(seq.faces)}
    if seq.grid_shape is not None:
        data["grid_shape"] = np.asarray(seq.grid_shape, dtype=np.int64)
    if seq.velocities is not None:
        data["velocities"] = np.asarray(seq.velocities)
    if seq.accelerations is not None:
        data["accelerations"] = np.asarray(seq.accelerations)
    data.update({k: np.asarray(v) for k, v in extra.items()})

    def writer(tmp):
        with open(tmp, "wb") as fh:
            np.savez(fh, **data)
    atomic_write(path, writer)


def _obj_text(V: np.ndarray, F: np.ndarray, grid_shape=None, comment: str = "") -> str:
    lines = []
    if comment:
        lines.append(f"# {comment}")
    if grid_shape is not None:
        lines.append(f"# qmm grid_shape {grid_shape[0]} {grid_shape[1]}")
    lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(V, dtype=float).tolist()]
    lines += ["f " + " ".join(str(int(i) + 1) for i in f) for f in np.asarray(F)]
    return "\n".join(lines) + "\n"


def write_obj(path: PathLike, mesh: QuadMesh, comment: str = "") -> None:
    """Write one position as ``.obj`` with its quads (atomic)."""
    text = _obj_text(mesh.V, mesh.F, mesh.grid_shape, comment)

    def writer(tmp):
        Path(tmp).write_text(text, encoding="utf-8")
    atomic_write(path, writer)


def write_obj_folder(folder: PathLike, seq: MeshSequence, stem: str = "position") -> list:
    """Write every position of ``seq`` as ``folder/stem_000.obj`` ...; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    width = max(3, len(str(seq.n_positions - 1)))
    paths = []
    for k in range(seq.n_positions):
        p = folder / f"{stem}_{k:0{width}d}.obj"
        write_obj(p, QuadMesh(seq.positions[k], seq.faces, seq.grid_shape), comment=f"position {k}")
        paths.append(p)
    return paths
