"""lm9's bit-for-bit savings on rows 20b and 5/23l (notes/lm9.md).

- numeric.sparse.lsqr.lsqr_batch calls scipy's CSR kernel for its products and block sums:
  the result equals the previous implementation (written out below: ``A @ v`` and
  ``np.bincount``) bit for bit.
- numeric.lm.levenberg_marquardt capped at 0 iterations (numeric.sequence.solve's rigid_stop
  test) no longer forms J^T J: its record equals the one built from the full normal equations.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.catalog import vertex_star
from numeric.lm import LMOptions, _CachedNormalEquations, _initial_damping, levenberg_marquardt
from numeric.scenarios import _second_order_given_first, initial_derivatives, mesh_scale
from numeric.sparse.linsolve import dense_rows
from numeric.sparse.lsqr import _sym_ortho, lsqr_batch


def _lsqr_before(A, b, col_block, nb, atol=1e-6, btol=1e-6, conlim=1e8, iter_lim=None):
    """lsqr_batch as it was before lm9 (main fd58708), verbatim but for the name."""
    A = sp.csr_matrix(A)
    m, n = A.shape
    col_block = np.asarray(col_block, dtype=np.int64)
    row_block = np.zeros(m, dtype=np.int64)
    nz = np.diff(A.indptr) > 0
    row_block[nz] = col_block[A.indices[A.indptr[:-1][nz]]]
    AT = A.T.tocsr()
    eps = np.finfo(np.float64).eps
    if iter_lim is None:
        iter_lim = 2 * int(np.bincount(col_block, minlength=nb).max())
    ctol = 1.0 / conlim if conlim > 0 else 0.0

    def norms(x, blk):
        return np.sqrt(np.bincount(blk, weights=x * x, minlength=nb))

    x = np.zeros(n)
    u = np.asarray(b, dtype=np.float64).copy()
    bnorm = norms(u, row_block)
    beta = bnorm.copy()
    safe = lambda a: np.where(a > 0, a, 1.0)  # noqa: E731
    u = np.where(beta[row_block] > 0, u / safe(beta)[row_block], u)
    v = np.where(beta[col_block] > 0, AT @ u, x)
    alfa = norms(v, col_block)
    v = np.where(alfa[col_block] > 0, v / safe(alfa)[col_block], v)
    w = v.copy()
    rhobar, phibar = alfa.copy(), beta.copy()
    anorm = np.zeros(nb)
    ddnorm = np.zeros(nb)
    xxnorm = np.zeros(nb)
    z = np.zeros(nb)
    cs2 = -np.ones(nb)
    sn2 = np.zeros(nb)
    active = alfa * beta != 0
    itn = 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        while itn < iter_lim and active.any():
            itn += 1
            u = A @ v - alfa[row_block] * u
            beta = norms(u, row_block)
            u = u / safe(beta)[row_block]
            anorm = np.sqrt(anorm ** 2 + alfa ** 2 + beta ** 2)
            v = AT @ u - beta[col_block] * v
            alfa = norms(v, col_block)
            v = v / safe(alfa)[col_block]
            cs, sn, rho = _sym_ortho(rhobar, beta)
            theta = sn * alfa
            rhobar = -cs * alfa
            phi = cs * phibar
            phibar = sn * phibar
            tau = sn * phi
            t1 = phi / rho
            t2 = -theta / rho
            ddnorm = ddnorm + np.bincount(col_block, weights=w * w, minlength=nb) / rho ** 2
            x = np.where(active[col_block], x + t1[col_block] * w, x)
            w = v + t2[col_block] * w
            delta = sn2 * rho
            gambar = -cs2 * rho
            rhs = phi - delta * z
            zbar = rhs / gambar
            xnorm = np.sqrt(xxnorm + zbar ** 2)
            gamma = np.sqrt(gambar ** 2 + theta ** 2)
            cs2 = gambar / gamma
            sn2 = theta / gamma
            z = rhs / gamma
            xxnorm = xxnorm + z ** 2
            acond = anorm * np.sqrt(ddnorm)
            rnorm = np.abs(phibar)
            arnorm = alfa * np.abs(tau)
            test1 = rnorm / bnorm
            test2 = arnorm / (anorm * rnorm + eps)
            test3 = 1.0 / (acond + eps)
            t1 = test1 / (1 + anorm * xnorm / bnorm)
            rtol = btol + atol * anorm * xnorm / bnorm
            stop = ((1 + test3 <= 1) | (1 + test2 <= 1) | (1 + t1 <= 1) | (test3 <= ctol)
                    | (test2 <= atol) | (test1 <= rtol))
            active = active & ~stop
    return x


def _random_blocks(seed, nb=4, rows=30, cols=20, density=0.2, empty_row=True):
    rng = np.random.default_rng(seed)
    blocks = [sp.random(rows + k, cols - k, density=density, random_state=rng, format="csr") for k in range(nb)]
    A = sp.block_diag(blocks, format="csr")
    if empty_row:                                     # a row without entries (block 0 by default)
        A = sp.vstack([A[:5], sp.csr_matrix((1, A.shape[1])), A[5:]], format="csr")
    # rows of the blocks interleaved (the residual blocks of a sequence problem come by kind, not by mesh)
    perm = rng.permutation(A.shape[0])
    A = A[perm]
    col_block = np.repeat(np.arange(nb), [cols - k for k in range(nb)])
    return A, rng.standard_normal(A.shape[0]), col_block, nb


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("tol, lim", [(1e-6, None), (1e-14, 400), (1e-8, 7)])
def test_lsqr_batch_bit_for_bit_random(seed, tol, lim):
    A, b, cb, nb = _random_blocks(seed)
    x = lsqr_batch(A, b, cb, nb, atol=tol, btol=tol, iter_lim=lim)
    assert np.array_equal(x, _lsqr_before(A, b, cb, nb, atol=tol, btol=tol, iter_lim=lim))
    assert np.any(x != 0)


def test_lsqr_batch_bit_for_bit_with_degenerate_systems():
    """A system with a zero right-hand side (x = 0 from the start) and one without rows (all its
    columns empty): the float recurrences meet the divisions by zero the array code met."""
    A, b, cb, nb = _random_blocks(5, empty_row=False)
    A = A.tolil()
    A[:, np.flatnonzero(cb == 2)] = 0.0
    A = A.tocsr()
    b = b.copy()
    rows1 = np.unique(A[:, np.flatnonzero(cb == 1)].nonzero()[0])
    b[rows1] = 0.0
    for tol, lim in ((1e-6, None), (1e-14, 50)):
        x = lsqr_batch(A, b, cb, nb, atol=tol, btol=tol, iter_lim=lim)
        assert np.array_equal(x, _lsqr_before(A, b, cb, nb, atol=tol, btol=tol, iter_lim=lim))
        assert not np.any(x[cb == 1]) and np.any(x[cb == 0])


def _star_second_order_system():
    """The D2 least-squares system (15) of a 6-position vertex star (numeric.scenarios), as LSQR gets it."""
    import numeric.scenarios as sc
    seq = vertex_star(6, seed=1, planar=False, n_positions=6)
    X = seq.positions / mesh_scale(seq.positions[0], seq.faces)
    D1, _ = initial_derivatives(X, seq.faces, 1)
    got = {}

    def grab(A, b, col_block, nb, **kw):
        got["args"] = (A, b, col_block, nb, kw)
        return lsqr_batch(A, b, col_block, nb, **kw)
    old = sc.lsqr_batch
    sc.lsqr_batch = grab
    try:
        D2 = _second_order_given_first(X, D1, seq.faces, 0, sc.Weights())
    finally:
        sc.lsqr_batch = old
    return got["args"], D2


def test_lsqr_batch_bit_for_bit_on_a_sequence_system():
    (A, b, cb, nb, kw), D2 = _star_second_order_system()
    ref = _lsqr_before(A, b, cb, nb, **kw)
    assert np.array_equal(D2.ravel(), ref)
    assert np.array_equal(lsqr_batch(A, b, cb, nb, **kw), ref)


def _capped_problem():
    from numeric.sequence.build import build_problem
    from numeric.subdivision import catmull_clark
    seq = vertex_star(6, seed=1, planar=False, n_positions=4)
    sub = catmull_clark(seq.faces, seq.n_vertices, seq.grid_shape)      # 37 vertices: (17) rows are dense
    P, F = sub.apply(seq.positions), np.array(sub.F)
    X = P / mesh_scale(P[0], F)
    D1, D2 = initial_derivatives(X, F, 2)
    _, prob = build_problem(X, F, reference=0, fixed=(), order=2, fixed_face=0,
                            weights=__import__("numeric.energies", fromlist=["Weights"]).Weights(),
                            handle_s=None, D1=D1, D2=D2)
    return prob


@pytest.mark.parametrize("kmax, goal", [(0, None), (0, lambda x: True), (0, lambda x: False),
                                        (10, lambda x: True)])
def test_lm_that_ends_at_its_start_equals_the_full_normal_equations(kmax, goal):
    """Capped at 0 iterations, or at its goal from the start: the record as from J^T J."""
    prob = _capped_problem()
    opts = LMOptions(max_iterations=kmax)
    res = levenberg_marquardt(prob, opts, goal=goal)
    r, J = prob.evaluate(prob.x0, jacobian=True)
    J = sp.csr_matrix(J)
    dense = dense_rows(J)
    assert dense.size > 0                              # c_fl,norm (17): the low-rank part is exercised
    A, G, g = _CachedNormalEquations()(r, J, dense)
    assert res.mu == _initial_damping(A, G, opts.tau)
    assert res.gradient_norm == float(np.abs(g).max())
    assert res.cost == res.initial_cost == 0.5 * float(r @ r)
    assert res.iterations == 0 and np.array_equal(res.x, prob.x0)
    assert res.termination.name == ("GOAL" if goal is not None and goal(None) else "MAX_ITERATIONS")


def test_lm_capped_without_dense_rows():
    from numeric.problem import Problem, VariableLayout
    from numeric.residuals import CFl1, CFix
    seq = vertex_star(6, seed=1, planar=False, n_positions=2)
    X = seq.positions[0] / mesh_scale(seq.positions[0], seq.faces)
    lay = VariableLayout()
    xi = lay.add("X", X)
    di = lay.add("D1", np.ones_like(X))
    lay.fix("X")
    prob = Problem(lay, [CFl1(seq.faces, xi, di, 1.0), CFix(seq.faces[0], di, 1.0)])
    res = levenberg_marquardt(prob, LMOptions(max_iterations=0))
    r, J = prob.evaluate(prob.x0, jacobian=True)
    J = sp.csr_matrix(J)
    assert dense_rows(J).size == 0
    A, G, g = _CachedNormalEquations()(r, J, dense_rows(J))
    assert res.mu == _initial_damping(A, G, LMOptions().tau)
    assert res.gradient_norm == float(np.abs(g).max())
