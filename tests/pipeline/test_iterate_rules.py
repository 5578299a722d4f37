"""The safeguards of the iteration (issue 21, docs/iterate.md), on records made up for the purpose.

References: the rules themselves (a candidate that does not stabilize the model or has an
infinite J_WC never goes in the loop; the returned step has the smallest J_WC; a larger J_WC
ends the iteration; both relative changes below the tolerance end it as converged).
"""

import math

import pytest

from inferctl.errors import DataError
from inferctl.pipeline.iterate import IterateOptions, _decide, step_number
from inferctl.pipeline.iterate_record import IterationRecord


def _rec(step, J, J_wc):
    return IterationRecord(step, f"step_{step}", "K_exp", "K9_RP", J, J_wc, None, None, None, None,
                           None, None, None, None, 0.1, 0.1, None, None, None, 1.0)


OPT = IterateOptions(max_steps=4, rel_tol=0.01)


def test_an_unsafe_candidate_stops_and_keeps_the_best():
    recs = [_rec(0, 7.0, 7.3), _rec(1, math.inf, math.inf)]
    best, why = _decide(recs, 0, OPT)
    assert best == 0 and "does not stabilize the identified model" in why
    best, why = _decide([_rec(0, 7.0, math.inf)], 0, OPT)
    assert best == 0 and "not robustly stable" in why


def test_a_larger_worst_case_stops_and_the_earlier_controller_is_returned():
    recs = [_rec(0, 7.0, 7.3), _rec(1, 6.5, 6.9), _rec(2, 6.4, 7.0)]
    assert _decide(recs[:2], 0, OPT) == (1, None)
    best, why = _decide(recs, 1, OPT)
    assert best == 1 and "monotone safeguard keeps K^1" in why


def test_small_changes_stop_as_converged():
    recs = [_rec(0, 7.0, 7.3), _rec(1, 6.99, 7.29)]
    best, why = _decide(recs, 0, OPT)
    assert best == 1 and why.startswith("converged at step 1")
    # J on the model still moving by 2 %: not converged
    assert _decide([_rec(0, 7.0, 7.3), _rec(1, 6.86, 7.29)], 0, OPT) == (1, None)


@pytest.mark.parametrize(("kw", "match"), [
    ({"max_steps": 0}, "max_steps"), ({"max_steps": True}, "max_steps"),
    ({"rel_tol": -0.1}, "rel_tol"), ({"controller": "K9_NP"}, "controller must be one of"),
])
def test_bad_options_are_one_line_errors(kw, match):
    with pytest.raises(DataError, match=match):
        IterateOptions(**kw)


def test_step_number_of_a_folder():
    assert step_number("out/step_3") == 3 and step_number("out/run") is None
