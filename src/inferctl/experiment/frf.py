"""Nonparametric FRFs from periodic closed-loop data (thesis Sec. 2.2.2, 2.2.3, 4.5.3).

Pipeline, all vectorized (one ``rfft`` over the reshaped periods):

1. check the record is an integer number of periods, drop ``n_transient`` periods;
2. per-period DFT (eq. (2.4)) at the excited bins, ``X^[m](k)``;
3. average over the ``M`` kept periods (eq. (2.10)-(2.11)) and estimate the sample
   covariance of the noise from the period-to-period variation; the covariance of
   the average is ``1/M`` times the per-period covariance (eq. (2.12)-(2.14));
4. closed-loop FRFs: the excitation ``r_u`` is known exactly (``sigma_U = 0``,
   Sec. 2.2.3), so ``T_hat(k) = Y_bar(k) / R(k)`` is unbiased and its covariance is
   ``Cov(Y_bar(k)) / |R(k)|^2``;
5. plant FRF ``G = [Gz; Gy] = [Gz S; Gy S] / S`` (process sensitivity divided by
   sensitivity, Sec. 2.2.3) with first-order (delta-method) covariance.

Also the leakage tools of Sec. 2.2.1: the DTFT of a finite record (eq. (2.4)) at
arbitrary frequencies and the closed-form spectrum of the rectangular window
(Dirichlet kernel, Fig. 2.2).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats

from inferctl._checks import as_array
from inferctl.errors import DataError
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import check_ts, validate_record
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete

__all__ = [
    "OUTPUTS",
    "REFERENCES",
    "ClosedLoopFRF",
    "PeriodSpectra",
    "PeriodicityWarning",
    "closed_loop_frf",
    "dtft",
    "nine_block_frf",
    "plant_from_closed_loop",
    "rect_window_spectrum",
    "spectra",
]

Periodicity = Literal["warn", "raise", "ignore"]
OUTPUTS: tuple[str, ...] = ("z", "y", "u")
REFERENCES: tuple[str, ...] = ("r_z", "r_y", "r_u")


class PeriodicityWarning(UserWarning):
    """The first kept period differs from the others by more than the noise explains."""


# ---------------------------------------------------------------------- leakage (Sec. 2.2.1)
def dtft(x: ArrayLike, omega_rad_s: ArrayLike, ts_s: float) -> NDArray[np.complex128]:
    """Fourier transform of a finite record, eq. (2.4): ``sum_k x(k) exp(-j omega k ts_s)``.

    Evaluated at arbitrary frequencies ``omega_rad_s`` (rad/s) by one matrix product.

    Parameters
    ----------
    x : array_like
        The record (1-D).
    omega_rad_s : array_like
        Frequencies (rad/s).
    ts_s : float
        Sampling time (s).

    Returns
    -------
    ndarray
        Complex spectrum at ``omega_rad_s``.
    """
    xv = as_array(x, "x", ndim=1)
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    k = np.arange(xv.size)
    return np.exp(-1j * np.outer(w * ts_s, k)) @ xv


def rect_window_spectrum(omega_rad_s: ArrayLike, n_samples: int, ts_s: float) -> NDArray[np.complex128]:
    """Closed-form spectrum of the rectangular window of ``N`` samples (Dirichlet kernel).

    ``W(omega) = sum_{k=0}^{N-1} exp(-j omega k ts) = exp(-j (N-1) theta / 2)
    sin(N theta / 2) / sin(theta / 2)`` with ``theta = omega ts``; it vanishes at every
    nonzero harmonic ``omega = 2 pi n / (N ts)`` (Sec. 2.2.1, Fig. 2.2a).

    Parameters
    ----------
    omega_rad_s : array_like
        Frequencies (rad/s).
    n_samples : int
        Window length ``N``.
    ts_s : float
        Sampling time (s).

    Returns
    -------
    ndarray
        ``W(omega)``.
    """
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    theta = w * ts_s
    half = np.sin(theta / 2)
    near0 = np.abs(half) < 1e-12
    safe = np.where(near0, 1.0, half)
    ratio = np.where(near0, n_samples * np.cos(n_samples * theta / 2) / np.cos(theta / 2),
                     np.sin(n_samples * theta / 2) / safe)
    return np.exp(-1j * (n_samples - 1) * theta / 2) * ratio


# ---------------------------------------------------------------------- period spectra
@dataclass(frozen=True, eq=False)
class PeriodSpectra:
    """Per-period and averaged spectra of periodic signals (eq. (2.10)-(2.14)).

    Attributes
    ----------
    bins : ndarray of int, shape (F,)
        DFT bins (harmonics of ``1/T``).
    per_period : ndarray, shape (M, F, n_ch)
        DFT (eq. (2.4), unnormalized) of each kept period.
    mean : ndarray, shape (F, n_ch)
        Average over the ``M`` kept periods, eq. (2.10).
    noise_covariance : ndarray, shape (F, n_ch, n_ch)
        Noise covariance of one period's spectrum: from the non-excited bins of the
        ``M``-period DFT (default) or the period-to-period sample covariance (eq. (2.12),
        ``1/(M-1)`` normalization); see :func:`spectra`.
    covariance : ndarray, shape (F, n_ch, n_ch)
        Covariance of ``mean``: ``noise_covariance / M`` (eq. (2.13)).
    n_transient : int
        Periods dropped at the start.
    transient_flagged : int
        Number of (bin, channel) pairs where the first kept period differs from the
        later ones beyond the 99.9 % level of the noise (see :func:`spectra`).
    transient_allowed : int
        Largest count compatible with noise (false-alarm probability 1e-6).
    noise_dof : int
        Complex samples behind ``noise_covariance`` per line: ``2 h`` non-excited bins, or
        ``M - 1`` for the period scatter (0: not recorded).
    """

    bins: NDArray[np.int64]
    per_period: NDArray[np.complex128]
    mean: NDArray[np.complex128]
    noise_covariance: NDArray[np.complex128]
    covariance: NDArray[np.complex128]
    n_transient: int
    transient_flagged: int = 0
    transient_allowed: int = 0
    noise_dof: int = 0

    @property
    def n_periods_used(self) -> int:
        """Number ``M`` of averaged periods."""
        return int(self.per_period.shape[0])

    @property
    def variance(self) -> NDArray[np.float64]:
        """Variance of the averaged spectra, shape (F, n_ch) (eq. (2.13))."""
        return np.real(np.diagonal(self.covariance, axis1=1, axis2=2))

    @property
    def snr(self) -> NDArray[np.float64]:
        """SNR ``|X_M| / sigma_{X_M}`` of the averaged spectra, eq. (2.14) (inf if noise-free)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.abs(self.mean) / np.sqrt(self.variance)


