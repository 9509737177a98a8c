"""Levenberg-Marquardt after Madsen, Nielsen & Tingleff (2004), section 3.2.

Implements their Algorithm 3.16 for ``F(x) = 1/2 ||r(x)||^2`` (the paper's
energies (21) are ``E = 2F``), as the paper's "Implementation details" (sec. 5)
prescribe (damping parameter 1e-6):

    A = J^T J,  g = J^T r,  mu = tau * max_i A_ii,  nu = 2
    repeat
        solve (A + mu I) h = -g                      (sparse Cholesky, numeric.sparse.linsolve;
                                                      dense rows of J as a low-rank term)
        if ||h|| <= eps2 (||x|| + eps2): stop (STEP)
        rho = (F(x) - F(x + h)) / (L(0) - L(h)),  L(0) - L(h) = h^T (mu h - g) / 2
                                                     (-h^T g - ||J h||^2 / 2 for an inexact h)
        if rho > 0: x = x + h; recompute A, g; mu *= max(1/3, 1 - (2 rho - 1)^3); nu = 2
                    stop if ||g||_inf <= eps1 (GRADIENT)
        else:       mu *= nu; nu *= 2
    until k >= kmax (MAX_ITERATIONS)

``k`` counts every iteration, accepted or not, as in Algorithm 3.16.

Deviations, all documented in the result: a factorisation that breaks down
(``A + mu I`` not numerically positive definite) counts as a rejected step
(``mu *= nu; nu *= 2``); a non-finite ``F(x + h)`` likewise, and a trial
point outside the caller's admissible set (``admissible``); an optional
``eps3`` stops when ``F <= eps3`` (off by default); blocks that hold data
fixed during one iteration (the closest points of (19)) are updated at every
accepted iterate, before ``A`` and ``g`` are recomputed (3.1); an optional
stall test (``stall_iterations``) stops LM when ``F`` no longer falls; an
optional faster damping decrease (``fast_decrease``) for steps whose gain
ratio is at least 1/2.  (Not a deviation: the start's stopping tests run before
``J^T J`` is formed, so a run that ends there -- capped at 0 iterations, or at
its goal -- does not form it; :func:`_gradient_and_damping`.)

The solver never claims more than it reached: the result records the
termination reason; ``converged`` means only that a stopping test of
Algorithm 3.16 (or ``eps3``) fired, not that the residual is small.
"""
from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional

import numpy as np
import scipy.sparse as sp
try:                                   # scipy's compiled CSR kernels (private; _CachedNormalEquations)
    from scipy.sparse import _sparsetools
except ImportError:                    # pragma: no cover - a scipy without it: the plain product
    _sparsetools = None

from .sparse.base import AnalysisCache, NotPositiveDefinite
from .sparse.heap import retained_heap
from .sparse.linsolve import dense_rows, make_spd_solver
from .sparse.pcg import PCGOptions
from .problem import Problem
from .tolerances import LM_EPS1, LM_EPS2, LM_MU_MAX, LM_STALL_DECREASE, LM_TAU

__all__ = ["LMOptions", "LMResult", "Termination", "levenberg_marquardt", "normal_equations"]


class Termination(enum.Enum):
    """Why LM stopped (value: a one-line message)."""

    GRADIENT = "gradient small: ||g||_inf <= eps1"
    STEP = "step small: ||h|| <= eps2 (||x|| + eps2)"
    COST = "cost small: F <= eps3"
    GOAL = "goal reached: the caller's test of the iterate holds"
    MAX_ITERATIONS = "iteration limit: k >= kmax"
    DAMPING_OVERFLOW = "damping mu overflowed: no step reduces F"
    STALLED = "stalled: F fell by less than stall_decrease over stall_iterations iterations"
    NON_FINITE = "residual or Jacobian not finite at the start"

    @property
    def message(self) -> str:
        return self.value

    @property
    def converged(self) -> bool:
        return self in (Termination.GRADIENT, Termination.STEP, Termination.COST, Termination.GOAL)


