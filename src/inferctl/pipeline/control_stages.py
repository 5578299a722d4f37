"""Controllers graded on the model, the twin's truth and the twin (Sec. 4.5.2, Ch. 5, Table 5.1).

:func:`controller_stage` is the compute step of the stages ``fem_design`` (on the engineer's
FEM model) and ``nominal`` (on the identified model): it calls the library's
:func:`~inferctl.design.nominal.design_nominal`, :func:`~inferctl.design.prefilter.dc_prefilter`
and the grading functions of :mod:`inferctl.design.evaluate`, and keeps everything the report
shows, so that the report never recomputes a design or a closed loop.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import J9
from inferctl.design.evaluate import (
    ClosedLoopResponses,
    StepRun,
    closed_loop_responses,
    criteria_on_frd,
    stable_on_twin,
    step_on_twin,
    step_run_from_response,
    to_sampling_time,
)
from inferctl.design.nominal import NominalDesign, StepMetrics, design_nominal, step_responses
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin

__all__: list[str] = []


@dataclass(frozen=True)
class StepSpec:
    """The step of Fig. 5.4/5.5 (section ``[step]``).

    Attributes
    ----------
    step_m, t_step_s, t_end_s : float
        Step height (m), step time (s), end of the simulation (s).
    seed : int
        Noise seed of the twin runs.
    """

    step_m: float
    t_step_s: float
    t_end_s: float
    seed: int


@dataclass(frozen=True, eq=False)
class ControllerStage:
    """Nominal controllers for one model, graded on the model, the twin's truth and the twin.

    Attributes
    ----------
    design : NominalDesign
        ``K4_NP``, ``K9_NP``, gammas and the J table on the model.
    J_model : dict
        The J table on the model, with the row ``K9_NP_dc`` added.
    dc_prefilter : float
        Static gain ``c`` of ``K9_NP_dc = [c K1, K2]`` (:func:`~inferctl.design.prefilter.dc_prefilter`).
    controllers_discrete : dict
        Controllers at the twin's rate (Tustin of continuous designs), incl. ``K_exp``.
    controllers_model : dict
        The same controllers in the model's time base.
    J_truth : dict
        ``{name: {"J4": ..., "J9": ...}}`` on the twin's exact FRF (dense grid, refined).
    stable_on_twin : dict
        ``{name: bool}``: closed-loop stability with the twin's exact linear model.
    steps_model, steps_twin : dict of StepRun
        Step responses on the model and on the twin (noise and nonlinearity included).
    responses : ClosedLoopResponses
        Closed loops on the model and the truth and the controllers' FRFs (Fig. 4.9-4.10,
        5.1-5.2) on the experiment's grid.
    J9_thesis_model, J9_thesis_truth : dict
        With the tracking criterion: ``J9`` of every controller on the thesis's criterion (3.14)
        on the model and on the twin's exact FRF (the price of tracking in the thesis's own
        terms, docs/tracking.md); empty with the thesis criterion.
    """

    design: NominalDesign
    J_model: dict[str, dict[str, float | None]]
    dc_prefilter: float
    controllers_discrete: dict[str, control.StateSpace]
    controllers_model: dict[str, control.StateSpace]
    J_truth: dict[str, dict[str, float | None]]
    stable_on_twin: dict[str, bool]
    steps_model: dict[str, StepRun]
    steps_twin: dict[str, StepRun]
    responses: ClosedLoopResponses
    J9_thesis_model: dict[str, float]
    J9_thesis_truth: dict[str, float]


def _thesis_grades(G: control.StateSpace, design: NominalDesign, kexp: control.StateSpace,
                   truth: FrequencyResponse, discrete: Mapping[str, control.StateSpace],
                   weights: Weights, twin: DigitalTwin) -> tuple[dict[str, float], dict[str, float]]:
    """``J9`` on the thesis's criterion (3.14) on the model and the truth (tracking designs only)."""
    if weights.tracking is None:
        return {}, {}
    thesis = weights.with_tracking(None)
    on_model = {"K_exp": J9(G, kexp, thesis).value,
                "K4_NP": J9(G, None, thesis, K_s=design.K4_s).value,
                "K9_NP": J9(G, None, thesis, K_s=design.K9_s).value}
    graded = criteria_on_frd(truth, {k: discrete[k] for k in on_model}, thesis, twin.frf)
    on_truth = {k: float(v["J9"]) for k, v in graded.items() if v["J9"] is not None}
    return on_model, on_truth