def _periodicity_test(xm: NDArray[np.complex128]) -> tuple[int, int]:
    """Count (bin, channel) pairs where the first kept period is an outlier.

    The first period is compared with the mean of the other ``M-1``; the noise
    variance is estimated from those ``M-1`` alone, so for circular complex Gaussian
    noise ``|X1 - X_ref|^2 / (s^2 (1 + 1/(M-1)))`` is ``F(2, 2(M-2))`` distributed
    under periodicity.  A pair is flagged beyond the 99.9 % quantile; the record is
    not periodic if more pairs are flagged than a binomial count explains at a
    false-alarm probability of 1e-6.  Needs ``M >= 3``.
    """
    m = xm.shape[0]
    rest = xm[1:]
    ref = rest.mean(axis=0)
    var = np.sum(np.abs(rest - ref) ** 2, axis=0) / (m - 2)
    floor = (1e-9 * np.abs(ref)) ** 2 + 1e-300  # deterministic (noise-free) channels
    ratio = np.abs(xm[0] - ref) ** 2 / ((var + floor) * (1 + 1 / (m - 1)))
    thr = stats.f.ppf(0.999, 2, 2 * (m - 2))
    n = ratio.size
    flagged = int(np.count_nonzero(ratio > thr))
    allowed = int(stats.binom.ppf(1 - 1e-6, n, 1e-3))
    return flagged, allowed


