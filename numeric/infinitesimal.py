"""Infinitesimal flexions and their diagrams (paper 2.2.3, 2.3, 2.4).

- :func:`rigidity_matrix`: the linear map of (13),
  ``vdot -> <v_i - v_j, vdot_i - vdot_j>`` for all six vertex pairs of every
  face, as a sparse matrix; with ``rigid_faces=True`` (default) one more row per
  face, the derivative of the face volume (11).
- :func:`infinitesimal_flexibility`: the number of non-trivial infinitesimal
  flexions (nullity minus 6, Definition 2.4) by a rank-revealing SVD with the
  singular-value gap reported, and an orthonormal basis of them.
- :func:`first_order_rigidity`: a proof (up to a stated rounding bound) that a
  mesh has no non-trivial infinitesimal flexion: the 7th smallest singular
  value of (13), values only, against the SVD's error bound.
- :func:`face_motions`: ``c_f, cbar_f`` of (12) per face in least squares.
- :func:`velocity_diagrams`: the velocity, rotation and translation diagrams
  of an infinitesimal flexion with the checks of Props. 2.3 / 2.5.
- :func:`pair_diagrams`: middle mesh, difference diagram and the rotation
  diagram of (16) for two isometric positions, with the checks of Props. 2.7 /
  2.8.
- :func:`velocities_from_rotations`: the converse of Prop. 2.5, velocities (12)
  from a reciprocal-parallel rotation diagram.

Why the volume rows.  For a *planar* face the six rows of (13) have rank 5, not
6: moving one vertex normal to the face plane keeps all six distances to first
order without being a rigid motion of the face.  Counted with (13) alone, every
planar face admits such a spurious "twist" (measured: a generic planar 3 x 3
mesh shows 9 non-trivial "flexions", a generic planar 6 x 6 mesh 21).  The
derivative of (11) is non-zero on the twist and zero on rigid motions, so (13) plus these rows has exactly the
rigid-face motions (12) as infinitesimal flexions, for planar and skew faces
alike (for skew faces the row is a combination of the six others).  Pass
``rigid_faces=False`` for the plain matrix of (13).

Conventions: velocities ``Vdot`` are (nV, 3) like ``V``; flattened vectors are
``Vdot.ravel()`` (x, y, z of vertex 0, then vertex 1, ...).  The six pairs of a
face ``(q0, q1, q2, q3)`` are ordered (0,1), (0,2), (0,3), (1,2), (1,3), (2,3):
row ``6 f + k``; volume rows follow as rows ``6 nF + f``.  The check values of
the diagram records are dimensionless (relative to the scales stated there);
exact data gives rounding-level values.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import MeshError
from .face_geometry import FACE_PAIRS
from .linkage import interior_edges
from .mesh import validate_faces
from .tolerances import EIGSH_SHIFT_RELATIVE, INFINITESIMAL_RANK_TOL, RIGIDITY_DENSE_COLUMNS, RIGIDITY_SVD_SAFETY

__all__ = ["rigidity_matrix", "InfinitesimalFlexibility", "infinitesimal_flexibility",
           "FirstOrderRigidity", "first_order_rigidity", "RIGIDITY_SVD_SAFETY", "RIGIDITY_DENSE_COLUMNS",
           "trivial_flexions", "face_motions", "DiagramChecks", "Diagrams", "velocity_diagrams", "PairDiagrams",
           "pair_diagrams", "velocities_from_rotations"]

def _check(V, F, name="V"):
    try:
        V = np.asarray(V, dtype=np.float64)
    except (TypeError, ValueError):
        raise MeshError(f"{name} is not a numeric array") from None
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"{name} must have shape (nV, 3), got {V.shape}")
    if not np.all(np.isfinite(V)):
        raise MeshError(f"{name} contains NaN or inf")
    return V, validate_faces(F, V.shape[0])


def _check_like(X, V, name):
    try:
        X = np.asarray(X, dtype=np.float64)
    except (TypeError, ValueError):
        raise MeshError(f"{name} is not a numeric array") from None
    if X.shape != V.shape:
        raise MeshError(f"{name} must have the shape of V {V.shape}, got {X.shape}")
    if not np.all(np.isfinite(X)):
        raise MeshError(f"{name} contains NaN or inf")
    return X


def _volume_gradients(Q):
    """d det(q1-q0, q2-q0, q3-q0) / d q_k for faces Q (nF, 4, 3): (nF, 4, 3)."""
    a, b, c = Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 0]
    g1, g2, g3 = np.cross(b, c), np.cross(c, a), np.cross(a, b)
    return np.stack([-(g1 + g2 + g3), g1, g2, g3], axis=1)


def rigidity_matrix(V, F, *, rigid_faces: bool = True, normalized: bool = False) -> sp.csr_matrix:
    """The rigidity matrix of (13), sparse.

    V : (nV, 3) float; F : (nF, 4) int.  Returns ``R`` (6 nF [+ nF], 3 nV) csr:
    ``(R @ Vdot.ravel())[6 f + k] = <v_i - v_j, vdot_i - vdot_j>`` for the k-th
    pair (i, j) of face f (numeric.face_geometry.FACE_PAIRS: the edges 01, 12,
    23, 30, then the diagonals 02, 13); with ``rigid_faces`` the rows ``6 nF + f`` are the
    gradient of the volume (11) of face f (module docstring).
    ``normalized=True`` scales every row to unit length (same null space; what
    the rank decision uses).
    """
    V, F = _check(V, F)
    nF, nV = F.shape[0], V.shape[0]
    i, j, d = _pairs(V, F)
    rows = np.arange(6 * nF)
    if normalized:
        d = d / (np.sqrt(2.0) * np.linalg.norm(d, axis=1, keepdims=True))
    r = np.concatenate([np.repeat(rows, 3), np.repeat(rows, 3)])
    c = np.concatenate([(3 * i[:, None] + np.arange(3)).ravel(), (3 * j[:, None] + np.arange(3)).ravel()])
    v = np.concatenate([d.ravel(), -d.ravel()])
    shape = (6 * nF, 3 * nV)
    if rigid_faces:
        G = _volume_gradients(V[F])                          # (nF, 4, 3)
        if normalized:
            G = G / np.linalg.norm(G.reshape(nF, 12), axis=1)[:, None, None]
        vr = np.repeat(6 * nF + np.arange(nF), 12)
        vc = (3 * F[:, :, None] + np.arange(3)).ravel()
        r = np.concatenate([r, vr])
        c = np.concatenate([c, vc])
        v = np.concatenate([v, G.ravel()])
        shape = (7 * nF, 3 * nV)
    return sp.csr_matrix((v, (r, c)), shape=shape)


def _pairs(V: np.ndarray, F: np.ndarray):
    """``(i, j, v_i - v_j)`` of every face's six vertex pairs (numeric.face_geometry.FACE_PAIRS order): the
    pair rows of (13), shared by :func:`rigidity_matrix` and :func:`_pair_rows_dense`."""
    i = F[:, FACE_PAIRS[:, 0]].ravel()
    j = F[:, FACE_PAIRS[:, 1]].ravel()
    return i, j, V[i] - V[j]                                     # (6 nF, 3)


def _pair_rows_dense(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``rigidity_matrix(V, F, rigid_faces=False).toarray()`` for checked ``V, F``, written
    straight into the dense array: the same entries (``0.0 + (+-(v_i - v_j))``, as ``toarray`` adds them
    to zeros, so a zero coordinate difference is +0.0 there too; no two of them share a position --
    ``i != j`` in a face, validate_faces -- so the sparse matrix sums nothing), without
    checking the mesh a second time nor building the CSR matrix (r20b11: 1.2 -> 0.1 ms of
    :func:`first_order_rigidity`'s overhead on 20b's 576 x 363, called 12 times per solve;
    tests/test_rigidity_r20b11.py compares it with the sparse route bit for bit)."""
    nF, nV = F.shape[0], V.shape[0]
    i, j, d = _pairs(V, F)
    R = np.zeros((6 * nF, 3 * nV))
    rows = np.arange(6 * nF)[:, None]
    cols = np.arange(3)[None, :]
    R[rows, 3 * i[:, None] + cols] = 0.0 + d                     # 0.0 + v: what toarray writes (a
    R[rows, 3 * j[:, None] + cols] = 0.0 - d                     # zero entry +0.0, as the SVD saw it)
    return R


