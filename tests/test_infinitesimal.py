"""numeric.infinitesimal: rigidity matrix (13), counts of infinitesimal flexions, Props. 2.3/2.5/2.7/2.8."""
import numpy as np
import pytest

from numeric import MeshError, catalog, grid_faces
from numeric.infinitesimal import (face_motions, infinitesimal_flexibility, pair_diagrams, rigidity_matrix,
                                   trivial_flexions, velocities_from_rotations, velocity_diagrams)
from numeric.linkage import interior_edges, rigid_fit


def _random_mesh(rng, r=3, c=4):
    i, j = np.meshgrid(np.arange(r), np.arange(c), indexing="ij")
    V = np.stack([j, i, 0.2 * np.sin(i + j)], -1).reshape(-1, 3) + 0.1 * rng.standard_normal((r * c, 3))
    return V, grid_faces(r, c)


def test_rigidity_matrix_is_13_and_volume_derivative():
    rng = np.random.default_rng(0)
    V, F = _random_mesh(rng)
    W = rng.standard_normal(V.shape)
    R = rigidity_matrix(V, F)
    assert R.shape == (7 * F.shape[0], 3 * V.shape[0])
    got = R @ W.ravel()
    pairs = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (1, 3)]     # numeric.face_geometry.FACE_PAIRS
    want = [np.dot(V[f[a]] - V[f[b]], W[f[a]] - W[f[b]]) for f in F for a, b in pairs]
    assert np.allclose(got[:6 * F.shape[0]], want, rtol=0, atol=1e-13)

    def vol(X):
        Q = X[F]
        return np.linalg.det(np.stack([Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 0]], -1))

    h = 1e-6
    fd = (vol(V + h * W) - vol(V - h * W)) / (2 * h)
    assert np.allclose(got[6 * F.shape[0]:], fd, rtol=1e-8, atol=1e-9)
    assert rigidity_matrix(V, F, rigid_faces=False).shape == (6 * F.shape[0], 3 * V.shape[0])
    # trivial flexions are in the null space, also of the normalised matrix
    T = trivial_flexions(V).reshape(6, -1)
    Rn = rigidity_matrix(V, F, normalized=True)
    assert np.max(np.abs(Rn @ T.T)) < 1e-13
    assert np.allclose(np.sqrt(np.asarray(Rn.multiply(Rn).sum(axis=1)).ravel()), 1.0)


@pytest.mark.parametrize("name,kw,expected", [
    ("rigid_planar", dict(mode="single"), 0),            # generic rigid 3x3, planar faces
    ("rigid_skew", dict(mode="single"), 0),              # generic rigid 3x3, skew faces
    ("rigid_planar", dict(mode="single", rows=5, cols=4), 0),
    ("rigid_planar", dict(mode="single", rows=2, cols=2), 1),   # one interior vertex: a 4-bar
    ("strip_2xn", dict(n=2), 1),
    ("strip_2xn", dict(n=6, planar=True), 1),
    ("vertex_star", dict(n=4), 1),                       # spherical n-bar: n - 3
    ("vertex_star", dict(n=5), 2),
    ("vertex_star", dict(n=6, planar=False), 3),
    ("miura_ori", dict(rows=3, cols=3), 1),
    ("voss_net", dict(rows=3, cols=3), 1),
    ("voss_net", dict(rows=6, cols=5), 1),
    ("flat_foldable_3x3", dict(), 1),
    ("translational_net", dict(rows=4, cols=3), 1),
    ("t_net", dict(rows=3, cols=4), 1),
])
def test_number_of_nontrivial_infinitesimal_flexions(name, kw, expected):
    seq = catalog.get(name, n_positions=2, **kw)
    V = seq.positions[0]
    res = infinitesimal_flexibility(V, seq.faces)
    assert res.n_nontrivial == expected
    assert res.gap > 1e8                                    # a clear decision
    assert res.basis.shape == (expected,) + V.shape
    if expected:
        B = res.basis.reshape(expected, -1)
        assert np.allclose(B @ B.T, np.eye(expected), atol=1e-12)
        assert np.max(np.abs(B @ trivial_flexions(V).reshape(6, -1).T)) < 1e-10
        assert np.max(np.abs(rigidity_matrix(V, seq.faces, normalized=True) @ B.T)) < 1e-12
    if seq.velocities is not None and expected:
        # the closed-form velocity is a combination of trivial and non-trivial flexions
        v = seq.velocities[0].ravel()
        basis = np.concatenate([trivial_flexions(V).reshape(6, -1), res.basis.reshape(expected, -1)])
        coef, *_ = np.linalg.lstsq(basis.T, v, rcond=None)
        assert np.linalg.norm(basis.T @ coef - v) < 1e-10 * np.linalg.norm(v)


