"""Automatic parametric overbounds (thesis Sec. 6.3, 8.2).

References: a known minimum-phase filter (closed form) for the spectral factorization; for the
fit, bounds generated from a known stable filter times a random factor in [1, 1.3], which a
weight of the filter's order can cover with a median ratio below 1.3.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as cheb

from inferctl.errors import DataError
from inferctl.validate.overbound import OverboundOptions, fit_overbound, spectral_factor

TS = 1e-3


def _cheb_of(b: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients (in cos t) of |B(e^{jt})|^2: the autocorrelation of b."""
    r = np.correlate(b, b, mode="full")[b.size - 1:]  # r_0, r_1, ...
    return np.concatenate([[r[0]], 2 * r[1:]])


def test_spectral_factor_recovers_minimum_phase_filter():
    b = 2.0 * np.real(np.poly([0.5, 0.3j, -0.3j, -0.8]))
    got = spectral_factor(_cheb_of(b))
    np.testing.assert_allclose(got, b, rtol=1e-10, atol=1e-12)
    t = np.linspace(0, np.pi, 50)
    np.testing.assert_allclose(np.abs(np.polyval(got, np.exp(1j * t))) ** 2,
                               cheb.chebval(np.cos(t), _cheb_of(b)), rtol=1e-10)


def test_spectral_factor_rejects_sign_change():
    with pytest.raises(DataError, match="not positive"):
        spectral_factor(np.array([0.2, 1.0]))  # 0.2 + cos t < 0 near t = pi


def _resonant_filter() -> tuple[np.ndarray, np.ndarray]:
    """A 4th-order stable filter with a resonance near 185 Hz and a notch near 60 Hz (1 kHz)."""
    pole = 0.97 * np.exp(1j * 2 * np.pi * 185 * TS)
    zero = 0.95 * np.exp(1j * 2 * np.pi * 60 * TS)
    den = np.real(np.poly([pole, np.conj(pole), 0.9, 0.5]))
    num = 0.05 * np.real(np.poly([zero, np.conj(zero), 0.2, -0.4]))
    return num, den


def test_fit_covers_every_point_and_is_tight():
    num, den = _resonant_filter()
    rng = np.random.default_rng(0)
    f = np.concatenate([np.arange(1.0, 500.0), np.arange(0.5, 500.0)])  # two grids
    w = 2 * np.pi * f
    mag = np.abs(np.polyval(num, np.exp(1j * w * TS)) / np.polyval(den, np.exp(1j * w * TS)))
    gamma = mag * rng.uniform(1.0, 1.3, f.size)
    ob = fit_overbound(w, gamma, TS, options=OverboundOptions(max_order=6, tightness_target=1.3))
    assert ob.min_ratio >= 1.0
    assert np.all(ob.magnitude(w) >= gamma)
    assert ob.order <= 4 and ob.tightness_median <= 1.3
    assert np.all(np.abs(np.roots(ob.denominator)) < 1)  # stable
    assert np.all(np.abs(np.roots(ob.numerator)) < 1)  # minimum phase
    zpk = ob.zpk_hz()
    # the resonance is found: a pole pair within 5 Hz of 185 Hz
    assert min(abs(p[1] - 185.0) for p in zpk["poles_hz"]) < 5.0  # type: ignore[union-attr]


def test_zero_gamma_points_and_bad_input():
    w = 2 * np.pi * np.arange(1.0, 100.0)
    g = np.where(np.arange(w.size) % 3 == 0, 0.0, 1.0 + 0.1 * np.sin(w / 50))
    ob = fit_overbound(w, g, TS, options=OverboundOptions(max_order=2))
    assert ob.min_ratio >= 1.0
    with pytest.raises(DataError, match="non-negative"):
        fit_overbound(w, -g, TS)
    with pytest.raises(DataError, match="Nyquist"):
        fit_overbound(2 * np.pi * np.array([100.0, 600.0]), np.ones(2), TS)
    with pytest.raises(DataError, match="NaN"):
        fit_overbound(w, np.where(g > 0, g, np.nan), TS)
