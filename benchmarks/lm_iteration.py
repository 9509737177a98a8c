"""Cost of one LM iteration on small refined systems, and its pieces (issue 12 item 3).

Run:  python3 benchmarks/lm_iteration.py [--sizes 16,49,169] [--iterations 10] [--solver auto] [--markdown]
      [--tree PATH] [--compare-solvers multifrontal,blockarrow,cholmod,pardiso]
      [--problems joint,positions] [--positions 20,4]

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


def main():
    ap = _common.parser(__doc__)
    ap.add_argument("--sizes", default="16,49,169")
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--solver", default="auto")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--problems", default="joint", help="joint and/or positions (comma-separated)")
    ap.add_argument("--positions", default="20", help="N, comma-separated (e.g. 20,4)")
    ap.add_argument("--tree", help="import numeric from this checkout (default: this one)")
    ap.add_argument("--compare-solvers", default="",
                    help="also: ms per refactorisation + solve with these backends (e.g. multifrontal,cholmod)")
    args = ap.parse_args()
    # the tree's own benchmarks (refine_scaling puts its checkout first on the path) and numeric
    tree = _common.use_tree(args.tree) if args.tree else ROOT
    from flex_table1 import _table
    print(_common.header("LM iteration cost", extra=(
        *((f"numeric of commit {_common.commit(tree)} ({tree})",) if tree != ROOT else ()),
        f"problems {args.problems}, N = {args.positions}, solver {args.solver}, CPU ms, LM best of 3, "
        "pieces best of 15")) + "\n")
    rows = [measure(int(n), args.iterations, args.solver, int(npos), pb)
            for pb in args.problems.split(",") for npos in args.positions.split(",")
            for n in args.sizes.split(",")]
    import numeric
    print(f"(numeric imported from {Path(numeric.__file__).parent.parent})\n")
    _table(["problem", "N", "|V|", "variables", "solver", "LM CPU [ms/it]", "LM wall [ms/it]", "evaluate + J", "residuals (trial)", "J^T J, J^T r",
            "factorisation + solve", "rest"], rows, args.markdown)
    if args.compare_solvers:
        names = args.compare_solvers.split(",")
        print("\nrefactorisation + solve, CPU ms, best of 5:\n")
        _table(["|V|", "variables"] + names, [compare_solvers(int(n), names) for n in args.sizes.split(",")],
               args.markdown)
    print(f"\nload at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
