"""Named thresholds of the verifier (one home; DESIGN.md section 5.5).

Each constant says what it means, where it is used and where its value comes
from.  "Judgement" means the value was chosen when the code was written, not
derived; the line then says what it was measured against.  Guards against
division by zero (``max(x, 1e-300)``) are not thresholds and stay in place.
The first three are the defaults of ``qmm certify`` (the CLI imports them).

What ``tol`` to use for an optimised flexion: it is only as flexible as it is
isometric, and its certified defect is its isometry error E_max amplified by
the mesh's angles.  Measured on 11 of the solver's N = 20 flexions
(notes/algclean_amplification.py, 2026-12-17): 13-190x on the 7 that certify
flexible at 1e-4 rad, 570-66000x on the 4 that do not (certified rigid).
"""
from __future__ import annotations

__all__ = ["ZERO_CROSSING_POINT_FRACTION", "ZERO_CROSSING_BOX_MARGIN", "COORDINATE_MAX", "DEFAULT_TOL", "DEFAULT_ISO_TOL", "DEFAULT_PLANAR_TOL", "DEGENERATE_SIN", "DEGENERATE_ISO_FACTOR",
           "DATA_TOL_FLOOR", "VETO_TOL_FACTOR", "VANISHING_REL", "VANISHING_ABS", "RIGID_MOTION_REL", "MAX_ESCALATED_SUBMESHES",
           "ESCALATION_PRECISIONS", "STILL_SPAN", "MAX_FOLLOW", "FOLLOW_SPAN_FACTOR", "DEGENERATE_REL",
           "ORIENTATION_REL", "DEFAULT_LENGTH", "SEQUENCE_LENGTH", "BRANCH_LENGTH", "MIN_STRETCH", "MAX_SUBMESHES", "MIN_PAD", "NODE_FRACTION",
           "SVD_VALUE_MARGIN",
           "KRAWCZYK_INFLATION", "TUBE_MARGIN", "TUBE_ITERATIONS", "TUBE_INFLATE", "TUBE_BISECTIONS",
           "STILL_SUBMESH_REL", "CONTACT_TOL", "BROAD_STEP", "PARAM_SNAP", "ROOT_IMAG", "FLAT_CUBIC"]

#: Radians.  The flexibility defect (``algebra.defect``) accepted as flexible: ``--tol``.
#: Judgement: closed-form flexions certify with defects of 1e-13 .. 1e-10 (tests/test_certify.py),
#: and a mesh moved by eps has a defect of order eps (the calibration, benchmarks/calibration.py),
#: so 1e-8 accepts rounding of binary64 data and rejects any perturbation above about 1e-8.
DEFAULT_TOL = 1e-8

#: E_max (Table 1) below which N positions count as mutually isometric (premise of Theorem 3.2):
#: ``--iso-tol``.  Judgement: the order of the paper's own coarse flexions (Table 1: E_max 6.0e-7,
#: 8.2e-7 for Figs. 16a, 17a).
DEFAULT_ISO_TOL = 1e-6

#: Face planarity (Table 2: distance of the diagonals over the mean diagonal) below which the faces
#: count as planar, which selects the planar bounds of Theorem 3.2 (25 instead of 49): ``--planar-tol``.
#: Judgement: six orders above the rounding of planar constructions (~1e-16).
DEFAULT_PLANAR_TOL = 1e-10

# ---------------------------------------------------------------- certificate.py (float input)

#: |sin| of a sector angle below which a vertex star is degenerate (two edges collinear: a face can
#: turn about a straight hinge that the vertex relations do not describe; the submesh is then
#: inconclusive).  Judgement (commit 4e2f532): a corner 6e-5 degrees from 0 or 180; the solver's
#: admissible set keeps corners far from that (numeric.admissible, 0.1 x the start's |sin|).
DEGENERATE_SIN = 1e-6

#: The degeneracy threshold is ``max(DEGENERATE_SIN, DEGENERATE_ISO_FACTOR * min(E_max, iso_tol))``:
#: within the data's precision a sector angle of |sin| below 100 x E_max may be 0 or pi.  Judgement:
#: a relative length error E moves an angle by about E / |sin|, so 100 x E leaves a factor 100 of margin.
DEGENERATE_ISO_FACTOR = 100.0

#: Smallest relative data precision for the genericity conditions and property (A): the default
#: ``data_tol`` is ``max(DATA_TOL_FLOOR, E_max)``.  Judgement: about 1e4 unit roundoffs, so a
#: coefficient that vanishes in exact arithmetic (Miura-ori's A22) is not certified nonzero by the
#: rounding noise of binary64 data.
DATA_TOL_FLOOR = 1e-12

#: One position measures no precision of its own: the algebraic veto (algebra.certificate,
#: ``_veto_precision``) then takes the box of meshes within ``VETO_TOL_FACTOR * tol`` x (mean edge
#: length) of the data.  Judgement: the defect of a mesh ``eps`` from a flexible one is ``c eps`` with
#: ``c`` = 0.72 .. 3.94 in benchmarks/calibration.py (fixed stretch and whole branch), so a mesh that
#: ``tol`` accepts lies within ``tol / 0.72`` of a flexible one; 10 leaves a margin above that.
VETO_TOL_FACTOR = 10.0