@dataclass(frozen=True)
class LMOptions:
    """Options of Algorithm 3.16 (Madsen et al. 2004).

    tau : initial damping ``mu0 = tau * max diag(J^T J)``; the paper uses 1e-6.
    eps1 : gradient tolerance on ``||g||_inf``.
    eps2 : relative step tolerance.
    eps3 : stop when ``F <= eps3`` (0 = off, as in Algorithm 3.16).
    max_iterations : ``kmax``.
    linear_solver : backend of :func:`numeric.sparse.linsolve.make_spd_solver`.
    stall_iterations, stall_decrease : stop (not converged) when ``F`` fell by
        less than the fraction ``stall_decrease`` over the last
        ``stall_iterations`` iterations (0 = off, as in Algorithm 3.16): LM
        crawling along the boundary of the caller's admissible set.
    pcg : options of the inexact backend ``linear_solver="pcg"``
        (numeric.sparse.pcg: CG tolerance and cap per step).
    fast_decrease : on an accepted step with gain ratio ``rho >= 1/2`` take
        Nielsen's largest decrease ``mu *= 1/3`` (off: ``mu *= max(1/3, 1 -
        (2 rho - 1)^3)``, Algorithm 3.16, which at the ``rho ~ 0.7`` of the
        linearly converging refined problems lowers mu by 6 % per step).
    """

    tau: float = LM_TAU
    eps1: float = LM_EPS1
    eps2: float = LM_EPS2
    eps3: float = 0.0
    max_iterations: int = 200
    linear_solver: str = "auto"
    stall_iterations: int = 0
    stall_decrease: float = LM_STALL_DECREASE
    fast_decrease: bool = False
    pcg: PCGOptions = PCGOptions()


@dataclass(frozen=True)
class LMResult:
    """What LM reached.

    x : (n_free,) free variables at the end; z : full variable vector.
    cost_history : F after the start and after every iteration (len = iterations + 1).
    linear_iterations : CG iterations of the inexact backend ``"pcg"`` (0 for a direct solver).
    """

    x: np.ndarray
    z: np.ndarray
    initial_cost: float
    cost: float
    cost_history: np.ndarray
    iterations: int
    accepted: int
    termination: Termination
    gradient_norm: float
    mu: float
    time: float
    linear_solver: str
    n_free: int
    n_residuals: int
    factorisation_failures: int = 0
    linear_iterations: int = 0
    energies: Dict[str, float] = field(default_factory=dict)
    max_constraints: Dict[str, float] = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        """A stopping test of Algorithm 3.16 fired (not: the residual is zero)."""
        return self.termination.converged

    @property
    def message(self) -> str:
        return self.termination.message

    def short_report(self) -> str:
        return (f"LM: {self.termination.name.lower()} after {self.iterations} iterations "
                f"({self.accepted} accepted), F {self.initial_cost:.3e} -> {self.cost:.3e}, "
                f"||g||_inf {self.gradient_norm:.1e}, {self.time:.3f} s")

    def full_report(self) -> str:
        lines = [self.short_report(),
                 f"  termination: {self.termination.message}",
                 f"  variables {self.n_free} free, residuals {self.n_residuals}, "
                 f"linear solver {self.linear_solver}, final mu {self.mu:.3e}, "
                 f"factorisation failures {self.factorisation_failures}"]
        if self.energies:
            lines.append("  energy (lambda * sum c^2) and max |c| by block:")
            for name, e in self.energies.items():
                lines.append(f"    {name:<12} {e:.3e}   max|c| {self.max_constraints.get(name, float('nan')):.3e}")
        return "\n".join(lines)


