"""Table 1 of the paper side by side: the coarse-to-fine examples of 4.2 (Figs. 16-18, 20, 23).

Run:  python3 benchmarks/table1.py [--markdown] [--rows 17a,17b,...] [--no-certify]

The paper does not publish its meshes; every row is rebuilt from its description:

  16a  2 x 16 strip (skew, numeric.catalog.strip_2xn, seed 0), position 0 ->
       handle-driven flexion (3.5.2) of that very mesh (held exactly: continuation in the
       handle distance, numeric.flexion), N = 6 ("6 discrete samples", Fig. 16a); a handle
       range beyond the flexion's reach is clipped to it (the row's note says so)
  16b  16a refined twice (4.2): 51 -> 165 -> 585 vertices
  16c  the same strip with planar faces (planar=True), handle-driven, the mesh held (its faces
       stay planar: isometric copies of planar faces), N = 6, handle distance +-2 %
  16d  16c refined once keeping faces planar (lambda_pl = lambda_n,1 = 1): 165 vertices
  17a  random 3x3 skew mesh -> 2nd order flexible -> second position (the stored start of
       benchmarks/flex_table1.py) -> interpolation (3.5.3), N = 4 (Fig. 17: four positions)
  17b, 17c  17a refined once, twice: 49, 169 vertices
  18a  a flexible planar 3x3: numeric.catalog.voss_net(3, 3) (non-Miura discrete Voss net),
       N = 4 positions of its exact flexion (no optimisation: 0 iterations)
  18b, 18c  18a refined once, twice
  20a  vertex star of 6 quads (numeric.catalog.vertex_star(6, seed 1, skew)), N = 6 exact
  20b  20a refined twice: 13 -> 37 -> 121 vertices (irregular vertex of valence 6)
  5/23l  5x5 skew net on a cylinder, Moebius-inverted (numeric.starts.cylinder_moebius_grid)
       -> handle-driven flexion of that mesh (held), +-5 % (clipped to its reach), N = 5
  23r  5/23l refined twice: 36 -> 121 -> 441 vertices

Weights: Table 1's (lambda_len = lambda_vol = lambda_f,1 = lambda_f,2 = lambda_fix = 1,
others 0; rows 16c-d also lambda_pl = lambda_n,1 = 1).  Each optimised row stops at
E_max <= 0.25 x (the paper's E_max of that row) (the `tol` of numeric.flexion / numeric.refine
is the paper's E_max), i.e. at the paper's quality or better; "#it" counts every LM
iteration of every stage; times are wall-clock of that row alone (a refined row: its own
round), excluding the certification.

Certification: every row goes through the certified pipeline (qmm.pipelines.certified_sequence):
polish to machine precision (numeric.polish; refined and free-base rows with the shape free), the
certificate of algebra.certificate at its DEFAULT tol (1e-8 rad) and iso_tol, and positions added
(numeric.densify between neighbours, or more positions of the exact flexion for 18a / 20a) while
Theorem 3.2's premises lack them on the generic submeshes (17a: to the count before its first certificate,
COUNT_FIRST_ROWS).  Columns: N the paper's / the certificate's
(more where the certificate needed more), time and iterations of solve / polish, the polish's share of
the row's time, certify + densify time, the verdict and what it rests on.  The vertex-star rows
(irregular: Prop. 2.2 covers regular meshes only) keep numeric.infinitesimal's count of non-trivial
infinitesimal flexions of position 0.  With --shape-first a column tries each refined row shape first
(qmm.pipelines.flexion.shape_first_refinement: the coarse M_0 refined alone, then flexed with it held),
which is exact where subdivision keeps the class flexible (translational nets, T-nets) and stops at once
where the refined M_0 is rigid to first order (16b, 16d, 17b, 17c, 18b, 18c, 23r: notes/refine1.md).

In a flexible class: every refined grid row is also refined in a flexible class
(qmm.pipelines.class_refine.class_refinement: the flexible translational net nearest to CC^r(M_0), and
per round the Voss net nearest to the subdivided mesh; the nearer one's exact flexion certified in the
loop with the fitted mesh held, N the paper's), with its distance to CC^r(M_0) beside the distance of
the paper-style LM refinement's M_0 from CC^r(M_0) (both after the best rigid alignment, over the bbox
diagonal).  A second table gives per row the route that certifies (the class route for a refined row
when it is flexible); the verdict flags a partial motion (numeric.motion: rigid blocks turning about
straight hinge segments, notes/refine1.md).  --class-only skips the LM route's polish and certificate
on the refined rows (the long part: 23r's shape-free polish alone took 874 s in notes/refine1.md).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository and benchmarks/ on sys.path)

import numpy as np  # noqa: E402

from numeric.catalog import strip_2xn, vertex_star, voss_net  # noqa: E402
from numeric.energies import Weights  # noqa: E402
from numeric.flexion import interpolate  # noqa: E402
from numeric.metrics import isometry_metrics  # noqa: E402
from numeric.refine import refine_sequence  # noqa: E402
from numeric.starts import cylinder_moebius_grid  # noqa: E402
from flex_table1 import iteration_text, stage_text  # noqa: E402

#: Table 1: |V|, |F|, #it, T [s], E_max, E_2 (None: not given)
PAPER = {
    "16a": (51, 32, None, None, 6.0e-7, 2.8e-7),
    "16b": (585, 512, 10, 4.47, 7.0e-5, 1.0e-5),
    "16c": (51, 32, None, None, 6.5e-7, 3.2e-7),
    "16d": (165, 128, 10, 0.51, 4.9e-5, 2.5e-5),
    "17a": (16, 9, 10, 0.04, 8.2e-7, 4.5e-7),
    "17b": (49, 36, 10, 0.11, 4.5e-5, 1.3e-5),
    "17c": (169, 144, 10, 0.78, 6.2e-5, 8.7e-6),
    "18a": (16, 9, None, None, 2.4e-7, 5.8e-8),
    "18b": (49, 36, 10, 0.12, 4.4e-5, 1.2e-5),
    "18c": (169, 144, 10, 0.80, 1.1e-4, 1.3e-5),
    "20a": (13, 6, None, None, 1.6e-5, 8.6e-8),
    "20b": (121, 96, 10, 0.37, 1.2e-4, 2.4e-5),
    "5/23l": (36, 25, 10, 0.18, 6.4e-5, 1.8e-6),
    "23r": (441, 400, 10, 3.82, 1.3e-4, 2.8e-5),
}
PLANAR = Weights(pl=1.0, n1=1.0)
#: The paper's N per row (Figs. 16-18, 20, 23): the coarse row's positions, which its refinements keep.
PAPER_N = {"16a": 6, "16b": 6, "16c": 6, "16d": 6, "17a": 4, "17b": 4, "17c": 4, "18a": 4, "18b": 4, "18c": 4,
           "20a": 6, "20b": 6, "5/23l": 5, "23r": 5}


class Row:
    """One measured row: the sequence, iterations, time, what it was made by."""

    def __init__(self, name, seq, iterations, seconds, ok, note, weights=Weights(), free_shape=True,
                 producer=None):
        self.name, self.seq, self.iterations, self.time = name, seq, iterations, seconds
        self.ok, self.note, self.weights = ok, note, weights
        self.free_shape, self.producer = free_shape, producer
        self.cpu = seconds        # CPU seconds of the solve (build_rows sets it; time.process_time)
        self.base = None          # the given mesh of a handle row (for the distance of a moved base)
        self.reference = int(seq.meta.get("reference", 0))
        self.its_text = "0"       # iterations by stage (flex_table1.iteration_text / stage_text)
        self.metrics = isometry_metrics(seq.positions, seq.faces, reference=seq.meta.get("reference", 0))


def _flex_row(name, res, weights=Weights(), free_shape=True):
    note = ""
    if isinstance(res, tuple):
        res, note = res
    seq = res.sequence
    if seq is None or not res.success:
        raise RuntimeError(f"{name}: {res.summary()}")
    row = Row(name, seq, res.iterations, res.time, res.success, res.summary() + (f" ({note})" if note else ""),
              weights, free_shape=free_shape)
    row.reference = int(res.reference)
    row.its_text = iteration_text(res)
    return row


def _interpolation_row(name, res):
    """An interpolation row (3.5.3, every mesh free).  When the interpolation is exact (its polish
    reached machine precision, e.g. numeric.closure made M_0 exactly flexible first), the certified
    loop holds that M_0 (qmm.pipelines.flexion.certified_flexion does the same): more positions for Theorem 3.2 are then isometric positions of
    a flexing mesh, each an exactly solvable problem, where a shape-free polish of midpoints stalls
    near 5e-12 (measured on 17a) and loses the flexion."""
    return _flex_row(name, res, free_shape=not (res.success and res.exact))


def _handle_row(name, mesh, n, rng, weights=Weights()):
    """A handle-driven row with the given mesh kept (continuation, numeric.flexion), the range
    clipped to the flexion's reach where it is shorter (qmm.pipelines.flexion.handle_within_reach).
    A mesh that does not flex is freed (3.5.2); when that solve is exact its moved M_0 is the mesh
    that flexes, and the certified loop holds it (as for an exact interpolation)."""
    from qmm.pipelines.flexion import handle_within_reach
    res, note = handle_within_reach(mesh, None, n, rng, tol=PAPER[name][4])
    if res.success:
        row = _flex_row(name, (res, note), weights, free_shape=False)
    else:       # the given mesh does not flex: the paper's formulation, every mesh free
        why = res.reason
        res, note = handle_within_reach(mesh, None, n, rng, free_base=True, tol=PAPER[name][4])
        row = _flex_row(name, (res, f"the given mesh does not flex ({why}); every mesh free as in 3.5.2"
                                    + (f"; {note}" if note else "")), weights, free_shape=not res.exact)
    row.base = mesh.V
    return row


def _exact_row(name, seq, producer):
    """An exact catalogue flexion: more positions come from the catalogue itself."""
    return Row(name, seq, 0, 0.0, True, "exact flexion of the catalogue (no optimisation)", free_shape=False,
               producer=producer)


#: Rows refined with numeric.refine's ``rigid_stop`` (a round stops after its positions stage where every
#: position is proved first-order rigid; reported "joint 0 (stopped: first-order rigid)", the flex goal not
#: reached): 20b, whose LM route is the route it is reported by (an irregular mesh: no class route, no
#: certificate); every other refined row keeps the paper's stopping rule (notes/r20b7.md).
RIGID_STOP_ROWS = frozenset({"20b"})

#: Rows whose certified loop densifies to Theorem 3.2's count before its first certificate
#: (PipelineOptions.count_first): 17a, a random (generic) skew mesh at N = 4, whose first certificate
#: would only ask for N >= 11 (notes/cache7.md, notes/loop8.md); the same N = 11 sequence and
#: certificate, one certificate fewer.  Every other row certifies its given N first.
COUNT_FIRST_ROWS = frozenset({"17a"})


def _refine_row(name, coarse: Row, weights=Weights(), planar=False):
    res = refine_sequence(coarse.seq, 1, reference=coarse.reference, tol=PAPER[name][4],
                          weights=weights, planar=planar, rigid_stop=name in RIGID_STOP_ROWS)
    seq = res.sequence if res.success else None
    if seq is None:
        raise RuntimeError(f"{name}: {res.summary()}")
    rnd = res.rounds[-1]
    note = rnd.summary().replace("round 1:", f"{coarse.seq.n_vertices} ->", 1) + "; " + "; ".join(rnd.stages)
    r = Row(name, seq, res.iterations, res.time, res.success, note, weights)
    r.planarity = res.rounds[-1].planarity
    r.reference = int(res.reference)
    r.its_text = stage_text(rnd.stages) + (" (stopped: first-order rigid)" if rnd.stopped else "")
    return r


def _voss_row():
    return _exact_row("18a", voss_net(3, 3, n_positions=4), lambda n: voss_net(3, 3, n_positions=n))


def build_rows(wanted):
    """All rows (in order) whose name is in ``wanted`` (their coarse rows are built too)."""
    rows = {}
    chains = {
        "16": lambda: _handle_row("16a", strip_2xn(16, seed=0).mesh(0), 6, 0.05),
        "16c": lambda: _handle_row("16c", strip_2xn(16, seed=0, planar=True).mesh(0), 6, 0.02, PLANAR),
        "17": lambda: _interpolation_row("17a", interpolate(*_start_17a(), n_positions=4, tol=PAPER["17a"][4])),
        "18": lambda: _voss_row(),
        "20": lambda: _exact_row("20a", vertex_star(6, seed=1, planar=False, n_positions=6),
                                 lambda n: vertex_star(6, seed=1, planar=False, n_positions=n)),
        "23": lambda: _handle_row("5/23l", cylinder_moebius_grid(), 5, 0.05),
    }
    plan = [("16", "16a", [("16b", 2, Weights(), False)]),
            ("16c", "16c", [("16d", 1, PLANAR, True)]),
            ("17", "17a", [("17b", 1, Weights(), False), ("17c", 1, Weights(), False)]),
            ("18", "18a", [("18b", 1, Weights(), False), ("18c", 1, Weights(), False)]),
            ("20", "20a", [("20b", 2, Weights(), False)]),
            ("23", "5/23l", [("23r", 2, Weights(), False)])]
    for key, coarse_name, fine in plan:
        names = [coarse_name] + [f[0] for f in fine]
        if not any(n in wanted for n in names):
            continue
        c0 = time.process_time()
        cur = chains[key]()
        cur.cpu = time.process_time() - c0
        rows[coarse_name] = cur
        root, total = cur, 0          # the coarse row and the rounds from it (for the shape-first column)
        for name, rounds, w, planar in fine:
            c0 = time.process_time()
            total += rounds
            try:
                if getattr(cur, "lm_failed", False):
                    raise RuntimeError(f"{name}: its coarser LM row failed")
                if rounds == 2:       # the paper's row is the result of two rounds: time both
                    mid = _refine_row(name, cur, w, planar)
                    t_mid, it_mid = mid.time, mid.iterations
                    cur2 = _refine_row(name, mid, w, planar)
                    cur2.time += t_mid
                    cur2.iterations += it_mid
                    cur2.note = f"{mid.note} | then {cur2.note}"
                    cur2.its_text = f"round 1: {mid.its_text} | round 2: {cur2.its_text}"
                    cur = cur2
                else:
                    cur = _refine_row(name, cur, w, planar)
            except RuntimeError as exc:      # the LM route failed: the class route still runs
                cur = _failed_row(name, root, total, str(exc))
            cur.cpu = time.process_time() - c0
            cur.coarse, cur.rounds = root, total
            rows[name] = cur
    return [rows[n] for n in PAPER if n in rows and n in wanted]


def _failed_row(name, root, rounds, why):
    """A refined row whose LM refinement failed: CC^r(M_0) of the coarse row alone (one position), so
    that the class route (which starts from the coarse row) still runs; flagged ``lm_failed``."""
    from numeric import MeshSequence
    from qmm.pipelines.flexion import subdivided_reference
    mesh = subdivided_reference(root.seq, rounds, root.reference)
    row = Row(name, MeshSequence(mesh.V[None], mesh.F, mesh.grid_shape), 0, 0.0, False,
              f"LM refinement FAILED ({why})")
    row.lm_failed = True
    return row


def _start_17a():
    from flex_table1 import starts
    return starts()["17a"][1]


#: PipelineOptions.reuse_polish of :func:`certify` (a sequence its solver already polished with the loop's options is not polished
#: again, notes/dup8.md; ``--repeat-polish`` polishes it again).
REUSE_POLISH = [True]


def certify(row):
    """The row through the certified pipeline: (PipelineResult, its columns)."""
    from qmm.pipelines import PipelineOptions, StageTime, certified_sequence
    seq = row.seq
    opts = PipelineOptions(free_shape=row.free_shape, count_first=row.name in COUNT_FIRST_ROWS,
                           reuse_polish=REUSE_POLISH[0])
    solve = StageTime(row.time, row.iterations, 1)
    pr = certified_sequence(seq, opts, reference=row.reference, producer=row.producer,
                            solve=solve, base=row.base)
    st = pr.stages
    total = st["solve"].seconds + st["polish"].seconds + st["certify"].seconds + st["densify"].seconds
    share = 100.0 * st["polish"].seconds / total if total > 0 else 0.0
    if pr.certificate is None:
        inf = pr.infinitesimal or {}
        verdict = f"{inf.get('n_nontrivial', '-')} inf. flexions (irregular: Prop. 2.2 n/a)"
        defect = "-"
    else:
        verdict = pr.verdict + (", no 3x3 submesh" if not pr.certificate.submeshes else
                                ", Thm 3.2 premises hold" if pr.premises_hold else
                                (f", rests on the defect ({pr.rests_on_defect})" if pr.rests_on_defect
                                 else ", premises do not hold"))
        if pr.partial_motion:
            verdict += f", partial motion ({pr.motion['n_still']} of {pr.motion['n_submeshes']} submeshes still)"
        defect = f"{pr.defect:.1e}"
    cols = [f"{row.seq.n_positions} / {pr.n_positions}", f"{st['polish'].seconds:.2f} ({st['polish'].iterations})",
            f"{share:.0f} %", f"{st['certify'].seconds + st['densify'].seconds:.2f}",
            f"{pr.e_max:.1e}", defect, verdict]
    return pr, cols


def shape_first(row):
    """The refined row the other way round (qmm.pipelines.flexion.shape_first_refinement): the coarse
    row's M_0 refined alone, then flexed with it held; '-' for a row that is not refined.  Returns the
    column text (verdict, or why the refined mesh does not flex)."""
    coarse = getattr(row, "coarse", None)
    if coarse is None or row.seq.grid_shape is None:
        return "-"
    from qmm.pipelines.flexion import shape_first_refinement
    t0 = time.perf_counter()
    run = shape_first_refinement(coarse.seq, row.rounds, reference=coarse.reference)
    dt = time.perf_counter() - t0
    if run.success:
        return f"{run.pipeline.verdict}, N = {run.pipeline.n_positions} ({dt:.1f} s)"
    why = run.solver.reason
    return ("CC(M_0) rigid to first order" if "rigid to first order" in why else why[:60]) + f" ({dt:.1f} s)"


def lm_distance(row):
    """The paper-style LM refinement's distance from CC^r(M_0) (position ``reference`` of the refined
    row against the Catmull-Clark refinement of the coarse row's M_0, after the best rigid alignment,
    over the bbox diagonal); None for a row that is not a refined grid row."""
    coarse = getattr(row, "coarse", None)
    if coarse is None or row.seq.grid_shape is None or getattr(row, "lm_failed", False):
        return None
    from qmm.pipelines.class_refine import aligned_distance
    from qmm.pipelines.flexion import subdivided_reference
    T = subdivided_reference(coarse.seq, row.rounds, coarse.reference).V
    return aligned_distance(row.seq.positions[row.reference], T)[0]


def class_route(row):
    """The refined row in a flexible class (qmm.pipelines.class_refine.class_refinement: the nearest
    flexible translational net or Voss net to CC^r(M_0), its exact flexion certified in the loop);
    None for a row that is not a refined grid row, else ``(run, cpu seconds, wall seconds)``."""
    coarse = getattr(row, "coarse", None)
    if coarse is None or row.seq.grid_shape is None:
        return None
    from qmm.pipelines.class_refine import class_refinement
    t0, c0 = time.perf_counter(), time.process_time()
    run = class_refinement(coarse.seq, row.rounds, reference=coarse.reference,
                           n_positions=PAPER_N.get(row.name, coarse.seq.n_positions))
    return run, time.process_time() - c0, time.perf_counter() - t0


def _class_text(cr):
    if cr is None:
        return "-"
    run, cpu, wall = cr
    cands = "; ".join(f"{c.name} " + (f"{c.distance:.1e}" if c.distance is not None
                                          else f">= {c.lower_bound:.1e} (not fitted)"
                                          if getattr(c, "lower_bound", None) is not None else "no fit")
                      + f" ({c.cpu_seconds:.1f} s CPU)" for c in run.solver.candidates)
    if run.pipeline is None:
        return f"no class fits ({cands})"
    p = run.pipeline
    return (f"{run.solver.chosen.name} (distances: {cands}): {p.verdict}, N = {p.n_positions}, E_max "
            f"{p.e_max:.1e}, defect {p.defect:.1e} ({cpu:.1f} s CPU, {wall:.1f} s wall)")


def _share(st):
    total = st["solve"].seconds + st["polish"].seconds + st["certify"].seconds + st["densify"].seconds
    return 100.0 * st["polish"].seconds / total if total > 0 else 0.0


def summary_row(r, pr, pr_cpu, cr, d_lm):
    """One line of the per-row summary: the route that certifies (the class route for a refined row
    when its verdict is flexible, else the row's own pipeline)."""
    p = PAPER[r.name]
    use_class = cr is not None and cr[0].pipeline is not None and (
        cr[0].pipeline.verdict == "flexible" or pr is None)
    if use_class:
        run, cpu, wall = cr
        q, ch = run.pipeline, run.solver.chosen
        from qmm.pipelines.class_refine import faces_label
        route = (f"in the class: {ch.name} net ({faces_label(ch)} faces) "
                 f"nearest to CC^{r.rounds}(M_0)")
        its = f"{q.stages['solve'].iterations} fit ev. + {q.stages['polish'].iterations} polish"
        by_stage = (f"no LM: class fits ({q.stages['solve'].iterations} residual evaluations, their "
                    "finite-difference Jacobians not counted)")
        dist = f"{ch.distance:.1e}"
    elif pr is not None:
        q, cpu = pr, pr_cpu
        wall = sum(st.seconds for st in q.stages.values())
        route = "LM refinement + polish" if d_lm is not None else ("exact flexion (catalogue, or the closure start of 3.5.3)" if r.iterations == 0
                                                                   else "flexion + polish")
        its = f"{r.iterations} solve + {q.stages['polish'].iterations} polish"
        by_stage = r.its_text
        dist = "-" if d_lm is None else f"{d_lm:.1e}"
    else:
        return [r.name, "not run", f"{r.seq.n_positions} / -", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
    if q.certificate is None:
        inf = q.infinitesimal or {}
        verdict = f"{inf.get('n_nontrivial', '-')} inf. flexions (irregular, not certified)"
    else:
        verdict = q.verdict + (" (partial motion)" if q.partial_motion else "")
        col = getattr(q.certificate, "collisions", None)
        if col and col.get("first"):               # the collision check's report (algebra.collisions)
            verdict += f"; {col['summary']}"
    return [r.name, route, f"{PAPER_N.get(r.name, r.seq.n_positions)} / {q.n_positions}", verdict,
            f"{q.e_max:.1e} / {p[4]:.1e}", dist, "-" if d_lm is None else f"{d_lm:.1e}",
            f"{cpu:.2f}", f"{wall:.2f}", its, by_stage, f"{_share(q.stages):.0f} %",
            "-" if p[3] is None else f"{p[3]:g}", "-" if p[3] is None else f"{cpu / p[3]:.1f}"]


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--rows", default=",".join(PAPER), help="comma-separated rows (default: all)")
    ap.add_argument("--no-certify", action="store_true")
    ap.add_argument("--class-only", action="store_true",
                    help="refined grid rows: certify the class route only (skip the LM refinement's polish "
                         "and certificate; its solve still runs, for its columns and its distance to CC(M_0))")
    ap.add_argument("--shape-first", action="store_true", help="also try each refined row shape first")
    ap.add_argument("--repeat", type=_common.positive_int, default=1,
                    help="runs of the whole table; per row, the run with the least CPU time of its route "
                         "is shown (default 1)")
    ap.add_argument("--repeat-polish", action="store_true",
                    help="the certified pipeline polishes again a sequence its solver already polished "
                         "(PipelineOptions(reuse_polish=False); the default reuses it)")
    args = ap.parse_args()
    REUSE_POLISH[0] = not args.repeat_polish
    wanted = set(args.rows.split(","))
    n_mod = _common.warm_imports()
    print(_common.header("table1", libraries=True, repeat=args.repeat,
                         extra=(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}",
                                f"{n_mod} modules imported before timing")) + "\n")
    runs = []
    for _ in range(max(1, args.repeat)):
        _common.cold_caches()                 # each run pays for its own symbolic analyses
        runs.append(_run_table(args, wanted))
    best = [min((run[i] for run in runs), key=lambda x: x["cpu"]) for i in range(len(runs[0]))]
    _print_tables(args, best)


_HEADER = ["row", "|V|", "|F|", "weights (len vol pl n1 cl f1 f2 fix)", "#it solve ours/paper",
           "iterations by stage (solve)", "T [s] solve ours/paper", "E_max solve ours/paper", "E_2 solve ours/paper",
           "N paper's (solve) / certified", "polish T [s] (#it)", "polish share", "certify+densify T [s]",
           "E_max certified", "defect [rad] (tol 1e-8)", "verdict", "shape first (refined M_0 held)",
           "in a flexible class (distance to CC^r(M_0))", "LM's distance to CC^r(M_0)",
           "CPU [s] solve + cert ours / paper", "ratio ours/paper"]


def _run_table(args, wanted):
    """One run of every wanted row: per row a dict with its line of the first table (``out``), its
    summary line (``summary``, or None), the ratio of the optimised rows (``ratio``) and ``cpu``, the CPU
    seconds of the route that certifies (the summary's, else the row's), by which --repeat picks."""
    res = []
    for r in build_rows(wanted):
        p = PAPER[r.name]
        w = r.weights
        cert, pr, pr_cpu, cr, d_lm = ["-"] * 7, None, 0.0, None, lm_distance(r)
        cpu = r.cpu
        refined = getattr(r, "coarse", None) is not None and r.seq.grid_shape is not None
        summ = None
        if not args.no_certify:
            if not (args.class_only and refined) and not getattr(r, "lm_failed", False):
                c0 = time.process_time()
                pr, cert = certify(r)
                pr_cpu = r.cpu + time.process_time() - c0
                cpu = pr_cpu                       # the certified pipeline; not the extra columns
                print(f"  [{r.name}] pipeline: {pr.summary()}; {pr.stop}; rounds: "
                      + "; ".join(f"N={x.n_positions} {x.verdict} {x.defect:.1e} -> {x.action}" for x in pr.rounds)
                      + ("; notes: " + " | ".join(pr.notes) if pr.notes else ""), file=sys.stderr, flush=True)
            cr = class_route(r)
            if cr is not None:
                print(f"  [{r.name}] class route: {cr[0].solver.summary()}"
                      + (f"; {cr[0].pipeline.summary()}; {cr[0].pipeline.stop}" if cr[0].pipeline else ""),
                      file=sys.stderr, flush=True)
            summ = summary_row(r, pr, pr_cpu, cr, d_lm)
        cert = cert + [shape_first(r) if args.shape_first else "-", _class_text(cr),
                       "-" if d_lm is None else f"{d_lm:.1e}"]
        wt = " ".join(f"{v:g}" for v in (w.len, w.vol, w.pl, w.n1, w.cl, w.fl1, w.fl2, w.fix))
        out = [r.name, str(r.seq.n_vertices), str(r.seq.n_faces), wt,
               f"{r.iterations} / {_fmt(p[2], 'd')}", r.its_text, f"{r.time:.2f} / {_fmt(p[3], 'g')}",
               f"{r.metrics.emax:.1e} / {p[4]:.1e}", f"{r.metrics.e2:.1e} / {p[5]:.1e}", *cert,
               f"{cpu:.2f} / {_fmt(p[3], 'g')}", "-" if p[3] is None else f"{cpu / p[3]:.1f}"]
        ratio = cpu / p[3] if (p[3] is not None and r.iterations > 0 and pr is not None) else None
        key = float(summ[7]) if summ is not None and summ[7] != "-" else cpu
        res.append({"out": out, "summary": summ, "ratio": ratio, "cpu": key})
        print(f"  [{r.name}] {r.note}", file=sys.stderr, flush=True)
    return res


def _print_tables(args, best):
    from flex_table1 import _table
    _table(_HEADER, [b["out"] for b in best], args.markdown)
    summary = [b["summary"] for b in best if b["summary"] is not None]
    ratios = [b["ratio"] for b in best if b["ratio"] is not None]
    if summary:
        print("\nPer row, the route that certifies (a refined row: its class route when that is flexible); "
              "distances over the bbox diagonal of CC^r(M_0); CPU s of that route (time.process_time); "
              "polish share of that route's solve + polish + certify + densify seconds"
              + (f"; per row the least-CPU of {args.repeat} runs" if args.repeat > 1 else "") + "\n")
        _table(["row", "route", "N paper / used", "verdict at tol 1e-8", "E_max ours / paper",
                "distance to CC^r(M_0)", "LM's distance", "CPU [s]", "wall [s]", "iterations",
                "iterations by stage (LM per stage; the certified loop's polish not included)", "polish share",
                "paper T [s]", "ratio ours/paper (CPU)"],
               summary, args.markdown)
        rr = [float(x[-1]) for x in summary if x[-1] != "-"]
        if rr:
            print(f"\nRoute that certifies, CPU ours/paper over the {len(rr)} rows with a paper time: median "
                  f"{float(np.median(rr)):.1f}, best {min(rr):.1f}, worst {max(rr):.1f}")
    if ratios:
        what = "solve only (--no-certify)" if args.no_certify else "solve + certified pipeline"
        print(f"\nCPU time ours/paper over the {len(ratios)} optimised rows ({what}): median "
              f"{float(np.median(ratios)):.1f}, best {min(ratios):.1f}, worst {max(ratios):.1f}; "
              f"load average {_common.load():.1f} at the end")


def _commit():
    """The short commit (benchmarks/_common.commit; skew_counts.py calls this)."""
    return _common.commit()


if __name__ == "__main__":
    main()
