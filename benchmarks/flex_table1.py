"""Table 1 rows 17a, 22 and 5/23l: our flexions beside the paper's figures; our LM
against scipy.optimize.least_squares; the sparse SPD solvers on these systems.

Run:  python3 benchmarks/flex_table1.py [--markdown] [--no-certify] [--only-flexions]

The first table also runs each flexion through the certified pipeline (qmm.pipelines:
polish, certificate at the default tol 1e-8, positions added while Theorem 3.2 needs more).

Starts (the paper's meshes are not published; see numeric/starts.py):
  17a   random 3x3 skew mesh (seed 4) -> 2nd order flexible (3.1) -> second position by
        extrapolation t = 0.6 + isometry to M (3.5.1) -> interpolation, N = 20 (3.5.3)
  22    the same pipeline from another random 3x3 skew mesh (seed 0)
  5/23l screw-symmetric 5x5 net on a cylinder of revolution, inverted in a far sphere
        (Moebius) -> handle-driven flexion, +-5 % (clipped to the reach), N = 20, the given
        mesh held (3.5.2, numeric.flexion's continuation); it is rigid to first order, so
        every mesh is freed as in the paper (the base moves)
Times exclude building the start; they are wall-clock on this machine.
BLAS threads: OPENBLAS_NUM_THREADS=1 unless set (small dense LAPACK calls are slower
with 2 threads on this 2-core machine).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository on sys.path)

import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

from numeric.energies import Weights, e_flex, e_iso  # noqa: E402
from numeric.flexion import interpolate, position_partition  # noqa: E402
from numeric.sparse import available_solvers, dense_rows, make_spd_solver  # noqa: E402
from numeric.lm import LMOptions, levenberg_marquardt, normal_equations  # noqa: E402
from numeric.mesh import QuadMesh  # noqa: E402
from numeric.problem import Problem, VariableLayout  # noqa: E402
from numeric.scenarios import initial_derivatives, mesh_scale  # noqa: E402
from numeric.starts import cylinder_moebius_grid, random_skew_grid, second_position  # noqa: E402

PAPER = {  # Table 1: |V|, |F|, #it, T [s], E_max, E_2
    "17a": (16, 9, 10, 0.04, 8.2e-7, 4.5e-7),
    "22": (16, 9, 10, 0.04, 1.7e-5, 4.2e-6),
    "5/23l": (36, 25, 10, 0.18, 6.4e-5, 1.8e-6),
}


STARTS = Path(__file__).resolve().parent / "data" / "flex_starts.npz"


def starts(rebuild: bool = False):
    """The rows' starts.  Stored in ``benchmarks/data/flex_starts.npz`` (built by
    ``make_starts``; rebuilt 2026-12-14 once numeric.admissible kept corners from going
    flat: the first 17a start, of commit 6bfdc35, had an interior corner 0.26 degrees
    from flat, and its flexions a degenerate vertex star): the start pipeline of 17a and 22
    (make_flexible, then extrapolate) is chaotic -- a rounding-level change in any
    solver it uses gives another pair M, M' -- so speed work must compare the solver
    on the same problems.  ``rebuild=True`` builds them with the current code."""
    if rebuild or not STARTS.exists():
        return make_starts()
    d = np.load(STARTS)
    out = {}
    for row in ("17a", "22"):
        F = d[row + "_F"]
        out[row] = ("interpolate", (QuadMesh(d[row + "_M"], F, (4, 4)), QuadMesh(d[row + "_Mp"], F, (4, 4))))
    out["5/23l"] = ("handle", QuadMesh(d["5_23l_V"], d["5_23l_F"], (6, 6)))
    return out


def make_starts():
    out = {}
    for row, seed in (("17a", 4), ("22", 0)):
        M, Mp, _ = second_position(random_skew_grid(3, 3, seed=seed), t=0.6)
        out[row] = ("interpolate", (M, Mp))
    out["5/23l"] = ("handle", cylinder_moebius_grid())
    return out


def run_row(kind, data):
    if kind == "interpolate":
        return interpolate(data[0], data[1], n_positions=20)
    from qmm.pipelines.flexion import handle_within_reach     # the given mesh held; range within reach
    res = handle_within_reach(data, None, 20, 0.05)[0]
    if not res.success:        # the given mesh does not flex (5/23l): every mesh free, as in the paper
        res = handle_within_reach(data, None, 20, 0.05, free_base=True)[0]
    return res


def certified_columns(row, kind, res, reuse_polish: bool = True):
    """The row's flexion through the certified pipeline (qmm.pipelines): polish (all meshes
    free for the 3.5.3 interpolation; the given mesh held for the handle-driven 3.5.2), the
    certificate at its default tol, positions added where Theorem 3.2 needs more).  An exact
    flexion (polished to machine precision: its M_0, moved or not, flexes) is certified with
    that M_0 held.  ``reuse_polish``: PipelineOptions.reuse_polish (a sequence the solver polished
    with the loop's options is not polished again, notes/dup8.md)."""
    from qmm.pipelines import PipelineOptions, StageTime, certified_sequence
    free = not res.exact and (kind == "interpolate" or res.meta.get("input_position", 0) is None)
    pr = certified_sequence(res.sequence, PipelineOptions(free_base=free, reuse_polish=reuse_polish),
                            reference=int(res.reference),
                            solve=StageTime(res.time, res.iterations, 1))
    st = pr.stages
    print(f"  [{row}] pipeline: {pr.summary()}; {pr.stop}; " + " | ".join(pr.notes), file=sys.stderr, flush=True)
    verdict = pr.verdict + (", premises hold" if pr.premises_hold else
                            (f", rests on the defect ({pr.rests_on_defect})" if pr.rests_on_defect else ""))
    total = sum(st[k].seconds for k in ("solve", "polish", "certify", "densify"))
    share = 100.0 * st["polish"].seconds / total if total > 0 else 0.0
    return [str(pr.n_positions), f"{st['polish'].seconds:.2f} ({st['polish'].iterations})", f"{share:.0f} %",
            f"{st['certify'].seconds + st['densify'].seconds:.2f}", f"{pr.e_max:.1e}", f"{pr.defect:.1e}", verdict]


#: Short names of the LM stages (numeric.sequence.solve) in the iteration columns.
STAGE_ABBREV = {"positions": "pos", "derivatives": "der", "joint": "joint", "isometry": "iso"}


def lm_stage_iterations(stages) -> list:
    """``[(name, iterations)]`` of LM stage reports: ``(name, LMResult.short_report())`` pairs
    (FlexionResult.meta["stages"]) or ``"name: report"`` strings (numeric.refine's rounds)."""
    import re
    out = []
    for st in stages:
        name, rep = st if isinstance(st, (tuple, list)) else st.split(": ", 1)
        m = re.search(r"after (\d+) iterations", rep)
        out.append((name, int(m.group(1)) if m else -1))
    return out


def stage_text(stages) -> str:
    """'pos 9 / der 10 / joint 0' for LM stage reports (see :func:`lm_stage_iterations`)."""
    return " / ".join(f"{STAGE_ABBREV.get(n, n)} {k}" for n, k in lm_stage_iterations(stages)) or "no LM"


def iteration_text(res) -> str:
    """Every iteration of a numeric.flexion result by what ran: the LM stages (each stage's
    count: issue 12 item 2 asks <= 10 per stage), the closure start's Gauss-Newton iterations
    (numeric.closure, an interpolation of a 3x3), the continuation's corrector iterations
    (steps, largest per step not recorded) and the polish's iterations (every stage and
    position together)."""
    import re
    parts = []
    lm = res.meta.get("stages") or []
    if lm:
        parts.append(stage_text(lm))
    if res.meta.get("free_base_start"):
        from qmm.pipelines.flexion import FREE_BASE_POSITIONS
        head = f"every mesh free on {FREE_BASE_POSITIONS} positions"
        parts[-1:] = [f"{head}: {parts[-1]}" if parts else head]
    note = str(res.meta.get("closure", ""))
    m = re.search(r"in (\d+) Gauss-Newton iterations", note)
    if m:
        st = re.search(r"\(Gauss-Newton (\d+) \+ (\d+)\)", note)      # the isogonal start's two stages
        parts.append(f"closure GN {m.group(1)}" + (f" ({st.group(1)} projection + {st.group(2)} closing)"
                                                   if st else ""))
    if res.continuation is not None:
        c = res.continuation
        parts.append(f"continuation {c.corrector_iterations} corr. / {c.steps} steps")
    if res.polish is not None:
        parts.append(f"polish {res.polish.iterations}")
    return "; ".join(parts) or "0"



def joint_problem(kind, data):
    """The joint problem of (21) for the row (order 2, derivatives initialised as in
    numeric.flexion), from the linearly interpolated / copied start."""
    if kind == "interpolate":
        A, B = data[0].V, data[1].V
        lam = np.linspace(0, 1, 20)[:, None, None]
        P = (1 - lam) * A + lam * B
        F = data[0].F
    else:
        P = np.repeat(data.V[None], 20, axis=0)
        F = data.F
    s = mesh_scale(P[0], F)
    P = P / s
    N, nV = P.shape[:2]
    lay = VariableLayout()
    X = lay.add("X", P.reshape(-1, 3)).reshape(N, nV, 3)
    D = [initial_derivatives(P[k], F, 2) for k in range(N)]
    D1 = lay.add("D1", np.concatenate([d[0] for d in D])).reshape(N, nV, 3)
    D2 = lay.add("D2", np.concatenate([d[1] for d in D])).reshape(N, nV, 3)
    w = Weights()
    blocks = e_iso(F, X[1:], np.repeat(X[:1], N - 1, axis=0), w) + e_flex(F, X, D1, D2, 2, 0, w)
    return Problem(lay, blocks, partition=position_partition([X, D1, D2], 0))


def compare_lm(prob, iterations=40):
    """Time for our LM and for least_squares(trf) to first reach the same cost."""
    times, t0 = [], [None]

    def cb(k, n, note):
        times.append(time.perf_counter() - t0[0])
    t0[0] = time.perf_counter()
    ours = levenberg_marquardt(prob, LMOptions(max_iterations=iterations), callback=cb)
    ours_hist = ours.cost_history[1:1 + len(times)]
    rec = []
    t1 = time.perf_counter()

    def fun(x):
        r = prob.residuals(x)
        rec.append((time.perf_counter() - t1, 0.5 * float(r @ r)))
        return r
    ls = least_squares(fun, prob.x0, jac=lambda x: prob.jacobian(x), method="trf",
                       tr_solver="lsmr", x_scale=1.0, ftol=1e-15, xtol=1e-15, gtol=1e-15,
                       max_nfev=30)
    target = max(ours.cost, ls.cost)
    t_ours = next((t for t, F in zip(times, ours_hist) if F <= target), float("nan"))
    t_ls = next((t for t, F in rec if F <= target), float("nan"))
    return dict(target=target, ours_cost=ours.cost, ls_cost=ls.cost, t_ours=t_ours, t_ls=t_ls,
                ours_it=ours.iterations, ls_nfev=ls.nfev, ours_total=ours.time,
                ls_total=rec[-1][0] if rec else float("nan"))


SOLVERS = ("blockarrow", "multifrontal", "cholmod", "pardiso", "qdldl", "splu", "spsolve", "dense")


def compare_solvers(prob, repeats=5):
    """One factorisation + solve of the LM system as numeric.lm forms it (sparse ``A`` and the dense
    c_fl,norm rows as ``G``, numeric.lm.normal_equations; each backend handles ``G`` its way)."""
    r, J = prob.evaluate(prob.x0)
    A, G, g = normal_equations(r, J, dense_rows(J))
    mu = 1e-6 * A.diagonal().max()
    out = {}
    for name in SOLVERS:
        if name != "blockarrow" and name not in available_solvers():
            out[name] = None
            continue
        s = make_spd_solver(name, structure=prob.block_structure)
        s(A, mu, -g, lowrank=G)  # symbolic analysis
        best = float("inf")
        for k in range(repeats):            # best of the repeats, CPU time (the machine is shared)
            t = time.process_time()
            s(A, mu * (1 + k), -g, lowrank=G)
            best = min(best, time.process_time() - t)
        out[name] = best
    return A.shape[0], A.nnz, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--markdown", action="store_true", help="print Markdown tables")
    ap.add_argument("--no-certify", action="store_true", help="skip the certified pipeline of the first table")
    ap.add_argument("--only-flexions", action="store_true", help="print the first table only")
    ap.add_argument("--repeat", type=_common.positive_int, default=1,
                    help="runs per row of the first table, the least CPU shown (default 1)")
    ap.add_argument("--repeat-polish", action="store_true",
                    help="the certified pipeline polishes again a sequence its solver already polished "
                         "(PipelineOptions(reuse_polish=False); the default reuses it)")
    args = ap.parse_args()
    md = args.markdown
    n_mod = _common.warm_imports()
    print(_common.header("flex: Table 1", libraries=True, repeat=args.repeat,
                         extra=(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}",
                                f"{n_mod} modules imported before timing")) + "\n")
    S = starts()
    hdr = ["row", "|V|", "|F|", "N", "#it ours/paper", "iterations by stage (LM per stage)", "T [s] ours/paper",
           "E_max ours/paper", "E_2 ours/paper", "ok", "N certified", "polish T [s] (#it)", "polish share",
           "certify+densify T [s]", "E_max certified", "defect [rad] (tol 1e-8)", "verdict",
           "CPU [s] solve + cert ours / paper", "wall [s] solve + cert", "ratio ours/paper (CPU)"]
    rows, ratios = [], []
    for row, (kind, data) in S.items():
        p = PAPER[row]
        nF = (data[0] if kind == "interpolate" else data).F.shape[0]
        cpu = float("inf")
        for _ in range(max(1, args.repeat)):        # the run with the least CPU time is shown
            _common.cold_caches()                  # each run pays for its own symbolic analyses
            c0, t0 = time.process_time(), time.perf_counter()
            res_k = run_row(kind, data)
            cert_k = ["-"] * 7 if args.no_certify or not res_k.success else certified_columns(row, kind, res_k,
                                                                                                   not args.repeat_polish)
            cpu_k, wall_k = time.process_time() - c0, time.perf_counter() - t0
            if cpu_k < cpu:
                res, cert, cpu, wall = res_k, cert_k, cpu_k, wall_k
        ratios.append(cpu / p[3])
        rows.append([row, str(res.positions.shape[1]), str(nF), str(res.positions.shape[0]),
                     f"{res.iterations} / {p[2]}", iteration_text(res), f"{res.time:.2f} / {p[3]}",
                     f"{res.metrics.emax:.1e} / {p[4]:.1e}", f"{res.metrics.e2:.1e} / {p[5]:.1e}",
                     "yes" if res.success else "NO: " + res.reason, *cert, f"{cpu:.2f} / {p[3]}",
                     f"{wall:.2f}", f"{cpu / p[3]:.1f}"])
    _table(hdr, rows, md)
    print(f"\nCPU time ours/paper ({'solve only' if args.no_certify else 'solve + certified pipeline'}): "
          f"median {float(np.median(ratios)):.1f}, best {min(ratios):.1f}, worst {max(ratios):.1f}; "
          f"load average {_common.load():.1f}")
    if args.only_flexions:
        return
    print("\n# Where a row's time goes (cProfile shares)\n")
    hdr = ["row", "total CPU [s]", "closure start (numeric.closure)", "Jacobian assembly", "J^T J, J^T r",
           "factorisation + solve", "initial derivatives", "dense SVDs (polish, derivatives)",
           "rest (Python: LM, goals, metrics)", "polish (all of it)", "continuation (all of it)"]
    rows = []
    for row, (kind, data) in S.items():
        p = profile_row(kind, data)
        rows.append([row, f"{p['total']:.2f}"] + [f"{100 * p[k] / p['total']:.0f} %"
                                                 for k in ("closure", "assemble", "normal", "solve", "init",
                                                           "svd", "rest", "polish", "continuation")])
    _table(hdr, rows, md)
    print("\n# LM vs scipy.optimize.least_squares(trf, sparse Jacobian, lsmr): joint energy (21), "
          "same residuals, same start\n")
    hdr = ["row", "target F", "ours: t to target [s] (it)", "least_squares: t to target [s] (nfev)",
           "ratio ls/ours", "final F ours / ls"]
    rows = []
    for row, (kind, data) in S.items():
        if row == "5/23l":
            continue          # least_squares needs minutes here: left out to keep the run short
        c = compare_lm(joint_problem(kind, data))
        rows.append([row, f"{c['target']:.2e}", f"{c['t_ours']:.3f} ({c['ours_it']})",
                     f"{c['t_ls']:.3f} ({c['ls_nfev']})", f"{c['t_ls'] / c['t_ours']:.1f}",
                     f"{c['ours_cost']:.1e} / {c['ls_cost']:.1e}"])
    _table(hdr, rows, md)
    print("\n# SPD solve of (J^T J + mu I) h = -g, one numeric factorisation + solve [ms CPU, best of 5]\n")
    hdr = ["row", "n", "nnz(A) (without the c_fl,norm rows)", *SOLVERS]
    rows = []
    for row, (kind, data) in S.items():
        n, nnz, t = compare_solvers(joint_problem(kind, data))
        rows.append([row, str(n), str(nnz)] + [("n/a" if t[k] is None else f"{1e3 * t[k]:.1f}")
                                                for k in SOLVERS])
    _table(hdr, rows, md)


