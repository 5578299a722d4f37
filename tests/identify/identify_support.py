"""Synthetic beam-like data for the identification tests (Sec. 4.5, Fig. 4.12-4.13).

Modal model resembling the beam (modes 4.5, 10, 35, 185, 430 Hz, 1 % damping, collocated
``Gy`` with positive residues, ``Gz`` with alternating signs), zero-order hold at 1 kHz plus
a one-sample delay; lead-lag-integrator ``K_exp`` (eq. (4.19), corrected as in SPEC.md)
with an 11 Hz crossover; ``De``, ``Ne`` from the co-inner LCF of ``H = [1.25 K, K, 1]``.

The modal model is assembled in state space (one 2-state block per mode, shared by ``z``
and ``y``), so no MIMO transfer-function conversion (which python-control does only with
slycot) is needed.  Importable by tests and benchmarks (``make_case``).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import block_diag

from inferctl.lti.coprime import coinner_lcf
from inferctl.lti.frd import FrequencyResponse

__all__ = ["MODES_HZ", "TS", "BeamCase", "beam_like", "k_exp", "make_case"]

TS = 1e-3
MODES_HZ = (4.5, 10.0, 35.0, 185.0, 430.0)
RES_Y = (1.0, 0.6, 0.5, 0.4, 0.3)
RES_Z = (1.0, -0.6, -0.7, 0.4, -0.3)


def beam_like(ts: float = TS, zeta: float = 0.01) -> control.StateSpace:
    """Continuous modal model ``sum_i 1e3 r_i / (s^2 + 2 zeta w_i s + w_i^2)``, ZOH, one sample delay."""
    blocks, cols = [], []
    for f in MODES_HZ:
        w = 2 * np.pi * f
        blocks.append(np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]]))
        cols.append([0.0, 1e3])
    A = block_diag(*blocks)
    B = np.concatenate(cols)[:, None]
    C = np.zeros((2, A.shape[0]))
    C[0, 0::2] = RES_Z
    C[1, 0::2] = RES_Y
    Gd = control.c2d(control.ss(A, B, C, np.zeros((2, 1))), ts, "zoh")
    delay = control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], dt=ts)
    out = control.series(delay, Gd)
    return control.ss(out.A, out.B, out.C, out.D, dt=ts, outputs=["z", "y"], inputs=["u"])


def k_exp(G: control.StateSpace, ts: float = TS, fc_hz: float = 11.0) -> control.StateSpace:
    """Lead-lag-integrator ``K_exp`` (Tustin) with ``|Gy K| = 1`` at ``fc_hz``."""
    s = control.tf("s")
    fz, fp, fi, fr = 3.67, 77.0, 2.75, 121.0
    Kc = (
        (s / (2 * np.pi * fz) + 1)
        / (s / (2 * np.pi * fp) + 1)
        * (s / (2 * np.pi * fi) + 1)
        / s
        / (s / (2 * np.pi * fr) + 1)
    )
    Kd = control.ss(control.c2d(Kc, ts, "tustin"))
    z = np.exp(1j * 2 * np.pi * fc_hz * ts)
    gain = 1.0 / abs(complex(G[1, 0](z)) * complex(Kd(z)))
    return control.ss(Kd.A, Kd.B, Kd.C * gain, Kd.D * gain, dt=ts)


@dataclass
class BeamCase:
    """Plant, controller, co-inner factors and closed-loop FRF of the beam-like case."""

    G: control.StateSpace
    K: control.StateSpace
    De_ss: control.StateSpace
    Ne2_ss: control.StateSpace
    omega: np.ndarray
    De: FrequencyResponse
    Ne2: FrequencyResponse
    cl: FrequencyResponse  # r_u -> [z, y, u]


def make_case(freqs_hz: np.ndarray, beta1: float = 1.25, ts: float = TS) -> BeamCase:
    """Build the beam-like case on a grid in Hz (noise-free closed-loop data)."""
    G = beam_like(ts)
    K = k_exp(G, ts)
    H = control.ss(
        K.A, np.hstack([beta1 * K.B, K.B, np.zeros_like(K.B)]), K.C,
        np.hstack([beta1 * K.D, K.D, [[1.0]]]), dt=ts,
    )
    lcf = coinner_lcf(H)
    De_ss, Ne = lcf.M, lcf.N
    Ne2_ss = Ne[0, 1]
    omega = 2 * np.pi * np.asarray(freqs_hz, dtype=float)
    De = FrequencyResponse.from_system(De_ss, omega)
    Ne2 = FrequencyResponse.from_system(Ne2_ss, omega)
    Gf = FrequencyResponse.from_system(G, omega)
    Kf = FrequencyResponse.from_system(K, omega)
    S = 1.0 / (1.0 + Kf.data[:, 0, 0] * Gf.data[:, 1, 0])
    cl_data = np.stack([Gf.data[:, 0, 0] * S, Gf.data[:, 1, 0] * S, S], axis=1)[:, :, None]
    cl = FrequencyResponse(omega, cl_data, ("z", "y", "u"), ("r_u",), De.timebase)
    return BeamCase(G, K, De_ss, Ne2_ss, omega, De, Ne2, cl)
