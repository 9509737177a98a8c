"""The optimisation scenarios of 3.1: isometry plus infinitesimal flexibility.

- :func:`flexion_derivatives` -- "Initialize derivatives for a fixed mesh": the
  vertices are fixed and derivatives up to order k are found that fulfil (15)
  in the least-squares sense, minimising ``E_flex,k`` of (21).  For k = 1 the
  constraints are linear and the minimiser is exact (smallest singular vector
  of the matrix of (13) with the rows of (18)); for k = 2 by LM, initialised
  from vertex normals as the paper does.
- :func:`make_flexible` -- "Optimization of one or more meshes": one mesh made
  k-th order infinitesimally flexible while staying close to a reference,
  minimising ``E_geom(M) + E_flex,k(M)``.
- :func:`isometric_flexible_pair` -- a pair M, M' made isometric and both
  infinitesimally flexible, minimising
  ``E_iso(M, M') + E_geom(M) + E_flex,k(M) + E_flex,k(M')`` (the bistable
  pairs of Fig. 9).

Scale: every function works on the mesh scaled to mean edge length 1 (the
weights of Table 1 assume terms "of the same order of magnitude", sec. 5) and
returns results in the input's units.  Velocities and accelerations are scaled
with the positions, so ``v(t) = v + t \\dot v + t^2/2 \\ddot v`` (3.5.1) holds in
input units; the normalisation (17) holds in the scaled units.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import scipy.sparse.linalg as spla

from .admissible import ADMISSIBLE_FRACTION, non_degenerate
from .energies import Weights, e_flex, e_geom, e_iso
from .errors import MeshError
from .face_geometry import face_pairs, mean_edge_length
from .lm import LMOptions, LMResult, levenberg_marquardt
from .mesh import QuadMesh
from .metrics import closeness, isometry_metrics
from .problem import Problem, VariableLayout
from .residuals import CFix, CFl1, CFl2
from .sparse.lsqr import lsqr_batch

__all__ = ["DerivativesResult", "MeshOptimisationResult", "flexion_derivatives", "initial_derivatives",
           "make_flexible", "isometric_flexible_pair", "vertex_normals", "mesh_scale"]


def mesh_scale(V, F) -> float:
    """Mean edge length of ``V`` (nV, 3), ``F`` (nF, 4): the unit of the scaled problems."""
    s = mean_edge_length(V, F)
    if not s > 0:
        raise MeshError("mesh has zero size")
    return s


def vertex_normals(V, F) -> np.ndarray:
    """Unit vertex normals (nV, 3): the sum of the normals ``(v2-v0) x (v3-v1)``
    of the incident faces (diagonal cross products, fine for skew quads)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    Q = V[F]
    n = np.cross(Q[:, 2] - Q[:, 0], Q[:, 3] - Q[:, 1])
    acc = np.zeros_like(V)
    np.add.at(acc, F.ravel(), np.repeat(n, 4, axis=0))
    nn = np.linalg.norm(acc, axis=1, keepdims=True)
    return acc / np.where(nn > 0, nn, 1.0)


def _as_mesh(V, F) -> QuadMesh:
    return V if isinstance(V, QuadMesh) else QuadMesh(V, F)


@dataclass(frozen=True)
class DerivativesResult:
    """Derivatives of a fixed mesh (3.1, "Initialize derivatives").

    velocities, accelerations : (nV, 3) float (accelerations None for order 1).
    energy : E_flex,k at the result (scaled units).
    max_fl : largest ``|c_fl,m|`` (15) relative to the squared mean edge length,
        for m = 1 (and 2).
    singular_values : for order 1, the smallest singular values of the
        weighted matrix of (13)+(18) (ascending; a clear gap after the first
        ones counts the independent non-trivial infinitesimal flexions).
    lm : the LM run (order 2), else None.
    """

    order: int
    velocities: np.ndarray
    accelerations: Optional[np.ndarray]
    energy: float
    max_fl: tuple
    singular_values: Optional[np.ndarray] = None
    lm: Optional[LMResult] = None


def _first_order_matrix(X, F, fixed_face, w: Weights):
    """The weighted linear map D1 -> (sqrt(fl1) c_fl,1, sqrt(fix) c_fix) as CSR."""
    lay = VariableLayout()
    xi = lay.add("X", X)
    di = lay.add("D1", np.zeros_like(X))
    lay.fix("X")
    f0 = np.asarray(F)[fixed_face]
    prob = Problem(lay, [CFl1(F, xi, di, max(w.fl1, 1e-300)), CFix(f0, di, max(w.fix, 1e-300))])
    return prob.jacobian(prob.x0)


