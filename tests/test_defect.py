"""The flexibility defect's soundness (issue 10, items 1 and 2): no unearned `flexible`.

- Rigid 3x3 meshes given in 2-6 EXACTLY isometric configurations (real roots of the four vertex
  relations, realised by turning rigid faces: E_max ~ 1e-15), including configurations 1e-3 .. 0.3 rad
  apart (the bistable snaps of Fig. 9), never certify `flexible`, at any tolerance, in either order of
  the positions.  That they are rigid is shown independently: their resultant H is certifiably nonzero
  in ball arithmetic (Prop. 2.2: a flexible 3x3 has H == 0).
- Certified tubes: a chain built with two branches close together (a split node), followed with a step
  large enough that the float continuation jumps from one branch to the other; the certified branch
  stops before the jump.
- A truly flexible mesh keeps gap 0 along its whole branch: the closed-form catalogue flexions certify
  over the full fixed stretch.
"""
import numpy as np
import pytest

from algebra.ball64 import Ball
from algebra.bricard import submesh_relations
from algebra.certificate import certify_sequence
from algebra.continuation import follow_chain
from algebra.defect import DEFAULT_LENGTH, MIN_STRETCH, _tube, flexibility_defect
from algebra.domains import BALL64
from algebra.isometry import isometry_errors
from algebra.resultants import resultants_FGH
from numeric.mesh import grid_faces
from multiconfig_local import multiconfig, relations, system

TOLS = (1e-8, 1e-6, 1e-4, 1e-3)
F44 = grid_faces(4, 4)


def _pack(meshes):
    """Disjoint union of 3x3 meshes with the same number of positions: (N, 16 k, 3), faces."""
    P = np.concatenate(meshes, axis=1)
    F = np.concatenate([F44 + 16 * k for k in range(len(meshes))])
    return P, F


def _H_certified_nonzero(X):
    """Independent rigidity proof of a 3x3 mesh (16, 3): some coefficient of H certifiably != 0."""
    Q = [tuple(Ball(np.atleast_1d(X[q, k])) for k in range(3)) for q in range(16)]
    H = resultants_FGH(submesh_relations(BALL64, Q).T, BALL64).H
    return max(float(h.mig()[0]) for h in H) > 0


def _family(n_configs, ds, seeds, kinds=(True, False)):
    out = []
    for planar in kinds:
        for d in ds:
            for seed in seeds:
                r = multiconfig(planar, seed, d, n_configs)
                if r is not None:
                    out.append((planar, d, seed) + r)
    return out


def _check_never_flexible(family):
    P, F = _pack([f[3] for f in family])
    iso = isometry_errors(P, F)
    assert iso.E_max < 1e-13                      # exactly isometric (rounding)
    for f in family:
        X, roots = f[3][0], f[4]
        T = relations(X)
        assert max(np.abs(system(T, r)[0]).max() for r in roots) < 1e-12   # every position is a configuration
        assert np.linalg.norm(roots[1] - roots[0]) == pytest.approx(f[1], rel=0.5)
        assert _H_certified_nonzero(X)            # rigid, independently of the defect
    for order in (P, P[::-1]):
        for tol in TOLS:
            c = certify_sequence(order, F, tol=tol)
            assert c.verdict != "flexible", (tol, c.reasons)
            assert not any(s.defect_status == "below_tol" for s in c.submeshes), tol
    # each 3x3 on its own too (its own anchor), at the loosest tolerance: `flexible` at a smaller tol
    # would need every bound below that smaller tol as well
    for f in family:
        for order in (f[3], f[3][::-1]):
            c = certify_sequence(order, F44, (4, 4), tol=TOLS[-1])
            assert c.verdict in ("rigid", "inconclusive"), (f[:3], c.reasons)


@pytest.mark.slow          # 10 s CPU; fast: the same distances on seed 0 only, below
def test_rigid_meshes_in_two_exactly_isometric_close_configurations_are_never_flexible():
    family = _family(2, (1e-3, 1e-2, 0.3), (0, 1))
    assert len(family) >= 10
    _check_never_flexible(family)


