"""Realization-averaged FRFs and distortion-shaped excitation (issue 12: lightly damped plants).

References
----------
* Closed forms: the predicted ratio ``1 + n (r - 1) / P`` and the amplitude factor
  ``clip(sqrt(ratio_max / r), min_scale, 1)`` of :mod:`inferctl.experiment.shaping`; the
  no-distortion quantile is scipy's F distribution.
* Monte Carlo: on the linear twin the realization-to-realization variance of the average is
  the noise variance (ratio 1; per line chi-square with ``2 (M - 1)`` degrees of freedom).
* The twin's exact (linear, small-signal) FRF: with the bracket nonlinearity on and the
  flexible damping at a quarter, the lowered lines bring the FRF at the 182 Hz resonance back
  to the linear FRF.
"""

import numpy as np
import pytest
from scipy import stats

from inferctl.design.kexp import design_kexp
from inferctl.errors import DataError
from inferctl.experiment.bla import BestLinearApproximation
from inferctl.experiment.datasets import run_experiment
from inferctl.experiment.shaping import (
    AmplitudeShaping,
    distortion_ratio,
    run_realizations,
    shape_multisine,
)
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import load_config
from inferctl.pipeline.kexp_steps import kexp_params
from inferctl.pipeline.stages import build_twin, multisine_spec


def _fake_bla(vt, vn, M=8, P=30):
    n = vt.shape[0]
    om = 2 * np.pi * np.arange(1.0, n + 1)
    frd = FrequencyResponse(om, np.ones((n, 2, 1), complex), outputs=("z", "y"), inputs=("u",))
    return BestLinearApproximation(frd, vn, vt, M, P, np.ones((M, n, 2), complex))


def test_predicted_ratio_closed_form_and_significance():
    M, P = 8, 30
    vn = np.ones((4, 2))
    q = stats.f.ppf(0.999, 2 * (M - 1), 2 * M * (P - 1))
    vt = np.array([[1.0, 1.0], [0.9 * q, 1.0], [3.0 * q, 1.0], [1.0, 5.0 * q]])
    r = distortion_ratio(_fake_bla(vt, vn, M, P), n_periods=140)
    assert r[0] == 1.0 and r[1] == 1.0  # not significant: no distortion read into noise
    assert r[2] == pytest.approx(1 + 140 * (3.0 * q - 1) / P, rel=1e-12)
    assert r[3] == pytest.approx(1 + 140 * (5.0 * q - 1) / P, rel=1e-12)
    assert distortion_ratio(_fake_bla(vt, vn, M, P))[2] == pytest.approx(3.0 * q, rel=1e-12)
    with pytest.raises(DataError, match="n_periods"):
        distortion_ratio(_fake_bla(vt, vn), n_periods=0)


def test_shape_multisine_closed_form():
    cfg = load_config()
    ms = multisine_spec(cfg, 1e-3).design(3)
    r = np.ones(ms.harmonics.size)
    r[10], r[20], r[30] = 9.0, 1e6, 3.0
    sh = shape_multisine(ms, r, AmplitudeShaping(ratio_max=4.0, min_scale=0.05))
    expect = np.ones_like(r)
    expect[10], expect[20] = np.sqrt(4 / 9), 0.05
    np.testing.assert_allclose(sh.scale, expect, rtol=0, atol=0)
    np.testing.assert_allclose(sh.multisine.amplitudes, ms.amplitudes * expect, rtol=1e-15)
    np.testing.assert_array_equal(sh.multisine.phases, ms.phases)
    assert sh.n_shaped == 2
    off = shape_multisine(ms, r, AmplitudeShaping(ratio_max=0.0))
    np.testing.assert_array_equal(off.multisine.amplitudes, ms.amplitudes)
    with pytest.raises(DataError, match="ratio_max"):
        AmplitudeShaping(ratio_max=0.5)
    with pytest.raises(DataError, match="one value"):
        shape_multisine(ms, r[:-1], AmplitudeShaping())


def _loop(**twin):
    cfg = load_config(overrides={"twin": twin} if twin else None)
    plant = build_twin(cfg)
    K = design_kexp(plant.frf(2 * np.pi * np.arange(1.0, 500.0))["y", "u"],
                    params=kexp_params(cfg), crossover_hz=11.0).K_discrete
    return cfg, plant, K


def test_one_realization_is_the_plain_experiment():
    cfg, plant, K = _loop()
    ms = multisine_spec(cfg, plant.ts_s).design(5)
    one = run_realizations(plant, K, ms, n_realizations=1, n_periods=14, n_transient=10,
                           phase_seed=1, noise_seed=9)
    ref = run_experiment(plant, K, ms, n_periods=14, n_transient=10, seed=9)
    assert one.bla is None
    np.testing.assert_array_equal(one.frf.plant.data, ref.frf.plant.data)
    with pytest.raises(DataError, match="n_realizations"):
        run_realizations(plant, K, ms, n_realizations=0, n_periods=14, n_transient=10,
                         phase_seed=1, noise_seed=9)


