"""Conjugate cross fields for planar-quad remeshing, per face (paper 3.2.2, (26)).

Given the checkerboard second fundamental forms ``Lambda_f`` of ``M`` and
``Lambda_f'`` of ``M'`` (3.2.1), both in the coordinates of the basis (22) (a
checkerboard isometry carries ``b1, b2`` to ``b1', b2'`` rigidly, so one
coordinate vector names corresponding tangent vectors of f and f'), we look for
``t, tbar`` with ``Pi_f(t, tbar) = Pi_f'(t, tbar) = 0``  (26).  Following the
paper, solve ``det(lambda Lambda_f + mu Lambda_f') = 0``: a homogeneous quadratic
``a lambda^2 + b lambda mu + c mu^2`` with ``a = det Lambda_f``,
``c = det Lambda_f'`` and ``b = L11 L'22 + L22 L'11 - 2 L12 L'12``.  Its two real
roots give singular matrices whose kernels are t and tbar (each kernel vector
is conjugate to the other w.r.t. both forms).  Per face the outcome is

- ``OK``: discriminant ``b^2 - 4ac > 0``, two real roots;
- ``COMPLEX``: ``b^2 - 4ac < 0``: no real conjugate pair exists (negative
  curvature without the condition of Prop. 2.8; the paper's "quadratic equation
  with only complex solutions", 4.1).  The catenoid / helicoid pair is such a
  case on every face: the associated family's forms span a pencil without a
  singular real member;
- ``DEGENERATE``: discriminant zero to ``DISCRIMINANT_TOL`` (relative), or a
  form (25) that determines nothing (flat face): the pair is not unique.

The discriminant is compared relative to ``|Lambda_f|^2 |Lambda_f'|^2``.
Faces OK by status but where either form has ``grid_conjugacy`` below
``GRID_CONJUGACY_WARN`` (the sampling grid is nearly conjugate there, so (25)
is ill-conditioned, see ``fundamental_form``) are listed by ``ill_conditioned``
and named in :meth:`CrossField.message`: their field may be far off.
The optimisation of 3.2.2 for faces that are not OK is not implemented (see
notes/remesh.md).  Written with numpy: a 2x2 pencil per face needs no library
(scipy.linalg.eig(A, B) per face would do the same one face at a time, and
fails on singular B).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fundamental_form import SecondForm, checkerboard_second_form
from .pairs import SurfacePair

__all__ = ["CrossField", "conjugate_cross_field", "skew_cross_field", "gram_form", "OK", "COMPLEX", "DEGENERATE", "DISCRIMINANT_TOL",
           "GRID_CONJUGACY_WARN"]

OK, COMPLEX, DEGENERATE = 0, 1, 2
_STATUS_NAMES = {OK: "ok", COMPLEX: "complex", DEGENERATE: "degenerate"}
DISCRIMINANT_TOL = 1e-10  # |b^2 - 4ac| / (|Lambda|^2 |Lambda'|^2) below this: repeated root
# Below this grid_conjugacy a face's field is called unreliable.  A heuristic, not a bound: the
# error is about (O(h^2) inside, O(h) on the boundary) / grid_conjugacy.  Measured (sphere and its
# c = 1.2 deformation, grid turned 0.5 rad, interior faces, sin of the angle to the exact field):
# conjugacy < 0.01: 0.43 / 0.44 / 0.44 at 9 / 17 / 33 vertices a side; 0.05-0.2: 0.043 / 0.012 / 0.003.
GRID_CONJUGACY_WARN = 0.05


@dataclass(frozen=True)
class CrossField:
    """Per-face conjugate pair (26).

    t, tbar : (nF, 2) coordinates in the basis (22), scaled to unit length in M
    (nan where status != OK); vectors, vectors_bar : (nF, 3) the same on M;
    status : (nF,) int (OK, COMPLEX, DEGENERATE); discriminant : (nF,) relative;
    form, form_prime : the :class:`SecondForm` of M and M'.
    """

    t: np.ndarray
    tbar: np.ndarray
    vectors: np.ndarray
    vectors_bar: np.ndarray
    status: np.ndarray
    discriminant: np.ndarray
    form: SecondForm
    form_prime: SecondForm

    @property
    def solvable(self) -> bool:
        return bool(np.all(self.status == OK))

    @property
    def ill_conditioned(self) -> np.ndarray:
        """(nF,) bool: OK faces where a form's grid_conjugacy < GRID_CONJUGACY_WARN."""
        conj = np.minimum(self.form.grid_conjugacy, self.form_prime.grid_conjugacy)
        return (self.status == OK) & (conj < GRID_CONJUGACY_WARN)

    def faces_with(self, status: int) -> np.ndarray:
        return np.flatnonzero(self.status == status)

    def conjugacy_residual(self) -> np.ndarray:
        """(nF, 2) ``|Pi(t, tbar)| / (|Lambda| |t| |tbar|)`` on M and M' (nan where not OK)."""
        out = []
        for form in (self.form, self.form_prime):
            num = np.abs(form.evaluate(self.t, self.tbar))
            den = (np.linalg.norm(form.Lambda.reshape(-1, 4), axis=1)
                   * np.linalg.norm(self.t, axis=1) * np.linalg.norm(self.tbar, axis=1))
            out.append(num / den)
        return np.stack(out, axis=1)

    def message(self) -> str:
        """One line naming the faces without a real conjugate pair, and the OK faces
        where (25) is ill-conditioned ('' when neither)."""
        parts = []
        for status, why in ((COMPLEX, "no real solution of det(lambda Lambda_f + mu Lambda_f') = 0 "
                                      "(negative curvature without Prop. 2.8's condition)"),
                            (DEGENERATE, "the conjugate pair is not determined (repeated root or flat face)")):
            faces = self.faces_with(status)
            if faces.size:
                parts.append(f"{faces.size} of {self.status.size} faces: {why}: faces {_ranges(faces)}")
        ill = np.flatnonzero(self.ill_conditioned)
        if ill.size:
            parts.append(f"{ill.size} of {self.status.size} faces: the sampling grid is nearly conjugate, "
                         f"(25) is ill-conditioned and the field unreliable: faces {_ranges(ill)}")
        return "; ".join(parts)


