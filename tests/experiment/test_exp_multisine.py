"""Multisine design and leakage (thesis Sec. 2.2.1, eq. (2.1)-(2.5), Fig. 2.2)."""

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.experiment import Multisine, design_multisine, dtft, rect_window_spectrum


# ---------------------------------------------------------------- leakage, Fig. 2.2 (T = 2 s)
def _windowed_sine(omega_u, t_s=2.0, ts=0.01):
    n = round(t_s / ts)
    k = np.arange(n)
    return np.sin(omega_u * k * ts), n, ts


def test_sine_on_grid_has_energy_in_one_bin():
    # Fig. 2.2b, blue: omega_u = 10 pi rad/s = 5 Hz is harmonic 10 of 1/T = 0.5 Hz
    x, n, _ = _windowed_sine(10 * np.pi)
    mag = np.abs(np.fft.rfft(x))
    assert np.argmax(mag) == 10
    # closed form: |X(10)| = N/2 for a unit sine on the grid
    assert mag[10] == pytest.approx(n / 2, rel=1e-12)
    others = np.delete(mag, 10)
    assert others.max() / mag[10] < 1e-12


def test_sine_off_grid_leaks_into_neighbours():
    # Fig. 2.2b, red: omega_u = 12.5 pi rad/s = 6.25 Hz lies between harmonics 12 and 13
    x, n, _ts = _windowed_sine(12.5 * np.pi)
    mag = np.abs(np.fft.rfft(x))
    peak = mag.max()
    for b in (11, 12, 13, 14):
        assert mag[b] / peak > 1e-2
    # half-bin leakage, closed form: |X(12)| ~ |W(0.5 * 2 pi / T)| / 2 = |1 / sin(pi / (2N))| / 2
    theta = 0.5 * 2 * np.pi / n
    approx = abs(np.sin(n * theta / 2) / np.sin(theta / 2)) / 2
    assert mag[12] == pytest.approx(approx, rel=0.05)  # the -omega_u image adds a few %


