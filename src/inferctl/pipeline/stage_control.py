"""Stages ``fem_design`` (Sec. 4.5.2), ``best_achievable`` and ``nominal`` (Ch. 5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import control

from inferctl.design.best import BestAchievable, best_achievable
from inferctl.design.evaluate import rms_step_difference
from inferctl.design.names import ControllerName as Ctrl
from inferctl.errors import DataError
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import StepSection, SynthesisSection
from inferctl.pipeline.control_stages import (
    ControllerStage,
    StepSpec,
    controller_stage,
    response_figure_data,
    stage_summary,
    steps_figure_data,
)
from inferctl.pipeline.stage import ReportSection, Stage, StageInputs, report_by_truth
from inferctl.pipeline.stage_plant import PlantStage
from inferctl.pipeline.stages import seed_for
from inferctl.pipeline.summary_results import step_metrics_json
from inferctl.report.export_status import export_stem
from inferctl.report.sections_control import fem_section, nominal_section
from inferctl.report.sections_recorded import model_controller_section

__all__: list[str] = []


def _step_spec(inp: StageInputs) -> StepSpec:
    s = inp.section(StepSection)
    return StepSpec(s.step_m, s.t_step_s, s.t_end_s, seed_for(inp.cfg, "step_noise"))


def _graded(inp: StageInputs, G: control.StateSpace, K_exp_model: control.StateSpace) -> ControllerStage:
    """:func:`controller_stage` on ``G`` with the run's plant (its truth, if any), weights and step."""
    p: PlantStage = inp.get(keys.PLANT)
    kx = inp.get(keys.KEXP).kexp
    truth = None if p.truth is None or p.truth_dense is None else (p.truth, p.truth_dense)
    return controller_stage(
        G, inp.get(keys.WEIGHTS), float(p.plant.ts_s), truth,
        {"model": K_exp_model, "discrete": kx.K_discrete},
        gamma_rel_tol=inp.section(SynthesisSection).gamma_rel_tol, step=_step_spec(inp),
        omega_rad_s=inp.get(keys.EXPERIMENT).frf.plant.omega_rad_s)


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
    return _graded(inp, inp.get(keys.PLANT).fem.sys, inp.get(keys.KEXP).kexp.K_continuous)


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
    return _graded(inp, inp.get(keys.IDENTIFICATION).model, inp.get(keys.KEXP).kexp.K_discrete)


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
    p: PlantStage = inp.get(keys.PLANT)
    if p.truth is None or p.truth_dense is None:
        raise DataError("the best achievable design needs the plant's truth (its full linear "
                        "model): a truth-only stage, run on the twin")
    return best_achievable(p.truth.linear_model(), inp.get(keys.WEIGHTS), p.truth_dense,
                           evaluate=p.truth.frf,
                           gamma_rel_tol=inp.section(SynthesisSection).gamma_rel_tol)


def _step_metrics(st: ControllerStage, cfg: RunConfig) -> dict[str, Any]:
    """Step figures of z (:mod:`inferctl.design.step_metrics`) on the model and on the twin."""
    out = {"model": step_metrics_json(st.steps_model, cfg)}
    if st.truth is not None:
        out["twin"] = step_metrics_json(st.truth.steps_twin, cfg)
    return out


