"""numeric.polish: the derivatives stage's values-first SVD path (``_values_first``,
``_least_squares_derivatives``; notes/r20b9.md) against the full-SVD path it replaces (the same
tree with ``_values_first`` switched off: the code that ran before, bit for bit), on row 20b's
refined positions, another refined vertex star, random rigid meshes of benchmarks/soundness.py's
kinds (rigid_planar, rigid_skew) and flexible meshes where the proof must not fire.

What must be equal: the returned value (None), the nullity counts, whether the goal is proved
unreachable, the report's reason text, statuses and iterations.  What may differ: the least-squares
derivatives of a proved position, by rounding (another backward-stable computation of the same
vectors: the smallest right singular vector by inverse iteration on the R of a QR, the least-squares
accelerations by that QR); bound asserted: ``D1_REL`` / ``D2_REL`` relative (measured on 20b:
<= 1.2e-12 / 5.1e-11)."""
import numpy as np
import pytest

import numeric.polish as polish
from numeric import catalog
from numeric.catalog import vertex_star
from numeric.polish import PolishOptions, polish_sequence, sequence_derivatives
from numeric.refine import refine_sequence
from numeric.scenarios import mesh_scale

D1_REL = 1e-10
D2_REL = 1e-8


def _run(V, t, F, opts, off):
    nl, un = [], []
    with pytest.MonkeyPatch.context() as m:
        if off:
            m.setattr(polish, "_values_first", lambda *a, **k: None)
        r = polish._linear_derivatives(V, t, F, 2, opts, nl, un)
    return r, nl, un


def _compare_position(V, F, t=None, opts=PolishOptions()):
    """New against old at one scaled position; returns whether the proof fired and the fast path ran."""
    t = np.ones_like(V) / np.sqrt(3.0) if t is None else t
    ran = []
    inner = polish._values_first

    def spy(*a, **k):
        out = inner(*a, **k)
        ran.append(out is not None)
        return out
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_values_first", spy)
        new = _run(V, t, F, opts, off=False)
    old = _run(V, t, F, opts, off=True)
    assert (new[0] is None) == (old[0] is None)
    if new[0] is not None:                         # a flexible position: the full path ran, bit for bit
        assert ran == [False]
        for a, b in zip(new[0], old[0]):
            assert np.array_equal(a, b)
    assert new[1] == old[1]                        # the nullity count
    assert len(new[2]) == len(old[2])              # proved or not
    if new[2]:
        assert new[2][0][0] == old[2][0][0]        # the reason, every printed digit
        (d1n, d2n), (d1o, d2o) = new[2][0][1], old[2][0][1]
        assert np.linalg.norm(d1n - d1o) <= D1_REL * np.linalg.norm(d1o)
        assert np.linalg.norm(d2n - d2o) <= D2_REL * np.linalg.norm(d2o)
        # downstream: the same residuals (13) / (15) to rounding, the same miss of the goal
        rn = polish.flex_residuals(V[None], F, d1n[None], d2n[None])
        ro = polish.flex_residuals(V[None], F, d1o[None], d2o[None])
        assert np.allclose(rn, ro, rtol=1e-8, atol=0)
    return bool(new[2]), bool(ran and ran[0])


@pytest.fixture(scope="module")
def row20b():
    """Row 20b's refined sequence (table1: vertex star of valence 6, two rounds, the rigid stop)."""
    star = vertex_star(6, seed=1, planar=False, n_positions=6)
    return refine_sequence(star, 2, tol=1.2e-4, rigid_stop=True).sequence


def test_row_20b_positions(row20b):
    P, F = row20b.positions, row20b.faces
    Ps = P / mesh_scale(P[0], F)
    for k in range(P.shape[0]):
        assert _compare_position(Ps[k], F) == (True, True)


def test_another_refined_vertex_star():
    seq = refine_sequence(vertex_star(5, seed=2, n_positions=4), 1, rigid_stop=True).sequence
    Ps = seq.positions / mesh_scale(seq.positions[0], seq.faces)
    fired = [_compare_position(Ps[k], seq.faces) for k in range(Ps.shape[0])]
    assert all(f == (True, True) for f in fired)