#: A coefficient ``A_ij`` of (28) with ``|A_ij| <= VANISHING_REL * delta + VANISHING_ABS`` (``delta`` the
#: radius of the coordinate balls) is reported as "vanishing to data precision" (a report line, no
#: decision rests on it).  Judgement: coefficients are O(1) functions of the coordinates, so an error
#: of delta in the data moves them by a modest multiple of delta; 1e3 allows for that multiple.
VANISHING_REL = 1e3
VANISHING_ABS = 1e-14

#: Velocities whose residual after the best rigid-motion fit ``c x v + cbar`` is below this fraction
#: of their norm are a rigid motion, not an infinitesimal flexion: the samples then count as order 0
#: (Theorem 3.2's bound for order 0).  Judgement: a velocity field of binary64 data fitted by a rigid
#: motion leaves ~1e-15; a genuine flexion leaves O(1).
RIGID_MOTION_REL = 1e-6

#: Submeshes whose conditions stay undecided in binary64 balls are retried in arb, at most this many
#: per certificate (arb runs one submesh at a time); the rest stay undecided and the
#: certificate says how many (``theorem_3_2["arb_escalation"]``).  Judgement: bounded effort.
MAX_ESCALATED_SUBMESHES = 64

#: Precisions (bits) of the arb retries, cheapest first (HomotopyContinuation.jl's escalation).
ESCALATION_PRECISIONS = (128, 256)

# ---------------------------------------------------------------- defect.py (the stretch measured)

#: Radians of arclength measured each way from the anchor for one position (the calibration's range,
#: benchmarks/calibration.py).  Judgement: long enough that a rigid mesh's gap, which grows like the
#: arclength (or its square, near a second-order flexible configuration), is far above any useful tolerance.
DEFAULT_LENGTH = 1.5

#: Radians: the least arclength measured each way for N > 1 positions, whatever the positions span (issue 10:
#: a stretch as short as the data's proves nothing near isolated configurations).  Judgement: rigid 3x3
#: meshes in 2-6 exactly isometric configurations 1e-3 .. 0.3 rad apart all show gaps above 1e-3 over it
#: (tests/test_defect.py), and the solver's optimised flexions of catalogue meshes (E_max ~ 3e-7) keep
#: defects below 1e-4 over it (tests/test_end_to_end.py).
SEQUENCE_LENGTH = 1.0

#: Radians of arclength each way along which the chain's branch through the anchor is followed, unless it ends
#: sooner (it closes into a loop, reaches a fold angle of +-pi, a node or a singular point): the stretch on which
#: every bound that withholds `flexible` is measured (algebra.defect, "The branch").  The data's stretch
#: (DEFAULT_LENGTH, SEQUENCE_LENGTH, the positions' span) keeps the lower bound behind `rigid` and sets the
#: sampling step (a twelfth of it).  Judgement: MAX_FOLLOW, a full turn of the half-angle tangents; rigid 3x3
#: meshes in several exactly isometric configurations whose gap stays below 1e-4 over +-1 rad (the soundness
#: campaign's seed 112: 7.8e-5) exceed 1e-4 within it (notes/soundbranch.md).
BRANCH_LENGTH = 3.5

#: Radians: the least certified stretch (in all) on which the defect alone supports `flexible`; shorter
#: (stopped at a node, a fold angle near +-pi, or an uncertified tube) needs Theorem 3.2's premises.
#: Judgement: a quarter of the single-position range (the previous "reach" rule).
MIN_STRETCH = 0.75

#: Radians: fold angles moving less than this over the positions count as still (the data's own stretch is
#: then the largest span of the others, or the fixed stretch).  Judgement.
STILL_SPAN = 1e-3

#: Relative change of the distances between a submesh's 16 vertices over the positions below which the
#: submesh counts as congruent in all of them (moved as one rigid body by the data): a ``rigid`` from its
#: defect then needs Prop. 2.2's "only if", which such a motion escapes (certificate.py
#: ``_rigid_only_where_still``).  Judgement: the default iso_tol, the data's stated precision of isometry.
STILL_SUBMESH_REL = 1e-6

#: Radians.  Longest chain followed in each direction from the anchor when the range comes from the
#: data (``min(FOLLOW_SPAN_FACTOR * span + 2 min_pad, MAX_FOLLOW)``): a little more than pi, a full turn
#: of the half-angle tangents.  Judgement.
MAX_FOLLOW = 3.5
FOLLOW_SPAN_FACTOR = 1.2

#: Radians: the least padding of the data's stretch at each end.  Judgement.
MIN_PAD = 0.01

#: The stretch stops where the tested relation's gradient or the chain's conditioning falls below this
#: fraction of its value at the anchor (near a node a perturbation's gap grows like its square root).
#: Judgement: the calibration slopes stay 1 +- 0.02 with it (benchmarks/calibration.py).
NODE_FRACTION = 0.25

