"""Generic rigid controls for the certifier.

``rigid_planar``, ``rigid_skew``
    Generic rigid controls (not flexible): a random Q-net (planar faces,
    each vertex projected onto the plane of the other three vertices of its
    face) and a random skew grid.  ``mode="noisy"`` (default): N positions,
    each built from independently perturbed data (NOT isometric, E_max of
    order ``noise``); ``"rigid_motions"``: N copies of one mesh under random
    rigid motions (exactly isometric, but a trivial flexion: fold angles
    constant); ``"single"``: one position.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence, grid_faces
from .common import _int, _qnet, _wavy_grid


def _random_rotations(rng, N):
    A = rng.standard_normal((N, 3, 3))
    Qm, Rm = np.linalg.qr(A)
    Qm = Qm * np.sign(np.diagonal(Rm, axis1=1, axis2=2))[:, None, :]
    Qm[np.linalg.det(Qm) < 0, :, 0] *= -1
    return Qm


def _rigid_control(name, planar, rows, cols, seed, mode, n_positions, noise):
    rows, cols = _int(rows, "rows", 1), _int(cols, "cols", 1)
    N = _int(n_positions, "n_positions", 1)
    noise = float(noise)
    if not np.isfinite(noise) or noise < 0:
        raise MeshError(f"noise must be a finite number >= 0, got {noise}")
    modes = ("noisy", "rigid_motions", "single")
    if mode not in modes:
        raise MeshError(f"mode must be one of {modes}, got {mode!r}")
    rng = np.random.default_rng(seed)
    T = _wavy_grid(rng, rows + 1, cols + 1, 0.2 if planar else 0.3)

    def build(targets):
        return (_qnet(targets) if planar else targets).reshape(-1, 3)

    if mode == "single":
        P = build(T)[None]
    elif mode == "noisy":
        P = np.stack([build(T + (noise * rng.uniform(-1, 1, T.shape) if k else 0.0)) for k in range(N)])
    else:
        V = build(T)
        c = V.mean(axis=0)
        Qm = _random_rotations(rng, N)
        Qm[0] = np.eye(3)
        shift = rng.uniform(-1, 1, (N, 3))
        shift[0] = 0.0
        P = np.einsum("nij,kj->nki", Qm, V - c) + c + shift[:, None, :]
        P[0] = V
    meta = dict(name=name, flexible=False, planar=planar, mode=mode, noise=noise, seed=seed,
                parameter=None, parameter_values=np.arange(P.shape[0], dtype=float), domain=None)
    return MeshSequence(P, grid_faces(rows + 1, cols + 1), (rows + 1, cols + 1), meta=meta)


def rigid_planar(rows: int = 3, cols: int = 3, *, seed: int = 0, mode: str = "noisy",
                 n_positions: int = 20, noise: float = 0.02) -> MeshSequence:
    """Generic rigid control with planar faces: a random Q-net (``rows x cols`` faces).

    Position 0 is the Q-net of random targets on a wavy sheet; the other
    positions depend on ``mode`` (module docstring): ``"noisy"`` rebuilds the
    Q-net from targets moved by up to ``noise`` (each position planar, not
    isometric), ``"rigid_motions"`` moves position 0 rigidly, ``"single"``
    returns one position.  Generic, hence rigid: no non-trivial flexion and
    (for 3 x 3 faces and more) no non-trivial infinitesimal flexion.
    """
    return _rigid_control("rigid_planar", True, rows, cols, seed, mode, n_positions, noise)


def rigid_skew(rows: int = 3, cols: int = 3, *, seed: int = 0, mode: str = "noisy",
               n_positions: int = 20, noise: float = 0.02) -> MeshSequence:
    """Generic rigid control with skew faces: a randomly jittered wavy grid.

    Modes as :func:`rigid_planar` (``"noisy"``: position k = position 0's
    targets moved by up to ``noise``; not isometric).
    """
    return _rigid_control("rigid_skew", False, rows, cols, seed, mode, n_positions, noise)
