"""The trivial (straight-line hinge) type, numeric.design.trivial: designs flex by turning the top row
about the straight middle-row polyline, certified; moving a sector of a line vertex makes them rigid,
moving one of the fixed part (what numeric.design.perturb.off_variety does) keeps them in the class."""
import numpy as np
import pytest

from algebra.certificate import certify_sequence
from numeric.design import design_3x3
from numeric.design.perturb import off_variety, off_variety_at
from numeric.design.types import trivial_residuals
from numeric.linkage import rigid_fit


@pytest.mark.parametrize("seed", [pytest.param(0, marks=pytest.mark.slow), 5])   # seed 0: 1.7 s CPU
def test_trivial_designs_turn_the_top_row_and_certify(seed):
    d = design_3x3("trivial", seed=seed, n_positions=6)
    assert np.max(np.abs(trivial_residuals(d.sectors.ravel()))) < 1e-12
    assert np.max(np.abs(d.central[:, [0, 2]])) < 1e-12          # w = v = 0: the middle row stays flat
    assert np.ptp(d.central[:, 3]) < 1e-12 and np.ptp(d.psi) > 0.3
    P = d.sequence.positions
    rest = np.arange(4, 16)                                        # vertex rows 1..3 move as one body
    for k in range(1, len(P)):
        assert rigid_fit(P[0][rest], P[k][rest])[2] < 1e-12
    assert certify_sequence(P, d.sequence.faces, (4, 4)).verdict == "flexible"


def test_moving_a_line_sector_breaks_it_moving_the_fixed_part_does_not():
    d = design_3x3("trivial", seed=0, n_positions=6)
    P, S2, _ = off_variety(d, 1e-3)                 # vertex (2,2) re-closed: still a hinge (a positive control)
    assert np.max(np.abs(trivial_residuals(S2.ravel()))) < 1e-12
    assert certify_sequence(P[None], d.sequence.faces, (4, 4)).verdict == "flexible"
    verdicts = []
    for eps in (1e-3, -1e-4, 1e-5):                  # s_ur of (1,1): the line bends
        P, S2, _ = off_variety_at(d, eps, 0, 3)
        assert abs(np.max(np.abs(trivial_residuals(S2.ravel()))) - abs(eps)) < 1e-12
        verdicts.append(certify_sequence(P[None], d.sequence.faces, (4, 4)).verdict)
    # measured: rigid by the resultants at 1e-3 and 1e-4; at 1e-5 inconclusive (a singular point of the
    # relations: the closing configuration keeps the middle row flat), never flexible
    assert verdicts[:2] == ["rigid", "rigid"] and verdicts[2] != "flexible"
