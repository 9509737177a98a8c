"""numeric.closure without numpy's private LAPACK gufuncs (another numpy layout: its import-time probe sets
``_LA = None``) gives the same numbers bit for bit (engineer user8; inputs from tests/user8_fixtures.py, which
shares no code with qmm).  The end-to-end runs of `qmm certify` / `qmm flex --method interpolate` with the probes
of numeric/closure.py and algebra/continuation.py made to fail are in notes/user8.md (identical JSON and npz);
algebra.continuation's own public-path test is tests/test_certify_identity7.py."""
import numpy as np
import pytest

import numeric.closure as closure
import user8_fixtures as U


def _inputs():
    P, F, gs = U.skew_grid(4, 4, seed=3)
    V, Fv, gv = U.voss_net(4, 4, seed=5, amp=1.0)
    return [(P[0], F, gs), (V[0], Fv, gv)]


@pytest.mark.parametrize("k", [0, 1])
def test_closure_gaps_public_path_is_bit_identical(k, monkeypatch):
    assert closure._LA is not None          # this numpy: the probe accepted the private module
    X, F, gs = _inputs()[k]
    fast = closure.closure_gaps(X, 40, 0.05)        # 2 rad each way: far enough for the chain to end or turn
    turns = closure.chain_turns(X, 12, 0.05)
    monkeypatch.setattr(closure, "_LA", None)
    slow = closure.closure_gaps(X, 40, 0.05)
    assert np.array_equal(fast, slow, equal_nan=True)
    assert np.array_equal(turns, closure.chain_turns(X, 12, 0.05), equal_nan=True)


def test_isogonal_start_public_path_is_bit_identical(monkeypatch):
    X, F, gs = _inputs()[0]
    fast = closure.make_isogonal_flexible(X, F, gs)
    monkeypatch.setattr(closure, "_LA", None)
    slow = closure.make_isogonal_flexible(X, F, gs)
    assert np.array_equal(fast.positions, slow.positions)
    assert (fast.gap, fast.step, fast.n_steps, fast.moved, fast.iterations) == (slow.gap, slow.step, slow.n_steps, slow.moved, slow.iterations)
