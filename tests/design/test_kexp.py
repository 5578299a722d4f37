"""K_exp (eq. 4.19 corrected): gain for an 11 Hz first crossover, closed forms."""

import control
import numpy as np
import pytest

from inferctl.design.kexp import KEXP_PARAMS, design_kexp, gy_magnitude_at
from inferctl.lti.frd import FrequencyResponse

TWO_PI = 2 * np.pi


def _unit_mag(w):
    # |C_1(jw)| of the corrected eq. (4.19), written out factor by factor
    fz, fp, fi, fr = 3.67, 77.0, 2.75, 121.0
    def r(f):
        return np.sqrt(1 + (w / (TWO_PI * f)) ** 2)
    return r(fz) / r(fp) * r(fi) / w / r(fr)


def test_double_integrator_closed_form_gain():
    b = 2.0e-2  # Gy = b / s^2 (m/A)
    gy = control.tf([b], [1, 0, 0])
    res = design_kexp(gy)
    wc = TWO_PI * 11
    k_exact = wc**2 / (b * _unit_mag(wc))
    assert res.k == pytest.approx(k_exact, rel=1e-12)
    assert res.crossover_hz == pytest.approx(11.0, rel=1e-9)
    assert res.params.fz_hz == 3.67 and res.params.fr_hz == 121.0
    # K_discrete is the Tustin map of K_continuous: close at low frequency, exact at DC-ish
    w = TWO_PI * 1.0
    kc = complex(res.K_continuous(1j * w))
    kd = complex(res.K_discrete(np.exp(1j * w * 1e-3)))
    assert abs(kd / kc - 1) < (w * 1e-3) ** 2


def test_frd_path_interpolates_exactly_for_power_law():
    # |b / w^2| is linear in log-log, so log-magnitude interpolation is exact off-grid
    b = 2.0e-2
    f = np.linspace(1.0, 30.0, 30)  # 1 Hz grid: 11.3 Hz is between points
    frf = FrequencyResponse.from_hz(f, -b / (TWO_PI * f) ** 2)
    assert gy_magnitude_at(frf, 11.3) == pytest.approx(b / (TWO_PI * 11.3) ** 2, rel=1e-12)
    res = design_kexp(frf, crossover_hz=11.3)
    wc = TWO_PI * 11.3
    assert res.k == pytest.approx(wc**2 / (b * _unit_mag(wc)), rel=1e-12)
    assert res.crossover_hz == pytest.approx(11.3, rel=2e-3)
    assert KEXP_PARAMS.gain == 1.0
