"""What consecutive certificates of one certified loop share (issue 12 item 1, cache7).

Run:  python benchmarks/certify_reuse.py [--rows 17a,f17a,f22,17b] [--repeat R] [--markdown]

(rows: certified_loop.py's, and ``xtransl``: a translational net of 3x3 faces, N = 5 densified to 6, a
loop whose second certificate has the first one's anchor)

Runs each row's certifying route (benchmarks/certified_loop.py's ``_route``: table1's 17a, the flex rows,
the class rows, the extra inputs) with ``algebra.certificate.certify_sequence`` spied on, and prints per
call of that function: N, the vertices, its CPU (time.process_time, inside the route), the anchor the
certificate picked (``_coefficients``: the position closest to all others in fold angles -- every
"M_0-only" stage of the certificate uses THIS position, not the loop's reference), whether the anchor's
coordinates are bytes-identical to an earlier call's anchor of the same route, how many positions are
bytes-identical to an earlier call's, and the CPU (replayed, best of R) of the stages that depend only on
the anchor and the options:

- anchor relations: T1..T4 of the anchor, exact and at the data's radius delta (one stacked call);
- resultants: F, G, H of the anchor and the H report;
- mesh conditions: F, G at delta and (29)-(32') (``mesh_conditions``), before any arb escalation;

and on the faces only (``find_submeshes``).  "exact-key reuse" is what a cache keyed by the exact bytes of
the anchor, the faces, the grid shape, delta and the options could skip in that call: the faces-only part
from the second call on, the anchor-only parts only where the anchor and delta equal an earlier call's.
(The per-position stages -- fold tangents, Bricard self-check, planarity -- are stacked over the positions
in one call each, whose cost does not fall when fewer positions are computed: 0.76 ms for 4 positions and
0.75 for 11 at 3x3, measured, so they are left out.)  The defect's chain depends on the anchor and on the
targets (every position's fold angles), so it is not counted either.
"""
from __future__ import annotations

import pickle
import sys
import time

import _common  # noqa: F401,I001  (the repository and benchmarks/ on sys.path)
import numpy as np


def _capture(rows):
    """``{row: [(args, kwargs, cpu)]}``: every certify_sequence call of each row's route."""
    import algebra.certificate as AC
    import certified_loop as CL
    calls, cur = {}, [None]
    orig = AC.certify_sequence

    def spy(*a, **k):
        c0 = time.process_time()
        out = orig(*a, **k)
        if cur[0] is not None:
            calls[cur[0]].append((a, {kk: v for kk, v in k.items() if kk != "progress"}, time.process_time() - c0))
        return out

    AC.certify_sequence = spy
    cache = {}
    try:
        for name in rows:
            _common.cold_caches()
            if name in CL.COARSE:
                CL._route_rows(name, cache)          # the coarse row is built untimed, its calls not counted
            calls[name], cur[0] = [], name
            pr = _transl() if name == "xtransl" else CL._route(name, cache)[0]
            cur[0] = None
            print(f"  [{name}] {pr.summary()}", file=sys.stderr, flush=True)
    finally:
        AC.certify_sequence = orig
    return calls


def _transl():
    """A route not in the tables whose loop keeps its anchor: a translational net of 3x3 faces (seed 3,
    N = 5) through the certified loop, which densifies it to N = 6 (Theorem 3.2's count)."""
    from numeric.catalog import translational_net
    from qmm.pipelines import PIPELINE_OPTIONS, certified_sequence
    return certified_sequence(translational_net(3, 3, seed=3, n_positions=5), PIPELINE_OPTIONS)


