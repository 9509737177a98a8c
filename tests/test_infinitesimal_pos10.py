"""numeric.infinitesimal.infinitesimal_flexibility's dense SVD without the unused m x m left basis
(``full_matrices`` only for a wide matrix; notes/pos10.md) against the code before (a verbatim copy of
its dense branch with ``full_matrices=True``, below): every returned field the same bits, on tall
matrices on both sides of gesdd's QR threshold (m >= 11 n / 6: 20b's 672 x 363; below it: the catalogue
meshes, 35 x 33 .. 112 x 75), flexible (a basis) and rigid meshes, and a wide one (unchanged)."""
import sys
from pathlib import Path

import numpy as np
import pytest

from numeric import catalog
from numeric.infinitesimal import infinitesimal_flexibility, rigidity_matrix, trivial_flexions

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_values_first9 import row20b  # noqa: E402,F401  (row 20b's refined sequence, a module fixture)


def _old_dense(V, F, tol=1e-8):
    """The dense branch of infinitesimal_flexibility before this change (verbatim but the checks)."""
    V = np.asarray(V, dtype=np.float64)
    R = rigidity_matrix(V, F, rigid_faces=True, normalized=True)
    n = R.shape[1]
    _, s, Vt = np.linalg.svd(R.toarray(), full_matrices=True)
    s = np.concatenate([s, np.zeros(n - s.size)])[::-1]
    vecs = Vt[::-1].T
    thr = tol * s[-1]
    null = int(np.sum(s <= thr))
    above = s[null] if null < s.size else np.inf
    below = s[null - 1] if null > 0 else 0.0
    gap = float(np.inf if below == 0 else above / below)
    N = vecs[:, :null]
    T = trivial_flexions(V).reshape(6, -1).T
    P = N - T @ (T.T @ N)
    k = max(null - 6, 0)
    if k:
        U, _, _ = np.linalg.svd(P, full_matrices=False)
        basis = U[:, :k].T.reshape(k, -1, 3)
    else:
        basis = np.zeros((0,) + V.shape)
    return null - 6, null, s[:min(s.size, null + 6)].copy(), float(thr), gap, basis, R.shape


def _check(V, F):
    new = infinitesimal_flexibility(V, F, method="dense_svd")
    n_nt, null, sv, thr, gap, basis, shape = _old_dense(V, F)
    assert new.n_nontrivial == n_nt and new.nullity == null
    assert np.array_equal(new.singular_values, sv)
    assert new.threshold == thr and new.gap == gap
    assert np.array_equal(new.basis, basis)
    return shape, n_nt


def test_row_20b_mesh(row20b):
    """Row 20b's mesh (121 vertices, R 672 x 363: above gesdd's QR threshold)."""
    shape, n_nt = _check(row20b.positions[0], row20b.faces)
    assert shape == (672, 363) and shape[0] >= 11 * shape[1] // 6 and n_nt == 0


@pytest.mark.parametrize("name,kw", [("miura_ori", dict(rows=3, cols=4)), ("voss_net", dict(rows=4, cols=4)),
                                     ("rigid_skew", dict(seed=4)), ("rigid_planar", dict(seed=2)),
                                     ("strip_2xn", dict(n=6, seed=0)), ("vertex_star", dict(n=5, seed=2, planar=False))])
def test_catalogue_meshes(name, kw):
    seq = catalog.get(name, n_positions=2, **kw)
    shape, _ = _check(seq.positions[0], seq.faces)
    assert shape[0] >= shape[1]


def test_wide_matrix_unchanged():
    """A single quad: 7 rows, 12 columns (full matrices as before: the null space needs them)."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0.1], [0, 1, 0]])
    F = np.array([[0, 1, 2, 3]])
    shape, n_nt = _check(V, F)
    assert shape == (7, 12) and n_nt == 0
