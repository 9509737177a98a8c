"""Design of flexible 3x3 meshes from the classification (paper 4.3.1): every type's
random designs certify flexible, exact off-variety neighbours certify rigid."""
import math

import numpy as np

from numeric.design.partial import grid_sector_angles
import pytest
from scipy.optimize import brentq

from algebra.certificate import certify_sequence
from algebra.exact import certify_exact, parse_exact
from numeric import MeshError
from numeric.angle_mesh import vertex_stars
from numeric.design import design_3x3
from numeric.design.exact_json import sector_angles_json
from numeric.design.perturb import off_variety
from numeric.design.stars import pair_coefficients
from numeric.design.types import APPENDIX_B_LETTERS, TYPES, linear_conjugate_residuals

TYPE_NAMES = ("voss", "isogonal", "linear_conjugate", "orthodiagonal", "trapezoidal", "equimodular", "chimera",
              "linear_compound", "conjugate", "orthodiagonal_anti", "elliptic_chimera")


def measured_sectors(P):
    """Sector angles (2, 2, 4) measured from a 4x4 grid position (16, 3)."""
    return grid_sector_angles(P).reshape(2, 2, 4)


def face_distances(P, F):
    Q = P[..., F, :]
    i, j = np.triu_indices(4, 1)
    return np.linalg.norm(Q[..., i, :] - Q[..., j, :], axis=-1)


def test_pair_relations_hold_on_closed_stars():
    rng = np.random.default_rng(3)
    S = np.array([1.3, 1.7, 1.1, 1.6])
    xr = 0.4
    g = lambda d: float(vertex_stars(S, xr, d)["gap"])            # noqa: E731
    ds = np.linspace(-2.5, 2.5, 501)
    gs = [g(d) for d in ds]
    roots = [brentq(g, ds[k], ds[k + 1], xtol=1e-15) for k in range(500) if gs[k] * gs[k + 1] < 0]
    assert roots
    for xd in roots:
        st = vertex_stars(S, xr, xd)
        t = np.tan(np.array([xr, xd, float(st["fold_left"]), float(st["fold_up"])]) / 2)
        for k in range(4):
            c = pair_coefficients(S, k)
            val = c[0] * t[k] ** 2 * t[(k + 1) % 4] ** 2 + c[1] * t[k] ** 2 + c[2] * t[(k + 1) % 4] ** 2 \
                + c[3] * t[k] * t[(k + 1) % 4] + c[4]
            assert abs(val) < 1e-9
    del rng


# (type, seed) cases of 2.3-5 s CPU (measured, loaded VM): slow; the type's other seed stays in the fast suite
SLOW_DESIGNS = frozenset({("conjugate", 0), ("orthodiagonal_anti", 0), ("elliptic_chimera", 5)})


@pytest.mark.parametrize("seed, type_name", [pytest.param(s, t, marks=pytest.mark.slow) if (t, s) in SLOW_DESIGNS
                                             else (s, t) for s in (0, 5) for t in TYPE_NAMES])
def test_random_designs_certify_flexible(type_name, seed):
    d = design_3x3(type_name, seed=seed, n_positions=8)
    assert d.newton.converged and d.newton.residual < 1e-12
    res = TYPES[type_name].residuals(d.sectors.ravel(), **d.params)
    assert np.max(np.abs(res)) < 1e-12
    P, F = d.sequence.positions, d.sequence.faces
    assert np.max(np.abs(measured_sectors(P[0]) - d.sectors)) < 1e-9
    assert np.max(np.abs(measured_sectors(P[-1]) - d.sectors)) < 1e-9
    D = face_distances(P, F)
    assert np.max(np.abs(D - D[0])) < 1e-9                      # rigid faces: an exact flexion
    assert np.ptp(d.psi) > 0.3                                     # the drive fold moves
    c = certify_sequence(P, F, (4, 4))                             # default tol 1e-8
    assert c.verdict == "flexible", c.reasons


