"""Best linear approximation with noise and nonlinear-distortion variances (robust method).

Pintelon and Schoukens ("System Identification: A Frequency Domain Approach", 2nd ed. 2012,
Ch. 3-4; the method of FdiTools' robust BLA): run ``M`` independent random-phase multisines
with the same amplitude spectrum, each for ``P`` steady-state periods.  Per realization ``m``
the period average gives ``G_m(k)`` and, from the noise of its record (non-excited bins), its noise variance
``s2_n,m(k)`` (the thesis's FRF of Sec. 2.2.3 is one such realization).  Then

* the BLA is the mean ``G_bla = mean_m G_m``;
* ``var_total = sum_m |G_m - G_bla|^2 / (M (M - 1))`` is the variance of ``G_bla`` from noise
  *and* the stochastic nonlinear distortions (they change with the phase realization);
* ``var_noise = mean_m s2_n,m / M`` is the part due to noise alone (``s2_n,m`` from the
  non-excited bins of the long DFT, :func:`~inferctl.experiment.frf.spectra`, so that leakage of
  the noise into the 1-period DFTs does not inflate it; docs/noise.md);
* their difference is the distortion part; ``M (var_total - var_noise)`` is the distortion
  variance of a single-realization FRF, the band a single experiment's FRF lies in.

The odd random-harmonic multisine (:func:`odd_random_multisine`) excites odd harmonics only and
leaves one odd line out of every group: the even and the left-out odd lines detect even and odd
nonlinearities.  Frequencies in rad/s inside, Hz at the arguments named ``*_hz``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.experiment.datasets import ExperimentResult, run_experiment
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import Plant
from inferctl.lti.frd import FrequencyResponse

__all__ = ["BestLinearApproximation", "bla_from_experiments", "bla_moments", "check_realizations",
           "odd_random_multisine", "random_phase_realizations", "run_bla_experiments"]


@dataclass(frozen=True, eq=False)
class BestLinearApproximation:
    """The BLA of the plant ``u -> [z, y]`` with its two variances.

    Attributes
    ----------
    plant : FrequencyResponse
        ``G_bla``, outputs ``(z, y)``, shape ``(n_freq, 2, 1)``.
    var_noise : ndarray, shape (n_freq, 2)
        Variance of ``G_bla`` due to noise (outputs ``z, y``).
    var_total : ndarray, shape (n_freq, 2)
        Variance of ``G_bla`` due to noise and nonlinear distortions.
    n_realizations, n_periods : int
        ``M`` and the steady-state periods ``P`` per realization.
    realizations : ndarray, shape (M, n_freq, 2)
        The per-realization FRFs ``G_m``.
    noise_dof : int
        Complex samples behind ``var_noise`` per line, summed over the realizations
        (:attr:`~inferctl.experiment.frf.PeriodSpectra.noise_dof`; 0: not recorded, then
        ``M (P - 1)`` is assumed).
    """

    plant: FrequencyResponse
    var_noise: NDArray[np.float64]
    var_total: NDArray[np.float64]
    n_realizations: int
    n_periods: int
    realizations: NDArray[np.complex128]
    noise_dof: int = 0

    @property
    def var_distortion(self) -> NDArray[np.float64]:
        """Distortion part of the variance of ``G_bla`` (``var_total - var_noise``, clipped at 0)."""
        return np.maximum(self.var_total - self.var_noise, 0.0)

    @property
    def std_single(self) -> NDArray[np.float64]:
        """Std of a single-realization FRF: noise of one realization plus its distortions."""
        return np.sqrt(self.n_realizations * self.var_total)


def random_phase_realizations(base: Multisine, seeds: Sequence[int]) -> list[Multisine]:
    """Independent random-phase multisines with the lines and amplitudes of ``base``.

    Parameters
    ----------
    base : Multisine
        The lines and amplitudes.
    seeds : sequence of int
        One seed per realization.

    Returns
    -------
    list of Multisine
        Phases uniform in ``[0, 2 pi)``, independent per seed.
    """
    return [Multisine(base.ts_s, base.period_samples, base.harmonics, base.amplitudes,
                      np.random.default_rng(int(s)).uniform(0, 2 * np.pi, base.harmonics.size))
            for s in seeds]


def odd_random_multisine(*, ts_s: float, period_s: float, f_min_hz: float, f_max_hz: float,
                         rms: float, seed: int, group: int = 3) -> Multisine:
    """Odd random-harmonic multisine: odd lines only, one of each ``group`` odd lines left out.

    Parameters
    ----------
    ts_s, period_s : float
        Sampling time and period (s).
    f_min_hz, f_max_hz : float
        Band (Hz).
    rms : float
        RMS of the signal.
    seed : int
        Seed of the left-out lines and the phases.
    group : int
        Odd lines per group (one of them is a detection line).

    Returns
    -------
    Multisine
        The signal (flat amplitudes, random phases).

    Raises
    ------
    DataError
        For a period that is not a whole number of samples, or an empty band.
    """
    n = round(period_s / ts_s)
    if abs(n * ts_s - period_s) > 1e-9 * period_s or group < 2:
        raise DataError("period_s must be a whole number of samples and group >= 2")
    h = np.arange(1, (n + 1) // 2)
    h = h[(h % 2 == 1) & (h / period_s >= f_min_hz) & (h / period_s <= f_max_hz)]
    if h.size < group:
        raise DataError(f"no odd lines in {f_min_hz}..{f_max_hz} Hz at period {period_s} s")
    rng = np.random.default_rng(int(seed))
    keep = np.ones(h.size, bool)
    for g0 in range(0, h.size - group + 1, group):
        keep[g0 + rng.integers(group)] = False
    h = h[keep]
    amp = np.full(h.size, np.sqrt(2.0 / h.size) * rms)  # rms of sum of cosines = A sqrt(F/2)
    return Multisine(ts_s, n, h, amp, rng.uniform(0, 2 * np.pi, h.size))


def run_bla_experiments(plant: Plant, controller: object, multisines: Sequence[Multisine], *,
                        n_periods: int, n_transient: int, seed: int) -> list[ExperimentResult]:
    """Run one closed-loop experiment per realization (noise seeds ``seed + m``).

    Parameters
    ----------
    plant : Plant
        The plant.
    controller : object
        The controller in the loop (``K_exp``).
    multisines : sequence of Multisine
        The realizations.
    n_periods, n_transient : int
        Periods applied and dropped per realization.
    seed : int
        Base noise seed.

    Returns
    -------
    list of ExperimentResult
        One per realization.
    """
    return [run_experiment(plant, controller, ms, n_periods=n_periods, n_transient=n_transient,
                           seed=seed + m, periodicity="ignore")
            for m, ms in enumerate(multisines)]


def check_realizations(results: Sequence[ExperimentResult]) -> None:
    """Check that there are at least two realizations and that they share one grid.

    Parameters
    ----------
    results : sequence of ExperimentResult
        The realizations.

    Raises
    ------
    DataError
        For fewer than two realizations or differing grids.
    """
    if len(results) < 2:
        raise DataError(f"the BLA needs at least 2 realizations, got {len(results)}")
    om = results[0].frf.plant.omega_rad_s
    for r in results[1:]:
        if r.frf.plant.omega_rad_s.shape != om.shape or not np.allclose(r.frf.plant.omega_rad_s, om):
            raise DataError("BLA realizations must share the frequency grid (same lines)")


def bla_moments(G: NDArray[np.complex128], s2n: NDArray[np.float64]
                ) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.float64]]:
    """Return the BLA and its two variances from ``M`` realizations (the module docstring's formulas).

    Parameters
    ----------
    G : ndarray, shape (M, ...)
        Per-realization FRFs (any trailing shape: outputs, or outputs by inputs).
    s2n : ndarray, same shape as ``G``
        Per-realization noise variances of ``G``.

    Returns
    -------
    tuple of ndarray
        ``G_bla = mean_m G_m``, ``var_total = sum_m |G_m - G_bla|^2 / (M (M - 1))`` and
        ``var_noise = mean_m s2n_m / M``.
    """
    M = G.shape[0]
    g_bla = G.mean(axis=0)
    var_total = np.sum(np.abs(G - g_bla) ** 2, axis=0) / (M * (M - 1))
    var_noise = s2n.mean(axis=0) / M
    return g_bla, var_total, var_noise


def bla_from_experiments(results: Sequence[ExperimentResult]) -> BestLinearApproximation:
    """Estimate the robust BLA from ``M >= 2`` realizations on one grid (see the module docstring).

    Parameters
    ----------
    results : sequence of ExperimentResult
        The realizations (same lines and periods).

    Returns
    -------
    BestLinearApproximation
        ``G_bla`` and the noise and total variances.

    Raises
    ------
    DataError
        For fewer than two realizations or differing grids.
    """
    check_realizations(results)
    om = results[0].frf.plant.omega_rad_s
    G = np.stack([r.frf.plant.data[:, :, 0] for r in results])          # (M, F, 2)
    s2n = np.stack([r.frf.plant.std()[:, :, 0] ** 2 for r in results])  # (M, F, 2)
    M = G.shape[0]
    g_bla, var_total, var_noise = bla_moments(G, s2n)
    frd = FrequencyResponse(om, g_bla[:, :, None], outputs=("z", "y"), inputs=("u",))
    dof = sum(int(r.frf.spectra.noise_dof) for r in results)
    return BestLinearApproximation(frd, var_noise, var_total, M,
                                   int(results[0].frf.n_periods_used), G, dof)
