"""Periodic multisine excitation on a harmonic grid of ``1/T`` (thesis Sec. 2.2.1, eq. (2.1)-(2.5)).

A multisine with period ``T = N * ts_s`` (``N`` an integer number of samples) whose
frequencies are integer multiples of ``1/T`` is leakage-free when analysed with a
rectangular window of length ``T``: the window spectrum ``W(omega)`` of eq. (2.4) is
zero at every other harmonic ``n * 2*pi/T``, so each sine lands in exactly one DFT
bin (Sec. 2.2.1, Fig. 2.2).  This module designs such signals:

* random phases (thesis Sec. 2.2.3, 6.2.2: uniform amplitude spectrum, random phase);
* Schroeder phases (closed form, low crest factor for a flat spectrum);
* crest-factor-minimizing phases by the iterative clipping / L-infinity algorithm
  of Van der Ouderaa, Schoukens and Renneboog (1988), with a bounded number of
  iterations.

Frequencies are in Hz at the surface (``freqs_hz``) and rad/s inside (``omega_rad_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array, as_positive_float
from inferctl.errors import DataError

__all__ = ["Multisine", "design_multisine", "schroeder_phases"]

PhaseMethod = Literal["random", "schroeder", "crest"]

_INT_TOL = 1e-9


def _as_integer(value: float, what: str, hint: str) -> int:
    """Return ``round(value)`` if ``value`` is an integer to within ``_INT_TOL`` (relative)."""
    k = round(value)
    if abs(value - k) > _INT_TOL * max(1.0, abs(value)):
        raise DataError(f"{what} = {value:.12g} is not an integer; {hint}")
    return int(k)


@dataclass(frozen=True, eq=False)
class Multisine:
    """A periodic multisine ``u(k) = sum_l A_l cos(2 pi h_l k / N + phi_l)`` (eq. (2.1)-(2.5)).

    Parameters
    ----------
    ts_s : float
        Sampling time in seconds.
    period_samples : int
        Number of samples ``N`` in one period ``T = N * ts_s``.
    harmonics : array_like of int, shape (F,)
        Excited harmonic indices ``h_l`` of ``1/T`` (strictly increasing, ``0 < h_l < N/2``:
        no DC, no Nyquist bin).
    amplitudes : array_like, shape (F,)
        Positive amplitudes ``A_l`` of the cosines (signal units).
    phases : array_like, shape (F,)
        Phases ``phi_l`` in rad.
    """

    ts_s: float
    period_samples: int
    harmonics: NDArray[np.int64]
    amplitudes: NDArray[np.float64]
    phases: NDArray[np.float64]

    def __post_init__(self) -> None:
        ts = as_positive_float(self.ts_s, "ts_s")
        n = int(self.period_samples)
        if n != self.period_samples or n < 4:
            raise DataError(f"period_samples must be an integer >= 4, got {self.period_samples!r}")
        h = np.asarray(self.harmonics)
        if h.ndim != 1 or h.size == 0 or not np.issubdtype(h.dtype, np.integer):
            raise DataError(
                f"harmonics must be a non-empty 1-D array of integers, got {h.dtype} shape {h.shape}"
            )
        if np.any(np.diff(h) <= 0) or h[0] <= 0 or 2 * h[-1] >= n:
            raise DataError(
                f"harmonics must be strictly increasing with 0 < h < N/2 = {n / 2:g} "
                f"(no DC, no Nyquist bin), got {h[0]}..{h[-1]}"
            )
        a = as_array(self.amplitudes, "amplitudes", shape=(h.size,))
        p = as_array(self.phases, "phases", shape=(h.size,))
        if np.any(a <= 0):
            raise DataError("amplitudes must be > 0 at every excited harmonic")
        h = np.array(h, dtype=np.int64, copy=True)
        a = np.array(a, copy=True)
        p = np.array(p, copy=True)
        for arr in (h, a, p):
            arr.setflags(write=False)
        object.__setattr__(self, "ts_s", ts)
        object.__setattr__(self, "period_samples", n)
        object.__setattr__(self, "harmonics", h)
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "phases", p)

    # ------------------------------------------------------------------ frequencies
    @property
    def period_s(self) -> float:
        """Period ``T = N * ts_s`` in seconds."""
        return self.period_samples * self.ts_s

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Excited frequencies ``h_l / T`` in Hz."""
        return self.harmonics / self.period_s

    @property
    def omega_rad_s(self) -> NDArray[np.float64]:
        """Excited frequencies ``2 pi h_l / T`` in rad/s."""
        return 2 * np.pi * self.freqs_hz

    @property
    def n_freq(self) -> int:
        """Number of excited frequencies ``F``."""
        return int(self.harmonics.size)

    # ------------------------------------------------------------------ signal
    def spectrum(self) -> NDArray[np.complex128]:
        """DFT (eq. (2.4), unnormalized) of one period at the excited bins: ``N A_l exp(j phi_l) / 2``."""
        return 0.5 * self.period_samples * self.amplitudes * np.exp(1j * self.phases)

    def one_period(self) -> NDArray[np.float64]:
        """One period of the signal, shape (N,), computed by an inverse real FFT."""
        full = np.zeros(self.period_samples // 2 + 1, dtype=complex)
        full[self.harmonics] = self.spectrum()
        return np.fft.irfft(full, n=self.period_samples)

    def signal(self, n_periods: int) -> NDArray[np.float64]:
        """Return ``n_periods`` periods of the multisine, shape (n_periods * N,).

        Because every frequency is a harmonic of ``1/T`` the signal is exactly
        periodic, so a rectangular window of any whole number of periods is
        leakage-free (Sec. 2.2.1).
        """
        m = int(n_periods)
        if m != n_periods or m < 1:
            raise DataError(f"n_periods must be a positive integer, got {n_periods!r}")
        return np.tile(self.one_period(), m)

    @property
    def rms(self) -> float:
        """Root-mean-square value ``sqrt(sum A_l^2 / 2)``."""
        return float(np.sqrt(0.5 * np.sum(self.amplitudes**2)))

    @property
    def peak(self) -> float:
        """Largest absolute sample value over one period."""
        return float(np.max(np.abs(self.one_period())))

    @property
    def crest_factor(self) -> float:
        """Crest factor ``max|u(k)| / rms(u)`` of the sampled signal over one period."""
        return self.peak / self.rms

    def scaled(self, factor: float) -> Multisine:
        """Return the same multisine with all amplitudes multiplied by ``factor > 0``."""
        f = as_positive_float(factor, "factor")
        return Multisine(self.ts_s, self.period_samples, self.harmonics, self.amplitudes * f,
                         self.phases)

    def __repr__(self) -> str:
        f = self.freqs_hz
        return (
            f"Multisine(T={self.period_s:g} s, ts={self.ts_s:g} s, {self.n_freq} lines "
            f"{f[0]:.4g}..{f[-1]:.4g} Hz, rms={self.rms:.4g}, crest={self.crest_factor:.3f})"
        )


# ---------------------------------------------------------------------- phases
def schroeder_phases(n_lines: int) -> NDArray[np.float64]:
    """Schroeder phases ``phi_l = -pi l (l - 1) / F`` for a flat spectrum of ``F`` lines.

    Parameters
    ----------
    n_lines : int
        Number of lines ``F``.

    Returns
    -------
    ndarray
        The phases (rad).
    """
    ell = np.arange(1, n_lines + 1, dtype=float)
    return -np.pi * ell * (ell - 1) / n_lines


def _crest_phases(
    harmonics: NDArray[np.int64],
    amplitudes: NDArray[np.float64],
    n: int,
    phases0: NDArray[np.float64],
    *,
    max_iter: int,
    clip_start: float = 0.9,
) -> NDArray[np.float64]:
    """Crest-factor minimization by iterative clipping (Van der Ouderaa et al., 1988).

    Each iteration clips the time signal at a fraction of its peak, projects the
    clipped signal back on the excited bins with the prescribed amplitudes (keeping
    only the phases), and keeps the best phases seen.  Bounded by ``max_iter``.
    """
    spec_amp = 0.5 * n * amplitudes
    full = np.zeros(n // 2 + 1, dtype=complex)
    best = phases0.copy()
    phases = phases0.copy()
    best_peak = math.inf
    clip = clip_start
    for _ in range(max_iter):
        full[harmonics] = spec_amp * np.exp(1j * phases)
        x = np.fft.irfft(full, n=n)
        peak = float(np.max(np.abs(x)))
        if peak < best_peak * (1 - 1e-12):
            best_peak, best = peak, phases.copy()
        else:
            clip = max(0.5, clip * 0.99)  # tighten clipping slowly when stuck
        level = clip * peak
        xc = np.clip(x, -level, level)
        phases = np.angle(np.fft.rfft(xc)[harmonics])
    return best


# ---------------------------------------------------------------------- design
def design_multisine(
    *,
    ts_s: float = 1e-3,
    period_s: float = 1.0,
    f_min_hz: float | None = None,
    f_max_hz: float | None = None,
    rms: float = 1.0,
    seed: int | None = 0,
    phases: PhaseMethod = "random",
    grid_offset_hz: float = 0.0,
    harmonic_step: int = 1,
    amplitude_profile: ArrayLike | None = None,
    max_iter: int = 200,
) -> Multisine:
    """Design a leakage-free multisine on a harmonic grid of ``1/T`` (Sec. 2.2.1, 2.2.3, 6.2.2).

    The excited harmonics are ``h = offset*T + harmonic_step * j`` (``j = 0, 1, ...``) with
    ``f_min_hz <= h/T <= f_max_hz``, excluding DC and the Nyquist bin.  The thesis's
    identification input (Sec. 2.2.3) is the default: ``T = 1 s``, lines at every 1 Hz up
    to Nyquist, flat amplitude spectrum, random phases.  Its offset-grid validation input
    (Sec. 6.2.2) is ``period_s=2, grid_offset_hz=0.5, harmonic_step=2``: lines at
    0.5, 1.5, 2.5, ... Hz.

    Parameters
    ----------
    ts_s : float
        Sampling time in s.
    period_s : float
        Period ``T`` in s; ``T / ts_s`` must be an integer.
    f_min_hz, f_max_hz : float, optional
        Band in Hz (default: the lowest non-DC line up to, but excluding, Nyquist).
    rms : float
        RMS value of the signal (signal units).
    seed : int or None
        Seed for random phases (``numpy.random.default_rng``); also the start of the
        crest-factor iteration.
    phases : {"random", "schroeder", "crest"}
        Phase choice: uniform random on ``[0, 2 pi)``, Schroeder phases, or
        crest-factor-minimizing phases (iterative clipping, ``max_iter`` iterations,
        started from Schroeder phases).
    grid_offset_hz : float
        Offset of the first line in Hz; must be a multiple of ``1/T``.
    harmonic_step : int
        Spacing of the lines in harmonics of ``1/T``.
    amplitude_profile : array_like, optional
        Relative amplitudes of the lines (default flat); scaled to ``rms``.
    max_iter : int
        Iteration bound of the crest-factor minimization.

    Raises
    ------
    DataError
        ``period_s / ts_s`` not an integer, grid offset not a harmonic of ``1/T``,
        empty band, bad parameters.

    Returns
    -------
    Multisine
        The periodic excitation (lines, amplitudes, phases, crest factor).

    Examples
    --------
    >>> ms = design_multisine(ts_s=1e-3, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms=1.25, seed=1)
    >>> ms.n_freq, ms.period_samples, round(float(ms.rms), 6)
    (499, 1000, 1.25)
    """
    ts = as_positive_float(ts_s, "ts_s")
    t = as_positive_float(period_s, "period_s")
    n = _as_integer(
        t / ts, f"period_s / ts_s = {t:g} s / {ts:g} s",
        "choose a period that is an integer number of samples",
    )
    step = int(harmonic_step)
    if step != harmonic_step or step < 1:
        raise DataError(f"harmonic_step must be a positive integer, got {harmonic_step!r}")
    off = float(grid_offset_hz)
    if not math.isfinite(off) or off < 0:
        raise DataError(f"grid_offset_hz must be finite and >= 0, got {grid_offset_hz!r}")
    k0 = _as_integer(
        off * t, f"grid_offset_hz * period_s = {off:g} Hz * {t:g} s",
        f"the offset grid must consist of harmonics of 1/T = {1 / t:g} Hz; for an offset of "
        f"{off:g} Hz use a period that is a multiple of {1 / off if off else math.inf:g} s",
    )
    h = np.arange(k0, n // 2 + 1, step, dtype=np.int64)
    f = h / t
    lo = -math.inf if f_min_hz is None else float(f_min_hz)
    hi = math.inf if f_max_hz is None else float(f_max_hz)
    keep = (h > 0) & (2 * h < n) & (f >= lo - 1e-9 / t) & (f <= hi + 1e-9 / t)
    h = h[keep]
    if h.size == 0:
        raise DataError(
            f"no excited harmonics: band [{lo:g}, {hi:g}] Hz with grid offset {off:g} Hz, step "
            f"{step}/T = {step / t:g} Hz and Nyquist {0.5 / ts:g} Hz leaves no line"
        )
    if amplitude_profile is None:
        prof = np.ones(h.size)
    else:
        prof = as_array(amplitude_profile, "amplitude_profile", shape=(h.size,))
    target = as_positive_float(rms, "rms")
    amps = prof * target / np.sqrt(0.5 * np.sum(prof**2))
    rng = np.random.default_rng(seed)
    if phases == "random":
        ph = rng.uniform(0.0, 2 * np.pi, h.size)
    elif phases == "schroeder":
        ph = schroeder_phases(h.size)
    elif phases == "crest":
        ph = _crest_phases(h, amps, n, schroeder_phases(h.size), max_iter=int(max_iter))
    else:
        raise DataError(f"phases must be 'random', 'schroeder' or 'crest', got {phases!r}")
    return Multisine(ts, n, h, amps, ph)
