"""Issue 9 items 1, 2, 7: the given mesh is the one that flexes, to machine precision, and is
certified at the certifier's default tolerance."""
import numpy as np
import pytest

import numeric.catalog as cat
from numeric.flexion import extrapolate, handle_flexion
from numeric.metrics import face_pair_list, planarity
from numeric.polish import flex_residuals
from numeric.scenarios import flexion_derivatives
from numeric.tolerances import EXACT_EMAX, EXACT_FLEX


def _length_error_to(V, P, F):
    """Largest relative face-pair length error of positions P against the mesh V (recomputed)."""
    pairs = face_pair_list(F)
    L0 = np.linalg.norm(V[pairs[:, 0]] - V[pairs[:, 1]], axis=1)
    L = np.linalg.norm(P[:, pairs[:, 0]] - P[:, pairs[:, 1]], axis=2)
    return float(np.max(np.abs(L - L0) / L0))


MESHES = {
    "miura_uneven": lambda: cat.miura_ori(4, 5, a=1.0, b=1.3, n_positions=3).mesh(1),
    "t_net": lambda: cat.t_net(4, 5, n_positions=2).mesh(0),
    "voss_net": lambda: cat.voss_net(3, 4, n_positions=2).mesh(0),
}


@pytest.mark.parametrize("name", sorted(MESHES))
def test_handle_flexion_is_isometric_to_the_input(name):
    mesh = MESHES[name]()
    res = handle_flexion(mesh, n_positions=12, rel_range=0.04)
    assert res.success and res.exact, res.summary()
    P, F = res.sequence.positions, res.sequence.faces
    assert np.array_equal(P[res.reference], mesh.V)                  # the input itself
    assert _length_error_to(mesh.V, P, F) <= EXACT_EMAX
    assert max(planarity(p, F)[1] for p in P) <= EXACT_EMAX          # planar faces stay planar
    d = np.linalg.norm(P[:, res.meta["handle"][0]] - P[:, res.meta["handle"][1]], axis=1)
    assert np.allclose(d, res.meta["distances"], rtol=1e-12)
    assert d.max() / d.min() > 1.07                                  # the requested +-4 %
    r13, r15 = flex_residuals(P, F, res.sequence.velocities, res.sequence.accelerations)
    assert r13 <= EXACT_FLEX and r15 <= EXACT_FLEX


def test_handle_flexion_out_of_reach_stops_with_a_reason():
    # the catalogue's first Miura-ori position is near the flat state: the default handle's
    # distance can grow by 1.2 % at most; +10 % is out of reach, and no base is moved to get there
    mesh = cat.miura_ori(3, 3, n_positions=2).mesh(0)
    res = handle_flexion(mesh, n_positions=9, rel_range=0.10)
    assert not res.success
    assert "not reached" in res.reason and "cannot continue beyond" in res.reason
    assert np.array_equal(res.positions[res.reference], mesh.V)
    assert res.metrics.emax <= EXACT_EMAX                            # what was reached is exact


def test_extrapolation_keeps_the_base_and_is_polished():
    seq = cat.miura_ori(3, 3, n_positions=3)
    m = seq.mesh(1)
    der = flexion_derivatives(m, order=2, init="first_order")
    res = extrapolate(m, [0.05, 0.1, 0.15], der.velocities, der.accelerations)
    assert res.success and res.exact, res.summary()
    assert np.array_equal(res.sequence.positions[0], m.V)
    assert _length_error_to(m.V, res.sequence.positions, m.F) <= EXACT_EMAX


@pytest.mark.parametrize("name", ["miura", "t_net"])
def test_polished_handle_flexion_is_certified_at_the_default_tol(name):
    from algebra.certificate import certify_sequence
    mesh = (cat.miura_ori(3, 3, n_positions=3).mesh(1) if name == "miura"
            else cat.t_net(3, 3, n_positions=2).mesh(0))
    res = handle_flexion(mesh, n_positions=12, rel_range=0.04)
    assert res.success and res.exact, res.summary()
    s = res.sequence
    c = certify_sequence(s.positions, s.faces, s.grid_shape, velocities=s.velocities,
                         accelerations=s.accelerations)
    assert c.tol == 1e-8 and c.verdict == "flexible", c.reasons
    assert c.theorem_3_2["order"] == 2


def test_interpolation_of_a_random_skew_pair_does_not_collapse():
    # issue 9 item 4: the trivial congruent solution is excluded by construction
    from numeric.flexion import interpolate
    from numeric.mesh import QuadMesh
    A = cat.rigid_skew(3, 3, seed=3, mode="single").mesh(0)
    rng = np.random.default_rng(7)
    B = QuadMesh(A.V + 0.02 * rng.normal(size=A.V.shape), A.F, A.grid_shape)
    res = interpolate(A, B, n_positions=8)
    assert res.success, res.summary()
    assert res.motion.max() > 1e-3                         # not congruent copies of M_0
    assert max(res.meta["end_distance"]) < 0.1             # the ends stay near the given pair
    # a random skew 3x3 is rigid: exactness is claimed only when the polish converged
    assert res.exact == res.polish.converged
    if not res.exact:
        assert res.polish.reason


def test_interpolation_of_two_positions_of_a_flexible_mesh_is_exact_and_certified():
    from algebra.certificate import certify_sequence
    from numeric.flexion import interpolate
    seq = cat.t_net(3, 3, n_positions=5)
    res = interpolate(seq.mesh(1), seq.mesh(3), n_positions=10)
    assert res.success and res.exact, res.summary()
    s = res.sequence
    assert res.metrics.emax <= EXACT_EMAX
    r13, r15 = flex_residuals(s.positions, s.faces, s.velocities, s.accelerations)
    assert r13 <= EXACT_FLEX and r15 <= EXACT_FLEX
    c = certify_sequence(s.positions, s.faces, s.grid_shape, velocities=s.velocities,
                         accelerations=s.accelerations)
    assert c.verdict == "flexible" and c.theorem_3_2["order"] == 2