def _controllers(G: control.StateSpace, design: NominalDesign, kexp: Mapping[str, control.StateSpace],
                 c: float, ts_s: float) -> tuple[dict[str, control.StateSpace],
                                                 dict[str, control.StateSpace]]:
    """Return the graded controllers in the model's time base and at the twin's rate."""
    K9dc = scale_reference(design.K9, c)
    model = {"K_exp": kexp["model"], "K4_NP": design.K4, "K9_NP": design.K9, "K9_NP_dc": K9dc}
    discrete = {"K_exp": kexp["discrete"], "K4_NP": to_sampling_time(design.K4, ts_s),
                "K9_NP": to_sampling_time(design.K9, ts_s), "K9_NP_dc": to_sampling_time(K9dc, ts_s)}
    return model, discrete


def _steps(G: control.StateSpace, twin: DigitalTwin, model: Mapping[str, control.StateSpace],
           discrete: Mapping[str, control.StateSpace], stable: Mapping[str, bool],
           step: StepSpec) -> tuple[dict[str, StepRun], dict[str, StepRun]]:
    """Step responses on the model (simulated) and on the twin (run, if stable)."""
    sm = step_responses(G, model, step_m=step.step_m, t_step_s=step.t_step_s,
                        t_end_s=step.t_end_s, ts_s=twin.ts_s)
    on_model = {k: step_run_from_response(v) for k, v in sm.items()}
    on_twin = {k: step_on_twin(twin, K, step_m=step.step_m, t_step_s=step.t_step_s,
                               t_end_s=step.t_end_s, seed=step.seed, stable=stable[k])
               for k, K in discrete.items()}
    return on_model, on_twin


def controller_stage(G: control.StateSpace, weights: Weights, twin: DigitalTwin,
                     truth: FrequencyResponse, kexp: Mapping[str, control.StateSpace], *,
                     gamma_rel_tol: float, step: StepSpec,
                     omega_rad_s: NDArray[np.float64]) -> ControllerStage:
    """Design ``K4_NP``, ``K9_NP`` on ``G`` and grade them on the model, the truth and the twin.

    Parameters
    ----------
    G : control.StateSpace
        Model ``u -> [z, y]`` (continuous FEM model or discrete identified model).
    weights : Weights
        Weights of Sec. 4.5.2 (``W1`` gain fixed from the measured FRF).
    twin : DigitalTwin
        The plant the controllers are run on.
    truth : FrequencyResponse
        The twin's exact FRF on a dense grid.
    kexp : mapping
        ``{"model": K_exp in G's time base, "discrete": K_exp at the twin's rate}``.
    gamma_rel_tol : float
        Tolerance of the gamma bisection.
    step : StepSpec
        The step of Fig. 5.4/5.5.
    omega_rad_s : ndarray
        Grid (rad/s) of the frequency responses kept for the figures.

    Returns
    -------
    ControllerStage
        Designs, J tables, stability, steps and responses.
    """
    design = design_nominal(G, weights, gamma_rel_tol=gamma_rel_tol,
                            extra_controllers={"K_exp": kexp["model"]})
    c = dc_prefilter(G, design.K9)
    j9_dc = J9(G, None, weights, K_s=scale_reference(design.K9_s, c)).value
    J_model = {**design.J_table, "K9_NP_dc": {"J4": None, "J9": j9_dc}}
    model, discrete = _controllers(G, design, kexp, c, twin.ts_s)
    stable = {k: stable_on_twin(twin, K) for k, K in discrete.items()}
    steps_model, steps_twin = _steps(G, twin, model, discrete, stable, step)
    J_truth = criteria_on_frd(truth, discrete, weights, twin.frf)
    responses = closed_loop_responses(G, truth, model, discrete, omega_rad_s)
    j9t_model, j9t_truth = _thesis_grades(G, design, kexp["model"], truth, discrete, weights, twin)
    return ControllerStage(design, J_model, c, discrete, model, J_truth, stable, steps_model,
                           steps_twin, responses, j9t_model, j9t_truth)


def _ratio(table: Mapping[str, Mapping[str, float | None]], num: str, den: str) -> float:
    """``J9(num) / J9(den)`` from a J table (both entries are always computed)."""
    a, b = table[num]["J9"], table[den]["J9"]
    if a is None or b is None:
        raise ValueError(f"J9 missing for {num} or {den}")
    return float(a) / float(b)


def _ratio_if_stable(table: Mapping[str, Mapping[str, float | None]], num: str,
                     den: str) -> float | None:
    """``J9(num) / J9(den)``, or ``None`` when one of them is missing (an unstable loop)."""
    a, b = table[num]["J9"], table[den]["J9"]
    return None if a is None or b is None else float(a) / float(b)


