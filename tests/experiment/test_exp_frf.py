"""Period spectra, averaging and covariance (thesis eq. (2.10)-(2.14)) and closed-loop FRFs.

Oracles: closed forms (DFT of a multisine), Monte Carlo over 200 noise realizations of a
known discrete LTI system (open loop with scipy.signal.lfilter; closed loop with our own
time-stepped loop in ``_exp_sim``), and ``scipy.signal.freqz`` of the true polynomials.
"""

import warnings

import numpy as np
import pytest
from _exp_sim import TS, N, Rec, default_loop, simulate
from scipy import signal

from inferctl.errors import DataError
from inferctl.experiment import (
    PeriodicityWarning,
    closed_loop_frf,
    design_multisine,
    nine_block_frf,
    spectra,
)
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete

N_MC = 200
SIGMA = 0.01
LOOP = default_loop()
MS = design_multisine(ts_s=TS, period_s=1.0, rms=1.0, seed=3)  # 31 lines, 1..31 Hz


def test_grid_of_test_multisine():
    assert MS.period_samples == N
    np.testing.assert_array_equal(MS.harmonics, np.arange(1, 32))


# ---------------------------------------------------------------- spectra basics
def test_mean_spectrum_equals_closed_form_multisine_dft():
    x = MS.signal(5)
    sp = spectra(x, N, MS.harmonics, n_transient=1)
    assert sp.n_periods_used == 4
    # eq. (2.4) of one period of sum A cos(2 pi h k / N + phi): N A exp(j phi) / 2
    np.testing.assert_allclose(sp.mean[:, 0], MS.spectrum(), rtol=1e-12)
    assert np.max(np.abs(sp.covariance)) < 1e-20 * np.max(np.abs(sp.mean)) ** 2
    assert sp.per_period.shape == (4, 31, 1)


def test_extra_samples_are_reported():
    x = MS.signal(3)[:-7]
    with pytest.raises(DataError, match=r"185 samples, which is 2 periods of 64 samples plus 57 extra"):
        spectra(x, N, MS.harmonics, 0)
    with pytest.raises(DataError, match=r"plus 7 extra sample\(s\)"):
        spectra(np.concatenate([MS.signal(3), np.zeros(7)]), N, MS.harmonics, 0)


def test_too_few_periods_and_bad_bins():
    with pytest.raises(DataError, match="only 1 remain"):
        spectra(MS.signal(3), N, MS.harmonics, n_transient=2)
    with pytest.raises(DataError, match="bins must lie in"):
        spectra(MS.signal(3), N, np.array([40]), 0)
    with pytest.raises(DataError, match="NaN or inf"):
        spectra(np.full(3 * N, np.nan), N, MS.harmonics, 0)


# ---------------------------------------------------------------- open loop Monte Carlo
def _open_loop_mc(m_periods, seed, n_tr=2):
    rng = np.random.default_rng(seed)
    u = MS.signal(m_periods + n_tr)
    y0 = signal.lfilter(LOOP.by, LOOP.ag, u)
    ys = y0 + SIGMA * rng.standard_normal((N_MC, u.size))
    est, var = [], []
    for y in ys:
        sp = spectra(np.column_stack([u, y]), N, MS.harmonics, n_tr, periodicity="ignore")
        uu = sp.mean[:, 0]
        est.append(sp.mean[:, 1] / uu)
        var.append(sp.covariance[:, 1, 1].real / np.abs(uu) ** 2)  # sigma_U = 0
    return np.array(est), np.array(var)


def _mc_var(est):
    return np.sum(np.abs(est - est.mean(axis=0)) ** 2, axis=0) / (est.shape[0] - 1)


@pytest.fixture(scope="module")
def open_loop_runs():
    return {m: _open_loop_mc(m, seed=100 + m) for m in (4, 8)}


def test_open_loop_frf_unbiased(open_loop_runs):
    g0 = LOOP.freq(MS.omega_rad_s)["Gy"]
    est, _ = open_loop_runs[4]
    z = np.abs(est.mean(axis=0) - g0) / np.sqrt(_mc_var(est) / N_MC)
    # sigma_U = 0: the estimator is linear in the noise, hence unbiased (Sec. 2.2.2)
    assert z.max() < 5.0
    assert np.mean(z**2) < 2.0  # ~1 for complex Gaussian errors (chi2_2 / 2)


def test_open_loop_estimated_variance_matches_monte_carlo(open_loop_runs):
    for m in (4, 8):
        est, var = open_loop_runs[m]
        ratio = _mc_var(est) / var.mean(axis=0)
        assert 0.8 < np.median(ratio) < 1.2, (m, np.median(ratio))
        assert 0.8 < np.mean(ratio) < 1.2, (m, np.mean(ratio))
        # white noise: sigma_Y^2 per period = N sigma^2 (Parseval), covariance of mean 1/M
        u_dft = np.abs(MS.spectrum())
        np.testing.assert_allclose(var.mean(axis=0), N * SIGMA**2 / m / u_dft**2, rtol=0.2)


