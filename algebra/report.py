"""Rendering certificates: JSON for machines, Markdown for people.

Library functions return text; writing files is the caller's business
(``qmm certify`` writes atomically).
"""
from __future__ import annotations

import json
import math

__all__ = ["to_json", "to_markdown", "summary_line", "basis_phrase"]


def to_json(cert) -> str:
    return json.dumps(cert.to_dict(), indent=1, allow_nan=False)


def _fmt(x, digits=2):
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, float):
        if math.isnan(x):
            return "-"
        if math.isinf(x):
            return "inf"
        if x == 0:
            return "0"
        return f"{x:.{digits}e}"
    return str(x)


_BASIS = {"defect": "the flexibility defect", "theorem_3_2": "Theorem 3.2 (premises hold)",
          "straight_hinge_line": "a straight line of hinges", "vertex_stars": "regular vertex stars (no 3x3 submesh)",
          "exact": "exact H", "resultant": "H certifiably nonzero at the data's precision",
          "": "nothing decisive (inconclusive)"}


def basis_phrase(cert) -> str:
    """What the verdict rests on, with the figure that decides it (never an
    infinite bound beside a verdict)."""
    tol = f"tol {_fmt(cert.tol, 0)}"
    basis = getattr(cert, "basis", "")
    up, lo = cert.flexibility_defect, cert.flexibility_defect_lower
    if basis == "straight_hinge_line":
        lines = cert.theorem_3_2.get("straightest_hinge_lines") or [{}]
        return f"folds about a straight line of hinges (straight to {_fmt(lines[0].get('deviation'))} rad, {tol})"
    if basis == "vertex_stars":
        return "no 3x3 submesh: regular vertex stars (implicit function theorem)"
    if basis == "resultant":
        a = getattr(cert, "algebraic", None) or {}
        head = f"H != 0 for every mesh within {_fmt(a.get('precision'), 1)} x edge length of the data (its precision)"
        if a.get("defect_decides", True) is False:
            return head + (f"; the defect alone left it open ({_fmt(lo)} .. {_fmt(up)} rad, {tol})" if math.isfinite(up)
                           else f"; the defect alone left it open (upper bound not certified, {tol})")
        return head + f", though the defect is <= {_fmt(a.get('defect_branch_upper'))} rad < {tol} along the branch"
    if basis == "theorem_3_2":
        return f"Theorem 3.2 premises hold; defect <= {_fmt(up)} rad over a short stretch ({tol})"
    if cert.verdict == "flexible":
        return f"defect <= {_fmt(up)} rad ({tol})"
    if cert.verdict == "rigid":
        return f"defect >= {_fmt(lo)} rad ({tol})"
    if math.isfinite(up):
        return f"defect {_fmt(lo)} .. {_fmt(up)} rad ({tol})"
    return f"defect >= {_fmt(lo)} rad, upper bound not certified ({tol})"


def _bound(x):
    return "not certified" if isinstance(x, float) and math.isinf(x) else _fmt(x)


def summary_line(cert) -> str:
    """One line: verdict, proof, what it rests on, isometry, premises."""
    proof = f" ({cert.proof})" if cert.proof else ""
    parts = [f"{cert.verdict}{proof}", f"{cert.faces} faces", f"{len(cert.submeshes)} submeshes"]
    if cert.mode == "float":
        parts.append(basis_phrase(cert))
        parts.append(f"N = {cert.n_positions}, E_max = {_fmt(cert.isometry['E_max'])} (against position 0)")
        parts.append("Thm 3.2 premises " + ("hold" if cert.theorem_3_2.get("premises_hold") else "do not hold")
                     + " (at data precision)")
    else:
        parts.append("H == 0 for all" if all(s.H.get("is_zero") for s in cert.submeshes) else "H != 0 somewhere")
    col = getattr(cert, "collisions", None)
    if col:
        parts.append(col["summary"])
    return "; ".join(parts)


def _collision_lines(col) -> list:
    """The Markdown section of a collision check (``algebra.collisions``)."""
    L = ["", "## Collisions", "", f"**{col['summary']}**", "",
         "| | |", "|---|---|",
         f"| faces tested as | {col['faces_as']} |",
         f"| motion between positions | {col['motion']} |",
         f"| method | {col['method']} |",
         f"| contact tolerance | {_fmt(col['contact_tol'], 0)} x mean edge length |"]
    ca, th = col["closest_approach"], col["tightest_hinge"]
    # the check stops at the first contact: the positions after it are not summarised (user11)
    at = "at the positions" if col.get("first") is None else "at the positions checked (up to the first contact)"
    if ca.get("faces") is not None and ca.get("exact", True):
        L.append(f"| closest approach {at} | {_fmt(ca['gap'])} x mean edge length "
                 f"(faces {ca['faces'][0]}, {ca['faces'][1]} at position {ca['position']}) |")
    elif ca.get("at_least") is not None:        # beyond the broad phase's reach: only a lower bound is proved
        kept = ("" if ca.get("faces") is None else f"; of the pairs it measured the nearest is {_fmt(ca['gap'])} "
                f"(faces {ca['faces'][0]}, {ca['faces'][1]} at position {ca['position']}), but others were not measured")
        L.append(f"| closest approach {at} | at least {_fmt(ca['at_least'])} x mean edge length, the "
                 f"check's reach: no two faces come nearer{kept} |")
    if th.get("edge") is not None:
        L.append(f"| hinge closest to folded shut, {at} | {th['theta']:.3g} rad "
                 f"(edge {th['edge'][0]}-{th['edge'][1]} at position {th['position']}) |")
    f = col.get("first")
    if f:
        L.append(f"| first contact | faces {f['faces'][0]}, {f['faces'][1]} ({f['kind']}) at position "
                 f"{f['position']}, parameter {f['parameter']:.6g}, gap {_fmt(f['gap'])} |")
    return L