def trivial_flexions(V) -> np.ndarray:
    """Orthonormal basis (6, nV, 3) of the trivial flexions ``c x v_i + cbar``."""
    V = np.asarray(V, dtype=np.float64)
    ctr = V - V.mean(axis=0)
    B = [np.broadcast_to(np.eye(3)[k], V.shape) for k in range(3)]
    B += [np.cross(np.eye(3)[k], ctr) for k in range(3)]
    M = np.stack([b.ravel() for b in B], axis=1)
    Q, _ = np.linalg.qr(M)
    return Q.T.reshape(6, -1, 3)


@dataclass(frozen=True)
class InfinitesimalFlexibility:
    """Result of :func:`infinitesimal_flexibility`.

    n_nontrivial : nullity - 6, the number of independent non-trivial
        infinitesimal flexions (Definition 2.4; rigid faces if ``rigid_faces``).
    nullity : number of singular values at or below ``threshold``.
    singular_values : the smallest singular values found, ascending (of the
        row-normalised matrix; zeros padded when it has fewer rows than columns).
    threshold : ``tol * sigma_max`` used for the rank decision.
    gap : first singular value above the threshold over the last one at or
        below it (``inf`` if that is exactly 0): the larger, the clearer.
    basis : (n_nontrivial, nV, 3) orthonormal non-trivial flexions, orthogonal
        to the trivial ones.
    method : "dense_svd" or "sparse_eigsh"; rigid_faces : as requested.
    """

    n_nontrivial: int
    nullity: int
    singular_values: np.ndarray
    threshold: float
    gap: float
    basis: np.ndarray
    method: str
    rigid_faces: bool