def _stage_cpu(a, k, repeat):
    """``(P, anchor, delta, {stage: best CPU seconds})`` of one call, replayed (anchor, delta and the
    stages None for a mesh without 3x3 submeshes)."""
    import algebra.certificate as AC
    from algebra.bricard import submesh_relations
    from algebra.domains import BALL64
    from algebra.genericity import mesh_conditions
    from algebra.heap import retained_heap
    from algebra.records import CertifyOptions
    from algebra.resultants import res_F, res_G, resultants_FGH
    from algebra.submeshes import find_submeshes
    P = np.asarray(a[0], dtype=np.float64)
    P = P[None] if P.ndim == 2 else P
    opts = CertifyOptions(tol=k.get("tol", AC.DEFAULT_TOL), iso_tol=k.get("iso_tol", AC.DEFAULT_ISO_TOL),
                          planar_tol=k.get("planar_tol", AC.DEFAULT_PLANAR_TOL), data_tol=k.get("data_tol"),
                          length=k.get("length"), max_submeshes=k.get("max_submeshes", AC.MAX_SUBMESHES))
    best = {}
    T = time.process_time
    for _ in range(max(1, repeat)):
        st = {}
        with retained_heap(), np.errstate(all="ignore"):
            inp = AC._setup(P, a[1], a[2] if len(a) > 2 else k.get("grid_shape"), k.get("velocities"),
                            k.get("accelerations"), opts)
            if len(inp.sub) == 0:            # a strip (algebra.strips): no 3x3 submesh, no such stages
                return P, None, None, None
            inp, _ = AC._within_budget(inp, opts)
            co = AC._coefficients(inp, opts)
            c0 = T()
            find_submeshes(inp.F, inp.n_vertices, inp.grid_shape)
            st["faces"] = T() - c0
            QbN = AC._ball_points(P, inp.sub.index)
            from algebra.ball64 import Ball
            Q2 = [tuple(Ball(np.stack([c.mid[co.anchor]] * 2),
                             np.stack([c.rad[co.anchor], np.full(c.mid[co.anchor].shape, co.delta)])) for c in q)
                  for q in QbN]
            c0 = T()
            AC._split_system(submesh_relations(BALL64, Q2))
            st["relations"] = T() - c0
            c0 = T()
            AC._h_report(resultants_FGH(co.relations, BALL64))
            st["resultants"] = T() - c0
            c0 = T()
            Tn = co.relations_data
            mesh_conditions(BALL64, Tn, res_F(Tn[0], Tn[1]), res_G(Tn[2], Tn[3]))
            st["conditions"] = T() - c0
        for kk, v in st.items():
            best[kk] = min(best.get(kk, np.inf), v)
    return P, co.anchor, co.delta, best


def main():
    ap = _common.parser(__doc__, repeat=3)
    ap.add_argument("--rows", default="17a,f17a,f22,17b")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--save", default=None, help="pickle the captured calls to this file")
    args = ap.parse_args()
    import certified_loop as CL
    known = tuple(dict.fromkeys((*CL.ROWS, *CL.DIRECT, *CL.COARSE, *CL.EXTRA, "xtransl")))
    unknown = sorted(set(r for r in args.rows.split(",") if r) - set(known))
    if unknown:
        ap.error(f"unknown rows {', '.join(unknown)}; choose from {', '.join(known)}")
    n_mod = _common.warm_imports()
    print(_common.header("certify_sequence calls per route and what an exact-key cache could reuse",
                         repeat=args.repeat, extra=(f"{n_mod} modules imported",)))
    calls = _capture([r for r in args.rows.split(",") if r])
    if args.save:
        with open(args.save, "wb") as fh:
            pickle.dump(calls, fh)
    out = []
    for name, cs in calls.items():
        anchors, seen = [], set()
        for i, (a, k, cpu) in enumerate(cs):
            P, anchor, delta, st = _stage_cpu(a, k, args.repeat)
            if st is None:
                out.append([name, str(i + 1), str(P.shape[0]), str(P.shape[1]), f"{1000 * cpu:.1f}"]
                           + ["-"] * 8 + ["no 3x3 submesh (a strip)"])
                continue
            key = (P[anchor].tobytes(), float(delta))
            same = key in anchors
            shared = sum(P[j].tobytes() in seen for j in range(P.shape[0]))
            anchor_only = st["relations"] + st["resultants"] + st["conditions"]
            reuse = (st["faces"] if i else 0.0) + (anchor_only if same else 0.0)
            out.append([name, str(i + 1), str(P.shape[0]), str(P.shape[1]), f"{1000 * cpu:.1f}", str(anchor),
                        "yes" if same else ("-" if not i else "no"), f"{shared} of {P.shape[0]}" if i else "-",
                        f"{1000 * st['relations']:.1f}", f"{1000 * st['resultants']:.1f}",
                        f"{1000 * st['conditions']:.1f}", f"{1000 * st['faces']:.2f}",
                        f"{1000 * reuse:.2f}", f"{100 * reuse / cpu:.1f} %"])
            anchors.append(key)
            seen.update(P[j].tobytes() for j in range(P.shape[0]))
    import flex_table1
    flex_table1._table(["row", "call", "N", "vertices", "certify CPU [ms]", "anchor", "anchor = earlier",
                        "positions shared", "anchor relations [ms]", "resultants [ms]", "mesh conditions [ms]",
                        "faces only [ms]", "exact-key reuse [ms]", "reuse / call"], out, args.markdown)


if __name__ == "__main__":
    main()
