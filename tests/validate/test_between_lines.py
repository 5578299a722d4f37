"""The between-lines bound near light modes (``inferctl.validate.between_lines``, issue 16).

Provenance: the exact frequency response of a second-order mode ``1 / (s^2 + 2 zeta w0 s + w0^2)``
(closed form), sampled at lines that miss its peak; the Lorentzian factor
``sqrt(1 + (d / (zeta f0))^2)`` is the half-power expansion of that response for small
``zeta`` (its relative error is ``O(zeta)``, checked below with a margin of 5 ``zeta``); the
model's poles ``exp(s ts)`` of a known continuous mode (closed form).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.validate.between_lines import Resonance, between_line_factor, model_resonances


def _mode(f_hz: np.ndarray, f0: float, zeta: float) -> np.ndarray:
    w, w0 = 2 * np.pi * f_hz, 2 * np.pi * f0
    return np.abs(1.0 / (-(w ** 2) + 2j * zeta * w0 * w + w0 ** 2))


@pytest.mark.parametrize(("f0", "zeta"), [(103.0, 0.0012), (103.0, 0.002), (210.3, 0.004),
                                          (35.2, 0.008)])
def test_lines_times_factor_cover_the_peak_between_them(f0: float, zeta: float):
    lines = np.arange(30.0, 300.0, 0.5)  # the thesis's data sets: a line every 0.5 Hz
    peak = float(np.max(_mode(np.linspace(f0 - 1, f0 + 1, 200001), f0, zeta)))
    bl = between_line_factor(lines, (Resonance(f0, zeta),), zeta_safety=1.0)
    at_lines = _mode(lines, f0, zeta) * bl.factor
    i = int(np.searchsorted(lines, f0))
    cover = max(at_lines[i - 1], at_lines[i])
    assert cover >= peak * (1 - 5 * zeta)
    # and it is not loose by more than the factor itself (the nearer line is within h/2)
    assert cover <= peak * float(np.max(bl.factor)) * (1 + 5 * zeta)
    assert bl.factor[0] == 1.0 and bl.factor[-1] == 1.0  # far from the mode: untouched


def test_safety_divides_the_damping():
    lines = np.arange(90.0, 110.0, 0.5)
    r = (Resonance(103.0, 0.004),)
    f1 = between_line_factor(lines, r, zeta_safety=1.0).factor.max()
    f2 = between_line_factor(lines, r, zeta_safety=0.5).factor.max()
    h = 0.25  # half the spacing
    assert f1 == pytest.approx(np.sqrt(1 + (h / (0.004 * 103.0)) ** 2), rel=1e-12)
    assert f2 == pytest.approx(np.sqrt(1 + (h / (0.002 * 103.0)) ** 2), rel=1e-12)


def test_model_resonances_recover_a_known_mode():
    ts, f0, zeta = 1e-3, 103.0, 0.004
    w0 = 2 * np.pi * f0
    sys_c = control.ss(control.tf([w0 ** 2], [1, 2 * zeta * w0, w0 ** 2]))
    p = np.exp(np.linalg.eigvals(sys_c.A) * ts)  # exact pole mapping
    A = np.array([[2 * p[0].real, -abs(p[0]) ** 2], [1.0, 0.0]])
    sys_d = control.ss(A, [[1.0], [0.0]], [[0.0, 1.0]], [[0.0]], ts)
    (r,) = model_resonances(sys_d, f_min_hz=1.0, f_max_hz=499.0)
    assert r.f0_hz == pytest.approx(f0, rel=1e-9)
    assert r.zeta == pytest.approx(zeta, rel=1e-7)
    assert model_resonances(sys_d, f_min_hz=1.0, f_max_hz=50.0) == ()


def test_bad_input_is_one_clear_error():
    with pytest.raises(DataError, match="ascending"):
        between_line_factor(np.array([1.0, 1.0]), ())
    with pytest.raises(DataError, match="zeta_safety"):
        between_line_factor(np.array([1.0, 2.0]), (), zeta_safety=2.0)