def infinitesimal_flexibility(V, F, *, rigid_faces: bool = True, tol: float = INFINITESIMAL_RANK_TOL,
                              method: str = "auto", dense_limit: int = 900) -> InfinitesimalFlexibility:
    """Count the non-trivial infinitesimal flexions of a mesh (paper 2.3).

    Rank-revealing on the row-normalised :func:`rigidity_matrix`:
    ``method="dense_svd"`` (default up to ``dense_limit`` columns = 3 nV;
    about 2 s at 1323 columns on 2 cores) is a full SVD; ``"sparse_eigsh"`` takes the eigenvectors
    of the smallest eigenvalues of ``R^T R`` by shift-invert Lanczos (16 at first,
    doubled until one exceeds the threshold) and refines them by a
    Rayleigh-Ritz step with ``R`` itself (an SVD of ``R X``), so the reported
    values are upper bounds on the smallest singular values, resolved to
    rounding.  A singular value counts as zero when it is at most
    ``tol * sigma_max``; the gap around that cut is reported so the caller can
    see how clear the decision is.
    """
    V, F = _check(V, F)
    tol = float(tol)
    if not np.isfinite(tol) or not 0 < tol < 1:
        raise MeshError(f"tol must lie in (0, 1), got {tol}")
    if method not in ("auto", "dense_svd", "sparse_eigsh"):
        raise MeshError(f"method must be 'auto', 'dense_svd' or 'sparse_eigsh', got {method!r}")
    R = rigidity_matrix(V, F, rigid_faces=rigid_faces, normalized=True)
    n = R.shape[1]
    if method == "auto":
        method = "dense_svd" if n <= dense_limit else "sparse_eigsh"
    if method == "dense_svd":
        # the whole right singular basis; the left one (unused) only as wide as needed: for a tall R
        # LAPACK's gesdd takes the same path to s and Vt with JOBZ='S' as with 'A' (the same bits,
        # tests/test_infinitesimal_pos10.py) without forming the m x m U (20b's 672 x 363: 62 -> 50 ms)
        _, s, Vt = np.linalg.svd(R.toarray(), full_matrices=R.shape[0] < R.shape[1])
        s = np.concatenate([s, np.zeros(n - s.size)])[::-1]       # ascending, length n
        vecs = Vt[::-1].T
        thr = tol * s[-1]
    else:
        A = (R.T @ R).tocsc()
        smax2 = spla.eigsh(A, k=1, which="LA", return_eigenvectors=False)[0]
        thr = tol * np.sqrt(smax2)
        k = min(n - 1, 16)
        while True:
            _, X = spla.eigsh(A, k=k, sigma=-EIGSH_SHIFT_RELATIVE * smax2, which="LM")
            # Rayleigh-Ritz with R itself: singular values of R X (upper bounds on
            # those of R, resolved to rounding rather than to sqrt(rounding))
            _, s, Wt = np.linalg.svd(R @ X, full_matrices=False)
            s, vecs = s[::-1], X @ Wt[::-1].T
            if s[-1] > thr or k >= n - 1:
                break
            k = min(n - 1, 2 * k)
    null = int(np.sum(s <= thr))
    above = s[null] if null < s.size else np.inf
    below = s[null - 1] if null > 0 else 0.0
    gap = float(np.inf if below == 0 else above / below)
    N = vecs[:, :null]
    T = trivial_flexions(V).reshape(6, -1).T
    P = N - T @ (T.T @ N)
    k = max(null - 6, 0)
    if k:
        U, _, _ = np.linalg.svd(P, full_matrices=False)
        basis = U[:, :k].T.reshape(k, -1, 3)
    else:
        basis = np.zeros((0,) + V.shape)
    return InfinitesimalFlexibility(n_nontrivial=null - 6, nullity=null,
                                    singular_values=s[:min(s.size, null + 6)].copy(), threshold=float(thr),
                                    gap=gap, basis=basis, method=method, rigid_faces=rigid_faces)


