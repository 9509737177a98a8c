"""Interactive 3D views of a mesh sequence with plotly (for HTML reports and Jupyter).

- :func:`sequence_figure` -- the flexion: the quads of every position as
  plotly frames, a slider over the positions and a play / pause button, axes
  fixed over the whole sequence so the motion is what changes.
- :func:`mesh_figure` -- one position with a value per face as colour (the
  HTML report colours each 3x3 submesh's central face by its certified defect).
- :func:`figure_html` -- a figure as an HTML fragment with plotly.js embedded
  (offline; no CDN).

Why plotly: its Python wheel ships plotly.js (so a report works offline with
the JS embedded, about 4.7 MB once per page), and plotly.js has WebGL 3D
meshes, animation frames, sliders and buttons built in, driven from Python
data.  Measured alternatives: three.js would need the viewer's JS written and
vendored by hand; k3d and pythreejs are Jupyter widgets whose static HTML
export needs their JS from a CDN or a running kernel; matplotlib gives static
pictures only (used for the GIF export).

Coordinates go into the page as float32 (a picture needs no more; the data
files keep float64).  Quads are drawn as two triangles ``(a, b, c), (a, c, d)`` with their outline
drawn as lines, so skew faces show their four true edges.
"""
from __future__ import annotations

import numpy as np

__all__ = ["sequence_figure", "mesh_figure", "figure_html", "outline_order"]

FACE_COLOUR = "#8fb8de"
DISPLAY_DTYPE = np.float32   # coordinates in the page: display only (7 digits), half the size of float64
EDGE_COLOUR = "#1f2d3d"


def _triangles(F):
    F = np.asarray(F)
    T = np.concatenate([F[:, [0, 1, 2]], F[:, [0, 2, 3]]])
    return T[:, 0], T[:, 1], T[:, 2]


def outline_order(F) -> np.ndarray:
    """Vertex indices that draw every edge of the quads once as few polylines as
    possible (greedy walks, started at odd-degree vertices first), ``-1`` where a
    polyline ends: about nE + (number of walks) points instead of 3 nE."""
    F = np.asarray(F)
    E = np.unique(np.sort(np.stack([F, np.roll(F, -1, axis=1)], axis=2).reshape(-1, 2), axis=1), axis=0)
    adj = {}
    for k, (a, b) in enumerate(E.tolist()):
        adj.setdefault(a, []).append((b, k))
        adj.setdefault(b, []).append((a, k))
    used = np.zeros(E.shape[0], dtype=bool)
    odd = [v for v, nb in adj.items() if len(nb) % 2]
    starts = odd + list(adj)
    out = []
    for v0 in starts:
        while any(not used[k] for _, k in adj[v0]):
            v, path = v0, [v0]
            while True:
                nxt = next(((w, k) for w, k in adj[v] if not used[k]), None)
                if nxt is None:
                    break
                used[nxt[1]] = True
                v = nxt[0]
                path.append(v)
            out += path + [-1]
    return np.asarray(out[:-1] if out else [], dtype=np.int64)


def _outline(V, order):
    """x, y, z of the polylines of :func:`outline_order` (NaN breaks them: plotly.js gaps)."""
    P = np.asarray(V, dtype=DISPLAY_DTYPE)[np.maximum(order, 0)]
    P[order < 0] = np.nan
    return P[:, 0], P[:, 1], P[:, 2]


def _scene(P):
    lo, hi = P.reshape(-1, 3).min(0), P.reshape(-1, 3).max(0)
    span = np.maximum(hi - lo, 1e-9 * max(1.0, float((hi - lo).max())))
    pad = 0.04 * span.max()
    ratio = (span + 2 * pad) / (span + 2 * pad).max()
    axes = {f"{a}axis": dict(range=[float(lo[i] - pad), float(hi[i] + pad)], autorange=False, title=a)
            for i, a in enumerate("xyz")}
    return dict(aspectmode="manual", aspectratio=dict(x=ratio[0], y=ratio[1], z=ratio[2]),
                camera=dict(eye=dict(x=1.2, y=-1.2, z=0.9)), **axes)


