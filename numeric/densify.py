"""More positions of a flexion: insert between neighbours, or extend past the ends.

Theorem 3.2 needs N mutually isometric positions (N >= 6 .. 49 by the samples'
infinitesimal order and the faces, Props. A.3-A.5); a flexion computed with
fewer (Table 1 uses N = 4-6) is densified here, then re-solved to isometry by
the caller (a polish, numeric.polish).  The new positions are *starts*, not
solutions: only the polish makes them isometric.

Conventions
-----------
- The positions of a sequence are taken in the order of the configuration
  curve (the order numeric.flexion returns them: by handle distance, by the
  interpolation parameter, by time; the catalogue's by its parameter).
- Velocities, when given, are tangents of the curve at every position, each
  of any length and either sign (numeric.flexion normalises them by
  c_fl,norm (17), mean |v|^2 = 1): :func:`insert_between` orients and scales
  them along the chord between neighbours before using them.
- ``reference`` (the position that is the user's mesh, M_0) is never moved;
  its new index is in ``meta["reference"]`` of the result.  ``densify(...,
  align=True)`` first turns the other positions rigidly onto their neighbours
  (:func:`aligned`): insertion between positions left in arbitrary frames by a
  solver that frees every mesh would average rigid motions.

Methods
-------
``insert_between``: at the midpoint of the neighbours ``P0, P1``, the cubic
Hermite interpolant ``(P0 + P1)/2 + h/8 (v0 - v1)`` with the velocities
oriented along ``P1 - P0`` and ``h`` fitted to the chord
(``P1 - P0 ~ h (v0 + v1)/2``); without velocities the midpoint.  Its
velocity ``3/(2h) (P1 - P0) - (v0 + v1)/4`` and the mean of the
accelerations start the derivatives.

*In the frame of a fixed face* (:func:`fixed_face`): derivatives that vanish on
one face f_0 -- numeric.polish's, which meet c_fix (18) on ``fixed_face`` --
are tangents of the curve *seen from f_0*, while the positions themselves may
move f_0 (a held polish keeps each position in its solver's frame: 17a's
interpolation turns f_0 by about as much as the chord, so the plain formula
above mixes two frames and starts the midpoints at E_max 0.08-1.5).  There
``P1`` and its derivatives are first moved by the rigid motion that puts its
f_0 onto ``P0``'s (Kabsch on f_0's vertices: exact for congruent faces), the
interpolant is taken there -- the quintic Hermite piece when accelerations are
given (``(P0 + P1)/2 + 5h/32 (v0 - v1) + h^2/64 (a0 + a1)``, velocity
``15/(8h) (P1 - P0) - 7/16 (v0 + v1) + h/32 (a1 - a0)``, acceleration
``3/(2h) (v1 - v0) - (a0 + a1)/4``; ``h`` fitted to the chord by the
trapezoid rule with its end correction, ``P1 - P0 ~ h (v0 + v1)/2 - h^2/12
(a1 - a0)``, exact to O(h^5)), else the cubic one -- and the midpoint is put
halfway between the two frames (half the rotation about its centroid, half the
shift), its derivatives turned with it (still zero on f_0).  Measured on 17a's
N = 4 -> 7 midpoints: E_max 0.08 .. 1.5 (plain) -> 5e-7 (cubic in f_0's
frame) -> 1e-9 (quintic).  ``extend_ends``: one step past each
end along ``P + h v + h^2/2 a`` with ``h`` the neighbouring gap (3.5.1's
extrapolation formula).  Both are a few lines of numpy; no library does this
for a mesh sequence (scipy.interpolate.CubicHermiteSpline needs one common
parameter, which these sequences do not carry).
"""
from __future__ import annotations

import numpy as np

from .errors import MeshError
from .mesh import MeshSequence
from .rigid_motion import proper_rigid_motion

__all__ = ["insert_between", "extend_ends", "densify", "gap_sizes", "aligned", "fixed_face"]

#: A face on which every given velocity and acceleration is at most this (relative to the rms of that
#: derivative over the vertices) is the derivatives' fixed face f_0 (c_fix (18)); numeric.polish's
#: derivatives meet (18) to rounding (17a: 3e-16 relative), far under its goal POLISH_FLEX_GOAL 1e-11.
FIXED_FACE_RTOL = 1e-11
#: At most this many fixed-point steps of the chord fit of ``h`` with the end correction (the correction
#: is O(h^2) of the chord: each step gains about that factor; 17a: 3 steps), stopped when ``h`` moves by
#: at most CHORD_FIT_RTOL of itself.
CHORD_FIT_STEPS = 30
CHORD_FIT_RTOL = 1e-15


