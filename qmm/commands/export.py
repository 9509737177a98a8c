"""``qmm export INPUT --to {npz,obj,gltf,glb,fold,gif} --out PATH``.

INPUT is what ``numeric.io.read_sequence`` reads (.npz, .obj, a folder or list
of .obj) or a ``.fold`` / ``.gltf`` / ``.glb`` file (``numeric.export``
readers).  OBJ writes one file per position: ``--out NAME.obj`` gives
``NAME_000.obj`` ... (or NAME.obj for one position), ``--out DIR`` a folder
of ``position_000.obj`` ...  The other formats write one file whose suffix must
match --to.  The input is never overwritten.
"""
from __future__ import annotations

from pathlib import Path


def add_parser(sub):
    p = sub.add_parser("export", help="write a mesh sequence as OBJ, glTF/GLB (morph-target animation), FOLD or GIF",
                       description="Convert a mesh sequence to the formats of the field's tools.")
    p.add_argument("input", nargs="+", help=".npz, .obj, folder or list of .obj, .fold, .gltf or .glb")
    p.add_argument("--to", required=True, choices=["npz", "obj", "gltf", "glb", "fold", "gif"], help="output format")
    p.add_argument("--out", "-o", required=True, metavar="PATH", help="output file (or folder for obj)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors")
    p.set_defaults(run=run)
    return p


def _obj_names(out: Path) -> list:
    """Files an OBJ export to ``out`` may write (NAME_000.obj ... for any N)."""
    return list(out.parent.glob(f"{out.stem}_[0-9]*.obj"))


def run(args) -> int:
    from ..errors import CommandError
    from numeric.export import check_sequence_path, read_any, write_obj_sequence, write_sequence
    out = Path(args.out)
    suf = out.suffix.lower()
    if args.to != "obj" and suf != "." + args.to:
        raise CommandError(f"{out}: --to {args.to} writes a .{args.to} file")
    if args.to == "obj" and suf not in (".obj", ""):
        raise CommandError(f"{out}: --to obj writes NAME.obj files or a folder")
    from numeric.io import check_output_path
    if suf:
        check_sequence_path(out)
    check_output_path(out, args.input, kind="file" if suf else "folder", option="--out")
    ins = {Path(p).resolve() for p in args.input}
    if args.to == "obj" and suf == ".obj" and any(t.resolve() in ins for t in _obj_names(out)):
        raise CommandError(f"{out}: would overwrite the input; choose another output")
    seq = read_any(args.input)
    paths = write_obj_sequence(out, seq) if args.to == "obj" else write_sequence(out, seq)
    if not args.quiet:
        where = str(paths[0]) if len(paths) == 1 else f"{paths[0]} .. {paths[-1]} ({len(paths)} files)"
        print(f"qmm export: {seq.n_positions} positions, {seq.n_vertices} vertices, {seq.n_faces} faces -> "
              f"{args.to}: {where}")
    return 0
