"""Shared fixtures: a Miura-ori 3x3 from numeric.catalog and a random skew 3x3 mesh.

BLAS threads: one (set before numpy is imported).  The solver's dense LAPACK
calls on small blocks (numeric.sparse.linsolve "blockarrow") are many times slower
with two OpenBLAS threads on this 2-core machine when another process holds
a core (measured: tests/test_refine.py 50 s with two threads, 1.8 s with one).
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from numeric.catalog import miura_ori  # noqa: E402
from numeric.mesh import MeshSequence, QuadMesh, grid_faces  # noqa: E402


def miura_positions(psis, rows=4, cols=4, a=1.0, b=1.2, gamma=1.0):
    """Miura-ori positions (len(psis), rows*cols, 3) on a vertex grid rows x cols
    at the fold parameters ``psis`` (numeric.catalog.miura_ori, closed form: the
    positions are isometric with rigid faces)."""
    return np.concatenate([miura_ori(rows - 1, cols - 1, a=a, b=b, gamma=gamma, t_range=(p, p),
                                     n_positions=1, velocities=False).positions
                           for p in np.atleast_1d(psis)])


@pytest.fixture
def miura():
    """A Miura-ori 3x3 (16 vertices) as a QuadMesh."""
    return QuadMesh(miura_positions(0.5)[0], grid_faces(4, 4), (4, 4))


@pytest.fixture
def miura_sequence():
    """Five closed-form positions of the Miura-ori 3x3."""
    return MeshSequence(miura_positions(np.linspace(0.4, 0.6, 5)), grid_faces(4, 4), (4, 4))


def random_skew_3x3(seed=0, jitter=0.25, height=0.3):
    """A random 3x3-face (16-vertex) mesh with skew faces near the unit grid."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    V = np.stack([j + jitter * rng.uniform(-1, 1, (4, 4)), i + jitter * rng.uniform(-1, 1, (4, 4)),
                  height * rng.normal(size=(4, 4))], -1).reshape(-1, 3)
    return QuadMesh(V, grid_faces(4, 4), (4, 4))


@pytest.fixture
def skew_mesh():
    return random_skew_3x3(0)
