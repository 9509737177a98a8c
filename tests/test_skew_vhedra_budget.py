"""numeric.skew_vhedra.FIT_EVALUATIONS: the tangent descent stops on its evaluation budget.  The 2 x 2-face
T-net refined once (the chord carries no trial step back, so every one of the 14 halvings of every round ran
the Newton fallback: > 400 s before the budget) now finishes, its skew V-hedron fit marked stopped on the
budget, and the class route still chooses the T-net at rounding distance."""
from numeric.catalog import t_net
from numeric.skew_vhedra import FIT_EVALUATIONS
from qmm.pipelines import class_refine as cr
from qmm.pipelines.flexion import subdivided_reference


def test_two_by_two_t_net_refined_once_stops_on_the_budget_and_still_chooses_the_t_net():
    seq = t_net(2, 2, seed=2, n_positions=5)
    target = subdivided_reference(seq, 1, 0)
    earlier = {}
    for c in cr.CLASSES:
        earlier[c] = cr._candidate(c, seq, 1, 0, target, None, earlier)
    skew = earlier["skew_vhedron"]
    assert skew.fit is not None and skew.fit.stopped_on_budget
    assert skew.fit.evaluations >= FIT_EVALUATIONS
    fitted = [c for c in earlier.values() if c.distance is not None]
    chosen = min(fitted, key=lambda c: c.distance)
    assert chosen.name == "tnet" and chosen.distance < 1e-14
