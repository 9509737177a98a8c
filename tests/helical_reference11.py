"""numeric/helical_refine.py's batched residual as it was before small11 (main bbcd02e): ``_axis_rotations``,
``_placed`` and ``_start_residuals``, verbatim.  tests/test_lockstep_lean11.py installs these in place of the current
ones and checks that every helical fit comes out the same, byte for byte.  Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from numeric.helical_refine import SMALL_TURN


def _axis_rotations(Z):
    """The rotations (B, 3, 3) of the rotation vectors ``(Z[:, 0], Z[:, 1], 0)`` (Rodrigues' formula
    ``I + sin(t) / t K + (1 - cos t) / t^2 K^2``, ``K`` the cross-product matrix, written out for a vector in
    the ``e1, e2`` plane; the series below SMALL_TURN)."""
    x, y = Z[:, 0], Z[:, 1]
    t2 = x * x + y * y
    t = np.sqrt(t2)
    small = t < SMALL_TURN
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1.0 - t2 / 6.0, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(ts)) / (ts * ts))
    R = np.empty((Z.shape[0], 3, 3))
    R[:, 0, 0], R[:, 1, 1], R[:, 2, 2] = 1.0 - b * y * y, 1.0 - b * x * x, 1.0 - b * t2
    R[:, 0, 1] = R[:, 1, 0] = b * x * y
    R[:, 0, 2], R[:, 2, 0] = a * y, -a * y
    R[:, 1, 2], R[:, 2, 1] = -a * x, a * x
    return R


def _placed(Z, R0s, o0s, grid_shape):
    """The lattices (B, m*n, 3) of parameter rows ``Z`` (B, 11) about the start frames ``R0s`` (B, 3, 3) and
    points ``o0s`` (B, 3): the frame ``R0`` turned by ``(Z[:, 0], Z[:, 1], 0)`` in its own frame, the axis
    point moved by ``Z[:, 2:4]`` along the turned frame's first two columns, :func:`helical_positions` of
    ``Z[:, 4:]`` placed there; and the frames ``R`` (B, 3, 3), axis points ``o`` (B, 3)."""
    m, n = grid_shape
    i, j = np.divmod(np.arange(m * n, dtype=np.float64), n)          # vertex (i, j) at i n + j, exact
    R = R0s @ _axis_rotations(Z)
    o = o0s + R[:, :, 0] * Z[:, 2, None] + R[:, :, 1] * Z[:, 3, None]
    r, p0, z0, a, b, h, k = (Z[:, c, None] for c in range(4, 11))
    t = p0 + i * a + j * b
    Y = np.stack([r * np.cos(t), r * np.sin(t), z0 + i * h + j * k], axis=1)             # (B, 3, m n)
    return np.swapaxes(R @ Y, 1, 2) + o[:, None, :], R, o


def _start_residuals(T, diag, R0s, o0s, grid_shape):
    """The fit's residuals of every start at once: ``resid(Z (B, 11), idx (B,))`` (B, m*n*3) of start
    ``idx[b]`` at parameters ``Z[b]``, ``(lattice - T) / diag`` (:func:`_placed`; numeric.lockstep_lm's batch
    function: each row depends on its own start and parameters only)."""
    R0s, o0s = np.asarray(R0s), np.asarray(o0s)

    def resid(Z, idx):
        X = _placed(Z, R0s[idx], o0s[idx], grid_shape)[0]
        return ((X - T) / diag).reshape(Z.shape[0], -1)
    return resid