@dataclass(frozen=True)
class FirstOrderRigidity:
    """Result of :func:`first_order_rigidity` (one mesh).

    rigid : True only when proved: ``sigma > RIGIDITY_SVD_SAFETY * bound``, so the
        exact 7th smallest singular value of (13) at the given float coordinates is
        positive and the only infinitesimal flexions are the 6 trivial ones
        (Definition 2.4).  False means "not proved" (flexible, or undecided).
    sigma : the computed 7th smallest singular value of the pair rows of (13)
        (not normalised: the matrix ``c_fl,1 = R vdot`` of (15) uses).
    sigma_max : the largest one.  bound : the rounding bound on ``sigma``.
    checked : False when the mesh has more than RIGIDITY_DENSE_COLUMNS columns.
    """

    rigid: bool
    sigma: float
    sigma_max: float
    bound: float
    checked: bool = True

    def summary(self) -> str:
        if not self.checked:
            return "first-order rigidity not checked (mesh above the dense SVD limit)"
        return (f"sigma_7 of (13) {self.sigma:.1e} {'>' if self.rigid else '<='} {RIGIDITY_SVD_SAFETY:g} x "
                f"rounding bound {self.bound:.1e} (sigma_max {self.sigma_max:.1e})")


def first_order_rigidity(V, F) -> FirstOrderRigidity:
    """Prove that ``(V, F)`` has no non-trivial infinitesimal flexion (2.3, Definition 2.4).

    ``R`` = the pair rows of :func:`rigidity_matrix` (13) (no volume rows, not
    normalised), ``m x n`` with ``n = 3 |V|``; its null space holds the 6 trivial
    flexions, so the mesh is first-order rigid iff the 7th smallest singular value
    ``sigma_7`` (ascending, zeros padded when ``m < n``) of the exact ``R(V)`` is
    positive.  Bound on the computed ``sigma_7``: forming ``R`` rounds each entry
    ``v_i - v_j`` by at most ``eps`` relative (``||dR||_F <= eps ||R||_F``), and
    LAPACK's SVD (numpy.linalg.svd, gesdd) returns singular values within
    ``p(m, n) eps sigma_max`` of those of the matrix it was given (LAPACK Users'
    Guide 4.9; ``p`` "a modestly growing function", taken as ``max(m, n)``), so by
    Weyl's inequality the exact ``sigma_7 >= computed - bound`` with ``bound =
    max(m, n) eps sigma_max + eps ||R||_F``; ``rigid`` asks ``computed >
    RIGIDITY_SVD_SAFETY * bound``.  Without the volume rows (11) a planar face's
    twist counts as a flexion, so a planar-faced mesh is never called rigid here
    (conservative: with them the null space can only be smaller).

    This is a statement about the given coordinates only: a first-order rigid mesh
    may still have approximate flexions (``sigma_7`` small) and nearby flexible
    meshes.  Values only (no singular vectors); meshes above
    RIGIDITY_DENSE_COLUMNS columns are not decided.
    """
    V, F = _check(V, F)
    n = 3 * V.shape[0]
    if n > RIGIDITY_DENSE_COLUMNS:
        return FirstOrderRigidity(False, float("nan"), float("nan"), float("nan"), checked=False)
    R = _pair_rows_dense(V, F)
    m = R.shape[0]
    s = np.linalg.svd(R, compute_uv=False)                          # descending, min(m, n) values
    asc = np.concatenate([np.zeros(max(n - s.size, 0)), s[::-1]])
    eps = np.finfo(np.float64).eps
    smax = float(s[0]) if s.size else 0.0
    bound = max(m, n) * eps * smax + eps * float(np.linalg.norm(R))
    sigma = float(asc[6]) if n > 6 else 0.0
    return FirstOrderRigidity(rigid=bool(sigma > RIGIDITY_SVD_SAFETY * bound), sigma=sigma, sigma_max=smax,
                              bound=float(bound))