def _noise_bins(noise_bins: int | None, m: int) -> int:
    """Return the half-width ``h`` (bins of the ``M``-period DFT) of the noise estimate (0: eq. 2.12)."""
    if noise_bins is None:  # ceil(M / 8) bins, +- 1/(8 T) Hz, and at least 8 (16 samples)
        return min(m - 1, max(-(-m // 8), 8))
    h = int(noise_bins)
    if h != noise_bins or h < 0 or h > m - 1:
        raise DataError(f"noise_bins must be an integer in [0, M - 1 = {m - 1}] (M kept periods), "
                        f"got {noise_bins!r}")
    return h


def _neighbour_covariance(kept: NDArray[np.float64], b: NDArray[np.integer], m: int,
                          h: int) -> NDArray[np.complex128]:
    """Noise covariance of one period's spectrum from the non-excited bins of the long DFT.

    ``kept`` holds the ``M`` kept periods back to back.  Its DFT ``X`` at bin ``M k + j``,
    ``0 < |j| <= h < M``, is noise only; ``E[X X^H] = M C(f)`` with ``C`` the covariance of one
    period's noise spectrum (Parseval per bin), so ``C(f_k) ~ sum_j X X^H / (n_j M)``: the
    covariance of the average ``C / M`` (eq. (2.13)) is that of the long DFT at ``M k`` over
    ``M^2``.  Bins outside ``(0, Nyquist)`` are skipped (the lowest and highest lines use the
    side that exists).
    """
    full = np.fft.rfft(kept, axis=0)  # (M N / 2 + 1, n_ch)
    offs = np.concatenate([np.arange(-h, 0), np.arange(1, h + 1)])
    idx = b[:, None] * m + offs[None, :]  # (F, 2h); never a multiple of M since 0 < |j| < M
    ok = (idx > 0) & (idx < full.shape[0] - (1 if kept.shape[0] % 2 == 0 else 0))
    xs = full[np.where(ok, idx, 0)] * ok[:, :, None]  # (F, 2h, n_ch), zero where skipped
    n_ok = np.maximum(ok.sum(axis=1), 1)
    return np.einsum("fji,fjk->fik", xs, xs.conj()) / (n_ok * m)[:, None, None]


def spectra(
    record_signals: ArrayLike,
    period_samples: int,
    bins: ArrayLike,
    n_transient: int = 0,
    *,
    periodicity: Periodicity = "warn",
    name: str = "record",
    noise_bins: int | None = None,
) -> PeriodSpectra:
    """Per-period DFTs at ``bins``, their average and the covariance of the average.

    The noise covariance (docs/noise.md).  The average over the ``M`` kept periods is the DFT
    of the whole kept record at bin ``M k`` divided by ``M``, so the covariance of the average
    is ``E[N_full(M k) N_full(M k)^H] / M^2`` with ``N_full`` the noise's DFT over ``M`` periods.
    The default estimates it from the ``2 h`` non-excited bins ``M k +- 1 .. M k +- h`` of that
    long DFT (they hold noise only: periodic signals, distortions included, live on the bins
    ``M k``): ``h = noise_bins`` or, by default, ``max(ceil(M / 8), 8)`` (capped at ``M - 1``):
    a smoothing of the noise spectrum over ``+- 1/(8 T)`` Hz, with at least 16 samples.  The
    thesis's period-to-period sample covariance (eq. (2.12), ``noise_bins = 0``) estimates the
    same quantity only if the per-period DFTs of the noise are uncorrelated and leakage-free:
    a 1-period rectangular window leaks noise power from ``|f - f_k| >> 1/T`` into the bin
    (sidelobes ~ 1/(pi (f - f_k) T)), which dominates where the noise spectrum has a deep notch
    (the suspension modes' anti-resonances of ``K S`` on the twin: 6-40x the variance of ``u``
    at 3-5 Hz), while the long window of the average does not leak it.

    Parameters
    ----------
    record_signals : array_like, shape (n,) or (n, n_ch)
        Periodic signals, ``n`` an integer multiple of ``period_samples``.
    period_samples : int
        Samples per period ``N``.
    bins : array_like of int, shape (F,)
        DFT bins to keep, ``0 <= bin <= N/2``.
    n_transient : int
        Number of leading periods to drop (transient of the loop).
    periodicity : {"warn", "raise", "ignore"}
        What to do if the first kept period is not consistent with the rest
        (transient not died out, or the data are not periodic); needs ``M >= 3``.
    name : str
        Name used in messages.
    noise_bins : int, optional
        Non-excited bins ``h`` on each side of every line for the noise covariance (see
        above); ``0``: the period-to-period sample covariance (eq. (2.12)); default
        ``min(M - 1, max(ceil(M / 8), 8))``.

    Returns
    -------
    PeriodSpectra
        Averages (eq. (2.10)), the noise covariance of one period's spectrum and the
        ``1/M`` covariance of the average (eq. (2.12)-(2.14)).

    Raises
    ------
    DataError
        Length not an integer number of periods (the message says how many samples
        are extra), fewer than 2 kept periods, NaN/inf, bins out of range, and (with
        ``periodicity="raise"``) a non-periodic record.
    """
    if periodicity not in ("warn", "raise", "ignore"):
        raise DataError(f"periodicity must be 'warn', 'raise' or 'ignore', got {periodicity!r}")
    x = as_array(record_signals, name)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise DataError(f"{name} must have shape (n_samples,) or (n_samples, n_channels), got {x.shape}")
    n_per = int(period_samples)
    if n_per != period_samples or n_per < 2:
        raise DataError(f"period_samples must be an integer >= 2, got {period_samples!r}")
    n = x.shape[0]
    n_periods, extra = divmod(n, n_per)
    if extra:
        raise DataError(
            f"{name} has {n} samples, which is {n_periods} periods of {n_per} samples plus "
            f"{extra} extra sample(s); the record must be an integer number of periods "
            f"(trim {extra} sample(s) or record {n_per - extra} more)"
        )
    n_tr = int(n_transient)
    if n_tr != n_transient or n_tr < 0:
        raise DataError(f"n_transient must be a non-negative integer, got {n_transient!r}")
    m = n_periods - n_tr
    if m < 2:
        raise DataError(
            f"{name} has {n_periods} period(s); after dropping n_transient = {n_tr} only {m} "
            "remain, but at least 2 are needed to estimate the noise covariance (eq. (2.12))"
        )
    b = np.asarray(bins)
    if b.ndim != 1 or not np.issubdtype(b.dtype, np.integer):
        raise DataError(f"bins must be a 1-D integer array, got {b.dtype} shape {b.shape}")
    if b.size and (b.min() < 0 or 2 * b.max() > n_per):
        raise DataError(f"bins must lie in [0, N/2 = {n_per // 2}], got {b.min()}..{b.max()}")
    h = _noise_bins(noise_bins, m)
    periods = x.reshape(n_periods, n_per, x.shape[1])[n_tr:]
    xm = np.fft.rfft(periods, axis=1)[:, b, :]  # (M, F, n_ch), eq. (2.4) per period
    mean = xm.mean(axis=0)  # eq. (2.10)
    if h == 0:  # eq. (2.12): period-to-period sample covariance
        dev = xm - mean
        noise_cov = np.einsum("mfi,mfj->fij", dev, dev.conj()) / (m - 1)
    else:
        noise_cov = _neighbour_covariance(periods.reshape(m * n_per, x.shape[1]), b, m, h)
    cov = noise_cov / m  # eq. (2.13): covariance of the average
    flagged, allowed = (0, 0)
    if periodicity != "ignore" and m >= 3:
        flagged, allowed = _periodicity_test(xm)
        if flagged > allowed:
            msg = (
                f"{name} is not periodic / transient not died out: the first kept period "
                f"(period {n_tr}) differs from the mean of the other {m - 1} beyond the noise "
                f"level at {flagged} of {xm.shape[1] * xm.shape[2]} (bin, channel) pairs "
                f"(at most {allowed} expected from noise); increase n_transient"
            )
            if periodicity == "raise":
                raise DataError(msg)
            warnings.warn(msg, PeriodicityWarning, stacklevel=2)
    return PeriodSpectra(b.astype(np.int64), xm, mean, noise_cov, cov, n_tr, flagged, allowed,
                         m - 1 if h == 0 else 2 * h)


# ---------------------------------------------------------------------- closed loop
@dataclass(frozen=True, eq=False)
class ClosedLoopFRF:
    """Closed-loop and plant FRFs from one periodic closed-loop experiment (Sec. 2.2.3, 4.5.3).

    Attributes
    ----------
    closed_loop : FrequencyResponse
        Shape (3, 1): outputs ``("z", "y", "u")``, input ``(excitation,)``.  For
        ``excitation="r_u"`` the column is ``[Gz S; Gy S; S]`` (eq. (3.11), last column).
        Covariance: joint 3x3 per frequency.
    plant : FrequencyResponse
        Shape (2, 1): ``G = [Gz; Gy]`` from ``u``, the ratio of the ``z, y`` rows to the
        ``u`` row; covariance 2x2 per frequency (delta method).
    excitation : str
        The excited reference (``"r_u"``, ``"r_y"`` or ``"r_z"``).
    n_periods_used : int
        Number ``M`` of averaged periods.
    n_transient : int
        Periods dropped.
    snr : ndarray, shape (F, 3)
        SNR of the averaged output spectra ``z, y, u`` (eq. (2.14)), linear.
    spectra : PeriodSpectra
        The underlying spectra of ``(r, z, y, u)``.
    """

    closed_loop: FrequencyResponse
    plant: FrequencyResponse
    excitation: str
    n_periods_used: int
    n_transient: int
    snr: NDArray[np.float64]
    spectra: PeriodSpectra

    @property
    def omega_rad_s(self) -> NDArray[np.float64]:
        """Frequency grid in rad/s."""
        return self.closed_loop.omega_rad_s

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Frequency grid in Hz."""
        return self.closed_loop.freqs_hz

    @property
    def snr_db(self) -> NDArray[np.float64]:
        """SNR of the averaged output spectra in dB, shape (F, 3) for ``z, y, u``."""
        with np.errstate(divide="ignore"):
            return 20 * np.log10(self.snr)


def closed_loop_frf(
    record: Any,
    multisine: Multisine,
    *,
    n_transient: int,
    excitation: str = "r_u",
    periodicity: Periodicity = "warn",
    noise_bins: int | None = None,
) -> ClosedLoopFRF:
    """Closed-loop FRFs and the plant FRF from a periodic closed-loop experiment.

    The loop is ``u = K1 r_z + K2 (r_y - y) + r_u``, ``y = Gy u``, ``z = Gz u`` plus
    noise, so ``[z; y; u] = [Gz; Gy; 1] S [K1 K2 1] [r_z; r_y; r_u]`` with
    ``S = (1 + K2 Gy)^-1`` (eq. (3.11)).  With one reference excited by the
    multisine and the other two zero:

    * ``T_hat(k) = X_bar(k) / R(k)`` for ``X = z, y, u`` (eq. (2.10)); ``R`` is known
      exactly (``sigma_U = 0``, Sec. 2.2.3), hence ``T_hat`` is unbiased and
      ``Cov(T_hat(k)) = Cov(X_bar(k)) / |R(k)|^2 = C_X(k) / (M |R(k)|^2)`` (eq. (2.13));
    * ``G = [Gz; Gy] = T_hat[z, y] / T_hat[u]`` (the excitation factor ``K1``, ``K2``
      or 1 cancels): for ``r_u`` it is process sensitivity over sensitivity
      (Sec. 2.2.3).  Delta method: with ``c = [N_z, N_y, D]``,
      ``dG = J dc``, ``J = (1/D) [[1, 0, -Gz], [0, 1, -Gy]]``, ``Cov(G) = J Cov(c) J^H``
      (first order; accurate when the SNR of ``D`` is high).

    Parameters
    ----------
    record : Record
        Object with ``ts_s, r_z, r_y, r_u, u, y, z`` (1-D, equal lengths).
    multisine : Multisine
        The excitation design (gives period and excited bins).
    n_transient : int
        Number of leading periods to drop.
    excitation : {"r_u", "r_y", "r_z"}
        Which reference carried the multisine; the other two must be zero.
    periodicity : {"warn", "raise", "ignore"}
        Transient / periodicity check, see :func:`spectra`.
    noise_bins : int, optional
        Bins of the noise estimate (:func:`spectra`; 0: eq. (2.12)).

    Raises
    ------
    DataError
        Record invalid (unequal lengths, NaN/inf), sampling-time mismatch with the
        multisine, non-integer number of periods, other references nonzero,
        excitation with no content at an excited bin.

    Returns
    -------
    ClosedLoopFRF
        Closed-loop FRFs, the plant FRF and their covariance on the excited lines.
    """
    rec = validate_record(record)
    check_ts(rec.ts_s, multisine.ts_s, "record", "multisine")
    if excitation not in REFERENCES:
        raise DataError(f"excitation must be one of {list(REFERENCES)}, got {excitation!r}")
    for other in REFERENCES:
        if other != excitation:
            peak = float(np.max(np.abs(getattr(rec, other)), initial=0.0))
            if peak != 0.0:
                raise DataError(
                    f"closed_loop_frf with excitation={excitation!r} needs the other references "
                    f"to be zero, but max|{other}| = {peak:.3g}"
                )
    sig = np.column_stack([getattr(rec, excitation), rec.z, rec.y, rec.u])
    sp = spectra(sig, multisine.period_samples, multisine.harmonics, n_transient,
                 periodicity=periodicity, name="record", noise_bins=noise_bins)
    r = sp.mean[:, 0]  # exact excitation (sigma_U = 0)
    r_abs = np.abs(r)
    weak = r_abs <= 1e-12 * max(float(r_abs.max(initial=0.0)), 1e-300)
    if np.any(weak):
        k = int(np.argmax(weak))
        raise DataError(
            f"{excitation} has no content at {int(weak.sum())} excited bin(s) (first "
            f"{multisine.freqs_hz[k]:g} Hz); is the record excited with this multisine?"
        )
    out = sp.mean[:, 1:]  # (F, 3): z, y, u
    t_hat = out / r[:, None]
    cov_t = sp.covariance[:, 1:, 1:] / (r_abs**2)[:, None, None]
    tb = Discrete(rec.ts_s)
    w = multisine.omega_rad_s
    cl = FrequencyResponse(w, t_hat[:, :, None], OUTPUTS, (excitation,), tb, cov_t)

    plant = plant_from_closed_loop(cl)
    return ClosedLoopFRF(cl, plant, excitation, sp.n_periods_used, sp.n_transient,
                         sp.snr[:, 1:], sp)


def plant_from_closed_loop(cl: FrequencyResponse) -> FrequencyResponse:
    """Plant FRF ``u -> [z, y]`` from the closed loop ``r -> [z, y, u]`` (Sec. 2.2.3).

    ``G = T[z, y] / T[u]`` (the excitation factor cancels) with the first-order (delta-method)
    covariance ``Cov(G) = J Cov(T) J^H``, ``J = (1/T_u) [[1, 0, -Gz], [0, 1, -Gy]]``.

    Parameters
    ----------
    cl : FrequencyResponse
        Shape (3, 1), outputs ``(z, y, u)``, with its 3x3 covariance per frequency.

    Returns
    -------
    FrequencyResponse
        Shape (2, 1), outputs ``(z, y)``, input ``u``, with its 2x2 covariance.

    Raises
    ------
    DataError
        For a closed loop without covariance or of another shape.
    """
    if cl.shape != (3, 1) or cl.covariance is None:
        raise DataError(f"need the closed loop r -> [z, y, u] with its covariance, got shape "
                        f"{cl.shape}{'' if cl.covariance is not None else ' without covariance'}")
    t_hat = cl.data[:, :, 0]
    d = t_hat[:, 2]
    g = t_hat[:, :2] / d[:, None]  # [Gz S; Gy S] / S, Sec. 2.2.3
    jac = np.zeros((d.size, 2, 3), dtype=complex)
    jac[:, 0, 0] = 1.0
    jac[:, 1, 1] = 1.0
    jac[:, :, 2] = -g
    jac /= d[:, None, None]
    cov_g = jac @ cl.covariance @ np.conj(np.swapaxes(jac, 1, 2))
    return FrequencyResponse(cl.omega_rad_s, g[:, :, None], ("z", "y"), ("u",), cl.timebase, cov_g)


def nine_block_frf(cl: ClosedLoopFRF, K: FrequencyResponse) -> FrequencyResponse:
    """Nine-block closed-loop FRF ``[Gz; Gy; 1] S [K1 K2 1]`` (eq. (3.11)) from the ``r_u`` column.

    Only the ``r_u`` column ``c = [Gz S; Gy S; S]`` is measured.  Because ``r_z`` and
    ``r_y`` enter the loop only through the controller (``u = K1 r_z + K2 r_y + ...``),
    the other columns follow exactly as ``c K1`` and ``c K2`` from the known controller
    FRF.  This is eq. (3.13) without the ``-Tr`` term (that is, the outputs are ``z``,
    not ``e_z = z - Tr r_z``); subtract ``Tr`` from the ``(z, r_z)`` entry if needed.

    Parameters
    ----------
    cl : ClosedLoopFRF
        Closed-loop FRF with ``excitation="r_u"``.
    K : FrequencyResponse
        Controller ``[K1 K2]``, shape (1, 2), inputs ordered ``[r_z, e_y]``, on the
        same grid and time base.  A standard feedback controller is ``K1 = K2``.

    Returns
    -------
    FrequencyResponse
        Shape (3, 3), outputs ``("z", "y", "u")``, inputs ``("r_z", "r_y", "r_u")``.
        Covariance propagated exactly (``K`` is known): ``Cov(vec T) = Cov(c) kron k k^H``
        with ``k = [K1, K2, 1]``; rank 3 per frequency, since all columns share ``c``.
    """
    if cl.excitation != "r_u":
        raise DataError(f"nine_block_frf needs a closed-loop FRF excited on r_u, got {cl.excitation!r}")
    if K.shape != (1, 2):
        raise DataError(f"K must be [K1 K2] of shape (1, 2) (inputs [r_z, e_y]), got shape {K.shape}")
    cl.closed_loop.at_grid_of(K)
    c = np.asarray(cl.closed_loop.data[:, :, 0])  # (F, 3)
    k = np.concatenate([np.asarray(K.data[:, 0, :]), np.ones((c.shape[0], 1))], axis=1)  # (F, 3)
    data = c[:, :, None] * k[:, None, :]
    cov = None
    if cl.closed_loop.covariance is not None:
        kk = k[:, :, None] * np.conj(k[:, None, :])
        cc = np.asarray(cl.closed_loop.covariance)
        cov = np.einsum("fil,fjm->fijlm", cc, kk).reshape(c.shape[0], 9, 9)
    return FrequencyResponse(cl.omega_rad_s, data, OUTPUTS, REFERENCES, cl.closed_loop.timebase, cov)
