"""cert6's certify speed-ups change no verdict and no number (issue 12 item 1).

The current certificate against the one of commit b52f94d (tests/certify_reference6.py: its
``_certify_sequence``, ``_coefficients``, ``_genericity``, ``_escalate`` and ``ring_for``, verbatim,
installed in their place, with the defect's and the ball arithmetic's internals of tests/
certify_reference.py, which b52f94d's equal bit for bit), on flexible, rigid, perturbed,
multi-configuration, skew, degenerate and outside-group inputs, at the tolerances where the
algebraic veto and the arb escalation decide: the whole certificate (verdict, proof, reasons,
every bound, every submesh record) must be identical -- equal as dicts, i.e. the defects differ
by 0, not by rounding.  The polynomial ring of binary64 balls is compared with the
coefficient-list ring bit for bit, signed zeros, NaN and infinite radii included.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

import algebra.certificate as certificate
import algebra.polys as polys
import algebra.resultants as resultants
import numeric.catalog as cat
from algebra.ball64 import Ball
from algebra.certificate import certify_sequence
from algebra.polys import BALL_RING, LIST_RING, BiRing

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import certify_reference6 as ref  # noqa: E402
import test_certify_identity as kern4  # noqa: E402
import user5_fixtures as U5  # noqa: E402


def _as_before(monkeypatch):
    """b52f94d's stages, with the defect's internals of d638f5f (tests/certify_reference.py, which
    b52f94d's equal bit for bit: tests/test_certify_identity.py)."""
    kern4._as_before(monkeypatch)
    monkeypatch.setattr(certificate, "_certify_sequence", ref._certify_sequence)
    monkeypatch.setattr(resultants, "ring_for", ref.ring_for)
    monkeypatch.setattr(polys, "ring_for", ref.ring_for)




def _cat(name, n=None, velocities=False, **kw):
    q = cat.get(name, **kw) if n is None else cat.get(name, n_positions=n, **kw)
    return (q.positions, q.faces, q.grid_shape, q.velocities if velocities else None)


def _union(cases):
    """Disjoint union of several 3x3 single-position meshes (as benchmarks/soundness.py batches them)."""
    P, F, off = [], [], 0
    for c in cases:
        P.append(c.positions[0])
        F.append(c.faces + off)
        off += c.positions.shape[1]
    return (np.concatenate(P)[None], np.concatenate(F), None, None)


def _case(key):
    from numeric.multiconfig import sample_multiconfig
    import soundness
    table = {
        "translational 3x3 N=11 velocities": lambda: (_cat("translational_net", 11, True, rows=3, cols=3, seed=3), 1e-8),
        "translational 6x6 N=20 velocities": lambda: (_cat("translational_net", 20, True, rows=6, cols=6, seed=3), 1e-8),
        "voss 6x6 N=4 (arb escalation)": lambda: (_cat("voss_net", 4, True, rows=6, cols=6, seed=3), 1e-8),
        "t_net 5x5 N=3": lambda: (_cat("t_net", 3, rows=5, cols=5, seed=1), 1e-8),
        "miura 3x5 N=2": lambda: (_cat("miura_ori", 2, rows=3, cols=5), 1e-8),
        "flat_foldable N=2": lambda: (_cat("flat_foldable_3x3", 2, seed=4), 1e-8),
        "rigid planar 3x3": lambda: (_cat("rigid_planar", rows=3, cols=3, seed=7, mode="single"), 1e-8),
        "rigid skew 4x4": lambda: (_cat("rigid_skew", rows=4, cols=4, seed=8, mode="single"), 1e-8),
        "rigid skew rigid motions N=3": lambda: (_cat("rigid_skew", 3, rows=3, cols=3, seed=11,
                                                      mode="rigid_motions"), 1e-8),
        "rigid planar 5x5 noisy N=3 at 1e-4": lambda: (_cat("rigid_planar", 3, rows=5, cols=5, seed=9), 1e-4),
        "voss+1e-6 at 1e-4 (veto)": lambda: (kern4._perturbed("voss_net", 1e-6, 3), 1e-4),
        "miura+1e-3 at 1e-3": lambda: (kern4._perturbed("miura_ori", 1e-3, 4), 1e-3),
        "t_net+1e-6 at 1e-6": lambda: (kern4._perturbed("t_net", 1e-6, 6), 1e-6),
        "multiconfig planar seed 228 N=5 at 1e-3": lambda: (_mc(sample_multiconfig(5, planar=True, seed=228)), 1e-3),
        "multiconfig skew seed 13 N=3 at 1e-3": lambda: (_mc(sample_multiconfig(3, planar=False, seed=13)), 1e-3),
        "soundness union of 12 single cases at 1e-6": lambda: (_union(
            [soundness.single_case(k, s) for s, k in enumerate(soundness.SINGLE_KINDS)]), 1e-6),
        "user5 axial T-net, 3 positions": lambda: (U5.axial_tnet(kappas=(0.0, 0.05, 0.1)) + (None,), 1e-8),
        "user5 mirrored three configurations": lambda: (U5.mirrored_three_configurations() + (None,), 1e-8),
        "user5 flat crooked": lambda: (U5.flat_crooked()[:3] + (None,), 1e-8),
        "user5 generic skew qnet": lambda: (_single(U5.generic_qnet(planar=False)), 1e-8),
        "user5 helical lattice, 6 positions": lambda: (U5.helical_lattice(np.linspace(1.0, 0.8, 6)) + (None,), 1e-8),
    }
    return table[key]()


def _mc(q):
    return (q.positions, q.faces, q.grid_shape, None)


def _single(t):
    X, F, gs = t
    return (np.asarray(X)[None] if np.ndim(X) == 2 else X, F, gs, None)


CASES = ["translational 3x3 N=11 velocities", "translational 6x6 N=20 velocities", "voss 6x6 N=4 (arb escalation)",
         "t_net 5x5 N=3", "miura 3x5 N=2", "flat_foldable N=2", "rigid planar 3x3", "rigid skew 4x4",
         "rigid skew rigid motions N=3", "rigid planar 5x5 noisy N=3 at 1e-4", "voss+1e-6 at 1e-4 (veto)",
         "miura+1e-3 at 1e-3", "t_net+1e-6 at 1e-6", "multiconfig planar seed 228 N=5 at 1e-3",
         "multiconfig skew seed 13 N=3 at 1e-3", "soundness union of 12 single cases at 1e-6",
         "user5 axial T-net, 3 positions", "user5 mirrored three configurations", "user5 flat crooked",
         "user5 generic skew qnet", "user5 helical lattice, 6 positions"]


def assert_case_identical(case, monkeypatch, as_before):
    """The certificate of ``case`` (``((P, F, grid_shape, velocities), tol)``) with the current code and with
    ``as_before(monkeypatch)``'s old code in place: the same verdict, proof and whole record (as a dict); the
    new certificate."""
    (P, F, gs, V), tol = case
    new = certify_sequence(P, F, gs, tol=tol, velocities=V)
    with monkeypatch.context() as m:
        as_before(m)
        old = certify_sequence(P, F, gs, tol=tol, velocities=V)
    assert new.verdict == old.verdict and new.proof == old.proof
    assert kern4._dict(new) == kern4._dict(old)
    return new


def assert_identical_to_old(key, monkeypatch, as_before):
    """:func:`assert_case_identical` on case ``key`` of :data:`CASES`."""
    assert_case_identical(_case(key), monkeypatch, as_before)


@pytest.mark.parametrize("key", CASES)
def test_certificate_identical_to_b52f94d(key, monkeypatch):
    assert_identical_to_old(key, monkeypatch, _as_before)


def test_the_reference_is_the_old_code_path(monkeypatch):
    """The patch reaches the code it replaces (else the comparison above would compare the new code with itself)."""
    x = Ball(np.array([1.0]))
    assert resultants.ring_for(x) is BALL_RING
    calls = []

    def counted(*a, **k):
        calls.append(1)
        return ref._certify_sequence(*a, **k)

    q = cat.get("translational_net", rows=3, cols=3, seed=3, n_positions=2)
    with monkeypatch.context() as m:
        _as_before(m)
        m.setattr(certificate, "_certify_sequence", counted)
        assert resultants.ring_for(x) is LIST_RING
        certify_sequence(q.positions, q.faces, q.grid_shape)
    assert calls == [1]
    assert resultants.ring_for(x) is BALL_RING


# ----------------------------------------------------------------------------- the ring, bit for bit
def _bits(b):
    return (np.asarray(b.mid, np.float64).view(np.int64).copy(), np.asarray(b.rad, np.float64).view(np.int64).copy())


def _random_poly(rng, n, shape, special=False):
    out = []
    for _ in range(n):
        m = rng.standard_normal(shape) * 10.0 ** rng.integers(-3, 4, shape)
        r = np.abs(rng.standard_normal(shape)) * 10.0 ** rng.integers(-18, -6, shape)
        if special:
            m[rng.random(shape) < 0.1] = -0.0
            m[rng.random(shape) < 0.05] = 0.0
            r[rng.random(shape) < 0.2] = 0.0
            r[rng.random(shape) < 0.05] = np.inf
            m[rng.random(shape) < 0.03] = 1e300
        out.append(Ball._new(m, r))
    return out


@pytest.mark.parametrize("shape", [(1,), (7,), (3, 5)])
@pytest.mark.parametrize("special", [False, True])
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_ball_ring_equals_list_ring_bit_for_bit(shape, special):
    rng = np.random.default_rng(hash((shape, special)) % 2 ** 32)
    for la, lb in ((1, 1), (1, 4), (4, 1), (3, 5), (9, 9), (17, 3)):
        p, q = _random_poly(rng, la, shape, special), _random_poly(rng, lb, shape, special)
        P, Q = BALL_RING.from_coeffs(p), BALL_RING.from_coeffs(q)
        for op in ("add", "sub", "mul"):
            want = getattr(LIST_RING, op)(p, q)
            got = BALL_RING.coeffs(getattr(BALL_RING, op)(P, Q), len(want))
            for w, g in zip(want, got):
                for x, y in zip(_bits(w), _bits(g)):
                    assert np.array_equal(x, y), (op, la, lb)
        for n in (1, la, la + 3):
            for w, g in zip(LIST_RING.coeffs(p, n), BALL_RING.coeffs(P, n)):
                assert all(np.array_equal(x, y) for x, y in zip(_bits(w), _bits(g)))


def test_resultants_ball_ring_equal_list_ring_bit_for_bit(monkeypatch):
    """F, G, H of random relations with radii, through BiRing and the Bezout determinant."""
    rng = np.random.default_rng(5)
    T = [[[Ball(rng.standard_normal(9), np.abs(rng.standard_normal(9)) * 1e-13) for j in range(3)]
          for i in range(3)] for k in range(4)]
    new = resultants.resultants_FGH(T)
    monkeypatch.setattr(resultants, "ring_for", ref.ring_for)
    old = resultants.resultants_FGH(T)
    for a, b in zip([c for r in new.F + new.G for c in r] + new.H, [c for r in old.F + old.G for c in r] + old.H):
        assert all(np.array_equal(x, y) for x, y in zip(_bits(a), _bits(b)))
    assert BiRing(BALL_RING).R is BALL_RING


def test_tri_all_single_items_equal_the_array_conjunction():
    """The one-item shortcut of algebra.genericity.tri_all (the arb escalation) against the array form."""
    import itertools
    from algebra.genericity import _conjunction, tri_all
    for n in (1, 2, 3, 4):
        for combo in itertools.product([0, 1, 2], repeat=n):
            rs = [np.array([c], np.int8) for c in combo]
            a, b = tri_all(*rs), _conjunction(np.stack(rs))
            assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), combo


@pytest.mark.parametrize("delta", [1e-12, 1e-6, 0.0])
def test_escalation_equals_b52f94d(delta):
    """The arb escalation (F, G only; the arb balls built once for both precisions) against the reference,
    on Voss-net submeshes (undecided (32): both precisions run) and a rigid skew one."""
    from algebra.submeshes import find_submeshes
    for q in (cat.get("voss_net", rows=4, cols=4, seed=3, n_positions=3),
              cat.get("rigid_skew", rows=3, cols=3, seed=8, mode="single")):
        sub = find_submeshes(q.faces, q.positions.shape[1], q.grid_shape)
        for b in range(min(3, len(sub))):
            args = (q.positions[0], q.positions, sub.index[b], delta)
            assert certificate._escalate(*args) == ref._escalate(*args)
