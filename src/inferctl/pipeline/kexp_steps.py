"""The ``K_exp`` step of the pipeline: ``[kexp]`` limits, the pilot tuning or a given ``K_exp`` (Sec. 4.5.2).

The library calls live in :mod:`inferctl.design.kexp_pilot` and :mod:`inferctl.design.kexp_safe`;
this module wires them to the configuration and the run's plant.  Frequencies in the
configuration are in Hz.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from inferctl.design.kexp import ExperimentalController, design_kexp
from inferctl.design.kexp_pilot import PilotTuning, tune_on_pilot
from inferctl.design.kexp_safe import KexpLimits
from inferctl.design.loop_controller import InLoopController
from inferctl.design.weights import LeadLagIntegrator
from inferctl.errors import DataError
from inferctl.experiment.protocol import Plant
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import KexpSection
from inferctl.pipeline.stages import EngineerModel, experiment_schedule_of

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class KexpStage:
    """Experimental controller (Sec. 4.5.2, eq. 4.19): tuned on a pilot experiment, or given.

    Attributes
    ----------
    kexp : ExperimentalController or LoopController
        ``K_exp`` with its gain set for the first crossover at ``crossover_hz`` on the pilot FRF
        (lower, or with moved corners, when the margins on the pilot FRF demand it); or the
        controller given with the records, or the previous step's controller of an iteration
        (a :class:`~inferctl.design.loop_controller.LoopController`, issue 21).
    kexp_model : ExperimentalController
        The same controller tuned on the engineer's model.
    limits : KexpLimits
        The margin minima and pilot options.
    pilot : PilotTuning or None
        The pilot and the tuning; ``None`` for a ``K_exp`` given with the records.
    """

    kexp: InLoopController
    kexp_model: ExperimentalController
    limits: KexpLimits
    pilot: PilotTuning | None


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
    k = KexpSection.of(cfg)
    return LeadLagIntegrator(gain=1.0, fz_hz=k.fz_hz, fp_hz=k.fp_hz, fi_hz=k.fi_hz, fr_hz=k.fr_hz)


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
    k = KexpSection.of(cfg)
    vals = {f.name: getattr(k, f.name) for f in dataclasses.fields(KexpLimits)}
    for name, v in vals.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
            raise DataError(f"kexp.{name} must be a finite number >= 0, got {v!r}")
    if "max_pilot_attempts" in vals:
        vals["max_pilot_attempts"] = max(1, int(vals["max_pilot_attempts"]))
    return KexpLimits(**vals)


def kexp_stage(cfg: RunConfig, plant: Plant, fem: EngineerModel, *,
               progress: Any = None) -> KexpStage:
    """Tune ``K_exp`` on the schedule's pilot (:func:`~inferctl.design.kexp_pilot.tune_on_pilot`).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[kexp]``, ``[experiment]`` and the seed.
    plant : Plant
        The plant of the pilot run (the twin, a recorded pilot, hardware).
    fem : EngineerModel
        The engineer's model (first tuning).
    progress : callable, optional
        ``progress(message, fraction_done)``.

    Returns
    -------
    KexpStage
        The tuned controller, the one tuned on the model, the pilot FRF and the safety record.
    """
    pilot = experiment_schedule_of(cfg, plant.ts_s).entry("pilot")
    limits = kexp_limits(cfg)
    kexp, k_model, pt = tune_on_pilot(plant, pilot, fem.sys[1, 0], params=kexp_params(cfg),
                                      crossover_hz=KexpSection.of(cfg).crossover_hz,
                                      limits=limits, progress=progress)
    return KexpStage(kexp, k_model, limits, pt)


def kexp_given(cfg: RunConfig, kexp: InLoopController, fem: EngineerModel) -> KexpStage:
    """Return the ``K_exp`` given with the records, used as it is (no pilot, no tuning).

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[kexp]`` (the model-tuned controller, for comparison, and the limits).
    kexp : ExperimentalController or LoopController
        The controller the experiments ran with.
    fem : EngineerModel
        The engineer's model.

    Returns
    -------
    KexpStage
        The controller, the one tuned on the model and the limits; ``pilot`` is ``None``.
    """
    model = design_kexp(fem.sys[1, 0], params=kexp_params(cfg),
                        crossover_hz=KexpSection.of(cfg).crossover_hz, ts_s=kexp.ts_s)
    return KexpStage(kexp, model, kexp_limits(cfg), None)
