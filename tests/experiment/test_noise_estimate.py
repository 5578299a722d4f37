"""The noise covariance of the period average (docs/noise.md): non-excited bins vs eq. (2.12).

Oracles: Monte Carlo over independent noise records (the variance of the period average is
measured directly, no estimator involved), the closed-form sample covariance of the periods
(eq. (2.12), ``noise_bins = 0``), and the chi-square law of the distortion test.
"""

import numpy as np
import pytest
from scipy import signal, stats

from inferctl.errors import DataError
from inferctl.experiment import spectra
from inferctl.experiment.bla import BestLinearApproximation
from inferctl.experiment.shaping import DISTORTION_TEST_LEVEL, distortion_significant
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.stage_bla import noise_consistency, scatter_band

N_PER, M_PER, R_MC = 64, 40, 300
BINS = np.arange(4, 32)


A_AR, SIG_W = 0.995, 0.01


def _leaky_noise(rng, n):
    """Strong slow noise (AR(1), pole 0.995, correlation length 200 samples > one period of 64)
    plus weak white noise: a 1-period DFT sees the slow part's change over the period (the
    "transient" term of a period window), the average over ``M_PER`` periods hardly."""
    slow = signal.lfilter([1.0], [1.0, -A_AR], rng.standard_normal(n))
    return slow + SIG_W * rng.standard_normal(n)


def _window_power(n_win, cycles):
    """Closed form E|sum_n x_n exp(-2 pi j cycles n / n_win)|^2 = sum_d (n_win - |d|) r(d) cos(.)
    for the stationary noise above: r(d) = a^|d| / (1 - a^2) + SIG_W^2 [d = 0]."""
    d = np.arange(-(n_win - 1), n_win)
    r = A_AR ** np.abs(d) / (1 - A_AR**2) + SIG_W**2 * (d == 0)
    return np.array([np.sum((n_win - np.abs(d)) * r * np.cos(2 * np.pi * c * d / n_win))
                     for c in np.atleast_1d(cycles)])


@pytest.fixture(scope="module")
def mc():
    rng = np.random.default_rng(7)
    means, v_nb, v_per = [], [], []
    for _ in range(R_MC):
        x = _leaky_noise(rng, (M_PER + 2) * N_PER)[2 * N_PER:]  # stationary start not needed:
        nb = spectra(x, N_PER, BINS, 0, periodicity="ignore")  # the AR decays in 2 periods
        per = spectra(x, N_PER, BINS, 0, periodicity="ignore", noise_bins=0)
        means.append(nb.mean[:, 0])
        v_nb.append(nb.variance[:, 0])
        v_per.append(per.variance[:, 0])
    means = np.array(means)
    var_mc = np.sum(np.abs(means - means.mean(0)) ** 2, axis=0) / (R_MC - 1)
    return var_mc, np.mean(v_nb, axis=0), np.mean(v_per, axis=0)


def _exact():
    """Closed forms: variance of the average, E of the neighbour and of the period estimate."""
    L, m, h = M_PER * N_PER, M_PER, 8
    var_mean = _window_power(L, BINS * m) / m**2  # the average is the long DFT at M k, / M
    offs = np.concatenate([np.arange(-h, 0), np.arange(1, h + 1)])
    nb = np.array([np.mean(_window_power(L, k * m + offs)) for k in BINS]) / m / m
    p1 = _window_power(N_PER, BINS)  # E|X_p(k)|^2 of one period
    per = m / (m - 1) * (p1 - var_mean) / m  # E of the sample variance over periods, / M
    return var_mean, nb, per


def test_non_excited_bins_estimate_the_variance_of_the_average(mc):
    var_mc, v_nb, _ = mc
    var_mean, nb_exact, _ = _exact()
    # Monte Carlo: var_mc has relative sd 1/sqrt(R - 1) = 0.058 per bin (every bin within 5 sd
    # of the closed form); the estimate's mean over R runs has sd ~1/sqrt(R 16) = 1.4 %
    assert np.all(np.abs(var_mc / var_mean - 1) < 5 * 0.058)
    assert np.all(np.abs(v_nb / nb_exact - 1) < 5 * 0.015)
    # and the closed form of the estimate is the variance of the average to within 3 %
    # (the spectrum's curvature over +-8 bins of the long DFT at f >= 4/64)
    assert np.all(np.abs(nb_exact / var_mean - 1) < 0.03)


def test_period_scatter_is_inflated_by_leakage(mc):
    # eq. (2.12) reads the slow noise's change over one period as noise of the average (for a
    # random walk exactly twice the variance at every bin: X_p(k) = sum_i e_i (W^ik - 1) /
    # (1 - W^k)); the average's own window does not.  Monte Carlo against the closed form.
    var_mc, _, v_per = mc
    var_mean, _, per_exact = _exact()
    assert np.all(np.abs(v_per / per_exact - 1) < 5 * 0.015 * np.sqrt(16 / 39))
    assert np.all(per_exact / var_mean > 1.5)
    assert np.median(v_per / var_mc) > 1.5


