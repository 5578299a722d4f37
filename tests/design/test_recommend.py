"""The deployment rule (issue 17 item 3, issue 18 item 3): each branch on hand-made candidates."""

import math

import pytest

from inferctl.design.recommend import (
    NO_TRACKING,
    TIE_RTOL,
    Candidate,
    eligibility,
    recommend_controller,
    tie_tolerance,
)
from inferctl.design.step_metrics import StepMetrics
from inferctl.errors import DataError

OK = StepMetrics(1.004, 20.0, 0.3, 0.05, 2.0, 5e-5)
LOW = StepMetrics(0.26, 0.0, math.inf, math.inf, 1.0, 5e-5)
EDGE = StepMetrics(1.0 + 0.0099, 0.0, 0.3, 0.05, 1.0, 5e-5)  # inside 1 %


def _c(name, p9, *, p4=None, twin=True, sm=OK, st=OK, jt=5.0):
    return Candidate(name, p9, p4, 4.0, jt, twin, sm, st)


def test_smallest_guarantee_among_those_that_track():
    cs = [_c("K9_RP", 9.0, sm=LOW, st=LOW), _c("K4_RP", 40.0), _c("K_exp", 150.0),
          _c("K9_NP", math.inf), _c("K9_RP_dc", 12.0, sm=EDGE, st=EDGE)]
    r = recommend_controller(cs, has_twin=True)
    assert r.name == "K9_RP_dc" and r.caveat is None and r.tracks
    assert r.J_wc_p9 == 12.0 and r.J_truth == 5.0
    assert "smallest guaranteed worst case" in r.reason
    # the order of the input does not change the choice
    assert recommend_controller(cs[::-1], has_twin=True).name == "K9_RP_dc"


def test_unstable_on_the_twin_is_excluded_and_tracking_is_checked_on_the_twin():
    cs = [_c("A", 5.0, twin=False), _c("B", 6.0, st=LOW), _c("C", 7.0)]
    assert recommend_controller(cs, has_twin=True).name == "C"
    # without a twin, stability and steps on it are not asked for
    r = recommend_controller([_c("A", 5.0, twin=None, st=None, jt=None), _c("C", 7.0)],
                             has_twin=False)
    assert r.name == "A" and r.J_truth is None and not r.has_twin


def test_robust_stability_on_p4_alone_counts():
    c = _c("K4", math.inf, p4=4.0)
    assert eligibility(c, has_twin=True)["robustly_stable"]
    assert not eligibility(_c("X", math.inf, p4=None), has_twin=True)["robustly_stable"]


def test_no_controller_tracks_gives_the_best_guarantee_with_the_caveat():
    cs = [_c("K9_RP", 9.0, sm=LOW, st=LOW), _c("K4_RP", 40.0, sm=LOW, st=LOW),
          _c("K9_NP", math.inf, sm=LOW, st=LOW)]
    r = recommend_controller(cs, has_twin=True)
    assert r.name == "K9_RP" and r.caveat == NO_TRACKING and not r.tracks
    assert NO_TRACKING in r.reason


def test_none_robustly_stable():
    r = recommend_controller([_c("A", math.inf), _c("B", None)], has_twin=True)
    assert r.caveat is not None and "robustly stable" in r.caveat


def test_bad_input():
    with pytest.raises(DataError, match="empty"):
        recommend_controller([], has_twin=True)
    with pytest.raises(DataError, match="duplicate"):
        recommend_controller([_c("A", 1.0), _c("A", 2.0)], has_twin=True)


def test_a_tie_within_the_tolerance_goes_to_the_lowest_order():
    """Merged main, default run: K9_RP 7.509257 (92 states), K9_RP_dc 7.509247 (92), K9_RP_red
    7.509183 (35): 1e-5 apart, far below J_WC's accuracy (TIE_RTOL = 3 %)."""
    def c(name, p9, order):
        return Candidate(name, p9, None, 7.3, 7.4, True, OK, OK, order)
    cs = [c("K9_RP", 7.509257, 92), c("K9_RP_dc", 7.509247, 92), c("K9_RP_red", 7.509183, 35)]
    assert recommend_controller(cs, has_twin=True).name == "K9_RP_red"
    # rounding that reorders the three does not change the choice
    cs2 = [c("K9_RP", 7.509183, 92), c("K9_RP_dc", 7.509247, 92), c("K9_RP_red", 7.509257, 35)]
    assert recommend_controller(cs2, has_twin=True).name == "K9_RP_red"
    # beyond the tolerance the smaller J_WC wins whatever its order
    cs3 = [c("K9_RP", 7.509183 * (1 - 2 * TIE_RTOL), 92), c("K9_RP_red", 7.509183, 35)]
    assert recommend_controller(cs3, has_twin=True).name == "K9_RP"


def test_a_reduced_controller_at_its_own_tolerance_still_ties():
    """The same records under two BLAS kernels (issue 16, K-steps at 1.01): K9_RP_dc 6.311147 /
    6.311174 (112 states) and K9_RP_red 6.437624 / 6.432406 (30), i.e. 1.0200 and 1.0192 times:
    the reduction stops at its 2 % and the refined grid adds 0.06 %.  With a tie of exactly the
    reduction's 2 % the choice flipped; the tie of the reduction's accuracy plus TIE_MARGIN
    gives one answer for both, and a tie set below it gives the flip back (the reference)."""
    def c(name, p9, order):
        return Candidate(name, p9, None, 7.3, 7.4, True, OK, OK, order)
    for dc, red in ((6.311146954, 6.437623539), (6.311173519, 6.432406095)):
        cs = [c("K9_RP_dc", dc, 112), c("K9_RP_red", red, 30)]
        r = recommend_controller(cs, has_twin=True, tie_rtol=tie_tolerance(0.02))
        assert (r.name, r.tie_rtol) == ("K9_RP_red", pytest.approx(0.03, rel=1e-12))
    flipped = {recommend_controller([c("K9_RP_dc", dc, 112), c("K9_RP_red", red, 30)],
                                    has_twin=True, tie_rtol=0.02).name
               for dc, red in ((6.311146954, 6.437623539), (6.311173519, 6.432406095))}
    assert flipped == {"K9_RP_dc", "K9_RP_red"}
    with pytest.raises(DataError, match="tie_rtol"):
        recommend_controller([c("A", 1.0, 1)], has_twin=True, tie_rtol=-0.1)
