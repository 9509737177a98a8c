"""The HTML report: one self-contained file (works offline, no CDN).

:func:`write_html_report` joins a sequence of positions (``numeric``) and its
certificate (``algebra``), which is why it lives in ``qmm``.  The page holds

- the verdict and its reasons (``algebra.report_html``);
- an interactive 3D view of the flexion with a slider and a play button over
  the positions (``numeric.viewer.sequence_figure``);
- the mesh coloured by each 3x3 submesh's certified defect (on its central
  face), on a colour scale centred at the tolerance;
- the fold angles psi_1..psi_4 of the central edges over the sequence
  (``algebra.fold_angles.submesh_fold_angles``, section 3.4);
- the Theorem 3.2 table and the submesh table (and the collision check when
  the certificate has one);
- for sequences from the solver, the Levenberg-Marquardt cost history.

plotly.js is embedded once in the page's head (``plotly.offline.get_plotlyjs``,
from the plotly wheel; about 4.7 MB): see ``numeric.viewer`` for why plotly.
"""
from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Optional

import numpy as np

__all__ = ["write_html_report", "write_pipeline_report", "build_html_report", "MAX_FOLD_SUBMESHES"]

_DASHES = ("solid", "dash", "dot", "dashdot")
MAX_FOLD_EDGES = 16          # interior edges plotted when the mesh has no 3x3 submesh
MAX_VIEWER_VERTICES = 400_000  # vertex positions (N x nV) in the viewer (~60 bytes each in the page); beyond, a stride
MAX_FOLD_SUBMESHES = 8       # submeshes whose central fold angles are plotted (largest defects first)
DEFECT_FLOOR = 1e-18         # defects below this are drawn at this value on the log scale
DEFECT_DECADES = 3.0         # the colour scale spans at least tol / 10^3 .. tol * 10^3


def _e(x) -> str:
    return html.escape(str(x))


def _viewer_positions(N: int, nV: int) -> list:
    """Indices of the positions in the 3D viewer: all of them up to
    ``MAX_VIEWER_VERTICES`` vertex positions in total, else every k-th and the last."""
    stride = max(1, math.ceil(N * nV / MAX_VIEWER_VERTICES))
    idx = list(range(0, N, stride))
    return idx if idx[-1] == N - 1 else idx + [N - 1]


def _section(title: str, body: str, note: str = "") -> str:
    note = f'<p class="note">{note}</p>' if note else ""
    return f"<section><h2>{_e(title)}</h2>{note}{body}</section>"


def _defect_section(P, F, cert):
    from numeric.viewer import figure_html, mesh_figure
    subs = [s for s in cert.submeshes if s.central_face is not None]
    if cert.mode != "float" or not subs:
        return _section("Certified defect per 3x3 submesh", "<p>no float defects to show (exact input or no 3x3 "
                                                          "submesh)</p>")
    tol = float(cert.tol)
    anchor = int((cert.theorem_3_2 or {}).get("anchor_position") or 0)
    anchor = anchor if 0 <= anchor < P.shape[0] else 0
    vals = np.full(F.shape[0], np.nan)
    top = math.log10(tol) + DEFECT_DECADES
    for s in subs:
        d = s.defect
        vals[s.central_face] = top + 1 if not np.isfinite(d) else math.log10(max(d, DEFECT_FLOOR))
    lo = min(np.nanmin(vals), math.log10(tol) - DEFECT_DECADES)
    hi = max(np.nanmax(vals), top)
    opts = dict(colorscale=[[0, "#1a7f37"], [0.5, "#f2cc60"], [1, "#cf222e"]], cmin=lo, cmax=hi, cmid=math.log10(tol),
                colorbar=dict(title=dict(text=f"log10 defect (rad)<br>tol = {tol:.1e}: {math.log10(tol):.1f}")))
    fig = mesh_figure(P[anchor], F, vals, colour_options=opts)
    below = sum(1 for s in subs if s.defect < tol)
    above = sum(1 for s in subs if s.defect_lower > tol)
    note = (f"Each 3x3 submesh's central face carries its certified defect bound (radians, log scale; plain blue faces "
            f"are central to no submesh; position {anchor} shown, the configuration the defect was computed at). "
            f"Tolerance {tol:.1e} rad: {below} of {len(subs)} submeshes certifiably below, {above} certifiably above, "
            f"{len(subs) - below - above} neither. Not certified (inf) is drawn at the top of the scale.")
    return _section("Certified defect per 3x3 submesh", figure_html(fig, False, "qmm-defect"), note)


