"""Animated GIF of a flexion (matplotlib.animation with the Pillow writer).

One frame per position, the faces shaded by their normal against a fixed
light (the same look as ``qmm demo``'s picture), axes fixed over the whole
sequence so the motion is what changes.  matplotlib and Pillow are already
dependencies (matplotlib needs Pillow), so the GIF costs no new package.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import MeshSequence
from ._files import atomic_write_with, check_out_folder

__all__ = ["write_gif", "DEFAULT_GIF_FPS"]

DEFAULT_GIF_FPS = 8
_LIGHT = np.array([0.3, -0.4, 0.87]) / np.linalg.norm([0.3, -0.4, 0.87])


def _shade(Q):
    n = np.cross(Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 1])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return 0.35 + 0.55 * np.abs(n @ _LIGHT)


def write_gif(path, seq: MeshSequence, fps: float = DEFAULT_GIF_FPS, size=(4.8, 4.0), dpi: int = 80,
              title: str = "") -> Path:
    """Write the positions of ``seq`` as an animated GIF (atomic); returns the path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    path = check_out_folder(path)
    if path.suffix.lower() != ".gif":
        raise MeshError(f"{path}: an animated GIF file ends in .gif")
    if not (fps > 0):
        raise MeshError(f"fps must be positive, got {fps}")
    P, F = np.asarray(seq.positions), np.asarray(seq.faces)
    lo, hi = P.reshape(-1, 3).min(0), P.reshape(-1, 3).max(0)
    mid, half = (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-9 * max(1.0, float(np.abs(hi - lo).max())))
    fig = plt.figure(figsize=size)
    ax = fig.add_subplot(projection="3d")
    cmap = plt.get_cmap("viridis")

    def draw(k):
        ax.cla()
        Q = P[k][F]
        ax.add_collection3d(Poly3DCollection(Q, facecolors=cmap(_shade(Q)), edgecolors="k", linewidths=0.6))
        for a in range(3):
            getattr(ax, "set_" + "xyz"[a] + "lim")(mid[a] - half[a], mid[a] + half[a])
        ax.set_box_aspect(tuple(half))
        ax.view_init(elev=28, azim=-60)
        ax.set_axis_off()
        ax.set_title(f"{title + ': ' if title else ''}position {k} of {P.shape[0]}", fontsize=10)
        return []

    anim = FuncAnimation(fig, draw, frames=P.shape[0], blit=False)
    try:
        atomic_write_with(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi))
    finally:
        plt.close(fig)
    return path
