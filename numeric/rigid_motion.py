"""The best proper rigid motion between two point sets (Kabsch's algorithm), written once.

Used where positions from solvers that leave each mesh in its own frame are compared or
averaged: the densification's alignment (numeric.densify), the in-class fits' distances
(numeric.voss_refine, numeric.design.tnet, numeric.remesh.revolution_fit).  scipy's
``Rotation.align_vectors`` does the same for centred vectors; this keeps the translation and the
proper (det = +1) constraint in one place, on plain (k, 3) arrays.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

__all__ = ["proper_rigid_motion", "aligned_onto", "aligned_onto_derivative", "aligned_distance_max",
           "rotation_from_vector", "frame_about", "tilted_axis_frames"]


def proper_rigid_motion(A, B) -> Tuple[np.ndarray, np.ndarray]:
    """``(R, t)``: the proper rigid motion ``x -> R x + t`` taking ``A`` (k, 3) nearest ``B`` (k, 3)
    in the least-squares sense (Kabsch; a reflection is excluded by the sign of the determinant)."""
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    a0, b0 = A.mean(0), B.mean(0)
    U, _, Vt = np.linalg.svd((A - a0).T @ (B - b0))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, b0 - R @ a0


def aligned_onto(A, B) -> np.ndarray:
    """``A`` moved onto ``B`` by :func:`proper_rigid_motion`."""
    R, t = proper_rigid_motion(A, B)
    return np.asarray(A, dtype=np.float64) @ R.T + t


def aligned_onto_derivative(A, dA, B) -> np.ndarray:
    """Derivatives ``(k, nV, 3)`` of :func:`aligned_onto` ``(A, B)`` along the ``k`` directions ``dA``
    (k, nV, 3) of ``A`` (nV, 3), ``B`` held (the chain rule through Kabsch, exactly).

    With ``Ac = A - mean(A)``, ``H = Ac^T (B - mean(B))`` and the optimal ``R``, ``S = H R`` is symmetric;
    differentiating that, ``dR = R [w]_x`` with ``(tr(S) I - S) w = b``, ``[b]_x = R^T dH^T - dH R``;
    the aligned points move by ``Ac dR^T + (dA - mean(dA)) R^T``.  Valid where ``tr(S) I - S`` is
    regular (a unique best rotation)."""
    A, B = np.asarray(A, dtype=np.float64), np.asarray(B, dtype=np.float64)
    dA = np.asarray(dA, dtype=np.float64)
    R, _ = proper_rigid_motion(A, B)
    Ac, Bc = A - A.mean(0), B - B.mean(0)
    dAc = dA - _vertex_mean(dA)
    H = Ac.T @ Bc
    S = H @ R
    dH = np.einsum("kvi,vj->kij", dAc, Bc)
    Bm = R.T @ np.swapaxes(dH, 1, 2) - dH @ R                     # skew (k, 3, 3)
    b = np.stack([Bm[:, 2, 1], Bm[:, 0, 2], Bm[:, 1, 0]], axis=1)
    w = np.linalg.solve(np.trace(S) * np.eye(3) - S, b.T).T
    Wx = np.zeros(w.shape[:1] + (3, 3))
    Wx[:, 0, 1], Wx[:, 0, 2], Wx[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    Wx[:, 1, 0], Wx[:, 2, 0], Wx[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    dR = R @ Wx
    return _rows_times(Ac, dR, dAc @ R.T)


def _vertex_mean(dA) -> np.ndarray:
    """``dA.mean(axis=1, keepdims=True)`` (k, 1, 3) of ``dA`` (k, nV, 3), the same bits at half the CPU: numpy sums a
    reduction over a middle axis of a C-ordered array in order, ``((x_0 + x_1) + x_2) + ...`` (the inner loop runs
    over the last axis, of length 3), and so does a reduction over the first axis of the transposed copy (nV, k,
    3), whose inner loop runs over k * 3 contiguous values (2.7 against 1.3 ms at k = 347, nV = 585, the Voss
    fit of Table 1 row 16b; tests/test_voss_eval10.py); then the same division by nV."""
    if dA.ndim != 3 or dA.shape[1] < 2 or not dA.flags.c_contiguous:
        return dA.mean(axis=1, keepdims=True)
    s = np.add.reduce(np.ascontiguousarray(dA.transpose(1, 0, 2)), axis=0)
    return np.true_divide(s, dA.shape[1], out=s).reshape(dA.shape[0], 1, dA.shape[2])


def _rows_times(Ac, dR, plus=None) -> np.ndarray:
    """``out[k, v, i] = sum_j Ac[v, j] dR[k, i, j]`` (k, nV, 3), the products summed as ``((p0 + p2) + p1) + 0``:
    elementwise IEEE operations on contiguous (k, nV) rows, 3 ms against 9.5 ms for
    ``np.einsum("vj,kij->kvi", Ac, dR)`` at k = 347, nV = 585 (the Voss fit of Table 1 row 16b), and the
    einsum's bytes on this build (numpy 2.4 sums the three products in two lanes, p0 + p2 and p1:
    notes/kabsch7.md, tests/test_voss_final_jacobian.py), so the fits it feeds keep theirs."""
    AcT = np.ascontiguousarray(Ac.T)
    out = np.empty((dR.shape[0], Ac.shape[0], 3)) if plus is None else plus
    for i in range(3):
        o = dR[:, i, 0, None] * AcT[0]
        o += dR[:, i, 2, None] * AcT[2]
        o += dR[:, i, 1, None] * AcT[1]
        o += 0.0                                 # -0 -> +0, as the einsum's sum from +0 (nothing else moves)
        if plus is None:
            out[:, :, i] = o
        else:                                    # out_i + plus_i (an IEEE sum commutes), in place in ``plus``
            np.add(o, plus[:, :, i], out=plus[:, :, i])
    return out


def aligned_distance_max(A, B) -> float:
    """Largest vertex distance between ``B`` and ``A`` aligned onto it."""
    return float(np.max(np.linalg.norm(aligned_onto(A, B) - np.asarray(B, dtype=np.float64), axis=1)))


def rotation_from_vector(rotvec) -> np.ndarray:
    """The rotation matrix (3, 3) of a rotation vector (axis times angle), or (B, 3, 3) of a stack (B, 3):
    scipy's ``Rotation.from_rotvec(rotvec).as_matrix()``.  A stack of float64 vectors goes straight to the
    Cython functions that call runs (scipy.spatial.transform._rotation_cy: the same code, so the same bits,
    without the array-API dispatch: 29 -> 7 us per call, most of the rotations' cost in the class fits'
    batched residuals, notes/fits9.md); anything else, or a scipy without that module, through ``Rotation``."""
    rv = np.asarray(rotvec)
    if _ROTATION_CY is not None and rv.ndim == 2 and rv.shape[1] == 3 and rv.dtype == np.float64:
        return np.asarray(_ROTATION_CY.as_matrix(_ROTATION_CY.from_rotvec(np.ascontiguousarray(rv))))
    from scipy.spatial.transform import Rotation
    return Rotation.from_rotvec(rotvec).as_matrix()


def _rotation_backend():
    """scipy's Cython rotation functions where they exist and agree with ``Rotation`` bit for bit on a probe."""
    try:
        from scipy.spatial.transform import Rotation
        from scipy.spatial.transform import _rotation_cy as cy
        probe = np.array([[0.3, -0.2, 0.0], [1e-9, 2e-9, 0.0], [0.0, 0.0, 0.0], [2.0, 1.0, -0.5]])
        ours = np.asarray(cy.as_matrix(cy.from_rotvec(probe)))
        same = ours.tobytes() == Rotation.from_rotvec(probe).as_matrix().tobytes()
    except Exception:                                           # noqa: BLE001 -- any failure: the public path
        return None
    return cy if same else None


_ROTATION_CY = _rotation_backend()


def tilted_axis_frames(R0, o0, Z):
    """The frames ``R`` (B, 3, 3) and axis points ``o`` (B, 3) of the axis searches of the axial T-net and
    helical-lattice fits (numeric.tnet_refine, numeric.helical_refine) for parameter rows ``Z`` (B, >= 4):
    ``R0`` turned by the rotation vector ``(Z[:, 0], Z[:, 1], 0)`` in its own frame, ``o0`` moved by
    ``Z[:, 2:4]`` along the turned frame's first two columns (one matrix product per row, so each row has
    the bits of the unbatched frame)."""
    rv = np.zeros((Z.shape[0], 3))
    rv[:, :2] = Z[:, :2]
    R = R0 @ rotation_from_vector(rv)
    o = o0 + np.stack([R[b, :, :2] @ Z[b, 2:4] for b in range(Z.shape[0])])
    return R, o


def frame_about(axis) -> np.ndarray:
    """An orthonormal frame (3, 3) whose third column is ``axis`` (normalised) -- the axis searches of
    the axial T-net and helical-lattice fits (numeric.tnet_refine, numeric.helical_refine)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    t = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, t)
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(a, e1), a], axis=1)