#: Relative to ``|J|_F``: how far LAPACK's smallest singular value of a chain point's normalised 3x4
#: Jacobian may lie from the exact one, as the node limit's conditioning test (``algebra.defect``)
#: assumes where it decides the comparison with ``NODE_FRACTION`` x (the anchor's) without the SVD.
#: LAPACK's bound is ``p(m, n) eps |J|_2`` with ``p`` a modest function of the size (singular values
#: are perfectly conditioned: Weyl); this is ~4.5e5 ``eps``, so the items decided are far from that
#: bound, and the rest (within this margin of the threshold) take the SVD.
SVD_VALUE_MARGIN = 1e-10

#: Point certificates: Krawczyk boxes of radius factor x the Newton step, tried in turn.  Judgement.
KRAWCZYK_INFLATION = (1e3, 1e6, 1e9)

#: Tubes: first thickness across the chord (times the chord length), epsilon-inflation rounds and factor,
#: and how many times a failed tube is halved before the stretch ends there.  Judgement: with these,
#: every tube of the catalogue's closed-form flexions is certified (tests/test_defect.py).
TUBE_MARGIN = 0.01
TUBE_ITERATIONS = 3
TUBE_INFLATE = 1.5
TUBE_BISECTIONS = 3

# ---------------------------------------------------------------- size budget (certificate.py)

#: 3x3 submeshes certified at most (``CertifyOptions.max_submeshes``, ``qmm certify --max-submeshes``).  A mesh
#: with more is certified on this many submeshes spread evenly over it: `rigid` if one of them is certifiably
#: rigid (a flexible mesh needs every submesh flexible, Prop. 2.2), `flexible` only from a straight line of
#: hinges (which needs no submesh), otherwise `inconclusive` with the reason.  Judgement from measurements
#: (notes/soundbranch.md; 2-core VM): about 12 ms CPU and 0.3 MB per submesh of one position, so 4096
#: submeshes cost about a minute of CPU and under 2 GB; a 10^5-vertex grid has 98,596.
MAX_SUBMESHES = 4096

# ---------------------------------------------------------------- input checks, isometry

#: Relative size below which an edge is zero-length (``|e| <= DEGENERATE_REL * max |coordinate|``: no absolute floor)
#: or a face corner is degenerate (``|e1 x e2| <= DEGENERATE_REL |e1| |e2|``, collinear edges)
#: (algebra.submeshes.check_positions).  Judgement: about 1e4 unit roundoffs.
DEGENERATE_REL = 1e-12

#: Largest coordinate magnitude the certificate accepts: beyond it squared lengths and cross products
#: overflow binary64 (algebra.submeshes.check_positions).
COORDINATE_MAX = 1e150

#: A face's volume sign (11) counts in ``orientation_flips`` only where ``|det| > ORIENTATION_REL *
#: (longest face pair)^3``: for planar faces the determinant is rounding noise (algebra.isometry).
ORIENTATION_REL = 1e-6

# ---------------------------------------------------------------- collisions.py (faces meeting)

#: Distance (x mean edge length) at or below which two faces meet (``CollisionOptions.contact_tol``).
#: Judgement: about 1e7 unit roundoffs, so an exact touching computed in binary64 (the flat-folded
#: Miura-ori: gap ~1e-16) counts, and a computed flexion's faces 1e-7 apart do not.
CONTACT_TOL = 1e-9

#: Largest vertex move (x mean edge length) in one broad-phase piece of an interval between positions:
#: swept boxes then stay local.  Judgement (speed only; the test is conservative at any value).
BROAD_STEP = 2.0

#: A contact found within this parameter distance before the next position is reported at that
#: position.  Judgement: far below any step a flexion is sampled with.
PARAM_SNAP = 1e-6

#: A root of a hinge's cubic coplanarity determinant with ``|imag| <= ROOT_IMAG`` is examined as a
#: (near-)real root: a double root (the hinge touching shut) comes out of numpy.roots as a complex
#: pair with imaginary parts ~sqrt(eps) ~ 1e-8.  Judgement.
ROOT_IMAG = 1e-6

#: Bernstein coefficients of that cubic all below ``FLAT_CUBIC x (mean edge)^3``: the hinge stays
#: coplanar over the interval (a flat sheet moving in its plane) and is decided at the positions.
#: Judgement: about 100 unit roundoffs of a volume.
FLAT_CUBIC = 1e-14

#: algebra.zero_crossing: the points tested lie at this fraction of ``delta`` from the midpoint in every
#: coordinate; they count as inside the box when (that distance + one ulp of the coordinate) <=
#: ZERO_CROSSING_BOX_MARGIN x delta (floats: the margin absorbs the rounding of that comparison; arb's
#: radius of ``arb(x, delta)`` is >= delta).  Judgement (cont7): every escalated Voss / T-net / Miura
#: submesh tested is proved with them.
ZERO_CROSSING_POINT_FRACTION = 0.5
ZERO_CROSSING_BOX_MARGIN = 0.9
