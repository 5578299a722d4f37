"""Stability margins against closed forms and python-control's stability_margins."""

import control
import numpy as np
import pytest

from inferctl.design.kexp import design_kexp
from inferctl.design.margins import loop_frd, margins_from_frd, margins_from_model
from inferctl.lti.frd import FrequencyResponse

TWO_PI = 2 * np.pi


def test_third_order_lag_closed_form():
    k = 2.0
    s = control.tf("s")
    m = margins_from_model(k / (s + 1) ** 3)
    # phase crossover: 3 atan(w) = 180 deg -> w = sqrt(3), |L| = k/8
    assert m.gain_margin_db == pytest.approx(20 * np.log10(8 / k), abs=1e-9)
    assert m.gain_margin_hz == pytest.approx(np.sqrt(3) / TWO_PI, rel=1e-9)
    # gain crossover: (1 + w^2)^(3/2) = k
    wc = np.sqrt(k ** (2 / 3) - 1)
    assert m.crossover_hz == pytest.approx(wc / TWO_PI, rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(180 - 3 * np.degrees(np.arctan(wc)), abs=1e-7)
    # modulus margin vs python-control (sm = min |1 + L|)
    _gm, _pm, sm, _wpc, _wgc, wms = control.stability_margins(k / (s + 1) ** 3)
    assert m.modulus_margin_db == pytest.approx(-20 * np.log10(sm), abs=1e-7)
    assert m.modulus_margin_hz == pytest.approx(wms / TWO_PI, rel=1e-5)


def test_integrator_lag_closed_form():
    k = 5.0
    s = control.tf("s")
    m = margins_from_model(k / (s * (s + 1)))
    wc = np.sqrt((-1 + np.sqrt(1 + 4 * k**2)) / 2)
    assert m.crossover_hz == pytest.approx(wc / TWO_PI, rel=1e-9)
    assert m.phase_margin_deg == pytest.approx(90 - np.degrees(np.arctan(wc)), abs=1e-7)
    assert np.isinf(m.gain_margin_db) and np.isnan(m.gain_margin_hz)
    # |1 + L|^2 = |(jw)(jw+1) + k|^2 / |jw(jw+1)|^2, minimum found numerically by python-control
    sm = control.stability_margins(k / (s * (s + 1)))[2]
    assert m.modulus_margin_db == pytest.approx(-20 * np.log10(sm), abs=1e-6)


def test_delay_loop_closed_form_model_and_frd():
    K, T = 10.0, 0.01
    def loop(w):
        return K * np.exp(-1j * w * T) / (1j * w)
    pm_exact = 90 - np.degrees(K * T)  # w_c = K
    gm_exact = 20 * np.log10(np.pi / (2 * K * T))  # w_pc = pi/(2T)
    m = margins_from_model(loop, f_min_hz=0.01, f_max_hz=1e3)
    assert m.phase_margin_deg == pytest.approx(pm_exact, abs=1e-9)
    assert m.crossover_hz == pytest.approx(K / TWO_PI, rel=1e-10)
    assert m.gain_margin_db == pytest.approx(gm_exact, abs=1e-9)
    assert m.gain_margin_hz == pytest.approx(1 / (4 * T), rel=1e-10)
    # sampled data (400 log points over 5 decades): interpolation accuracy
    w = np.geomspace(0.1, 1e4, 400)
    md = margins_from_frd(FrequencyResponse(w, loop(w)))
    assert md.phase_margin_deg == pytest.approx(pm_exact, abs=2e-3)
    assert md.gain_margin_db == pytest.approx(gm_exact, abs=2e-3)
    assert md.gain_margin_hz == pytest.approx(1 / (4 * T), rel=1e-4)
    assert md.modulus_margin_db == pytest.approx(m.modulus_margin_db, abs=1e-4)


def test_resonant_loop_vs_python_control_continuous_and_discrete():
    s = control.tf("s")
    wn = TWO_PI * 35
    gy = 1e-3 * (s**2 + 0.02 * wn * s + (0.8 * wn) ** 2) / (s**2 * (s**2 + 0.04 * wn * s + wn**2))
    K = design_kexp(gy).K_continuous
    L = control.series(K, control.ss(gy))
    gm, pm, sm, _wpc, _wgc, _wms = control.stability_margins(L)
    m = margins_from_model(L)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-5)
    assert m.gain_margin_db == pytest.approx(20 * np.log10(gm), abs=1e-5)
    assert m.modulus_margin_db == pytest.approx(-20 * np.log10(sm), abs=1e-5)
    # discrete loop (Tustin at 1 ms)
    Ld = control.sample_system(L, 1e-3, method="tustin")
    gm, pm, sm, *_ = control.stability_margins(Ld)
    md = margins_from_model(Ld)
    assert md.phase_margin_deg == pytest.approx(pm, abs=1e-5)
    assert md.gain_margin_db == pytest.approx(20 * np.log10(gm), abs=1e-5)
    assert md.modulus_margin_db == pytest.approx(-20 * np.log10(sm), abs=1e-4)
    # the same from an FRF on a dense grid
    w = np.geomspace(TWO_PI * 0.5, TWO_PI * 499, 3000)
    mf = margins_from_frd(loop_frd(FrequencyResponse.from_system(control.ss(gy), w), K))
    assert mf.phase_margin_deg == pytest.approx(m.phase_margin_deg, abs=1e-3)
    assert mf.gain_margin_db == pytest.approx(m.gain_margin_db, abs=1e-3)
    assert mf.modulus_margin_db == pytest.approx(m.modulus_margin_db, abs=1e-3)
