"""The certificate's stages as they were before cert6's speed-ups (commit b52f94d), verbatim.

tests/test_certify_identity6.py installs these in place of the current ones and checks that
every certificate comes out the same, bit for bit: the polynomials of binary64 balls as rows
(algebra.polys.BallPolyRing instead of coefficient lists), the arb escalation without H, the
anchor's relations at both radii in one call change no verdict and no number.
Do not edit: this is the reference.
"""
# flake8: noqa
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from algebra.ball64 import Ball
from algebra.bricard import stack_matrices, submesh_fold_tangents, submesh_relations
from algebra.certificate import (MAX_ESCALATED_SUBMESHES, ESCALATION_PRECISIONS, _NAMED, _Clock, _Genericity,
                                 _ball_points, _bricard_check, _budget_verdict, _h_report, _hinge_lines,
                                 _setup, _submesh_records, _theorem_premises, _verdict, _within_budget)
from algebra.defect import flexibility_defect
from algebra.domains import BALL64, arb_domain
from algebra.errors import AlgebraInputError
from algebra.fold_angles import gather_points
from algebra.genericity import TRUE, UNDECIDED, mesh_conditions, property_A, sample_conditions, tri_all
from algebra.records import Certificate, CertifyOptions, FloatInput
from algebra.resultants import res_F, res_G, resultants_FGH
from algebra.strips import certify_strip
from algebra.theorem32 import precision_relation
from algebra.tolerances import DATA_TOL_FLOOR, DEGENERATE_ISO_FACTOR, DEGENERATE_SIN
from algebra.polys import FlintPolyRing, LIST_RING, _FLINT_RINGS


def _escalate(P0, Psamples, index, delta):
    """Recompute the conditions of one submesh in arb at rising precision
    (coordinates as balls of radius ``delta``)."""
    out = {}
    for prec in ESCALATION_PRECISIONS:
        dom = arb_domain(prec)
        with dom.context():
            import flint
            ball = lambda x: flint.arb(float(x), float(delta))
            Q = [tuple(ball(x) for x in P0[index[q]]) for q in range(16)]
            sysa = submesh_relations(dom, Q)
            res = resultants_FGH(sysa.T, dom)
            mc = mesh_conditions(dom, sysa.T, res.F, res.G)
            samples = []
            for X in Psamples:
                Qk = [tuple(ball(x) for x in X[index[q]]) for q in range(16)]
                samples.append(submesh_fold_tangents(dom, Qk))
            sc = [sample_conditions(dom, sysa.T, res.F, res.G, s) for s in samples]
            pa = property_A(dom, samples)
        out = {"mesh": {k: int(v[0]) for k, v in mc.items()},
               "samples": [{k: int(v[0]) for k, v in s.items()} for s in sc],
               "property_A": int(pa[0]), "prec": prec}
        undecided = [v for v in out["mesh"].values() if v == UNDECIDED]
        undecided += [v for s in out["samples"] for v in s.values() if v == UNDECIDED]
        if out["property_A"] != UNDECIDED and not undecided:
            break
    return out