#: Columns up to which :func:`_smallest_right_singular` takes a dense SVD (beyond: shift-invert
#: eigsh of A^T A).  Measured (a 24 x 24 remeshed grid, 1728 columns, 2-core VM): dense 4.3 s CPU,
#: eigsh 0.025 s, the four smallest singular values equal to 1e-7 relative.
DENSE_SVD_COLUMNS = 4000


def _smallest_right_singular(A, k: int = 4, dense_limit: int = DENSE_SVD_COLUMNS, svd: Optional[list] = None):
    """Smallest singular values (ascending, up to k) and the right singular
    vector of the smallest, of a sparse matrix A (dense SVD up to ``dense_limit`` columns).
    ``svd``: a list that receives ``(dense A, U, s, Vt)`` where the dense SVD ran."""
    n = A.shape[1]
    if n <= dense_limit:
        # all n right singular vectors; U only as large as needed
        Ad = A.toarray()
        U, s, Vt = np.linalg.svd(Ad, full_matrices=A.shape[0] < n)
        if svd is not None:
            svd.append((Ad, U, s, Vt))
        sv = np.zeros(n)
        sv[:s.size] = s
        order = np.argsort(sv)
        return sv[order[:k]], Vt[order[0]]
    AtA = (A.T @ A).tocsc()
    vals, vecs = spla.eigsh(AtA, k=k, sigma=-1e-10, which="LM")
    order = np.argsort(vals)
    return np.sqrt(np.maximum(vals[order], 0.0)), vecs[:, order[0]]


def _first_order(X, F, fixed_face, w: Weights, dense_limit: int = DENSE_SVD_COLUMNS, svd: Optional[list] = None):
    """Exact minimiser of E_flex,1 over D1 for fixed X (scaled units); ``svd``: see
    :func:`_smallest_right_singular` (the SVD of the matrix of (13) + (18)).

    E(D1) = ||A D1||^2 + lambda_n2 (||D1||^2/|V| - 1)^2 is minimised by
    D1 = s u with u the smallest right singular vector (sigma) of A and
    s^2 = |V| (1 - |V| sigma^2 / (2 lambda_n2)) (or 0 if negative)."""
    nV = X.shape[0]
    A = _first_order_matrix(X, F, fixed_face, w)
    sv, u = _smallest_right_singular(A, dense_limit=dense_limit, svd=svd)
    sigma = sv[0]
    t = nV * (1.0 - nV * sigma ** 2 / (2.0 * w.n2)) if w.n2 > 0 else float(nV)
    s = np.sqrt(max(t, 0.0))
    u = u * np.sign(u[np.argmax(np.abs(u))])        # deterministic sign
    return (s * u).reshape(nV, 3), sv


def _second_order_given_first(X, D1, F, fixed_face, w: Weights, tol: float = 1e-14,
                              iterations_per_variable: int = 20, max_iterations: Optional[int] = None):
    """Least-squares D2 of c_fl,2 (15) and c_fix^2 (18) for fixed X, D1 (linear in D2).

    ``X``, ``D1`` : (nV, 3) or a batch (nb, nV, 3) of independent meshes;
    returns D2 of the same shape.  Solved by LSQR (Paige & Saunders 1982) from
    0 with ``atol = btol = tol`` (default 1e-14), ``conlim = 1e8`` and at most
    ``iterations_per_variable * n`` (default 20 n; at most ``max_iterations``
    when given) iterations per mesh (n = 3 |V|), all meshes at once by
    :func:`numeric.sparse.lsqr.lsqr_batch`
    (the iterates and stopping tests of ``scipy.sparse.linalg.lsqr`` per mesh,
    to rounding: on ill-conditioned meshes, where LSQR stops at ``conlim``,
    rounding differences grow to about 1e-4 relative, as between any two
    LSQR implementations)."""
    X = np.asarray(X, dtype=np.float64)
    single = X.ndim == 2
    r, J, nb, nV = _second_order_system(X, D1, F, fixed_face, w)
    n = 3 * nV
    col_block = np.repeat(np.arange(nb), n)          # free variables: D2 of mesh 0, 1, ...
    lim = iterations_per_variable * n if max_iterations is None else min(iterations_per_variable * n,
                                                                         int(max_iterations))
    sol = lsqr_batch(J, -r, col_block, nb, atol=tol, btol=tol, iter_lim=lim)
    out = sol.reshape(nb, nV, 3)
    return out[0] if single else out