def test_one_over_m_law(open_loop_runs):
    # eq. (2.13): doubling M halves the variance of the averaged spectrum
    est4, var4 = open_loop_runs[4]
    est8, var8 = open_loop_runs[8]
    mc_ratio = np.mean(_mc_var(est4)) / np.mean(_mc_var(est8))
    hat_ratio = np.mean(var4) / np.mean(var8)
    assert mc_ratio == pytest.approx(2.0, rel=0.2)
    assert hat_ratio == pytest.approx(2.0, rel=0.2)


# ---------------------------------------------------------------- periodicity check
def test_transient_is_detected():
    rng = np.random.default_rng(0)
    u = MS.signal(6)
    y = signal.lfilter(LOOP.by, LOOP.ag, u) + SIGMA * rng.standard_normal(u.size)
    k = np.arange(u.size)
    y_tr = y + 0.5 * 0.97**k * np.cos(0.3 * k)  # slowly decaying transient
    x = np.column_stack([u, y_tr])
    with pytest.raises(DataError, match="not periodic / transient not died out"):
        spectra(x, N, MS.harmonics, 0, periodicity="raise")
    with pytest.warns(PeriodicityWarning, match="increase n_transient"):
        spectra(x, N, MS.harmonics, 0, periodicity="warn")
    # after dropping 3 periods the transient (0.97^192 ~ 3e-3 of 0.5) is below the noise
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sp = spectra(x, N, MS.harmonics, 3, periodicity="raise")
    assert sp.transient_flagged <= sp.transient_allowed


def test_periodicity_check_false_alarms_rare():
    # F(2, 2(M-2)) at the 99.9 % level: ~0.1 % of (bin, channel) pairs flagged on pure noise
    rng = np.random.default_rng(1)
    flagged = []
    for _ in range(50):
        x = MS.signal(6)[:, None] + SIGMA * rng.standard_normal((6 * N, 2))
        sp = spectra(x, N, MS.harmonics, 0, periodicity="raise")
        flagged.append(sp.transient_flagged)
    assert np.mean(flagged) / (31 * 2) == pytest.approx(1e-3, abs=3e-3)


# ---------------------------------------------------------------- closed loop
def _cl_record(m_total, *, excite="r_u", vz=0.0, vy=0.0, sig=None):
    sig = MS.signal(m_total) if sig is None else sig
    zeros = np.zeros_like(sig)
    refs = {"r_z": zeros, "r_y": zeros, "r_u": zeros}
    refs[excite] = sig
    out = simulate(LOOP, refs["r_z"], refs["r_y"], refs["r_u"], vz, vy)
    return [Rec(TS, refs["r_z"], refs["r_y"], refs["r_u"], out["u"][i], out["y"][i], out["z"][i])
            for i in range(out["u"].shape[0])]


def test_closed_loop_noise_free_equals_truth():
    truth = LOOP.freq(MS.omega_rad_s)
    rec = _cl_record(6)[0]
    cl = closed_loop_frf(rec, MS, n_transient=3, periodicity="raise")
    s = truth["S"]
    np.testing.assert_allclose(cl.closed_loop.response("u", "r_u"), s, rtol=1e-10)
    np.testing.assert_allclose(cl.closed_loop.response("z", "r_u"), truth["Gz"] * s, rtol=1e-10)
    np.testing.assert_allclose(cl.closed_loop.response("y", "r_u"), truth["Gy"] * s, rtol=1e-10)
    # Sec. 2.2.3: G = (process sensitivity) / (sensitivity)
    np.testing.assert_allclose(cl.plant.response("z", "u"), truth["Gz"], rtol=1e-10)
    np.testing.assert_allclose(cl.plant.response("y", "u"), truth["Gy"], rtol=1e-10)
    assert cl.n_periods_used == 3
    assert cl.closed_loop.outputs == ("z", "y", "u")
    assert cl.closed_loop.inputs == ("r_u",)
    assert cl.plant.outputs == ("z", "y")
    assert cl.plant.timebase == Discrete(TS)
    np.testing.assert_allclose(cl.freqs_hz, np.arange(1, 32))


@pytest.fixture(scope="module")
def closed_loop_runs():
    rng = np.random.default_rng(7)
    m_total, n_tr = 6, 2
    n = m_total * N
    recs = _cl_record(m_total, vz=SIGMA * rng.standard_normal((N_MC, n)),
                      vy=SIGMA * rng.standard_normal((N_MC, n)))
    return [closed_loop_frf(r, MS, n_transient=n_tr, periodicity="ignore") for r in recs]


