"""Interpolation between two positions (3.5.3) without collapse to the trivial solution.

The paper frees every mesh, the given two included, and minimises
``E_iso(M_0, M_1) + ... + E_iso(M_0, M_{N-1})`` (+ ``E_flex,k``).  From the
straight path between a mesh and a deformed copy, LM then slides to the
trivial solution: every mesh congruent to M_0 (measured: random skew 3x3
pairs with a 2 % deformation end "congruent to M_0").  Here the trivial
solution is excluded by construction:

- the distance of one vertex pair sharing no face (:func:`motion_handle`:
  the pair whose distance changes most, relatively, from the first given
  mesh to the second) is prescribed in every mesh, interpolated linearly
  between its two given values (the handle constraint of 3.5.2): congruent
  meshes cannot meet it;
- the two end meshes are anchored to the given pair (numeric.residuals.
  CAnchor, a point-to-point closeness (19)) with a decreasing weight
  (``ANCHOR_SCHEDULE``, one staged LM solve per weight, each from the
  previous one, the last with weight 0: the paper's energy plus the
  handle, run to E_max <= INTERPOLATION_LM_GOAL), so that the sequence
  stays near the given pair;
- the final polish (numeric.polish, shape free, with the handle) solves the
  exact constraints by minimum-norm steps, which move the sequence as little
  as possible.

Measured (benchmarks/interpolate_rate.py, 20 random skew 3x3 pairs with a 2 %
deformation, N = 20): 13 give a non-trivial sequence at LM precision, 5
certify flexible at the certifier's default tolerance (4 of them polished to
machine precision); the others stall in the polish at a least-squares
minimum -- a random skew 3x3 is rigid, and an exactly flexible mesh is not
always within reach.  Pairs of positions of a flexible mesh (catalogue)
interpolate exactly and certify flexible (5 of 5).

The result records how far the end meshes ended from the given pair
(``meta["end_distance"]``: largest vertex distance over the bbox diagonal,
for M_0 and M_{N-1}) and the runs (``meta["schedule"]``).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .sequence.driver import solve_sequence
from .sequence.options import SequenceOptions
from .sequence.result import FlexionResult
from .tolerances import ANCHOR_SCHEDULE, INTERPOLATION_LM_GOAL

__all__ = ["anchored_interpolation", "motion_handle"]


def _end_distance(P, A, B):
    diag = float(np.linalg.norm(A.max(0) - A.min(0)))
    return (float(np.linalg.norm(P[0] - A, axis=1).max() / diag),
            float(np.linalg.norm(P[-1] - B, axis=1).max() / diag))


def motion_handle(A, B, F):
    """The vertex pair sharing no face whose distance changes most (relative)
    from ``A`` to ``B`` (nV, 3): ``(i, j, d_A, d_B)``."""
    F = np.asarray(F)
    nV = A.shape[0]
    share = np.zeros((nV, nV), dtype=bool)
    for a in range(4):
        for b in range(4):
            share[F[:, a], F[:, b]] = True
    DA = np.linalg.norm(A[:, None] - A[None], axis=2)
    DB = np.linalg.norm(B[:, None] - B[None], axis=2)
    rel = np.abs(DB - DA) / np.where(DA > 0, DA, np.inf)
    rel[share | np.tri(nV, dtype=bool)] = -1.0
    i, j = np.unravel_index(np.argmax(rel), rel.shape)
    return int(i), int(j), float(DA[i, j]), float(DB[i, j])


def anchored_interpolation(A, B, F, grid_shape, n_positions: int, options: SequenceOptions,
                           schedule=ANCHOR_SCHEDULE, callback=None) -> FlexionResult:
    """Interpolation from ``A`` to ``B`` (nV, 3) through ``n_positions``
    meshes, every mesh free (module docstring).  ``options`` apply to every
    LM run; the polish (``options.polish``) runs after the last."""
    lam = np.linspace(0.0, 1.0, int(n_positions))[:, None, None]
    P = (1 - lam) * A[None] + lam * B[None]
    N = P.shape[0]
    i, j, dA, dB = motion_handle(A, B, F)
    handle = (i, j, dA + (dB - dA) * lam.ravel())
    anchors = ([0, N - 1], np.stack([A, B]))
    derivs, runs, total = None, [], 0
    for k, w in enumerate(schedule):
        last = k == len(schedule) - 1
        o = replace(options, anchor_weight=float(w), polish=options.polish if last else None)
        if last:
            o = replace(o, goal_margin=min(o.goal_margin, INTERPOLATION_LM_GOAL / o.tol))
        res = solve_sequence(P, F, grid_shape, o, derivatives=derivs, anchors=anchors,
                             handle=handle, callback=callback, method="interpolate")
        runs.append(f"anchor weight {w:.0e}: E_max {res.metrics.emax:.2e}, "
                    f"{res.meta['iterations']} LM iterations")
        total += int(res.meta["iterations"])
        P = res.positions
        if res.sequence is not None and res.sequence.velocities is not None:
            derivs = (res.sequence.velocities, res.sequence.accelerations)
    meta = dict(res.meta, schedule=tuple(runs), end_distance=_end_distance(res.positions, A, B),
                handle=(i, j), distances=handle[2], iterations=total)
    return replace(res, meta=meta)
