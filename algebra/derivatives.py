"""Order of infinitesimal flexibility that supplied derivatives satisfy (2.3, (13), (15)).

Theorem 3.2's bound depends on it (``algebra.theorem32``: a sample of a k-th
order infinitesimally flexible position is a zero of H of multiplicity k + 1).
A float check: the order only selects which count is compared, the premises
are reported as such.
"""
from __future__ import annotations

import numpy as np

from .isometry import FACE_PAIRS
from .tolerances import RIGID_MOTION_REL

__all__ = ["infinitesimal_order"]


def infinitesimal_order(P, faces, velocities, accelerations, tol):
    """Order (0, 1, 2) of infinitesimal flexibility that the supplied
    derivatives satisfy at every position, by the residuals of (15) relative
    to their natural scale, and a note.  A float check (the order only
    selects which count of Theorem 3.2 is compared).

    P : (N, nV, 3) float positions; faces : (nF, 4) int; velocities,
    accelerations : (N, nV, 3) or None; tol : relative residual accepted
    (the certificate passes ``iso_tol``).  Returns ``(order, note)``."""
    if velocities is None:
        return 0, "no velocities given: samples counted as order 0"
    pairs = FACE_PAIRS
    Vd = np.asarray(velocities, float)
    Q = P[:, faces]
    dQ = Vd[:, faces]
    dv = Q[:, :, pairs[:, 0]] - Q[:, :, pairs[:, 1]]
    dd = dQ[:, :, pairs[:, 0]] - dQ[:, :, pairs[:, 1]]
    c1 = np.einsum("...i,...i->...", dv, dd)
    scale1 = np.linalg.norm(dv, axis=-1) * np.linalg.norm(dd, axis=-1).max()
    if not np.isfinite(c1).all() or np.linalg.norm(dd) == 0:
        return 0, "velocities are zero or not finite"
    r1 = float(np.abs(c1).max() / max(scale1.max(), 1e-300))
    # a rigid motion is not an infinitesimal flexion: fit c x v + cbar per position
    nontriv = 0.0
    for k in range(P.shape[0]):
        X = P[k]
        A = np.zeros((3 * X.shape[0], 6))
        A[0::3, 1], A[0::3, 2] = X[:, 2], -X[:, 1]
        A[1::3, 0], A[1::3, 2] = -X[:, 2], X[:, 0]
        A[2::3, 0], A[2::3, 1] = X[:, 1], -X[:, 0]
        A[0::3, 3] = A[1::3, 4] = A[2::3, 5] = 1.0
        b = Vd[k].ravel()
        res = b - A @ np.linalg.lstsq(A, b, rcond=None)[0]
        nontriv = max(nontriv, float(np.linalg.norm(res) / max(np.linalg.norm(b), 1e-300)))
    if r1 > tol or nontriv < RIGID_MOTION_REL:
        why = f"(13) residual {r1:.1e}" if r1 > tol else "velocities are a rigid motion"
        return 0, f"velocities not a non-trivial infinitesimal flexion ({why}): order 0"
    if accelerations is None:
        return 1, f"velocities satisfy (13) to {r1:.1e}: order 1"
    Ad = np.asarray(accelerations, float)
    da = Ad[:, faces][:, :, pairs[:, 0]] - Ad[:, faces][:, :, pairs[:, 1]]
    c2 = np.einsum("...i,...i->...", dv, da) + np.einsum("...i,...i->...", dd, dd)
    scale2 = np.linalg.norm(dv, axis=-1) * np.linalg.norm(da, axis=-1).max() + (np.linalg.norm(dd, axis=-1) ** 2).max()
    r2 = float(np.abs(c2).max() / max(scale2.max(), 1e-300))
    if r2 > tol:
        return 1, f"accelerations violate (15) (residual {r2:.1e}): order 1"
    return 2, f"derivatives satisfy (15) to {max(r1, r2):.1e}: order 2"
