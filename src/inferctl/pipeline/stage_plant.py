"""Stage ``plant``: the digital twin and the engineer's FEM model (thesis Ch. 2)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import EngineerModel, build_twin, engineer_model_stage, truth_grid_rad_s
from inferctl.plant.twin import DigitalTwin
from inferctl.report.sections_plant import plant_section

__all__: list[str] = []

#: Positions (m) along the 0.5 m beam at which the mode shapes of Fig. 2.4 are drawn.
_SHAPE_X_M = np.linspace(0, 0.5, 201)
#: Modes drawn in Fig. 2.4.
_N_SHAPES = 7


@dataclass(frozen=True, eq=False)
class PlantStage:
    """The plant of the run.

    Attributes
    ----------
    twin : DigitalTwin
        The digital twin (the plant every controller is run on).
    fem : EngineerModel
        The engineer's FEM model (Sec. 2.3, Fig. 2.5).
    truth_dense : FrequencyResponse
        The twin's exact FRF on a dense log grid (:func:`truth_grid_rad_s`), on which every
        controller is graded.
    shape_x_m : ndarray
        Positions (m) of the mode shapes.
    mode_shapes : ndarray, shape (n_modes, n_x)
        The twin's first mode shapes at ``shape_x_m`` (Fig. 2.4).
    """

    twin: DigitalTwin
    fem: EngineerModel
    truth_dense: FrequencyResponse
    shape_x_m: NDArray[np.float64]
    mode_shapes: NDArray[np.float64]

    @property
    def plant(self) -> DigitalTwin:
        """The plant that runs the experiments (the twin; see ``ExternalPlantStage`` for others)."""
        return self.twin

    @property
    def truth(self) -> Callable[[ArrayLike], FrequencyResponse]:
        """The exact FRF ``truth(omega_rad_s)``: a capability only the twin has (``None`` elsewhere)."""
        return self.twin.frf


def compute_plant(inp: StageInputs) -> PlantStage:
    """Build the twin from ``[twin]`` and the engineer's model.

    Parameters
    ----------
    inp : StageInputs
        Configuration (no upstream stages).

    Returns
    -------
    PlantStage
        Twin, FEM model, dense truth FRF and mode shapes.
    """
    twin = build_twin(inp.cfg)
    fem = engineer_model_stage(inp.cfg)
    truth = twin.frf(truth_grid_rad_s(twin))
    return PlantStage(twin, fem, truth, _SHAPE_X_M, twin.mode_shapes(_SHAPE_X_M)[:_N_SHAPES])


def plant_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``twin`` (modes), ``engineer_model`` and the data of Fig. 2.4.

    Parameters
    ----------
    cfg : RunConfig
        Unused (the signature of every results function).
    out : Mapping
        Stage results; reads ``out["plant"]``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    p: PlantStage = out["plant"]
    return {
        "twin": {"modes_hz": [float(f) for f in p.twin.modes_hz()],
                 "mode_kinds": list(getattr(p.twin, "kinds", ())),
                 "fs_hz": p.twin.fs_hz},
        "engineer_model": {"modes_hz": [float(f) for f in p.fem.modes_hz],
                           "n_states": int(p.fem.sys.nstates)},
        "figures": {"fig2_4": {"x_mm": 1e3 * p.shape_x_m, "shapes": p.mode_shapes}},
    }


STAGE = Stage(
    name="plant", version="1", label="twin and engineer's FEM model", thesis="Ch. 2",
    what="digital twin (50-element FEM with 20 modes up to 4.7 kHz, leaf springs, actuator/sensor "
         "mismatch, ZOH, one-sample delay, sensor noise and 0.25 um quantization, a weak "
         "nonlinear bracket) and the engineer's 12-element FEM model",
    needs=(), config=("twin",), compute=compute_plant, results=plant_results,
    report=plant_section, cached=False,
)
