"""What a certificate lacks, read from its record (never from its prose).

:func:`assess` turns an ``algebra.certificate.Certificate`` into the loop's next
step.  It reads only the structured fields: the verdict, ``isometry``,
``theorem_3_2`` (order, counts) and each submesh's ``genericity`` and
``n_good_samples``; the counts are those of Theorem 3.2 (algebra.theorem32,
Props. A.3-A.5).
"""
from __future__ import annotations

from dataclasses import dataclass

from algebra.theorem32 import bad_sample_count, effective_premise, samples_required, zeros_forcing_zero

__all__ = ["Assessment", "assess", "GENERICITY_KEYS", "DONE", "DEGENERATE", "POSITIONS", "POLISH",
           "NOT_FLEXIBLE"]

#: The mesh conditions Theorem 3.2's premise uses (the certificate's own list).
GENERICITY_KEYS = ("(29) A22,B22,C22,D22 != 0", "(32) B20,B00,A02 != 0", "(32') D20,C02,C00 != 0")

DONE = "certified"               # flexible, premises hold wherever the mesh is generic (or no 3x3 submesh)
DEGENERATE = "rests on defect"   # flexible; no generic submesh needs more (degenerate class)
POSITIONS = "needs positions"    # flexible; generic submeshes below Theorem 3.2's count
POLISH = "needs polish"          # not isometric enough for the premises / the defect
NOT_FLEXIBLE = "not flexible"    # rigid or inconclusive at tol with polished data


@dataclass(frozen=True)
class Assessment:
    """``kind`` (one of the constants above), ``n_needed`` (positions the count asks for
    on the generic submeshes; 0 when none), ``generic_premises`` and ``rests_on`` (why the
    verdict rests on the defect, '' when it does not)."""

    kind: str
    n_needed: int
    generic_premises: bool
    rests_on: str
    detail: str


def _is_generic(sub) -> bool:
    return all(sub.genericity.get(k) == "certified" for k in GENERICITY_KEYS)


def _needed(faces: str, order: int, n_good: int, n_given: int) -> int:
    """Smallest N' with Theorem 3.2's count met if the samples added are as generic as
    the given ones (the possibly bad ones stay, never more than the a-priori maximum)."""
    bad = min(n_given - n_good, bad_sample_count(faces))
    zeros = zeros_forcing_zero(faces)
    return bad + -(-zeros // (order + 1))


def shape_target(faces: str, n_given: int) -> int:
    """Positions to ask of a free-shape polish whose result is not flexible: Theorem 3.2's
    count for 2nd-order samples, generic first (6 planar / 11 skew), then any (14 / 27).
    N mutually isometric positions of one free mesh, that many, force a mechanism; fewer
    may be isolated configurations of a rigid mesh.  0 when ``n_given`` reaches both."""
    for generic in (True, False):
        n = samples_required(faces, 2, generic=generic).N
        if n_given < n:
            return n
    return 0


def assess(cert, polished: bool, free_shape: bool = False) -> Assessment:
    """The loop's next step for ``cert``; ``polished``: the data are at machine precision
    already (polishing again would not change them); ``free_shape``: the polish may move
    every position, the reference included (then a rigid verdict asks for more positions,
    :func:`shape_target`)."""
    t = cert.theorem_3_2
    iso = cert.isometry
    if not cert.submeshes:          # a strip: no 3x3 submesh, Theorem 3.2 is not needed
        kind = DONE if cert.verdict == "flexible" else NOT_FLEXIBLE
        return Assessment(kind, 0, cert.verdict == "flexible", "", (cert.reasons or ("no 3x3 submesh",))[0])
    order, faces, N = int(t.get("order", 0)), cert.faces, cert.n_positions
    generic = [s for s in cert.submeshes if _is_generic(s)]
    short = [s for s in generic if not effective_premise(faces, order, s.n_good_samples, N)]
    n_needed = max([_needed(faces, order, s.n_good_samples, N) for s in short], default=0)
    rests = []
    if len(generic) < len(cert.submeshes):
        rests.append(f"genericity not certified for {len(cert.submeshes) - len(generic)} of "
                     f"{len(cert.submeshes)} submeshes")
    if t.get("property_A") != "certified":
        rests.append(f"property (A) {t.get('property_A')}")
    isometric = iso["E_max"] <= iso["iso_tol"] and not iso.get("orientation_flips")
    if cert.verdict != "flexible":
        if not polished:
            return Assessment(POLISH, n_needed, False, "; ".join(rests), f"{cert.verdict} before polish")
        target = shape_target(faces, N) if free_shape else 0
        if target:
            return Assessment(POSITIONS, target, False, "; ".join(rests),
                              f"{cert.verdict} at N = {N} with the shape free: Theorem 3.2 asks for "
                              f"N >= {target} isometric positions (2nd order, {faces} faces) to force a mechanism")
        return Assessment(NOT_FLEXIBLE, n_needed, False, "; ".join(rests),
                          f"{cert.verdict} at tol {cert.tol:.0e} with E_max {iso['E_max']:.1e}")
    if getattr(cert, "basis", "") == "straight_hinge_line":
        return Assessment(DEGENERATE, 0, False, "a fold about a straight line of hinges (algebra.creases)",
                          "flexible by a straight line of hinges: Theorem 3.2 is not needed, more positions "
                          "do not change it")
    if not polished and (not isometric or order < 2):
        return Assessment(POLISH, n_needed, False, "; ".join(rests),
                          f"flexible but E_max {iso['E_max']:.1e} / order {order}")
    if not isometric:
        rests.append(f"positions not mutually isometric (E_max {iso['E_max']:.1e} > {iso['iso_tol']:.0e}"
                     + (f", {iso['orientation_flips']} orientation flips" if iso.get("orientation_flips") else "")
                     + ")")
        return Assessment(DEGENERATE, 0, False, "; ".join(rests), "flexible, but not isometric to iso_tol")
    if short:
        return Assessment(POSITIONS, n_needed, False, "; ".join(rests),
                          f"{len(short)} generic submeshes below the count of Theorem 3.2 at N = {N} "
                          f"(order {order}, {faces} faces): N >= {n_needed} needed")
    if t.get("premises_hold"):
        return Assessment(DONE, 0, True, "", "Theorem 3.2's premises hold")
    if rests:
        detail = ("no submesh has certified genericity: the verdict rests on the defect" if not generic else
                  f"premises hold on the {len(generic)} generic submeshes; the rest rests on the defect")
        return Assessment(DEGENERATE, 0, True, "; ".join(rests), detail)
    return Assessment(DEGENERATE, 0, True, "; ".join(t.get("reasons", [])) or "premises do not hold",
                      "premises do not hold for a reason more positions do not cure")
