"""numeric.polish: the derivatives stage's proof that its goal is unreachable at a fixed position
(``_flexion_unreachable``, notes/rigid7.md): the bound against independent computations (another
LAPACK SVD of a matrix built here from the formulas of (13), the volume rows and (18); a 30-digit
mpmath SVD of the exactly formed matrix), on row 20b's refined positions and a rigid catalogue mesh;
where it fires no Gauss-Newton runs and the report says why; on flexible meshes it never fires and
the results are those of the Gauss-Newton route bit for bit."""
import numpy as np
import pytest
import scipy.linalg

import numeric.polish as polish
from numeric import catalog
from numeric.catalog import vertex_star
from numeric.face_geometry import FACE_PAIRS
from numeric.polish import PolishOptions, polish_sequence, sequence_derivatives
from numeric.refine import refine_sequence
from numeric.scenarios import mesh_scale

GOAL = PolishOptions().flex_goal


def _velocity_matrix(V, F, fixed_face=0):
    """(13) pair rows, the volume rows d/dt det(v1 - v0, v2 - v0, v3 - v0) and (18), written out here
    from the formulas (not numeric.residuals)."""
    nV = V.shape[0]
    rows = []
    for face in F:
        for a, b in FACE_PAIRS:
            i, j = int(face[a]), int(face[b])
            r = np.zeros(3 * nV)
            r[3 * i:3 * i + 3] += V[i] - V[j]
            r[3 * j:3 * j + 3] -= V[i] - V[j]
            rows.append(r)
    for face in F:
        p0, p1, p2, p3 = (V[int(k)] for k in face)
        u, v, w = p1 - p0, p2 - p0, p3 - p0
        g1, g2, g3 = np.cross(v, w), np.cross(w, u), np.cross(u, v)
        r = np.zeros(3 * nV)
        for k, g in zip(face, (-(g1 + g2 + g3), g1, g2, g3)):
            r[3 * int(k):3 * int(k) + 3] += g
        rows.append(r)
    for k in F[fixed_face]:
        for c in range(3):
            r = np.zeros(3 * nV)
            r[3 * int(k) + c] = 1.0
            rows.append(r)
    return np.array(rows)


def _tau(V, F, m):
    L = max(np.linalg.norm(V[int(f[a])] - V[int(f[b])]) for f in F for a, b in FACE_PAIRS)
    m13 = 6 * F.shape[0]
    return GOAL * np.sqrt(2 * m13 * L * L + (m - m13) / (V.shape[0] * (1 - GOAL)))


def _proof(V, F, opts=PolishOptions()):
    """``(text, (d1, d2), low)`` at scaled position ``V``: the proof, the least-squares derivatives
    and the lower bound ``sigma - margin`` on sigma_min the proof used (None when not proved)."""
    out, used = [], []
    inner = polish._flexion_unreachable

    def spy(A, sigma, margin, *a):
        used.append((sigma - margin, sigma, margin))
        return inner(A, sigma, margin, *a)
    t = np.ones_like(V) / np.sqrt(3.0)
    polish._flexion_unreachable = spy
    try:
        assert polish._linear_derivatives(V, t, F, 2, opts, [], out) is None
    finally:
        polish._flexion_unreachable = inner
    return (out[0][0], out[0][1], *used[-1]) if out else None


def _check_against_independent(V, F):
    A = _velocity_matrix(V, F)
    sigma = scipy.linalg.svd(A, compute_uv=False, lapack_driver="gesvd")[-1]   # not numpy's gesdd
    tau = _tau(V, F, A.shape[0])
    proof = _proof(V, F)
    assert proof, "the bound did not fire"
    text, (d1, d2), low, computed, margin = proof
    assert low <= sigma                              # the lower bound holds
    assert abs(computed - sigma) <= margin           # the same matrix: the two SVDs agree within the margin
    assert sigma > 2 * tau                           # the goal is unreachable by the independent sigma
    # the least-squares velocity (the best any d can do for ||A d|| / ||d||) misses the goal
    r13, _ = polish.flex_residuals(V[None], F, d1[None], d2[None])
    rest = np.abs(A[6 * F.shape[0]:] @ d1.ravel()).max()
    assert max(r13, rest) > GOAL
    assert abs(np.mean(np.sum(d1 * d1, axis=1)) - 1) < 1e-12          # (17)
    return sigma, tau


@pytest.fixture(scope="module")
def row20b():
    """Row 20b's refined sequence (table1: vertex star of valence 6, two rounds, the rigid stop)."""
    star = vertex_star(6, seed=1, planar=False, n_positions=6)
    res = refine_sequence(star, 2, tol=1.2e-4, rigid_stop=True)
    return res.sequence


def test_bound_on_row_20b_positions(row20b):
    P, F = row20b.positions, row20b.faces
    assert P.shape[1] == 121
    Ps = P / mesh_scale(P[0], F)
    for k in range(P.shape[0]):
        sigma, tau = _check_against_independent(Ps[k], F)
        assert sigma > 1e3 * tau


