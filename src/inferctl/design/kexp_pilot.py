"""``K_exp`` tuned on a pilot experiment: a first FRF at a safe gain, then loop shaping on it (Sec. 4.5.2).

The thesis tuned ``K_exp`` (eq. 4.19) by loop shaping on the measured FRF.  A first FRF needs a
stabilizing controller: :func:`tune_on_pilot` runs the pilot (an entry of the experiment
schedule, :mod:`inferctl.experiment.schedule`) on any plant at the gain tuned on the engineer's
model, lowered until that model with an assumed extra delay keeps a gain margin
(:func:`~inferctl.design.kexp_safe.pilot_gain_factor`), reruns an unbounded or non-periodic
pilot at half the gain, and tunes on the pilot FRF while the refined margins meet the minima
(:func:`~inferctl.design.kexp_safe.tune_on_frf`).  Frequencies in Hz.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.kexp_safe import (
    KexpLimits,
    KexpTuning,
    PilotCheck,
    check_pilot,
    estimate_delay_samples,
    pilot_gain_factor,
    tune_on_frf,
)
from inferctl.design.margins import Margins
from inferctl.design.weights import LeadLagIntegrator
from inferctl.errors import DataError
from inferctl.experiment.protocol import Plant
from inferctl.experiment.schedule import PlannedExperiment, run_planned
from inferctl.lti.frd import FrequencyResponse

__all__ = ["PilotAttempt", "PilotTuning", "tune_on_pilot"]


@dataclass(frozen=True)
class PilotAttempt:
    """One pilot run of the ``K_exp`` tuning (:func:`kexp_stage`).

    Attributes
    ----------
    gain_factor : float
        Gain relative to the one tuned on the engineer's model.
    check : PilotCheck or None
        Boundedness and periodicity (``None`` when the FRF estimate itself failed).
    """

    gain_factor: float
    check: PilotCheck | None


@dataclass(frozen=True, eq=False)
class PilotTuning:
    """The pilot experiment and the tuning of ``K_exp`` on its FRF (Sec. 4.5.2).

    Attributes
    ----------
    plant : FrequencyResponse
        Plant FRF of the pilot experiment.
    periods : int
        Periods of the pilot experiment.
    attempts : tuple of PilotAttempt
        The pilot runs (the last one was used).
    model_margins : Margins
        Margins of the engineer's model with the assumed extra delay at the first pilot gain.
    delay_samples : float
        Delay of the pilot FRF beyond the engineer's model (samples).
    tuning : KexpTuning
        Refined margins on the pilot FRF and what was adapted.
    """

    plant: FrequencyResponse
    periods: int
    attempts: tuple[PilotAttempt, ...]
    model_margins: Margins
    delay_samples: float
    tuning: KexpTuning


def _scaled(k: ExperimentalController, factor: float) -> control.StateSpace:
    if factor == 1.0:
        return k.K_discrete
    p = k.params
    return LeadLagIntegrator(k.k * factor, p.fz_hz, p.fp_hz, p.fi_hz, p.fr_hz).ss(k.ts_s)


def tune_on_pilot(plant: Plant, pilot: PlannedExperiment, gy_model: control.StateSpace, *,
                  params: LeadLagIntegrator, crossover_hz: float, limits: KexpLimits,
                  progress: Any = None) -> tuple[ExperimentalController, ExperimentalController,
                                                 PilotTuning]:
    """Tune ``K_exp`` safely: pilot at a gain safe on the delayed model, then on the pilot FRF.

    Parameters
    ----------
    plant : Plant
        The plant of the pilot run (the twin, a recorded pilot, hardware).
    pilot : PlannedExperiment
        The pilot experiment of the schedule (multisine, periods, noise seed).
    gy_model : control.StateSpace
        The engineer's model of ``Gy`` (first tuning).
    params : LeadLagIntegrator
        Corner frequencies of ``K_exp`` (Hz; the gain is set here).
    crossover_hz : float
        Target crossover (Hz).
    limits : KexpLimits
        Margin minima and pilot options.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    tuple
        ``(K_exp, K_exp tuned on the model, PilotTuning)``.

    Raises
    ------
    DataError
        When every pilot attempt is unbounded or not periodic, or when no ``K_exp`` meets the
        margin minima (the message names the measured delay and the margins).
    """
    fc = crossover_hz
    k_model = design_kexp(gy_model, params=params, crossover_hz=fc, ts_s=plant.ts_s)
    factor, m_model = pilot_gain_factor(gy_model, k_model, limits)
    ms = pilot.excitation()
    attempts: list[PilotAttempt] = []
    res = None
    for _ in range(limits.max_pilot_attempts):  # bounded
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = run_planned(plant, _scaled(k_model, factor), pilot, periodicity="ignore",
                                  progress=progress)
            # check_pilot replaces the FRF's own transient test here
            chk: PilotCheck | None = check_pilot(res.record.u, res.record.y, ms.period_samples,
                                                 limits)
        except (DataError, FloatingPointError, np.linalg.LinAlgError, ValueError):
            chk = None
        attempts.append(PilotAttempt(factor, chk))
        if chk is not None and chk.ok:
            break
        factor /= 2.0
    last = attempts[-1].check
    if res is None or last is None or not last.ok:
        desc = ", ".join(
            f"x{a.gain_factor:.3g}: " + ("FRF failed" if a.check is None else
                                         f"max|u| {a.check.max_abs_u:.3g}, periodicity "
                                         f"{a.check.periodicity_ratio:.3g}") for a in attempts)
        raise DataError(
            f"the K_exp pilot is not bounded and periodic at any of {len(attempts)} gains "
            f"(factors of the gain tuned on the engineer's model: {desc}); the plant has more "
            f"delay or less damping than kexp.pilot_assumed_delay_samples = "
            f"{limits.pilot_assumed_delay_samples} covers: raise it or lower kexp.crossover_hz")
    gy = res.frf.plant["y", "u"]
    delay = estimate_delay_samples(gy, gy_model, plant.ts_s)
    tuning = tune_on_frf(gy, params=params, crossover_hz=fc, ts_s=plant.ts_s, limits=limits,
                         delay_samples=delay)
    return tuning.kexp, k_model, PilotTuning(res.frf.plant, pilot.n_periods, tuple(attempts),
                                             m_model, delay, tuning)