def test_rigid_meshes_of_one_seed_in_two_exactly_isometric_close_configurations_are_never_flexible():
    family = _family(2, (1e-3, 1e-2, 0.3), (0,))   # every distance, planar and skew (5 s CPU)
    assert len(family) == 6
    _check_never_flexible(family)


@pytest.mark.slow          # 6 s CPU; fast: seed 2 only, below
def test_rigid_meshes_in_several_exactly_isometric_configurations_are_never_flexible():
    family = _family(5, (3e-3, 0.1), (2, 3))      # N = 3, 4, 6: the slow campaign and the generator test below
    assert len(family) >= 5
    _check_never_flexible(family)


def test_rigid_meshes_of_one_seed_in_five_exactly_isometric_configurations_are_never_flexible():
    family = _family(5, (3e-3, 0.1), (2,))        # both distances, planar and skew (3.5 s CPU)
    assert len(family) == 4
    _check_never_flexible(family)


@pytest.mark.slow
@pytest.mark.parametrize("n_configs", [2, 3, 4, 5, 6])
def test_rigid_multiconfiguration_campaign(n_configs):
    family = _family(n_configs, (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3), range(10, 16))
    assert len(family) >= 40
    _check_never_flexible(family)


# ----------------------------------------------------------------------------- certified tubes
EPS = 1e-4


def _split_node():
    """Coefficients of a chain whose projection to (z, w) is the hyperbola
    z^2 + 2 z w - w^2 = -EPS: two branches 2 sqrt(EPS) apart near the origin
    (the node z^2 + 2 z w - w^2 = 0 split); v = u = z."""
    T = np.zeros((1, 4, 3, 3))
    T[0, 0, 2, 0], T[0, 0, 1, 1], T[0, 0, 0, 2], T[0, 0, 0, 0] = 1.0, 2.0, -1.0, EPS   # T1(z, w)
    T[0, 1, 1, 0], T[0, 1, 0, 1] = 1.0, -1.0                                           # T2(v, z) = v - z
    T[0, 2, 1, 0], T[0, 2, 0, 1] = 1.0, -1.0                                           # T3(u, v) = u - v
    T[0, 3] = [[0.3, 0.1, -0.5], [0.2, 2.0, 0.4], [-0.7, 0.3, 0.9]]                    # T4(w, u), tested
    w = 0.3
    z = -w + np.sqrt(2 * w * w - EPS)
    return T, 2 * np.arctan(np.array([[w, z, z, z]]))


def _branch(psi):
    """Which branch of the hyperbola a point lies on: the sign of its coordinate along the
    eigenvector of the quadratic form's negative eigenvalue (the two branches lie in opposite cones)."""
    _, V = np.linalg.eigh(np.array([[1.0, 1.0], [1.0, -1.0]]))
    x = np.tan(psi / 2)
    return np.sign(x[:, 1] * V[0, 0] + x[:, 0] * V[1, 0])


def test_float_continuation_jumps_branches_and_the_certified_branch_stops_before():
    T, psi0 = _split_node()
    kept = np.array([[0, 1, 2]])
    cs = follow_chain(T, psi0, kept, np.array([1.0]), max_step=np.array([0.1]))
    b = _branch(cs.psi)
    jumped = b != b[0]
    assert jumped.any()                         # the case is built to jump: the float chain does
    side = np.sign(cs.arclength[jumped][np.argmin(np.abs(cs.arclength[jumped]))])
    s_jump = np.abs(cs.arclength[jumped & (np.sign(cs.arclength) == side)]).min()
    fine = follow_chain(T, psi0, kept, np.array([1.0]), max_step=np.array([0.005]))
    assert (_branch(fine.psi) == b[0]).all()    # small steps stay on the branch (and turn at the node)
    res = flexibility_defect(Ball(T), psi0, length=1.0, dropped=np.array([3]), max_step=0.1)
    reached = res.stretch[0][1] if side > 0 else -res.stretch[0][0]
    assert reached < s_jump                     # nothing beyond the jump is reported
    # the tubes alone catch the jump (without the stop near nodes): every point on the certified branch
    # lies on the anchor's branch of the hyperbola, and the jumped points are cut off
    from algebra.defect import _certified_branch, _sorted_points
    item, psi, tang, s_ = _sorted_points(cs, np.ones(cs.item.size, bool))
    _, ok_pt, _, on = _certified_branch(Ball(T), kept, item, psi, tang, s_)
    assert on.any() and (_branch(psi[on]) == b[0]).all()
    other = _branch(psi) != b[0]
    assert other.any() and not on[other].any()
    assert ok_pt[other].all()                   # true chain points, each certified: only the tubes tell
    # the same chain followed finely is certified along the branch, through the turn near the node
    ok = flexibility_defect(Ball(T), psi0, length=1.0, dropped=np.array([3]), max_step=0.01)
    assert ok.n_certified[0] == ok.n_points[0] and ok.stretch[0, 1] - ok.stretch[0, 0] >= MIN_STRETCH
    assert ok.short[0]       # but cut by the caller's length (1 rad < BRANCH_LENGTH), not by the branch's end


