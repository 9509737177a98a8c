"""Time the collision check (algebra.collisions) on the Table 1 rows' final sequences and on Miura-ori flexions.

Usage: python3 benchmarks/collisions.py [--repeat 3] [--part rows|miura|both] [--rows 17a,16b,...]
                                        [--tree /path/to/other/checkout] [--markdown]

Rows (``--part rows``, coll9): the final sequences the rows' certified loops hand to the check
(qmm.pipelines.certified._with_collisions), captured and committed in tests/data/ (loop6's and coll9's
npz files: table1 17a at N = 11, the flex rows 17a / 22 / 5/23l at N = 20, the class rows 16b / 17b / 17c /
18b / 18c / 23r, table1's 5/23l, and two inputs not in Table 1: xmiura, a Miura-ori flexed through its
flat-folded state, and xvoss, another seed of a Voss net); and, named ``c11:ROW``, the 15 sequences a run of
``table1.py --class-only`` and ``flex_table1.py`` handed to the check on main bbcd02e (coll11: every class
row of Table 1 and the flex rows; 16b, 17c and 23r meet between positions).  Per row: N, faces, the candidate
pairs tested, the check's least CPU (time.process_time) and wall seconds over --repeat runs, the report's status (or
first contact) and a hash of the report without its time, so that two trees (``--tree``: another checkout's
algebra.collisions on the same inputs, which are read from this tree) can be compared field for field.

Miura-ori (``--part miura``): for 3x3, 20x20 and 50x50 faces (9, 400, 2500 faces), N = 20 closed-form
positions of numeric.catalog.miura_ori over its default range: the time of the static check (each
position alone) and of the continuous check (positions and the interpolated motion between them), per
position, best of --repeat runs; also the faces' smallest distance and the candidate pairs tested.
"""
from __future__ import annotations

import _common  # noqa: I001  (benchmarks/_common.py: the repository on sys.path)

import hashlib
import json

#: row -> (npz file in tests/data of this tree, key prefix)
ROWS = {"17a": ("coll9", "17a"), "f17a": ("loop6", "f17a"), "f22": ("coll9", "f22"),
        "f5/23l": ("coll9", "flex5_23l"), "5/23l": ("coll9", "5_23l"), "17b": ("coll9", "17b"),
        "18b": ("coll9", "18b"), "17c": ("coll9", "17c"), "18c": ("coll9", "18c"), "16b": ("coll9", "16b"),
        "23r": ("loop6", "r23r"), "xmiura": ("coll9", "xmiura"), "xvoss": ("coll9", "xvoss")}
ROWS.update({f"c11:{r}": ("coll11", r) for r in ("16a", "16b", "16c", "16d", "17a", "17b", "17c", "18a", "18b",
                                                   "18c", "5_23l", "23r", "f17a", "f22", "f5_23l")})
FILES = {"loop6": "loop6_table1_final_sequences.npz", "coll9": "coll9_final_sequences.npz",
         "coll11": "coll11_sequences.npz"}


def _inputs(names):
    import numpy as np
    data = {k: np.load(_common.ROOT / "tests" / "data" / f) for k, f in FILES.items()}
    return {n: (data[ROWS[n][0]][ROWS[n][1] + "_P"], data[ROWS[n][0]][ROWS[n][1] + "_F"]) for n in names}


def _rows(names, repeat, markdown):
    from algebra.collisions import check_collisions
    out = []
    for name, (P, F) in _inputs(names).items():
        rep, wall, cpu = _common.best_of(lambda: check_collisions(P, F), repeat)
        d = rep.to_dict()
        d.pop("time")
        digest = hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:12]
        out.append([name, str(P.shape[0]), str(F.shape[0]), str(rep.pairs_tested), f"{cpu:.4f}", f"{wall:.4f}",
                    rep.summary if rep.first else "collision-free", digest])
    _common.print_rows(["row", "N", "faces", "pairs tested", "CPU [s]", "wall [s]", "result", "report hash"], out,
                       markdown)


def _miura(repeat):
    from algebra.collisions import CollisionOptions, check_collisions
    from numeric.catalog import miura_ori
    N = 20
    print(f"{'faces':>6} {'static s/pos':>13} {'continuous s/pos':>17} {'pairs/pos':>10} "
          f"{'hinge cubics':>13} {'closest':>9}  result")
    for n in (3, 20, 50):
        seq = miura_ori(n, n, n_positions=N)
        rows = []
        for opts in (CollisionOptions(continuous=False), CollisionOptions()):
            rep, best, _ = _common.best_of(lambda: check_collisions(seq.positions, seq.faces, opts), repeat)
            rows.append((best / N, rep))
        (ts, _), (tc, rc) = rows
        print(f"{n * n:>6} {ts:>13.4f} {tc:>17.4f} {rc.pairs_tested / N:>10.0f} {rc.hinge_cubics_solved / N:>13.1f} "
              f"{rc.closest_approach['gap']:>9.3f}  {rc.status}")


def main(argv=None):
    ap = _common.parser(__doc__, repeat=3)
    ap.add_argument("--part", choices=("rows", "miura", "both"), default="both")
    ap.add_argument("--rows", default=",".join(ROWS), help="rows of the per-row table (default: all)")
    ap.add_argument("--tree", default=None, help="another checkout whose algebra.collisions is timed")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    names = [r for r in args.rows.split(",") if r]
    unknown = sorted(set(names) - set(ROWS))
    if not names and args.part in ("rows", "both"):
        ap.error(f"--rows: no rows given; choose from {', '.join(ROWS)}")
    if unknown:
        ap.error(f"unknown rows {', '.join(unknown)}; choose from {', '.join(ROWS)}")
    tree = _common.use_tree(args.tree) if args.tree else _common.ROOT
    if args.part in ("rows", "both"):
        print(_common.header("benchmarks/collisions.py: the rows' final sequences (tests/data)", repeat=args.repeat,
                             extra=(f"algebra.collisions of {tree} at commit {_common.commit(tree)}",)))
        _rows(names, args.repeat, args.markdown)
    if args.part in ("miura", "both"):
        print(_common.header("benchmarks/collisions.py: Miura-ori, N = 20 positions", repeat=args.repeat,
                             extra=(f"algebra.collisions of {tree} at commit {_common.commit(tree)}",)))
        _miura(args.repeat)


if __name__ == "__main__":
    main()