def normal_equations(r: np.ndarray, J: sp.spmatrix, dense: np.ndarray):
    """The normal equations of one LM iteration: ``(A, G, g)`` with
    ``J^T J = A + G G^T``, ``A = J_rest^T J_rest`` sparse (CSR), ``G =
    J_dense^T`` (CSC, None without dense rows) for the rows ``dense``
    (numeric.sparse.linsolve.dense_rows), and ``g = J^T r``.  Keeping the dense rows
    out of ``A`` keeps it sparse (c_fl,norm (17) alone would put a dense
    ``(3 |V|)^2`` block per position into it)."""
    J = sp.csr_matrix(J)
    if dense.size == 0:
        JT = J.T.tocsr()
        return (JT @ J).tocsr(), None, JT @ r
    keep = np.ones(J.shape[0], dtype=bool)
    keep[dense] = False
    Js, G = J[keep], J[dense].T.tocsc()
    JsT = Js.T.tocsr()
    return (JsT @ Js).tocsr(), G, JsT @ r[keep] + G @ r[dense]


class _CachedNormalEquations:
    """:func:`normal_equations` for one LM run, the bookkeeping of a fixed
    Jacobian pattern done once (and shared with later runs on the same pattern,
    :data:`_NORMAL_ANALYSES`): the rows kept (not dense), the permutation that
    transposes ``J_rest`` (``J_rest^T`` has a fixed pattern too), and the
    symbolic pass of ``A = J_rest^T J_rest`` (the bound on its entries); the
    numeric pass is scipy's own CSR product kernel (``_sparsetools.csr_matmat``,
    what ``@`` calls after its symbolic pass) into fresh arrays of that bound,
    pruned as ``@`` prunes them (the kernel drops exact zeros, so ``A``'s
    pattern may change with the values, as with ``@``).  The same
    kernel on the same inputs: ``A``, ``G`` and ``g`` equal
    :func:`normal_equations`' bit for bit (tests/test_lm_cache.py).

    Measured against a cached scatter (products of the entries of each row
    pair gathered, summed by ``np.add.reduceat`` into the cached upper
    triangle): 4.2 / 15.8 / 73.6 ms at 16 / 49 / 169 vertices (the sums
    alone), against 1.6 / 5.4 / 19.9 ms for this and 2.3 / 8.0 / 29.8 ms for
    scipy's ``@`` (benchmarks/lm_iteration.py systems, notes/kern4.md):
    scipy's compiled SpGEMM is the faster kernel; what is cached is the work
    around it.  Falls back to :func:`normal_equations` for a Jacobian of
    another pattern, or a scipy without the kernel."""

    _FIELDS = ("_sel", "_tperm", "_keep", "_dense", "_kernel", "_maxnnz", "_JsT_pattern", "_Js_pattern",
               "_Js_shape", "_idt")

    def __init__(self):
        self._key = None

    def _analyse(self, J: sp.csr_matrix, dense: np.ndarray) -> None:
        """The bookkeeping of ``J``'s pattern and ``dense``: from :data:`_NORMAL_ANALYSES` when an
        earlier LM run analysed them (every stage of a staged solve and every run of an
        interpolation schedule builds a new problem on a pattern seen before), else
        :meth:`_analyse_new`.  The cached arrays are read-only for their users."""
        extra = [np.asarray(dense, dtype=np.int64), np.asarray(J.shape, dtype=np.int64)]
        hit = _NORMAL_ANALYSES.get(J, extra)
        if hit is not None:
            for name, value in zip(self._FIELDS, hit):
                setattr(self, name, value)
        else:
            self._analyse_new(J, dense)
            value = tuple(getattr(self, f, None) for f in self._FIELDS)
            if _nbytes(value) + 8 * (J.indptr.size + J.indices.size) <= NORMAL_CACHE_MAX_BYTES:
                _NORMAL_ANALYSES.put(J, extra, value)
        self._key = (J.indptr, J.indices, J.shape)

    def _analyse_new(self, J: sp.csr_matrix, dense: np.ndarray) -> None:
        n_rows = J.shape[0]
        keep = np.ones(n_rows, dtype=bool)
        keep[dense] = False
        cnt = np.diff(J.indptr)
        starts = J.indptr[:-1][keep].astype(np.int64)
        kc = cnt[keep].astype(np.int64)
        self._sel = np.repeat(starts - np.concatenate([[0], np.cumsum(kc)[:-1]]), kc) + np.arange(int(kc.sum()))
        Js = J[keep]
        JsT = Js.T.tocsr()
        # J_rest^T = the entries of J_rest in column order, rows ascending within a column (csr_tocsc)
        col = Js.indices.astype(np.int64)
        self._tperm = np.lexsort((np.arange(col.size), col))
        self._keep, self._dense = keep, dense.copy()
        self._kernel = getattr(_sparsetools, "csr_matmat", None)
        maxnnz = getattr(_sparsetools, "csr_matmat_maxnnz", None)
        if self._kernel is None or maxnnz is None or not hasattr(JsT, "_get_index_dtype"):
            self._kernel = None
            return
        # what scipy's ``JsT @ Js`` does (scipy.sparse._compressed._matmul_sparse), its symbolic
        # pass done here once: the index type, the bound on the product's entries
        arrays = (JsT.indptr, JsT.indices, Js.indptr, Js.indices)
        idt = JsT._get_index_dtype(arrays)
        cast = [np.asarray(a, dtype=idt) for a in arrays]
        self._maxnnz = int(maxnnz(Js.shape[1], Js.shape[1], *cast))
        idt = JsT._get_index_dtype(arrays, maxval=self._maxnnz)
        self._JsT_pattern = (np.asarray(JsT.indptr, dtype=idt), np.asarray(JsT.indices, dtype=idt))
        self._Js_pattern = (np.asarray(Js.indptr, dtype=idt), np.asarray(Js.indices, dtype=idt))
        self._Js_shape, self._idt = Js.shape, idt

    def _matches(self, J, dense) -> bool:
        if self._key is None:
            return False
        ip, ix, shape = self._key
        same = (J.indptr is ip and J.indices is ix) or (
            J.shape == shape and ip.size == J.indptr.size and ix.size == J.indices.size
            and np.array_equal(ip, J.indptr) and np.array_equal(ix, J.indices))
        return same and J.shape == shape and np.array_equal(dense, self._dense)

    def __call__(self, r: np.ndarray, J: sp.spmatrix, dense: np.ndarray):
        J = sp.csr_matrix(J)
        if J.data.dtype != np.float64:
            return normal_equations(r, J, dense)
        if not self._matches(J, dense):
            self._analyse(J, dense)
        if self._kernel is None or self._maxnnz == 0:
            return normal_equations(r, J, dense)
        Jd = J.data[self._sel]
        JsT_data = Jd[self._tperm]
        tip, tix = self._JsT_pattern
        sip, six = self._Js_pattern
        n = self._Js_shape[1]
        # the numeric pass of scipy's product into fresh arrays of the symbolic bound; the
        # kernel keeps only nonzero sums (an exact zero drops out, as with ``@``), and the
        # constructor prunes the arrays to the entries written, as scipy's product does
        aip = np.empty(n + 1, dtype=self._idt)
        aix = np.empty(self._maxnnz, dtype=self._idt)
        Ax = np.empty(self._maxnnz)
        self._kernel(n, n, tip, tix, JsT_data, sip, six, Jd, aip, aix, Ax)
        A = sp.csr_matrix((Ax, aix, aip), shape=(n, n))
        JsT = sp.csr_matrix((JsT_data, tix, tip), shape=(self._Js_shape[1], self._Js_shape[0]), copy=False)
        if self._dense.size == 0:
            return A, None, JsT @ r
        G = J[self._dense].T.tocsc()
        return A, G, JsT @ r[self._keep] + G @ r[self._dense]