def test_bound_on_a_rigid_catalogue_mesh_against_30_digits():
    """rigid_skew 3x3: sigma_min of the matrix formed exactly from the float coordinates (mpmath, 30
    digits) lies above the bound's lower end, and the float SVD within its margin."""
    mpmath = pytest.importorskip("mpmath")
    seq = catalog.get("rigid_skew", n_positions=2, mode="single")
    F = seq.faces
    V = seq.positions[0] / mesh_scale(seq.positions[0], F)
    _check_against_independent(V, F)
    _, _, low, computed, margin = _proof(V, F)
    nV = V.shape[0]
    with mpmath.workdps(30):
        Vm = [[mpmath.mpf(float(x)) for x in row] for row in V]
        m = 7 * F.shape[0] + 12
        A = mpmath.zeros(m, 3 * nV)
        r = 0
        for face in F:
            for a, b in FACE_PAIRS:
                i, j = int(face[a]), int(face[b])
                for c in range(3):
                    d = Vm[i][c] - Vm[j][c]
                    A[r, 3 * i + c] += d
                    A[r, 3 * j + c] -= d
                r += 1
        for face in F:
            p = [Vm[int(k)] for k in face]
            u, v, w = ([p[q][c] - p[0][c] for c in range(3)] for q in (1, 2, 3))

            def cross(x, y):
                return [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]
            g1, g2, g3 = cross(v, w), cross(w, u), cross(u, v)
            g0 = [-(g1[c] + g2[c] + g3[c]) for c in range(3)]
            for k, g in zip(face, (g0, g1, g2, g3)):
                for c in range(3):
                    A[r, 3 * int(k) + c] += g[c]
            r += 1
        for k in F[0]:
            for c in range(3):
                A[r, 3 * int(k) + c] = 1
                r += 1
        exact = float(min(mpmath.svd_r(A, compute_uv=False)))
    assert low <= exact
    assert abs(computed - exact) <= margin
    assert exact > 2 * _tau(V, F, m)


@pytest.mark.parametrize("dense_qr", [False, True])
def test_rigid_mesh_stage_reports_unreachable(dense_qr, monkeypatch):
    """Where proved: 0 iterations, status 'unreachable' with the bound, never 'converged'; and the
    Gauss-Newton it replaces (the proof switched off) does not reach the goal either."""
    seq = catalog.get("rigid_skew", n_positions=3, seed=4)
    N = seq.positions.shape[0]
    assert N == 3
    opts = PolishOptions(dense_qr=dense_qr)
    d1, d2, reps = sequence_derivatives(seq.positions, seq.faces, options=opts)
    assert [r.status for r in reps] == ["unreachable"] * N
    for r in reps:
        assert r.iterations == 0 and not r.converged
        assert r.reason.startswith("no infinitesimal flexion (bound: sigma_min") and "returned:" in r.reason
    s = mesh_scale(seq.positions[0], seq.faces)
    for k in range(N):
        assert abs(np.mean(np.sum((d1[k] / s) ** 2, axis=1)) - 1) < 1e-12
    monkeypatch.setattr(polish, "_flexion_unreachable", lambda *a, **k: [])
    _, _, old = sequence_derivatives(seq.positions, seq.faces, options=opts)
    assert all(not r.converged and r.status != "unreachable" and r.iterations > 0 for r in old)


@pytest.mark.parametrize("name,kw,free", [
    ("miura_ori", dict(rows=3, cols=4), False),
    ("t_net", dict(rows=3, cols=5), True),
    ("voss_net", dict(rows=4, cols=4), False),
])
def test_flexible_meshes_never_fire_bit_for_bit(name, kw, free, monkeypatch):
    """Flexible meshes (nullity > 0 at every position): the bound is never evaluated to a proof and
    the polish equals the one with the proof switched off, bit for bit."""
    seq = catalog.get(name, n_positions=4, **kw)
    P = seq.positions + 1e-9 * np.random.default_rng(5).standard_normal(seq.positions.shape)
    P[0] = seq.positions[0]
    for qr in (False, True):
        opts = PolishOptions(dense_qr=qr)
        new = polish_sequence(P, seq.faces, free_shape=free, options=opts)
        assert all(s.status != "unreachable" for s in new.stages)
        assert all(n > 0 for n in new.nontrivial_flexions)
        with monkeypatch.context() as m:
            m.setattr(polish, "_flexion_unreachable", lambda *a, **k: [])
            old = polish_sequence(P, seq.faces, free_shape=free, options=opts)
        for a, b in ((new.positions, old.positions), (new.velocities, old.velocities),
                     (new.accelerations, old.accelerations)):
            assert np.array_equal(a, b)
        assert [s.status for s in new.stages] == [s.status for s in old.stages]


def test_no_skip_where_the_joint_stage_starts_from_the_derivatives(monkeypatch):
    """Shape free with a converged positions stage: the joint stage starts from the derivatives, so
    they are computed by the Gauss-Newton as before (no 'unreachable' stage), bit for bit."""
    seq = catalog.get("rigid_skew", rows=4, cols=5, seed=11, n_positions=3)
    new = polish_sequence(seq.positions, seq.faces, free_shape=True)
    assert new.stages[0].converged and any(s.name.startswith("joint") for s in new.stages)
    assert all(s.status != "unreachable" for s in new.stages)
    monkeypatch.setattr(polish, "_flexion_unreachable", lambda *a, **k: [])
    old = polish_sequence(seq.positions, seq.faces, free_shape=True)
    assert np.array_equal(new.positions, old.positions) and np.array_equal(new.velocities, old.velocities)
    assert new.emax == old.emax
