"""Warnings of the ``checks`` stage on the nominal designs (issue 12, item 3).

Reference: closed form on stub stage results: ``J9(truth, K9_NP) / J9(model, K9_NP) - 1``
above 15 % warns with the percentage; the measured delay is named only when ``K_exp`` had to
adapt its corners to it (the sweep's three-sample-delay plant: 3.56 samples, 22 %).
"""

from types import SimpleNamespace

from inferctl.pipeline.stage_checks import _nominal_warnings


def _up(jm, jt, *, adapted, delay=3.5554):
    truth = SimpleNamespace(J_truth={"K4_NP": {"J9": 4 * jt}, "K9_NP": {"J9": jt}},
                            stable_on_twin={"K9_NP": True})
    nominal = SimpleNamespace(J_model={"K4_NP": {"J9": 4 * jm}, "K9_NP": {"J9": jm}}, truth=truth)
    pilot = SimpleNamespace(delay_samples=delay, tuning=SimpleNamespace(corners_adapted=adapted))
    kexp = SimpleNamespace(pilot=pilot)
    return {"nominal": nominal, "kexp": kexp}


def test_truth_criterion_above_the_model_warns_and_names_an_adapted_delay():
    (w,) = _nominal_warnings(_up(6.891, 8.413, adapted=True))
    assert w.code == "model_underestimates_criterion"
    assert "22 % above the model's 6.891" in w.message and "3.56 samples of delay" in w.message
    (w,) = _nominal_warnings(_up(6.093, 7.063, adapted=False, delay=1.568))
    assert "16 % above" in w.message and "not explained by a delay" in w.message


def test_small_gap_gives_no_warning():
    assert _nominal_warnings(_up(6.0, 6.0 * 1.14, adapted=True)) == []


def _kexp_up(delay, f_hz):
    """A K_exp stage whose target tuning missed the phase margin at ``f_hz``."""
    from inferctl.design.kexp_safe import KexpLimits  # noqa: PLC0415

    lim = KexpLimits()
    m = SimpleNamespace(gain_margin_db=20.0, gain_margin_hz=150.0,
                        phase_margin_deg=lim.min_phase_margin_deg - 5.0, phase_margin_hz=f_hz,
                        modulus_margin_db=lim.max_sensitivity_db - 1.0, modulus_margin_hz=40.0)
    pilot = SimpleNamespace(tuning=SimpleNamespace(margins_at_target=m), delay_samples=delay)
    kexp = SimpleNamespace(limits=lim, pilot=pilot,
                           kexp=SimpleNamespace(K_discrete=SimpleNamespace(dt=1e-3)))
    return kexp, pilot


def test_kexp_adaptation_names_the_delay_only_when_it_lags():
    from inferctl.pipeline.stage_checks import _adaptation_cause  # noqa: PLC0415

    # 0.5 samples at 1 kHz lag 360 * 40 * 0.5e-3 = 7.2 deg at 40 Hz: the delay is named
    assert "delay of 0.50 samples beyond the model lags 7.2 deg" in _adaptation_cause(*_kexp_up(0.5, 40.0))
    # 0.1 samples lag 1.4 deg there: the plant near 40 Hz is named instead
    msg = _adaptation_cause(*_kexp_up(0.1, 40.0))
    assert "differs from the model near 40 Hz" in msg
    assert "lags only 1.4 deg" in msg
