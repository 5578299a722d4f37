"""D-step: D-scale fits judged by the peak they give (closed-form optimal D)."""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.lti.timebase import Continuous
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.dstep import d_step, scaled_sigma

ST = BlockStructure((full_block(1), full_block(1)))


def _problem(om: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # M = [[0, a], [b, 0]]: D = diag(d, 1) gives sigma_max = max(|a| d, |b| / d), minimal at
    # d = sqrt(|b| / |a|) with mu = sqrt(|a b|) (closed form: two 1x1 blocks, mu = rho)
    s = 1j * om
    a = 2.0 / (s + 1.0)                              # low-pass
    b = 50.0 * s / (s**2 + 0.2 * s + 100.0)          # resonance at 10 rad/s: mu peaks there
    M = np.zeros((om.size, 2, 2), complex)
    M[:, 0, 1], M[:, 1, 0] = a, b
    return M, np.sqrt(np.abs(a * b)), np.sqrt(np.abs(b) / np.abs(a))


def test_closed_form_optimal_d_and_loss() -> None:
    om = np.geomspace(0.1, 1000.0, 120)
    M, mu, d = _problem(om)
    # scaled_sigma at the optimal D is mu itself (identity of the closed form)
    np.testing.assert_allclose(scaled_sigma(M, ST, {0: d}), mu, rtol=1e-12)
    ds = d_step(om, M, mu, {0: d}, ST, Continuous(), max_order=8, loss_tol=1e-3)
    # the order is chosen by the fit loss on the grid: below the tolerance
    assert ds.loss <= 1e-3
    assert ds.peak_fitted == pytest.approx(float(np.max(ds.fitted_curve)), rel=1e-12)
    # any D is an upper bound: the fitted curve never goes below mu (up to rounding)
    assert np.all(ds.fitted_curve >= mu * (1 - 1e-12))
    # near the peak the fitted |d| is close to the optimum: sigma_max = mu max(r, 1/r) for
    # r = d_fit/d_opt, so a loss <= 1e-3 at the peak means |log10 r| <= log10(1.001) there
    k = int(np.argmax(mu))
    assert ds.peak_region_error_log10[0] >= 0
    r = ds.fitted_curve[k] / mu[k]
    assert r <= 1 + 1e-3 + 1e-12


def test_warm_start_is_kept_when_good() -> None:
    om = np.geomspace(0.1, 1000.0, 120)
    M, mu, d = _problem(om)
    first = d_step(om, M, mu, {0: d}, ST, Continuous(), max_order=8, loss_tol=1e-3)
    again = d_step(om, M, mu, {0: d}, ST, Continuous(), max_order=8, loss_tol=1e-3,
                   warm=first.fits)
    assert again.tried[0][0] < 0  # the warm fits were polished first, no order search
    assert len(again.tried) == 1 and again.loss <= 1e-3