def face_motions(V, F, Vdot):
    """Per-face ``c_f, cbar_f`` of (12), ``vdot_i = c_f x v_i + cbar_f``, in least squares.

    V, Vdot : (nV, 3); F : (nF, 4).  Returns ``c`` (nF, 3), ``cbar`` (nF, 3)
    and ``residual`` (nF,) = max over the face's vertices of
    ``|vdot_i - c_f x v_i - cbar_f|``.  Vectorised: with ``r_i = v_i - m_f``
    (centroid ``m_f``) the normal equations decouple into
    ``(sum |r|^2 I - r r^T) c = sum r x (vdot - mean vdot)``.
    """
    V, F = _check(V, F)
    Vdot = _check_like(Vdot, V, "Vdot")
    Q = V[F]
    W = Vdot[F]
    m = Q.mean(axis=1, keepdims=True)
    r = Q - m
    g = W - W.mean(axis=1, keepdims=True)
    M = np.sum(r * r, axis=(1, 2))[:, None, None] * np.eye(3) - np.einsum("fki,fkj->fij", r, r)
    rhs = np.sum(np.cross(r, g), axis=1)
    c = np.linalg.solve(M, rhs[..., None])[..., 0]
    d = W.mean(axis=1)
    cbar = d - np.cross(c, m[:, 0])
    fit = np.cross(c[:, None, :], Q) + cbar[:, None, :]
    residual = np.max(np.linalg.norm(W - fit, axis=2), axis=1)
    return c, cbar, residual


def _pair_scale(V, F, X):
    """Largest |x_i - x_j| over vertex pairs in a face (1 if all vanish)."""
    d = X[F[:, FACE_PAIRS[:, 0]]] - X[F[:, FACE_PAIRS[:, 1]]]
    s = float(np.max(np.linalg.norm(d, axis=-1)))
    return s if s > 0 else 1.0


