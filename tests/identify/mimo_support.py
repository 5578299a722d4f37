"""Data of the MIMO identification tests: synthetic plants of known order, the twin's loops.

``rational_plant``: a random stable discrete plant ``u -> [z; y1; y2]`` of McMillan degree
``m nu`` with generic ``B`` (controllability indices all ``nu``, the generic case), so that
the common-degree RMFD of order ``m nu`` represents it exactly.  ``twin_controller`` is
``K_exp`` of eq. (4.19) per loop (a1 <- s1, a3 <- s3; a2 without feedback), the controller of
``tests/experiment/_mimo_sim.py``.
"""

from __future__ import annotations

import math

import control
import numpy as np

from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin

__all__ = ["TS", "closed_loop_frf", "rational_plant", "static_dynamic_controller",
           "twin_controller"]

TS = 1e-3


def rational_plant(m: int, nu: int, seed: int) -> control.StateSpace:
    """Stable plant with 3 outputs ``[z; y1; y2]`` and ``m`` inputs, McMillan degree ``m nu``."""
    rng = np.random.default_rng(seed)
    n = m * nu
    A = np.zeros((n, n))
    for i in range(n // 2):
        r, th = 0.6 + 0.35 * rng.random(), np.pi * (0.05 + 0.8 * rng.random())
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = r * np.array([[np.cos(th), -np.sin(th)],
                                                              [np.sin(th), np.cos(th)]])
    if n % 2:
        A[-1, -1] = 0.5
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((3, n))
    D = 0.1 * rng.standard_normal((3, m))
    return control.ss(A, B, C, D, TS)


def static_dynamic_controller(m: int, seed: int = 7) -> control.StateSpace:
    """``K(z) = K0 (z - 0.5) / (z - 0.9)``, ``K0`` random ``m x 2`` of size 0.1."""
    K0 = 0.1 * np.random.default_rng(seed).standard_normal((m, 2))
    return control.ss(0.9 * np.eye(2), np.eye(2), 0.4 * K0, K0, TS)


def closed_loop_frf(G: control.StateSpace, K: control.StateSpace, w: np.ndarray
                    ) -> tuple[FrequencyResponse, np.ndarray]:
    """Exact ``[G; I] (I + K Gy)^{-1}`` (``Gy`` the last two rows) and ``G`` on the grid."""
    m = G.ninputs
    Gfr = FrequencyResponse.from_system(G, w)
    Gf = Gfr.data
    Kf = FrequencyResponse.from_system(K, w).data
    Si = np.linalg.inv(np.eye(m) + Kf @ Gf[:, 1:, :])
    T = np.concatenate([Gf @ Si, Si], axis=1)
    outs = ("z", "y1", "y2", *(f"u{i}" for i in range(m)))
    return FrequencyResponse(w, T, outs, tuple(f"r_u{i}" for i in range(m)), Gfr.timebase), Gf


def _kexp(twin: DigitalTwin) -> control.StateSpace:
    w = [2 * math.pi * f for f in (3.67, 77.0, 2.75, 121.0)]
    K = (control.tf([1 / w[0], 1], [1 / w[1], 1]) * control.tf([1 / w[2], 1], [1, 0])
         * control.tf([1], [1 / w[3], 1]))
    Kd = control.c2d(K, TS, "tustin")
    wc = 2 * math.pi * 11.0
    gy = twin.frf(np.array([wc])).response("y", "u")[0]
    return control.ss(Kd * (1 / abs(gy * Kd(np.exp(1j * wc * TS)))))


def twin_controller(twin: DigitalTwin, preset: str) -> control.StateSpace:
    """``K_exp`` per loop: a1 <- s1, a3 <- s3 (a2, if present, gets no feedback)."""
    K = _kexp(twin)
    K2 = control.append(K, K)
    if preset == "a1_a3":
        return K2
    C, D = np.asarray(K2.C), np.asarray(K2.D)
    return control.ss(np.asarray(K2.A), np.asarray(K2.B), np.vstack([C[0], 0 * C[0], C[1]]),
                      np.vstack([D[0], [0.0, 0.0], D[1]]), TS)