def _second_order_system(X, D1, F, fixed_face, w: Weights):
    """``(r, J, nb, nV)``: the linear system ``J D2 = -r`` of c_fl,2 (15) and c_fix^2 (18) in the
    accelerations of fixed ``X``, ``D1`` ((nV, 3) or a batch (nb, nV, 3)): the residuals at
    ``D2 = 0`` and the sparse Jacobian (CSR) on the D2 columns, mesh by mesh (column ``j``
    belongs to mesh ``j // (3 nV)``; every row to one mesh)."""
    X = np.asarray(X, dtype=np.float64)
    Xb = X[None] if X.ndim == 2 else X
    D1b = np.asarray(D1, dtype=np.float64).reshape(Xb.shape)
    nb, nV = Xb.shape[0], Xb.shape[1]
    lay = VariableLayout()
    xi = lay.add("X", Xb.reshape(-1, 3)).reshape(nb, nV, 3)
    d1 = lay.add("D1", D1b.reshape(-1, 3)).reshape(nb, nV, 3)
    d2 = lay.add("D2", np.zeros((nb * nV, 3))).reshape(nb, nV, 3)
    lay.fix("X")
    lay.fix("D1")
    f0 = np.asarray(F)[fixed_face]
    prob = Problem(lay, [CFl2(F, xi, d1, d2, max(w.fl2, 1e-300)), CFix(f0, d2, max(w.fix, 1e-300), 2)])
    r, J = prob.evaluate(prob.x0)
    return r, J, nb, nV


def _distinct_meshes(X):
    """``(U, inv)``: the distinct meshes of a batch X (nb, nV, 3), bitwise, in order of first
    appearance, and the index into ``U`` of each mesh (``U[inv]`` is ``X``)."""
    first, keep, inv = {}, [], np.empty(X.shape[0], dtype=np.int64)
    for k in range(X.shape[0]):
        key = X[k].tobytes()
        if key not in first:
            first[key] = len(keep)
            keep.append(k)
        inv[k] = first[key]
    return (X if len(keep) == X.shape[0] else X[keep]), inv


def initial_derivatives(X, F, order: int, fixed_face: int = 0, weights: Weights = Weights(),
                        dense_limit: int = DENSE_SVD_COLUMNS, d2_iterations: Optional[int] = None):
    """Good initial derivatives for scaled positions ``X`` (nV, 3): D1 the exact
    E_flex,1 minimiser, D2 (order 2) the least-squares solution of the linear
    c_fl,2 given D1.  Returns ``(D1, D2)`` (D2 zeros for order < 2).
    ``dense_limit``: columns (3 nV) up to which D1 comes from a dense SVD (else eigsh);
    ``d2_iterations``: a cap on D2's LSQR iterations per mesh (None: 20 n).

    ``X`` may be a batch (nb, nV, 3) of meshes: then D1, D2 are (nb, nV, 3),
    each mesh treated on its own (the D2 solves run together, lsqr_batch)."""
    X = np.asarray(X, dtype=np.float64)
    if X.ndim == 3:
        # equal meshes (the free-base handle flexion starts from N copies of M_0) solved once: each
        # mesh is treated on its own, so the copies' derivatives are the same bits (tests/test_close8.py)
        U, inv = _distinct_meshes(X)
        if U.shape[0] < X.shape[0]:
            D1, D2 = initial_derivatives(U, F, order, fixed_face, weights, dense_limit, d2_iterations)
            return D1[inv], D2[inv]
        D1 = np.stack([_first_order(Xk, F, fixed_face, weights, dense_limit)[0] for Xk in X])
    else:
        D1, _ = _first_order(X, F, fixed_face, weights, dense_limit)
    D2 = (_second_order_given_first(X, D1, F, fixed_face, weights, max_iterations=d2_iterations) if order >= 2
          else np.zeros_like(X))
    return D1, D2


def _flex_maxima(X, D1, D2, F, order):
    pairs, _ = face_pairs(F)
    e = X[pairs[:, 0]] - X[pairs[:, 1]]
    de = D1[pairs[:, 0]] - D1[pairs[:, 1]]
    m1 = float(np.abs(np.einsum("pk,pk->p", e, de)).max())
    if order < 2:
        return (m1,)
    dde = D2[pairs[:, 0]] - D2[pairs[:, 1]]
    m2 = float(np.abs(np.einsum("pk,pk->p", e, dde) + np.einsum("pk,pk->p", de, de)).max())
    return (m1, m2)