def _diagram_checks(V, F, X, c, residual):
    """Checks shared by Props. 2.3/2.5 and 2.7 for a mesh V and its velocity/difference diagram X."""
    S = _pair_scale(V, F, X)
    dv = V[F[:, FACE_PAIRS[:, 0]]] - V[F[:, FACE_PAIRS[:, 1]]]            # (nF, 6, 3)
    dx = X[F[:, FACE_PAIRS[:, 0]]] - X[F[:, FACE_PAIRS[:, 1]]]
    orth = np.abs(np.sum(dv * dx, axis=-1)) / (np.linalg.norm(dv, axis=-1) * S)
    Q = X[F]
    vol = np.linalg.det(np.stack([Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 0]], axis=-1))
    cmax = float(np.max(np.linalg.norm(c, axis=1)))
    cmax = cmax if cmax > 0 else 1.0
    normal = np.abs(np.einsum("fi,fki->fk", c, dx)) / (cmax * S)
    E, f, g = interior_edges(F)
    e = V[E[:, 1]] - V[E[:, 0]]
    rp = np.linalg.norm(np.cross(c[f] - c[g], e), axis=1) / (cmax * np.linalg.norm(e, axis=1))
    return DiagramChecks(fit_residual=float(np.max(residual)) / S,
                         orthogonality=float(np.max(orth)),
                         planarity=float(np.max(np.abs(vol))) / S ** 3,
                         normal_alignment=float(np.max(normal)),
                         reciprocal_parallel=float(np.max(rp, initial=0.0)))


@dataclass(frozen=True)
class DiagramChecks:
    """The checks of Props. 2.3 / 2.5 / 2.7, dimensionless (rounding for exact data).

    With a mesh ``v`` and its velocity (or difference) diagram ``x``, and S the
    largest ``|x_i - x_j|`` over vertex pairs in a face:

    fit_residual : max ``|x_i - c_f x v_i - cbar_f|`` / S ((12) resp. (16) holds).
    orthogonality : max ``|<v_i - v_j, x_i - x_j>| / (|v_i - v_j| S)`` ((13)).
    planarity : max |volume (11) of a face of the diagram x| / S^3 (planar faces).
    normal_alignment : max ``|<c_f, x_i - x_j>| / (max|c| S)``: c_f is normal
        to the diagram's face f ((14)).
    reciprocal_parallel : max over interior edges ``v_a v_b`` of faces f, g of
        ``|(c_f - c_g) x (v_b - v_a)| / (max|c| |v_b - v_a|)``.
    """

    fit_residual: float
    orthogonality: float
    planarity: float
    normal_alignment: float
    reciprocal_parallel: float


@dataclass(frozen=True)
class Diagrams:
    """Velocity, rotation and translation diagrams of an infinitesimal flexion (Props. 2.3, 2.5).

    velocity : (nV, 3) the velocity diagram's vertices ``vdot_i`` (faces as F).
    c : (nF, 3) the rotation diagram (one vertex per face, the dual mesh);
    cbar : (nF, 3) the translation diagram; checks : :class:`DiagramChecks`.
    """

    velocity: np.ndarray
    c: np.ndarray
    cbar: np.ndarray
    checks: DiagramChecks


def velocity_diagrams(V, F, Vdot) -> Diagrams:
    """Diagrams of velocities ``Vdot`` (nV, 3) of the mesh ``V, F`` with the checks of Prop. 2.3/2.5."""
    V, F = _check(V, F)
    Vdot = _check_like(Vdot, V, "Vdot")
    c, cbar, res = face_motions(V, F, Vdot)
    return Diagrams(velocity=Vdot.copy(), c=c, cbar=cbar, checks=_diagram_checks(V, F, Vdot, c, res))


@dataclass(frozen=True)
class PairDiagrams:
    """Prop. 2.7 for two isometric positions ``V1, V2``.

    middle : (nV, 3) ``(v1 + v2) / 2``; difference : (nV, 3) ``v2 - v1``;
    c, cbar : (nF, 3) of (16), ``dv_i = cbar_f + c_f x v_avg_i`` (for a face
    turned by angle theta about the unit axis a, ``c_f = 2 tan(theta/2) a``).
    checks : :class:`DiagramChecks` with the middle mesh for the mesh and the
    difference diagram for x.  middle_planarity : max |volume (11)| of a
    middle-mesh face over the cube of its mean edge (Prop. 2.8: 0 when both
    positions have planar faces).
    """

    middle: np.ndarray
    difference: np.ndarray
    c: np.ndarray
    cbar: np.ndarray
    checks: DiagramChecks
    middle_planarity: float