def fem_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``fem_design`` and the data of Fig. 4.9-4.11.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]`` (the step metrics).
    out : Mapping
        Stage results; reads ``keys.FEM_DESIGN.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    st: ControllerStage = keys.FEM_DESIGN.of(out)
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
        Stage results; reads ``keys.BEST_ACHIEVABLE.of(out)``.

    Returns
    -------
    dict
        ``{"best_achievable": {"gamma9", "J9_truth", "n_states_model"}}``.
    """
    b: BestAchievable = keys.BEST_ACHIEVABLE.of(out)
    return {"best_achievable": {"gamma9": b.gamma9, "J9_truth": b.J9_truth,
                                "n_states_model": b.n_states_model}}


def nominal_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``nominal`` (Table 5.1, steps, ratio to the best) and Fig. 5.1-5.5 data.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]``.
    out : Mapping
        Stage results; reads ``keys.NOMINAL.of(out)`` and ``keys.BEST_ACHIEVABLE.of(out)``.

    Returns
    -------
    dict
        Top-level results sections.
    """
    st: ControllerStage = keys.NOMINAL.of(out)
    ctrl, cl = response_figure_data(st)
    figures = {"fig5_1": ctrl, "fig5_2": cl, "fig5_4_5_5": steps_figure_data(st)}
    nom = stage_summary(st)
    if st.truth is None:  # no truth: the model's columns only, no best achievable
        return {"nominal": {**nom, "step_metrics": _step_metrics(st, cfg)}, "figures": figures}
    step = StepSection.of(cfg).step_m
    nom["rms_model_vs_twin_rel_step"] = {
        k: rms_step_difference(st.steps_model[k], st.truth.steps_twin[k], step)
        for k in st.steps_model}
    best: BestAchievable = keys.BEST_ACHIEVABLE.of(out)
    k9_truth = nom["J_truth"][Ctrl.K9_NP]["J9"]  # None when K9_NP is unstable on the twin
    nom["step_metrics"] = _step_metrics(st, cfg)
    nom["best_achievable_J9_truth"] = best.J9_truth
    nom["J9_truth_K9_NP_over_best"] = (k9_truth / best.J9_truth
                                       if best.J9_truth and k9_truth is not None else None)
    return {"nominal": nom, "figures": figures}


def _export_nominal(st: ControllerStage) -> dict[str, control.StateSpace]:
    return {export_stem(k, "nominal"): K for k, K in st.controllers_discrete.items()}


def _export_fem(st: ControllerStage) -> dict[str, control.StateSpace]:
    # K_exp is exported by the nominal stage; the FEM K9 designs do not stabilize the sampled
    # FEM model (closed-loop spectral radius 1.02), which the export files state
    return {export_stem(k, "fem"): K for k, K in st.controllers_discrete.items() if k != Ctrl.K_EXP}


def _export_best(b: BestAchievable) -> dict[str, control.StateSpace]:
    return {"K9_best_twin": b.K9}


def _model_only(stage: str, title: str, figs: tuple[str, str, str]) -> ReportSection:
    """Return the section of a design stage run without truth: graded on the model only."""
    return lambda r: model_controller_section(r, stage, title, figs)


_GRADED = ("plant", "kexp", "experiment", "weights")

FEM_DESIGN = Stage(
    name="fem_design", version="4", label="K4_NP, K9_NP on the FEM model", thesis="Sec. 4.5.2",
    what="K4_NP (four-block, eq. 3.4) and K9_NP (nine-block inferential, eq. 3.12) on the FEM "
         "model, graded on the model, the twin's exact FRF and the twin",
    needs=_GRADED, config=("seed", "synthesis", "step"), compute=compute_fem_design,
    results=fem_results, report=report_by_truth(
        fem_section, _model_only("fem_design", "K4_NP, K9_NP on the FEM model (Sec. 4.5.2)",
                                 ("fig4_9", "fig4_10", "fig4_11")),
        lambda r: "J_truth" in r["fem_design"]), exports=_export_fem,
)

BEST = Stage(
    name="best_achievable", version="2", label="best achievable on the twin's own model",
    thesis="(not in the thesis)",
    what="K9 synthesized on the twin's full linear model: the best J9 achievable on the truth",
    needs=("plant", "weights"), config=("synthesis",), compute=compute_best, results=best_results,
    exports=_export_best, truth_only=True,
)

NOMINAL = Stage(
    name="nominal", version="4", label="K4_NP, K9_NP on the identified model", thesis="Ch. 5",
    what="K4_NP, K9_NP on the identified model, Table 5.1 on model and truth, step responses on "
         "model and twin (Fig. 5.4, 5.5), compared with the best achievable J9 on the truth",
    needs=(*_GRADED, "identification"), config=("seed", "synthesis", "step"),
    compute=compute_nominal, results=nominal_results, report=report_by_truth(
        nominal_section, _model_only("nominal", "Nominal controllers for the identified model (Ch. 5)",
                                     ("fig5_1", "fig5_2", "fig5_4_5_5")),
        lambda r: "J_truth" in r["nominal"]),
    exports=_export_nominal,
)
