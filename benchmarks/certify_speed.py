"""CPU and wall time of one certificate of the 441-vertex benchmark mesh (issue 12 / kern4).

Run:  python3 benchmarks/certify_speed.py [--tree PATH] [--repeat 3] [--markdown]
      python3 benchmarks/certify_speed.py --sizes [--before PATH] [--rounds 3] [--markdown]

The mesh is benchmarks/certify.py's last row: a 20 x 20-face translational net
(``numeric.catalog``, seed 3), N = 20 positions with velocities, certified by
``algebra.certificate.certify_sequence`` at the default tolerance.  Reported: a
first call in a fresh process (``--repeat`` fresh processes, best: what one ``qmm
certify`` pays) and the best of ``--repeat`` calls after a warm-up in one process,
each as CPU seconds (``time.process_time``: user + system) and wall seconds, with
the minor page faults of the call (``ru_minflt``) and the verdict.  ``--tree``
imports ``algebra`` and ``numeric`` from another checkout (before/after tables).
Target: <= 1 s CPU (benchmarks/certify.py's docstring).

``--sizes`` (issue 12 item 1, notes/cert6.md): the certificate at the sizes of
Table 1's rows (:data:`SIZES`: 3x3 faces at N = 4 / 11 / 20, 6x6 faces at
N = 20, 7x7 and 13x13 vertices at N = 4, 21x21 vertices at N = 5; catalogue
meshes with velocities, as the pipelines certify them), CPU ms per call, the
best of ``--repeat`` calls after one warm-up call in one process.  With
``--before PATH`` the same is run from another checkout too, the two trees
alternating (``--rounds`` rounds, each a fresh process per tree; per size the
least CPU over all rounds), so both see the same load; verdicts and defects are
printed beside the times.

``--sizes --calls FILE`` (cert8): instead of :data:`SIZES`, the certify calls a
route really made, as ``benchmarks/certify_reuse.py --rows ... --save FILE``
pickled them (e.g. the class rows 17c / 18c / 23r / 16d and 17a: the refined
meshes those routes certify), each labelled by its row, call, N and vertices.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository and benchmarks/ on sys.path)
from _common import ROOT  # noqa: E402


def _one(tree: str, calls: int) -> list:
    """In this process: ``calls`` certifications (the first cold), their CPU, wall, faults."""
    import resource
    _common.use_tree(tree)
    import numeric.catalog as cat
    from algebra.certificate import certify_sequence
    seq = cat.get("translational_net", rows=20, cols=20, seed=3)
    out = []
    for _ in range(calls):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        c0, w0 = time.process_time(), time.perf_counter()
        c = certify_sequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities)
        out.append({"cpu": time.process_time() - c0, "wall": time.perf_counter() - w0,
                    "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0,
                    "verdict": f"{c.verdict} ({c.proof})", "defect": c.flexibility_defect})
    return out


#: (label, catalogue name, face rows = cols, positions): the certify calls of Table 1's row sizes
SIZES = (("3x3 faces (4x4 vertices), N = 4", "translational_net", 3, 4),
         ("3x3 faces, N = 11 (17a)", "translational_net", 3, 11),
         ("3x3 faces, N = 20 (flex rows)", "translational_net", 3, 20),
         ("6x6 faces (7x7 vertices), N = 20 (flex rows)", "translational_net", 6, 20),
         ("7x7 vertices Voss net, N = 4 (18b)", "voss_net", 6, 4),
         ("13x13 vertices Voss net, N = 4 (17c / 18c)", "voss_net", 12, 4),
         ("21x21 vertices, N = 5", "translational_net", 20, 5))


def _size_calls(calls_file):
    """``[(label, thunk-maker)]``: :data:`SIZES`, or the captured calls of ``calls_file``
    (``certify_reuse.py --save``: ``{row: [(args, kwargs, cpu)]}``)."""
    if calls_file is None:
        import numeric.catalog as cat
        out = []
        for label, name, rows, n in SIZES:
            q = cat.get(name, rows=rows, cols=rows, seed=3, n_positions=n)
            out.append((label, (q.positions, q.faces, q.grid_shape), {"velocities": q.velocities}))
        return out
    import pickle
    with open(calls_file, "rb") as fh:
        calls = pickle.load(fh)
    out = []
    for row, cs in calls.items():
        for i, (a, k, _cpu) in enumerate(cs):
            P = a[0]
            label = f"{row} call {i + 1} (N = {P.shape[0]}, {P.shape[1]} vertices)"
            out.append((label, a, k))
    return out


def _sizes(tree: str, repeat: int, calls_file=None) -> list:
    """In this process: per size of :data:`SIZES` (or per captured call of ``calls_file``) the least
    CPU / wall of ``repeat`` calls after a warm-up."""
    _common.use_tree(tree)
    from algebra.certificate import certify_sequence
    out = []
    for label, a, k in _size_calls(calls_file):
        call = lambda: certify_sequence(*a, **k)
        call()
        c, wall, cpu = _common.best_of(call, repeat)
        out.append({"label": label, "cpu": cpu, "wall": wall, "verdict": f"{c.verdict} ({c.proof})",
                    "defect": c.flexibility_defect, "submeshes": len(c.submeshes)})
    return out


def _run_sizes(args, tree):
    trees = [("before", str(Path(args.before).resolve()))] if args.before else []
    trees.append(("after", tree))
    best = {}
    load0 = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, t in trees:
            cmd = [sys.executable, __file__, "--tree", t, "--repeat", str(args.repeat), "--sizes-child"]
            if args.calls:
                cmd += ["--calls", str(Path(args.calls).resolve())]
            res = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
            for r in res:
                k = (name, r["label"])
                if k not in best or r["cpu"] < best[k]["cpu"]:
                    best[k] = r
    extra = [f"{name}: numeric/algebra of commit {_common.commit(t)} ({t})" for name, t in trees]
    print(_common.header("certify_sequence at Table 1's row sizes, CPU ms per call" if not args.calls else
                         f"certify_sequence on the calls captured in {args.calls}, CPU ms per call", repeat=args.repeat,
                         extra=extra + [f"{args.rounds} alternating rounds", f"load at the start {load0:.1f}",
                                        f"load at the end {os.getloadavg()[0]:.1f}"]) + "\n")
    hdr = ["size", "submeshes"]
    for name, _t in trees:
        hdr += [f"{name} CPU [ms]"]
    if args.before:
        hdr += ["after / before"]
    for name, _t in trees:
        hdr += [f"{name} verdict", f"{name} defect"]
    rows = []
    for label in dict.fromkeys(lbl for _name, lbl in best):
        b = [best[(name, label)] for name, _t in trees]
        row = [label, str(b[-1]["submeshes"])] + [f"{x['cpu'] * 1e3:.1f}" for x in b]
        if args.before:
            row.append(f"{b[1]['cpu'] / b[0]['cpu']:.2f}")
        for x in b:
            row += [x["verdict"], f"{x['defect']:.3e}"]
        rows.append(row)
    _print_table(hdr, rows, args.markdown)


def _print_table(hdr, rows, markdown):
    sep = " | "
    if markdown:
        print("| " + sep.join(hdr) + " |\n|" + "---|" * len(hdr))
        for r in rows:
            print("| " + sep.join(r) + " |")
    else:
        for r in [hdr] + rows:
            print(sep.join(r))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tree", default=str(ROOT))
    ap.add_argument("--repeat", type=_common.positive_int, default=3)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--sizes", action="store_true", help="the certificate at Table 1's row sizes (SIZES)")
    ap.add_argument("--before", help="with --sizes: another checkout, run alternating with --tree")
    ap.add_argument("--rounds", type=int, default=3, help="with --sizes: alternating rounds")
    ap.add_argument("--calls", help="with --sizes: the captured calls of benchmarks/certify_reuse.py --save FILE "
                                    "instead of SIZES")
    ap.add_argument("--sizes-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.calls and not (args.sizes or args.sizes_child):
        ap.error("--calls needs --sizes")
    if args.calls and not Path(args.calls).is_file():
        ap.error(f"--calls: no such file {args.calls}")
    tree = str(Path(args.tree).resolve())
    if args.sizes_child:
        print(json.dumps(_sizes(tree, args.repeat, args.calls)))
        return
    if args.sizes:
        _run_sizes(args, tree)
        return
    if args.child:
        print(json.dumps(_one(tree, args.child)))
        return
    cmd = [sys.executable, __file__, "--tree", tree, "--child"]
    load0 = os.getloadavg()[0]
    cold = [json.loads(subprocess.run(cmd + ["1"], capture_output=True, text=True, check=True).stdout)[0]
            for _ in range(args.repeat)]
    warm = json.loads(subprocess.run(cmd + [str(args.repeat + 1)], capture_output=True, text=True,
                                     check=True).stdout)[1:]
    print(_common.header("certify_sequence, 441-vertex translational net, N = 20 with velocities",
                         repeat=args.repeat, extra=(f"numeric/algebra of commit {_common.commit(tree)} ({tree})",
                                                    f"load at the start {load0:.1f}")) + "\n")
    hdr = ["call", "CPU [s]", "wall [s]", "minor faults", "verdict", "defect"]
    rows = []
    for name, runs in (("first in a fresh process", cold), ("warm (same process)", warm)):
        b = min(runs, key=lambda o: o["cpu"])
        rows.append([name, f"{b['cpu']:.3f}", f"{min(o['wall'] for o in runs):.3f}", str(b["faults"]),
                     b["verdict"], f"{b['defect']:.3e}"])
    _print_table(hdr, rows, args.markdown)


if __name__ == "__main__":
    main()
