"""``K_exp`` of eq. (4.19) on the twin, for the tests that close a loop around it.

One copy of the experimental controller used by the plant, experiment and identification tests
(``tests/plant``, ``tests/experiment/_mimo_sim.py``, ``tests/identify/mimo_support.py``):
lead-lag (3.67 Hz / 77 Hz), integrator with zero at 2.75 Hz, roll-off at 121 Hz (the intended
form, SPEC stage 4), Tustin at 1 kHz, gain for an 11 Hz crossover on the twin's exact ``Gy``.
"""

import math

import control
import numpy as np

from inferctl.plant.twin import DigitalTwin

__all__ = ["TS", "kexp", "kexp_per_loop"]

TS = 1e-3


def kexp(twin: DigitalTwin) -> control.StateSpace:
    """``K_exp`` of eq. (4.19), Tustin at ``TS``, 11 Hz crossover on the twin's exact ``Gy``."""
    w = [2 * math.pi * f for f in (3.67, 77.0, 2.75, 121.0)]
    K = (control.tf([1 / w[0], 1], [1 / w[1], 1]) * control.tf([1 / w[2], 1], [1, 0])
         * control.tf([1], [1 / w[3], 1]))
    Kd = control.c2d(K, TS, "tustin")
    wc = 2 * math.pi * 11.0
    gy = twin.frf(np.array([wc])).response("y", "u")[0]
    return control.ss(Kd * (1 / abs(gy * Kd(np.exp(1j * wc * TS)))))


def kexp_per_loop(twin: DigitalTwin, preset: str) -> control.StateSpace:
    """``K_exp`` per loop: a1 <- s1, a3 <- s3 (a2, if present, gets no feedback)."""
    K = kexp(twin)
    K2 = control.append(K, K)
    if preset == "a1_a3":
        return K2
    C, D = np.asarray(K2.C), np.asarray(K2.D)
    return control.ss(np.asarray(K2.A), np.asarray(K2.B), np.vstack([C[0], 0 * C[0], C[1]]),
                      np.vstack([D[0], [0.0, 0.0], D[1]]), TS)
