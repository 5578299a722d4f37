"""``fem_design`` and ``nominal`` without the twin: designed and graded on the model (Ch. 4-5).

The designs are those of the twin run (:func:`~inferctl.design.nominal.design_nominal`,
:func:`~inferctl.design.prefilter.dc_prefilter`, the same controllers at the plant's rate);
the grading keeps what needs no truth: the J table on the model (Table 5.1, model columns),
the controllers' responses, the closed loops on the model and the step responses predicted
on the model.  Rows and figures on the twin's truth are left out.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from inferctl.design.criteria import J9, closed_loop_rz
from inferctl.design.evaluate import StepRun, step_run_from_response, to_sampling_time
from inferctl.design.nominal import NominalDesign, design_nominal, step_responses
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.stage import StageInputs
from inferctl.pipeline.stage_recorded_report import model_controller_section
from inferctl.pipeline.summary_results import step_metrics_json
from inferctl.report.document import Section

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class ModelControllerStage:
    """Nominal controllers for one model, graded on the model only.

    Attributes
    ----------
    design : NominalDesign
        ``K4_NP``, ``K9_NP`` and the J table on the model.
    J_model : dict
        The J table with ``K9_NP_dc``.
    dc_prefilter : float
        The DC prefilter gain of ``K9_NP_dc``.
    controllers_discrete, controllers_model : dict
        The controllers at the plant's rate and in the model's time base.
    steps_model : dict of StepRun
        Step responses predicted on the model.
    omega_rad_s : ndarray
        Grid of the responses (rad/s).
    controller_frf, closed_loop_model : dict of FrequencyResponse
        The controllers' responses and ``r_z -> [z; y]`` on the model.
    J_truth, stable_on_twin : dict
        Empty: there is no truth to grade on (the attributes of a twin run's stage, so that
        checks reading them find nothing to check).
    """

    design: NominalDesign
    J_model: dict[str, dict[str, float | None]]
    dc_prefilter: float
    controllers_discrete: dict[str, control.StateSpace]
    controllers_model: dict[str, control.StateSpace]
    steps_model: dict[str, StepRun]
    omega_rad_s: Any
    controller_frf: dict[str, FrequencyResponse]
    closed_loop_model: dict[str, FrequencyResponse]
    J_truth: dict[str, dict[str, float | None]] = field(default_factory=dict)
    stable_on_twin: dict[str, bool] = field(default_factory=dict)


def model_controller_stage(G: control.StateSpace, inp: StageInputs,
                           K_exp_model: control.StateSpace) -> ModelControllerStage:
    """Design ``K4_NP``, ``K9_NP`` on ``G`` and grade them on ``G`` (no truth, no runs).

    Parameters
    ----------
    G : control.StateSpace
        The model ``u -> [z, y]``.
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``, ``weights``; reads ``[synthesis]``, ``[step]``.
    K_exp_model : control.StateSpace
        ``K_exp`` in ``G``'s time base.

    Returns
    -------
    ModelControllerStage
        The designs and their grading on the model.
    """
    weights, kx = inp.up["weights"], inp.up["kexp"].kexp
    ts = float(inp.up["plant"].plant.ts_s)
    design = design_nominal(G, weights, gamma_rel_tol=inp.cfg.data["synthesis"]["gamma_rel_tol"],
                            extra_controllers={"K_exp": K_exp_model})
    c = dc_prefilter(G, design.K9)
    j9_dc = J9(G, None, weights, K_s=scale_reference(design.K9_s, c)).value
    J_model = {**design.J_table, "K9_NP_dc": {"J4": None, "J9": j9_dc}}
    K9dc = scale_reference(design.K9, c)
    model = {"K_exp": K_exp_model, "K4_NP": design.K4, "K9_NP": design.K9, "K9_NP_dc": K9dc}
    discrete = {"K_exp": kx.K_discrete, **{k: to_sampling_time(model[k], ts)
                                         for k in ("K4_NP", "K9_NP", "K9_NP_dc")}}
    s = inp.cfg.section("step")
    sm = step_responses(G, model, step_m=s["step_m"], t_step_s=s["t_step_s"],
                        t_end_s=s["t_end_s"], ts_s=ts)
    om = inp.up["experiment"].frf.plant.omega_rad_s
    cl = {k: FrequencyResponse.from_system(closed_loop_rz(G, K), om) for k, K in model.items()}
    kf = {k: FrequencyResponse.from_system(K, om) for k, K in discrete.items()}
    return ModelControllerStage(design, J_model, c, discrete, model,
                                {k: step_run_from_response(v) for k, v in sm.items()}, om, kf, cl)


def _metrics(m: Any) -> dict[str, float] | None:
    return None if m is None else {"overshoot_pct": m.overshoot_pct,
                                   "settling_time_s": m.settling_time_s, "final_m": m.final_m}


def _summary(st: ModelControllerStage) -> dict[str, Any]:
    d, J = st.design, st.J_model
    return {
        "gamma4": d.gamma4, "gamma9": d.gamma9, "J_model": J, "J": d.J_table, "dc_prefilter": st.dc_prefilter,
        "ratio_model": float(J["K4_NP"]["J9"] or np.nan) / float(J["K9_NP"]["J9"] or np.nan),
        "ratio_model_dc": float(J["K4_NP"]["J9"] or np.nan) / float(J["K9_NP_dc"]["J9"] or np.nan),
        "controller_orders": {k: int(K.nstates) for k, K in st.controllers_discrete.items()},
        "steps_model": {k: {"z": _metrics(v.metrics_z), "y": _metrics(v.metrics_y)}
                        for k, v in st.steps_model.items()},
        "steps": "predicted on the model (no plant to run a new controller on)",
        "truth": "left out: no exact FRF of the plant (recorded data)",
    }


def _figures(st: ModelControllerStage) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    f = st.omega_rad_s / (2 * np.pi)
    ctrl: dict[str, Any] = {"freqs_hz": f}
    for name, K in st.controller_frf.items():
        if K.shape[1] == 2:
            ctrl[f"{name}_K1"], ctrl[f"{name}_K2"] = K.data[:, 0, 0], K.data[:, 0, 1]
        else:
            ctrl[name] = K.data[:, 0, 0]
    cl: dict[str, Any] = {"freqs_hz": f}
    for name, m in st.closed_loop_model.items():
        cl[f"{name}_rz_z_model"], cl[f"{name}_rz_y_model"] = m.response(0, 0), m.response(1, 0)
    t = next(iter(st.steps_model.values())).t_s
    steps: dict[str, Any] = {"t_s": t}
    steps.update({f"{k}_z_model": v.z for k, v in st.steps_model.items()})
    steps.update({f"{k}_y_model": v.y for k, v in st.steps_model.items()})
    return ctrl, cl, steps


def _fem_compute(inp: StageInputs) -> ModelControllerStage:
    return model_controller_stage(inp.up["plant"].fem.sys, inp, inp.up["kexp"].kexp.K_continuous)


def _nominal_compute(inp: StageInputs) -> ModelControllerStage:
    return model_controller_stage(inp.up["identification"].model, inp, inp.up["kexp"].kexp.K_discrete)


def _results(name: str, fig_ids: tuple[str, str, str]) -> Callable[[RunConfig, Mapping[str, Any]],
                                                                    dict[str, Any]]:
    def results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
        st: ModelControllerStage = out[name]
        ctrl, cl, steps = _figures(st)
        sm = {"model": step_metrics_json(st.steps_model, cfg)}
        return {name: {**_summary(st), "step_metrics": sm},
                "figures": dict(zip(fig_ids, (ctrl, cl, steps), strict=True))}
    return results


def _report(name: str, title: str, fig_ids: tuple[str, str, str]) -> Callable[[Mapping[str, Any]],
                                                                              Section]:
    def report(r: Mapping[str, Any]) -> Section:
        return model_controller_section(r, name, title, fig_ids)
    return report


def model_stages() -> dict[str, tuple[Any, Any, Any]]:
    """``{stage name: (compute, results, report)}`` of ``fem_design`` and ``nominal`` without truth.

    Returns
    -------
    dict
        The replacement functions.
    """
    fem_ids = ("fig4_9", "fig4_10", "fig4_11")
    nom_ids = ("fig5_1", "fig5_2", "fig5_4_5_5")
    return {
        "fem_design": (_fem_compute, _results("fem_design", fem_ids),
                       _report("fem_design", "K4_NP, K9_NP on the FEM model (Sec. 4.5.2)", fem_ids)),
        "nominal": (_nominal_compute, _results("nominal", nom_ids),
                    _report("nominal", "Nominal controllers for the identified model (Ch. 5)",
                            nom_ids)),
    }
