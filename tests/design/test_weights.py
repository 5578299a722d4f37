"""Weights of Sec. 4.5.2: asymptotes and corners against closed forms."""

import control
import numpy as np
import pytest

from inferctl.design.weights import LeadLagIntegrator, Weights, check_weight, default_w1, tr_filter
from inferctl.errors import AssumptionError

TWO_PI = 2 * np.pi


def test_leadlag_asymptotes_closed_form():
    c = LeadLagIntegrator(3.0, 20.0, 180.0, 15.0, 480.0)
    wz, wp, wi, wr = (TWO_PI * f for f in (20.0, 180.0, 15.0, 480.0))
    # low frequency: gain / (j w) (integrator)
    w = 1e-5
    assert abs(c.freqresp(w) * 1j * w / 3.0 - 1) < 1e-6
    # high frequency: gain wp wr / (wz wi) / (j w)  (relative degree 1)
    w = 1e12
    hf = 3.0 * wp * wr / (wz * wi)
    assert abs(c.freqresp(w) * 1j * w / hf - 1) < 1e-6
    # the transfer function realizes the same filter (exact)
    om = np.geomspace(1, 1e5, 50)
    assert np.allclose(np.asarray(c.tf()(1j * om)).ravel(), c.freqresp(om), rtol=1e-12)
    # corner: at the lead zero the zero factor contributes |1 + j| = sqrt(2)
    c1 = LeadLagIntegrator(1.0, 1.0, 1e6, 1e-6, 1e7)  # only the lead zero near 1 Hz matters
    w = TWO_PI * 1.0
    assert abs(abs(c1.freqresp(w)) / abs((1 + 1j * w / (TWO_PI * 1e-6)) / (1j * w)) - np.sqrt(2)) < 1e-5


def test_gain_scaling_and_default_w1():
    w1 = default_w1()
    assert (w1.fz_hz, w1.fp_hz, w1.fi_hz, w1.fr_hz) == (20.0, 180.0, 15.0, 480.0)
    assert abs(abs(w1.freqresp(TWO_PI * 60)) - 1) < 1e-12
    c = LeadLagIntegrator().with_gain_at(11.0, 2.5)
    assert abs(abs(c.freqresp(TWO_PI * 11)) - 2.5) < 1e-12


def test_tr_closed_form():
    fb = 60.0
    wb = TWO_PI * fb
    tr = tr_filter(fb)
    assert abs(complex(tr(0)) - 1) < 1e-14  # DC gain 1
    # at s = j wb each factor equals j: Tr = 1/j^3 = j
    assert abs(complex(tr(1j * wb)) - 1j) < 1e-12
    # sixth-order roll-off: |Tr| (w/wb)^6 = 1 + 3/(2 x^2) + O(x^-4) with x = w/wb
    x = 100.0
    val = abs(complex(tr(1j * wb * x))) * x**6
    assert abs(val - (1 + 1.5 / x**2)) < 1e-6
    assert control.poles(tr).real.max() < 0


def test_tustin_dc_and_prewarp():
    ts = 1e-3
    wts = Weights(prewarp_hz=60.0)
    trd = wts.tr_tf(ts)
    # z = 1 maps to s = 0 (DC gain 1).  Tolerance: b(1)/a(1) sums the coefficients, and the
    # sixth-order denominator at z = 1 cancels (|a(1)| ~ 4e-3 against sum |a_i| ~ 35): each
    # coefficient carries ~eps |a_i| from the transform, so the relative error is at most
    # ~ n eps (sum|a_i| / |a(1)| + sum|b_i| / |b(1)|), ~1.3e-11 here (measured 3e-13 .. 1.2e-12
    # under the OpenBLAS Haswell and Sandybridge kernels, against the former fixed 1e-12)
    num, den = (np.ravel(np.asarray(c, dtype=float)) for c in (trd.num[0][0], trd.den[0][0]))
    kappa = np.sum(np.abs(den)) / abs(np.sum(den)) + np.sum(np.abs(num)) / abs(np.sum(num))
    assert abs(complex(trd(1.0)) - 1) <= (num.size + den.size) * np.finfo(float).eps * kappa
    # prewarped: exact at 60 Hz
    w0 = TWO_PI * 60
    exact = complex(wts.tr_tf()(1j * w0))
    assert abs(complex(trd(np.exp(1j * w0 * ts))) - exact) < 1e-9
    w1d = wts.w1_tf(ts)
    assert abs(complex(w1d(np.exp(1j * w0 * ts))) / complex(wts.w1_tf()(1j * w0)) - 1) < 1e-9
    # without prewarping the error is second order in w ts
    plain = Weights()
    err = abs(complex(plain.tr_tf(ts)(np.exp(1j * w0 * ts))) - exact)
    assert 1e-6 < err < 0.1
    # the integrator of W1 maps to z = 1
    assert np.min(np.abs(control.poles(w1d) - 1)) < 1e-9


def test_weight_checks():
    s = control.tf("s")
    with pytest.raises(AssumptionError) as ei:
        check_weight(1 / (s - 2), "Tr")
    assert ei.value.condition == "stable weight" and "2" in str(ei.value)
    with pytest.raises(AssumptionError) as ei:
        check_weight(s**2 / (s + 1), "Tr")
    assert ei.value.condition == "proper weight"
    check_weight(1 / s, "W1", allow_integrator=True)  # integrator allowed for W1
    with pytest.raises(AssumptionError):
        check_weight(1 / s, "Tr")
    with pytest.raises(AssumptionError):
        Weights(w1=1 / (s - 1))
    with pytest.raises(AssumptionError):
        check_weight(control.tf([1.0], [1.0, -1.5], 1e-3), "V")


def test_matrices_and_for_plant():
    wts = Weights()
    assert np.array_equal(wts.W_matrix(), np.diag([1.25, 1, 1]))
    assert np.array_equal(wts.V_matrix(), np.diag([1.25, 1, 1]))
    s = control.tf("s")
    gy = 3e-4 / (s**2 + 10 * s + 400)
    w = wts.for_plant(gy, 60.0)
    mag = abs(w.w1.freqresp(TWO_PI * 60) * complex(gy(1j * TWO_PI * 60)))
    assert abs(mag - 1) < 1e-12
