"""Certificates of float input: known flexible classes, rigid controls,
calibration of the flexibility defect, and soundness on random meshes."""
import numpy as np
import pytest

import numeric.catalog as cat
from algebra.certificate import certify_sequence
from algebra.errors import AlgebraInputError

FLEXIBLE = ["miura_ori", "voss_net", "translational_net", "t_net"]


def _cert(seq, **kw):
    return certify_sequence(seq.positions, seq.faces, seq.grid_shape, velocities=seq.velocities, **kw)


@pytest.mark.parametrize("name", FLEXIBLE + ["strip_2xn"])
def test_known_flexible_classes_certify_flexible(name):
    seq = cat.get(name)                          # N = 20 closed-form positions
    c = _cert(seq)
    assert c.verdict == "flexible" and c.proof == "numerical"
    assert c.n_positions == 20
    assert c.isometry["E_max"] < 1e-12
    if name != "strip_2xn":
        assert c.flexibility_defect <= 1e-10      # closed-form flexion
        assert all(s.chain["certified"] == s.chain["points"] for s in c.submeshes)
        assert all(s.self_check < 1e-12 and s.bricard_residual < 1e-11 for s in c.submeshes)


def test_premises_and_genericity_are_reported_honestly():
    c = _cert(cat.get("translational_net"))
    t = c.theorem_3_2
    assert t["premises_hold"] and t["property_A"] == "certified"
    assert t["order"] == 1 and t["N_required"] == 17 and t["N_required_generic"] == 9
    # Miura-ori: A22 = A20 = 0 at every vertex, so H == 0 proves nothing; the defect still decides
    c = _cert(cat.get("miura_ori"))
    assert c.verdict == "flexible"
    assert not c.theorem_3_2["premises_hold"]
    assert c.theorem_3_2["genericity"]["(29) A22,B22,C22,D22 != 0"] != "certified"
    assert any("genericity" in r for r in c.reasons)
    assert "A22" in c.submeshes[0].genericity.get("vanishing to data precision", "")


@pytest.mark.parametrize("name", ["rigid_planar", "rigid_skew"])
@pytest.mark.parametrize("mode", ["noisy", "rigid_motions", "single"])
def test_rigid_controls_are_not_flexible(name, mode):
    seq = cat.get(name, rows=4, cols=4, seed=2, mode=mode)
    c = _cert(seq)
    assert c.verdict == "rigid" and c.proof == "interval"
    assert c.flexibility_defect_lower > 1e-4
    if mode == "rigid_motions":
        assert c.isometry["E_max"] < 1e-12          # isometric, yet a trivial flexion: still rigid


def _slope(name, vertex_of):
    seq = cat.get(name, n_positions=2)
    r, cc = seq.grid_shape
    eps = np.array([1e-8, 1e-6, 1e-4, 1e-2])
    hi = []
    for e in eps:
        c = certify_sequence(cat.perturb(seq, e, vertex=vertex_of(r, cc), seed=1).positions[:1], seq.faces,
                             seq.grid_shape)
        assert c.flexibility_defect_lower <= max(s.defect_estimate for s in c.submeshes) <= c.flexibility_defect
        hi.append(c.flexibility_defect)
    return np.polyfit(np.log10(eps), np.log10(hi), 1)[0], hi


