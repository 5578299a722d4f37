"""Step metrics against closed forms (first- and second-order step responses).

References (textbook closed forms, e.g. Franklin, Powell, Emami-Naeini, Sec. 3.4):

* first order ``y = 1 - exp(-t/tau)``: 10-90 % rise ``tau ln 9``, 2 % settling ``tau ln 50``, no
  overshoot;
* second order ``y = 1 - exp(-zeta wn t) sin(wd t + acos zeta) / sqrt(1 - zeta^2)``, ``wd = wn
  sqrt(1 - zeta^2)``: overshoot ``exp(-zeta pi / sqrt(1 - zeta^2))``; the exact 2 % settling
  time and 10/90 % crossing times are the roots of the closed form, found by ``brentq``.

Tolerances come from the sampling (step ``dt``): the sampled settling time lies in ``[T, T +
dt)`` of the exact ``T`` (it is the first sample after the last one outside the band); the
sampled peak is within ``max|y''| (dt/2)^2 / 2`` below the exact one (a sample lies within
``dt/2`` of the peak, where ``y' = 0``); the interpolated crossing times are within one ``dt``.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from inferctl.design.step_metrics import StepMetrics, step_metrics, step_metrics_dict
from inferctl.errors import DataError, ShapeError


def _second_order(zeta, wn):
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)

    def y(t):
        return 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta**2)
    return y


def _last_exit(f, t_end, band):
    """Exact last time with ``|f - 1| = band`` (root of the closed form on a fine scan)."""
    ts = np.linspace(0.0, t_end, 400001)
    out = np.abs(f(ts) - 1) > band
    k = int(np.nonzero(out)[0][-1])
    return brentq(lambda s: abs(f(s) - 1) - band, ts[k], ts[k + 1], xtol=1e-13)


def _first_crossing(f, level, t_end):
    ts = np.linspace(0.0, t_end, 400001)
    k = int(np.nonzero(f(ts) >= level)[0][0])
    return brentq(lambda s: f(s) - level, ts[k - 1], ts[k], xtol=1e-13)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
def test_first_order_closed_forms(dt):
    tau = 0.1
    t = np.arange(0.0, 20 * tau + dt / 2, dt)
    y = 1.0 - np.exp(-t / tau)
    m = step_metrics(t, y, step=1.0)
    assert m.overshoot_pct == 0.0
    assert 0.0 <= m.settling_time_s - tau * math.log(50) < dt + 1e-12
    assert abs(m.rise_time_s - tau * math.log(9)) <= dt
    # final: mean of the last 10 % of 20 tau, exp(-18) away from 1
    assert abs(m.final_ratio - 1) <= math.exp(-18) and m.tracks()
    assert math.isnan(m.peak_u)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
@pytest.mark.parametrize("dt", [1e-3, 5e-3])
def test_second_order_closed_forms(zeta, dt):
    wn = 2 * math.pi * 5.0  # 5 Hz
    f = _second_order(zeta, wn)
    t_end = 12.0 / (zeta * wn) + 0.2  # exp(-12): settled far inside the band
    t = np.arange(0.0, t_end, dt)
    m = step_metrics(t, f(t), step=1.0)
    os_exact = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    ypp_max = wn / math.sqrt(1 - zeta**2) * (zeta * wn + wn * math.sqrt(1 - zeta**2))
    tol_os = 100 * ypp_max * (dt / 2) ** 2 / 2
    assert os_exact - tol_os - 1e-9 <= m.overshoot_pct <= os_exact + 1e-9
    T = _last_exit(f, t_end, 0.02)
    assert -1e-9 <= m.settling_time_s - T < dt + 1e-9
    rise = _first_crossing(f, 0.9, t_end) - _first_crossing(f, 0.1, t_end)
    assert abs(m.rise_time_s - rise) <= dt
    assert m.tracks()


def test_step_time_negative_step_and_peak_u():
    dt, t0, tau, h = 1e-3, 0.1, 0.05, -5e-5
    t = np.arange(0.0, 1.0, dt)
    y = np.where(t >= t0, h * (1 - np.exp(-(t - t0) / tau)), 0.0)
    u = np.where(t >= t0, -3.0 * np.exp(-(t - t0) / tau), 0.0)
    m = step_metrics(t, y, u, step=h, t_step_s=t0)
    assert 0.0 <= m.settling_time_s - tau * math.log(50) < dt + 1e-9
    assert m.overshoot_pct == 0.0 and m.peak_u == 3.0 and m.step == h


def test_not_tracking_never_settles():
    t = np.linspace(0.0, 1.0, 1001)
    m = step_metrics(t, 0.56 * (1 - np.exp(-t / 0.02)), step=1.0)
    assert m.settling_time_s == math.inf and not m.tracks()
    assert abs(m.final_ratio - 0.56) < 1e-9
    assert m.rise_time_s == math.inf  # never reaches 90 % of the step
    d = step_metrics_dict(m)
    assert d is not None and d["tracks"] is False and d["final_ratio"] == m.final_ratio
    assert step_metrics_dict(None) is None


def test_final_value_averages_the_noise():
    # mean over the last 10 % of 1000 samples: std of the mean sigma / sqrt(100); bound 5 of those
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, 1001)
    sigma = 0.01
    y = 1 - np.exp(-t / 0.02) + sigma * rng.standard_normal(t.size)
    m = step_metrics(t, y, step=1.0)
    n_tail = int(np.count_nonzero(t >= 0.9))
    assert abs(m.final_ratio - 1) < 5 * sigma / math.sqrt(n_tail)


def test_bad_input():
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ShapeError):
        step_metrics(t, t[:-1], step=1.0)
    with pytest.raises(ShapeError):
        step_metrics(t, t, t[:-1], step=1.0)
    with pytest.raises(DataError, match="non-zero"):
        step_metrics(t, t, step=0.0)
    with pytest.raises(DataError, match=r"after|fewer"):
        step_metrics(t, t, step=1.0, t_step_s=2.0)
    with pytest.raises(DataError, match="non-finite"):
        step_metrics(t, np.full(11, np.inf), step=1.0)
    with pytest.raises(DataError, match="band"):
        step_metrics(t, t, step=1.0, band=0.0)
    assert isinstance(step_metrics(t, t, step=1.0), StepMetrics)
