"""The records that certifiers fill in and reports read (DESIGN.md section 5.5).

:class:`Certificate` (one mesh) and :class:`SubmeshCertificate` (one 3x3
submesh) are plain frozen records: what was checked, next to the verdict
(HomotopyContinuation.jl's ``certify``).  ``algebra.certificate`` (float
input), ``algebra.strips`` (no 3x3 submesh) and ``algebra.exact`` (exact
input) produce them; ``algebra.report`` renders them.  This module imports
nothing of the certifiers, so each of them can use it without a cycle.

:class:`CertifyOptions` holds the tolerances of a float certification and
:class:`FloatInput` the checked input with what every stage needs from it
(isometry, planarity, submeshes, infinitesimal order).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Optional

import numpy as np

from .tolerances import DEFAULT_ISO_TOL, DEFAULT_PLANAR_TOL, DEFAULT_TOL, MAX_SUBMESHES

__all__ = ["Certificate", "SubmeshCertificate", "CertifyOptions", "FloatInput"]


@dataclass(frozen=True)
class SubmeshCertificate:
    """One 3x3 submesh.  ``defect`` is the certified upper bound (radians;
    ``inf`` when not certified), ``defect_lower`` the certified lower bound."""

    origin: tuple
    central_face: int
    vertices: tuple
    defect: float
    defect_lower: float
    defect_estimate: float
    defect_status: str
    dropped_relation: str
    chain: dict
    bricard_residual: float
    self_check: float
    property_A: str
    genericity: dict
    n_good_samples: int
    H: dict
    note: str = ""


@dataclass(frozen=True)
class Certificate:
    verdict: str
    proof: Optional[str]
    reasons: tuple
    mode: str
    faces: str
    planarity: float
    n_positions: int
    n_vertices: int
    n_faces: int
    grid_shape: Optional[tuple]
    tol: float
    isometry: dict
    flexibility_defect: float
    flexibility_defect_lower: float
    theorem_3_2: dict
    submeshes: tuple
    arithmetic: str
    timings: dict = field(default_factory=dict)
    #: what a ``flexible`` or ``rigid`` verdict rests on: "defect" (the flexibility defect over a
    #: certified stretch), "theorem_3_2" (its premises, the defect's stretch being short),
    #: "straight_hinge_line", "vertex_stars" (no 3x3 submesh), "exact", "resultant" (the algebraic veto:
    #: H certifiably nonzero at the data's precision); "" when inconclusive
    basis: str = ""
    collisions: Optional[dict] = None     # algebra.collisions.CollisionReport.to_dict(), when asked for
    #: the size budget: {"n_submeshes": all, "certified": how many, "max_submeshes": the budget}; None when
    #: every submesh was certified
    budget: Optional[dict] = None
    #: the algebraic veto (algebra.certificate, "The algebraic veto"): {"precision", "precision_source",
    #: "rigid_submeshes", "submesh", "h_normalized_size", "h_margin", "defect_branch_upper",
    #: "defect_upper"} when it
    #: withheld a ``flexible`` the defect alone would give; None otherwise
    algebraic: Optional[dict] = None

    def to_dict(self) -> dict:
        d = asdict(self)
        return _jsonable(d)

    @property
    def is_flexible(self) -> bool:
        """True only for a ``flexible`` verdict (False does not mean rigid)."""
        return self.verdict == "flexible"

    def _repr_html_(self) -> str:
        """Jupyter: the summary, Theorem 3.2 and submesh tables (``algebra.report_html``)."""
        from .report_html import certificate_html
        return certificate_html(self)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        v = float(x)
        if np.isnan(v):
            return None
        if np.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


@dataclass(frozen=True)
class CertifyOptions:
    """Tolerances of a float certification (see ``algebra.tolerances``).

    tol : the flexibility defect (radians) accepted as flexible
    iso_tol : E_max below which positions count as mutually isometric
    planar_tol : face planarity below which faces count as planar
    data_tol : relative precision of the data for the genericity conditions
        and property (A); None: ``max(DATA_TOL_FLOOR, E_max)``
    length : chain arclength (radians) in each direction; None: from the data
    max_submeshes : at most this many 3x3 submeshes are certified (spread
        evenly over a larger mesh; ``algebra.tolerances.MAX_SUBMESHES``)
    """

    tol: float = DEFAULT_TOL
    iso_tol: float = DEFAULT_ISO_TOL
    planar_tol: float = DEFAULT_PLANAR_TOL
    data_tol: Optional[float] = None
    length: Any = None
    max_submeshes: int = MAX_SUBMESHES


@dataclass(frozen=True)
class FloatInput:
    """Checked float input and what every stage needs from it.

    P : (N, nV, 3) float64 positions; F : (nF, 4) int64 faces; grid_shape :
    as given; sub : ``algebra.submeshes.Submeshes``; iso :
    ``algebra.isometry.Isometry``; planarity : (nF,) max face planarity over
    the positions; faces_kind : 'planar' | 'skew'; order, order_note : the
    certified infinitesimal order of the samples (0, 1, 2) and why."""

    P: np.ndarray
    F: np.ndarray
    grid_shape: Optional[tuple]
    sub: Any
    iso: Any
    planarity: np.ndarray
    faces_kind: str
    order: int
    order_note: str

    @property
    def n_positions(self) -> int:
        return int(self.P.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.P.shape[1])

    def isometry_dict(self, iso_tol) -> dict:
        """The certificate's ``isometry`` entry."""
        return {"E_2": self.iso.E_2, "E_max": self.iso.E_max, "orientation_flips": self.iso.orientation_flips,
                "iso_tol": iso_tol}
