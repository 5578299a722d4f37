"""Stages ``fem_design`` (Sec. 4.5.2), ``best_achievable`` and ``nominal`` (Ch. 5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import control

from inferctl.design.best import BestAchievable, best_achievable
from inferctl.design.evaluate import rms_step_difference
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.control_stages import (
    ControllerStage,
    StepSpec,
    controller_stage,
    response_figure_data,
    stage_summary,
    steps_figure_data,
)
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import seed_for
from inferctl.pipeline.summary_results import step_metrics_json
from inferctl.report.sections_control import fem_section, nominal_section

__all__: list[str] = []


def _step_spec(cfg: RunConfig) -> StepSpec:
    s = cfg.section("step")
    return StepSpec(s["step_m"], s["t_step_s"], s["t_end_s"], seed_for(cfg, "step_noise"))


def _graded(inp: StageInputs, G: control.StateSpace, K_exp_model: control.StateSpace) -> ControllerStage:
    """:func:`controller_stage` on ``G`` with the run's twin, truth, weights and step."""
    p, kx = inp.up["plant"], inp.up["kexp"].kexp
    return controller_stage(
        G, inp.up["weights"], p.twin, p.truth_dense,
        {"model": K_exp_model, "discrete": kx.K_discrete},
        gamma_rel_tol=inp.cfg.data["synthesis"]["gamma_rel_tol"], step=_step_spec(inp.cfg),
        omega_rad_s=inp.up["experiment"].frf.plant.omega_rad_s)


def compute_fem_design(inp: StageInputs) -> ControllerStage:
    """``K4_NP``, ``K9_NP`` on the engineer's FEM model (continuous; ``K_exp`` continuous too).

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``, ``weights``.

    Returns
    -------
    ControllerStage
        The graded designs.
    """
    return _graded(inp, inp.up["plant"].fem.sys, inp.up["kexp"].kexp.K_continuous)


def compute_nominal(inp: StageInputs) -> ControllerStage:
    """``K4_NP``, ``K9_NP`` on the identified (discrete) model.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``, ``weights``, ``identification``.

    Returns
    -------
    ControllerStage
        The graded designs.
    """
    return _graded(inp, inp.up["identification"].model, inp.up["kexp"].kexp.K_discrete)


def compute_best(inp: StageInputs) -> BestAchievable:
    """Nine-block synthesis on the twin's full linear model, graded on its exact FRF.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant`` and ``weights``.

    Returns
    -------
    BestAchievable
        The best achievable ``J9`` on the truth.
    """
    p = inp.up["plant"]
    return best_achievable(p.twin.linear_model(), inp.up["weights"], p.truth_dense,
                           evaluate=p.twin.frf,
                           gamma_rel_tol=inp.cfg.data["synthesis"]["gamma_rel_tol"])


def _step_metrics(st: ControllerStage, cfg: RunConfig) -> dict[str, Any]:
    """Step figures of z (:mod:`inferctl.design.step_metrics`) on the model and on the twin."""
    return {"model": step_metrics_json(st.steps_model, cfg),
            "twin": step_metrics_json(st.steps_twin, cfg)}


def fem_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``fem_design`` and the data of Fig. 4.9-4.11.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]`` (the step metrics).
    out : Mapping
        Stage results; reads ``out["fem_design"]``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    st: ControllerStage = out["fem_design"]
    ctrl, cl = response_figure_data(st)
    return {"fem_design": {**stage_summary(st), "J": st.design.J_table,
                           "step_metrics": _step_metrics(st, cfg)},
            "figures": {"fig4_9": ctrl, "fig4_10": cl, "fig4_11": steps_figure_data(st)}}


def best_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``best_achievable``.

    Parameters
    ----------
    cfg : RunConfig
        Unused.
    out : Mapping
        Stage results; reads ``out["best_achievable"]``.

    Returns
    -------
    dict
        ``{"best_achievable": {"gamma9", "J9_truth", "n_states_model"}}``.
    """
    b: BestAchievable = out["best_achievable"]
    return {"best_achievable": {"gamma9": b.gamma9, "J9_truth": b.J9_truth,
                                "n_states_model": b.n_states_model}}


def nominal_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``nominal`` (Table 5.1, steps, ratio to the best) and Fig. 5.1-5.5 data.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]``.
    out : Mapping
        Stage results; reads ``out["nominal"]`` and ``out["best_achievable"]``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    st: ControllerStage = out["nominal"]
    step = cfg.data["step"]["step_m"]
    nom = stage_summary(st)
    nom["rms_model_vs_twin_rel_step"] = {
        k: rms_step_difference(st.steps_model[k], st.steps_twin[k], step) for k in st.steps_model}
    best: BestAchievable = out["best_achievable"]
    k9_truth = nom["J_truth"]["K9_NP"]["J9"]  # None when K9_NP is unstable on the twin
    nom["step_metrics"] = _step_metrics(st, cfg)
    nom["best_achievable_J9_truth"] = best.J9_truth
    nom["J9_truth_K9_NP_over_best"] = (k9_truth / best.J9_truth
                                       if best.J9_truth and k9_truth is not None else None)
    ctrl, cl = response_figure_data(st)
    return {"nominal": nom,
            "figures": {"fig5_1": ctrl, "fig5_2": cl, "fig5_4_5_5": steps_figure_data(st)}}


def _export_nominal(st: ControllerStage) -> dict[str, control.StateSpace]:
    return {f"{k}_identified": K for k, K in st.controllers_discrete.items()}


def _export_fem(st: ControllerStage) -> dict[str, control.StateSpace]:
    # K_exp is exported by the nominal stage; the FEM K9 designs do not stabilize the sampled
    # FEM model (closed-loop spectral radius 1.02), which the export files state
    return {f"{k}_fem": K for k, K in st.controllers_discrete.items() if k != "K_exp"}


def _export_best(b: BestAchievable) -> dict[str, control.StateSpace]:
    return {"K9_best_twin": b.K9}


_GRADED = ("plant", "kexp", "experiment", "weights")

FEM_DESIGN = Stage(
    name="fem_design", version="4", label="K4_NP, K9_NP on the FEM model", thesis="Sec. 4.5.2",
    what="K4_NP (four-block, eq. 3.4) and K9_NP (nine-block inferential, eq. 3.12) on the FEM "
         "model, graded on the model, the twin's exact FRF and the twin",
    needs=_GRADED, config=("seed", "synthesis", "step"), compute=compute_fem_design,
    results=fem_results, report=fem_section, exports=_export_fem,
)

BEST = Stage(
    name="best_achievable", version="2", label="best achievable on the twin's own model",
    thesis="(not in the thesis)",
    what="K9 synthesized on the twin's full linear model: the best J9 achievable on the truth",
    needs=("plant", "weights"), config=("synthesis",), compute=compute_best, results=best_results,
    exports=_export_best,
)

NOMINAL = Stage(
    name="nominal", version="4", label="K4_NP, K9_NP on the identified model", thesis="Ch. 5",
    what="K4_NP, K9_NP on the identified model, Table 5.1 on model and truth, step responses on "
         "model and twin (Fig. 5.4, 5.5), compared with the best achievable J9 on the truth",
    needs=(*_GRADED, "identification"), config=("seed", "synthesis", "step"),
    compute=compute_nominal, results=nominal_results, report=nominal_section,
    exports=_export_nominal,
)