def gap_sizes(positions) -> np.ndarray:
    """(N - 1,) rms distance between neighbouring positions (N, nV, 3)."""
    P = np.asarray(positions, dtype=np.float64)
    return np.sqrt(np.mean(np.sum((P[1:] - P[:-1]) ** 2, axis=2), axis=1))


def _oriented(v, chord):
    """``v`` with the sign that points along ``chord``."""
    return -v if float(np.sum(v * chord)) < 0 else v


def _hermite_mid(P0, P1, v0, v1, a0, a1, face=None):
    """Midpoint position, velocity and acceleration of the Hermite piece (module docstring); ``face``:
    the vertices of the derivatives' fixed face (:func:`fixed_face`), or None (the plain formula)."""
    if v0 is not None and face is not None:
        out = _face_frame_mid(P0, P1, v0, v1, a0, a1, face)
        if out is not None:
            return out
    chord = P1 - P0
    if v0 is None:
        mid = 0.5 * (P0 + P1)
        return mid, None, None
    v0, v1 = _oriented(v0, chord), _oriented(v1, chord)
    vbar = 0.5 * (v0 + v1)
    vv = float(np.sum(vbar * vbar))
    h = float(np.sum(chord * vbar)) / vv if vv > 0 else 0.0
    if not h > 0:                      # tangents useless here: midpoint
        return 0.5 * (P0 + P1), 0.5 * (v0 + v1), None if a0 is None else 0.5 * (a0 + a1)
    mid = 0.5 * (P0 + P1) + h / 8.0 * (v0 - v1)
    vel = 1.5 / h * chord - 0.25 * (v0 + v1)
    acc = None if a0 is None else 0.5 * (a0 + a1)
    return mid, vel, acc


def fixed_face(faces, velocities, accelerations=None):
    """The first face on which every velocity (and acceleration, when given) of the sequence vanishes
    to FIXED_FACE_RTOL of that derivative's rms -- the face f_0 of c_fix (18) the derivatives were
    solved with (numeric.polish) -- or None."""
    if velocities is None:
        return None
    mats = [np.asarray(velocities, dtype=np.float64)]
    if accelerations is not None:
        mats.append(np.asarray(accelerations, dtype=np.float64))
    ok = None
    for D in mats:
        rms = np.sqrt(np.mean(np.sum(D * D, axis=2), axis=1))            # (N,)
        if not np.all(rms > 0):
            return None
        vmax = np.abs(D[:, np.asarray(faces)]).max(axis=(2, 3))           # (N, nF)
        good = np.all(vmax <= FIXED_FACE_RTOL * rms[:, None], axis=0)
        ok = good if ok is None else ok & good
    hits = np.flatnonzero(ok)
    return None if hits.size == 0 else int(hits[0])


def _half_rotation(Q):
    """``Q^(1/2)``, the rotation by half of the angle of the rotation ``Q`` (3, 3) about its axis: the
    orthogonal polar factor of ``I + Q = Q^(1/2) (Q^(1/2) + Q^(-1/2))`` (the second factor symmetric
    positive for angles below pi; at pi any rotation is half-way)."""
    U, _, Vt = np.linalg.svd(np.eye(3) + Q)
    H = U @ Vt
    return H if np.linalg.det(H) > 0 else U @ np.diag([1.0, 1.0, -1.0]) @ Vt


def _face_frame_mid(P0, P1, v0, v1, a0, a1, face):
    """The Hermite midpoint in the frame of the fixed face (module docstring), or None where the
    tangents do not point along the chord (the caller's plain formula then decides)."""
    R, t = proper_rigid_motion(P1[face], P0[face])          # P1's f_0 onto P0's
    Q1, w1 = P1 @ R.T + t, v1 @ R.T
    b1 = None if a1 is None else a1 @ R.T
    chord = Q1 - P0
    v0, w1 = _oriented(v0, chord), _oriented(w1, chord)
    m = 0.5 * (v0 + w1)
    mm = float(np.sum(m * m))
    if not mm > 0:
        return None
    quintic = a0 is not None and b1 is not None
    h = float(np.sum(chord * m)) / mm
    if quintic and h > 0:
        dd = (b1 - a0) / 12.0
        for _ in range(CHORD_FIT_STEPS):
            h_next = float(np.sum((chord + h * h * dd) * m)) / mm
            done = abs(h_next - h) <= CHORD_FIT_RTOL * abs(h_next)
            h = h_next
            if done or not h > 0:
                break
    if not h > 0:
        return None
    if quintic:
        mid = 0.5 * (P0 + Q1) + 5.0 * h / 32.0 * (v0 - w1) + h * h / 64.0 * (a0 + b1)
        vel = 15.0 / (8.0 * h) * chord - 7.0 / 16.0 * (v0 + w1) + h / 32.0 * (b1 - a0)
        acc = 1.5 / h * (w1 - v0) - 0.25 * (a0 + b1)
    else:
        mid = 0.5 * (P0 + Q1) + h / 8.0 * (v0 - w1)
        vel = 1.5 / h * chord - 0.25 * (v0 + w1)
        acc = None if a0 is None else 0.5 * (a0 + b1)
    # halfway between the frames: half of the motion Q1 -> P1 (x -> (x - t) R), about the midpoint's centroid
    H = _half_rotation(R.T)
    c = mid.mean(0)
    mid = (mid - c) @ H.T + c + 0.5 * (P1.mean(0) - Q1.mean(0))
    return mid, vel @ H.T, None if acc is None else acc @ H.T


