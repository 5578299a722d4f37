"""Stage ``robust``: robust inferential control on the validated model set (thesis Ch. 7).

The stage chains two steps:

* the **synthesis**, model-based, which any plant supports: the library call
  :func:`~inferctl.robust.design_robust` designs ``K4_RP`` and ``K9_RP`` by skewed-mu D-K
  iteration (eq. (7.3)-(7.6)) on the model set of the ``validation`` stage (the identified
  model with the overbounds ``W_u``, ``W_z``, Sec. 6.3), grades every controller by ``J`` on
  the nominal model and ``J_WC`` on the sets (Table 7.1) and reduces the robust controllers
  (issue 9, item 7); :func:`~inferctl.robust.refine_worst_case` refines ``J_WC`` near its
  peaks; the controllers get well-conditioned realizations at the plant's rate
  (:func:`~inferctl.robust.balanced_realization`) and their step responses on the model
  (Fig. 7.3);
* the **grading on the truth** (:mod:`inferctl.pipeline.stage_robust_truth`), only when the
  plant has one (the twin): criteria on its exact FRF, stability, step runs (Fig. 7.4), the
  guarantee ``J(truth, K) <= J_WC(P, K)`` and the conservatism
  ``J_WC(P9, K9_RP) / J9(truth, K9_RP)`` (thesis 10.88 / 9.34 on its model).  On recorded data
  (``plant.truth is None``) these rows are left out with a note, never approximated.

This module only wires the configuration to those calls and converts the results to JSON.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import control

from inferctl.design.criteria import closed_loop_rz
from inferctl.design.evaluate import StepRun, step_run_from_response, to_sampling_time
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.nominal import step_responses
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config_sections import RobustSection, StepSection
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stage_robust_json import robust_results
from inferctl.pipeline.stage_robust_truth import NOMINAL_NAMES, RobustTruthGrading, grade_on_truth
from inferctl.report.export_status import export_stem
from inferctl.report.sections_robust import robust_section
from inferctl.robust import (
    DKOptions,
    RobustDesign,
    RobustOptions,
    balanced_realization,
    design_robust,
    refine_worst_case,
    robust_set_plants,
)
from inferctl.robust.set_steps import SetStepMetrics, set_step_metrics

__all__: list[str] = []


@dataclass(frozen=True, eq=False)
class RobustSynthesis:
    """The model-based part of the robust stage (any plant).

    Attributes
    ----------
    design : RobustDesign
        The library's result (controllers, D-K diagnostics, Table 7.1, reductions), with
        ``J_wc`` refined near its peaks (:func:`~inferctl.robust.refine_worst_case`).
    J_wc_grid : dict
        ``J_wc`` on the analysis grid alone, before the refinement.
    controllers_discrete : dict of str to control.StateSpace
        Every graded controller at the plant's rate (``K_exp``, ``K4_NP``, ``K9_NP`` from the
        ``nominal`` stage, the robust ones from :attr:`design`, well-conditioned realizations).
    steps_model : dict of StepRun
        Step responses of the robust controllers on the identified model (Fig. 7.3).
    omega_rad_s : ndarray
        Grid of the responses (rad/s): the FRF grid of the identification experiment.
    closed_loop_model, controller_frf : dict of FrequencyResponse
        ``r_z -> [z; y]`` on the model and the discrete controllers' responses (Fig. 7.1, 7.2),
        robust controllers.
    design_s : float
        Wall time of the design and the refinement (s).
    steps_set : dict of SetStepMetrics
        Worst ``z`` step metrics over the boundary sample of the validated set
        (:func:`~inferctl.robust.set_steps.set_step_metrics`), per controller.
    """

    design: RobustDesign
    J_wc_grid: dict[str, dict[str, float | None]]
    controllers_discrete: dict[str, control.StateSpace]
    steps_model: dict[str, StepRun]
    omega_rad_s: Any
    closed_loop_model: dict[str, FrequencyResponse]
    controller_frf: dict[str, FrequencyResponse]
    design_s: float
    steps_set: dict[str, SetStepMetrics]


@dataclass(frozen=True, eq=False)
class RobustStage:
    """Result of the robust stage.

    Attributes
    ----------
    synthesis : RobustSynthesis
        The designs and everything computed on the model and the model set.
    truth : RobustTruthGrading or None
        The grading on the twin's truth; ``None`` for a plant without truth (recorded data).
    """

    synthesis: RobustSynthesis
    truth: RobustTruthGrading | None


def robust_options(r: RobustSection) -> RobustOptions:
    """Options of :func:`~inferctl.robust.design_robust` from the ``[robust]`` section.

    Parameters
    ----------
    r : RobustSection
        The ``[robust]`` section (checked by :func:`~inferctl.pipeline.config.load_config`);
        the K-step has its own bisection tolerance ``kstep_gamma_rel_tol``.

    Returns
    -------
    RobustOptions
        D-K iteration bounds, D-scale order, analysis grid, reduction tolerance.
    """
    dk = DKOptions(max_iter=r.dk_max_iter, max_order=r.dscale_max_order,
                   fit_loss_tol=r.dscale_fit_loss_tol, rel_tol=r.dk_rel_tol,
                   max_stall=r.dk_max_stall, gamma_rel_tol=r.kstep_gamma_rel_tol,
                   kstep_suboptimal=r.kstep_suboptimal)
    return RobustOptions(dk=dk, n_freq=r.n_freq, dc_tracking=r.dc_tracking, reduce=r.reduce,
                         reduce_rel_tol=r.reduce_rel_tol)


def synthesize_robust(inp: StageInputs) -> RobustSynthesis:
    """Design ``K4_RP``, ``K9_RP`` on the validated set; grade them on the model and the set.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant`` (its ``plant.ts_s`` only), ``kexp``, ``experiment``, ``weights``,
        ``identification``, ``nominal``, ``validation``; reads ``[robust]`` and ``[step]``.

    Returns
    -------
    RobustSynthesis
        The designs, ``J`` and ``J_WC`` (Table 7.1), the controllers at the plant's rate and
        their responses on the model.
    """
    kx, w = inp.get(keys.KEXP).kexp, inp.get(keys.WEIGHTS)
    G = inp.get(keys.IDENTIFICATION).model
    nom = inp.get(keys.NOMINAL)
    val = inp.get(keys.VALIDATION).result
    ts = float(inp.get(keys.PLANT).plant.ts_s)
    t0 = time.perf_counter()
    rd = design_robust(G, kx.K_discrete, w, val.overbound_u.weight, val.overbound_z.weight,
                       robust_options(inp.section(RobustSection)),
                       nominal_shaped={Ctrl.K4_NP: nom.design.K4_s, Ctrl.K9_NP: nom.design.K9_s},
                       progress=lambda done, total: inp.progress(0.6 * done / total, 1.0))
    inp.progress(0.6, 1.0)
    J_wc_grid = {n: dict(v) for n, v in rd.J_wc.items()}
    plants = robust_set_plants(G, kx.K_discrete, w, val.overbound_u.weight,
                               val.overbound_z.weight)
    # J_WC refined at the peaks; certified over all frequencies, [lower, upper] (issue 16)
    if inp.section(RobustSection).certify:
        rd = refine_worst_case(rd, plants)
    else:
        rd = refine_worst_case(rd, plants, certify=())
    design_s = time.perf_counter() - t0
    inp.progress(0.8, 1.0)
    robust_model = dict(rd.controllers)
    # well-conditioned realizations (the library's are scaled up to ~1e9, see balanced_realization)
    robust_discrete = {k: balanced_realization(to_sampling_time(K, ts)) for k, K in robust_model.items()}
    s = inp.section(StepSection)
    sm = step_responses(G, robust_model, step_m=s.step_m, t_step_s=s.t_step_s, t_end_s=s.t_end_s,
                        ts_s=ts)
    om = inp.get(keys.EXPERIMENT).frf.plant.omega_rad_s
    cl = {k: FrequencyResponse.from_system(closed_loop_rz(G, K), om) for k, K in robust_model.items()}
    kf = {k: FrequencyResponse.from_system(K, om) for k, K in robust_discrete.items()}
    discrete = {**{k: nom.controllers_discrete[k] for k in NOMINAL_NAMES}, **robust_discrete}
    on_set = set_step_metrics(G, kx.K_discrete, w, val.overbound_u.weight, val.overbound_z.weight,
                              {k: Ks for k, Ks in rd.shaped.items() if not k.endswith("_dc")},
                              step_m=s.step_m, t_step_s=s.t_step_s, t_end_s=s.t_end_s)
    return RobustSynthesis(rd, J_wc_grid, discrete,
                           {k: step_run_from_response(v) for k, v in sm.items()}, om, cl, kf,
                           design_s, on_set)


def compute_robust(inp: StageInputs) -> RobustStage:
    """Run the synthesis on the validated set, then the grading on the truth if the plant has one.

    Parameters
    ----------
    inp : StageInputs
        As for :func:`synthesize_robust`; the grading reads ``plant.truth``, ``truth_dense``,
        the nominal stage's grading on the truth and the seed.

    Returns
    -------
    RobustStage
        The synthesis, and the grading on the twin (``None`` when ``plant.truth is None``).
    """
    syn = synthesize_robust(inp)
    truth = None
    p, nom = inp.get(keys.PLANT), inp.get(keys.NOMINAL)
    if p.truth is not None and p.truth_dense is not None and nom.truth is not None:
        robust = {k: K for k, K in syn.controllers_discrete.items() if k not in NOMINAL_NAMES}
        truth = grade_on_truth(inp, p.truth, p.truth_dense, nom.truth, robust, syn.omega_rad_s)
    inp.progress(1.0, 1.0)
    return RobustStage(syn, truth)


def _export_robust(st: RobustStage) -> dict[str, control.StateSpace]:
    return {export_stem(k, "robust"): K for k, K in st.synthesis.controllers_discrete.items() if "_RP" in k}


ROBUST = Stage(
    name="robust", version="3", label="K4_RP, K9_RP by skewed-mu D-K", thesis="Ch. 7, Table 7.1",
    what="K4_RP, K9_RP (and K9_RP_dc, reduced ones) by skewed-mu D-K iteration (eq. 7.6) on the "
         "validated model set, Table 7.1 (J on the model, J_WC on the sets); on the twin also graded "
         "on its exact FRF and runs (Fig. 7.3, 7.4), the guarantee J(truth) <= J_WC checked",
    needs=("plant", "kexp", "experiment", "weights", "identification", "nominal", "validation"),
    config=("robust", "step", "seed"),
    compute=compute_robust, results=robust_results, report=robust_section,
    exports=_export_robust,
)