def test_dirichlet_kernel_closed_form_matches_dtft():
    # W(omega) = sum_{k<N} exp(-j omega k ts): closed form vs direct sum (eq. (2.4))
    n, ts = 200, 0.01
    w = np.linspace(0.0, np.pi / ts, 2001)
    direct = dtft(np.ones(n), w, ts)
    closed = rect_window_spectrum(w, n, ts)
    np.testing.assert_allclose(closed, direct, rtol=1e-9, atol=1e-9 * n)
    # zeros at every nonzero harmonic of 2 pi / T (Sec. 2.2.1)
    harm = 2 * np.pi * np.arange(1, n // 2) / (n * ts)
    assert np.max(np.abs(rect_window_spectrum(harm, n, ts))) < 1e-10 * n
    # the windowed sine is the sum of two shifted kernels: X = (W(w - wu) - W(w + wu)) / (2j)
    wu = 12.5 * np.pi
    x = np.sin(wu * np.arange(n) * ts)
    # rect_window_spectrum needs omega >= 0; W is Hermitian: W(-w) = conj(W(w))
    wm = _w_signed(w - wu, n, ts)
    wp = _w_signed(w + wu, n, ts)
    np.testing.assert_allclose(dtft(x, w, ts), (wm - wp) / 2j, rtol=1e-9, atol=1e-9 * n)


def _w_signed(w, n, ts):
    pos = rect_window_spectrum(np.abs(w), n, ts)
    return np.where(w >= 0, pos, np.conj(pos))


def test_window_spectrum_at_multiple_of_sampling_frequency():
    # theta = 2 pi: W = N (periodic spectrum, Sec. 2.2.1), closed-form limit branch
    n, ts = 10, 0.1
    val = rect_window_spectrum(np.array([0.0, 2 * np.pi / ts]), n, ts)
    np.testing.assert_allclose(np.abs(val), [n, n], rtol=1e-12)


# ---------------------------------------------------------------- multisine design
def test_default_design_is_thesis_identification_input():
    # Sec. 2.2.3: lines at every 1 Hz up to Nyquist, T = 1 s, fs = 1 kHz
    ms = design_multisine(rms=0.5, seed=1)
    assert ms.period_samples == 1000
    assert ms.period_s == pytest.approx(1.0)
    np.testing.assert_array_equal(ms.harmonics, np.arange(1, 500))
    np.testing.assert_allclose(ms.freqs_hz, np.arange(1, 500), rtol=1e-12)
    np.testing.assert_allclose(ms.omega_rad_s, 2 * np.pi * np.arange(1, 500), rtol=1e-12)
    x = ms.signal(3)
    assert x.shape == (3000,)
    assert np.sqrt(np.mean(x**2)) == pytest.approx(0.5, rel=1e-12)
    assert ms.rms == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_array_equal(x[:1000], x[2000:])
    spec = np.fft.rfft(x[:1000])
    excited = np.zeros(501, bool)
    excited[ms.harmonics] = True
    # exactly the requested harmonics, flat amplitudes A = rms * sqrt(2 / F)
    np.testing.assert_allclose(2 * np.abs(spec[excited]) / 1000, 0.5 * np.sqrt(2 / 499), rtol=1e-10)
    assert np.max(np.abs(spec[~excited])) < 1e-12 * np.max(np.abs(spec))
    np.testing.assert_allclose(spec[ms.harmonics], ms.spectrum(), rtol=1e-10)


def test_band_step_and_offset_grid():
    ms = design_multisine(f_min_hz=10, f_max_hz=20, harmonic_step=2)
    np.testing.assert_allclose(ms.freqs_hz, [10, 12, 14, 16, 18, 20])
    # Sec. 6.2.2: grid offset by 0.5 Hz needs T = 2 s; lines 0.5, 1.5, ..., 499.5 Hz
    off = design_multisine(period_s=2.0, grid_offset_hz=0.5, harmonic_step=2)
    np.testing.assert_allclose(off.freqs_hz, np.arange(500) + 0.5, rtol=1e-12)
    assert off.period_samples == 2000
    # f_max above Nyquist is clipped and the Nyquist bin is excluded
    top = design_multisine(ts_s=0.01, period_s=1.0, f_max_hz=1e6)
    assert top.freqs_hz[-1] == pytest.approx(49.0)


def test_crest_factor_schroeder_and_crest_below_random():
    rnd = [design_multisine(phases="random", seed=s).crest_factor for s in range(5)]
    sch = design_multisine(phases="schroeder").crest_factor
    crest = design_multisine(phases="crest", max_iter=200).crest_factor
    # random-phase multisines: crest factor ~ sqrt(2 ln N) ~ 3-4 (Gaussian amplitude)
    assert min(rnd) > 2.5
    # Schroeder phases give ~1.4-1.7 for a flat spectrum (Schroeder 1970)
    assert sch < 1.8
    assert crest <= sch
    assert crest < 0.95 * sch  # the clipping iteration improves on its Schroeder start
    assert crest >= 1.0  # max|x| >= rms(x) for any signal


def test_crest_factor_definition():
    ms = design_multisine(ts_s=0.01, f_min_hz=3, f_max_hz=3)  # single sine at a bin
    x = ms.one_period()
    assert ms.crest_factor == pytest.approx(np.max(np.abs(x)) / np.sqrt(np.mean(x**2)), rel=1e-12)
    assert ms.crest_factor == pytest.approx(np.sqrt(2), rel=1e-3)  # 100 samples, 3 periods


def test_design_errors_state_the_numbers():
    with pytest.raises(DataError, match=r"1000\.5 is not an integer"):
        design_multisine(ts_s=1e-3, period_s=1.0005)
    with pytest.raises(DataError, match=r"0\.5 Hz \* 1 s = 0\.5 is not an integer.*multiple of 2 s"):
        design_multisine(period_s=1.0, grid_offset_hz=0.5)
    with pytest.raises(DataError, match="no excited harmonics"):
        design_multisine(f_min_hz=600)
    with pytest.raises(DataError, match="phases must be"):
        design_multisine(phases="bogus")  # type: ignore[arg-type]
    with pytest.raises(DataError, match="no DC, no Nyquist"):
        Multisine(1e-3, 100, np.array([0, 1]), np.ones(2), np.zeros(2))
    with pytest.raises(DataError, match="n_periods must be a positive integer"):
        design_multisine().signal(0)


def test_seed_reproducible_and_distinct():
    a = design_multisine(seed=7)
    b = design_multisine(seed=7)
    c = design_multisine(seed=8)
    np.testing.assert_array_equal(a.phases, b.phases)
    assert np.max(np.abs(a.phases - c.phases)) > 0.1