def test_planar_faces_need_the_volume_rows():
    """(13) alone admits a twist of each planar face: a generic planar 3 x 3 shows 9."""
    seq = catalog.rigid_planar(3, 3, mode="single")
    plain = infinitesimal_flexibility(seq.positions[0], seq.faces, rigid_faces=False)
    assert plain.n_nontrivial == 9 and not plain.rigid_faces
    skew = catalog.rigid_skew(3, 3, mode="single")
    assert infinitesimal_flexibility(skew.positions[0], skew.faces, rigid_faces=False).n_nontrivial == 0


def test_sparse_path_agrees_with_dense():
    for seq in (catalog.voss_net(7, 6, n_positions=2, velocities=False),
                catalog.rigid_skew(7, 7, mode="single")):
        V = seq.positions[0]
        d = infinitesimal_flexibility(V, seq.faces, method="dense_svd")
        s = infinitesimal_flexibility(V, seq.faces, method="sparse_eigsh")
        assert s.method == "sparse_eigsh" and d.method == "dense_svd"
        assert s.n_nontrivial == d.n_nontrivial and s.gap > 1e8
        k = d.nullity
        assert np.allclose(s.singular_values[k:k + 3], d.singular_values[k:k + 3], rtol=1e-8)
        if k > 6:   # same non-trivial subspace
            P = s.basis.reshape(k - 6, -1) @ d.basis.reshape(k - 6, -1).T
            assert np.allclose(np.linalg.svd(P, compute_uv=False), 1.0, atol=1e-8)


@pytest.mark.slow
def test_large_mesh_sparse_count():
    seq = catalog.voss_net(20, 20, n_positions=2, velocities=False)
    res = infinitesimal_flexibility(seq.positions[0], seq.faces)
    assert res.method == "sparse_eigsh" and res.n_nontrivial == 1 and res.gap > 1e8
    rig = catalog.rigid_planar(20, 20, mode="single")
    assert infinitesimal_flexibility(rig.positions[0], rig.faces).n_nontrivial == 0


DIAGRAM_CASES = [("miura_ori", dict(rows=3, cols=4)), ("voss_net", dict(rows=4, cols=3)),
                 ("flat_foldable_3x3", dict(seed=2)),
                 ("translational_net", dict()), ("t_net", dict(rows=3, cols=4)),
                 ("strip_2xn", dict(n=4)), ("strip_2xn", dict(n=3, planar=True)),
                 ("vertex_star", dict(n=5, planar=False)), ("vertex_star", dict(n=6))]


@pytest.mark.parametrize("name,kw", DIAGRAM_CASES)
def test_props_2_3_and_2_5_on_closed_form_velocities(name, kw):
    seq = catalog.get(name, n_positions=4, **kw)
    for k in range(seq.n_positions):
        V, W = seq.positions[k], seq.velocities[k]
        d = velocity_diagrams(V, seq.faces, W)
        assert d.checks.fit_residual < 1e-10            # (12): each face moves rigidly
        assert d.checks.orthogonality < 1e-10           # (13)
        assert d.checks.planarity < 1e-10               # velocity diagram has planar faces
        assert d.checks.normal_alignment < 1e-10        # ... normal to c_f (14)
        assert d.checks.reciprocal_parallel < 1e-10     # rotation diagram reciprocal-parallel
        # the converse of Prop. 2.5: velocities back from the rotation diagram, up to a trivial flexion
        W2, res = velocities_from_rotations(V, seq.faces, d.c)
        assert res < 1e-10
        diff = (W2 - W).ravel()
        T = trivial_flexions(V).reshape(6, -1)
        diff -= T.T @ (T @ diff)
        assert np.linalg.norm(diff) < 1e-9 * np.linalg.norm(W)
        # c_f differs between faces: a non-degenerate rotation diagram
        assert np.ptp(d.c, axis=0).max() > 1e-3