def test_linear_twin_total_variance_is_the_noise_variance():
    cfg, plant, K = _loop(nonlinearity=False)
    ms = multisine_spec(cfg, plant.ts_s).design(5)
    M = 6
    res = run_realizations(plant, K, ms, n_realizations=M, n_periods=30, n_transient=10,
                           phase_seed=11, noise_seed=21)
    ratio = res.bla.var_total / res.bla.var_noise
    mc_std = np.sqrt(1.0 / (M - 1)) / np.sqrt(ratio.shape[0])  # chi2_{2(M-1)} / (2(M-1)), mean
    print(f"\nlinear twin: mean var_total/var_noise {ratio.mean(axis=0)}, MC std {mc_std:.3g}")
    assert np.all(np.abs(ratio.mean(axis=0) - 1.0) < 4 * mc_std + 0.03)
    # the averaged FRF is the plant's: within 5 total std of the exact FRF on 99 % of the lines
    truth = plant.frf(res.frf.omega_rad_s).data[:, :, 0]
    z = np.abs(res.frf.plant.data[:, :, 0] - truth) / res.frf.plant.std()[:, :, 0]
    assert np.mean(z < 5) > 0.99
    # nothing would be shaped: a line is flagged only beyond the 0.999 quantile of F(2(M-1), 2d)
    # (d = bla.noise_dof) and then counts if r >= 4: P(F(10, 2d) >= 4) = 5.5e-5 per line for
    # d = 6 x 16, so over 998 (line, output) pairs ~0.055 lines are expected; >= 3: P ~ 3e-5
    assert res.bla.noise_dof == M * 16
    assert np.count_nonzero(distortion_ratio(res.bla) >= 4.0) <= 2


def test_shaping_brings_the_lightly_damped_resonance_back_to_the_linear_frf():
    # flexible damping x0.25 with the bracket nonlinearity: the case of issue 12 that failed
    cfg, plant, K = _loop(nonlinearity=True, params={"zeta_flexible": 0.002})
    ms = multisine_spec(cfg, plant.ts_s).design(5)
    M, P, NT = 8, 150, 10
    det = run_realizations(plant, K, ms, n_realizations=M, n_periods=P, n_transient=NT,
                           phase_seed=31, noise_seed=41)
    ratio = distortion_ratio(det.bla, n_periods=P - NT)
    sh = shape_multisine(ms, ratio, AmplitudeShaping(4.0, 0.05))
    ide = run_realizations(plant, K, sh.multisine, n_realizations=M, n_periods=P,
                           n_transient=NT, phase_seed=51, noise_seed=61)
    f = ide.frf.freqs_hz
    truth = plant.frf(ide.frf.omega_rad_s).data[:, 1, 0]
    band = (f >= 178) & (f <= 186)
    err_before = np.max(np.abs(det.frf.plant.data[band, 1, 0] - truth[band]) / np.abs(truth[band]))
    err_after = np.max(np.abs(ide.frf.plant.data[band, 1, 0] - truth[band]) / np.abs(truth[band]))
    after = distortion_ratio(ide.bla)
    print(f"\n178-186 Hz: Gy relative error {err_before:.3g} unshaped BLA, {err_after:.3g} shaped; "
          f"{sh.n_shaped} lines lowered; largest ratio after {after.max():.3g}")
    assert sh.n_shaped >= 10
    assert err_before > 0.3          # measured 0.60: the distortion dominates the resonance
    assert err_after < 0.1           # measured 0.052
    assert err_after < err_before / 5


def test_two_realization_covariance_is_full_rank_and_above_the_noise():
    # the scatter of M = 2 realizations has rank 1; the average's covariance must stay a valid
    # (positive definite) covariance that is at least the noise covariance (Loewner order)
    cfg, plant, K = _loop()
    ms = multisine_spec(cfg, plant.ts_s).design(5)
    res = run_realizations(plant, K, ms, n_realizations=2, n_periods=14, n_transient=10,
                           phase_seed=3, noise_seed=4)
    cov = res.frf.closed_loop.covariance
    noise = (res.results[0].frf.closed_loop.covariance
             + res.results[1].frf.closed_loop.covariance) / 4  # mean over 2, divided by M = 2
    scale = np.max(np.abs(cov), axis=(1, 2))[:, None]
    assert np.all(np.linalg.eigvalsh(cov - noise) >= -1e-12 * scale)
    assert np.all(np.linalg.eigvalsh(noise)[:, 0] > 0)
    dev = np.stack([r.frf.closed_loop.data[:, :, 0] for r in res.results])
    dev = dev - dev.mean(axis=0)
    scatter = np.einsum("mfi,mfj->fij", dev, dev.conj()) / 2
    assert np.max(np.linalg.matrix_rank(scatter, tol=1e-12 * scale[:, 0].max())) <= 1