def _fold_section(P, F, cert):
    import plotly.graph_objects as go
    from algebra.errors import AlgebraInputError
    from algebra.fold_angles import submesh_fold_angles
    from numeric.viewer import figure_html
    try:
        psi, _, subs = submesh_fold_angles(P, F, cert.grid_shape)
    except AlgebraInputError as exc:
        return _section("Fold angles of the central edges", f"<p>not available: {_e(exc)}</p>")
    nS = psi.shape[1]
    if nS == 0:
        return _edge_fold_section(P, F)
    order = list(range(nS))
    if cert.mode == "float" and len(cert.submeshes) == nS:
        order.sort(key=lambda i: -(cert.submeshes[i].defect if np.isfinite(cert.submeshes[i].defect) else 1e300))
    shown = order[:MAX_FOLD_SUBMESHES]
    fig = go.Figure()
    x = np.arange(P.shape[0])
    palette = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2")
    for n, i in enumerate(shown):
        origin = cert.submeshes[i].origin if len(cert.submeshes) == nS else i
        for k in range(4):      # one colour per submesh, one dash style per central edge
            fig.add_trace(go.Scatter(x=x, y=np.degrees(psi[:, i, k]), mode="lines+markers", marker=dict(size=4),
                                     line=dict(color=palette[n % len(palette)], dash=_DASHES[k]),
                                     legendgroup=str(origin), name=f"submesh {origin}: psi_{k + 1}"))
    fig.update_layout(height=420, xaxis_title="position", yaxis_title="fold angle psi (degrees)",
                      margin=dict(l=60, r=10, t=10, b=50))
    note = (f"psi_1..psi_4 of the central edges (variables w, z, v, u = tan(psi/2) of Appendix A), signed, 0 for "
            f"coplanar faces; one colour per submesh, line styles solid / dash / dot / dash-dot for psi_1..psi_4 "
            f"(click a legend entry to hide it); {len(shown)} of {nS} submeshes shown" + (", largest defects first" if nS > 1 else ""))
    return _section("Fold angles of the central edges", figure_html(fig, False, "qmm-folds"), note)


def _edge_fold_section(P, F):
    """No 3x3 submesh (a strip): the fold angle of every interior edge instead."""
    import plotly.graph_objects as go
    from algebra.fold_angles import fold_angles
    from numeric.viewer import figure_html
    E, psi0 = fold_angles(P[0], F)
    inner = np.flatnonzero(np.isfinite(psi0[:, 0]))[:MAX_FOLD_EDGES]
    if inner.size == 0:
        return _section("Fold angles of the interior edges", "<p>no interior edge</p>")
    psi = np.stack([fold_angles(P[k], F)[1][inner, 0] for k in range(P.shape[0])])
    fig = go.Figure([go.Scatter(x=np.arange(P.shape[0]), y=np.degrees(psi[:, n]), mode="lines+markers",
                                marker=dict(size=4), name=f"edge ({E[e, 0]}, {E[e, 1]})") for n, e in enumerate(inner)])
    fig.update_layout(height=420, xaxis_title="position", yaxis_title="fold angle (degrees)",
                      margin=dict(l=60, r=10, t=10, b=50))
    note = (f"no 3x3 submesh, so no central edges: the signed fold angle of each interior edge (vertex numbers "
            f"0-based; measured at its first vertex), {inner.size} edges shown")
    return _section("Fold angles of the interior edges", figure_html(fig, False, "qmm-folds"), note)


