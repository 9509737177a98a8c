"""numeric.viewer: the plotly figures behind the HTML report and MeshSequence._repr_html_."""
from __future__ import annotations

import numpy as np
import pytest

from numeric import catalog
from numeric.mesh import edge_list
from numeric.viewer import mesh_figure, outline_order, sequence_figure


@pytest.mark.parametrize("name,kw", [("miura_ori", dict(rows=5, cols=7)), ("vertex_star", dict(n=6)),
                                     ("strip_2xn", dict(n=5))])
def test_outline_draws_every_edge_once(name, kw):
    F = catalog.get(name, n_positions=1, **kw).faces
    order = outline_order(F)
    segs = [tuple(sorted((a, b))) for a, b in zip(order[:-1], order[1:]) if a >= 0 and b >= 0]
    assert len(segs) == len(set(segs))
    assert set(segs) == set(map(tuple, edge_list(F)[0].tolist()))
    assert len(order) < 1.6 * len(segs)          # polylines, not one segment per edge (3 points each)


def test_sequence_figure_has_a_frame_and_slider_step_per_position():
    s = catalog.get("voss_net", rows=3, cols=4, n_positions=9)
    fig = sequence_figure(s.positions, s.faces, labels=range(0, 18, 2))
    assert len(fig.frames) == 9 and len(fig.layout.sliders[0].steps) == 9
    assert fig.layout.sliders[0].steps[4].label == "8"
    np.testing.assert_allclose(np.asarray(fig.frames[5].data[0].x), s.positions[5][:, 0], rtol=1e-6)
    assert [b.label for b in fig.layout.updatemenus[0].buttons] == ["play", "pause"]
    lo = s.positions[..., 0].min()
    assert fig.layout.scene.xaxis.range[0] <= lo                    # axes fixed over the whole sequence


def test_mesh_figure_colours_only_faces_with_values():
    s = catalog.get("miura_ori", rows=3, cols=3, n_positions=1)
    vals = np.full(s.n_faces, np.nan)
    vals[4] = -9.0
    fig = mesh_figure(s.positions[0], s.faces, vals)
    coloured = [t for t in fig.data if t.type == "mesh3d" and t.intensity is not None]
    assert len(coloured) == 1 and len(coloured[0].i) == 2        # one quad = two triangles
