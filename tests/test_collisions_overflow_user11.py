"""algebra.collisions._segment_segment on long, parallel edges (user11): the divisor of the closest point's
parameter is bounded below by the parallel threshold, so a mesh scaled by 1e6 (den ~ 0 beside a*e ~ 1e24)
raises no overflow warning; where the quotient is used the values are the old formula's, bit for bit."""
import warnings

import numpy as np

from algebra.collisions import CollisionOptions, _PARALLEL, _TINY, _dot, _norm, _segment_segment, check_collisions


def _old_segment_segment(p1, q1, p2, q2):
    """algebra.collisions._segment_segment before user11 (verbatim)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
    den = a * e - b * b
    tiny = _TINY
    s = np.where(den > _PARALLEL * a * e, np.clip((b * f - c * e) / np.maximum(den, tiny), 0.0, 1.0), 0.0)
    t = (b * s + f) / np.maximum(e, tiny)
    s = np.where(t < 0, np.clip(-c / np.maximum(a, tiny), 0.0, 1.0),
                 np.where(t > 1, np.clip((b - c) / np.maximum(a, tiny), 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return _norm((p1 + s[..., None] * d1) - (p2 + t[..., None] * d2))


def _two_squares(scale):
    sq = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    X = np.concatenate([sq, sq + [1 + 1.2e-9 * 0.6, 1 + 1.2e-9 * 0.8, 0.0]]) * scale
    return X[None], np.array([[0, 1, 2, 3], [4, 5, 6, 7]])


def test_a_large_mesh_with_parallel_edges_raises_no_overflow_and_keeps_its_report():
    P, F = _two_squares(1e6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rep = check_collisions(P, F, CollisionOptions(continuous=False))
    ref = check_collisions(*_two_squares(1.0), CollisionOptions(continuous=False))
    assert rep.status == ref.status == "collision-free"
    assert rep.closest_approach["exact"] and abs(rep.closest_approach["gap"] - 1.2e-9) < 1e-15


def test_the_same_bits_as_the_old_formula():
    rng = np.random.default_rng(11)
    p1, q1, p2, q2 = (rng.normal(size=(4000, 3)) for _ in range(4))
    par = rng.random(4000) < 0.3                    # a third parallel (or nearly), some degenerate
    q2[par] = p2[par] + (q1[par] - p1[par]) * rng.normal(size=(par.sum(), 1)) * (1 + 1e-9 * rng.normal(size=(par.sum(), 1)))
    q1[:20] = p1[:20]
    for scale in (1e-6, 1.0, 1e6):
        with np.errstate(all="ignore"):
            old = _old_segment_segment(p1 * scale, q1 * scale, p2 * scale, q2 * scale)
        new = _segment_segment(p1 * scale, q1 * scale, p2 * scale, q2 * scale)
        assert np.array_equal(old, new)
