"""numeric.sparse.base and the "auto" rule: the pieces every SPD solver shares."""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.sparse import BlockArrow, make_spd_solver
from numeric.sparse.base import NotPositiveDefinite, block_arrow_labels, same_pattern, woodbury
from numeric.sparse.linsolve import BLOCKARROW_MAX_BLOCK, BLOCKARROW_MEMORY_FRACTION, auto_backend


def _arrow(rng, sizes, couple_non_hub=False):
    """A random SPD block-arrow matrix (dense array): blocks of ``sizes`` (hub
    first), every non-hub block coupled to the hub (and block 1 to block 2 if
    asked: then not block-arrow); diagonally dominant."""
    n = sum(sizes)
    off = np.concatenate([[0], np.cumsum(sizes)])
    A = np.zeros((n, n))
    for k in range(len(sizes)):
        a, b = off[k], off[k + 1]
        B = rng.normal(size=(b - a, b - a))
        A[a:b, a:b] = B @ B.T + n * np.eye(b - a)
        if k:
            C = 0.1 * rng.normal(size=(b - a, sizes[0]))
            A[a:b, :sizes[0]] = C
            A[:sizes[0], a:b] = C.T
    if couple_non_hub:
        A[off[1], off[2]] = A[off[2], off[1]] = 0.1
    blocks = [np.arange(off[k], off[k + 1]) for k in range(len(sizes))]
    return A, blocks


def test_block_arrow_labels_accepts_an_arrow_and_names_each_entry():
    rng = np.random.default_rng(0)
    A, blocks = _arrow(rng, [3, 2, 2])
    C = sp.coo_matrix(A)
    blk, br, bc, off = block_arrow_labels(blocks, 7, C.row.astype(np.int64), C.col.astype(np.int64))
    assert blk.tolist() == [0, 0, 0, 1, 1, 2, 2]
    assert np.array_equal(off, br != bc) and not np.any(off & (br != 0) & (bc != 0))


def test_block_arrow_labels_refuses_a_missing_variable_and_a_non_hub_coupling():
    rows = np.array([0, 3], dtype=np.int64)
    cols = np.array([0, 5], dtype=np.int64)
    with pytest.raises(ValueError, match="misses"):
        block_arrow_labels([np.arange(3), np.arange(3, 5)], 7, rows, cols)
    with pytest.raises(ValueError, match="non-hub"):
        block_arrow_labels([np.arange(3), np.arange(3, 5), np.arange(5, 7)], 7, rows, cols)


@pytest.mark.parametrize("name", ["blockarrow", "multifrontal"])
def test_both_structured_solvers_refuse_a_matrix_that_is_not_block_arrow(name):
    A, blocks = _arrow(np.random.default_rng(1), [3, 2, 2], couple_non_hub=True)
    solver = make_spd_solver(name, structure=BlockArrow(blocks))
    with pytest.raises(ValueError, match="non-hub"):
        solver(sp.csr_matrix(A), 1e-3, np.ones(7))


def test_same_pattern():
    A = sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 2.0]]))
    key = (A.indptr.copy(), A.indices.copy())
    assert same_pattern(key, sp.csr_matrix(3 * A.toarray()))
    assert not same_pattern(key, sp.csr_matrix(np.eye(2)))
    assert not same_pattern(None, A)


class _DenseFactor:
    """A minimal backend for woodbury: dense factor of A + shift I."""

    def factor_solve(self, A, shift, B):
        self.M = A.toarray() + shift * np.eye(A.shape[0])
        return np.linalg.solve(self.M, B)

    def solve_again(self, B):
        return np.linalg.solve(self.M, B)


def test_woodbury_solves_the_whole_matrix():
    rng = np.random.default_rng(2)
    n, r = 40, 3
    R = sp.random(60, n, density=0.1, random_state=4, format="csr")
    A = (R.T @ R).tocsr()
    G = rng.normal(size=(n, r))
    b = rng.normal(size=n)
    x = woodbury(_DenseFactor(), A, 1e-2, b, G)
    M = A.toarray() + 1e-2 * np.eye(n) + G @ G.T
    assert np.linalg.norm(M @ x - b) <= 1e-12 * np.linalg.norm(b) * np.linalg.cond(M)


def test_woodbury_reports_a_breakdown():
    class Broken(_DenseFactor):             # a factorisation that returns NaN without raising
        def factor_solve(self, A, shift, B):
            return np.full_like(B, np.nan)

        def solve_again(self, B):
            return np.full_like(B, np.nan)
    with pytest.raises(NotPositiveDefinite):
        woodbury(Broken(), sp.identity(4, format="csr"), 1.0, np.ones(4), np.ones((4, 1)))


def test_auto_backend_is_the_one_rule():
    big = 10 ** 12
    assert auto_backend(BLOCKARROW_MAX_BLOCK, 1000, available=big) == "blockarrow"
    assert auto_backend(BLOCKARROW_MAX_BLOCK + 1, 1000, available=big) == "multifrontal"
    assert auto_backend(10, int(BLOCKARROW_MEMORY_FRACTION * 10 ** 6), available=10 ** 6) == "blockarrow"
    assert auto_backend(10, int(BLOCKARROW_MEMORY_FRACTION * 10 ** 6) + 1, available=10 ** 6) == "multifrontal"
    A, blocks = _arrow(np.random.default_rng(3), [6, 6, 6])
    st = BlockArrow(blocks)
    assert make_spd_solver("auto", structure=st).name == auto_backend(st.largest, st.dense_bytes())
