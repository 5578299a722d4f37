"""Helpers of the MIMO experiment tests: K_exp per loop, the exact closed loop of the twin."""

import math

import control
import numpy as np

from inferctl.plant.twin import DigitalTwin

TS = 1e-3


def _kexp(twin: DigitalTwin) -> control.StateSpace:
    w = [2 * math.pi * f for f in (3.67, 77.0, 2.75, 121.0)]
    K = (control.tf([1 / w[0], 1], [1 / w[1], 1]) * control.tf([1 / w[2], 1], [1, 0])
         * control.tf([1], [1 / w[3], 1]))
    Kd = control.c2d(K, TS, "tustin")
    wc = 2 * math.pi * 11.0
    gy = twin.frf(np.array([wc])).response("y", "u")[0]
    return control.ss(Kd * (1 / abs(gy * Kd(np.exp(1j * wc * TS)))))


def diag_controller(twin: DigitalTwin, preset: str) -> control.StateSpace:
    """K_exp per loop: a1 <- s1, a3 <- s3 (a2, if present, gets no feedback)."""
    K = _kexp(twin)
    K2 = control.append(K, K)
    if preset == "a1_a3":
        return K2
    C, D = np.asarray(K2.C), np.asarray(K2.D)
    return control.ss(np.asarray(K2.A), np.asarray(K2.B), np.vstack([C[0], 0 * C[0], C[1]]),
                      np.vstack([D[0], [0.0, 0.0], D[1]]), TS)


def exact_closed_loop(ct, K, w):
    """[Gz; Gy; I] (I + K Gy)^-1 from the twin's exact FRF: u = K (r_y - y) + r_u."""
    G = ct.frf(w).data
    p = ct.channels.n_outputs
    Kf = np.moveaxis(np.asarray(K(np.exp(1j * w * TS))), 2, 0)
    Si = np.linalg.inv(np.eye(ct.channels.n_inputs) + Kf @ G[:, -p:, :])
    return np.concatenate([G @ Si, Si], axis=1), G
