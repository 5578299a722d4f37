"""The invariant self-check (report.invariants): a consistent results dict passes, each planted
contradiction is found, and a loaded results.json (nulls, {"real", "imag"}) reads the same.

References: Sec. 7.1 (the nominal model is in the set: J_WC >= J); the band construction of Ch. 6
(the nominal lies in its own band); Pintelon and Schoukens (2012), Ch. 4 (the total variance of
the BLA holds the noise variance); the rule of design.recommend.
"""

import copy
import json
import math

import numpy as np
import pytest
from report_results_factory import recorded_results, twin_results
from scipy.stats import chi2

from inferctl._io import json_default
from inferctl.report.invariants import NOISE_ALPHA, check_invariants


def _codes(r):
    return sorted(v.code for v in check_invariants(r))


def _as_json(r):
    text = json.dumps(r, default=json_default).replace("Infinity", "null").replace("NaN", "null")
    return json.loads(text)


def test_consistent_results_pass_in_memory_and_as_json():
    r = twin_results()
    assert check_invariants(r) == []
    assert check_invariants(_as_json(r)) == []
    assert check_invariants(recorded_results()) == []
    assert check_invariants({}) == []  # a run that stopped early has nothing to contradict


def test_planted_worst_case_below_nominal():
    r = twin_results()
    r["robust"]["J"]["K_exp"]["J_wc"]["P9"] = 153.0  # below J9 on the model, 154.0
    v = check_invariants(r)
    assert [x.code for x in v] == ["jwc_ge_j"] and "K_exp" in v[0].message
    # within the stated tolerance (1e-4 relative) it passes
    r["robust"]["J"]["K_exp"]["J_wc"]["P9"] = 154.0 * (1 - 0.5e-4)
    assert check_invariants(r) == []


def test_planted_truth_of_an_unstable_loop():
    r = twin_results()
    r["fem_design"]["J_truth"]["K4_NP"] = {"J4": 6.17, "J9": 17.5}  # issue 18: K4_NP_fem 17.5
    assert _codes(r) == ["no_truth_for_unstable"]
    r = twin_results()
    r["robust"]["stable_on_twin"]["K4_RP"] = False
    assert _codes(r) == ["no_truth_for_unstable"]


def test_planted_band_without_its_nominal():
    r = twin_results()
    band = r["figures"]["fig6_10"]["Nz"]
    band["mag_max"] = band["mag_max"].copy()
    band["mag_max"][10] = 0.5 * abs(band["nominal"][10])
    v = check_invariants(r)
    assert [x.code for x in v] == ["band_contains_nominal"] and "11 Hz" in v[0].message
    assert _codes(_as_json(r)) == ["band_contains_nominal"]


def test_noise_above_total_beyond_its_scatter():
    r = twin_results()
    M, P, n = 8, 140, 100
    nu_t, nu_n = 2 * (M - 1), 2 * M * (P - 1)
    a = NOISE_ALPHA / n
    floor = (chi2.ppf(a, nu_t) / nu_t) / (chi2.ppf(1 - a, nu_n) / nu_n)
    d = r["figures"]["fig_bla"]
    # inside the scatter (the total std 0.9 of the noise's: a 1.2-sigma low draw for M = 8)
    assert check_invariants(r) == []
    d["std_total_y"] = d["std_total_y"].copy()
    d["std_total_y"][3] = 0.99 * math.sqrt(floor)  # just beyond the Bonferroni bound
    v = check_invariants(r)
    assert [x.code for x in v] == ["noise_le_total"] and "4 Hz" in v[0].message
    d["std_total_y"][3] = 1.01 * math.sqrt(floor)
    assert check_invariants(r) == []


def test_noise_check_false_alarm_rate_without_distortion():
    """Monte Carlo: with no distortion (total and noise of the same variance) the check fires in
    at most NOISE_ALPHA of the runs (Bonferroni bound); 2000 runs, bound plus 4 binomial sigmas."""
    rng = np.random.default_rng(1)
    M, P, n, runs = 8, 140, 100, 2000
    r = twin_results()
    fired = 0
    for _ in range(runs):
        vt = rng.chisquare(2 * (M - 1), n) / (2 * (M - 1))
        vn = rng.chisquare(2 * M * (P - 1), n) / (2 * M * (P - 1))
        r["figures"]["fig_bla"].update(std_total_z=np.sqrt(vt), std_noise_z=np.sqrt(vn),
                                       std_total_y=np.ones(n), std_noise_y=np.ones(n))
        fired += bool(check_invariants(r))
    assert fired / runs <= NOISE_ALPHA + 4 * math.sqrt(NOISE_ALPHA / runs)


@pytest.mark.parametrize("plant", ["K9_RP", "K9_NP", "K4_RP"])
def test_planted_wrong_recommendation(plant):
    r = twin_results()
    r["summary"]["recommended"]["name"] = plant
    # K9_RP: smaller J_WC but does not track; K9_NP: not robustly stable; K4_RP: not the smallest
    assert _codes(r) and set(_codes(r)) == {"recommended_rule"}


def test_no_caveat_needed_when_none_tracks():
    r = twin_results()
    for c in r["summary"]["candidates"].values():
        c["tracks"], c["eligible"] = False, False
    r["summary"]["recommended"].update(name="K9_RP", caveat="no controller tracks z", tracks=False)
    assert check_invariants(r) == []
    r["summary"]["recommended"]["name"] = "K4_RP"  # not the best J_WC among the robustly stable
    assert _codes(r) == ["recommended_rule"]


def test_does_not_modify_its_input():
    r = twin_results()
    before = copy.deepcopy(_as_json(r))
    check_invariants(r)
    assert _as_json(r) == before
