"""Warnings of the ``checks`` stage on the nominal designs (issue 12, item 3).

Reference: closed form on stub stage results: ``J9(truth, K9_NP) / J9(model, K9_NP) - 1``
above 15 % warns with the percentage; the measured delay is named only when ``K_exp`` had to
adapt its corners to it (the sweep's three-sample-delay plant: 3.56 samples, 22 %).
"""

from types import SimpleNamespace

from inferctl.pipeline.stage_checks import _nominal_warnings


def _up(jm, jt, *, adapted, delay=3.5554):
    nominal = SimpleNamespace(J_model={"K4_NP": {"J9": 4 * jm}, "K9_NP": {"J9": jm}},
                              J_truth={"K4_NP": {"J9": 4 * jt}, "K9_NP": {"J9": jt}},
                              stable_on_twin={"K9_NP": True})
    kexp = SimpleNamespace(delay_samples=delay, tuning=SimpleNamespace(corners_adapted=adapted))
    return {"nominal": nominal, "kexp": kexp}


def test_truth_criterion_above_the_model_warns_and_names_an_adapted_delay():
    (w,) = _nominal_warnings(_up(6.891, 8.413, adapted=True))
    assert w.code == "model_underestimates_criterion"
    assert "22 % above the model's 6.891" in w.message and "3.56 samples of delay" in w.message
    (w,) = _nominal_warnings(_up(6.093, 7.063, adapted=False, delay=1.568))
    assert "16 % above" in w.message and "not explained by a delay" in w.message


def test_small_gap_gives_no_warning():
    assert _nominal_warnings(_up(6.0, 6.0 * 1.14, adapted=True)) == []