@pytest.mark.parametrize("name", FLEXIBLE)
def test_defect_is_calibrated(name):
    slope, hi = _slope(name, lambda r, c: (r // 2) * c + c // 2)
    assert 0.8 <= slope <= 1.2, (slope, hi)
    assert 1e-10 < hi[0] < 1e-6                    # of order eps (within a factor 100) for eps = 1e-8


def _pack(meshes):
    """Disjoint union of single-position meshes (one certify call covers all)."""
    P, F, off = [], [], 0
    for V, Fm in meshes:
        P.append(V)
        F.append(Fm + off)
        off += V.shape[0]
    return np.concatenate(P)[None], np.concatenate(F)


def test_soundness_no_flexible_claim_on_rigid_or_perturbed_meshes():
    meshes = []
    for s in range(100):
        for name in ("rigid_planar", "rigid_skew"):
            q = cat.get(name, rows=3, cols=3, seed=1000 + s, mode="single")
            meshes.append((q.positions[0], q.faces))
    for s in range(25):
        for name in FLEXIBLE:
            kw = dict(b=1.0 + 0.05 * s, gamma=0.7 + 0.02 * s) if name == "miura_ori" else dict(seed=s)
            q = cat.get(name, rows=3, cols=3, n_positions=2, **kw)
            q = cat.perturb(q, 1e-3, vertex=5 + (s % 2), seed=s)
            meshes.append((q.positions[0], q.faces))
    P, F = _pack(meshes)
    c = certify_sequence(P, F)
    assert len(c.submeshes) == len(meshes) == 300
    claims = [s for s in c.submeshes if s.defect < 1e-8]
    assert not claims
    assert c.verdict != "flexible"
    # and the perturbed flexible ones are certified above the tolerance, of order 1e-3
    lows = np.array([s.defect_lower for s in c.submeshes])
    assert (lows > 1e-8).mean() > 0.95


def test_bad_input():
    seq = cat.get("translational_net", n_positions=2)
    P = np.array(seq.positions)
    with pytest.raises(AlgebraInputError, match="NaN"):
        bad = P.copy(); bad[0, 3, 1] = np.nan
        certify_sequence(bad, seq.faces, seq.grid_shape)
    with pytest.raises(AlgebraInputError, match="quads"):
        certify_sequence(P, seq.faces[:, :3])
    with pytest.raises(AlgebraInputError, match="shape"):
        certify_sequence(P[..., :2], seq.faces)
    with pytest.raises(AlgebraInputError, match="zero-length|degenerate"):
        bad = P.copy(); bad[:, 1] = bad[:, 0]
        certify_sequence(bad, seq.faces, seq.grid_shape)
    with pytest.raises(AlgebraInputError, match="no interior vertex"):
        certify_sequence(P[:, :12], seq.faces[:4] if False else np.array([[0, 1, 7, 6], [1, 2, 8, 7]]))
    star = cat.get("vertex_star", n=5, n_positions=2)
    with pytest.raises(AlgebraInputError, match="valence 5"):
        certify_sequence(star.positions, star.faces)
    with pytest.raises(AlgebraInputError, match="orientation"):
        Fb = np.array(seq.faces); Fb[0] = Fb[0, ::-1]
        certify_sequence(P, Fb)


def test_appendix_b_type_certifies_flexible():
    """The linear conjugate, anti-deltoid 3x3 of Appendix B (exact rational instance from proofs/,
    3D coordinates of seven of its configurations) is flexible; one position alone too."""
    import flint
    from algebra.bricard import relations_from_sector_tangents
    from algebra.domains import QQ
    from numeric.mesh import grid_faces
    from proofs.appendix_b import _sector_cs_float, exact_instance, slot_tangents
    from proofs.flexes import flex_points
    from proofs.meshbuild import planar_3x3
    vals, _ = exact_instance("S")
    T = relations_from_sector_tangents(QQ, slot_tangents(vals)).T
    branch = flex_points(T, [flint.fmpq(k, 4) for k in (1, 2, 3, 5, 7, 9, 11)])
    sec = _sector_cs_float(vals)
    P = np.array([planar_3x3(sec, [float(c) for c in s]) for s in branch])
    for Pk in (P, P[:1]):
        c = certify_sequence(Pk, grid_faces(4, 4), (4, 4))
        assert c.verdict == "flexible" and c.flexibility_defect < 1e-10
    from numeric import MeshSequence
    moved = cat.perturb(MeshSequence(P, grid_faces(4, 4), (4, 4)), 1e-4, vertex=6, seed=0)
    c = certify_sequence(moved.positions[:1], grid_faces(4, 4), (4, 4))
    assert c.verdict == "rigid"


def test_folding_about_a_straight_line_is_a_flexion():
    """A mesh with a straight separating line of hinges flexes about it even where its 3x3 submeshes
    are rigid (Prop. 2.2's 'only if' does not cover it); a nearly straight line is reported."""
    from numeric.mesh import grid_faces
    rng = np.random.default_rng(3)
    n = 6
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    V = np.stack([j * 1.0, i * 1.2, 0.3 * rng.standard_normal((n, n))], -1).reshape(-1, 3)
    row = slice(n, 2 * n)                  # vertex row 1: made straight (y = 1.2, z = 0)
    V[row, 0], V[row, 2] = np.arange(float(n)), 0.0
    W = V.copy()
    m = np.arange(n * n) < n               # turn row 0 about the straight row 1
    y, z = W[m, 1] - 1.2, W[m, 2]
    t = 0.4
    W[m, 1], W[m, 2] = 1.2 + y * np.cos(t) - z * np.sin(t), y * np.sin(t) + z * np.cos(t)
    c = certify_sequence(np.stack([V, W]), grid_faces(n, n), (n, n))
    assert c.verdict == "flexible" and "straight line" in c.reasons[0]
    assert any(s.defect_status == "above_tol" for s in c.submeshes)   # submeshes away from the line are rigid
    V2 = V.copy()
    V2[n + 2, 2] = 1e-3                    # no longer straight: a rigid random mesh
    c = certify_sequence(V2, grid_faces(n, n), (n, n))
    assert c.verdict == "rigid"
    assert c.theorem_3_2["straightest_hinge_lines"][0]["deviation"] > 1e-4


# ----------------------------------------------------------------------------- issue 10: no unearned `flexible`
def test_positions_not_mutually_isometric_never_give_flexible_whatever_tol():
    """examples/rigid_skew_3x3_N5.npz: five positions with E_max 3.6e-2 (isometry_errors, independently of the
    defect) against iso_tol 1e-6.  At --tol 0.02 (the hint's tolerance) it was `flexible`; at any tol it is not,
    and where every defect is below tol the answer is `inconclusive` with the measured E_max."""
    import os
    from algebra.isometry import isometry_errors
    from numeric.io import read_npz
    seq = read_npz(os.path.join(os.path.dirname(__file__), "..", "examples", "rigid_skew_3x3_N5.npz"))
    assert isometry_errors(seq.positions, seq.faces).E_max > 1e-2
    for tol in (1e-8, 1e-4, 0.02, 0.5, 10.0):
        c = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=tol)
        assert c.verdict != "flexible", tol
    c = certify_sequence(seq.positions, seq.faces, seq.grid_shape, tol=10.0)
    assert c.verdict == "inconclusive" and "not mutually isometric" in c.reasons[0]
    assert f"{c.isometry['E_max']:.2e}" in c.reasons[0]


def test_a_flexible_mesh_with_one_position_off_is_inconclusive_not_flexible():
    """Closed-form translational-net positions with the LAST one moved by 1e-3 (the anchor, the middle
    position, is untouched, so every defect stays at rounding level): it was `flexible`; the positions
    disagree (E_max computed independently by isometry_errors), so it is `inconclusive` with that E_max."""
    from algebra.isometry import isometry_errors
    seq = cat.get("translational_net", n_positions=5)
    P = np.array(seq.positions)
    P[-1, 5] += [1e-3, 0.0, 0.0]
    e = isometry_errors(P, seq.faces).E_max
    assert e > 1e-4
    c = certify_sequence(P, seq.faces, seq.grid_shape)
    assert c.theorem_3_2["anchor_position"] == 2 and c.flexibility_defect < 1e-10
    assert c.verdict == "inconclusive" and "not mutually isometric" in c.reasons[0]
    assert f"{e:.2e}" in c.reasons[0]
    c = certify_sequence(P[:-1], seq.faces, seq.grid_shape)          # the four that agree: flexible
    assert c.verdict == "flexible"


def _hinged_pair(n=6, seed=3, t=0.4):
    """A random n x n grid whose vertex row 1 is a straight line, and the same turned about it by t:
    two exactly isometric positions (row 0 turns rigidly about the line)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    V = np.stack([j * 1.0, i * 1.2, 0.3 * rng.standard_normal((n, n))], -1).reshape(-1, 3)
    V[n:2 * n, 0], V[n:2 * n, 2] = np.arange(float(n)), 0.0
    W = V.copy()
    m = np.arange(n * n) < n
    y, z = W[m, 1] - 1.2, W[m, 2]
    W[m, 1], W[m, 2] = 1.2 + y * np.cos(t) - z * np.sin(t), y * np.sin(t) + z * np.cos(t)
    return V, W


def test_straight_hinge_line_from_non_isometric_positions_is_not_flexible():
    from algebra.isometry import isometry_errors
    from numeric.mesh import grid_faces
    n = 6
    V, W = _hinged_pair(n)
    F = grid_faces(n, n)
    assert isometry_errors(np.stack([V, W]), F).E_max < 1e-12
    assert certify_sequence(np.stack([V, W]), F, (n, n)).basis == "straight_hinge_line"
    W2 = W.copy()
    W2[3 * n + 3] += [0.0, 0.0, 2e-3]                   # one vertex away from the line moved: not isometric
    assert isometry_errors(np.stack([V, W2]), F).E_max > 1e-6
    c = certify_sequence(np.stack([V, W2]), F, (n, n), tol=1e-2)
    assert c.verdict != "flexible"
    assert any("not mutually isometric" in r for r in c.reasons)


def test_flat_grid_summary_says_what_the_verdict_rests_on():
    """A flat 4 x 4 grid folds about any straight row (an exact flexion, built here); the summary names the
    straight line of hinges, never 'defect <= inf'."""
    from algebra.report import summary_line, to_markdown
    from numeric.mesh import grid_faces
    for n in (4, 5):
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        V = np.stack([j * 1.0, i * 1.0, 0.0 * i], -1).reshape(-1, 3)
        W = V.copy()                                       # fold row 0 about row 1 by 0.5 rad: exactly isometric
        m = np.arange(n * n) < n
        W[m, 1], W[m, 2] = 1.0 - np.cos(0.5), np.sin(0.5)
        for P in (V[None], np.stack([V, W])):
            c = certify_sequence(P, grid_faces(n, n), (n, n))
            line = summary_line(c)
            assert c.verdict == "flexible" and c.basis == "straight_hinge_line"
            assert "inf" not in line and "straight line of hinges" in line
            assert not any("inf" in r for r in c.reasons)
            assert "<= inf" not in to_markdown(c)


def test_a_short_stretch_supports_flexible_only_with_theorem_32():
    """A certified stretch shorter than MIN_STRETCH (forced here with length=0.2) proves nothing near isolated
    configurations: with Theorem 3.2's premises (20 closed-form positions of a translational net, velocities
    given: N >= 17) the verdict is `flexible` resting on the theorem; with 2 positions `inconclusive`."""
    from algebra.defect import MIN_STRETCH
    seq = cat.get("translational_net")
    c = _cert(seq, length=0.2)
    assert all(s.defect_status == "short" for s in c.submeshes)
    assert all(s.chain["certified_stretch"][1] - s.chain["certified_stretch"][0] < MIN_STRETCH for s in c.submeshes)
    assert c.theorem_3_2["premises_hold"]
    assert c.verdict == "flexible" and c.basis == "theorem_3_2"
    two = certify_sequence(seq.positions[:2], seq.faces, seq.grid_shape, length=0.2)
    assert not two.theorem_3_2["premises_hold"]
    assert two.verdict == "inconclusive" and "shorter than" in two.reasons[0]
    assert certify_sequence(seq.positions[:2], seq.faces, seq.grid_shape).verdict == "flexible"


def _oblique_hinged_sequence(n=6, seed=11, angles=(0.0, 0.2, 0.4, 0.6)):
    """A random skew n x n grid whose vertex column 2 lies on a line of generic (oblique) direction, and the
    part beyond it turned about that line by each of ``angles`` (Rodrigues): positions isometric to rounding
    (the coordinates of the line are rounded, unlike an axis-aligned line)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    V = np.stack([j * 1.0, i * 1.1, 0.3 * rng.standard_normal((n, n))], -1).reshape(-1, 3)
    d = np.array([0.31, 0.87, 0.38])
    d /= np.linalg.norm(d)
    p0 = np.array([2.0, 0.0, 0.1])
    col = np.arange(n) * n + 2
    V[col] = p0 + np.outer(np.arange(n) * 1.1, d)          # column 2 on the oblique line
    moving = (np.arange(n * n) % n) > 2                     # vertex columns 3.. turn about it
    K = np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])
    out = []
    for t in angles:
        Rm = np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K
        W = V.copy()
        W[moving] = p0 + (V[moving] - p0) @ Rm.T
        out.append(W)
    return np.stack(out)