def _ranges(idx: np.ndarray) -> str:
    """'0-3, 7, 9-10' for sorted indices."""
    out, start = [], idx[0]
    for a, b in zip(idx, np.append(idx[1:], -2)):
        if b != a + 1:
            out.append(f"{start}" if start == a else f"{start}-{a}")
            start = b
    return ", ".join(out)


def _kernel(M: np.ndarray) -> np.ndarray:
    """A kernel vector of each singular symmetric 2x2 matrix (nF, 2, 2), from its larger row."""
    row0 = np.stack([-M[:, 0, 1], M[:, 0, 0]], axis=1)
    row1 = np.stack([-M[:, 1, 1], M[:, 1, 0]], axis=1)
    use0 = np.linalg.norm(row0, axis=1) >= np.linalg.norm(row1, axis=1)
    return np.where(use0[:, None], row0, row1)


def _unit_in_mesh(coords, basis):
    vec = np.einsum("fi,fik->fk", coords, basis)
    norm = np.linalg.norm(vec, axis=1)
    norm[norm == 0] = np.nan  # faces that are not OK; overwritten with nan by the caller
    return coords / norm[:, None], vec / norm[:, None]


def _pencil(LA: np.ndarray, LB: np.ndarray):
    """Real roots of ``det(lambda LA + mu LB) = 0`` per face (LA, LB : (nF, 2, 2)
    symmetric) and the kernels of the two singular members: ``(k0, k1, status,
    disc)`` with k0, k1 (nF, 2) coordinates (unnormalised; garbage where not OK)."""
    a, c = np.linalg.det(LA), np.linalg.det(LB)
    b = LA[:, 0, 0] * LB[:, 1, 1] + LA[:, 1, 1] * LB[:, 0, 0] - 2 * LA[:, 0, 1] * LB[:, 0, 1]
    scale = (np.linalg.norm(LA.reshape(-1, 4), axis=1) * np.linalg.norm(LB.reshape(-1, 4), axis=1)) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = (b * b - 4 * a * c) / scale
    status = np.where(disc > DISCRIMINANT_TOL, OK, np.where(disc < -DISCRIMINANT_TOL, COMPLEX, DEGENERATE))
    status[~np.isfinite(disc)] = DEGENERATE
    ok = status == OK
    # stable roots (lambda : mu) = (q : a) and (c : q) with q = -(b + sign(b) sqrt(D)) / 2
    sq = np.sqrt(np.where(ok, b * b - 4 * a * c, 0.0))
    q = -0.5 * (b + np.where(b >= 0, 1.0, -1.0) * sq)
    vecs = []
    for lam, mu in ((q, a), (c, q)):
        M = lam[:, None, None] * LA + mu[:, None, None] * LB
        vecs.append(_kernel(M))
    return vecs[0], vecs[1], status, disc


