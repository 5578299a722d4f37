"""Safe K_exp on an unknown plant: refined margins, pilot checks, delay estimate, tuning limits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from inferctl.design.kexp import KEXP_PARAMS, design_kexp
from inferctl.design.kexp_safe import (
    KexpLimits,
    check_pilot,
    estimate_delay_samples,
    margins_ok,
    pilot_gain_factor,
    refined_margins,
    tune_on_frf,
)
from inferctl.design.margins import margins_from_frd
from inferctl.errors import DataError
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.fem import engineer_model
from inferctl.plant.twin import DigitalTwin, TwinParams

W1 = 2 * np.pi * np.arange(1.0, 500.0)
WD = 2 * np.pi * np.arange(1.0, 499.9, 0.005)
P = KexpLimits()


def _twin(delay: int) -> DigitalTwin:
    return DigitalTwin.build(replace(TwinParams(), delay_samples=delay))


def _loop(tw: DigitalTwin, K, w):
    return tw.frf(w).data[:, 1, 0] * FrequencyResponse.from_system(K, w).data[:, 0, 0]


def test_refined_margins_match_a_dense_grid() -> None:
    """Reference: the same exact loop on a 0.005 Hz grid (issue 12: 18.4 dB on 1 Hz, 20.6 dB fine)."""
    tw = _twin(2)
    K = design_kexp(DigitalTwin.build().frf(W1)["y", "u"]).K_discrete
    coarse = margins_from_frd((W1, _loop(tw, K, W1)))
    fine = margins_from_frd((WD, _loop(tw, K, WD)))
    ref = refined_margins(W1, _loop(tw, K, W1))
    assert abs(coarse.modulus_margin_db - fine.modulus_margin_db) > 2.0
    assert ref.modulus_margin_db == pytest.approx(fine.modulus_margin_db, abs=0.01)
    assert ref.phase_margin_deg == pytest.approx(fine.phase_margin_deg, abs=0.01)
    assert ref.gain_margin_db == pytest.approx(fine.gain_margin_db, abs=0.01)


def test_delay_estimate_closed_form() -> None:
    """Reference: G(jw) e^{-j w 3 T} against G has a delay of exactly 3 samples."""
    g = engineer_model()[1, 0]
    data = FrequencyResponse.from_system(g, W1).data * np.exp(-3j * W1 * 1e-3)[:, None, None]
    gy = FrequencyResponse(W1, data)
    assert estimate_delay_samples(gy, g, 1e-3) == pytest.approx(3.0, abs=1e-9)


def test_pilot_checks() -> None:
    """Reference: a periodic sine (ratio 0), one growing by e per period (ratio near 1 - 1/e), inf."""
    n = 100
    t = np.arange(6 * n)
    sine = np.sin(2 * np.pi * t / n)
    ok = check_pilot(sine, sine, n, P)
    assert ok.ok and ok.periodicity_ratio == pytest.approx(0.0, abs=1e-12)
    grow = sine * np.exp(t / n)
    bad = check_pilot(sine, grow, n, P)
    assert not bad.periodic and bad.periodicity_ratio == pytest.approx(1 - np.exp(-1), rel=0.05)
    assert not check_pilot(np.full(6 * n, np.inf), sine, n, P).bounded
    assert not check_pilot(100.0 * sine, sine, n, P).bounded


def test_pilot_gain_factor_for_a_long_delay() -> None:
    """Reference: the FEM loop with 3.5 samples of delay has -4.2 dB gain margin at the FEM gain,
    so the factor must bring it to >= 3 dB (a factor <= 10^(-7.2/20) = 0.44)."""
    g = engineer_model()[1, 0]
    k = design_kexp(g)
    f_def, m_def = pilot_gain_factor(g, k, P)
    assert f_def == 1.0 and m_def.gain_margin_db == pytest.approx(6.92, abs=0.05)
    f, m = pilot_gain_factor(g, k, replace(P, pilot_assumed_delay_samples=3.5))
    assert f <= 10 ** (-7.2 / 20) and m.gain_margin_db >= 3.0


def test_tuning_keeps_a_good_kexp_and_fixes_a_delayed_plant() -> None:
    """Reference: the default twin's exact FRF (margins 9.9 dB / 19.3 deg / 10 dB meet the
    defaults, so the result is design_kexp's); three samples of delay: the result is checked on a
    dense grid of the exact FRF, independently of the refinement."""
    g0 = DigitalTwin.build().frf(W1)["y", "u"]
    t0 = tune_on_frf(g0, params=design_kexp(g0).params, crossover_hz=11.0, ts_s=1e-3, limits=P)
    assert t0.gain_factor == 1.0 and not t0.corners_adapted
    assert t0.kexp.k == design_kexp(g0).k
    tw = _twin(3)
    g3 = tw.frf(W1)["y", "u"]
    t3 = tune_on_frf(g3, params=KEXP_PARAMS, crossover_hz=11.0, ts_s=1e-3, limits=P)
    assert not margins_ok(t3.margins_at_target, P)
    dense = margins_from_frd((WD, _loop(tw, t3.kexp.K_discrete, WD)))
    assert margins_ok(dense, P)
    assert dense.crossover_hz >= P.min_crossover_ratio * 11.0


def test_no_kexp_names_delay_and_margins() -> None:
    """Reference: limits no lead-lag can meet (80 deg phase margin)."""
    g3 = _twin(3).frf(W1)["y", "u"]
    with pytest.raises(DataError, match=r"delay of 2\.50 samples.*margins are"):
        tune_on_frf(g3, params=KEXP_PARAMS, crossover_hz=11.0, ts_s=1e-3,
                    limits=replace(P, min_phase_margin_deg=80.0), delay_samples=2.5)