@pytest.mark.parametrize("type_name", TYPE_NAMES)
def test_off_variety_neighbours_certify_rigid(type_name):
    """Exact planar neighbours off the variety.  Trapezoidal designs: the perturbation breaks one
    trapezoid condition (s_ur of (2,2)); their neighbours are rigid at some configurations and
    inconclusive (a singular point of the relations, the certifier says) at others, never flexible."""
    # equimodular seed 1 (measured): its stretch starts near a singular point of the relations, and the
    # neighbours there are inconclusive (the certifier says so); seed 2 is an interior stretch
    # chimera seed 1 (and conjugate seed 3): position 3 is near a singular point (inconclusive there); chimera seed 3: the
    # defect grows only as 4.4e-4 eps, so eps 1e-5 stays below tol 1e-8 (flexible at that tol, as the
    # certificate's tol means; rigid from eps 3e-5 on), measured: seed 0 is a generic one
    # (orthodiagonal_anti seed 1: rigid too, but its closure gap at eps 1e-5 is 7e-9, under the gap check)
    d = design_3x3(type_name, seed={"equimodular": 2, "chimera": 0, "orthodiagonal_anti": 2}.get(type_name, 1),
                   n_positions=6)
    sector = "ur" if type_name == "trapezoidal" else "dl"
    verdicts = []
    for eps, index in ((1e-3, 0), (1e-5, 0), (1e-4, 3)):
        P, S2, gap = off_variety(d, eps, index=index, sector=sector)
        assert gap > eps * 1e-3                                    # the closure no longer vanishes
        assert np.max(np.abs(measured_sectors(P) - S2)) < 1e-9
        c = certify_sequence(P[None], d.sequence.faces, (4, 4))
        assert c.verdict != "flexible"
        if c.verdict == "rigid":
            assert c.flexibility_defect_lower > 1e-8
        verdicts.append(c.verdict)
    if type_name == "trapezoidal":
        assert "rigid" in verdicts
    else:
        assert verdicts == ["rigid"] * 3


def _appendix_b_exact():
    from proofs.appendix_b import exact_instance
    vals, _ = exact_instance("S")
    t = [None] * 16
    for key, idx in APPENDIX_B_LETTERS.items():
        t[idx] = vals[key]
    return t


def test_appendix_b_exact_instance_is_flexible_exactly_and_designs_from_it():
    t = _appendix_b_exact()
    c = certify_exact(parse_exact(sector_angles_json(t)))
    assert c.verdict == "flexible" and c.proof == "exact"
    X = np.array([2 * math.atan(float(q)) for q in t])
    assert np.max(np.abs(linear_conjugate_residuals(X, ("S", "S")))) < 1e-13   # our system, errata included
    d = design_3x3("linear_conjugate", angles=X, n_positions=8, params={"kappa": ("S", "S")})
    assert np.max(np.abs(d.sectors.ravel() - X)) < 1e-12
    cf = certify_sequence(d.sequence.positions, d.sequence.faces, (4, 4))
    assert cf.verdict == "flexible"


def test_printed_appendix_b_constraints_do_not_give_this_type():
    """The printed b2 + c2 = pi, b4 + c4 = pi: a design satisfying them is rigid (the erratum)."""
    t = _appendix_b_exact()
    X = np.array([2 * math.atan(float(q)) for q in t])
    g = lambda L, i: X[APPENDIX_B_LETTERS[(L, i)]]                 # noqa: E731
    assert abs(g("b", 2) + g("d", 2) - math.pi) < 1e-12 and abs(g("b", 2) + g("c", 2) - math.pi) > 1e-3


def test_surfaces_of_revolution_satisfy_the_orthodiagonal_and_trapezoidal_systems():
    """An independent check of the derived systems: the catalogue's T-nets (closed form) satisfy them."""
    from numeric import catalog
    for seed in (0, 1, 2):
        s = catalog.t_net(3, 3, seed=seed, n_positions=2, velocities=False)
        X = measured_sectors(s.positions[0]).ravel()
        assert np.max(np.abs(TYPES["trapezoidal"].residuals(X))) < 1e-12
        # ... on the degenerate locus k22 = 0 (the relations' A22 vanish), which the normalised
        # form used for designing excludes: designed trapezoidal meshes are not surfaces of revolution
        with np.errstate(all="ignore"):
            r = TYPES["trapezoidal"].residuals(X, normalised=True)
        assert not (np.all(np.isfinite(r)) and np.max(np.abs(r)) < 1e-9)


