"""Stages ``kexp`` (pilot experiment and tuning) and ``kexp_margins`` (Table 4.1), Sec. 4.5.2."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.loop_controller import InLoopController, LoopController
from inferctl.design.margins import Margins, loop_frd, margins_from_frd, margins_from_model
from inferctl.errors import DataError
from inferctl.experiment.protocol import RecordedPlant
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.kexp_steps import KexpStage, kexp_given, kexp_stage
from inferctl.pipeline.progress import fraction_progress
from inferctl.pipeline.stage import Stage, StageInputs, report_by_truth
from inferctl.pipeline.stage_plant import PlantStage
from inferctl.pipeline.stages import EngineerModel, IdentificationExperiment
from inferctl.report.sections_plant import kexp_section
from inferctl.report.sections_recorded import recorded_margins_section

__all__: list[str] = []


def compute_kexp(inp: StageInputs) -> KexpStage:
    """Tune ``K_exp`` on the FEM model, run the pilot and re-tune on its FRF (or take the given one).

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``: a ``K_exp`` given with the records is used as it is.

    Returns
    -------
    KexpStage
        The tuned (or given) controller.

    Raises
    ------
    DataError
        For records without a pilot experiment and no given ``K_exp``.
    """
    p: PlantStage = inp.get(keys.PLANT)
    if p.kexp_given is not None:
        return kexp_given(inp.cfg, p.kexp_given, p.fem)
    if isinstance(p.plant, RecordedPlant) and "pilot" not in p.plant.names:
        raise DataError(
            f"the records ({', '.join(p.plant.names)}) have no pilot experiment to tune K_exp on: "
            "the plan was made with a K_exp given by the user; run on the plan folder "
            "(run_pipeline(cfg, out, plant=DIR), inferctl run --plant recorded --data DIR) or "
            "pass kexp=planned_kexp(DIR)")
    return kexp_stage(inp.cfg, p.plant, p.fem, progress=fraction_progress(inp.progress))


def kexp_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: gain, corner frequencies and pilot length of ``K_exp``.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.KEXP.of(out)``.

    Returns
    -------
    dict
        ``{"kexp": ...}``.
    """
    kx: KexpStage = keys.KEXP.of(out)
    if isinstance(kx.kexp, LoopController):  # another controller in the loop (issue 21)
        eg = kx.kexp.excitation_gain
        return {"kexp": {"loop_controller": kx.kexp.label, "gain": None,
                         "gain_from_fem_model": kx.kexp_model.k, "pilot_periods": 0,
                         "safety": _safety_json(kx),
                         "source": "the controller of the previous step of the iteration "
                                   "(its loop part, r_z = 0 in the experiments)",
                         # the per-line factor on r_u that kept the plant input's spectrum
                         "excitation_gain": None if eg is None else eg.to_json()}}
    par = kx.kexp.params
    sec: dict[str, Any] = {
        "gain": kx.kexp.k,
        "gain_from_fem_model": kx.kexp_model.k,
        "corner_freqs_hz": {"fz": par.fz_hz, "fp": par.fp_hz, "fi": par.fi_hz, "fr": par.fr_hz},
        "pilot_periods": 0 if kx.pilot is None else kx.pilot.periods,
        "safety": _safety_json(kx),
    }
    if keys.PLANT.of(out).truth is None:
        sec["source"] = ("tuned on the pilot record (as on the twin)" if kx.pilot is not None
                         else "given with the records (the plan's K_exp, not re-tuned)")
    return {"kexp": sec}


def _safety_json(kx: KexpStage) -> dict[str, Any]:
    """Return the pilot attempts, the measured delay and the refined margins on the pilot FRF."""
    pt = kx.pilot
    if pt is None:  # a given K_exp: no pilot, no tuning
        return {"limits": asdict(kx.limits), "measured_delay_samples": float("nan"),
                "pilot_model_margins": None, "pilot_attempts": [], "gain_factor": None,
                "corners_adapted": None, "margins_pilot_refined": None}
    t = pt.tuning
    return {
        "limits": asdict(kx.limits),
        "measured_delay_samples": pt.delay_samples,
        "pilot_model_margins": None if pt.model_margins is None else _margins_json(pt.model_margins),
        "pilot_attempts": [{"gain_factor": a.gain_factor,
                            "bounded": None if a.check is None else a.check.bounded,
                            "periodic": None if a.check is None else a.check.periodic,
                            "max_abs_u": None if a.check is None else a.check.max_abs_u,
                            "periodicity_ratio": None if a.check is None
                            else a.check.periodicity_ratio} for a in pt.attempts],
        "gain_factor": t.gain_factor,
        "corners_adapted": t.corners_adapted,
        "margins_pilot_refined": _margins_json(t.margins),
    }