#: The pattern analyses of :class:`_CachedNormalEquations`, shared across LM runs (read-only; emptied
#: by benchmarks/_common.cold_caches like the solvers' analysis caches).
_NORMAL_ANALYSES = AnalysisCache()

#: Largest analysis (bytes, with the copy of the Jacobian's pattern) :data:`_NORMAL_ANALYSES` keeps after
#: its run: ~32 bytes per Jacobian entry, 25 MiB at 169 vertices / N = 20 (where it saves 1-4 ms per
#: iteration of a 10-iteration run), ~85 MiB at 625 (where the factorisation takes seconds): larger ones are
#: not kept, so that no run holds memory for the next beyond the solvers' own caches.
NORMAL_CACHE_MAX_BYTES = 32 * 2 ** 20


def _nbytes(value) -> int:
    """Bytes of the numpy arrays in ``value`` (nested tuples)."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, tuple):
        return sum(_nbytes(v) for v in value)
    return 0


def _initial_damping(A, G, tau: float) -> float:
    """``mu0 = tau * max diag(J^T J)`` (Algorithm 3.16), ``tau`` if the diagonal vanishes;
    the diagonal of ``G G^T`` (the dense rows) counted."""
    diag = A.diagonal() if G is None else A.diagonal() + np.asarray(G.multiply(G).sum(axis=1)).ravel()
    mu = tau * float(diag.max())
    return tau if mu <= 0.0 else mu


def _gradient_and_damping(r: np.ndarray, J: sp.spmatrix, dense: np.ndarray, tau: float):
    """``(g, mu0)`` of :func:`normal_equations` and :func:`_initial_damping` without forming
    ``J_rest^T J_rest`` (a run that ends at its start -- capped at 0 iterations, numeric.sequence.
    solve's ``rigid_stop`` test, or at its goal -- needs only the start's record).  Bit for bit:
    ``g`` by the same products; the diagonal of ``J_rest^T J_rest`` as the column sums of the
    squared entries of ``J_rest`` in row order (``np.bincount``: from 0, row after row) -- the order
    in which scipy's product kernel (``csr_matmat``) accumulates each diagonal entry, the same
    products ``v * v`` (tests/test_lm9.py checks ``mu0`` and ``||g||_inf`` against the full normal
    equations)."""
    J = sp.csr_matrix(J)
    if dense.size == 0:
        Js, G, g = J, None, J.T.tocsr() @ r
    else:
        keep = np.ones(J.shape[0], dtype=bool)
        keep[dense] = False
        Js, G = J[keep], J[dense].T.tocsc()
        g = Js.T.tocsr() @ r[keep] + G @ r[dense]
    diag = np.bincount(Js.indices, weights=Js.data * Js.data, minlength=J.shape[1])
    if G is not None:
        diag = diag + np.asarray(G.multiply(G).sum(axis=1)).ravel()
    mu = tau * float(diag.max())
    return g, (tau if mu <= 0.0 else mu)


def _converged(g_inf: float, F: float, x, options: LMOptions, goal) -> Optional[Termination]:
    """The stopping tests at an accepted point: gradient, cost, the caller's goal."""
    if g_inf <= options.eps1:
        return Termination.GRADIENT
    if F <= options.eps3:
        return Termination.COST
    if goal is not None and goal(x):
        return Termination.GOAL
    return None


