"""The method on a plant without a known truth: recorded data or a user's hardware (issue 10).

:func:`external_plant_graph` turns the stage graph of the twin into the graph for any
:class:`~inferctl.experiment.protocol.Plant` (a :class:`~inferctl.experiment.RecordedPlant`
loaded from a plan's records, or a hardware driver).  The twin is one plant among others; what
only the twin has, its exact FRF, full linear model and the runs of new controllers, is an
optional capability.  Without it:

* ``plant`` holds the plant, the engineer's FEM model and what the records are (no modes);
* ``kexp``, ``experiment`` (FRFs, no truth), ``weights``, ``identification`` run as on the twin;
* ``kexp_margins`` gives the margins on the measured FRF and the FEM model;
* ``fem_design`` and ``nominal`` design and grade on the model, with step responses
  "predicted on the model" (a recorded plant cannot run a new controller);
* ``validation`` runs the same experiments and library call, without the truth;
* ``robust`` designs ``K4_RP``, ``K9_RP`` and grades them on the model and the model set
  (Table 7.1 without the truth columns); its grading on the truth is skipped;
* ``best_achievable`` (it needs the twin's full linear model) is left out.

The stages that stay keep their compute and results functions, so the same records give the
same identification and designs as the twin run (to rounding: the FRF is bit-identical).
The truth-only figures and table rows are left out with a note.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import control
import numpy as np

from inferctl.design.kexp import ExperimentalController
from inferctl.design.margins import Margins, loop_frd, margins_from_frd, margins_from_model
from inferctl.experiment.protocol import Plant
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.progress import fraction_progress
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_recorded_control import model_stages
from inferctl.pipeline.stage_recorded_kexp import check_loop_controller, external_kexp_stage
from inferctl.pipeline.stage_recorded_report import (
    recorded_experiment_section,
    recorded_margins_section,
    recorded_plant_section,
)
from inferctl.pipeline.stage_validation import ValidationStage, compute_validation
from inferctl.pipeline.stages import (
    EngineerModel,
    IdentificationExperiment,
    engineer_model_stage,
    identification_experiment,
)
from inferctl.pipeline.summary_results import fine_model_response

__all__: list[str] = []

#: Stages that need the twin's truth and are left out for other plants: the best achievable
#: design is synthesized on the twin's full linear model.  (``robust`` runs: its grading on
#: the truth is skipped when ``plant.truth is None``.)
TRUTH_ONLY_STAGES: tuple[str, ...] = ("best_achievable",)


def plant_digest(plant: Plant) -> str:
    """Return a digest of a plant for the cache keys: the records' digest, or a unique one.

    Parameters
    ----------
    plant : Plant
        The plant; a :class:`~inferctl.experiment.RecordedPlant` has a ``digest``.

    Returns
    -------
    str
        Hex digest (a plant without ``digest``, such as hardware, gets ``id``-based
        digests, so its stages are never served from an old cache).
    """
    dig = getattr(plant, "digest", None)
    if isinstance(dig, str):
        return dig
    return hashlib.sha256(f"{type(plant).__qualname__}:{id(plant)}:{np.random.SeedSequence().entropy}"
                          .encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class ExternalPlantStage:
    """The plant of a run without the twin.

    Attributes
    ----------
    plant : Plant
        Runs (or serves) the closed-loop experiments.
    fem : EngineerModel
        The engineer's FEM model (Sec. 2.3).
    info : dict
        What the plant is: ``kind``, ``ts_s``, the records and their checks (JSON-ready).
    twin, truth, truth_dense : None
        The twin's capabilities (full model, exact FRF), absent for this plant.
    """

    plant: Plant
    fem: EngineerModel
    info: dict[str, Any]
    twin: None = None
    truth: None = None
    truth_dense: None = None


@dataclass(frozen=True, eq=False)
class ExternalMargins:
    """Margins of ``K_exp`` on the measured FRF and the FEM model (Table 4.1 without the truth).

    Attributes
    ----------
    from_frf, from_fem_model : Margins
        The margins.
    freqs_hz : ndarray
        Grid (Hz).
    loop, loop_fem : ndarray
        ``Gy K_exp`` measured and on the FEM model.
    """

    from_frf: Margins
    from_fem_model: Margins
    freqs_hz: Any
    loop: Any
    loop_fem: Any


def _plant_info(plant: Plant) -> dict[str, Any]:
    info: dict[str, Any] = {"kind": type(plant).__name__, "ts_s": float(plant.ts_s),
                            "truth": False}
    names = getattr(plant, "names", None)
    if names is not None:
        info["records"] = {n: {"n_samples": int(plant.record(n).u.size)}  # type: ignore[attr-defined]
                           for n in names}
    checks = getattr(plant, "checks", None) or {}
    for n, c in checks.items():
        info.setdefault("records", {}).setdefault(n, {}).update(
            {"file": c.file, "controller_residual_a": c.controller_residual_a,
             "controller_tolerance_a": c.controller_tolerance_a,
             "periodicity_y_max": float(np.max(c.periodicity["y"][1:], initial=0.0))})
    return info


def _periodicity_figure(plant: Plant) -> dict[str, Any]:
    checks = getattr(plant, "checks", None) or {}
    return {n: {ch: c.periodicity[ch] for ch in ("u", "y", "z")} for n, c in checks.items()}


def _experiment_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    exp: IdentificationExperiment = out["experiment"]
    assert exp.fem_frf is not None  # the recorded experiment is always given the FEM model
    plant = exp.frf.plant
    std = plant.std()
    f = plant.freqs_hz
    gy, gz = plant.response("y", 0), plant.response("z", 0)
    return {
        "plant_source": {"snr_y_db": exp.snr_y_db, "snr_z_db": exp.snr_z_db},
        "experiment": {"n_periods": exp.n_periods, "n_periods_used": exp.frf.n_periods_used,
                       "period_s": exp.multisine.period_s, "n_freq": int(exp.multisine.n_freq),
                       "crest_factor": float(exp.multisine.crest_factor),
                       "rms_a": float(exp.multisine.rms)},
        "frf": {"freqs_hz": f, "Gy": gy, "Gz": gz, "Gy_std": std[:, 1, 0], "Gz_std": std[:, 0, 0]},
        "figures": {
            "fig2_3": {"freqs_hz": f, "Gz": gz, "Gy": gy, "Gz_std": std[:, 0, 0],
                       "Gy_std": std[:, 1, 0]},
            "fig2_5": {"freqs_hz": f, "Gy_fem": exp.fem_frf.response("y", 0),
                       "Gz_fem": exp.fem_frf.response("z", 0),
                       **fine_model_response(out["plant"].fem.sys, f, "_fem")}},
    }


def _margins(inp: StageInputs) -> ExternalMargins:
    exp: IdentificationExperiment = inp.up["experiment"]
    kexp, fem = inp.up["kexp"].kexp, inp.up["plant"].fem
    assert exp.fem_frf is not None  # the recorded experiment is always given the FEM model
    plant = exp.frf.plant
    om = plant.omega_rad_s
    m_frf = margins_from_frd(loop_frd(plant["y", "u"], kexp.K_discrete))
    m_fem = margins_from_model(control.series(kexp.K_continuous, fem.sys[1, 0]))
    k_d = FrequencyResponse.from_system(kexp.K_discrete, om).data[:, 0, 0]
    k_c = FrequencyResponse.from_system(kexp.K_continuous, om).data[:, 0, 0]
    return ExternalMargins(m_frf, m_fem, plant.freqs_hz, plant.response("y", 0) * k_d,
                           exp.fem_frf.response("y", 0) * k_c)


def _margins_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    m: ExternalMargins = out["kexp_margins"]

    def js(x: Margins) -> dict[str, Any]:
        return {k: getattr(x, k) for k in x.__dataclass_fields__ if k != "phase_crossovers_hz"}
    return {"kexp": {"margins": js(m.from_frf), "margins_fem_model": js(m.from_fem_model)},
            "figures": {"fig4_6": {"freqs_hz": m.freqs_hz, "L": m.loop, "S": 1 / (1 + m.loop),
                                   "L_fem": m.loop_fem}}}


def _plant_stage(base: Stage, plant: Plant) -> Stage:
    def compute(inp: StageInputs) -> ExternalPlantStage:
        return ExternalPlantStage(plant, engineer_model_stage(inp.cfg), _plant_info(plant))

    def results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
        p: ExternalPlantStage = out["plant"]
        return {"plant_source": dict(p.info),
                "engineer_model": {"modes_hz": [float(f) for f in p.fem.modes_hz],
                                   "n_states": int(p.fem.sys.nstates)},
                "figures": {"periodicity": _periodicity_figure(plant)}}
    return replace(base, version=f"{base.version}+plant.{plant_digest(plant)[:32]}",
                   label="recorded plant and engineer's FEM model", compute=compute,
                   results=results, report=recorded_plant_section, cached=False)


def _experiment_compute(inp: StageInputs) -> IdentificationExperiment:
    """Run the identification experiment on any plant (same signals, periods, seeds), no truth.

    The records of the identification experiment must have been made with the run's ``K_exp``
    (:func:`~inferctl.pipeline.stage_recorded_kexp.check_loop_controller`).
    """
    p: ExternalPlantStage = inp.up["plant"]
    check_loop_controller(p.plant, inp.up["kexp"].kexp.K_discrete,
                          n_transient=int(inp.cfg.section("experiment")["n_transient_periods"]))
    return identification_experiment(inp.cfg, p.plant, inp.up["kexp"].kexp, fem=p.fem,
                                     shaped=inp.up["bla"].excitation,
                                     progress=fraction_progress(inp.progress))


def _validation_compute(inp: StageInputs) -> ValidationStage:
    """Run :func:`~inferctl.pipeline.stage_validation.compute_validation` on the run's plant.

    The same experiments (signals, periods, seeds) and the same library call, with the plant
    of the run in place of the twin and no truth: the stage reads ``plant.twin`` (its
    ``ts_s``, its experiments and ``frf``, the truth), here a view of the run's plant whose
    ``frf`` is ``None``.
    """
    p: ExternalPlantStage = inp.up["plant"]
    up = {**inp.up, "plant": _PlantStageView(_NoTruthPlant(p.plant))}
    return compute_validation(StageInputs(inp.cfg, up, inp.progress))


@dataclass(frozen=True, eq=False)
class _NoTruthPlant:
    """A plant without the truth capability (``frf`` is ``None``)."""

    plant: Plant
    frf: None = None

    @property
    def ts_s(self) -> float:
        return float(self.plant.ts_s)

    def run_closed_loop(self, controller: Any, r_z: Any, r_y: Any, r_u: Any, *,
                        seed: int) -> Any:
        return self.plant.run_closed_loop(controller, r_z, r_y, r_u, seed=seed)


@dataclass(frozen=True, eq=False)
class _PlantStageView:
    """The plant stage as :func:`compute_validation` reads it (``twin``)."""

    twin: _NoTruthPlant


def external_plant_graph(stages: tuple[Stage, ...], plant: Plant, *,
                         kexp: ExperimentalController | None = None) -> tuple[Stage, ...]:
    """Return the stage graph for a plant without the twin's truth (see the module docstring).

    Parameters
    ----------
    stages : tuple of Stage
        The twin's graph (or a prefix of it).
    plant : Plant
        The plant: a :class:`~inferctl.experiment.RecordedPlant` or a hardware driver.
    kexp : ExperimentalController, optional
        The ``K_exp`` the plant's experiments ran with, given by the user: used as it is (no
        pilot, no tuning).  Default: tuned on the pilot record as on the twin.

    Returns
    -------
    tuple of Stage
        The graph: stages replaced where they read the twin, truth-only stages left out.
    """
    control_stages = model_stages()
    return tuple(_external_stage(st, plant, control_stages, kexp) for st in stages
                 if st.name not in TRUTH_ONLY_STAGES)


def _external_stage(st: Stage, plant: Plant, control_stages: Mapping[str, Any],
                    kexp: ExperimentalController | None) -> Stage:
    """Return one stage of :func:`external_plant_graph`."""
    if st.name == "plant":
        return _plant_stage(st, plant)
    if st.name == "kexp":
        return external_kexp_stage(st, kexp)
    if st.name == "experiment":
        return replace(st, compute=_experiment_compute, results=_experiment_results,
                       report=recorded_experiment_section)
    if st.name == "kexp_margins":
        return replace(st, compute=_margins, results=_margins_results,
                       report=recorded_margins_section)
    if st.name == "validation":
        return replace(st, compute=_validation_compute)
    if st.name in control_stages:
        compute, results, report = control_stages[st.name]
        return replace(st, compute=compute, results=results, report=report,
                       needs=tuple(n for n in st.needs if n not in TRUTH_ONLY_STAGES))
    return st