@dataclass(frozen=True, eq=False)
class KexpMargins:
    """Margins of ``K_exp`` (Table 4.1) and its loop on the measured FRF, the FEM model and the truth.

    Attributes
    ----------
    from_frf, from_fem_model : Margins
        Margins on the measured FRF and the engineer's model.
    freqs_hz : ndarray
        Grid of the loops (Hz).
    loop, loop_fem : ndarray
        ``Gy K_exp`` on the grid: measured, FEM model (with the continuous ``K_exp``).
    from_truth : Margins or None
        Margins on the twin's exact FRF (``None`` without truth).
    loop_truth : ndarray or None
        ``Gy K_exp`` on the exact FRF (``None`` without truth).
    """

    from_frf: Margins
    from_fem_model: Margins
    freqs_hz: NDArray[np.float64]
    loop: NDArray[np.complex128]
    loop_fem: NDArray[np.complex128]
    from_truth: Margins | None
    loop_truth: NDArray[np.complex128] | None


def kexp_margins(exp: IdentificationExperiment, kexp: InLoopController,
                 fem: EngineerModel) -> KexpMargins:
    """Gain, phase and modulus margins of ``K_exp`` (Table 4.1) and its loops (Fig. 4.6).

    Parameters
    ----------
    exp : IdentificationExperiment
        Measured (and, with a truth, exact) FRFs.
    kexp : ExperimentalController or LoopController
        The controller in the loop.
    fem : EngineerModel
        The engineer's model.

    Returns
    -------
    KexpMargins
        Margins and loops.
    """
    plant = exp.frf.plant
    om = plant.omega_rad_s
    m_frf = margins_from_frd(loop_frd(plant["y", "u"], kexp.K_discrete))
    m_truth = None if exp.truth is None else margins_from_frd(loop_frd(exp.truth["y", "u"],
                                                                       kexp.K_discrete))
    m_fem = margins_from_model(control.series(kexp.K_continuous, fem.sys[1, 0]))
    k_d = FrequencyResponse.from_system(kexp.K_discrete, om).data[:, 0, 0]
    k_c = FrequencyResponse.from_system(kexp.K_continuous, om).data[:, 0, 0]
    gy_fem = (exp.fem_frf if exp.fem_frf is not None
              else FrequencyResponse.from_system(fem.sys, om)).response("y", 0)
    loop_truth = None if exp.truth is None else exp.truth.response("y", 0) * k_d
    return KexpMargins(m_frf, m_fem, plant.freqs_hz, plant.response("y", 0) * k_d, gy_fem * k_c,
                       m_truth, loop_truth)


def compute_margins(inp: StageInputs) -> KexpMargins:
    """Margins of the tuned ``K_exp`` on the identification experiment's FRF.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``.

    Returns
    -------
    KexpMargins
        Margins and loops.
    """
    return kexp_margins(inp.get(keys.EXPERIMENT), inp.get(keys.KEXP).kexp, inp.get(keys.PLANT).fem)


def _margins_json(m: Margins) -> dict[str, Any]:
    return {k: v for k, v in asdict(m).items() if k != "phase_crossovers_hz"}


def margins_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``kexp.margins*`` (Table 4.1) and the data of Fig. 4.6.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``keys.KEXP_MARGINS.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    m: KexpMargins = keys.KEXP_MARGINS.of(out)
    fig = {"freqs_hz": m.freqs_hz, "L": m.loop, "S": 1 / (1 + m.loop), "L_fem": m.loop_fem}
    if m.from_truth is None or m.loop_truth is None:
        return {"kexp": {"margins": _margins_json(m.from_frf),
                         "margins_fem_model": _margins_json(m.from_fem_model)},
                "figures": {"fig4_6": fig}}
    return {
        "kexp": {"margins": _margins_json(m.from_frf), "margins_truth": _margins_json(m.from_truth),
                 "margins_fem_model": _margins_json(m.from_fem_model)},
        "figures": {"fig4_6": {**fig, "S_truth": 1 / (1 + m.loop_truth)}},
    }


KEXP = Stage(
    name="kexp", version="2", label="K_exp: pilot experiment and tuning",
    thesis="Sec. 4.5.2, eq. (4.19)",
    what="experimental controller (eq. 4.19 as intended), tuned on the FEM model, run in a 24 s "
         "pilot at a gain safe for unmodelled delay (checked bounded and periodic), re-tuned on "
         "the pilot FRF for an 11 Hz crossover while the refined margins meet the minima",
    needs=("plant",), config=("seed", "kexp", "experiment"), compute=compute_kexp,
    results=kexp_results,
)

MARGINS = Stage(
    name="kexp_margins", version="1", label="K_exp margins", thesis="Sec. 4.5.2, Table 4.1",
    what="gain, phase and modulus margins of K_exp on the measured FRF, the twin's exact FRF and "
         "the FEM model",
    needs=("plant", "kexp", "experiment"), config=(), compute=compute_margins,
    results=margins_results, report=report_by_truth(kexp_section, recorded_margins_section,
                           lambda r: "margins_truth" in r["kexp"]), cached=False,
)
