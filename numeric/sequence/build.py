"""Stage 3 of the sequence solver: problem building.

One least-squares problem for a whole sequence ``M_0, ..., M_n``: the
energies (21) as weighted residual blocks (numeric.energies over
numeric.residuals), ``sum_k E_iso(M_0, M_k) (+ handle) (+ E_geom) + sum_k
E_flex,k(M_k)``, with its block-arrow partition into positions
(numeric.problem.position_partition: ``E_iso(M_0, M_k)`` couples only M_0 with
M_k); the LM goal (:func:`sequence_goal`) and the admissible set
(numeric.admissible) of the staged solve.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..admissible import non_degenerate
from ..energies import e_flex, e_geom, e_handle, e_iso
from ..face_geometry import face_normals
from ..metrics import face_pair_list
from ..problem import Problem, VariableLayout, position_partition
from ..residuals import CAnchor
from ..tolerances import FLEX_GOAL

__all__ = ["build_problem", "build_blocks", "max_abs_constraints", "face_normals", "sequence_goal",
           "admissible_test"]


def build_problem(Ps, F, *, reference, fixed, order, fixed_face, weights, handle_s, D1, D2,
                  fix_positions=False, normals=None, anchors=None):
    """Layout and problem of one sequence (scaled units): :func:`build_blocks` and their Problem."""
    lay, blocks, groups = build_blocks(Ps, F, reference=reference, fixed=fixed, order=order, fixed_face=fixed_face,
                                       weights=weights, handle_s=handle_s, D1=D1, D2=D2, fix_positions=fix_positions,
                                       normals=normals, anchors=anchors)
    return lay, Problem(lay, blocks, partition=position_partition(groups, reference))


def build_blocks(Ps, F, *, reference, fixed, order, fixed_face, weights, handle_s, D1, D2,
                 fix_positions=False, normals=None, anchors=None):
    """Layout, residual blocks and variable groups (for the partition) of one sequence (scaled units).

    ``Ps`` (N, nV, 3) positions, ``fixed`` positions held, ``D1``/``D2``
    derivatives (order >= 1 / 2), ``fix_positions`` holds every position (the
    derivatives stage), ``normals`` (N, nF, 3): face-normal variables of every
    mesh, adding ``E_geom``'s c_planar and c_norm (20); ``anchors`` ``(indices,
    targets (k, nV, 3), weight)``: positions ``indices`` pulled to ``targets``
    (numeric.residuals.CAnchor, the interpolation's end meshes)."""
    N, nV = Ps.shape[0], Ps.shape[1]
    lay = VariableLayout()
    X = lay.add("X", Ps.reshape(-1, 3)).reshape(N, nV, 3)
    if fix_positions:
        lay.fix("X")
    else:
        for k in fixed:
            lay.fix("X", rows=np.arange(k * nV, (k + 1) * nV))
    blocks = []
    if not fix_positions:
        others = np.array([k for k in range(N) if k != reference], dtype=np.int64)
        blocks += e_iso(F, X[others], np.repeat(X[reference:reference + 1], others.size, axis=0),
                        weights)
        if handle_s is not None:
            blocks += e_handle(handle_s[0], handle_s[1], X, handle_s[2], weights)
        if anchors is not None and anchors[2] > 0:
            blocks.append(CAnchor(X[np.asarray(anchors[0])], anchors[1], anchors[2]))
    groups = [X]
    if normals is not None and not fix_positions:
        Nn = lay.add("N", np.asarray(normals, dtype=np.float64).reshape(-1, 3)).reshape(N, -1, 3)
        blocks += e_geom(F, X, weights, N=Nn)
        groups.append(Nn)
    if order >= 1:
        I1 = lay.add("D1", D1.reshape(-1, 3)).reshape(N, nV, 3)
        I2 = lay.add("D2", D2.reshape(-1, 3)).reshape(N, nV, 3) if order == 2 else None
        blocks += e_flex(F, X, I1, I2, order, fixed_face, weights)
        groups += [I1] + ([I2] if order == 2 else [])
    return lay, blocks, groups


def max_abs_constraints(lay, blocks, names=None) -> dict:
    """``Problem(lay, blocks).max_abs_constraint(x0)`` without building the Problem (its column map
    and Jacobian pattern): every block of non-zero weight evaluated at ``lay.initial()`` -- the vector
    ``Problem.full(x0)`` holds, the same values -- in block order, the largest unweighted ``|c|`` by
    block name: the same numbers (tests/test_hflex10.py).  ``names``: only the blocks of those names
    (the others' entries left out, not evaluated)."""
    z = lay.initial()
    out = {}
    for b in blocks:
        if b.weight == 0.0 or (names is not None and b.name not in names):     # Problem's filter
            continue
        c = b.residuals(z)
        m = float(np.abs(c).max()) if c.size else 0.0
        out[b.name] = max(out.get(b.name, 0.0), m)
    return out


def sequence_goal(lay, prob, F, shape, reference: int, emax_goal: float, with_flex: bool,
                  flex_goal: float = FLEX_GOAL, handle_s=None):
    """The LM goal of a sequence problem: ``x -> True`` when E_max (Table 1) of
    the positions ``X`` (``shape = (N, nV)``) against position ``reference``
    is at most ``emax_goal``, the handle distances (3.5.2, scaled
    ``handle_s``) are met to the same relative error, and, with
    ``with_flex``, every ``|c_fl,m|`` (15) is at most ``flex_goal``."""
    pairs = face_pair_list(F)
    Xi = lay.index("X")
    N, nV = shape

    def goal(x):
        X = prob.full(x)[Xi].reshape(N, nV, 3)
        L = np.linalg.norm(X[:, pairs[:, 0]] - X[:, pairs[:, 1]], axis=2)
        emax = float(np.max(np.abs(L - L[reference]) / L[reference]))
        if emax > emax_goal:
            return False
        if handle_s is not None:
            d = np.linalg.norm(X[:, handle_s[0]] - X[:, handle_s[1]], axis=1)
            if np.max(np.abs(d - handle_s[2]) / handle_s[2]) > emax_goal:
                return False
        if not with_flex:
            return True
        mc = prob.max_abs_constraint(x)
        return all(v <= flex_goal for k, v in mc.items() if k.startswith("c_fl,") and k != "c_fl,norm")
    return goal


def admissible_test(F, start, fraction: float):
    """``(lay, prob) -> (x -> bool)``: the start's admissible set
    (numeric.admissible.non_degenerate: no face pair shorter, no corner
    flatter than ``fraction`` of its start value) on the positions of ``x``;
    None when ``fraction`` is 0."""
    if not fraction:
        return lambda lay, prob: None
    inside = non_degenerate(F, start, fraction)
    N, nV = start.shape[0], start.shape[1]

    def make(lay, prob) -> Optional[callable]:
        Xi = lay.index("X")
        return lambda x: inside(prob.full(x)[Xi].reshape(N, nV, 3))
    return make