def _trial_cost(problem: Problem, x_new, admissible) -> float:
    """``F`` at the trial point, ``inf`` outside the admissible set."""
    if admissible is not None and not admissible(x_new):
        return float("inf")
    r_new = problem.residuals(x_new)
    return 0.5 * float(r_new @ r_new)


def _gain_ratio(F: float, F_new: float, h, mu: float, g, J=None) -> float:
    """Actual over predicted decrease, ``(F - F_new) / (L(0) - L(h))``;
    -1 when the prediction is not positive or ``F_new`` is not finite.
    ``L(0) - L(h) = -h^T g - ||J h||^2 / 2`` (Madsen et al. 2004, (3.7b)),
    which is ``h^T (mu h - g) / 2`` for the exact step ``(J^T J + mu I) h =
    -g`` (the direct solvers); with ``J`` given (an inexact step,
    numeric.sparse.pcg) the model decrease itself."""
    if J is None:
        denom = 0.5 * float(h @ (mu * h - g))
    else:
        Jh = J @ h
        denom = -float(h @ g) - 0.5 * float(Jh @ Jh)
    return (F - F_new) / denom if (denom > 0 and np.isfinite(F_new)) else -1.0


def _damping_after_accept(mu: float, rho: float, fast: bool) -> float:
    """Nielsen's update after an accepted step (``fast``: ``mu / 3`` once ``rho >= 1/2``)."""
    return mu * (1.0 / 3.0 if (fast and rho >= 0.5) else max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3))