def _mesh_traces(V, F, face_values=None, colour_options=None, order=None):
    import plotly.graph_objects as go
    V = np.asarray(V, dtype=DISPLAY_DTYPE)
    i, j, k = _triangles(F)
    kw = dict(x=V[:, 0], y=V[:, 1], z=V[:, 2], i=i, j=j, k=k, flatshading=True, hoverinfo="skip",
              lighting=dict(ambient=0.72, diffuse=0.5, specular=0.1), lightposition=dict(x=5e4, y=-5e4, z=1e5), name="faces")
    if face_values is None:
        mesh = go.Mesh3d(color=FACE_COLOUR, **kw)
    else:
        vals = np.asarray(face_values, dtype=float)
        mesh = go.Mesh3d(intensity=np.concatenate([vals, vals]), intensitymode="cell", **kw,
                         **(colour_options or {}))
    x, y, z = _outline(V, outline_order(F) if order is None else order)
    lines = go.Scatter3d(x=x, y=y, z=z, mode="lines", line=dict(color=EDGE_COLOUR, width=3),
                         hoverinfo="skip", name="edges", showlegend=False)
    return [mesh, lines]


def _frame_traces(V, order):
    """What changes from frame to frame: the coordinates (connectivity and style stay with the traces)."""
    import plotly.graph_objects as go
    V = np.asarray(V, dtype=DISPLAY_DTYPE)
    x, y, z = _outline(V, order)
    return [go.Mesh3d(x=V[:, 0], y=V[:, 1], z=V[:, 2]), go.Scatter3d(x=x, y=y, z=z)]


def sequence_figure(positions, faces, *, title: str = "", labels=None, height: int = 560):
    """A plotly figure animating ``positions`` (N, nV, 3) of the quads ``faces`` (nF, 4).

    The slider (one step per position, labelled by ``labels`` or the index)
    and the play / pause buttons drive plotly frames named ``"0"`` ... ``"N-1"``.
    """
    import plotly.graph_objects as go
    P = np.asarray(positions, dtype=np.float64)
    if P.ndim == 2:
        P = P[None]
    F = np.asarray(faces)
    N = P.shape[0]
    labels = [str(k) for k in range(N)] if labels is None else [str(s) for s in labels]
    order = outline_order(F)
    fig = go.Figure(data=_mesh_traces(P[0], F, order=order))
    fig.frames = [go.Frame(name=str(k), data=_frame_traces(P[k], order), traces=[0, 1]) for k in range(N)]
    step_args = dict(mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))
    steps = [dict(method="animate", label=labels[k], args=[[str(k)], step_args]) for k in range(N)]
    fig.update_layout(
        title=dict(text=title), height=height, margin=dict(l=0, r=0, t=40 if title else 10, b=0),
        scene=_scene(P), uirevision="keep", showlegend=False,
        sliders=[dict(active=0, steps=steps, x=0.08, len=0.9, y=0.02,
                      currentvalue=dict(prefix="position ", visible=True))],
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=0.02, xanchor="left", yanchor="top",
                          showactive=False, pad=dict(t=40, r=8),
                          buttons=[dict(label="play", method="animate",
                                        args=[None, dict(mode="immediate", fromcurrent=True, transition=dict(duration=0),
                                                         frame=dict(duration=120, redraw=True))]),
                                   dict(label="pause", method="animate",
                                        args=[[None], dict(mode="immediate", frame=dict(duration=0, redraw=False))])])])
    return fig


def mesh_figure(V, F, face_values=None, *, title: str = "", colour_options=None, height: int = 460):
    """One position with ``face_values`` (nF,) as face colours (NaN: no value).

    ``colour_options`` go to ``plotly.graph_objects.Mesh3d`` (``colorscale``,
    ``cmin``, ``cmax``, ``cmid``, ``colorbar``, ...).  Faces with NaN are drawn
    in the plain face colour underneath.
    """
    import plotly.graph_objects as go
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F)
    traces = []
    if face_values is None:
        traces = _mesh_traces(V, F)
    else:
        vals = np.asarray(face_values, dtype=float)
        has = np.isfinite(vals)
        if (~has).any():
            traces.append(_mesh_traces(V, F[~has])[0])
        if has.any():
            traces.append(_mesh_traces(V, F[has], vals[has], colour_options)[0])
        traces.append(_mesh_traces(V, F)[1])
    fig = go.Figure(data=traces)
    fig.update_layout(title=dict(text=title), height=height, margin=dict(l=0, r=0, t=40 if title else 10, b=0),
                      scene=_scene(V[None]), showlegend=False)
    return fig


def figure_html(fig, include_plotlyjs: bool = True, div_id=None) -> str:
    """``fig`` as an HTML ``<div>`` fragment; plotly.js embedded when
    ``include_plotlyjs`` (pass False for the second figure of a page)."""
    return fig.to_html(full_html=False, include_plotlyjs=bool(include_plotlyjs), div_id=div_id,
                       auto_play=False, config=dict(displaylogo=False, responsive=True))
