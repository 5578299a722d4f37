"""Realization-averaged FRFs and excitation shaped away from nonlinear distortion.

Two steps that keep a weak nonlinearity out of the identification FRF (issue 12; not in the
thesis, whose Sec. 2.2.3 uses one random-phase realization):

1. **Detection** (Pintelon and Schoukens, "System Identification: A Frequency Domain
   Approach", 2nd ed. 2012, Sec. 3.4-3.5, the robust BLA as in FdiTools): ``M`` random-phase
   realizations give, per line, the variance of the BLA due to noise and due to noise plus
   the stochastic nonlinear distortions (:mod:`inferctl.experiment.bla`).  Their ratio
   :func:`distortion_ratio` is ~1 on lines where the plant behaves linearly and large where
   the distortion dominates (on the twin: the bracket at lightly damped resonances).
2. **Shaping** (:func:`shape_multisine`): the amplitude of every line whose ratio exceeds
   ``ratio_max`` is lowered by ``sqrt(ratio_max / ratio)`` (floored at ``min_scale``).  A
   hardening nonlinearity excited near a lightly damped resonance distorts in proportion to
   at least the square of the local motion, so lowering the lines that drive the resonance
   brings the structure back to its linear range there; the price is a lower SNR on those
   lines, which the FRF covariance states.  The shaped signal is then used for ``M`` new
   realizations whose average (:func:`closed_loop_bla`) is the identification FRF, with a
   covariance that includes what is left of the distortion.

Frequencies in rad/s inside, Hz at the arguments named ``*_hz``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from inferctl.errors import DataError
from inferctl.experiment.bla import (
    BestLinearApproximation,
    bla_from_experiments,
    check_realizations,
    random_phase_realizations,
)
from inferctl.experiment.datasets import ExperimentResult, Progress, run_experiment
from inferctl.experiment.frf import ClosedLoopFRF, plant_from_closed_loop
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.protocol import Plant
from inferctl.lti.frd import FrequencyResponse

__all__ = [
    "DISTORTION_TEST_LEVEL",
    "AmplitudeShaping",
    "Realizations",
    "ShapedMultisine",
    "closed_loop_bla",
    "distortion_ratio",
    "distortion_significant",
    "realization_multisines",
    "run_realizations",
    "shape_multisine",
]


@dataclass(frozen=True)
class AmplitudeShaping:
    """When and how far to lower the excitation of distorted lines.

    Attributes
    ----------
    ratio_max : float
        Largest accepted ``(noise + distortion) / noise`` variance ratio of a line
        (:func:`distortion_ratio`); ``0`` switches the shaping off.
    min_scale : float
        Smallest amplitude factor of a line, in ``(0, 1]``.
    """

    ratio_max: float = 4.0
    min_scale: float = 0.05

    def __post_init__(self) -> None:
        if not (np.isfinite(self.ratio_max) and (self.ratio_max == 0 or self.ratio_max > 1)):
            raise DataError(f"ratio_max must be 0 (off) or > 1, got {self.ratio_max!r}")
        if not (0 < self.min_scale <= 1):
            raise DataError(f"min_scale must be in (0, 1], got {self.min_scale!r}")


@dataclass(frozen=True, eq=False)
class ShapedMultisine:
    """A multisine with some lines lowered, and why.

    Attributes
    ----------
    multisine : Multisine
        The shaped signal (same lines and phases as the base, lower amplitudes where shaped).
    scale : ndarray, shape (n_freq,)
        Amplitude factor per line (1 where not shaped).
    ratio : ndarray, shape (n_freq,)
        The detection ratio per line that decided it.
    """

    multisine: Multisine
    scale: NDArray[np.float64]
    ratio: NDArray[np.float64]

    @property
    def n_shaped(self) -> int:
        """Number of lines whose amplitude was lowered."""
        return int(np.count_nonzero(self.scale < 1.0))


def distortion_ratio(bla: BestLinearApproximation, n_periods: int | None = None, *,
                     significance: float = 0.999) -> NDArray[np.float64]:
    """Per line, the ``(noise + distortion) / noise`` variance ratio of an FRF to be measured.

    From the detection BLA (``M`` realizations of ``P`` periods), the ratio
    ``r = var_total / var_noise`` estimates ``1 + P sd2 / sn2`` (``sd2``: distortion variance
    of one realization, ``sn2``: noise variance of one period).  An FRF averaged over
    ``n_periods`` periods per realization has the ratio ``1 + n_periods (r - 1) / P``.  Lines
    where ``r`` is not significantly above 1 (below the ``significance`` quantile of its
    F(2(M-1), 2 d) distribution for a linear plant, ``d = bla.noise_dof`` complex samples behind
    the noise variance, ``M (P - 1)`` if not recorded) get 1: the noise of the estimate is not
    read as distortion.  The largest value over the outputs ``z, y`` is returned.

    Parameters
    ----------
    bla : BestLinearApproximation
        The detection BLA (at least two realizations).
    n_periods : int, optional
        Steady-state periods per realization of the FRF the ratio is predicted for
        (default: the detection's own).
    significance : float
        Quantile of the no-distortion test, in ``(0, 1)``.

    Returns
    -------
    ndarray, shape (n_freq,)
        The predicted ratio (>= 1); ``inf`` where only the noise variance is zero.

    Raises
    ------
    DataError
        For ``n_periods < 1`` or a significance outside ``(0, 1)``.
    """
    if not 0 < significance < 1:
        raise DataError(f"significance must be in (0, 1), got {significance!r}")
    P = int(bla.n_periods)
    n = P if n_periods is None else int(n_periods)
    if n < 1:
        raise DataError(f"n_periods must be >= 1, got {n_periods!r}")
    M = int(bla.n_realizations)
    vt, vn = bla.var_total, bla.var_noise
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(vn > 0, vt / np.where(vn > 0, vn, 1.0), np.where(vt > 0, np.inf, 1.0))
    d = int(bla.noise_dof) if bla.noise_dof > 0 else M * (P - 1)
    quantile = float(stats.f.ppf(significance, 2 * (M - 1), max(2 * d, 1)))
    excess = np.where(r > quantile, r - 1.0, 0.0)
    return np.asarray(np.max(1.0 + excess * (n / P), axis=1), dtype=float)


def shape_multisine(base: Multisine, ratio: NDArray[np.float64],
                    shaping: AmplitudeShaping) -> ShapedMultisine:
    """Lower the lines of ``base`` whose detection ratio exceeds ``shaping.ratio_max``.

    Parameters
    ----------
    base : Multisine
        The excitation the detection was run with (its lines are the ratio's grid).
    ratio : ndarray, shape (n_freq,)
        :func:`distortion_ratio` on the lines of ``base``.
    shaping : AmplitudeShaping
        Threshold and floor.

    Returns
    -------
    ShapedMultisine
        Amplitude ``a_k * max(min_scale, min(1, sqrt(ratio_max / ratio_k)))``.

    Raises
    ------
    DataError
        For a ratio that is not one finite-or-inf value >= 0 per line.
    """
    r = np.asarray(ratio, dtype=float)
    if r.shape != (base.harmonics.size,) or np.any(np.isnan(r)) or np.any(r < 0):
        raise DataError(f"ratio must hold one value >= 0 per line ({base.harmonics.size}), got "
                        f"shape {r.shape}")
    if shaping.ratio_max == 0:
        scale = np.ones_like(r)
    else:
        with np.errstate(divide="ignore"):
            scale = np.clip(np.sqrt(shaping.ratio_max / r), shaping.min_scale, 1.0)
    ms = Multisine(base.ts_s, base.period_samples, base.harmonics, base.amplitudes * scale,
                   base.phases)
    return ShapedMultisine(ms, scale, r)


#: Level of the per-line test "the realization scatter exceeds the noise" (:func:`closed_loop_bla`).
DISTORTION_TEST_LEVEL = 0.95


def distortion_significant(cov_scatter: NDArray[np.complex128], cov_noise: NDArray[np.complex128],
                           n_realizations: int) -> NDArray[np.bool_]:
    """Flag the lines where the scatter over the realizations is significantly above the noise.

    ``t = tr(C_n^-1 C_s) / n`` with ``n`` outputs; for noise alone (``C_n`` exact) ``2 n (M - 1)
    t`` is ``chi2(2 n (M - 1))`` (``M - 1`` complex Gaussian ``n``-vectors, whitened).  A line is
    significant above the ``DISTORTION_TEST_LEVEL`` quantile.  ``C_n`` is regularized by
    ``1e-12 tr(C_n) / n`` (noise-free simulations: any scatter is significant).

    Parameters
    ----------
    cov_scatter, cov_noise : ndarray, shape (F, n, n)
        Sample covariance of the average over the realizations, and its noise covariance.
    n_realizations : int
        ``M >= 2``.

    Returns
    -------
    ndarray of bool, shape (F,)
        ``True`` where the distortion is significant.
    """
    n = cov_noise.shape[1]
    dof = 2 * n * (int(n_realizations) - 1)
    tr = np.real(np.trace(cov_noise, axis1=1, axis2=2))
    reg = (1e-12 * tr / n + 1e-300)[:, None, None] * np.eye(n)
    t = np.real(np.trace(np.linalg.solve(cov_noise + reg, cov_scatter), axis1=1, axis2=2)) / n
    return np.asarray(t > stats.chi2.ppf(DISTORTION_TEST_LEVEL, dof) / dof)


def closed_loop_bla(results: Sequence[ExperimentResult]) -> ClosedLoopFRF:
    """Average the closed-loop FRFs of ``M >= 2`` realizations: the FRF of the robust BLA.

    The closed loop ``r_u -> [z, y, u]`` is averaged over the realizations.  Its covariance
    starts from the noise covariance of the average ``C_n`` (the realizations' noise
    covariances, averaged, over ``M``; full rank, many degrees of freedom).  The sample
    covariance over the realizations ``C_s`` (divided by ``M``: noise *and* stochastic
    distortion, Pintelon and Schoukens 2012, Sec. 3.4) has only ``M - 1`` degrees of freedom
    and rank ``<= M - 1``.  Adding the positive semidefinite part of ``C_s - C_n`` at every
    line, as before, biased the covariance upwards where there is no distortion (the positive
    part of a zero-mean fluctuation; median ``|error| / std`` 0.60-0.69 on z instead of 0.83,
    docs/noise.md).  So the excess is added only on the lines where the distortion is
    significant: ``t = tr(C_n^-1 C_s) / n`` (``n = 3`` outputs) is ``chi2(2 n (M - 1)) /
    (2 n (M - 1))`` distributed for noise alone; above its ``DISTORTION_TEST_LEVEL`` quantile
    the covariance is ``C_n + psd(C_s - C_n)``, elsewhere ``C_n``.  Either way it is at least
    the noise covariance.  The plant ``u -> [z, y]`` is the ratio of the averaged rows with
    the delta-method covariance of :func:`~inferctl.experiment.frf.closed_loop_frf`.

    Parameters
    ----------
    results : sequence of ExperimentResult
        The realizations (same lines, excitation ``r_u``).

    Returns
    -------
    ClosedLoopFRF
        ``n_periods_used`` is the total over the realizations; ``spectra`` and ``snr`` are
        those of the first realization.

    Raises
    ------
    DataError
        For fewer than two realizations or differing grids.
    """
    check_realizations(results)
    first = results[0].frf
    om = first.omega_rad_s
    T = np.stack([r.frf.closed_loop.data[:, :, 0] for r in results])  # (M, F, 3)
    M = T.shape[0]
    t_mean = T.mean(axis=0)
    dev = T - t_mean
    cov_scatter = np.einsum("mfi,mfj->fij", dev, dev.conj()) / (M * (M - 1))
    # noise part from the periods of each realization (full rank); the scatter over the
    # realizations has rank <= M - 1, so only its excess over the noise part is added
    covs = [r.frf.closed_loop.covariance for r in results]
    if any(c is None for c in covs):
        raise DataError("every realization needs the closed-loop covariance of its periods")
    cov_noise = np.mean(np.stack([c for c in covs if c is not None]), axis=0) / M
    lam, vec = np.linalg.eigh(cov_scatter - cov_noise)
    excess = (vec * np.maximum(lam, 0.0)[:, None, :]) @ np.conj(np.swapaxes(vec, 1, 2))
    significant = distortion_significant(cov_scatter, cov_noise, M)
    cov_t = cov_noise + np.where(significant[:, None, None], excess, 0.0)
    cl0 = first.closed_loop
    cl = FrequencyResponse(om, t_mean[:, :, None], cl0.outputs, cl0.inputs, cl0.timebase, cov_t)
    plant = plant_from_closed_loop(cl)
    n_used = int(sum(r.frf.n_periods_used for r in results))
    return replace(first, closed_loop=cl, plant=plant, n_periods_used=n_used)


@dataclass(frozen=True, eq=False)
class Realizations:
    """A closed-loop experiment of one or more random-phase realizations of one multisine.

    Attributes
    ----------
    frf : ClosedLoopFRF
        One realization: its FRFs (Sec. 2.2.3); several: their average
        (:func:`closed_loop_bla`).
    bla : BestLinearApproximation or None
        The BLA with its noise and total variances (``None`` for one realization).
    results : tuple of ExperimentResult
        The realizations (records, per-realization FRFs, multisines).
    """

    frf: ClosedLoopFRF
    bla: BestLinearApproximation | None
    results: tuple[ExperimentResult, ...]


def realization_multisines(base: Multisine, n_realizations: int, phase_seed: int) -> list[Multisine]:
    """Return the excitations of :func:`run_realizations`: ``base``, then new-phase copies.

    Parameters
    ----------
    base : Multisine
        Realization 0.
    n_realizations : int
        ``M >= 1``.
    phase_seed : int
        Seed of the phases of realizations ``1 .. M-1``.

    Returns
    -------
    list of Multisine
        ``M`` signals with the lines and amplitudes of ``base``.
    """
    M = int(n_realizations)
    seeds = np.random.SeedSequence(int(phase_seed)).generate_state(max(M - 1, 1))
    return [base, *random_phase_realizations(base, [int(s) for s in seeds[: M - 1]])]


def run_realizations(plant: Plant, controller: object, base: Multisine, *, n_realizations: int,
                     n_periods: int, n_transient: int, phase_seed: int, noise_seed: int,
                     progress: Progress | None = None) -> Realizations:
    """Run ``n_realizations`` closed-loop experiments on ``r_u``: ``base`` and new-phase copies.

    Realization 0 is ``base`` itself (one realization is exactly
    :func:`~inferctl.experiment.datasets.run_experiment`); realization ``m >= 1`` has the
    lines and amplitudes of ``base`` and independent uniform phases
    (:func:`~inferctl.experiment.bla.random_phase_realizations`, seeds drawn from
    ``phase_seed``), and the noise seed ``noise_seed + m``.

    Parameters
    ----------
    plant : Plant
        The twin, a hardware driver or a recorded plant.
    controller : object
        The controller in the loop (``K_exp``).
    base : Multisine
        The excitation of realization 0.
    n_realizations : int
        ``M >= 1``.
    n_periods, n_transient : int
        Periods applied and dropped per realization.
    phase_seed, noise_seed : int
        Seeds of the phases and of the plant's noise.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    Realizations
        The FRF (averaged for ``M >= 2``), the BLA and the realizations.

    Raises
    ------
    DataError
        For ``n_realizations < 1`` (and the errors of ``run_experiment``).
    """
    if isinstance(n_realizations, bool) or not isinstance(n_realizations, int | np.integer) \
            or n_realizations < 1:
        raise DataError(f"n_realizations must be an integer >= 1, got {n_realizations!r}")
    M = int(n_realizations)
    multisines = realization_multisines(base, M, phase_seed)
    results = []
    for m, ms in enumerate(multisines):
        sub = None if progress is None else (
            lambda msg, frac, m=m: progress(f"realization {m + 1}/{M}: {msg}", (m + frac) / M))
        results.append(run_experiment(plant, controller, ms, n_periods=n_periods,
                                      n_transient=n_transient, seed=noise_seed + m,
                                      periodicity="warn" if M == 1 else "ignore", progress=sub))
    if M == 1:
        return Realizations(results[0].frf, None, (results[0],))
    return Realizations(closed_loop_bla(results), bla_from_experiments(results), tuple(results))
