"""Cost of one LM iteration on small refined systems, and its pieces (issue 12 item 3).

Run:  python3 benchmarks/lm_iteration.py [--sizes 16,49,169] [--iterations 10] [--solver auto] [--markdown]
      [--tree PATH] [--compare-solvers multifrontal,blockarrow,cholmod,pardiso]
      [--problems joint,positions] [--positions 20,4]
      [--calls [--positions 4,10,20,40]]

The system is the one of benchmarks/refine_scaling.py (a 3x3 skew grid subdivided to |V|
vertices, N = 20 positions, order 2, at the subdivided start): ``joint``, stage (3) of a
refined round (numeric.sequence.solve).  ``--problems positions`` adds stage (1), the
positions alone (E_iso only, order 0), and ``--positions 20,4`` the same at N = 4 (Table 1's
refined rows have N = 4 or 20).  "LM" runs numeric.lm for
``--iterations`` iterations (eps1 = eps2 = 0, so it runs them all) and reports CPU milliseconds
(``time.process_time``) per iteration, best of 3, and the wall milliseconds per iteration (best of
the same 3 runs).  The pieces (best of 15 each, CPU ms, with freed memory kept in the heap as in
LM, numeric.sparse.heap): the residuals and Jacobian (Problem.evaluate), the residuals alone (the
trial point), J^T J and J^T r (as LM forms them: numeric.lm._CachedNormalEquations where it
exists, else numeric.lm.normal_equations), one factorisation + solve of the backend "auto"
picks; "rest" is the LM iteration minus the pieces (LM's bookkeeping, the gain ratio, the damping).
``--calls`` (issue 12 item 3's criterion, "no per-iteration Python overhead that grows with the
number of residual blocks") prints instead, per system, the function calls per LM iteration (Python
calls and calls of C functions, as ``sys.setprofile`` sees them: cProfile's count; and every call of a
BLAS / LAPACK routine of scipy.linalg.blas / .lapack, which the profiler does not see) and the CPU ms per
iteration of the phases of an iteration: evaluation (the residual blocks' ``evaluate`` /
``residuals`` / ``update``), Jacobian assembly (numeric.problem.Problem.evaluate around the
blocks: scaling, concatenation, CSR values), J^T J (numeric.lm._linearise: normal equations and
||g||), factorisation + solve (the solver's ``__call__``) and bookkeeping (the rest of
numeric.lm: damping, gain ratio, step norm, the run's set-up and result).  Counts are of one
``--iterations`` run (set-up included, divided by the iterations); ms best of 3 per phase (phase
timers, no profiler).  A per-position Python loop shows as calls growing linearly with N: the
second table gives the calls added per position (least squares over ``--positions``, default
4,10,20,40 with ``--calls``).
The script runs on older trees too (``--tree``), for before/after tables.
``--solver pcg`` measures the inexact backend (numeric.sparse.pcg, default options) instead: its
"J^T J" column is then its own linearisation (diagonal blocks only) and its "factorisation + solve"
one preconditioner factorisation plus the CG iterations of one step.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository and benchmarks/ on sys.path)
from _common import ROOT  # noqa: E402


def _best(f, n):
    out = float("inf")
    for _ in range(n):
        c0 = time.process_time()
        f()
        out = min(out, time.process_time() - c0)
    return 1e3 * out


def build(n_vertices: int, n_positions: int = 20, problem: str = "joint"):
    """benchmarks/refine_scaling.build_system with ``n_positions`` positions; ``problem``
    ``"joint"`` (positions + velocities + accelerations, order 2) or ``"positions"`` (order 0)."""
    import numpy as np
    import refine_scaling as rs
    if n_positions == rs.N_POSITIONS and problem == "joint":
        return rs.build_system(n_vertices)
    from numeric.energies import Weights
    from numeric.flexion import _build
    from numeric.mesh import MeshSequence
    from numeric.scenarios import initial_derivatives, mesh_scale
    from numeric.starts import random_skew_grid
    from numeric.subdivision import subdivide_sequence
    level = rs.LEVELS[n_vertices]
    base = random_skew_grid(3, 3, seed=0)
    rng = np.random.default_rng(0)
    P0 = base.V[None] + 0.02 * rng.normal(size=(n_positions,) + base.V.shape)
    s = mesh_scale(P0[0], base.F)
    d1, d2 = initial_derivatives(P0 / s, base.F, 2)
    seq = MeshSequence(P0, base.F, base.grid_shape, velocities=d1 * s, accelerations=d2 * s)
    fine = subdivide_sequence(seq, level) if level else seq
    P, F = fine.positions, fine.faces
    s = mesh_scale(P[0], F)
    order = 2 if problem == "joint" else 0
    _, prob = _build(P / s, F, reference=0, fixed=[], order=order, fixed_face=0, weights=Weights(),
                     handle_s=None, D1=fine.velocities / s if order else None,
                     D2=fine.accelerations / s if order else None)
    return prob, {}


def measure(n_vertices: int, iterations: int, solver: str = "auto", n_positions: int = 20,
            problem: str = "joint") -> list:
    from contextlib import nullcontext
    import numeric.lm as lmmod
    from numeric.lm import LMOptions, levenberg_marquardt, normal_equations
    from numeric.sparse import dense_rows, make_spd_solver
    try:
        from numeric.sparse.heap import retained_heap
    except ImportError:             # an older tree
        retained_heap = nullcontext

    prob, _ = build(n_vertices, n_positions, problem)
    x = prob.x0
    opts = LMOptions(max_iterations=iterations, eps1=0.0, eps2=0.0, linear_solver=solver)
    levenberg_marquardt(prob, LMOptions(max_iterations=2, linear_solver=solver))     # warm-up
    lm = wall = float("inf")
    for _ in range(3):
        c0, w0 = time.process_time(), time.perf_counter()
        res = levenberg_marquardt(prob, opts)
        it = max(res.iterations, 1)
        lm = min(lm, 1e3 * (time.process_time() - c0) / it)
        wall = min(wall, 1e3 * (time.perf_counter() - w0) / it)
    heap = retained_heap()
    heap.__enter__()
    r, J = prob.evaluate(x)
    d = dense_rows(J)
    sol = make_spd_solver(solver, structure=prob.block_structure)
    cached = getattr(lmmod, "_CachedNormalEquations", None)
    lin = getattr(sol, "normal_equations", cached() if cached is not None else normal_equations)
    A, G, g = lin(r, J, d)
    mu = 1e-6 * float(A.diagonal().max())
    sol(A, mu, -g, lowrank=G)
    ev = _best(lambda: prob.evaluate(x), 15)
    tr = _best(lambda: prob.residuals(x), 15)
    ne = _best(lambda: lin(r, J, d), 15)
    A, G, g = lin(r, J, d)
    so = _best(lambda: sol(A, mu, -g, lowrank=G), 5)
    heap.__exit__(None, None, None)
    rest = lm - ev - tr - ne - so
    return [problem, str(n_positions), str(n_vertices), str(prob.n_free), sol.name, f"{lm:.1f}", f"{wall:.1f}",
            f"{ev:.2f}", f"{tr:.2f}",
            f"{ne:.2f}", f"{so:.1f}", f"{rest:.1f}"]


#: The phases of an LM iteration that ``--calls`` counts and times (module docstring).
PHASES = ("evaluation", "assembly", "J^T J", "factorisation + solve", "bookkeeping")


def _phase_entries(prob, sol):
    """``{function: phase}`` of the functions that start a phase (module docstring, ``--calls``);
    the phase of Problem.evaluate is "assembly" with the Jacobian, else "evaluation"."""
    import numeric.lm as lmmod
    out = {}
    for cls in {type(b) for b in prob.blocks}:
        for name in ("evaluate", "residuals", "update", "jacobian_values"):
            if hasattr(cls, name):
                out[(cls, name)] = "evaluation"
    pc = type(prob)
    out[(pc, "update")] = out[(pc, "residuals")] = "evaluation"
    out[(pc, "evaluate")] = "assembly"
    out[(lmmod, "_linearise")] = "J^T J"
    out[(type(sol), "__call__")] = "factorisation + solve"
    return out


def _jacobian_asked(args, kwargs) -> bool:
    """Whether a call ``Problem.evaluate(self, x, jacobian=True)`` asks for the Jacobian."""
    return bool(args[2] if len(args) > 2 else kwargs.get("jacobian", True))


def _count_calls(run, entries) -> dict:
    """Function calls (Python and C, ``sys.setprofile`` events) made by ``run()`` in each phase of
    ``entries`` (the innermost phase entered; "bookkeeping" outside every phase)."""
    import sys
    codes = {getattr(owner, name).__code__: phase for (owner, name), phase in entries.items()}
    assembly = {code for code, phase in codes.items() if phase == "assembly"}      # Problem.evaluate
    counts = dict.fromkeys(PHASES, 0)
    stack = []

    def prof(frame, event, arg):
        if event == "call":
            phase = codes.get(frame.f_code)
            if phase is not None:
                if frame.f_code in assembly and not frame.f_locals.get("jacobian", True):
                    phase = "evaluation"
                stack.append((phase, frame))
            counts[stack[-1][0] if stack else "bookkeeping"] += 1
        elif event == "c_call":
            counts[stack[-1][0] if stack else "bookkeeping"] += 1
        elif event == "return" and stack and stack[-1][1] is frame:
            stack.pop()
    saved = _count_f2py_calls()
    sys.setprofile(prof)
    try:
        run()
    finally:
        sys.setprofile(None)
        for module, name, f in saved:
            setattr(module, name, f)
    return counts


def _count_f2py_calls() -> list:
    """Make the BLAS / LAPACK routines of scipy.linalg.blas / .lapack visible to ``sys.setprofile``
    (f2py's routines are neither Python nor C functions to the profiler): each wrapped by a Python
    function, one call per routine call.  Returns ``(module, name, routine)`` to restore.  Routines
    that scipy.linalg's own functions (cho_factor, ...) fetch themselves stay counted as the call
    of that function."""
    import scipy.linalg.blas as blas
    import scipy.linalg.lapack as lapack
    saved = []
    for module in (blas, lapack):
        for name in dir(module):
            f = getattr(module, name)
            if type(f).__name__ == "fortran":
                def call(*args, _f=f, **kwargs):
                    return _f(*args, **kwargs)
                saved.append((module, name, f))
                setattr(module, name, call)
    return saved


def _time_phases(run, entries) -> dict:
    """CPU ms spent by ``run()`` in each phase of ``entries`` (exclusive: a phase entered inside
    another counts for the inner one), measured by timers wrapped around the entry functions;
    "bookkeeping" = the run's CPU minus the phases."""
    import functools
    ms = dict.fromkeys(PHASES, 0.0)
    stack = []

    def wrap(f, phase):
        @functools.wraps(f)
        def timed(*args, **kwargs):
            ph = phase if phase != "assembly" or _jacobian_asked(args, kwargs) else "evaluation"
            stack.append([ph, 0.0])
            t0 = time.process_time()
            try:
                return f(*args, **kwargs)
            finally:
                dt = time.process_time() - t0
                ph, child = stack.pop()
                ms[ph] += 1e3 * (dt - child)
                if stack:
                    stack[-1][1] += dt
        return timed
    saved = []
    for (owner, name), phase in entries.items():
        saved.append((owner, name, owner.__dict__.get(name) if isinstance(owner, type) else getattr(owner, name)))
        setattr(owner, name, wrap(getattr(owner, name), phase))
    try:
        c0 = time.process_time()
        run()
        total = 1e3 * (time.process_time() - c0)
    finally:
        for owner, name, value in reversed(saved):
            if value is None:
                delattr(owner, name)
            else:
                setattr(owner, name, value)
    ms["bookkeeping"] = total - sum(ms[p] for p in PHASES if p != "bookkeeping")
    ms["total"] = total
    return ms


def measure_calls(n_vertices: int, iterations: int, solver: str = "auto", n_positions: int = 20,
                  problem: str = "joint") -> dict:
    """Per LM iteration (``iterations``, eps1 = eps2 = 0): function calls and CPU ms (best of 3) of
    every phase (:data:`PHASES`, module docstring ``--calls``)."""
    from numeric.lm import LMOptions, levenberg_marquardt
    from numeric.sparse import make_spd_solver
    prob, _ = build(n_vertices, n_positions, problem)
    opts = LMOptions(max_iterations=iterations, eps1=0.0, eps2=0.0, linear_solver=solver)
    levenberg_marquardt(prob, LMOptions(max_iterations=2, linear_solver=solver))     # warm-up
    sol = make_spd_solver(solver, structure=prob.block_structure)
    entries = _phase_entries(prob, sol)
    res = []
    counts = _count_calls(lambda: res.append(levenberg_marquardt(prob, opts)), entries)
    it = max(res[-1].iterations, 1)
    best = None
    for _ in range(3):
        ms = _time_phases(lambda: levenberg_marquardt(prob, opts), entries)
        best = ms if best is None else {k: min(v, ms[k]) for k, v in best.items()}
    return {"problem": problem, "N": n_positions, "V": n_vertices, "solver": sol.name,
            "calls": {p: counts[p] / it for p in PHASES}, "ms": {p: v / it for p, v in best.items()}}


def calls_tables(rows, markdown: bool):
    """The ``--calls`` tables: calls / CPU ms per iteration and phase, and the calls (and ms) that one
    more position adds (least-squares slope over the N measured)."""
    import numpy as np
    from flex_table1 import _table
    body = []
    for r in rows:
        cells = [f"{r['calls'][p]:.0f} / {r['ms'][p]:.2f}" for p in PHASES]
        body.append([r["problem"], str(r["N"]), str(r["V"]), r["solver"], *cells,
                     f"{sum(r['calls'].values()):.0f} / {r['ms']['total']:.2f}"])
    print("function calls / CPU ms per LM iteration, by phase:\n")
    _table(["problem", "N", "|V|", "solver", *PHASES, "total"], body, markdown)
    slopes = []
    for key in dict.fromkeys((r["problem"], r["V"]) for r in rows):
        mine = [r for r in rows if (r["problem"], r["V"]) == key]
        if len({r["N"] for r in mine}) < 2:
            continue
        N = np.array([r["N"] for r in mine], dtype=float)

        def slope(vals):
            return float(np.polyfit(N, np.asarray(vals, dtype=float), 1)[0])
        cells = [f"{slope([r['calls'][p] for r in mine]):.1f} / {slope([r['ms'][p] for r in mine]):.3f}"
                 for p in PHASES]
        tot = slope([sum(r["calls"].values()) for r in mine])
        slopes.append([key[0], str(key[1]), ",".join(str(int(n)) for n in N), *cells,
                       f"{tot:.1f} / {slope([r['ms']['total'] for r in mine]):.3f}"])
    if slopes:
        print("\nadded per position (least-squares slope over N): function calls / CPU ms per iteration:\n")
        _table(["problem", "|V|", "N", *PHASES, "total"], slopes, markdown)


def compare_solvers(n_vertices: int, solvers) -> list:
    """CPU ms of one refactorisation + solve (best of 5, after a first call that analyses the
    pattern) of ``(A + G G^T + mu I) h = -g`` at the subdivided start, per backend."""
    from contextlib import nullcontext
    from refine_scaling import build_system
    from numeric.lm import normal_equations
    from numeric.sparse import dense_rows, make_spd_solver
    try:                                # the same heap policy for every backend (as in LM)
        from numeric.sparse.heap import retained_heap
    except ImportError:
        retained_heap = nullcontext
    with retained_heap():
        return _compare(build_system, normal_equations, dense_rows, make_spd_solver, n_vertices, solvers)


def _compare(build_system, normal_equations, dense_rows, make_spd_solver, n_vertices, solvers):
    prob, _ = build_system(n_vertices)
    r, J = prob.evaluate(prob.x0)
    d = dense_rows(J)
    A, G, g = normal_equations(r, J, d)
    mu = 1e-6 * float(A.diagonal().max())
    out = [str(n_vertices), str(prob.n_free)]
    for name in solvers:
        try:
            sol = make_spd_solver(name, structure=prob.block_structure)
            sol(A, mu, -g, lowrank=G)
            out.append(f"{_best(lambda: sol(A, 1.5 * mu, -g, lowrank=G), 5):.1f}")
        except (ImportError, ValueError, MemoryError) as exc:
            out.append(f"- ({type(exc).__name__})")
    return out


def _check_args(ap, args):
    """One-line argparse errors (exit 2) for sizes, problems or N this script has no system for."""
    from refine_scaling import LEVELS
    bad = [n for n in args.sizes.split(",") if not n.isdigit() or int(n) not in LEVELS]
    if bad:
        ap.error(f"--sizes: no system of {', '.join(bad)} vertices; choose from {', '.join(map(str, LEVELS))}")
    bad = [p for p in args.problems.split(",") if p not in ("joint", "positions")]
    if bad:
        ap.error(f"--problems: unknown {', '.join(bad)}; choose from joint, positions")
    bad = [n for n in args.positions.split(",") if not n.isdigit() or int(n) < 2]
    if bad:
        ap.error(f"--positions: N must be integers >= 2, got {', '.join(bad)}")


def main():
    ap = _common.parser(__doc__)
    ap.add_argument("--sizes", default="16,49,169")
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--solver", default="auto")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--problems", default="joint", help="joint and/or positions (comma-separated)")
    ap.add_argument("--positions", default=None,
                    help="N, comma-separated (default 20; with --calls 4,10,20,40)")
    ap.add_argument("--calls", action="store_true",
                    help="function calls and CPU ms per iteration by phase, against N (module docstring)")
    ap.add_argument("--tree", help="import numeric from this checkout (default: this one)")
    ap.add_argument("--compare-solvers", default="",
                    help="also: ms per refactorisation + solve with these backends (e.g. multifrontal,cholmod)")
    args = ap.parse_args()
    if args.positions is None:
        args.positions = "4,10,20,40" if args.calls else "20"
    # the tree's own benchmarks (refine_scaling puts its checkout first on the path) and numeric
    tree = _common.use_tree(args.tree) if args.tree else ROOT
    _check_args(ap, args)       # after use_tree: refine_scaling is imported from the tree measured
    from flex_table1 import _table
    print(_common.header("LM iteration cost", extra=(
        *((f"numeric of commit {_common.commit(tree)} ({tree})",) if tree != ROOT else ()),
        f"problems {args.problems}, N = {args.positions}, solver {args.solver}, CPU ms, LM best of 3, "
        + ("phases best of 3, calls of one run" if args.calls else "pieces best of 15"))) + "\n")
    if args.calls:
        rows = [measure_calls(int(n), args.iterations, args.solver, int(npos), pb)
                for pb in args.problems.split(",") for n in args.sizes.split(",")
                for npos in args.positions.split(",")]
        calls_tables(rows, args.markdown)
        print(f"\nload at the end: {os.getloadavg()[0]:.1f}")
        return
    rows = [measure(int(n), args.iterations, args.solver, int(npos), pb)
            for pb in args.problems.split(",") for npos in args.positions.split(",")
            for n in args.sizes.split(",")]
    import numeric
    print(f"(numeric imported from {Path(numeric.__file__).parent.parent})\n")
    _table(["problem", "N", "|V|", "variables", "solver", "LM CPU [ms/it]", "LM wall [ms/it]", "evaluate + J",
            "residuals (trial)", "J^T J, J^T r", "factorisation + solve", "rest"], rows, args.markdown)
    if args.compare_solvers:
        names = args.compare_solvers.split(",")
        print("\nrefactorisation + solve, CPU ms, best of 5:\n")
        _table(["|V|", "variables"] + names, [compare_solvers(int(n), names) for n in args.sizes.split(",")],
               args.markdown)
    print(f"\nload at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
