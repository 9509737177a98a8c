"""Jupyter: _repr_html_ of MeshSequence and Certificate; the example notebook runs (nbclient)."""
from __future__ import annotations

from pathlib import Path

import pytest

from algebra.certificate import certify_sequence
from numeric import catalog

ROOT = Path(__file__).resolve().parents[1]


def test_sequence_repr_html_is_a_viewer():
    s = catalog.get("miura_ori", rows=3, cols=3, n_positions=4)
    h = s._repr_html_()
    assert "Plotly.newPlot" in h and '"method":"animate"' in h.replace(" ", "")    # slider / play over frames
    assert "<script" in h and "src=" not in h.split("<script", 1)[1].split(">", 1)[0]   # plotly.js inline


def test_certificate_repr_html_has_summary_and_theorem_table():
    s = catalog.get("miura_ori", rows=3, cols=3, n_positions=4)
    c = certify_sequence(s.positions, s.faces, s.grid_shape)
    h = c._repr_html_()
    assert f"qmm-verdict qmm-{c.verdict}" in h and "Theorem 3.2" in h and "premises hold" in h
    assert h.count("<tr>") >= len(c.submeshes) + 5


def test_example_notebook_runs():
    nbformat = pytest.importorskip("nbformat", reason="nbformat is in the test extra")
    nbclient = pytest.importorskip("nbclient", reason="nbclient is in the test extra")
    pytest.importorskip("ipykernel", reason="ipykernel is in the test extra")
    nb = nbformat.read(ROOT / "examples" / "qmm_notebook.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(ROOT / "examples")}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert any("Plotly.newPlot" in h for h in html)            # the sequence's 3D viewer
    assert any("qmm-verdict" in h for h in html)               # the certificate's tables
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "flexible" in text and "report.html" in text and "voss.glb" in text and "voss.fold" in text