def _field(A: SecondForm, B: SecondForm, LA, LB, degenerate) -> CrossField:
    k0, k1, status, disc = _pencil(LA, LB)
    status[degenerate] = DEGENERATE
    ok = status == OK
    t, tv = _unit_in_mesh(k0, A.basis)
    tb, tbv = _unit_in_mesh(k1, A.basis)
    for arr in (t, tv, tb, tbv):
        arr[~ok] = np.nan
    return CrossField(t, tb, tv, tbv, status, disc, A, B)


def conjugate_cross_field(pair: SurfacePair) -> CrossField:
    """Solve (26) per face of ``pair`` by the pencil ``det(lambda Lambda_f + mu Lambda_f') = 0``.

    Never raises for unsolvable faces: see ``status`` and :meth:`CrossField.message`.
    """
    A = checkerboard_second_form(pair.V0, pair.F)
    B = checkerboard_second_form(pair.V1, pair.F)
    return _field(A, B, A.Lambda, B.Lambda, A.degenerate | B.degenerate)


def gram_form(form: SecondForm) -> SecondForm:
    """The inner product of M in the coordinates of the basis (22), as a
    :class:`SecondForm` whose ``Lambda`` is the Gram matrix ``[<b_i, b_j>]``
    (the first constraint of (27), ``<t, tbar> = 0``)."""
    G = np.einsum("fik,fjk->fij", form.basis, form.basis)
    return SecondForm(form.basis, form.normals, form.r, form.alpha, form.beta, G, form.one_sided,
                      np.ones(G.shape[0]), np.zeros(G.shape[0], dtype=bool))


def skew_cross_field(pair: SurfacePair) -> CrossField:
    """The skew case (3.3, (27)): ``<t, tbar> = 0`` on M (``pair.V0``, Phi_1) and
    ``Pi'(t, tbar) = 0`` on the difference mesh ``Phi' = Phi_2 - Phi_1`` (vertex-wise).

    The basis (22) of Phi' is the difference of the bases of Phi_2 and Phi_1, so one
    coordinate vector names corresponding tangent vectors of f and f' (the linear map
    of 3.3).  The pencil ``det(lambda G_f + mu Lambda_f') = 0`` with the Gram matrix
    ``G_f`` (positive definite) has real roots on every face where ``Lambda_f'`` is not
    a multiple of ``G_f`` (3.3: "always solvable"); those faces and faces where the
    difference mesh's form (25) degenerates are DEGENERATE.  The returned field's
    ``form`` is the Gram form of M (:func:`gram_form`), ``form_prime`` the difference
    mesh's; the vectors are unit length on M.  Raises MeshError when a face of the
    difference mesh has a degenerate inscribed parallelogram (M' = M there).
    """
    A = checkerboard_second_form(pair.V0, pair.F)
    D = checkerboard_second_form(pair.V1 - pair.V0, pair.F)
    G = gram_form(A)
    # the difference mesh's basis is b(V1) - b(V0): coordinates refer to M's basis, as (27) asks
    return _field(G, D, G.Lambda, D.Lambda, D.degenerate)
