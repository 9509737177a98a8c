"""Cross-check numeric.infinitesimal against PyRigi (optional test dependency).

The body-hinge structure of a mesh as a PyRigi bar-joint framework (every
vertex pair within a face a bar, ``numeric.export.pyrigi``): PyRigi's count of
non-trivial infinitesimal flexes must equal ``numeric.infinitesimal``'s for
the plain matrix (13) (``rigid_faces=False``), and with a rigidifying apex per
face it must equal the rigid-face count ((13) plus the volume rows (11)).
On every catalogue class, random rigid meshes at three scales and the flat
grid (whose count r + c - 4 is known in closed form).
"""
from __future__ import annotations

import numpy as np
import pytest

from numeric import catalog, grid_faces
from numeric.infinitesimal import infinitesimal_flexibility

pytest.importorskip("pyrigi", reason="PyRigi is an optional test dependency (pip install pyrigi)")
from numeric.export.pyrigi import body_hinge_bars, body_hinge_framework  # noqa: E402
from slow_marks import SLOW_CATALOGUE, slow_if  # noqa: E402


def _pyrigi_count(V, F, apex):
    return len(body_hinge_framework(V, F, apex=apex).inf_flexes(include_trivial=False, numerical=True))


def _both(V, F):
    ours = (infinitesimal_flexibility(V, F, rigid_faces=False).n_nontrivial,
            infinitesimal_flexibility(V, F, rigid_faces=True).n_nontrivial)
    theirs = (_pyrigi_count(V, F, False), _pyrigi_count(V, F, True))
    return ours, theirs


def test_bars_are_the_six_pairs_of_every_face():
    F = grid_faces(3, 3)
    B = body_hinge_bars(F)
    # 2 x 2 faces: 4 x 6 vertex pairs, the 4 inner edges shared by two faces counted once
    assert B.shape == (4 * 6 - 4, 2) and np.all(B[:, 0] < B[:, 1])


@pytest.mark.parametrize("name", slow_if(catalog.names(), SLOW_CATALOGUE))
def test_catalogue_class_counts_agree(name):
    s = catalog.get(name, n_positions=3)
    V, F = s.positions[1], s.faces
    ours, theirs = _both(V, F)
    assert ours == theirs
    if s.meta.get("flexible", True):
        assert ours[1] >= 1          # a flexible class is infinitesimally flexible with rigid faces
    else:
        assert ours[1] == 0          # the rigid controls are infinitesimally rigid


@pytest.mark.parametrize("rows,cols,seed", [(4, 4, 0), (4, 5, 1), (5, 5, 2)])
@pytest.mark.parametrize("scale", [pytest.param(1e-3, marks=pytest.mark.slow), 1.0,
                                   pytest.param(1e3, marks=pytest.mark.slow)])
def test_random_rigid_meshes_agree(rows, cols, seed, scale):
    x, y = np.meshgrid(np.arange(cols), np.arange(rows))
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1).astype(float)
    V = scale * (V + np.random.default_rng(seed).normal(scale=0.2, size=V.shape))
    ours, theirs = _both(V, grid_faces(rows, cols))
    assert ours == theirs == (0, 0)


@pytest.mark.parametrize("rows,cols", [(4, 4), (4, 5)])
def test_flat_grid_counts_agree_with_closed_form(rows, cols):
    # flat grid with rigid faces: out-of-plane velocities w_ij = a_i + b_j (rows + cols - 1), minus 3 trivial
    x, y = np.meshgrid(np.arange(cols), np.arange(rows))
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1).astype(float)
    ours, theirs = _both(V, grid_faces(rows, cols))
    assert ours == theirs
    assert ours[1] == rows + cols - 4