def to_markdown(cert, title: str = "Certificate") -> str:
    d = cert.to_dict()
    L = [f"# {title}", "", f"**Verdict: {cert.verdict}**" + (f" (proof: {cert.proof})" if cert.proof else ""), ""]
    for r in cert.reasons:
        L.append(f"- {r}")
    L += ["", "## Mesh", "",
          "| | |", "|---|---|",
          f"| input | {cert.mode} |",
          f"| vertices / faces | {cert.n_vertices} / {cert.n_faces} |",
          f"| grid | {cert.grid_shape or '-'} |",
          f"| faces | {cert.faces} (max planarity {_fmt(cert.planarity)}) |",
          f"| positions N | {cert.n_positions} |"]
    if cert.mode == "float":
        iso = cert.isometry
        L += [f"| E_2 / E_max (Table 1, position 0 against the others) | {_fmt(iso['E_2'])} / {_fmt(iso['E_max'])} |",
              f"| orientation flips (11) | {iso['orientation_flips']} |",
              f"| flexibility defect (max over submeshes) | {_fmt(cert.flexibility_defect_lower)} .. "
              f"{_bound(cert.flexibility_defect)} rad (tol {_fmt(cert.tol, 0)}) |",
              f"| verdict rests on | {basis_phrase(cert)} |"]
    t = d["theorem_3_2"]
    L += ["", "## Theorem 3.2", "", f"- bound: {t.get('bound')}"]
    if cert.mode == "float" and t.get("N_required") is not None:
        L += [f"- N given {t['N_given']}, required {t['N_required']} ({t['N_required_generic']} for generic samples); "
              f"fewest samples certified generic in a submesh: {t['N_good_min']}",
              f"- infinitesimal order of the samples: {t['order']} ({t.get('order_note', '')})",
              f"- property (A): {t['property_A']}"]
    for k, v in (t.get("genericity") or {}).items():
        L.append(f"- {k}: {v}")
    at = (f" (checked at the data's precision, relative {_fmt(t.get('data_tol'))}; the verdict's defect "
          f"at tol {_fmt(cert.tol, 0)} rad)") if cert.mode == "float" else ""
    L.append(f"- **premises hold: {t.get('premises_hold')}**{at}")
    for r in t.get("reasons", []):
        L.append(f"  - {r}")
    if t.get("precision_relation"):
        L.append(f"- how the two read together: {t['precision_relation']}")
    if cert.submeshes:
        L += ["", "## 3x3 submeshes", ""]
        if cert.mode == "float":
            L += ["| origin | defect (rad) | status | tested | chain range (rad) | Bricard residual | property (A) | "
                  "generic samples | H deg | H size | note |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
            for s in cert.submeshes:
                rng = s.chain.get("range", [0, 0])
                L.append(f"| {s.origin} | {_fmt(s.defect_lower)} .. {_bound(s.defect)} | {s.defect_status} | "
                         f"{s.dropped_relation} | {rng[0]:.2f} .. {rng[1]:.2f} | {_fmt(s.bricard_residual)} | "
                         f"{s.property_A} | {s.n_good_samples} | {s.H.get('degree')} | "
                         f"{_fmt(s.H.get('normalized_size'))} | {s.note} |")
        else:
            L += ["| origin | H == 0 | deg H | odd powers | genericity | note |", "|---|---|---|---|---|---|"]
            for s in cert.submeshes:
                g = ", ".join(f"{k}: {v}" for k, v in s.genericity.items() if k.startswith("("))
                L.append(f"| {s.origin} | {s.H.get('is_zero')} | {s.H.get('degree')} | {s.H.get('has_odd_powers')} | "
                         f"{g} | {s.note} |")
    L += ["", "## Definitions", "",
          "- *flexibility defect*: drop one vertex relation, follow the chain of the other three from the actual "
          "configuration at least 1.5 rad each way (and over the stretch the positions occupy), and take the largest "
          "distance (radians, in the plane of the two fold angles it relates) from the chain to the curve of the "
          "dropped relation; bounds certified in ball arithmetic at every chain point, and every tube between "
          "consecutive points certified to hold one smooth arc of the chain (no branch jump).  A certified stretch "
          "shorter than 0.75 rad ('short') supports 'flexible' only with Theorem 3.2's premises.",
          "- *E_2, E_max*: relative l2 and maximal relative errors of all vertex-pair distances in faces, position 0 "
          "against the others (Table 1).",
          "- *H size*: |H| / (|F|^4 |G|^4) (coefficient 2-norms), a Hadamard-type normalisation; not calibrated.",
          "", f"Arithmetic: {cert.arithmetic}.", f"Timings (s): {cert.timings}."]
    if getattr(cert, "collisions", None):
        L += _collision_lines(cert.collisions)
    return "\n".join(L) + "\n"
