"""The ``K_exp`` steps of the pipeline: limits from ``[kexp]``, safe pilot, tuning (Sec. 4.5.2).

The library calls live in :mod:`inferctl.design.kexp_safe`; this module wires them to the
configuration and the twin.  Frequencies in the configuration are in Hz.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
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
from inferctl.experiment.datasets import run_experiment
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.stages import EngineerModel, multisine_spec, seed_for
from inferctl.plant.twin import DigitalTwin

__all__: list[str] = []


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
class KexpStage:
    """Experimental controller tuned on a pilot experiment (Sec. 4.5.2, eq. 4.19).

    Attributes
    ----------
    kexp : ExperimentalController
        ``K_exp`` with its gain set for the first crossover at ``crossover_hz`` on the pilot FRF
        (lower, or with moved corners, when the margins on the pilot FRF demand it).
    kexp_model : ExperimentalController
        The same controller tuned on the engineer's model.
    pilot_plant : FrequencyResponse
        Plant FRF of the pilot experiment.
    pilot_periods : int
        Periods of the pilot experiment.
    limits : KexpLimits
        The margin minima and pilot options.
    attempts : tuple of PilotAttempt
        The pilot runs (the last one was used).
    pilot_model_margins : Margins or None
        Margins of the engineer's model with the assumed extra delay at the first pilot gain.
    delay_samples : float
        Delay of the pilot FRF beyond the engineer's model (samples).
    tuning : KexpTuning or None
        Refined margins on the pilot FRF and what was adapted.
    """

    kexp: ExperimentalController
    kexp_model: ExperimentalController
    pilot_plant: FrequencyResponse
    pilot_periods: int
    limits: KexpLimits = field(default_factory=KexpLimits)
    attempts: tuple[PilotAttempt, ...] = ()
    pilot_model_margins: Margins | None = None
    delay_samples: float = float("nan")
    tuning: KexpTuning | None = None


def kexp_params(cfg: RunConfig) -> LeadLagIntegrator:
    """Corner frequencies of ``K_exp`` from the ``[kexp]`` section (gain set later).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[kexp]``.

    Returns
    -------
    LeadLagIntegrator
        Unit-gain ``K_exp``.
    """
    k = cfg.section("kexp")
    return LeadLagIntegrator(gain=1.0, fz_hz=k["fz_hz"], fp_hz=k["fp_hz"], fi_hz=k["fi_hz"],
                             fr_hz=k["fr_hz"])


def kexp_limits(cfg: RunConfig) -> KexpLimits:
    """Margin minima and pilot options of ``K_exp`` from ``[kexp]`` (defaults: :class:`KexpLimits`).

    Parameters
    ----------
    cfg : RunConfig
        Reads the ``[kexp]`` keys named like the fields of :class:`KexpLimits`.

    Returns
    -------
    KexpLimits
        The limits.

    Raises
    ------
    DataError
        For a negative or non-finite limit.
    """
    k = cfg.section("kexp")
    vals = {f.name: k[f.name] for f in dataclasses.fields(KexpLimits) if f.name in k}
    for name, v in vals.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
            raise DataError(f"kexp.{name} must be a finite number >= 0, got {v!r}")
    if "max_pilot_attempts" in vals:
        vals["max_pilot_attempts"] = max(1, int(vals["max_pilot_attempts"]))
    return KexpLimits(**vals)


def _scaled(k: ExperimentalController, factor: float) -> control.StateSpace:
    if factor == 1.0:
        return k.K_discrete
    p = k.params
    return LeadLagIntegrator(k.k * factor, p.fz_hz, p.fp_hz, p.fi_hz, p.fr_hz).ss(k.ts_s)


def kexp_stage(cfg: RunConfig, twin: DigitalTwin, fem: EngineerModel, *, pilot_periods: int = 24,
               progress: Any = None) -> KexpStage:
    """Tune ``K_exp`` safely: pilot at a gain safe on the delayed model, then on the pilot FRF.

    The thesis tuned ``K_exp`` by loop shaping on the measured FRF (Sec. 4.5.2).  A first
    FRF needs a stabilizing controller: the pilot runs at the gain tuned on the engineer's
    model, lowered until that model with ``pilot_assumed_delay_samples`` of extra delay keeps
    ``pilot_min_gain_margin_db`` (:func:`~inferctl.design.kexp_safe.pilot_gain_factor`).  A
    pilot that is unbounded or not periodic is rerun at half the gain.  On its FRF the gain is
    set for the crossover at ``crossover_hz`` (11 Hz) only while the refined margins meet the
    ``[kexp]`` minima (:func:`~inferctl.design.kexp_safe.tune_on_frf`).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[kexp]``, ``[experiment]`` and the seed.
    twin : DigitalTwin
        The plant of the pilot run.
    fem : EngineerModel
        The engineer's model (first tuning).
    pilot_periods : int
        Periods of the pilot experiment.
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    KexpStage
        The tuned controller, the one tuned on the model, the pilot FRF and the safety record.

    Raises
    ------
    DataError
        When every pilot attempt is unbounded or not periodic, or when no ``K_exp`` meets the
        margin minima (the message names the measured delay and the margins).
    """
    params = kexp_params(cfg)
    limits = kexp_limits(cfg)
    fc = cfg.section("kexp")["crossover_hz"]
    gy_model = fem.sys[1, 0]
    k_model = design_kexp(gy_model, params=params, crossover_hz=fc, ts_s=twin.ts_s)
    factor, m_model = pilot_gain_factor(gy_model, k_model, limits)
    spec = multisine_spec(cfg, twin.ts_s)
    ms = spec.design(seed_for(cfg, "pilot_phases"))
    ntr = int(cfg.section("experiment")["n_transient_periods"])
    attempts: list[PilotAttempt] = []
    res = None
    for _ in range(limits.max_pilot_attempts):  # bounded
        try:
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = run_experiment(twin, _scaled(k_model, factor), ms, n_periods=pilot_periods,
                                     n_transient=ntr, seed=seed_for(cfg, "pilot_noise"),
                                     periodicity="ignore", progress=progress)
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
    delay = estimate_delay_samples(gy, gy_model, twin.ts_s)
    tuning = tune_on_frf(gy, params=params, crossover_hz=fc, ts_s=twin.ts_s, limits=limits,
                         delay_samples=delay)
    return KexpStage(tuning.kexp, k_model, res.frf.plant, pilot_periods, limits, tuple(attempts),
                     m_model, delay, tuning)