def _rebuild(seq, P, D1, D2, reference, note):
    meta = dict(seq.meta, reference=int(reference), densified=note)
    return MeshSequence(P, seq.faces, seq.grid_shape, velocities=D1, accelerations=D2, meta=meta)


def _check(seq, reference):
    if not isinstance(seq, MeshSequence):
        raise MeshError(f"densify needs a MeshSequence, got {type(seq).__name__}")
    if not 0 <= reference < seq.n_positions:
        raise MeshError(f"reference position {reference} outside 0..{seq.n_positions - 1}")


def insert_between(seq: MeshSequence, gaps, reference: int = 0) -> MeshSequence:
    """Insert one position into each gap ``k`` (between positions ``k`` and
    ``k + 1``) listed in ``gaps``; see the module docstring.  Returns the new
    sequence (``meta["reference"]``: the index of the reference position)."""
    _check(seq, reference)
    if seq.n_positions < 2:
        raise MeshError("insert_between needs at least 2 positions")
    gaps = sorted({int(g) for g in gaps})
    if any(not 0 <= g < seq.n_positions - 1 for g in gaps):
        raise MeshError(f"gaps must lie in 0..{seq.n_positions - 2}, got {gaps}")
    P, V1, V2 = seq.positions, seq.velocities, seq.accelerations
    f0 = fixed_face(seq.faces, V1, V2)
    face = None if f0 is None else np.asarray(seq.faces[f0], dtype=np.intp)
    outP, out1, out2 = [], [], []
    ref_new = reference
    for k in range(seq.n_positions):
        outP.append(P[k])
        out1.append(None if V1 is None else V1[k])
        out2.append(None if V2 is None else V2[k])
        if k in gaps:
            m, v, a = _hermite_mid(P[k], P[k + 1], None if V1 is None else V1[k],
                                   None if V1 is None else V1[k + 1],
                                   None if V2 is None else V2[k], None if V2 is None else V2[k + 1], face)
            outP.append(m)
            out1.append(v if v is not None else (None if V1 is None else 0.5 * (V1[k] + V1[k + 1])))
            out2.append(a if a is not None else (None if V2 is None else 0.5 * (V2[k] + V2[k + 1])))
            if k < reference:
                ref_new += 1
    D1 = None if V1 is None else np.stack(out1)
    D2 = None if V2 is None or V1 is None else np.stack(out2)
    return _rebuild(seq, np.stack(outP), D1, D2, ref_new, f"inserted into gaps {gaps}")


def extend_ends(seq: MeshSequence, reference: int = 0, step: float = 1.0) -> MeshSequence:
    """One new position past each end: ``P + h v + h^2/2 a`` (3.5.1) with the
    velocity oriented away from the neighbour and ``h`` = ``step`` x the
    neighbouring gap measured along ``v``.  Needs velocities."""
    _check(seq, reference)
    if seq.n_positions < 2 or seq.velocities is None:
        raise MeshError("extend_ends needs at least 2 positions with velocities")
    P, V1 = seq.positions, seq.velocities
    V2 = seq.accelerations if seq.accelerations is not None else np.zeros_like(V1)
    new = []
    for end, nb in ((0, 1), (seq.n_positions - 1, seq.n_positions - 2)):
        away = P[end] - P[nb]
        v = _oriented(V1[end], away)
        vv = float(np.sum(v * v))
        h = step * float(np.sum(away * v)) / vv if vv > 0 else 0.0
        if not h > 0:
            raise MeshError("extend_ends: the velocity at an end does not point along the curve")
        # the acceleration's sign follows the velocity's (v -> -v is t -> -t: a keeps its sign)
        new.append((P[end] + h * v + 0.5 * h * h * V2[end], v, V2[end]))
    Pn = np.concatenate([new[0][0][None], P, new[1][0][None]])
    D1 = np.concatenate([new[0][1][None], V1, new[1][1][None]])
    D2 = None if seq.accelerations is None else np.concatenate([new[0][2][None], V2, new[1][2][None]])
    return _rebuild(seq, Pn, D1, D2, reference + 1, "extended at both ends")


