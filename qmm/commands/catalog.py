"""``qmm catalog [NAME --out PATH [-n N] [--set KEY=VALUE ...]]``: the known classes.

Without NAME: list the classes of ``numeric.catalog`` (flexible or a rigid
control, planar or skew faces, grid or not, description, parameters with their
defaults).  With NAME and --out: write that class with its closed-form flexion
(N positions, with the exact velocities where the class has them) in the format
of the suffix (``numeric.export.write_sequence``: .npz, .obj, .gltf, .glb,
.fold, .gif).  Bad names or parameters: ``qmm: error: ...``, exit 2.
"""
from __future__ import annotations

import ast
import inspect


def add_parser(sub):
    p = sub.add_parser("catalog", help="list the known flexible classes (and rigid controls); write one to a file",
                       description="List the catalogue of known classes, or write one with its closed-form flexion.")
    p.add_argument("name", nargs="?", metavar="NAME", help="class to write (see the list without NAME)")
    p.add_argument("--out", "-o", metavar="PATH", help="output file: .npz, .obj, .gltf, .glb, .fold or .gif")
    p.add_argument("--positions", "-n", type=int, default=None, metavar="N", help="number of positions (default: the class's)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a generator parameter, e.g. --set rows=5 --set seed=3 (repeatable)")
    p.add_argument("--quiet", "-q", action="store_true", help="print nothing but errors when writing")
    p.set_defaults(run=run)
    return p


def _parameters(gen) -> str:
    out = []
    for name, par in inspect.signature(gen).parameters.items():
        out.append(name if par.default is inspect.Parameter.empty else f"{name}={par.default!r}")
    return ", ".join(out)


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text            # a plain string such as mode=rigid


def _list() -> int:
    from numeric import catalog
    rows = []
    for e in catalog.entries():
        faces = {True: "planar", False: "skew", None: "planar or skew"}[e.planar]
        rows.append((e.name, "flexible" if e.flexible else "rigid control", faces, "grid" if e.grid else "general"))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    for e, r in zip(catalog.entries(), rows):
        print("  ".join(r[i].ljust(w[i]) for i in range(4)) + "  " + e.description)
        print(" " * (sum(w) + 8) + f"parameters: {_parameters(e.generator)}")
    print(f"{len(rows)} classes; write one with: qmm catalog NAME --out FILE.npz (or .obj .gltf .glb .fold .gif)")
    return 0


def run(args) -> int:
    from ..errors import CommandError
    if args.name is None:
        if args.out or args.set or args.positions is not None:
            raise CommandError("--out, --set and --positions need a class NAME (qmm catalog lists them)")
        return _list()
    from numeric import catalog
    from numeric.export import check_sequence_path, write_sequence
    if args.name not in catalog.names():
        raise CommandError(f"unknown class {args.name!r}; known: {', '.join(catalog.names())}")
    if not args.out:
        raise CommandError("--out PATH is required to write a class")
    check_sequence_path(args.out)
    kw = {}
    for item in args.set:
        key, eq, val = item.partition("=")
        if not eq or not key.strip():
            raise CommandError(f"--set wants KEY=VALUE, got {item!r}")
        kw[key.strip()] = _value(val.strip())
    if args.positions is not None:
        if args.positions < 1:
            raise CommandError(f"--positions must be at least 1, got {args.positions}")
        kw["n_positions"] = args.positions
    seq = catalog.get(args.name, **kw)
    paths = write_sequence(args.out, seq)
    if args.quiet:
        return 0
    where = str(paths[0]) if len(paths) == 1 else f"{paths[0]} .. {paths[-1]} ({len(paths)} files)"
    kind = "flexible" if seq.meta.get("flexible", True) else "rigid control"
    print(f"qmm catalog: {args.name} ({kind}), {seq.n_positions} positions, {seq.n_vertices} vertices, "
          f"{seq.n_faces} faces -> {where}")
    return 0