def test_orthodiagonal_vertices_make_the_relation_involutive():
    """cos a1 cos a3 = cos a2 cos a4 iff k22 k00 = k20 k02 for every adjacent pair (used by the type)."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        a1, a2, a4 = rng.uniform(0.7, 2.4, 3)
        c3 = np.cos(a2) * np.cos(a4) / np.cos(a1)
        if abs(c3) >= 1:
            continue
        S = np.array([a1, a2, math.acos(c3), a4])
        for k in range(4):
            c = pair_coefficients(S, k)
            assert abs(c[0] * c[4] - c[1] * c[2]) < 1e-14
        S[2] += 0.01
        assert abs(pair_coefficients(S, 0)[0] * pair_coefficients(S, 0)[4]
                   - pair_coefficients(S, 0)[1] * pair_coefficients(S, 0)[2]) > 1e-5


def test_bad_design_input():
    with pytest.raises(MeshError, match="unknown 3x3 design type"):
        design_3x3("nonsense")
    with pytest.raises(MeshError, match="16 finite"):
        design_3x3("voss", angles=np.ones(15))
    with pytest.raises(MeshError, match="positions"):
        design_3x3("voss", n_positions=1)


_ENTRIES = __import__("numeric.design", fromlist=["ENTRIES"]).ENTRIES
# entries whose seed 2 costs ~7 s CPU (measured, loaded VM; seed 0: 2 s): slow at seed 2, fast at seed 0
SLOW_NAMED = frozenset({"elliptic_chimera_3x3", "trivial_3x3"})


@pytest.mark.parametrize("entry", [pytest.param(e, marks=pytest.mark.slow) if e[0] in SLOW_NAMED else e
                                   for e in _ENTRIES], ids=lambda e: e[0])
def test_named_designed_classes(entry, seed=2):
    name, gen, desc, flexible, planar, grid = entry
    seq = gen(seed=seed, n_positions=6)
    assert seq.meta["name"] == name and seq.meta["flexible"] and seq.n_positions == 6
    lo, hi = seq.meta["domain"]
    assert lo <= seq.meta["parameter_values"].min() and seq.meta["parameter_values"].max() <= hi
    # velocities: first-order isometric (15): (p_i - p_j) . (v_i - v_j) = 0 on every face
    Q, W = seq.positions[:, seq.faces], seq.velocities[:, seq.faces]
    i, j = np.triu_indices(4, 1)
    assert np.max(np.abs(np.sum((Q[:, :, i] - Q[:, :, j]) * (W[:, :, i] - W[:, :, j]), axis=-1))) < 1e-8
    # and they are the derivative of the positions along psi (a coarse check of scale and sign)
    ps = seq.meta["parameter_values"]
    fd = (seq.positions[2] - seq.positions[1]) / (ps[2] - ps[1])
    mid = 0.5 * (seq.velocities[1] + seq.velocities[2])
    assert np.linalg.norm(fd - mid) < 0.1 * np.linalg.norm(mid)
    assert certify_sequence(seq.positions, seq.faces, seq.grid_shape).verdict == "flexible"


@pytest.mark.parametrize("entry", [e for e in _ENTRIES if e[0] in SLOW_NAMED], ids=lambda e: e[0])
def test_named_designed_classes_at_a_quicker_seed(entry):
    """test_named_designed_classes's checks (meta, first-order isometric velocities, their sign and scale,
    the certificate) on the entries whose seed 2 is slow, at seed 0."""
    test_named_designed_classes(entry, seed=0)


@pytest.mark.parametrize("seed", [0, 3])
def test_equimodular_designs_are_elliptic_with_equal_moduli(seed):
    """The type's own checks (numeric.design.elliptic): every coupling elliptic (no isogram,
    anti-isogram, orthodiagonal vertex, four distinct branch points), the four modulus invariants
    equal, the covers of every central fold equal; and the certificate says flexible."""
    from numeric.design.elliptic import classify_couplings, cover_quadratic, _chain_coefficients, _EDGES
    d = design_3x3("equimodular", seed=seed, n_positions=6)
    rep = classify_couplings(d.sectors.ravel())
    assert rep.elliptic and rep.equimodular
    K = _chain_coefficients(d.sectors.ravel())
    for ends in _EDGES.values():
        p, q = (cover_quadratic(K[i], role) for i, role in ends)
        assert np.linalg.norm(np.cross(p / np.linalg.norm(p), q / np.linalg.norm(q))) < 1e-12
    assert len(d.params["samples"]) == 5


def test_other_types_are_not_equimodular_elliptic():
    """The classification check is not vacuous: Voss (isograms) and orthodiagonal designs are degenerate."""
    from numeric.design.elliptic import classify_couplings
    for name in ("voss", "orthodiagonal", "linear_conjugate"):
        d = design_3x3(name, seed=0, n_positions=4)
        assert not classify_couplings(d.sectors.ravel()).elliptic


# Example 4 of Nurmatov et al. 2025 (arXiv:2511.19376; nurmaton/qs-nets, Example4/visualization4.py):
# the published flat angles (degrees) of an equimodular elliptic Kokotsakis polyhedron, vertex
# A_i with (alpha_i, beta_i, gamma_i, delta_i); delta_i in the base.  Mapping: NOTATION.md.
QS_EXAMPLE4 = dict(alpha=[91.32487959870187, 115.75047063536742, 31.19200181228523, 28.19551791700786],
                   beta=[27.53122212644406, 29.335366103921295, 113.66642350596918, 107.67391515450669],
                   gamma=[103.21844931187813, 109.7807695499394, 89.61760260813426, 121.75654544610931],
                   delta=[120.0, 80.0, 85.0, 75.0])


def test_published_equimodular_example_satisfies_our_system_and_certifies():
    """An independent check of numeric.design.elliptic: the qs-nets Example 4 angles (not produced by
    our Newton) satisfy our cover conditions, are classified equimodular elliptic, and, followed and
    realised by our curve code, certify flexible; Newton leaves them where they are."""
    from numeric.design.elliptic import classify_couplings, equimodular_residuals
    from numeric.design.elliptic import from_qs_angles
    X = from_qs_angles(**QS_EXAMPLE4)
    assert np.max(np.abs(equimodular_residuals(X, ()))) < 1e-12
    rep = classify_couplings(X)
    assert rep.elliptic and rep.equimodular
    d = design_3x3("equimodular", angles=X, n_positions=8)
    assert np.max(np.abs(d.sectors.ravel() - X)) < 1e-12
    assert certify_sequence(d.sequence.positions, d.sequence.faces, (4, 4)).verdict == "flexible"
    # a wrong label mapping (alpha and gamma swapped at every vertex) is not of the type
    Y = from_qs_angles(alpha=QS_EXAMPLE4["gamma"], beta=QS_EXAMPLE4["beta"], gamma=QS_EXAMPLE4["alpha"],
                       delta=QS_EXAMPLE4["delta"])
    assert np.max(np.abs(equimodular_residuals(Y, ()))) > 1e-3


def test_batched_closure_agrees_with_the_curve_code():
    """numeric.design.elliptic's batched closure (used by the Newton Jacobian) is
    numeric.design.curve.central_candidates' smallest closure residual, sign included."""
    from numeric.design.curve import central_candidates
    from numeric.design.elliptic import _closure_batch, equimodular_residuals
    rng = np.random.default_rng(4)
    X = rng.uniform(0.6, 2.4, (6, 16))
    samples = (0.3, 0.7, 1.1)
    with np.errstate(all="ignore"):
        got = _closure_batch(X.reshape(-1, 4, 4), samples)
        for b in range(6):
            _, res = central_candidates(X[b].reshape(2, 2, 4), np.tan(np.array(samples) / 2))
            for s in range(3):
                r = res[s][np.isfinite(res[s])]
                want = r[np.argmin(np.abs(r))] if r.size else np.nan
                assert (np.isnan(want) and np.isnan(got[b, s])) or abs(got[b, s] - want) < 1e-15
            assert np.allclose(equimodular_residuals(X[b], samples), equimodular_residuals(X, samples)[b],
                               equal_nan=True, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["voss", "isogonal", "orthodiagonal", "trapezoidal", "linear_conjugate", "chimera",
                                  "linear_compound", "trivial"])
def test_batched_residuals_equal_the_single_ones(name):
    """The residuals take a batch (B, 16) (the Newton Jacobian's 32 evaluations in one call): each row
    equals the residuals of that row alone (rounding), for every discrete choice of the type."""
    import itertools
    from numeric.design.types import TYPES
    t = TYPES[name]
    rng = np.random.default_rng(4)
    X = np.stack([t.guess(rng) for _ in range(6)])
    extra = {"normalised": True} if t.normalised else {}
    keys = list(t.choices)
    for combo in itertools.islice(itertools.product(*(t.choices[k] for k in keys)), 6):
        p = dict(zip(keys, combo))
        with np.errstate(all="ignore"):
            R = t.residuals(X, **p, **extra)
            one = np.stack([t.residuals(x, **p, **extra) for x in X])
        assert R.shape == one.shape and t.vectorised
        ok = np.isfinite(one)
        assert np.array_equal(ok, np.isfinite(R))
        assert np.allclose(R[ok], one[ok], rtol=1e-13, atol=1e-15)