def _stable_only(J: Mapping[str, Mapping[str, float | None]],
                 stable: Mapping[str, bool]) -> dict[str, dict[str, float | None]]:
    """Return the J table on the truth with ``None`` for loops unstable on the twin (no J there)."""
    return {k: dict(v) if stable.get(k, True) else dict.fromkeys(v) for k, v in J.items()}


def _metrics(m: StepMetrics | None) -> dict[str, float] | None:
    if m is None:
        return None
    return {"overshoot_pct": m.overshoot_pct, "settling_time_s": m.settling_time_s,
            "final_m": m.final_m}


def stage_summary(stage: ControllerStage) -> dict[str, Any]:
    """JSON view of a controller stage (J tables, gammas, stability, step metrics).

    Parameters
    ----------
    stage : ControllerStage
        The graded designs.

    Returns
    -------
    dict
        The ``fem_design`` / ``nominal`` section of ``results.json``; ``J_truth`` and the
        ratios on the truth are ``None`` for loops that are unstable on the twin.
    """
    d = stage.design
    J_truth = _stable_only(stage.J_truth, stage.stable_on_twin)
    return {
        "gamma4": d.gamma4,
        "gamma9": d.gamma9,
        "J_model": stage.J_model,
        "dc_prefilter": stage.dc_prefilter,
        "ratio_model_dc": _ratio(stage.J_model, "K4_NP", "K9_NP_dc"),
        "ratio_truth_dc": _ratio_if_stable(J_truth, "K4_NP", "K9_NP_dc"),
        "J_truth": J_truth,
        "ratio_model": _ratio(d.J_table, "K4_NP", "K9_NP"),
        "ratio_truth": _ratio_if_stable(J_truth, "K4_NP", "K9_NP"),
        "stable_on_twin": stage.stable_on_twin,
        "J9_thesis_criterion": {"model": stage.J9_thesis_model, "truth": stage.J9_thesis_truth},
        "controller_orders": {k: int(K.nstates) for k, K in stage.controllers_discrete.items()},
        "steps_model": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y)}
                        for k, s in stage.steps_model.items()},
        "steps_twin": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y),
                           "stable": s.stable} for k, s in stage.steps_twin.items()},
    }


def response_figure_data(stage: ControllerStage) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return the data of the controller figure (Fig. 4.9/5.1) and the closed-loop figure (Fig. 4.10/5.2).

    Parameters
    ----------
    stage : ControllerStage
        The graded designs.

    Returns
    -------
    tuple of dict
        ``(controllers, closed_loops)``: ``{name}`` (SISO) or ``{name}_K1``, ``{name}_K2``;
        and ``{name}_rz_z_model``, ``{name}_rz_y_model``, ``{name}_rz_z_truth_mag``.
    """
    r = stage.responses
    f = r.omega_rad_s / (2 * np.pi)
    ctrl: dict[str, Any] = {"freqs_hz": f}
    for name, K in r.controllers.items():
        if K.shape[1] == 2:
            ctrl[f"{name}_K1"], ctrl[f"{name}_K2"] = K.data[:, 0, 0], K.data[:, 0, 1]
        else:
            ctrl[name] = K.data[:, 0, 0]
    cl: dict[str, Any] = {"freqs_hz": f}
    for name, m in r.model.items():
        cl[f"{name}_rz_z_model"] = m.response(0, 0)
        cl[f"{name}_rz_y_model"] = m.response(1, 0)
    for name, mag in r.truth_rz_z_mag.items():
        cl[f"{name}_rz_z_truth_mag"] = mag
    return ctrl, cl


def steps_figure_data(stage: ControllerStage) -> dict[str, Any]:
    """Return the data of a step-response figure (Fig. 4.11, 5.4/5.5): model runs and stable twin runs.

    Parameters
    ----------
    stage : ControllerStage
        The graded designs.

    Returns
    -------
    dict
        ``t_s``, ``{name}_z_model``, ``{name}_y_model`` and, for controllers stable on the
        twin, ``{name}_z_twin``, ``{name}_y_twin``.
    """
    t = next(iter(stage.steps_model.values())).t_s
    data: dict[str, Any] = {"t_s": t}
    data.update({f"{k}_z_model": v.z for k, v in stage.steps_model.items()})
    data.update({f"{k}_y_model": v.y for k, v in stage.steps_model.items()})
    twin = {k: v for k, v in stage.steps_twin.items() if v.stable and v.z.size == t.size}
    data.update({f"{k}_z_twin": v.z for k, v in twin.items()})
    data.update({f"{k}_y_twin": v.y for k, v in twin.items()})
    return data