def test_tube_between_two_branches_fails_and_along_one_branch_holds():
    from algebra.defect import _chain_point
    T, psi0 = _split_node()
    kept = np.array([[0, 1, 2]])
    Mb = Ball(T)

    def point(x0, direction):
        d = np.asarray(direction, float)[None]
        x, ok, box = _chain_point(Mb, kept, x0, d / np.linalg.norm(d))
        assert ok.all()
        return x, box
    # a: on the upper branch near the node; b: the point across on the lower branch; c: along the upper branch
    w, z = 0.01, -0.01 + np.sqrt(2e-4 - EPS)
    xa, ba = point(np.array([[w, z, z, z]]), [1.0, 0, 0, 0])
    assert _branch(2 * np.arctan(xa))[0] == _branch(psi0)[0]
    xb, bb = point(np.array([[-w, -z, -z, -z]]), [1.0, 0, 0, 0])
    assert _branch(2 * np.arctan(xb))[0] != _branch(psi0)[0]
    assert np.linalg.norm(xb - xa) < 0.05       # close together
    assert not _tube(Mb, kept, ba, bb, xa)[0]
    # along the branch, away from the node (radius of curvature ~ sqrt(EPS) near it), a tube holds
    x1, b1 = point(np.array([[0.2, 0.08, 0.08, 0.08]]), [1.0, 0, 0, 0])
    x2, b2 = point(np.array([[0.23, 0.09, 0.09, 0.09]]), [1.0, 0, 0, 0])
    assert _branch(2 * np.arctan(x1))[0] == _branch(2 * np.arctan(x2))[0] == _branch(psi0)[0]
    assert _tube(Mb, kept, b1, b2, x1)[0]


def test_closed_form_flexions_keep_gap_zero_over_the_whole_fixed_stretch():
    """A flexible mesh has gap 0 along the whole real branch through its configuration: the catalogue's
    flexions are measured over at least DEFAULT_LENGTH each way, every point and tube certified."""
    import numeric.catalog as cat
    for name in ("miura_ori", "voss_net", "translational_net", "t_net"):
        seq = cat.get(name, n_positions=5)
        c = certify_sequence(seq.positions, seq.faces, seq.grid_shape)
        assert c.verdict == "flexible" and c.basis == "defect", name
        for s in c.submeshes:
            lo, hi = s.chain["certified_stretch"]
            assert hi - lo >= MIN_STRETCH and s.defect < 1e-10, (name, s.chain)
            assert s.chain["range"][1] - s.chain["range"][0] >= min(2 * DEFAULT_LENGTH, hi - lo) - 1e-9


@pytest.mark.parametrize("planar", [True, False])
def test_adversarial_generator_meshes_are_never_flexible_at_any_tol(planar):
    """The soundness campaign's generator (numeric.multiconfig, engineer adversarial) in 2, 4 and 6
    configurations: never `flexible` in either order at tol 1e-3 (hence at no smaller tol: `flexible` needs
    every bound below tol); rigid independently (H != 0)."""
    from numeric.multiconfig import sample_multiconfig
    meshes = [np.asarray(sample_multiconfig(n, planar=planar, seed=7 + n).positions) for n in (2, 4, 6)]
    for P in meshes:
        assert isometry_errors(P, F44).E_max < 1e-12
        assert _H_certified_nonzero(P[0])
        for order in (P, P[::-1]):
            assert certify_sequence(order, F44, (4, 4), tol=TOLS[-1]).verdict != "flexible"
