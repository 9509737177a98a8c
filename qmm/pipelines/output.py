"""Text of the certificate written beside every pipeline output (JSON, Markdown).

Library functions return text; the command writes it (numeric.io.write_text, atomic).
The JSON holds the pipeline record (verdict, N, defect, premises, distance to the
input, rounds, stage times) at the top level and the full certificate of
``algebra.certificate`` under ``"certificate"`` (null when not certified).
"""
from __future__ import annotations

import json
from pathlib import Path

import math

import numpy as np

from algebra import report

__all__ = ["certificate_path", "pipeline_json", "pipeline_markdown", "CERTIFICATE_SUFFIX"]

#: ``OUT.npz`` -> ``OUT.certificate.json`` (and ``.md``) beside it.
CERTIFICATE_SUFFIX = ".certificate.json"


def _jsonable(x):
    """Plain JSON values: numpy scalars and arrays as numbers and lists, nan as null, inf as "inf"."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x)]
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return None if math.isnan(v) else (("inf" if v > 0 else "-inf") if math.isinf(v) else v)
    return x


def certificate_path(out, suffix: str = CERTIFICATE_SUFFIX) -> Path:
    """The certificate's path beside the output ``out`` (``a/b.npz`` -> ``a/b.certificate.json``)."""
    p = Path(out)
    stem = p.name[:-len(p.suffix)] if p.suffix else p.name
    return p.with_name(stem + suffix)


def checked_outputs(out, inputs) -> tuple[Path, Path]:
    """Check a pipeline command's outputs before any work: ``out`` (its folder exists, it is not an
    input, its format is known by suffix) and the certificate and HTML report written beside it.
    Returns ``(certificate path, report path)``; raises the one-line ``MeshError`` otherwise."""
    from numeric.export import check_sequence_path
    from numeric.io import check_output_path
    cpath, hpath = certificate_path(out), certificate_path(out, ".report.html")
    check_output_path(out, list(inputs))
    check_sequence_path(out)                # the format by suffix
    check_output_path(cpath, list(inputs), option="--out (its certificate)")
    check_output_path(hpath, list(inputs), option="--out (its HTML report)")
    return cpath, hpath


def pipeline_json(result, context: dict | None = None) -> str:
    """The pipeline record plus the certificate as JSON; ``context`` (command, input, ...) is
    added under ``"context"``."""
    d = result.to_dict()
    d["context"] = dict(context or {})
    d["certificate"] = None if result.certificate is None else result.certificate.to_dict()
    return json.dumps(_jsonable(d), indent=1, allow_nan=False)


def pipeline_markdown(result, title: str) -> str:
    """The certificate's Markdown report (algebra.report) headed by the pipeline's record."""
    L = [f"# {title}", "", f"**Pipeline: {result.summary()}**", "", f"- stop: {result.stop}"]
    for r in result.rounds:
        L.append(f"- round {r.index}: N = {r.n_positions}, E_max {r.e_max:.1e}, {r.verdict}, defect "
                 f"{r.defect:.1e}; {r.assessment} -> {r.action}")
    for k, v in result.stages.items():
        L.append(f"- {k}: {v.seconds:.2f} s, {v.iterations} iterations, {v.calls} call(s)")
    for n in result.notes:
        L.append(f"- note: {n}")
    L.append("")
    if result.certificate is not None:
        L.append(report.to_markdown(result.certificate, title="Certificate"))
    return "\n".join(L) + "\n"