def flexion_derivatives(V, F=None, order: int = 1, fixed_face: int = 0,
                        weights: Weights = Weights(), init: str = "normals",
                        options: LMOptions = LMOptions(),
                        callback: Optional[Callable] = None) -> DerivativesResult:
    """Derivatives up to ``order`` for a fixed mesh (3.1): minimise E_flex,k (21).

    Parameters
    ----------
    V : (nV, 3) float or QuadMesh;  F : (nF, 4) int (unless V is a QuadMesh)
    order : 1 (linear: exact smallest-singular-vector solution) or 2 (LM).
    fixed_face : index of f_0 in (18).
    init : order 2 only: ``"normals"`` (the paper: velocities = unit vertex
        normals, accelerations 0) or ``"first_order"`` (velocities of order 1,
        accelerations by linear least squares given them).
    """
    mesh = _as_mesh(V, F)
    V, F = mesh.V, mesh.F
    if order not in (1, 2):
        raise MeshError(f"order must be 1 or 2, got {order}")
    if not 0 <= fixed_face < F.shape[0]:
        raise MeshError(f"fixed face {fixed_face} outside 0..{F.shape[0] - 1}")
    s = mesh_scale(V, F)
    X = V / s
    if order == 1:
        D1, sv = _first_order(X, F, fixed_face, weights)
        lay = VariableLayout()
        xi, di = lay.add("X", X), lay.add("D1", D1)
        prob = Problem(lay, e_flex(F, xi, di, None, 1, fixed_face, weights))
        energy = float(np.sum(prob.residuals(prob.x0) ** 2))
        return DerivativesResult(1, D1 * s, None, energy, _flex_maxima(X, D1, D1, F, 1), sv, None)
    if init == "normals":
        D1, D2 = vertex_normals(X, F), np.zeros_like(X)
    elif init == "first_order":
        D1, D2 = initial_derivatives(X, F, 2, fixed_face, weights)
    else:
        raise MeshError(f"init must be 'normals' or 'first_order', got {init!r}")
    lay = VariableLayout()
    xi, d1, d2 = lay.add("X", X), lay.add("D1", D1), lay.add("D2", D2)
    lay.fix("X")
    prob = Problem(lay, e_flex(F, xi, d1, d2, 2, fixed_face, weights))
    res = levenberg_marquardt(prob, options, callback=callback)
    D1 = lay.values(res.z, "D1")
    D2 = lay.values(res.z, "D2")
    return DerivativesResult(2, D1 * s, D2 * s, 2.0 * res.cost, _flex_maxima(X, D1, D2, F, 2),
                             None, res)


@dataclass(frozen=True)
class MeshOptimisationResult:
    """One or two meshes optimised for isometry and infinitesimal flexibility (3.1).

    positions : (M, nV, 3) the optimised meshes (M = 1 or 2);
    velocities, accelerations : (M, nV, 3) (accelerations None for order 1);
    max_fl : per mesh, the largest |c_fl,m| (scaled units: mean edge length 1);
    closeness : (rms, max) of Table 2 for mesh 0 against the reference, or None;
    isometry : E_2 / E_max of mesh 1 against mesh 0 (pairs), else None.
    meta : ``scale`` (the unit: mean edge length of the input) and
        ``shortest_pair`` (shortest distance of two vertices of a face, in that
        unit: near 0 the optimisation collapsed a face -- nothing in (21)
        prevents it, so check it).
    """

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: Optional[np.ndarray]
    order: int
    max_fl: tuple
    lm: LMResult
    closeness: Optional[tuple] = None
    isometry: Optional[object] = None
    meta: dict = field(default_factory=dict, compare=False)