def pair_diagrams(V1, V2, F) -> PairDiagrams:
    """Middle mesh, difference diagram and rotation diagram of an isometric pair (2.4, (16))."""
    V1, F = _check(V1, F, "V1")
    V2 = _check_like(V2, V1, "V2")
    mid = 0.5 * (V1 + V2)
    dif = V2 - V1
    c, cbar, res = face_motions(mid, F, dif)
    Q = mid[F]
    edge = np.mean(np.linalg.norm(np.roll(Q, -1, axis=1) - Q, axis=2), axis=1)
    vol = np.linalg.det(np.stack([Q[:, 1] - Q[:, 0], Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 0]], axis=-1))
    return PairDiagrams(middle=mid, difference=dif, c=c, cbar=cbar,
                        middle_planarity=float(np.max(np.abs(vol) / edge ** 3)),
                        checks=_diagram_checks(mid, F, dif, c, res))


def velocities_from_rotations(V, F, c, face: int = 0):
    """Converse of Prop. 2.5: velocities (12) from a rotation diagram ``c`` (nF, 3).

    Across an interior edge of faces f, g through ``v_a``: ``cbar_g - cbar_f =
    (c_f - c_g) x v_a``, consistent along the edge iff ``c_f - c_g`` is parallel
    to it (reciprocal-parallel).  Solves for ``cbar`` in least squares (sparse
    LSQR) with ``cbar`` of ``face`` fixed to 0, then ``vdot_i`` = mean over the
    faces at i of ``c_f x v_i + cbar_f``.  Returns ``Vdot`` (nV, 3) and the
    consistency residual: max over faces and vertices of
    ``|c_f x v_i + cbar_f - vdot_i|`` relative to max ``|vdot|`` (rounding iff
    ``c`` is a nondegenerate reciprocal-parallel mesh and the mesh simply
    connected).  The normal equations (a Laplacian of the dual graph, gauge
    fixed) are solved by a sparse LU.
    """
    V, F = _check(V, F)
    nF = F.shape[0]
    c = np.asarray(c, dtype=np.float64)
    if c.shape != (nF, 3) or not np.all(np.isfinite(c)):
        raise MeshError(f"c must be finite with shape ({nF}, 3), got {c.shape}")
    if not 0 <= face < nF:
        raise MeshError(f"face must be in 0..{nF - 1}, got {face}")
    E, f, g = interior_edges(F)
    rhs = np.concatenate([np.cross(c[f] - c[g], V[E[:, 0]]).ravel(), np.zeros(3)])
    m = E.shape[0]
    rows = np.concatenate([np.arange(3 * m), np.arange(3 * m), 3 * m + np.arange(3)])
    cols = np.concatenate([(3 * g[:, None] + np.arange(3)).ravel(), (3 * f[:, None] + np.arange(3)).ravel(),
                           3 * face + np.arange(3)])
    vals = np.concatenate([np.ones(3 * m), -np.ones(3 * m), np.ones(3)])
    A = sp.csr_matrix((vals, (rows, cols)), shape=(3 * m + 3, 3 * nF))
    cbar = spla.spsolve((A.T @ A).tocsc(), A.T @ rhs).reshape(nF, 3)
    pred = np.cross(c[:, None, :], V[F]) + cbar[:, None, :]            # (nF, 4, 3)
    acc = np.zeros_like(V)
    cnt = np.zeros(V.shape[0])
    np.add.at(acc, F.ravel(), pred.reshape(-1, 3))
    np.add.at(cnt, F.ravel(), 1.0)
    Vdot = acc / np.maximum(cnt, 1.0)[:, None]
    scale = float(np.max(np.linalg.norm(Vdot, axis=1)))
    res = float(np.max(np.linalg.norm(pred - Vdot[F], axis=2))) / (scale if scale > 0 else 1.0)
    return Vdot, res
