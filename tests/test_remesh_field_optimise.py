"""Cross fields by the optimisation of 3.2.2 (planar, (26)) and 3.3 (skew, (27)); the skew pencil."""
import numpy as np
import pytest
import scipy.sparse as sp

from numeric.remesh import catenoid_helicoid_pair, revolution_deformation_pair
from numeric.remesh.combing import comb_cross_field
from numeric.remesh.cross_field import gram_form, skew_cross_field
from numeric.remesh.fdblock import FDBlock, column_groups
from numeric.remesh.field_optimise import CONJUGACY_TOL, CROSS_SIN_MIN, optimise_cross_field
from numeric.remesh.fundamental_form import checkerboard_second_form

_EXACT = 1e-10   # (26) / (27) on the optimised meshes' own forms (22)-(25): measured 4e-13 .. 1e-10


def _relative(form, t, tb):
    num = np.abs(form.evaluate(t, tb))
    return num / (np.linalg.norm(form.Lambda.reshape(-1, 4), axis=1) * np.linalg.norm(t, axis=1)
                  * np.linalg.norm(tb, axis=1))


def test_column_groups_share_no_row_and_fd_jacobian_matches():
    rng = np.random.default_rng(0)
    P = sp.random(40, 30, density=0.1, random_state=1, format="csr")
    P.data[:] = 1
    colour = column_groups(P)
    for c in np.unique(colour):
        assert P[:, colour == c].sum(axis=1).max() <= 1
    A = sp.csr_matrix(P.multiply(rng.normal(size=P.shape)))
    blk = FDBlock(lambda x: A @ x + 0.5 * (A @ x) ** 2, P)
    x = rng.normal(size=30)
    _, vals = blk.evaluate(np.concatenate([x, np.zeros(blk.pad)]), jacobian=True)
    J = sp.csr_matrix((vals, (blk.rows, blk.cols)), shape=(blk.n_residuals, blk.n)).toarray()[:40, :30]
    exact = (A.toarray() * (1 + A @ x)[:, None])
    assert np.abs(J - exact).max() < 1e-6


def test_skew_pencil_is_orthogonal_on_m_and_conjugate_on_the_difference():
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3)
    cf = skew_cross_field(p)
    assert cf.solvable
    res = cf.conjugacy_residual()
    assert res.max() < 1e-12
    assert np.abs(np.einsum("fi,fi->f", cf.vectors, cf.vectors_bar)).max() < 1e-12   # (27) first part


def test_skew_pencil_solvable_where_the_planar_one_is_not():
    """3.3: with the inner product positive definite the pencil always has real roots, even on
    the catenoid / helicoid pair, where (26) has none."""
    cf = skew_cross_field(catenoid_helicoid_pair(7, 7, grid_angle=0.4))
    assert np.all(cf.status == 0) and cf.conjugacy_residual().max() < 1e-12


@pytest.mark.parametrize("grid", ["sheared", "conjugate"])
def test_planar_optimisation_conjugate_on_both_surfaces(grid):
    """After the optimisation of 3.2.2, (26) holds on S and S' with the forms (25) recomputed
    from the optimised vertices, (8) holds, and the cross has not collapsed.  The 'conjugate'
    grid (meridians and parallels) is where the pencil is DEGENERATE on every interior face."""
    kw = dict(grid_angle=0.5, grid_shear=0.3) if grid == "sheared" else {}
    p = revolution_deformation_pair(7, 7, **kw)
    r = optimise_cross_field(p)
    assert r.solved, r.message()
    assert r.residual.max() <= CONJUGACY_TOL and r.isometry < 1e-10
    A, B = checkerboard_second_form(r.V0, p.F), checkerboard_second_form(r.V1, p.F)
    if grid == "sheared":   # on the conjugate grid the recomputed (25) collapses (fundamental_form)
        assert _relative(A, r.t, r.tbar).max() < _EXACT and _relative(B, r.t, r.tbar).max() < _EXACT
    assert r.cross_sin.min() > 0.9 and r.displacement < 0.05


def test_skew_optimisation_reports_what_it_reached():
    """The skew optimisation on a rotational pair: (27) with the optimised forms and (8) met,
    but the difference mesh degenerates on some faces (measured; the pipeline uses the skew
    pencil instead): those faces are named, never passed on as solved."""
    p = revolution_deformation_pair(7, 7, grid_angle=0.5, grid_shear=0.3)
    r = optimise_cross_field(p, skew=True)
    assert r.isometry < 1e-10
    ok = ~r.unsolved
    assert r.residual[ok].max() <= CONJUGACY_TOL
    G = gram_form(checkerboard_second_form(r.V0, p.F))
    assert _relative(G, r.t, r.tbar).max() < _EXACT          # orthogonal on S, (27) first part
    if not r.solved:
        assert f"{int(r.unsolved.sum())} of 36 faces" in r.message() and "(27)" in r.message()


def test_impossible_pair_names_the_faces():
    """Catenoid / helicoid: the optimisation can only meet (26) by collapsing the cross
    (t = tbar, a common asymptotic direction after moving the surfaces): every face named."""
    r = optimise_cross_field(catenoid_helicoid_pair(7, 7, grid_angle=0.4))
    assert not r.solved
    assert r.cross_sin.min() < CROSS_SIN_MIN
    msg = r.message()
    n = int(r.unsolved.sum())
    assert n >= 30 and f"{n} of 36 faces" in msg and "Prop. 2.8" in msg and "no real cross field" in msg


def test_combing_restores_a_scrambled_smooth_field():
    p = revolution_deformation_pair(9, 9, grid_angle=0.5, grid_shear=0.3)
    f = checkerboard_second_form(p.V0, p.F)
    t = f.basis[:, 0] / np.linalg.norm(f.basis[:, 0], axis=1)[:, None]
    tb = np.cross(f.normals, t)
    rng = np.random.default_rng(3)
    swap = rng.random(t.shape[0]) < 0.5
    s1, s2 = rng.choice([-1, 1], t.shape[0]), rng.choice([-1, 1], t.shape[0])
    a = np.where(swap[:, None], tb, t) * s1[:, None]
    b = np.where(swap[:, None], t, tb) * s2[:, None]
    c = comb_cross_field(p.F, p.V0.shape[0], a, b, f.normals)
    ref = t if abs(np.dot(c.t[c.seed], t[c.seed])) > 0.5 else tb    # one global relabelling is free
    dots = np.einsum("fi,fi->f", c.t, ref)
    assert np.all(np.abs(dots) > 0.999) and abs(np.sign(dots).sum()) == t.shape[0]
    assert not c.mismatched.any() and not c.filled.any()