def test_diagram_checks_fail_for_non_flexions():
    seq = catalog.rigid_skew(3, 3, mode="single")
    V = seq.positions[0]
    W = np.random.default_rng(1).standard_normal(V.shape)
    d = velocity_diagrams(V, seq.faces, W)
    assert d.checks.fit_residual > 1e-2 and d.checks.orthogonality > 1e-2
    _, res = velocities_from_rotations(V, seq.faces, np.random.default_rng(2).standard_normal((9, 3)))
    assert res > 1e-2


@pytest.mark.parametrize("name,kw", DIAGRAM_CASES)
def test_prop_2_7_and_2_8_on_isometric_pairs(name, kw):
    seq = catalog.get(name, n_positions=5, velocities=False, **kw)
    F = seq.faces
    for a, b in ((0, 4), (1, 2), (3, 0)):
        V1, V2 = seq.positions[a], seq.positions[b]
        p = pair_diagrams(V1, V2, F)
        assert np.allclose(p.middle, 0.5 * (V1 + V2)) and np.allclose(p.difference, V2 - V1)
        assert p.checks.fit_residual < 1e-12            # (16) holds exactly
        assert p.checks.orthogonality < 1e-12           # orthogonality relation of 2.4
        assert p.checks.planarity < 1e-12               # difference diagram has planar faces
        assert p.checks.reciprocal_parallel < 1e-12     # middle mesh and rotation diagram reciprocal-parallel
        if seq.meta["planar"]:
            assert p.middle_planarity < 1e-12    # Prop. 2.8
        # c_f = 2 tan(theta_f / 2) a_f for the rotation of face f (Cayley)
        R, _, _ = rigid_fit(V1[F], V2[F])
        w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], -1)
        cos = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1)
        theta = np.arctan2(np.linalg.norm(w, axis=1), cos)
        axis = w / np.where(np.linalg.norm(w, axis=1) > 0, np.linalg.norm(w, axis=1), 1)[:, None]
        assert np.allclose(p.c, 2 * np.tan(theta / 2)[:, None] * axis, atol=1e-11)


def test_pair_of_skew_strip_middle_mesh_not_planar():
    seq = catalog.strip_2xn(4, n_positions=3, velocities=False)
    p = pair_diagrams(seq.positions[0], seq.positions[2], seq.faces)
    assert p.middle_planarity > 1e-3 and p.checks.planarity < 1e-12


def test_face_motions_recover_rigid_motion_velocities():
    rng = np.random.default_rng(4)
    V, F = _random_mesh(rng)
    c0, cb0 = rng.standard_normal(3), rng.standard_normal(3)
    W = np.cross(c0, V) + cb0
    c, cbar, res = face_motions(V, F, W)
    assert np.allclose(c, c0, atol=1e-12) and np.allclose(cbar, cb0, atol=1e-12) and res.max() < 1e-13
    E, f, g = interior_edges(F)
    assert E.shape[0] == 7 and np.all(f != g)   # 2 x 3 faces: 3 + 4 interior edges


def test_bad_input():
    rng = np.random.default_rng(5)
    V, F = _random_mesh(rng)
    with pytest.raises(MeshError, match="shape"):
        rigidity_matrix(V[:, :2], F)
    with pytest.raises(MeshError):
        infinitesimal_flexibility(V, F[:, :3])
    with pytest.raises(MeshError, match="Vdot"):
        velocity_diagrams(V, F, V[:-1])
    with pytest.raises(MeshError, match="tol"):
        infinitesimal_flexibility(V, F, tol=2.0)
    with pytest.raises(MeshError, match="method"):
        infinitesimal_flexibility(V, F, method="qr")
    with pytest.raises(MeshError, match="NaN"):
        pair_diagrams(V, V * np.nan, F)
    with pytest.raises(MeshError, match="c must"):
        velocities_from_rotations(V, F, np.zeros((2, 3)))
