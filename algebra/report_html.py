"""Rendering certificates as HTML fragments (for the HTML report and Jupyter).

:func:`certificate_html` is the certificate's own part of a report: the
verdict with its reasons, the summary table (the same figures as
``algebra.report.to_markdown``), the Theorem 3.2 table and the per-submesh
table.  It is what ``Certificate._repr_html_`` shows in a notebook.  Plain
HTML with a small inline style; every text from the certificate is escaped.
"""
from __future__ import annotations

import html
import math

from .report import _fmt   # one number format for the Markdown and the HTML tables

__all__ = ["certificate_html", "collisions_html", "summary_table_html", "theorem32_table_html", "submesh_table_html",
           "verdict_html", "STYLE"]

STYLE = """<style>
.qmm-cert{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;font-size:14px;color:#1b1f24}
.qmm-cert table{border-collapse:collapse;margin:6px 0 14px 0}
.qmm-cert td,.qmm-cert th{border:1px solid #c9d1d9;padding:3px 8px;text-align:left;vertical-align:top}
.qmm-cert th{background:#f0f3f6}
.qmm-verdict{display:inline-block;padding:3px 10px;border-radius:4px;font-weight:600;color:#fff}
.qmm-flexible{background:#1a7f37}.qmm-rigid{background:#cf222e}.qmm-inconclusive{background:#9a6700}
.qmm-ok{color:#1a7f37}.qmm-bad{color:#cf222e}
</style>"""


def _e(x) -> str:
    return html.escape(str(x))


def _rows(pairs) -> str:
    return "".join(f"<tr><th>{_e(k)}</th><td>{_e(v)}</td></tr>" for k, v in pairs)


def verdict_html(cert) -> str:
    """The verdict (with its proof kind) and the list of reasons."""
    proof = f" (proof: {_e(cert.proof)})" if cert.proof else ""
    items = "".join(f"<li>{_e(r)}</li>" for r in cert.reasons)
    return (f'<p><span class="qmm-verdict qmm-{_e(cert.verdict)}">{_e(cert.verdict)}</span>{proof}</p>'
            f"<ul>{items}</ul>")


def summary_table_html(cert) -> str:
    """Mesh, isometry and defect figures (position 0 is the reference of E_2 / E_max)."""
    pairs = [("input", cert.mode), ("vertices / faces", f"{cert.n_vertices} / {cert.n_faces}"),
             ("grid (vertex rows, cols)", cert.grid_shape or "-"),
             ("faces", f"{cert.faces} (max planarity {_fmt(cert.planarity)})"),
             ("positions N", cert.n_positions), ("3x3 submeshes", len(cert.submeshes))]
    if cert.mode == "float":
        iso = cert.isometry
        pairs += [("E_2 / E_max (Table 1; position 0 against the others)",
                   f"{_fmt(iso.get('E_2'))} / {_fmt(iso.get('E_max'))}"),
                  ("orientation flips (11)", iso.get("orientation_flips")),
                  ("flexibility defect, max over submeshes (rad)",
                   f"{_fmt(cert.flexibility_defect_lower)} .. {_fmt(cert.flexibility_defect)}"),
                  ("tolerance --tol (rad)", _fmt(cert.tol, 1))]
        from .report import basis_phrase
        pairs.append(("verdict rests on", basis_phrase(cert)))
    return f"<table>{_rows(pairs)}</table>"


def theorem32_table_html(cert) -> str:
    """The premises of Theorem 3.2 as checked (bound, N, order, property (A), genericity)."""
    t = cert.theorem_3_2 or {}
    pairs = [("bound", t.get("bound", "-"))]
    if t.get("N_required") is not None:
        pairs += [("N given / required", f"{t.get('N_given')} / {t.get('N_required')} "
                                         f"({t.get('N_required_generic')} for generic samples)"),
                  ("fewest samples certified generic in a submesh", t.get("N_good_min")),
                  ("infinitesimal order of the samples", f"{t.get('order')} ({t.get('order_note', '')})"),
                  ("property (A) (Def. A.2)", t.get("property_A"))]
    pairs += [(k, v) for k, v in (t.get("genericity") or {}).items()]
    held = t.get("premises_hold")
    cls = "qmm-ok" if held else "qmm-bad"
    body = _rows(pairs) + f'<tr><th>premises hold</th><td class="{cls}"><b>{_e(held)}</b></td></tr>'
    if t.get("precision_relation"):       # premises at the data's precision, the defect at --tol
        body += f"<tr><th>how the two read together</th><td>{_e(t['precision_relation'])}</td></tr>"
    reasons = "".join(f"<li>{_e(r)}</li>" for r in t.get("reasons", []))
    return f"<table>{body}</table>" + (f"<ul>{reasons}</ul>" if reasons else "")


def submesh_table_html(cert, limit: int = 200) -> str:
    """One row per 3x3 submesh (at most ``limit`` rows, the largest defects first)."""
    subs = list(cert.submeshes)
    if not subs:
        return "<p>no 3x3 submesh</p>"
    if cert.mode == "float":
        subs.sort(key=lambda s: -s.defect if not math.isnan(s.defect) else 0.0)
        head = ["origin (row, col; 0-based)", "central face", "defect (rad)", "status", "tested", "property (A)", "generic samples",
                "deg H", "note"]
        rows = [[s.origin, s.central_face, f"{_fmt(s.defect_lower)} .. {_fmt(s.defect)}", s.defect_status,
                 s.dropped_relation, s.property_A, s.n_good_samples, s.H.get("degree"), s.note] for s in subs[:limit]]
    else:
        head = ["origin (row, col; 0-based)", "central face", "H == 0", "deg H", "odd powers", "note"]
        rows = [[s.origin, s.central_face, s.H.get("is_zero"), s.H.get("degree"), s.H.get("has_odd_powers"), s.note]
                for s in subs[:limit]]
    th = "".join(f"<th>{_e(h)}</th>" for h in head)
    tr = "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in r) + "</tr>" for r in rows)
    more = f"<p>{len(subs) - limit} more submeshes not shown</p>" if len(subs) > limit else ""
    return f"<table><tr>{th}</tr>{tr}</table>{more}"


def collisions_html(cert) -> str:
    """The collision section (``algebra.collisions``), or '' when it was not asked for."""
    c = getattr(cert, "collisions", None)
    if not c:
        return ""
    pairs = [("status", c.get("status")), ("summary", c.get("summary"))]
    pairs += [(k.replace("_", " "), v) for k, v in c.items() if k not in ("status", "summary")]
    return f"<table>{_rows(pairs)}</table>"


def certificate_html(cert, title: str = "Certificate") -> str:
    """The whole certificate as one HTML fragment (style included)."""
    return (f'{STYLE}<div class="qmm-cert"><h3>{_e(title)}</h3>{verdict_html(cert)}'
            f"<h4>Summary</h4>{summary_table_html(cert)}<h4>Theorem 3.2</h4>{theorem32_table_html(cert)}"
            f"<h4>3x3 submeshes</h4>{submesh_table_html(cert)}"
            + (f"<h4>Collisions</h4>{collisions_html(cert)}" if collisions_html(cert) else "") + "</div>")