def test_closed_loop_unbiased_and_variance_matches_monte_carlo(closed_loop_runs):
    truth = LOOP.freq(MS.omega_rad_s)
    s = truth["S"]
    t0 = np.stack([truth["Gz"] * s, truth["Gy"] * s, s], axis=1)
    t = np.array([c.closed_loop.data[:, :, 0] for c in closed_loop_runs])  # (R, F, 3)
    var_hat = np.array([c.closed_loop.variance()[:, :, 0] for c in closed_loop_runs]).mean(0)
    var_mc = np.sum(np.abs(t - t.mean(0)) ** 2, axis=0) / (N_MC - 1)
    z = np.abs(t.mean(0) - t0) / np.sqrt(var_mc / N_MC)
    assert z.max() < 5.0  # unbiased: r_u exact, estimator linear in the noise
    ratio = var_mc / var_hat
    for j in range(3):
        assert 0.8 < np.median(ratio[:, j]) < 1.2, (j, np.median(ratio[:, j]))
        assert 0.8 < np.mean(ratio[:, j]) < 1.2, (j, np.mean(ratio[:, j]))
    # joint covariance: cross term (z, u) of the estimate vs Monte Carlo cross covariance
    dev = t - t.mean(0)
    cross_mc = np.sum(dev[:, :, 0] * np.conj(dev[:, :, 2]), axis=0) / (N_MC - 1)
    cross_hat = np.array([c.closed_loop.covariance[:, 0, 2] for c in closed_loop_runs]).mean(0)
    scale = np.sqrt(var_mc[:, 0] * var_mc[:, 2])
    assert np.median(np.abs(cross_mc - cross_hat) / scale) < 0.2


def test_closed_loop_plant_delta_method_variance(closed_loop_runs):
    truth = LOOP.freq(MS.omega_rad_s)
    g0 = np.stack([truth["Gz"], truth["Gy"]], axis=1)
    g = np.array([c.plant.data[:, :, 0] for c in closed_loop_runs])
    var_hat = np.array([c.plant.variance()[:, :, 0] for c in closed_loop_runs]).mean(0)
    var_mc = np.sum(np.abs(g - g.mean(0)) ** 2, axis=0) / (N_MC - 1)
    z = np.abs(g.mean(0) - g0) / np.sqrt(var_mc / N_MC)
    assert z.max() < 5.0  # bias of the ratio is O(1/SNR^2), invisible at this SNR
    ratio = var_mc / var_hat
    for j in range(2):
        assert 0.8 < np.median(ratio[:, j]) < 1.2, (j, np.median(ratio[:, j]))
        assert 0.8 < np.mean(ratio[:, j]) < 1.2, (j, np.mean(ratio[:, j]))
    # SNR of the averaged spectra, eq. (2.14): estimate vs |T0| / Monte Carlo std of T
    t = np.array([c.closed_loop.data[:, :, 0] for c in closed_loop_runs])
    s = truth["S"]
    t0 = np.stack([truth["Gz"] * s, truth["Gy"] * s, s], axis=1)
    snr_mc = np.abs(t0) / np.sqrt(np.sum(np.abs(t - t.mean(0)) ** 2, axis=0) / (N_MC - 1))
    snr_hat = np.median([c.snr for c in closed_loop_runs], axis=0)
    assert closed_loop_runs[0].snr_db.shape == (31, 3)
    assert np.median(snr_hat / snr_mc) == pytest.approx(1.0, rel=0.2)


# ---------------------------------------------------------------- nine blocks
def _k_frd():
    truth = LOOP.freq(MS.omega_rad_s)
    data = np.stack([truth["K1"], truth["K2"]], axis=1)[:, None, :]
    return FrequencyResponse(MS.omega_rad_s, data, ("u_c",), ("r_z", "e_y"), Discrete(TS))