@dataclass
class _Iterate:
    """An accepted point of LM and its normal equations (:func:`normal_equations`)."""

    x: np.ndarray
    F: float
    A: sp.csr_matrix
    G: Optional[sp.csc_matrix]
    g: np.ndarray
    g_inf: float


def _linearise(x, r, J, dense, solve=None, normal=normal_equations) -> _Iterate:
    """``F``, the normal equations and ``||g||_inf`` at ``x`` with residuals ``r``, Jacobian ``J``
    (``normal``: :func:`normal_equations` or a :class:`_CachedNormalEquations`; a solver with
    its own ``normal_equations``, the inexact ``"pcg"``, builds them itself)."""
    A, G, g = getattr(solve, "normal_equations", normal)(r, J, dense)
    return _Iterate(x, 0.5 * float(r @ r), A, G, g, float(np.abs(g).max()))


class _Run:
    """The counters of one LM run and its :class:`LMResult` (``finish``)."""

    def __init__(self, problem, solve, x, F, history, t0):
        self.problem, self.solve, self.history, self.t0 = problem, solve, history, t0
        self.x, self.F, self.F0 = x, F, F
        self.k = self.accepted = self.fails = 0

    def finish(self, term: Termination, g_inf: float, mu: float) -> LMResult:
        p = self.problem
        return LMResult(x=self.x, z=p.full(self.x), initial_cost=self.F0, cost=self.F,
                        cost_history=np.asarray(self.history), iterations=self.k,
                        accepted=self.accepted, termination=term, gradient_norm=g_inf, mu=mu,
                        time=time.perf_counter() - self.t0, linear_solver=self.solve.name,
                        n_free=self.x.size, n_residuals=p.n_residuals,
                        factorisation_failures=self.fails,
                        linear_iterations=getattr(getattr(self.solve, "stats", None), "total_iterations", 0),
                        energies=p.energies(self.x),
                        max_constraints=p.max_abs_constraint(self.x))


def levenberg_marquardt(problem: Problem, options: LMOptions = LMOptions(),
                        x0: Optional[np.ndarray] = None,
                        callback: Optional[Callable[[int, int, str], None]] = None,
                        goal: Optional[Callable[[np.ndarray], bool]] = None,
                        admissible: Optional[Callable[[np.ndarray], bool]] = None,
                        trace: Optional[list] = None) -> LMResult:
    """Minimise ``F = 1/2 ||r||^2`` of ``problem`` by Algorithm 3.16.

    Parameters
    ----------
    problem : numeric.problem.Problem
    options : LMOptions
    x0 : (n_free,) float, optional
        Start (default ``problem.x0``).
    callback : callable ``(k, kmax, note)``, optional
        Called after every iteration (progress; it must not raise).
    goal : callable ``x -> bool``, optional
        A caller's test of success (e.g. E_max <= target); checked at the start
        and after every accepted step, it stops LM with ``Termination.GOAL``.
    admissible : callable ``x -> bool``, optional
        The admissible set (e.g. no face collapsed): a trial point outside it
        counts as a rejected step (``mu *= nu``), like a non-finite ``F``.
    trace : list, optional
        If given, ``(k, F, mu, rho)`` of every iteration is appended to it.

    Returns an :class:`LMResult`; failure to converge is reported there, not raised.
    The iterations run with freed memory kept in the heap (numeric.sparse.heap:
    every iteration's arrays reuse the pages of the last; speed only).
    """
    with retained_heap():
        return _levenberg_marquardt(problem, options, x0, callback, goal, admissible, trace)