def profile_row(kind, data):
    """Shares of a row's CPU time (cProfile with ``time.process_time`` as its clock,
    so a little slower than the timed run): the closure start (numeric.closure), Jacobian assembly (Problem.evaluate),
    normal matrix (J^T J, J^T r and the transposes: scipy's sparse products),
    factorisation + solve (the SPD solver), initial derivatives, dense SVDs
    (numpy's, own time: the polish's minimum-norm steps and derivatives), and the
    rest (Python in LM / flexion / polish, goals, metrics).  The first columns are
    cumulative times of their entry points, the polish's calls included."""
    import cProfile
    import pstats
    pr = cProfile.Profile(time.process_time)
    pr.enable()
    run_row(kind, data)
    pr.disable()
    st = pstats.Stats(pr).stats
    total = sum(v[2] for v in st.values())      # tottime of everything

    def cum(pred):
        return sum(v[3] for k, v in st.items() if pred(k))

    def tot(pred):
        return sum(v[2] for k, v in st.items() if pred(k))
    assemble = cum(lambda k: k[0].endswith("problem.py") and k[2] == "evaluate")
    # the solver entry points: SPDSolver.__call__ (numeric/sparse/base.py) and the
    # adapters of numeric/sparse/linsolve.py (the multifrontal and "auto" ones)
    entry = (os.path.join("sparse", "base.py"), os.path.join("sparse", "linsolve.py"))
    solve = cum(lambda k: k[0].endswith(entry) and k[2] == "__call__")
    init = cum(lambda k: k[0].endswith("scenarios.py") and k[2] == "initial_derivatives")
    normal = tot(lambda k: "csr_matmat" in k[2] or "csr_tocsc" in k[2] or "csr_matvec" in k[2])
    svd = tot(lambda k: k[0].endswith(os.path.join("linalg", "_linalg.py")) and k[2] == "svd")
    # the closure start of a 3x3 interpolation (its own Gauss-Newton and branch tracing: numpy on
    # 3-vectors, none of the categories above); the polish and the continuation as wholes (they
    # overlap the categories above)
    closure = cum(lambda k: k[0].endswith("closure.py") and k[2] == "flexible_candidates")
    polish = cum(lambda k: k[0].endswith("polish.py") and k[2] == "polish_sequence")
    continuation = cum(lambda k: k[0].endswith("continuation.py") and k[2] == "handle_continuation")
    return dict(total=total, closure=closure, assemble=assemble, normal=normal, solve=solve, init=init,
                svd=svd, rest=total - closure - assemble - normal - solve - init - svd, polish=polish,
                continuation=continuation)


def _table(hdr, rows, md):
    if md:
        print("| " + " | ".join(hdr) + " |")
        print("|" + "---|" * len(hdr))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        w = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(hdr)]
        print("  ".join(h.ljust(w[k]) for k, h in enumerate(hdr)))
        for r in rows:
            print("  ".join(c.ljust(w[k]) for k, c in enumerate(r)))


if __name__ == "__main__":
    main()