def _without_rigid_part(X, w):
    """``w`` (nV, 3) minus its best fit by an infinitesimal rigid motion ``omega x (X - Xc) + c``
    (least squares over the vertices): the tangent of a curve whose positions are aligned onto their
    neighbours has (to first order) no rigid part."""
    Y = X - X.mean(0)
    c = w.mean(0)
    J = np.sum(Y * Y) * np.eye(3) - Y.T @ Y
    rhs = np.sum(np.cross(Y, w - c), axis=0)
    try:
        om = np.linalg.solve(J, rhs)
    except np.linalg.LinAlgError:
        return w
    return w - c - np.cross(om, Y)


def aligned(seq: MeshSequence, reference: int = 0) -> MeshSequence:
    """The positions moved by rigid motions so that each is best aligned onto its neighbour towards
    ``reference`` (which stays put), velocities and accelerations turned with them.  Solvers that free
    every mesh (numeric.refine, free-base flexions) leave the positions in arbitrary frames; a chord
    between two such neighbours is mostly a rigid motion, and its midpoint shrinks every face (measured:
    the LM refinements of table1 rows 18b / 16b, rms distance to M_0 0.25 / 0.33 of the bbox diagonal
    against a rigid deviation of 0.09 / 0.02; midpoints inserted unaligned had E_max 0.11 / 4.3e-3).
    Isometry errors and certificates are unchanged by it.  The turned velocities lose their
    infinitesimal rigid part (:func:`_without_rigid_part`; 16b's start: E_max 5.4e-3 -> 9.0e-4)."""
    _check(seq, reference)
    P = np.array(seq.positions, dtype=np.float64)
    D1 = None if seq.velocities is None else np.array(seq.velocities, dtype=np.float64)
    D2 = None if seq.accelerations is None else np.array(seq.accelerations, dtype=np.float64)
    order = list(range(reference + 1, seq.n_positions)) + list(range(reference - 1, -1, -1))
    for k in order:
        nb = k - 1 if k > reference else k + 1
        R, t = proper_rigid_motion(P[k], P[nb])
        P[k] = P[k] @ R.T + t
        if D1 is not None:
            D1[k] = _without_rigid_part(P[k], D1[k] @ R.T)
        if D2 is not None:
            D2[k] = D2[k] @ R.T
    return _rebuild(seq, P, D1, D2, reference, "aligned")


def densify(seq: MeshSequence, n_target: int, reference: int = 0,
            mode: str = "insert", align: bool = False) -> MeshSequence:
    """At least ``n_target`` positions: ``mode="insert"`` splits the largest
    gaps (:func:`gap_sizes`) until there are ``n_target``; ``"extend"`` adds
    positions past both ends (:func:`extend_ends`) until there are at least
    ``n_target``.  The result's ``meta["reference"]`` is the reference's index.  ``align``: first
    turn the positions onto their neighbours (:func:`aligned`), for sequences whose solver left every
    mesh in its own frame (free shape); a sequence in one frame keeps its own tangents (aligning turns
    each position by its own rotation, and the turned velocities are only approximately tangent:
    measured on catalogue T-nets, the Hermite start's E_max grew to 7.6e-3 from ~1e-3)."""
    _check(seq, reference)
    if int(n_target) <= seq.n_positions:
        return _rebuild(seq, seq.positions, seq.velocities, seq.accelerations, reference, "unchanged")
    if mode == "extend":
        out = seq
        while out.n_positions < n_target:
            out = extend_ends(out, reference)
            reference = out.meta["reference"]
        return out
    if mode != "insert":
        raise MeshError(f"densify mode must be 'insert' or 'extend', got {mode!r}")
    out = aligned(seq, reference) if align else seq
    while out.n_positions < n_target:
        g = gap_sizes(out.positions)
        want = min(int(n_target) - out.n_positions, g.size)
        pick = np.argsort(-g, kind="stable")[:want]
        out = insert_between(out, pick, reference)
        reference = out.meta["reference"]
    return out