def test_white_noise_both_estimates_agree_and_dof_recorded():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((22 * N_PER, 2))
    nb = spectra(x, N_PER, BINS, 2)
    per = spectra(x, N_PER, BINS, 2, noise_bins=0)
    assert (nb.noise_dof, per.noise_dof) == (16, 19)  # h = max(ceil(20/8), 8) = 8; M - 1
    # white noise: per-period variance N sigma^2 (Parseval) for both; sample sd 1/sqrt(dof)
    # per bin, averaged over 28 bins and 2 channels: +-15 % is > 4 sd for the 16-sample one
    for sp in (nb, per):
        d = np.real(np.diagonal(sp.noise_covariance, axis1=1, axis2=2))
        assert np.mean(d) / N_PER == pytest.approx(1.0, rel=0.15)
    # noise_bins = 0 is exactly the sample covariance of the periods (eq. (2.12))
    xm = np.fft.rfft(x[2 * N_PER:].reshape(20, N_PER, 2), axis=1)[:, BINS, :]
    dev = xm - xm.mean(0)
    ref = np.einsum("mfi,mfj->fij", dev, dev.conj()) / 19
    np.testing.assert_allclose(per.noise_covariance, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_noise_bins_validated():
    x = np.zeros(5 * N_PER)
    with pytest.raises(DataError, match="noise_bins"):
        spectra(x, N_PER, BINS, 0, noise_bins=5)  # > M - 1 = 4
    with pytest.raises(DataError, match="noise_bins"):
        spectra(x, N_PER, BINS, 0, noise_bins=-1)


def test_distortion_test_false_alarm_rate_and_power():
    # C_s of M = 8 realizations of 3-vectors with covariance C_n (noise alone): the flagged
    # fraction is 1 - DISTORTION_TEST_LEVEL = 5 %; binomial sd over 4000 lines is 0.34 %, so
    # [3.5 %, 6.5 %] is > 4 sd.
    rng = np.random.default_rng(5)
    F, M, n = 4000, 8, 3
    A = rng.standard_normal((F, n, n)) + 1j * rng.standard_normal((F, n, n))
    c_n = A @ np.conj(np.swapaxes(A, 1, 2)) / n + np.eye(n)
    L = np.linalg.cholesky(c_n)
    w = (rng.standard_normal((M, F, n)) + 1j * rng.standard_normal((M, F, n))) / np.sqrt(2)
    t = np.einsum("fij,mfj->mfi", L, w) * np.sqrt(M)  # each realization: covariance M C_n
    dev = t - t.mean(0)
    c_s = np.einsum("mfi,mfj->fij", dev, dev.conj()) / (M * (M - 1))
    frac = np.mean(distortion_significant(c_s, c_n, M))
    assert DISTORTION_TEST_LEVEL == 0.95
    assert 0.035 < frac < 0.065
    # distortion: C_s + 2 C_n gives t = t_noise + 2 >= 2, above the 95 % quantile
    # chi2(42) / 42 = 1.38 whatever t_noise >= 0
    assert stats.chi2.ppf(DISTORTION_TEST_LEVEL, 2 * n * (M - 1)) / (2 * n * (M - 1)) < 2.0
    assert np.all(distortion_significant(c_s + 2.0 * c_n, c_n, M))


def test_scatter_band_and_noise_consistency():
    # closed form: 14 degrees of freedom (M = 8), 0.5 % and 99.5 % quantiles of chi2(14) / 14
    lo, hi = scatter_band(8)
    assert lo == pytest.approx(np.sqrt(stats.chi2.ppf(0.005, 14) / 14), rel=1e-12)
    assert hi == pytest.approx(np.sqrt(stats.chi2.ppf(0.995, 14) / 14), rel=1e-12)
    assert lo == pytest.approx(0.5395, abs=1e-4)
    F = 50
    om = 2 * np.pi * np.arange(1.0, F + 1)
    vn = np.ones((F, 2))
    vt = np.ones((F, 2))
    vt[7, 1] = 0.01  # std_total / std_noise = 0.1 at 8 Hz on y: below every edge
    b = BestLinearApproximation(FrequencyResponse(om, np.ones((F, 2, 1), complex), ("z", "y"), ("u",)),
                                vn, vt, 8, 100, np.ones((8, F, 2), complex), 8 * 100)
    nc = noise_consistency(b)
    assert nc["z"] == {"frac_below_band": 0.0, "min_ratio": 1.0, "min_ratio_hz": 1.0,
                       "all_above_simultaneous": True}
    assert nc["y"]["min_ratio"] == pytest.approx(0.1) and nc["y"]["min_ratio_hz"] == pytest.approx(8.0)
    assert nc["y"]["frac_below_band"] == pytest.approx(1 / F) and not nc["y"]["all_above_simultaneous"]
    assert nc["simultaneous_lower"] < lo