def _optimise_meshes(Ps, F, order, fixed_face, weights, reference, options, callback, pair):
    """Shared body of make_flexible / isometric_flexible_pair (scaled units)."""
    M, nV = Ps.shape[0], Ps.shape[1]
    lay = VariableLayout()
    X = lay.add("X", Ps.reshape(-1, 3)).reshape(M, nV, 3)
    D1s, D2s = initial_derivatives(Ps, F, order, fixed_face, weights)
    D1 = lay.add("D1", D1s.reshape(-1, 3)).reshape(M, nV, 3)
    D2 = lay.add("D2", D2s.reshape(-1, 3)).reshape(M, nV, 3) if order == 2 else None
    blocks = e_flex(F, X, D1, D2, order, fixed_face, weights)
    if pair:
        blocks += e_iso(F, X[1:2], X[0:1], weights)
    if reference is not None and weights.cl > 0:
        blocks += e_geom(F, X[0:1], weights, reference=reference)
    prob = Problem(lay, blocks)
    inside = non_degenerate(F, Ps, ADMISSIBLE_FRACTION)
    Xi = lay.index("X")
    res = levenberg_marquardt(prob, options, callback=callback,
                              admissible=lambda x: inside(prob.full(x)[Xi].reshape(M, nV, 3)))
    P = lay.values(res.z, "X").reshape(M, nV, 3)
    V1 = lay.values(res.z, "D1").reshape(M, nV, 3)
    V2 = lay.values(res.z, "D2").reshape(M, nV, 3) if order == 2 else np.zeros_like(V1)
    max_fl = tuple(_flex_maxima(P[k], V1[k], V2[k], F, order) for k in range(M))
    return P, V1, (V2 if order == 2 else None), max_fl, res


def make_flexible(V, F=None, order: int = 2, reference=None, fixed_face: int = 0,
                  weights: Weights = Weights(cl=0.01), options: LMOptions = LMOptions(),
                  callback: Optional[Callable] = None) -> MeshOptimisationResult:
    """One mesh made ``order``-th order infinitesimally flexible while close to a
    reference (3.1): minimise ``E_geom(M) + E_flex,k(M)`` over positions and
    derivatives.

    Parameters
    ----------
    V, F : the mesh (or a QuadMesh as V); also the default reference Phi.
    reference : (V_ref, F_ref), optional; the surface Phi of (19) that the
        vertices glide along (default: the input mesh itself).
    weights : default Table 1's values with ``lambda_cl = 0.01`` (the weight of
        rows 12 and 13, the rows with a reference surface).
    """
    mesh = _as_mesh(V, F)
    V, F = mesh.V, mesh.F
    s = mesh_scale(V, F)
    ref = (V, F) if reference is None else (np.asarray(reference[0], float), np.asarray(reference[1]))
    ref_s = (ref[0] / s, ref[1])
    P, V1, V2, max_fl, res = _optimise_meshes((V / s)[None], F, order, fixed_face, weights,
                                              ref_s, options, callback, pair=False)
    cl = closeness(P[0] * s, ref[0], ref[1])
    return MeshOptimisationResult(P * s, V1 * s, None if V2 is None else V2 * s, order, max_fl,
                                  res, closeness=cl, meta={"scale": s, "shortest_pair": _shortest(P, F)})


def isometric_flexible_pair(V1, V2, F, order: int = 2, reference=None, fixed_face: int = 0,
                            weights: Weights = Weights(), options: LMOptions = LMOptions(),
                            callback: Optional[Callable] = None) -> MeshOptimisationResult:
    """A pair M, M' made isometric and both infinitesimally flexible (3.1, Fig. 9):
    minimise ``E_iso(M, M') + E_geom(M) + E_flex,k(M) + E_flex,k(M')``.

    ``reference`` (V_ref, F_ref) adds closeness of M to it (weight ``lambda_cl``).
    The result's ``isometry`` holds E_2 / E_max of M' against M; whether M
    flexes continuously to M' is not decided here (Fig. 9 shows a pair that
    does not).
    """
    m1 = _as_mesh(V1, F)
    m2 = QuadMesh(V2, m1.F)
    F = m1.F
    s = mesh_scale(m1.V, F)
    Ps = np.stack([m1.V, m2.V]) / s
    ref_s = None if reference is None else (np.asarray(reference[0], float) / s, np.asarray(reference[1]))
    P, D1, D2, max_fl, res = _optimise_meshes(Ps, F, order, fixed_face, weights, ref_s,
                                              options, callback, pair=True)
    iso = isometry_metrics(P, F)
    cl = None if reference is None else closeness(P[0] * s, reference[0], reference[1])
    return MeshOptimisationResult(P * s, D1 * s, None if D2 is None else D2 * s, order, max_fl,
                                  res, closeness=cl, isometry=iso,
                                  meta={"scale": s, "shortest_pair": _shortest(P, F)})


def _shortest(P, F) -> float:
    """Shortest distance of two vertices of a face over all meshes ``P`` (M, nV, 3)
    (scaled units): near 0 means the optimisation collapsed a face."""
    pairs, _ = face_pairs(F)
    return float(np.linalg.norm(P[:, pairs[:, 0]] - P[:, pairs[:, 1]], axis=2).min())
