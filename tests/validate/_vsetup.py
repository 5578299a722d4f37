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
import scipy.linalg

from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.realization import minimal_realization

TS = 1e-3


def column_ss(nums: list[list[float]], den: list[float] | np.ndarray) -> control.StateSpace:
    """Minimal state space of the column ``[n_1/den; n_2/den; ...]`` without slycot.

    python-control converts a MIMO transfer function only with slycot: stack the SISO
    realizations and remove the duplicate states of the shared denominator.
    """
    parts = [control.ss(control.tf(num, den)) for num in nums]
    stacked = control.ss(scipy.linalg.block_diag(*(p.A for p in parts)), np.vstack([p.B for p in parts]),
                         scipy.linalg.block_diag(*(p.C for p in parts)), np.vstack([p.D for p in parts]))
    return minimal_realization(stacked)


def plant(dt: float = 0.0) -> control.StateSpace:
    """Model ``u -> [z, y]``: continuous (``dt = 0``) or Tustin at ``dt``."""
    sys = column_ss([[5, 15], [10]], np.polymul([1, 1], [1, 10]))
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