def test_oblique_straight_hinge_line_to_rounding_is_a_flexion():
    """A fold about a straight line of hinges whose coordinates are rounded (oblique direction): the line's
    deviation, computed independently here from cross products, is at rounding level; the certificate finds the
    line and says flexible.  (Before: pi - arccos(cos) read the line as bent by 1.5e-8 .. 2.1e-8 rad > tol 1e-8
    and the certificate said rigid -- table1 row 5/23l's 27 positions, isometric to 7e-16, folding about such a
    column: notes/refine1.md.)"""
    from algebra.creases import straight_lines
    from algebra.isometry import isometry_errors
    from numeric.mesh import grid_faces
    n = 6
    P = _oblique_hinged_sequence(n)
    F = grid_faces(n, n)
    assert isometry_errors(P, F).E_max < 1e-13
    col = np.arange(n) * n + 2
    for W in P:                                             # independent: sines of the bend angles
        e = np.diff(W[col], axis=0)
        ln = np.linalg.norm(e, axis=1)
        assert (np.linalg.norm(np.cross(e[:-1], e[1:]), axis=1) / (ln[:-1] * ln[1:])).max() < 1e-14
        line = [l for l in straight_lines(W, F) if set(l.vertices) == set(col.tolist())]
        assert line and line[0].deviation < 1e-13
    c = certify_sequence(P, F, (n, n))
    assert c.verdict == "flexible" and c.basis == "straight_hinge_line"