def test_nine_block_columns_match_separate_experiments():
    # eq. (3.11): column r_y = c K2, column r_z = c K1; check against experiments that
    # excite r_y and r_z directly (noise-free, same loop)
    cl_u = closed_loop_frf(_cl_record(6)[0], MS, n_transient=3)
    nine = nine_block_frf(cl_u, _k_frd())
    assert nine.shape == (3, 3)
    assert nine.inputs == ("r_z", "r_y", "r_u")
    assert nine.outputs == ("z", "y", "u")
    for ref in ("r_y", "r_z"):
        cl_r = closed_loop_frf(_cl_record(6, excite=ref)[0], MS, n_transient=3, excitation=ref)
        np.testing.assert_allclose(nine.data[:, :, nine.inputs.index(ref)],
                                   cl_r.closed_loop.data[:, :, 0], rtol=1e-10)
        # the plant FRF does not depend on which reference was excited
        np.testing.assert_allclose(cl_r.plant.data, cl_u.plant.data, rtol=1e-10)
    truth = LOOP.freq(MS.omega_rad_s)
    s, gy = truth["S"], truth["Gy"]
    # lower-right four block: [Gy S K2, Gy S; S K2, S] (eq. (3.2))
    np.testing.assert_allclose(nine.response("y", "r_y"), gy * s * truth["K2"], rtol=1e-10)
    np.testing.assert_allclose(nine.response("u", "r_u"), s, rtol=1e-10)


def test_nine_block_covariance_propagation(closed_loop_runs):
    cl = closed_loop_runs[0]
    k = _k_frd()
    nine = nine_block_frf(cl, k)
    v = nine.variance()
    v_c = cl.closed_loop.variance()[:, :, 0]
    k1, k2 = k.data[:, 0, 0], k.data[:, 0, 1]
    np.testing.assert_allclose(v[:, :, 2], v_c, rtol=1e-12)
    np.testing.assert_allclose(v[:, :, 1], v_c * np.abs(k2[:, None]) ** 2, rtol=1e-12)
    np.testing.assert_allclose(v[:, :, 0], v_c * np.abs(k1[:, None]) ** 2, rtol=1e-12)
    # full matrix: Cov(T_ij, T_lm) = C_il K_j conj(K_m); check one cross entry
    c = cl.closed_loop.covariance
    np.testing.assert_allclose(nine.covariance[:, 0 * 3 + 1, 2 * 3 + 0],
                               c[:, 0, 2] * k2 * np.conj(k1), rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(nine.covariance).min(axis=1) > -1e-12 * np.abs(c).max())


# ---------------------------------------------------------------- bad input
def test_closed_loop_bad_input_messages():
    good = _cl_record(4)[0]
    with pytest.raises(DataError, match=r"sampling-time mismatch: record has ts_s = 0\.001 s but "
                                         r"multisine has ts_s = 0\.015625 s"):
        closed_loop_frf(Rec(1e-3, good.r_z, good.r_y, good.r_u, good.u, good.y, good.z), MS,
                        n_transient=1)
    with pytest.raises(DataError, match=r"unequal lengths .*'z': 255"):
        closed_loop_frf(Rec(TS, good.r_z, good.r_y, good.r_u, good.u, good.y, good.z[:-1]), MS,
                        n_transient=1)
    bad = good.y.copy()
    bad[70] = np.nan
    with pytest.raises(DataError, match=r"record\.y contains 1 NaN/inf sample\(s\) \(first at index 70"):
        closed_loop_frf(Rec(TS, good.r_z, good.r_y, good.r_u, good.u, bad, good.z), MS, n_transient=1)
    cut = {k: getattr(good, k)[:-5] for k in ("r_z", "r_y", "r_u", "u", "y", "z")}
    with pytest.raises(DataError, match=r"plus 59 extra sample\(s\)"):
        closed_loop_frf(Rec(TS, **cut), MS, n_transient=1)
    with pytest.raises(DataError, match=r"needs the other references to be zero, but max\|r_y\|"):
        closed_loop_frf(Rec(TS, good.r_z, good.r_u, good.r_u, good.u, good.y, good.z), MS,
                        n_transient=1)
    with pytest.raises(DataError, match="excitation must be one of"):
        closed_loop_frf(good, MS, n_transient=1, excitation="u")
    other = design_multisine(ts_s=TS, period_s=1.0, f_min_hz=1, f_max_hz=31, harmonic_step=2)
    z = np.zeros(4 * N)
    with pytest.raises(DataError, match="has no content at"):
        closed_loop_frf(Rec(TS, z, z, other.signal(4), z, z, z), MS, n_transient=1)


def test_nine_block_bad_input():
    cl = closed_loop_frf(_cl_record(4, excite="r_y")[0], MS, n_transient=2, excitation="r_y")
    with pytest.raises(DataError, match="excited on r_u"):
        nine_block_frf(cl, _k_frd())
    cl_u = closed_loop_frf(_cl_record(4)[0], MS, n_transient=2)
    with pytest.raises(DataError, match=r"shape \(1, 2\)"):
        nine_block_frf(cl_u, _k_frd()[:, 0])
    k_other = FrequencyResponse(MS.omega_rad_s * 1.01, _k_frd().data, timebase=Discrete(TS))
    with pytest.raises(DataError, match="frequency grids do not match"):
        nine_block_frf(cl_u, k_other)
