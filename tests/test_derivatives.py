"""algebra.derivatives: the infinitesimal order that supplied derivatives certify (13), (15)."""
import numpy as np

import numeric.catalog as cat
from algebra.derivatives import infinitesimal_order


def test_flexion_velocities_are_first_order():
    seq = cat.get("translational_net", n_positions=5)
    order, note = infinitesimal_order(seq.positions, seq.faces, seq.velocities, None, 1e-6)
    assert order == 1 and "order 1" in note
    assert infinitesimal_order(seq.positions, seq.faces, None, None, 1e-6)[0] == 0


def test_rigid_motions_and_random_fields_are_order_zero():
    seq = cat.get("miura_ori", n_positions=3)
    P = seq.positions
    omega, c = np.array([0.3, -0.2, 0.5]), np.array([1.0, 2.0, -1.0])
    rigid = np.cross(omega, P) + c                     # an infinitesimal rigid motion: satisfies (13) trivially
    order, note = infinitesimal_order(P, seq.faces, rigid, None, 1e-6)
    assert order == 0 and "rigid motion" in note
    noise = np.random.default_rng(0).standard_normal(P.shape)
    order, note = infinitesimal_order(P, seq.faces, noise, None, 1e-6)
    assert order == 0 and "(13) residual" in note
    assert infinitesimal_order(P, seq.faces, np.zeros_like(P), None, 1e-6)[0] == 0


def test_second_order_needs_accelerations_satisfying_15():
    # Miura-ori in closed form: exact velocities d/dpsi, accelerations by central differences of them
    from numeric.catalog import _miura_positions
    psi = np.array([0.3, 0.5, 0.7])
    P = _miura_positions(3, 3, 1.0, 1.0, np.pi / 3, psi)
    V = _miura_positions(3, 3, 1.0, 1.0, np.pi / 3, psi, deriv=True)
    h = 1e-5
    A = (_miura_positions(3, 3, 1.0, 1.0, np.pi / 3, psi + h, deriv=True)
         - _miura_positions(3, 3, 1.0, 1.0, np.pi / 3, psi - h, deriv=True)) / (2 * h)
    F = cat.get("miura_ori", rows=3, cols=3, n_positions=2).faces
    order, note = infinitesimal_order(P, F, V, A, 1e-6)
    assert order == 2 and "order 2" in note
    # accelerations violating (15) drop the order back to 1
    bad = np.random.default_rng(1).standard_normal(P.shape)
    order, note = infinitesimal_order(P, F, V, bad, 1e-6)
    assert order == 1 and "violate (15)" in note
