"""close10's overhead cuts outside numeric.closure: the same numbers bit for bit.

- numeric.sequence.result's (15) residuals of a result read the c_fl blocks at the layout's vector without
  building their Problem: the same maxima as ``Problem.max_abs_constraint(x0)`` (the code before, below);
- numeric.residuals._cross allocates without ``np.broadcast_shapes`` when the shapes agree: the same values."""
import numpy as np
import pytest

from numeric.catalog import voss_net
from numeric.residuals import _cross
from numeric.sequence import result as R
from numeric.sequence.build import build_problem
from numeric.energies import Weights


def _old_derivative_residuals(Ps, F, d1, d2, order, fixed_face, weights):
    """numeric.sequence.result._derivative_residuals before close10 (main a340f28), verbatim."""
    if order == 0 or d1 is None:
        return ()
    _, prob = build_problem(Ps, F, reference=0, fixed=(), order=order, fixed_face=fixed_face,
                            weights=weights, handle_s=None, D1=d1, D2=d2 if d2 is not None else d1,
                            fix_positions=True)
    mc = prob.max_abs_constraint(prob.x0)
    return tuple(mc[k] for k in ("c_fl,1", "c_fl,2") if k in mc)


def _sequences():
    rng = np.random.default_rng(10)
    seq = voss_net(3, 3, n_positions=5)
    P, F = seq.positions, seq.faces
    V1 = seq.velocities if seq.velocities is not None else rng.normal(size=P.shape)
    V2 = seq.accelerations if seq.accelerations is not None else rng.normal(size=P.shape)
    noisy = (P + 1e-6 * rng.normal(size=P.shape), V1 + 1e-3 * rng.normal(size=P.shape),
             V2 + 1e-3 * rng.normal(size=P.shape))
    return [(P, F, V1, V2), (*noisy[:1], F, *noisy[1:])]


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("fixed_face", [0, 3])
def test_derivative_residuals_as_before(order, fixed_face):
    for P, F, V1, V2 in _sequences():
        for d2 in (V2, None):
            args = (P, F, V1, d2, order, fixed_face, Weights())
            old, new = _old_derivative_residuals(*args), R._derivative_residuals(*args)
            assert len(new) == order
            assert [float(v).hex() for v in new] == [float(v).hex() for v in old]
    assert R._derivative_residuals(P, F, None, None, 2, 0, Weights()) == ()


def test_derivative_residuals_of_a_flex_row(monkeypatch):
    """Flex 22's interpolation (N = 20): the recorded max_fl as the code before computes it from the same
    arguments."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from flex_table1 import run_row, starts
    calls, orig = [], R._derivative_residuals

    def spy(*args):
        out = orig(*args)
        calls.append((args, out))
        return out
    monkeypatch.setattr(R, "_derivative_residuals", spy)
    kind, data = starts()["22"]
    res = run_row(kind, data)
    assert calls and tuple(res.meta["max_fl"]) == calls[-1][1]
    for args, out in calls:
        assert len(out) == 2 and out == _old_derivative_residuals(*args)


def test_cross_same_values():
    rng = np.random.default_rng(3)
    for sa, sb in [((5, 3), (5, 3)), ((2, 7, 3), (2, 7, 3)), ((4, 1, 3), (4, 6, 3)), ((3,), (8, 3))]:
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        assert np.array_equal(_cross(a, b), np.cross(a, b))
        assert _cross(a, b).shape == np.broadcast_shapes(sa, sb)
