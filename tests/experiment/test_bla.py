"""Best linear approximation: noise and nonlinear-distortion variances on the twin (issue 10, item 5).

References: with the bracket nonlinearity off the twin is linear, so the realization-to-
realization variance must equal the noise variance (ratio 1 within the Monte Carlo error of
a chi-square with 2 (M - 1) degrees of freedom per line); with it on, the distortion appears
near the bracket mode (170-190 Hz) and not below 100 Hz (Pintelon and Schoukens 2012,
Sec. 3.4, the robust method).  The twin's exact small-signal FRF is the reference of the
FRF error.
"""

import numpy as np
import pytest

from inferctl.design.kexp import design_kexp
from inferctl.errors import DataError
from inferctl.experiment.bla import (
    bla_from_experiments,
    odd_random_multisine,
    random_phase_realizations,
    run_bla_experiments,
)
from inferctl.pipeline.config import load_config
from inferctl.pipeline.kexp_steps import kexp_params
from inferctl.pipeline.stages import build_twin, multisine_spec

M, P, NT = 8, 1190, 10  # the thesis's 1200 s experiment, 8 phase realizations


def _bla(nonlinearity):
    cfg = load_config(overrides={"twin": {"nonlinearity": nonlinearity}})
    twin = build_twin(cfg)
    K = design_kexp(twin.frf(2 * np.pi * np.arange(1.0, 500.0))["y", "u"],
                    params=kexp_params(cfg), crossover_hz=11.0).K_discrete
    base = multisine_spec(cfg, twin.ts_s).design(1)
    res = run_bla_experiments(twin, K, random_phase_realizations(base, range(100, 100 + M)),
                              n_periods=P + NT, n_transient=NT, seed=7)
    return bla_from_experiments(res), twin


@pytest.fixture(scope="module")
def bla_on():
    return _bla(True)


def test_distortion_shows_at_the_bracket_only(bla_on):
    b, twin = bla_on
    f = b.plant.freqs_hz
    ratio = b.var_total / b.var_noise
    band = (f >= 170) & (f <= 190)
    low = f < 100
    med = np.median(ratio[band], axis=0)
    print(f"\nvar_total/var_noise: 170-190 Hz median (z, y) {med}, below 100 Hz mean "
          f"{ratio[low].mean(axis=0)}")
    assert np.all(med >= 10)                          # measured: z 54, y 15
    assert np.all(ratio[low].mean(axis=0) < 2)        # measured: about 1
    # the single-realization FRF (the thesis's) against the truth in the bracket band:
    # many noise stds off, but inside the noise + distortion band
    truth = twin.frf(b.plant.omega_rad_s).data[:, :, 0]
    br = (f >= 130) & (f <= 190)
    err = np.abs(b.realizations[0] - truth)[br]
    z_noise = np.max(err / np.sqrt(M * b.var_noise[br]))
    z_total = np.max(err / b.std_single[br])
    print(f"largest |G - G_true| in 130-190 Hz: {z_noise:.1f} noise std, {z_total:.2f} "
          "(noise + distortion) std")
    assert z_noise > 30 and z_total < 5               # measured: 105 and 3.8


def test_linear_twin_variances_agree():
    b, _ = _bla(False)
    ratio = b.var_total / b.var_noise
    mc = np.sqrt(1.0 / (M - 1)) / np.sqrt(ratio.shape[0])  # std of the mean of the ratio
    print(f"\nlinear twin: mean var_total/var_noise (z, y) {ratio.mean(axis=0)}, MC std {mc:.3g}")
    assert np.all(np.abs(ratio.mean(axis=0) - 1) < 4 * mc)   # measured: 1.007, 1.003


def test_odd_random_multisine_lines_and_rms():
    ms = odd_random_multisine(ts_s=1e-3, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms=1.25,
                              seed=3)
    h = ms.harmonics
    assert np.all(h % 2 == 1)
    odd = np.arange(1, 500, 2)
    assert odd.size - h.size == odd.size // 3        # one detection line per group of three
    x = ms.one_period()
    assert np.sqrt(np.mean(x**2)) == pytest.approx(1.25, rel=1e-12)   # Parseval
    with pytest.raises(DataError, match="at least 2 realizations"):
        bla_from_experiments([])
