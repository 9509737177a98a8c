"""numeric.infinitesimal.first_order_rigidity with its matrix written straight into a dense array
(``_pair_rows_dense``, notes/r20b11.md) against the code before (a verbatim copy below: the sparse
``rigidity_matrix(..., rigid_faces=False).toarray()``, the mesh checked twice): every field of the
record the same bits -- on all positions of row 20b's refined sequence (121 vertices, 576 x 363),
the catalogue meshes (flexible, rigid, planar, skew, irregular), a single quad (wide) and the
unchecked branch above RIGIDITY_DENSE_COLUMNS."""
import sys
from pathlib import Path

import numpy as np
import pytest

from numeric import catalog
from numeric.infinitesimal import (RIGIDITY_DENSE_COLUMNS, RIGIDITY_SVD_SAFETY, FirstOrderRigidity, _check,
                                   _pair_rows_dense, first_order_rigidity, rigidity_matrix)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_values_first9 import row20b  # noqa: E402,F401  (row 20b's refined sequence, a module fixture)


def _old_first_order_rigidity(V, F):
    """first_order_rigidity before this change (verbatim)."""
    V, F = _check(V, F)
    n = 3 * V.shape[0]
    if n > RIGIDITY_DENSE_COLUMNS:
        return FirstOrderRigidity(False, float("nan"), float("nan"), float("nan"), checked=False)
    R = rigidity_matrix(V, F, rigid_faces=False).toarray()
    m = R.shape[0]
    s = np.linalg.svd(R, compute_uv=False)                          # descending, min(m, n) values
    asc = np.concatenate([np.zeros(max(n - s.size, 0)), s[::-1]])
    eps = np.finfo(np.float64).eps
    smax = float(s[0]) if s.size else 0.0
    bound = max(m, n) * eps * smax + eps * float(np.linalg.norm(R))
    sigma = float(asc[6]) if n > 6 else 0.0
    return FirstOrderRigidity(rigid=bool(sigma > RIGIDITY_SVD_SAFETY * bound), sigma=sigma, sigma_max=smax,
                              bound=float(bound))


def _same(V, F):
    Vc, Fc = _check(V, F)
    A = _pair_rows_dense(Vc, Fc)
    B = rigidity_matrix(V, F, rigid_faces=False).toarray()
    assert A.shape == B.shape and A.dtype == B.dtype and A.flags.c_contiguous
    assert np.array_equal(A, B) and np.array_equal(np.signbit(A), np.signbit(B))
    new, old = first_order_rigidity(V, F), _old_first_order_rigidity(V, F)
    assert new == old                       # dataclass equality: rigid, sigma, sigma_max, bound, checked
    assert new.summary() == old.summary()
    return new


def test_row_20b_positions(row20b):
    """All positions of 20b's refined sequence (rigid: the proofs of the rigid stop)."""
    proofs = [_same(X, row20b.faces) for X in row20b.positions]
    assert all(p.rigid for p in proofs) and len(proofs) == row20b.positions.shape[0]


@pytest.mark.parametrize("name,kw", [("miura_ori", dict(rows=3, cols=4)), ("voss_net", dict(rows=4, cols=4)),
                                     ("rigid_skew", dict(seed=4)), ("rigid_planar", dict(seed=2)),
                                     ("strip_2xn", dict(n=6, seed=0)),
                                     ("vertex_star", dict(n=5, seed=2, planar=False))])
def test_catalogue_meshes(name, kw):
    seq = catalog.get(name, n_positions=2, **kw)
    for X in seq.positions:
        _same(X, seq.faces)


def test_rigid_and_not_proved_both_occur():
    """The comparison covers both verdicts: a rigid skew mesh is proved, a flexible Miura-ori not."""
    rigid = catalog.get("rigid_skew", n_positions=1, seed=4)
    miura = catalog.get("miura_ori", n_positions=1, rows=3, cols=4)
    assert _same(rigid.positions[0], rigid.faces).rigid
    assert not _same(miura.positions[0], miura.faces).rigid


def test_single_quad_and_unchecked():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0.1], [0, 1, 0]])
    F = np.array([[0, 1, 2, 3]])
    assert _pair_rows_dense(*_check(V, F)).shape == (6, 12)
    _same(V, F)
    # above the dense limit: not decided, no matrix built
    n = RIGIDITY_DENSE_COLUMNS // 3 + 1
    Vb = np.random.default_rng(0).standard_normal((n, 3))
    Fb = np.array([[0, 1, 2, 3]])
    rec = first_order_rigidity(Vb, Fb)
    assert not rec.checked and not rec.rigid and np.isnan(rec.sigma)
    assert rec.summary() == _old_first_order_rigidity(Vb, Fb).summary()
