"""Independent simulation oracle for the experiment tests: a discrete SISO loop stepped in time.

Plant ``Gz, Gy`` (shared poles, different zeros, strictly proper), controller
``u = K1 r_z + K2 (r_y - y) + r_u``.  The loop is stepped sample by sample (vectorized
over Monte Carlo runs); truths come from ``scipy.signal.freqz`` of the same polynomials.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import signal

TS = 1.0 / 64  # 64 samples per 1-s period: lines at 1..31 Hz
N = 64


def _resonance(f_hz: float, zeta: float, ts: float) -> tuple[np.ndarray, np.ndarray]:
    w = 2 * np.pi * f_hz
    b, a, _ = signal.cont2discrete(([w**2], [1, 2 * zeta * w, w**2]), ts, method="zoh")
    return np.ravel(b), np.ravel(a)


@dataclass(frozen=True)
class Loop:
    """Polynomials (in z^-1) of Gz, Gy (common denominator), K1, K2."""

    bz: np.ndarray
    by: np.ndarray
    ag: np.ndarray
    bk1: np.ndarray
    ak1: np.ndarray
    bk2: np.ndarray
    ak2: np.ndarray
    ts_s: float = TS

    def freq(self, omega_rad_s: np.ndarray) -> dict[str, np.ndarray]:
        wd = omega_rad_s * self.ts_s
        gz = signal.freqz(self.bz, self.ag, worN=wd)[1]
        gy = signal.freqz(self.by, self.ag, worN=wd)[1]
        k1 = signal.freqz(self.bk1, self.ak1, worN=wd)[1]
        k2 = signal.freqz(self.bk2, self.ak2, worN=wd)[1]
        s = 1.0 / (1.0 + k2 * gy)
        return {"Gz": gz, "Gy": gy, "K1": k1, "K2": k2, "S": s}


def default_loop() -> Loop:
    by, ag = _resonance(8.0, 0.3, TS)
    # Gz: same poles, a different (non-minimum-phase-free) zero: Gz = Gy * (1 - 0.6 z^-1)/0.4
    bz = np.convolve(by, [1.0, -0.6])[: ag.size + 1] / 0.4
    ag_z = ag
    if bz.size > ag_z.size:
        ag_z = np.append(ag, 0.0)
    bk2 = np.array([0.8, -0.5])  # lead-like K2
    ak2 = np.array([1.0, -0.2])
    bk1 = np.array([0.3, 0.1])
    ak1 = np.array([1.0, -0.5])
    by_pad = np.append(by, np.zeros(ag_z.size - by.size))
    return Loop(bz, by_pad, ag_z, bk1, ak1, bk2, ak2)


def _ss(b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", signal.BadCoefficients)
        A, B, C, D = signal.tf2ss(b, a)
    return A, B[:, 0], C[0], float(D[0, 0])


def simulate(
    loop: Loop,
    r_z: np.ndarray,
    r_y: np.ndarray,
    r_u: np.ndarray,
    v_z: np.ndarray | float = 0.0,
    v_y: np.ndarray | float = 0.0,
) -> dict[str, np.ndarray]:
    """Step the loop; noise arrays have shape (runs, n) (or scalars). Returns (runs, n) signals."""
    n = r_u.shape[-1]
    v_z = np.broadcast_to(v_z, np.broadcast_shapes(np.shape(v_z), (n,)))
    v_y = np.broadcast_to(v_y, np.broadcast_shapes(np.shape(v_y), (n,)))
    runs = v_y.shape[0] if v_y.ndim == 2 else (v_z.shape[0] if v_z.ndim == 2 else 1)
    v_z = np.broadcast_to(v_z, (runs, n))
    v_y = np.broadcast_to(v_y, (runs, n))
    # plant: one state for both outputs (shared denominator), Gz and Gy differ in C only
    Ag, Bg, Cy, Dy = _ss(loop.by, loop.ag)
    _, _, Cz, Dz = _ss(loop.bz, loop.ag)
    assert Dy == 0.0 and Dz == 0.0, "plant must be strictly proper for the loop to be causal"
    A1, B1, C1, D1 = _ss(loop.bk1, loop.ak1)
    A2, B2, C2, D2 = _ss(loop.bk2, loop.ak2)
    x = np.zeros((runs, Ag.shape[0]))
    x1 = np.zeros((runs, A1.shape[0]))
    x2 = np.zeros((runs, A2.shape[0]))
    out = {k: np.empty((runs, n)) for k in ("u", "y", "z")}
    for k in range(n):
        y = x @ Cy + v_y[:, k]
        z = x @ Cz + v_z[:, k]
        e = r_y[k] - y
        u = (x1 @ C1 + D1 * r_z[k]) + (x2 @ C2 + D2 * e) + r_u[k]
        x1 = x1 @ A1.T + np.outer(np.full(runs, r_z[k]), B1)
        x2 = x2 @ A2.T + e[:, None] * B2
        x = x @ Ag.T + u[:, None] * Bg
        out["u"][:, k], out["y"][:, k], out["z"][:, k] = u, y, z
    return out


@dataclass(frozen=True)
class Rec:
    """Minimal record object (duck-typed, like the twin's ClosedLoopRecord)."""

    ts_s: float
    r_z: np.ndarray
    r_y: np.ndarray
    r_u: np.ndarray
    u: np.ndarray
    y: np.ndarray
    z: np.ndarray


class LoopPlant:
    """A Plant implementation around :func:`simulate` with white output noise."""

    def __init__(self, loop: Loop, sigma: float = 0.0) -> None:
        self.loop = loop
        self.sigma = sigma
        self.calls: list[int | None] = []

    @property
    def ts_s(self) -> float:
        return self.loop.ts_s

    truth = None  # a plant without known dynamics (as hardware)

    def run_closed_loop(self, controller, r_z, r_y, r_u, *, seed):
        self.calls.append(seed)
        rng = np.random.default_rng(seed)
        n = r_u.size
        vz = self.sigma * rng.standard_normal((1, n))
        vy = self.sigma * rng.standard_normal((1, n))
        o = simulate(self.loop, r_z, r_y, r_u, vz, vy)
        return Rec(self.ts_s, r_z, r_y, r_u, o["u"][0], o["y"][0], o["z"][0])