def _certify_sequence(positions, faces, grid_shape, velocities, accelerations, opts: CertifyOptions,
                      progress) -> Certificate:
    """The stages in order: setup, coefficients (with the Bricard self-check
    and the resultants), genericity, defect, verdict."""
    prog = progress if progress is not None else (lambda k, n, note: None)
    clock = _Clock()
    inp = _setup(positions, faces, grid_shape, velocities, accelerations, opts)
    clock.tick("setup")
    if len(inp.sub) == 0:
        if inp.sub.n_interior == 0:
            raise AlgebraInputError("mesh has no interior vertex: it is too small to contain a 3x3 submesh "
                                    "(nothing to certify)")
        return certify_strip(inp, opts, clock.timings, clock.start)
    inp, budget = _within_budget(inp, opts)
    prog(0, 5, f"{len(inp.sub)} submeshes, {inp.n_positions} positions"
               + (f" (of {budget['n_submeshes']}: the size budget)" if budget else ""))
    co = _coefficients(inp, opts)
    clock.tick("coefficients")
    checks = _bricard_check(inp, co)
    clock.tick("bricard")
    prog(1, 5, "resultants F, G, H")
    h_report = _h_report(resultants_FGH(co.relations, BALL64))
    clock.tick("resultants")
    prog(2, 5, "genericity and property (A)")
    gen = _genericity(inp, co.anchor, opts)
    clock.tick("genericity")
    prog(3, 5, "flexibility defect (chain continuation and certification)")
    dres = flexibility_defect(co.T, co.psi[co.anchor], length=opts.length,
                              targets=co.psi if inp.n_positions > 1 else None, certify_below=opts.tol)
    clock.tick("defect")
    prog(4, 5, "verdict")
    subs = _submesh_records(inp, co, checks, h_report, gen, dres, opts)
    theorem, prem_reasons, gen_all = _theorem_premises(inp, gen, opts)
    verdict, proof, reasons, basis, algebraic = _verdict(inp, co, dres, subs, prem_reasons, gen_all, opts)
    verdict, proof, reasons, basis, lines = _hinge_lines(inp, co, dres, subs, verdict, proof, reasons, basis, opts)
    verdict, proof, reasons, basis = _budget_verdict(budget, verdict, proof, reasons, basis, opts)
    theorem["straightest_hinge_lines"] = [{"vertices": list(l.vertices), "deviation": l.deviation} for l in lines[:3]]
    timings = clock.total()
    prog(5, 5, verdict)
    theorem["data_tol"] = gen.data_tol
    theorem["precision_relation"] = precision_relation(verdict, theorem["premises_hold"], gen.data_tol, opts.tol,
                                                       proof=proof,
                                                       defect_decides=(algebraic or {}).get("defect_decides", True))
    theorem["anchor_position"] = co.anchor
    left = gen.n_undecided - gen.escalated
    capped = f" ({left} more left undecided: at most {MAX_ESCALATED_SUBMESHES} are retried)" if left else ""
    arith = (f"binary64 balls (coefficients, resultants, genericity, defect certification); "
             f"arb at {'/'.join(str(p) for p in ESCALATION_PRECISIONS)} bits for {gen.escalated} submeshes with "
             f"undecided conditions{capped}; chain points proposed by float continuation, each point and each "
             f"tube between consecutive points certified by a Krawczyk test in binary64 balls")
    return Certificate(
        verdict=verdict, proof=proof, reasons=tuple(reasons), mode="float", faces=inp.faces_kind,
        planarity=float(inp.planarity.max()), n_positions=inp.n_positions, n_vertices=inp.n_vertices,
        n_faces=int(inp.F.shape[0]), grid_shape=tuple(inp.sub.grid_shape) if inp.sub.grid_shape else None,
        tol=float(opts.tol), isometry=inp.isometry_dict(opts.iso_tol), flexibility_defect=float(np.max(dres.upper)),
        flexibility_defect_lower=float(np.max(dres.lower)), theorem_3_2=theorem, submeshes=tuple(subs),
        arithmetic=arith, timings=timings, basis=basis, budget=budget, algebraic=algebraic)



@dataclass(frozen=True)
class _Coefficients:
    """Fold angles of all positions and T1..T4 of the anchor position, in
    binary64 balls.  ``psi`` (N, nS, 4); ``tangents`` the four Balls (N, nS)
    of ``w, z, v, u``; ``relations`` the four 3x3 Ball matrices; ``T`` the
    same stacked (nS, 4, 3, 3); ``sins`` (16, nS) |sin| of the sector angles;
    ``degenerate`` (nS,) bool below ``deg_thr``."""

    anchor: int
    psi: np.ndarray
    tangents: tuple
    relations: tuple
    T: Any
    sins: np.ndarray
    deg_thr: float
    degenerate: np.ndarray


def _coefficients(inp: FloatInput, opts) -> _Coefficients:
    P, sub, N = inp.P, inp.sub, inp.n_positions
    QbN = _ball_points(P, sub.index)                 # each scalar (N, nS)
    tanb = submesh_fold_tangents(BALL64, QbN)        # 4 Balls (N, nS)
    psi = 2 * np.arctan(np.stack([t.mid for t in tanb], -1))   # (N, nS, 4)
    # the anchor: the position closest to all others in fold angles (the middle of a flexion), so that the
    # chain is followed over the shortest stretch in each direction; its face shapes define "the mesh"
    spread = np.linalg.norm(psi[:, None] - psi[None, :], axis=3).max(axis=(1, 2)) if N > 1 else np.zeros(1)
    anchor = int(np.argmin(spread))
    Qb0 = [tuple(Ball(c.mid[anchor], c.rad[anchor]) for c in q) for q in QbN]
    sysb = submesh_relations(BALL64, Qb0)
    Tb = stack_matrices(sysb.T)                      # Ball (nS, 4, 3, 3)
    # degenerate vertex stars: a sector angle of (nearly) 0 or pi makes two edges collinear, a face can then
    # turn about a straight hinge without changing any central fold, and the vertex relations miss it
    sins = np.stack([np.abs(sysb.sectors[k][m][1].mid) for k in range(4) for m in range(4)])   # (16, nS)
    deg_thr = max(DEGENERATE_SIN, DEGENERATE_ISO_FACTOR * min(inp.iso.E_max, opts.iso_tol))
    return _Coefficients(anchor, psi, tanb, sysb.T, Tb, sins, deg_thr, sins.min(0) < deg_thr)