@pytest.mark.parametrize("kind", ["rigid_planar", "rigid_skew"])
@pytest.mark.parametrize("seed", [10_001, 10_002])
def test_soundness_rigid_kinds(kind, seed):
    """benchmarks/soundness.py's random rigid 3x3 meshes (its seeds 10_000 + s)."""
    q = catalog.get(kind, rows=3, cols=3, seed=seed, mode="single")
    V = q.positions[0] / mesh_scale(q.positions[0], q.faces)
    assert _compare_position(V, q.faces)[0]


@pytest.mark.parametrize("name,kw", [("miura_ori", dict(rows=3, cols=4)), ("voss_net", dict(rows=4, cols=4))])
def test_flexible_meshes_fall_back_bit_for_bit(name, kw):
    """Flexible positions (a null space): never proved, the full SVD runs, the same bits; and the whole
    polish (perturbed by 1e-9, so the stage runs) equals the one with the values-first path off."""
    seq = catalog.get(name, n_positions=4, **kw)
    Ps = seq.positions / mesh_scale(seq.positions[0], seq.faces)
    for k in range(Ps.shape[0]):
        assert _compare_position(Ps[k], seq.faces) == (False, False)
    P = seq.positions + 1e-9 * np.random.default_rng(5).standard_normal(seq.positions.shape)
    P[0] = seq.positions[0]
    new = polish_sequence(P, seq.faces)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_values_first", lambda *a, **k: None)
        old = polish_sequence(P, seq.faces)
    for a, b in ((new.positions, old.positions), (new.velocities, old.velocities),
                 (new.accelerations, old.accelerations)):
        assert np.array_equal(a, b)
    assert [s.status for s in new.stages] == [s.status for s in old.stages]
    assert list(new.nontrivial_flexions) == list(old.nontrivial_flexions)


def test_rigid_sequence_stage_reports_equal():
    """The derivatives stage of a rigid sequence: the same statuses, iterations, reasons and residual
    norms (to rounding); the derivatives within the bound."""
    seq = catalog.get("rigid_skew", n_positions=3, seed=4)
    new = sequence_derivatives(seq.positions, seq.faces)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_values_first", lambda *a, **k: None)
        old = sequence_derivatives(seq.positions, seq.faces)
    assert [r.status for r in new[2]] == [r.status for r in old[2]] == ["unreachable"] * 3
    assert [r.iterations for r in new[2]] == [r.iterations for r in old[2]]
    assert [r.reason for r in new[2]] == [r.reason for r in old[2]]
    for rn, ro in zip(new[2], old[2]):
        assert abs(rn.residual - ro.residual) <= 1e-8 * ro.residual
    assert np.linalg.norm(new[0] - old[0]) <= D1_REL * np.linalg.norm(old[0])
    assert np.linalg.norm(new[1] - old[1]) <= D2_REL * np.linalg.norm(old[1])


def test_thin_margins_fall_back():
    """A decision within the two SVDs' spread goes to the full SVD: the rank threshold put at
    sigma_n; the unreachability threshold put at sigma_n; a slow inverse iteration."""
    q = catalog.get("rigid_skew", rows=3, cols=3, seed=10_003, mode="single")
    V = q.positions[0] / mesh_scale(q.positions[0], q.faces)
    F = q.faces
    opts = PolishOptions()
    A = polish._velocity_matrix(V, F, opts)[4]
    sv = np.linalg.svd(A, compute_uv=False)
    t = np.ones_like(V)
    blocks = polish._velocity_matrix(V, F, opts)[:4] + (np.asarray(F)[0],)
    assert polish._values_first(A, t, V, F, 2, opts, blocks)          # proved, the fast path
    at_rank = PolishOptions(rank_rtol=float(sv[-1] / sv[0]))
    assert polish._values_first(A, t, V, F, 2, at_rank, blocks) is None
    margin = max(A.shape) * np.finfo(float).eps * float(sv[0])
    # the threshold 2 tau put exactly at the computed bound sigma_n - margin
    with pytest.MonkeyPatch.context() as m:
        m.setattr(polish, "_unreachable_tau", lambda *a: (float(sv[-1]) - margin) / 2)
        assert polish._values_first(A, t, V, F, 2, opts, blocks) is None
    # equal smallest two values: no certain inverse iteration
    assert polish._least_squares_derivatives(A, t, np.array([1.0, 1.0]), V, F, 2, blocks) is None
