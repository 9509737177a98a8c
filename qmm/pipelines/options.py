"""Options of the certified pipelines (issue 9 item 3): one frozen record, named defaults."""
from __future__ import annotations

from dataclasses import dataclass

from algebra.certificate import DEFAULT_ISO_TOL, DEFAULT_TOL

__all__ = ["PipelineOptions", "PIPELINE_OPTIONS", "MAX_ROUNDS", "MAX_POSITIONS", "POLISH_EMAX"]

#: Rounds of "add positions, polish, certify" after the first certificate.
MAX_ROUNDS = 4

#: Never densify beyond this many positions (the skew bound of Prop. A.5 is 49 for
#: samples of order 0, 27 of order 2; planar order 2 needs 6 generic / 14 any).
MAX_POSITIONS = 60

#: E_max (relative, Table 1) at or below which a sequence counts as polished (issue 9 item 2:
#: "machine precision" is E_max <= 1e-12).
POLISH_EMAX = 1e-12


@dataclass(frozen=True)
class PipelineOptions:
    """How the certify-in-the-loop driver (qmm.pipelines.certified) runs.

    tol : flexibility defect (radians) accepted as flexible: the certifier's DEFAULT
        (1e-8).  The pipelines never loosen it to make solver output pass.
    iso_tol : E_max for "mutually isometric" (Theorem 3.2's premise): the certifier's default.
    certify : run the certificate at all (``--no-certify`` sets False: the sequence is then
        returned with the verdict ``not certified``).
    polish : polish every sequence to machine precision before it is certified (numeric.polish).
    free_base : the polish may move the reference position (the user's mesh); default False:
        the given mesh is the one that flexes.
    free_shape : the polish may move every position (refinement: the shape is free); the
        reference is then free too.
    max_rounds, max_positions : the limit of the densify loop.
    densify : ``"insert"`` (between neighbours, numeric.densify.insert_between) or
        ``"extend"`` (past the ends, extend_ends).
    collisions : check the final sequence for faces meeting (algebra.collisions) and record it
        in the certificate (on by default: issue 10 item 3; ``--no-collisions`` switches it off).
    count_first : before the first certificate, densify (numeric.densify, no producer) to
        Theorem 3.2's count for generic samples of the order and face kind the certificate will
        find (algebra.theorem32.samples_required): the count a first certificate of a generic mesh
        below it would only ask for (table1's 17a, N = 4 -> 11, notes/cache7.md).  Off by default:
        on a degenerate mesh (a Voss net, a fold about a straight hinge line) the first certificate
        at the given N rests on the defect and ends the loop; with this option the loop certifies
        the longer sequence instead.  The densify is in the result's notes, not in its rounds
        (each round is a certificate).
    reuse_polish : do not polish again a sequence its solver already polished with the options
        the loop's polish would use (qmm.pipelines.polishing.already_polished: the solver's stamp,
        the same options and freedom, converged, the arrays' digest unchanged, the targets as
        given); the notes say so.  On by default (the lead, eighth session: the flex rows 15-23 %
        less CPU): a repeat would keep the positions bitwise but re-project the derivatives
        (rounding, 2e-16 .. 2.4e-14 relative on the flex rows), so the certified sequence's
        derivatives are the solver polish's, which met the same goals with the same options
        (notes/dup8.md).  ``False`` polishes again.
    """

    tol: float = DEFAULT_TOL
    iso_tol: float = DEFAULT_ISO_TOL
    certify: bool = True
    polish: bool = True
    free_base: bool = False
    free_shape: bool = False
    max_rounds: int = MAX_ROUNDS
    max_positions: int = MAX_POSITIONS
    densify: str = "insert"
    collisions: bool = True
    count_first: bool = False
    reuse_polish: bool = True


PIPELINE_OPTIONS = PipelineOptions()
