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


def _old_cvol_evaluate(self, z, jacobian=False):
    """numeric.residuals.CVol.evaluate before close10 (main a340f28), verbatim."""
    from numeric.residuals import _det_and_grad
    PX = [z[self.X[:, self.F[:, k]]] for k in range(4)]
    PY = [z[self.Y[:, self.F[:, k]]] for k in range(4)]
    dx, gx = _det_and_grad(*PX)
    dy, gy = _det_and_grad(*PY)
    c = (dx - dy).ravel()
    if not jacobian:
        return c, None
    vals = np.concatenate(list(gx) + [-g for g in gy], axis=2).ravel()
    return c, vals


def _old_cvoldot_evaluate(self, z, jacobian=False):
    """numeric.residuals.CVolDot.evaluate before close10 (main a340f28), verbatim."""
    from numeric.residuals import _TERMS_VOLDOT
    abc = []
    for L in self.levels:
        P = [z[L[:, self.F[:, k]]] for k in range(4)]
        abc.append((P[1] - P[0], P[2] - P[0], P[3] - P[0]))
    c = 0.0
    grads = [[np.zeros_like(abc[0][0]) for _ in range(3)] for _ in self.levels]
    for coef, (la, lb, lc) in _TERMS_VOLDOT[self.order]:
        u, v, w = abc[la][0], abc[lb][1], abc[lc][2]
        vxw = _cross(v, w)
        c = c + coef * np.einsum("...k,...k->...", u, vxw)
        if jacobian:
            grads[la][0] += coef * vxw
            grads[lb][1] += coef * _cross(w, u)
            grads[lc][2] += coef * _cross(u, v)
    c = np.asarray(c).ravel()
    if not jacobian:
        return c, None
    vals = []
    for ga, gb, gc in grads:
        vals += [-(ga + gb + gc), ga, gb, gc]
    return c, np.concatenate(vals, axis=2).ravel()


def test_face_volume_blocks_as_before():
    """CVol / CVolDot read their corners through index arrays composed once: the same residuals, Jacobian
    values and pattern as the code before, on a random vector of a 3 x 4 net's layout (3 positions)."""
    from numeric.problem import VariableLayout
    from numeric.residuals import CVol, CVolDot
    rng = np.random.default_rng(7)
    seq = voss_net(3, 4, n_positions=3)
    P, F = seq.positions, seq.faces
    N, nV = P.shape[:2]
    lay = VariableLayout()
    X = lay.add("X", P.reshape(-1, 3)).reshape(N, nV, 3)
    D1 = lay.add("D1", rng.normal(size=(N * nV, 3))).reshape(N, nV, 3)
    D2 = lay.add("D2", rng.normal(size=(N * nV, 3))).reshape(N, nV, 3)
    z = lay.initial() + 1e-3 * rng.normal(size=lay.initial().size)
    blocks = [CVol(F, X[1:], np.repeat(X[:1], N - 1, axis=0)), CVolDot(F, X, D1, order=1),
              CVolDot(F, X, D1, D2, order=2)]
    for b, old in zip(blocks, (_old_cvol_evaluate, _old_cvoldot_evaluate, _old_cvoldot_evaluate)):
        for jac in (False, True):
            c, v = b.evaluate(z, jacobian=jac)
            c0, v0 = old(b, z, jacobian=jac)
            assert c.tobytes() == c0.tobytes()
            assert (v is None and v0 is None) or v.tobytes() == v0.tobytes()
    ref = CVolDot(F, X, D1, D2, order=2)
    assert np.array_equal(ref.cols, np.concatenate([L[:, ref.F[:, k]] for L in ref.levels for k in range(4)],
                                                   axis=2).ravel())
