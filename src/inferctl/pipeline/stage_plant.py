"""Stage ``plant``: the plant of the run and the engineer's FEM model (thesis Ch. 2).

The plant is the digital twin built from ``[twin]``, or the plant given to the run
(:class:`~inferctl.pipeline.stage.PlantSource`: a plan's records or a hardware driver).  What
only a plant with a known truth has (:class:`~inferctl.experiment.truth.Truth`: exact FRF,
linear model, modes) is kept when there is one; every later stage reads ``truth`` and grades
on it only when it is not ``None``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inferctl.design.loop_controller import InLoopController
from inferctl.experiment.protocol import Plant, RecordedPlant
from inferctl.experiment.truth import Truth
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.stage import Stage, StageInputs, report_by_truth
from inferctl.pipeline.stages import EngineerModel, build_twin, engineer_model_stage, truth_grid_rad_s
from inferctl.report.sections_plant import plant_section
from inferctl.report.sections_recorded import recorded_plant_section

__all__: list[str] = []

#: Positions (m) along the 0.5 m beam at which the mode shapes of Fig. 2.4 are drawn.
_SHAPE_X_M = np.linspace(0, 0.5, 201)
#: Modes drawn in Fig. 2.4.
_N_SHAPES = 7


@dataclass(frozen=True, eq=False)
class ModeShapes:
    """The first mode shapes of a plant with a truth (Fig. 2.4).

    Attributes
    ----------
    x_m : ndarray
        Positions (m).
    shapes : ndarray, shape (n_modes, n_x)
        Mode shapes at ``x_m``.
    """

    x_m: NDArray[np.float64]
    shapes: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PlantStage:
    """The plant of the run.

    Attributes
    ----------
    plant : Plant
        Runs (or serves) the closed-loop experiments: the twin, recorded data or hardware.
    fem : EngineerModel
        The engineer's FEM model (Sec. 2.3, Fig. 2.5).
    truth : Truth or None
        The plant's known dynamics (the twin's), ``None`` for recorded data or hardware.
    truth_dense : FrequencyResponse or None
        The exact FRF on a dense log grid (:func:`truth_grid_rad_s`), on which every controller
        is graded; ``None`` without truth.
    shapes : ModeShapes or None
        The first mode shapes (Fig. 2.4); ``None`` without truth.
    kexp_given : ExperimentalController, LoopController or None
        The ``K_exp`` the plant's experiments ran with, when the plan says so (not re-tuned).
    """

    plant: Plant
    fem: EngineerModel
    truth: Truth | None
    truth_dense: FrequencyResponse | None
    shapes: ModeShapes | None
    kexp_given: InLoopController | None = None


def compute_plant(inp: StageInputs) -> PlantStage:
    """Build the twin from ``[twin]`` (or take the run's plant) and the engineer's model.

    Parameters
    ----------
    inp : StageInputs
        Configuration and the run's plant source (no upstream stages).

    Returns
    -------
    PlantStage
        Plant, FEM model and, with a truth, the dense exact FRF and the mode shapes.
    """
    src = inp.source
    plant: Plant = build_twin(inp.cfg) if src is None else src.plant
    fem = engineer_model_stage(inp.cfg)
    truth = plant.truth
    if truth is None:
        return PlantStage(plant, fem, None, None, None, None if src is None else src.kexp)
    dense = truth.frf(truth_grid_rad_s(truth.fs_hz))
    shapes = ModeShapes(_SHAPE_X_M, truth.mode_shapes(_SHAPE_X_M)[:_N_SHAPES])
    return PlantStage(plant, fem, truth, dense, shapes, None if src is None else src.kexp)


def _records_info(plant: Plant) -> dict[str, Any]:
    """Return what a plant without truth is: kind, sampling time, its records and their checks."""
    info: dict[str, Any] = {"kind": type(plant).__name__, "ts_s": float(plant.ts_s), "truth": False}
    if isinstance(plant, RecordedPlant):
        info["records"] = {n: {"n_samples": int(plant.record(n).u.size)} for n in plant.names}
        for n, c in plant.checks.items():
            info["records"].setdefault(n, {}).update(
                {"file": c.file, "controller_residual_a": c.controller_residual_a,
                 "controller_tolerance_a": c.controller_tolerance_a,
                 "periodicity_y_max": float(np.max(c.periodicity["y"][1:], initial=0.0))})
    return info


def _periodicity_figure(plant: Plant) -> dict[str, Any]:
    checks = plant.checks if isinstance(plant, RecordedPlant) else {}
    return {n: {ch: c.periodicity[ch] for ch in ("u", "y", "z")} for n, c in checks.items()}


def plant_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``twin`` (modes) and Fig. 2.4, or ``plant_source`` (records); ``engineer_model``.

    Parameters
    ----------
    cfg : RunConfig
        Unused (the signature of every results function).
    out : Mapping
        Stage results; reads ``keys.PLANT.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    p: PlantStage = keys.PLANT.of(out)
    fem = {"modes_hz": [float(f) for f in p.fem.modes_hz], "n_states": int(p.fem.sys.nstates)}
    if p.truth is None or p.shapes is None:
        return {"plant_source": _records_info(p.plant), "engineer_model": fem,
                "figures": {"periodicity": _periodicity_figure(p.plant)}}
    return {
        "twin": {"modes_hz": [float(f) for f in p.truth.modes_hz()],
                 "mode_kinds": list(p.truth.kinds), "fs_hz": p.truth.fs_hz},
        "engineer_model": fem,
        "figures": {"fig2_4": {"x_mm": 1e3 * p.shapes.x_m, "shapes": p.shapes.shapes}},
    }


STAGE = Stage(
    name="plant", version="1", label="twin and engineer's FEM model", thesis="Ch. 2",
    what="digital twin (50-element FEM with 20 modes up to 4.7 kHz, leaf springs, actuator/sensor "
         "mismatch, ZOH, one-sample delay, sensor noise and 0.25 um quantization, a weak "
         "nonlinear bracket) and the engineer's 12-element FEM model",
    needs=(), config=("twin",), compute=compute_plant, results=plant_results,
    report=report_by_truth(plant_section, recorded_plant_section, lambda r: "twin" in r),
    cached=False,
    label_without_truth="recorded plant and engineer's FEM model",
)