def _rigid_block_flexion(m=3, seed=2, n_positions=5):
    """An exact flexion in which most 3x3 submeshes move rigidly: every face of an exactly flexing 2x2 strip
    (numeric.catalog.strip_2xn, closed form) becomes a rigid m x m block of random skew fine faces, the fine
    vertices on the strip's inner edges lying on those (straight) edges; position k moves each block by its
    face's rigid motion (Kabsch on the face's four corners).  Returns (positions, faces, grid_shape, blocks)."""
    from numeric.catalog import strip_2xn
    from numeric.mesh import grid_faces
    seq = strip_2xn(2, seed=seed, n_positions=n_positions)
    Pc = seq.positions.reshape(n_positions, 3, 3, 3)
    rng = np.random.default_rng(seed)
    n = 2 * m + 1
    X0, owner = np.zeros((n, n, 3)), np.zeros((n, n), int)
    for a in range(n):
        for b in range(n):
            fi, fj = min(a // m, 1), min(b // m, 1)
            s, t = (a - fi * m) / m, (b - fj * m) / m
            c = Pc[0]
            X0[a, b] = ((1 - s) * (1 - t) * c[fi, fj] + s * (1 - t) * c[fi + 1, fj] + (1 - s) * t * c[fi, fj + 1]
                        + s * t * c[fi + 1, fj + 1])
            if a != m and b != m:                             # off the hinge segments: skew blocks
                X0[a, b] += 0.15 * rng.standard_normal(3)
            owner[a, b] = 2 * fi + fj
    out = []
    for k in range(n_positions):
        X = np.zeros_like(X0)
        for f in range(4):
            fi, fj = divmod(f, 2)
            A, B = Pc[0, fi:fi + 2, fj:fj + 2].reshape(4, 3), Pc[k, fi:fi + 2, fj:fj + 2].reshape(4, 3)
            U, _, Vt = np.linalg.svd((A - A.mean(0)).T @ (B - B.mean(0)))
            R = Vt.T @ np.diag([1, 1, np.sign(np.linalg.det(Vt.T @ U.T))]) @ U.T
            X[owner == f] = (X0[owner == f] - A.mean(0)) @ R.T + B.mean(0)
        out.append(X.reshape(-1, 3))
    return np.stack(out), grid_faces(n, n), (n, n), owner.ravel()


def test_rigid_blocks_turning_about_straight_segments_are_not_certified_rigid():
    """A flexion that moves some 3x3 submeshes rigidly is not covered by Prop. 2.2's 'only if': the rigid
    defects of those submeshes do not show the mesh rigid.  Built exactly (rigid skew blocks of a flexing 2x2
    strip) and checked independently here: positions isometric to rounding, each block congruent in every
    position, the mesh moving.  The certificate said rigid (the four corner submeshes, each inside one block,
    have defect > tol); now inconclusive, naming the still submeshes (table1 row 16b's polished sequences are
    such a motion: notes/refine1.md)."""
    from algebra.isometry import isometry_errors
    P, F, gs, owner = _rigid_block_flexion()
    assert isometry_errors(P, F).E_max < 1e-13
    for f in range(4):                                        # every block congruent in every position
        X = P[:, owner == f]
        D = np.linalg.norm(X[:, :, None] - X[:, None, :], axis=-1)
        assert np.ptp(D, axis=0).max() < 1e-12
    X = P[:, owner <= 1]                                      # two blocks: they turn against each other
    D = np.linalg.norm(X[:, :, None] - X[:, None, :], axis=-1)
    assert np.ptp(D, axis=0).max() > 0.1
    c = certify_sequence(P, F, gs)
    assert c.verdict == "inconclusive"
    assert "congruent in all 5 positions" in c.reasons[0]
    assert sum(s.defect_status == "above_tol" for s in c.submeshes) == 4
    c2 = certify_sequence(P[:1], F, gs)                       # one position: no motion seen, rigid as before
    assert c2.verdict == "rigid"