def _levenberg_marquardt(problem, options, x0, callback, goal, admissible, trace) -> LMResult:
    """The body of :func:`levenberg_marquardt`."""
    t0 = time.perf_counter()
    solve = make_spd_solver(options.linear_solver, structure=getattr(problem, "block_structure", None),
                            pcg=options.pcg)
    x = (problem.x0 if x0 is None else np.asarray(x0, dtype=np.float64)).copy()
    kmax = int(options.max_iterations)
    problem.update(x)
    r, J = problem.evaluate(x, jacobian=True)
    F0 = 0.5 * float(r @ r)
    history = [F0]
    run = _Run(problem, solve, x, F0, history, t0)
    if not (np.isfinite(F0) and np.all(np.isfinite(J.data))):
        return run.finish(Termination.NON_FINITE, float("nan"), float("nan"))
    if x.size == 0:
        return run.finish(Termination.GRADIENT, 0.0, 0.0)
    dense = dense_rows(J)
    tested = getattr(solve, "normal_equations", None) is None
    if tested:
        # the start's stopping tests before J^T J is formed: a run that ends at its start (capped at
        # 0 iterations: numeric.sequence.solve's rigid_stop test; a stage that starts at its goal)
        # records it without the product -- the same g and mu0, bit for bit (_gradient_and_damping)
        g, mu0 = _gradient_and_damping(r, J, dense, options.tau)
        g_inf = float(np.abs(g).max())
        term = _converged(g_inf, F0, x, options, goal)
        if term is not None or kmax <= 0:
            return run.finish(Termination.MAX_ITERATIONS if term is None else term, g_inf, mu0)
    normal = _CachedNormalEquations()
    it = _linearise(x, r, J, dense, solve, normal)
    mu, nu = _initial_damping(it.A, it.G, options.tau), 2.0
    w = int(options.stall_iterations)

    def stalled(hist):
        return w > 0 and len(hist) > w and hist[-1] > (1.0 - options.stall_decrease) * hist[-1 - w]
    term = None if tested else _converged(it.g_inf, it.F, x, options, goal)
    if term is not None:
        return run.finish(term, it.g_inf, mu)
    while run.k < kmax:
        run.k += 1
        try:
            h = solve(it.A, mu, -it.g, lowrank=it.G)
        except NotPositiveDefinite:
            run.fails += 1
            mu, nu = mu * nu, nu * 2.0
            history.append(it.F)
            if not np.isfinite(mu) or mu > LM_MU_MAX:
                return run.finish(Termination.DAMPING_OVERFLOW, it.g_inf, mu)
            continue
        if np.linalg.norm(h) <= options.eps2 * (np.linalg.norm(it.x) + options.eps2):
            history.append(it.F)
            return run.finish(Termination.STEP, it.g_inf, mu)
        x_new = it.x + h
        F_new = _trial_cost(problem, x_new, admissible)
        rho = _gain_ratio(it.F, F_new, h, mu, it.g, J if getattr(solve, "inexact", False) else None)
        if trace is not None:
            trace.append((run.k, it.F, mu, rho))
        if rho > 0:
            run.accepted += 1
            it.A = it.G = J = None             # the old normal equations go before the new come
            getattr(solve, "release", lambda: None)()      # and a solver's own copies (numeric.sparse.pcg)
            problem.update(x_new)
            r, J = problem.evaluate(x_new, jacobian=True)
            it = _linearise(x_new, r, J, dense, solve, normal)
            run.x, run.F = it.x, it.F
            mu, nu = _damping_after_accept(mu, rho, options.fast_decrease), 2.0
            history.append(it.F)
            if callback is not None:
                callback(run.k, kmax, f"F={it.F:.3e}")
            term = _converged(it.g_inf, it.F, it.x, options, goal)
        else:
            mu, nu = mu * nu, nu * 2.0
            history.append(it.F)
            if callback is not None:
                callback(run.k, kmax, f"F={it.F:.3e} (step rejected)")
            term = Termination.DAMPING_OVERFLOW if (not np.isfinite(mu) or mu > LM_MU_MAX) else None
        if term is None and stalled(history):
            term = Termination.STALLED
        if term is not None:
            return run.finish(term, it.g_inf, mu)
    return run.finish(Termination.MAX_ITERATIONS, it.g_inf, mu)
