"""The T-net axis search's batched residual and joint search as they were before small10 (main a340f28:
numeric/tnet_refine.py's ``_start_residuals`` and ``_search``), verbatim.

tests/test_tnet_search10.py installs these in place of the current ones and checks that every fit comes out
the same, byte for byte: small10 calls one residual for the starts of both orientations of a square grid
(one call instead of two per batch) and changes no number.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from numeric.rigid_motion import rotation_from_vector
from numeric.tnet_refine import AXIS_TOLERANCE, _rank_one, _starts


def _start_residuals(G, diag, R0s, p0s):
    """The axis searches' residuals of every start at once: ``resid(Z (B, 4), idx (B,))`` (B, 3*m*n) of
    start ``idx[b]`` (frame ``R0s[idx]``, point ``p0s[idx]``) at parameters ``Z[b]``: the net of
    :func:`axial_profiles` and :func:`_net` for that axis minus the target, over ``diag``, as
    ``R (C - Y)`` (``Y`` the target's axis-frame coordinates, ``C`` the net's: the profiles' rank-1 part by
    :func:`_rank_one`, ``mu`` the rows' mean heights), coordinates first (the residual's entries in another
    order; numeric.lockstep_lm's batch function).  Coordinates relative to the target's centroid.  World
    coordinates, not the axis frame's ``C - Y`` (the same cost and stationary axes): that took 2-3x the
    evaluations on row 23r (its Gauss-Newton matrix carries the frame's turn)."""
    m, n = G.shape[:2]
    c = G.reshape(-1, 3).mean(axis=0)
    Gc = (G.reshape(-1, 3) - c).T                                                     # (3, m n)
    R0s, q0s = np.asarray(R0s), np.asarray(p0s) - c

    def resid(Z, idx):
        B = Z.shape[0]
        rv = np.zeros((B, 3))
        rv[:, :2] = Z[:, :2]
        R = R0s[idx] @ rotation_from_vector(rv)                                       # (B, 3, 3)
        o = q0s[idx] + np.einsum("bij,bj->bi", R[:, :, :2], Z[:, 2:4])
        Rt = np.swapaxes(R, 1, 2)
        Y = (Rt @ Gc - np.einsum("bji,bj->bi", R, o)[:, :, None]).reshape(B, 3, m, n)
        D = np.empty((B, 3, m, n))
        for k, A in enumerate(_rank_one(Y[:, 0], Y[:, 1])):
            D[:, k] = A - Y[:, k]
        D[:, 2] = Y[:, 2].mean(axis=-1)[:, :, None] - Y[:, 2]
        return (R @ D.reshape(B, 3, m * n)).reshape(B, -1) / diag
    return resid


def _search(grids, diag, max_evaluations):
    """:func:`_fit_oriented` of each oriented grid of ``grids`` in **one** numeric.lockstep_lm run (the starts
    of every orientation problems of one batch: one loop's bookkeeping instead of one per orientation; each
    orientation's residual called on its own problems' rows, so every problem takes the steps it took in a run
    of its orientation alone): a list of ``(cost, R, o, evaluations)``."""
    from numeric.lockstep_lm import lockstep_least_squares     # (the one edit: an absolute import)
    parts, R0s, p0s, lo = [], [], [], 0
    for G in grids:
        starts = _starts(G)
        R0, p0 = np.stack([R for R, _ in starts]), np.stack([p for _, p in starts])
        parts.append((lo, lo + len(starts), _start_residuals(G, diag, R0, p0)))
        R0s.append(R0)
        p0s.append(p0)
        lo += len(starts)
    width = 3 * grids[0].shape[0] * grids[0].shape[1]

    def batch(Z, idx):
        out = np.empty((Z.shape[0], width))
        for first, end, resid in parts:
            sel = (idx >= first) & (idx < end)
            if sel.any():
                out[sel] = resid(Z[sel], idx[sel] - first)
        return out
    R0s, p0s = np.concatenate(R0s), np.concatenate(p0s)
    sol = lockstep_least_squares(batch, np.zeros((lo, 4)), np.array([1.0, 1.0, diag, diag]),
                                 max_nfev=int(max_evaluations), xtol=AXIS_TOLERANCE, ftol=AXIS_TOLERANCE,
                                 gtol=AXIS_TOLERANCE)
    out = []
    for first, end, _ in parts:
        b = first + int(np.argmin(sol.cost[first:end]))
        z = sol.x[b]
        R = R0s[b] @ rotation_from_vector(np.array([z[0], z[1], 0.0]))
        o = p0s[b] + R[:, :2] @ z[2:]
        out.append((float(sol.cost[b]), R, o, int(sol.nfev[first:end].sum())))
    return out


