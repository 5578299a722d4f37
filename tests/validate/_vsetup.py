"""Small closed-form setups for the validation tests (thesis Ch. 6).

``plant()``: stable continuous 2x1 model ``u -> [z, y]`` with ``Gy = 10/((s+1)(s+10))`` and
``Gz = 5(s+3)/((s+1)(s+10))``; ``controller()``: ``K = 2 (s+2)/(s (0.05 s + 1))`` (an
integrator, like ``K_exp``).  The closed loop is stable (poles checked in the tests), so the
dual-Youla premise of Thm 6.1 holds.  Discrete variants at 1 kHz (Tustin) for the
interconnections that the pipeline uses.
"""

from __future__ import annotations

import control
import numpy as np

from inferctl.lti.frd import FrequencyResponse

TS = 1e-3


def plant(dt: float = 0.0) -> control.StateSpace:
    """Model ``u -> [z, y]``: continuous (``dt = 0``) or Tustin at ``dt``."""
    den = np.polymul([1, 1], [1, 10])
    g = control.tf([[[5, 15]], [[10]]], [[den], [den]])
    sys = control.ss(g)
    return sys if dt == 0 else control.c2d(sys, dt, "tustin")


def controller(dt: float = 0.0) -> control.StateSpace:
    """``K = 2 (s + 2) / (s (0.05 s + 1))`` (integrator), continuous or Tustin."""
    k = control.ss(control.tf([2, 4], [0.05, 1, 0]))
    return k if dt == 0 else control.c2d(k, dt, "tustin")


def grid_rad_s(n: int = 60, dt: float = 0.0) -> np.ndarray:
    """Log grid from 0.05 Hz to 200 Hz (below Nyquist for 1 kHz)."""
    return 2 * np.pi * np.geomspace(0.05, 200.0 if dt else 500.0, n)


def evaluate(sys: control.LTI, omega_rad_s: np.ndarray) -> FrequencyResponse:
    """Response of a python-control system on a grid in rad/s (``FrequencyResponse.from_system``)."""
    return FrequencyResponse.from_system(sys, omega_rad_s)