def _genericity(inp: FloatInput, anchor: int, opts) -> _Genericity:
    """(29), (30), (32)-(34) and property (A) with the coordinates as balls of
    radius ``data_tol`` x (mean edge length); undecided submeshes retried in
    arb (:func:`_escalate`)."""
    P, F, sub, N = inp.P, inp.F, inp.sub, inp.n_positions
    elen = np.linalg.norm(P[anchor][F] - P[anchor][np.roll(F, -1, axis=1)], axis=2).mean()
    dtol = max(DATA_TOL_FLOOR, inp.iso.E_max) if opts.data_tol is None else float(opts.data_tol)
    delta = dtol * elen
    Pn = [tuple(Ball(c, np.full(c.shape, delta)) for c in q) for q in gather_points(P, sub.index)]
    Pn0 = [tuple(Ball(c.mid[anchor], c.rad[anchor]) for c in q) for q in Pn]
    sysn = submesh_relations(BALL64, Pn0)
    Fn = res_F(sysn.T[0], sysn.T[1])
    Gn = res_G(sysn.T[2], sysn.T[3])
    tann = submesh_fold_tangents(BALL64, Pn)
    mc = mesh_conditions(BALL64, sysn.T, Fn, Gn)
    samples = [tuple(Ball(t.mid[k], t.rad[k]) for t in tann) for k in range(N)]
    sc = [sample_conditions(BALL64, sysn.T, Fn, Gn, s) for s in samples]
    pa = property_A(BALL64, samples)
    mesh_cond = {k: v.copy() for k, v in mc.items()}
    samp_good = np.stack([tri_all(*s.values()) for s in sc])          # (N, nS)
    undecided_sub = np.flatnonzero((pa == UNDECIDED) | (np.stack(list(mc.values())) == UNDECIDED).any(0)
                                   | (samp_good == UNDECIDED).any(0))
    escalated = 0
    for b in undecided_sub[:MAX_ESCALATED_SUBMESHES]:          # arb is per submesh: bounded effort
        e = _escalate(P[anchor], P, sub.index[b], delta)
        escalated += 1
        for k, v in e["mesh"].items():
            mesh_cond[k][b] = v
        samp_good[:, b] = [tri_all(*[np.array([x], np.int8) for x in s.values()])[0] for s in e["samples"]]
        pa[b] = e["property_A"]
    coef_sizes = {name: np.abs(sysn.T[k][i][j].mid) for name, (k, i, j) in _NAMED.items()}
    return _Genericity(dtol, delta, mesh_cond, samp_good, pa, (samp_good == TRUE).sum(0), coef_sizes,
                       int(undecided_sub.size), escalated)



def ring_for(x):
    """The univariate polynomial ring suited to scalars like ``x``: flint
    polynomials for ``fmpq`` / ``arb``; coefficient lists otherwise (batched
    ``Ball`` / float arrays, whose per-coefficient operations are already
    vectorised over the batch, and sympy expressions).  Measured: array-at-a-
    time convolutions were no faster than coefficient lists of (B,) arrays."""
    try:
        import flint
    except ImportError:  # pragma: no cover
        return LIST_RING
    if isinstance(x, flint.fmpq):
        key = "fmpq"
        if key not in _FLINT_RINGS:
            _FLINT_RINGS[key] = FlintPolyRing(flint.fmpq_poly, flint.fmpq(0))
        return _FLINT_RINGS[key]
    if isinstance(x, flint.arb):
        key = "arb"
        if key not in _FLINT_RINGS:
            _FLINT_RINGS[key] = FlintPolyRing(flint.arb_poly, flint.arb(0))
        return _FLINT_RINGS[key]
    return LIST_RING


