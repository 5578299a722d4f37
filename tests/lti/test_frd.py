"""FrequencyResponse: layout, conversions, algebra and errors.

References: closed-form responses of first-order systems (1/(s+a) at s = j w, and the ZOH
discretization exp(-a T) of the same system, evaluated at z = exp(j w T)).
"""

import control
import numpy as np
import pytest

from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse, stack
from inferctl.lti.timebase import Continuous, Discrete

W = np.array([0.1, 1.0, 10.0, 100.0])


def first_order(a: float = 2.0) -> control.StateSpace:
    return control.ss([[-a]], [[1.0]], [[1.0], [3.0]], [[0.0], [0.0]], inputs=["u"], outputs=["z", "y"])


def test_from_system_matches_closed_form_continuous():
    f = FrequencyResponse.from_system(first_order(2.0), W)
    assert f.data.shape == (4, 2, 1)
    np.testing.assert_allclose(f.response("z", "u"), 1 / (1j * W + 2.0), rtol=1e-14)
    np.testing.assert_allclose(f["y", "u"].data[:, 0, 0], 3 / (1j * W + 2.0), rtol=1e-14)
    assert f.outputs == ("z", "y") and f.inputs == ("u",)
    assert isinstance(f.timebase, Continuous)


def test_from_system_matches_closed_form_discrete_zoh():
    ts = 0.01
    sysd = control.c2d(first_order(2.0), ts, method="zoh")
    f = FrequencyResponse.from_system(sysd, W)
    z = np.exp(1j * W * ts)
    ad = np.exp(-2.0 * ts)
    expected = (1 - ad) / 2.0 / (z - ad)  # ZOH of 1/(s+2): b = (1-e^{-aT})/a
    np.testing.assert_allclose(f.response(0, 0), expected, rtol=1e-12)
    assert f.timebase == Discrete(ts)


def test_control_roundtrip_and_hz_surface():
    f = FrequencyResponse.from_system(first_order(), W)
    g = FrequencyResponse.from_control(f.to_control())
    np.testing.assert_allclose(g.data, f.data, rtol=1e-15)
    np.testing.assert_allclose(f.freqs_hz, W / (2 * np.pi), rtol=1e-15)
    h = FrequencyResponse.from_hz(f.freqs_hz, f.data)
    np.testing.assert_allclose(h.omega_rad_s, W, rtol=1e-15)


def test_algebra_series_inverse_and_sigma():
    f = FrequencyResponse.from_system(first_order(2.0), W)
    gz = f["z", "u"]
    one = gz @ gz.inv()
    np.testing.assert_allclose(one.data, 1.0, atol=1e-14)
    # sigma_max of a column [g; 3g] is sqrt(10) |g|
    np.testing.assert_allclose(f.sigma_max(), np.sqrt(10) * np.abs(1 / (1j * W + 2)), rtol=1e-14)
    peak, f_hz = f.hinf_norm_grid()
    assert peak == pytest.approx(np.sqrt(10) / np.abs(0.1j + 2), rel=1e-14)
    assert f_hz == pytest.approx(0.1 / (2 * np.pi))
    blk = stack([[gz, gz], [gz, gz]])
    assert blk.shape == (2, 2)
    np.testing.assert_allclose((gz - gz).data, 0.0)


def test_covariance_selection_keeps_matching_entries():
    n = W.size
    cov = np.zeros((n, 2, 2), complex)
    cov[:, 0, 0] = 1.0
    cov[:, 1, 1] = 4.0
    f = FrequencyResponse(W, np.ones((n, 2, 1)), ("z", "y"), ("u",), covariance=cov)
    np.testing.assert_allclose(f["y", "u"].std()[:, 0, 0], 2.0)
    np.testing.assert_allclose((2 * f).std()[:, 1, 0], 4.0)


def test_bad_input_messages():
    with pytest.raises(ShapeError, match=r"\(n_freq, n_out, n_in\)"):
        FrequencyResponse(W, np.ones((4, 2)))
    with pytest.raises(ShapeError, match="4"):
        FrequencyResponse(W, np.ones((3, 1, 1)))
    with pytest.raises(DataError, match="NaN"):
        FrequencyResponse(W, np.array([1, np.nan, 1, 1])[:, None, None])
    with pytest.raises(DataError, match="increasing"):
        FrequencyResponse(W[::-1], np.ones((4, 1, 1)))
    with pytest.raises(DataError, match="Nyquist"):
        FrequencyResponse(W, np.ones((4, 1, 1)), timebase=Discrete(0.1))
    f = FrequencyResponse.from_system(first_order(), W)
    with pytest.raises(KeyError, match="no output named 'q'"):
        f["q", "u"]
    g = FrequencyResponse.from_system(first_order(), W * 2)
    with pytest.raises(DataError, match="grids do not match"):
        f - g