def _cost_section(cost_history):
    import plotly.graph_objects as go
    from numeric.viewer import figure_html
    if isinstance(cost_history, dict):
        stages = list(cost_history.items())
    else:
        arr = cost_history if isinstance(cost_history, (list, tuple)) else [cost_history]
        if arr and np.ndim(arr[0]) == 0:
            arr = [arr]
        stages = [(f"stage {k + 1}" if len(arr) > 1 else "LM", a) for k, a in enumerate(arr)]
    fig = go.Figure()
    for name, a in stages:
        a = np.asarray(a, dtype=float).ravel()
        fig.add_trace(go.Scatter(x=np.arange(a.size), y=np.maximum(a, 1e-300), mode="lines+markers", name=str(name)))
    fig.update_layout(height=360, yaxis_type="log", xaxis_title="iteration", yaxis_title="cost F",
                      margin=dict(l=60, r=10, t=10, b=50))
    return _section("Levenberg-Marquardt cost history", figure_html(fig, False, "qmm-cost"),
                    "F after the start and after every iteration (Madsen, Nielsen, Tingleff 2004, 3.2)")


_CSS = """<style>
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:18px auto;max-width:1200px;
color:#1b1f24;padding:0 12px}
h1{font-size:22px}h2{font-size:18px;border-bottom:1px solid #d0d7de;padding-bottom:3px;margin-top:26px}
.note{color:#57606a;font-size:13px}
</style>"""


def build_html_report(positions, faces, certificate, *, title: str = "qmm report",
                      cost_history=None) -> str:
    """The report as one HTML string (see the module docstring).

    positions : (N, nV, 3) float or None (exact input with no coordinates:
        the 3D sections are left out); faces : (nF, 4) int;
    certificate : ``algebra.certificate.Certificate``;
    cost_history : optional LM cost history: an array, a list of arrays (one
        per stage) or a dict ``{stage name: array}``.
    """
    import plotly.offline
    from algebra.report_html import (STYLE, collisions_html, submesh_table_html, summary_table_html,
                                     theorem32_table_html, verdict_html)
    from numeric.viewer import figure_html, sequence_figure
    cert = certificate
    parts = [_section("Verdict", verdict_html(cert)), _section("Summary", summary_table_html(cert))]
    if positions is not None:
        P = np.asarray(positions, dtype=np.float64)
        P = P[None] if P.ndim == 2 else P
        F = np.asarray(faces, dtype=np.int64)
        shown = _viewer_positions(P.shape[0], P.shape[1])
        fig = sequence_figure(P[shown], F, labels=shown)
        every = "" if len(shown) == P.shape[0] else (f" ({len(shown)} of them in the viewer, every "
                                                     f"{shown[1] - shown[0]}-th and the last, to keep the file small)")
        parts.append(_section("Flexion", figure_html(fig, False, "qmm-flexion"),
                              f"{P.shape[0]} positions{every}; drag to rotate, slider or play to move through them"))
        parts.append(_defect_section(P, F, cert))
        parts.append(_fold_section(P, F, cert))
    parts.append(_section("Theorem 3.2", theorem32_table_html(cert)))
    parts.append(_section("3x3 submeshes", submesh_table_html(cert)))
    if collisions_html(cert):
        parts.append(_section("Collisions", collisions_html(cert)))
    if cost_history is not None:
        parts.append(_cost_section(cost_history))
    body = "".join(parts)
    return (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_e(title)}</title>{_CSS}{STYLE}'
            f'<script type="text/javascript">{plotly.offline.get_plotlyjs()}</script></head>'
            f'<body><div class="qmm-cert"><h1>{_e(title)}</h1>{body}'
            f'<p class="note">Written by qmm; plotly.js embedded (works offline).</p></div></body></html>')


def write_html_report(path, positions, faces, certificate, *, title: str = "qmm report",
                      cost_history: Optional[object] = None) -> None:
    """Write the self-contained HTML report to ``path`` (atomic; see :func:`build_html_report`)."""
    from numeric.io import write_text
    write_text(path, build_html_report(positions, faces, certificate, title=title, cost_history=cost_history))


def write_pipeline_report(path, pr, title: str, run_) -> str:
    """The HTML report of a pipeline's result ``pr`` (qmm.pipelines) beside its output, with
    the solver's LM cost histories (``run_.solver.meta["cost_histories"]``) when there is a
    certificate; returns the part of the summary line that names it ('' when none)."""
    if pr.certificate is None:
        return ""
    costs = getattr(run_.solver, "meta", {}).get("cost_histories")
    write_html_report(path, pr.sequence.positions, pr.sequence.faces, pr.certificate, title=title,
                      cost_history=costs)
    return f", {Path(path).name}"
