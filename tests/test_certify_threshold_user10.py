"""End-to-end inputs whose chain points sit at the node test's threshold (user10, adversarial to cert10).

cert10's node test (``algebra.defect._conditioning_low``) decides a chain point's ``s < NODE_FRACTION x
g0`` by a-priori Gram-matrix bounds and takes LAPACK's SVD only at the anchors and near the threshold.
These meshes were found by bisecting a catalogue parameter on the sign of ``s - thr`` at one chain point
(/tmp/user10/thrsearch.py, notes/user10.md): a Voss 3x3 (fold) and a T-net 3x3 (theta) with one point
within ~1e-14 |J|_F of a nonzero threshold, and a Voss 3x3 near its flat state (threshold ~4e-13, about
50 points near it); each also scaled by 1e6 / 1e-6.  The certificate is the same dict as with main
a340f28's node limits (tests/certify_reference10.py installed: test_certify_identity10's ``_as_before``),
and the near path (the SVD of undecided points) is really taken.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.defect as defect
import numeric.catalog as cat

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_certify_identity6 as cert6  # noqa: E402
import test_certify_identity10 as cert10  # noqa: E402

MESHES = {
    "voss fold at the threshold": lambda: cat.get("voss_net", rows=3, cols=3, seed=2, fold=0.5845338956685736,
                                                  n_positions=1),
    "t-net theta at the threshold": lambda: cat.get("t_net", rows=3, cols=3, seed=4, theta=0.2005443663801998,
                                                    n_positions=1),
    "voss near its flat state": lambda: cat.get("voss_net", rows=3, cols=3, seed=1, fold=1e-6, n_positions=1),
}
CASES = [(m, s) for m in MESHES for s in (1.0, 1e6, 1e-6)]


@pytest.mark.parametrize("mesh,scale", CASES)
def test_threshold_inputs_certificate_identical_to_a340f28(mesh, scale, monkeypatch):
    q = MESHES[mesh]()
    near = []
    real = defect._sigma_decided

    def spy(Jn, thr):
        above, below = real(Jn, thr)
        near.append(int(np.count_nonzero(~(above | below))))
        return above, below

    monkeypatch.setattr(defect, "_sigma_decided", spy)
    new = cert6.assert_case_identical(((q.positions * scale, q.faces, q.grid_shape, None), 1e-8), monkeypatch,
                                      cert10._as_before)
    assert sum(near) >= 1, "the input no longer reaches the SVD near the threshold"
    assert new.verdict == "flexible"
