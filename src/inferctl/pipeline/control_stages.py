"""Controllers graded on the model and, with a truth, on it and the twin (Sec. 4.5.2, Ch. 5, Table 5.1).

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
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.nominal import NominalDesign, StepMetrics, design_nominal, step_responses
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.design.weights import Weights
from inferctl.experiment.truth import Truth
from inferctl.lti.frd import FrequencyResponse
from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure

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
class TruthGrading:
    """The nominal controllers graded on the truth (twin only: Table 5.1 truth columns, Fig. 5.5).

    Attributes
    ----------
    J_truth : dict
        ``{name: {"J4": ..., "J9": ...}}`` on the twin's exact FRF (dense grid, refined).
    stable_on_twin : dict
        ``{name: bool}``: closed-loop stability with the twin's exact linear model.
    steps_twin : dict of StepRun
        Step responses run on the twin (noise and nonlinearity included).
    J9_thesis_truth : dict
        With the tracking criterion: ``J9`` on the thesis's criterion (3.14) on the exact FRF;
        empty with the thesis criterion.
    """

    J_truth: dict[str, dict[str, float | None]]
    stable_on_twin: dict[str, bool]
    steps_twin: dict[str, StepRun]
    J9_thesis_truth: dict[str, float]


@dataclass(frozen=True, eq=False)
class ControllerStage:
    """Nominal controllers for one model, graded on the model and, with a truth, on it and the twin.

    Attributes
    ----------
    design : NominalDesign
        ``K4_NP``, ``K9_NP``, gammas and the J table on the model.
    J_model : dict
        The J table on the model, with the row ``K9_NP_dc`` added.
    dc_prefilter : float
        Static gain ``c`` of ``K9_NP_dc = [c K1, K2]`` (:func:`~inferctl.design.prefilter.dc_prefilter`).
    controllers_discrete : dict
        Controllers at the plant's rate (Tustin of continuous designs), incl. ``K_exp``.
    controllers_model : dict
        The same controllers in the model's time base.
    steps_model : dict of StepRun
        Step responses on the model.
    responses : ClosedLoopResponses
        Closed loops on the model (and the truth) and the controllers' FRFs (Fig. 4.9-4.10,
        5.1-5.2) on the experiment's grid.
    J9_thesis_model : dict
        With the tracking criterion: ``J9`` of every controller on the thesis's criterion (3.14)
        on the model (docs/tracking.md); empty with the thesis criterion.
    truth : TruthGrading or None
        The grading on the truth; ``None`` for a plant without truth.
    """

    design: NominalDesign
    J_model: dict[str, dict[str, float | None]]
    dc_prefilter: float
    controllers_discrete: dict[str, control.StateSpace]
    controllers_model: dict[str, control.StateSpace]
    steps_model: dict[str, StepRun]
    responses: ClosedLoopResponses
    J9_thesis_model: dict[str, float]
    truth: TruthGrading | None


def _thesis_on_model(G: control.StateSpace, design: NominalDesign, kexp: control.StateSpace,
                     weights: Weights) -> dict[str, float]:
    """``J9`` on the thesis's criterion (3.14) on the model (tracking designs only)."""
    if weights.tracking is None:
        return {}
    thesis = weights.with_tracking(None)
    return {Ctrl.K_EXP: J9(G, kexp, thesis).value,
            Ctrl.K4_NP: J9(G, None, thesis, K_s=design.K4_s).value,
            Ctrl.K9_NP: J9(G, None, thesis, K_s=design.K9_s).value}


def _controllers(G: control.StateSpace, design: NominalDesign, kexp: Mapping[str, control.StateSpace],
                 c: float, ts_s: float) -> tuple[dict[str, control.StateSpace],
                                                 dict[str, control.StateSpace]]:
    """Return the graded controllers in the model's time base and at the plant's rate."""
    K9dc = scale_reference(design.K9, c)
    model = {Ctrl.K_EXP: kexp["model"], Ctrl.K4_NP: design.K4, Ctrl.K9_NP: design.K9, Ctrl.K9_NP_DC: K9dc}
    discrete = {Ctrl.K_EXP: kexp["discrete"], Ctrl.K4_NP: to_sampling_time(design.K4, ts_s),
                Ctrl.K9_NP: to_sampling_time(design.K9, ts_s), Ctrl.K9_NP_DC: to_sampling_time(K9dc, ts_s)}
    return model, discrete


def _grade_on_truth(truth: Truth, truth_dense: FrequencyResponse,
                    discrete: Mapping[str, control.StateSpace], weights: Weights, step: StepSpec,
                    thesis_model: Mapping[str, float]) -> TruthGrading:
    """Stability, step runs and criteria of the controllers on the truth."""
    stable = {k: stable_on_twin(truth, K) for k, K in discrete.items()}
    on_twin = {k: step_on_twin(truth, K, step_m=step.step_m, t_step_s=step.t_step_s,
                               t_end_s=step.t_end_s, seed=step.seed, stable=stable[k])
               for k, K in discrete.items()}
    J_truth = criteria_on_frd(truth_dense, discrete, weights, truth.frf)
    on_truth: dict[str, float] = {}
    if weights.tracking is not None:
        graded = criteria_on_frd(truth_dense, {k: discrete[k] for k in thesis_model},
                                 weights.with_tracking(None), truth.frf)
        on_truth = {k: float(v["J9"]) for k, v in graded.items() if v["J9"] is not None}
    return TruthGrading(J_truth, stable, on_twin, on_truth)


def controller_stage(G: control.StateSpace, weights: Weights, ts_s: float,
                     truth: tuple[Truth, FrequencyResponse] | None,
                     kexp: Mapping[str, control.StateSpace], *,
                     gamma_rel_tol: float, step: StepSpec,
                     omega_rad_s: NDArray[np.float64]) -> ControllerStage:
    """Design ``K4_NP``, ``K9_NP`` on ``G``; grade them on the model and, given one, on the truth.

    Parameters
    ----------
    G : control.StateSpace
        Model ``u -> [z, y]`` (continuous FEM model or discrete identified model).
    weights : Weights
        Weights of Sec. 4.5.2 (``W1`` gain fixed from the measured FRF).
    ts_s : float
        Sampling time of the plant (s).
    truth : tuple or None
        ``(truth, exact FRF on a dense grid)`` of a plant with a truth (the twin), or ``None``.
    kexp : mapping
        ``{"model": K_exp in G's time base, "discrete": K_exp at the plant's rate}``.
    gamma_rel_tol : float
        Tolerance of the gamma bisection.
    step : StepSpec
        The step of Fig. 5.4/5.5.
    omega_rad_s : ndarray
        Grid (rad/s) of the frequency responses kept for the figures.

    Returns
    -------
    ControllerStage
        Designs, J tables, steps and responses; with a truth, its grading.
    """
    design = design_nominal(G, weights, gamma_rel_tol=gamma_rel_tol,
                            extra_controllers={Ctrl.K_EXP: kexp["model"]})
    c = dc_prefilter(G, design.K9)
    j9_dc = J9(G, None, weights, K_s=scale_reference(design.K9_s, c)).value
    J_model = {**design.J_table, Ctrl.K9_NP_DC: {"J4": None, "J9": j9_dc}}
    model, discrete = _controllers(G, design, kexp, c, ts_s)
    sm = step_responses(G, model, step_m=step.step_m, t_step_s=step.t_step_s,
                        t_end_s=step.t_end_s, ts_s=ts_s)
    steps_model = {k: step_run_from_response(v) for k, v in sm.items()}
    thesis_model = _thesis_on_model(G, design, kexp["model"], weights)
    graded = None if truth is None else _grade_on_truth(truth[0], truth[1], discrete, weights,
                                                         step, thesis_model)
    responses = closed_loop_responses(G, None if truth is None else truth[1], model, discrete,
                                      omega_rad_s)
    return ControllerStage(design, J_model, c, discrete, model, steps_model, responses,
                           thesis_model, graded)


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
        ratios on the truth are ``None`` for loops that are unstable on the twin.  Without
        truth: the model's columns, ``J``, and ``steps``, ``truth`` saying what is left out.
    """
    d = stage.design
    steps_model = {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y)}
                   for k, s in stage.steps_model.items()}
    orders = {k: int(K.nstates) for k, K in stage.controllers_discrete.items()}
    tr = stage.truth
    if tr is None:
        J = stage.J_model
        return {
            "gamma4": d.gamma4, "gamma9": d.gamma9, "J_model": J, "J": d.J_table,
            "dc_prefilter": stage.dc_prefilter,
            "ratio_model": float(J[Ctrl.K4_NP]["J9"] or np.nan) / float(J[Ctrl.K9_NP]["J9"] or np.nan),
            "ratio_model_dc": (float(J[Ctrl.K4_NP]["J9"] or np.nan)
                               / float(J[Ctrl.K9_NP_DC]["J9"] or np.nan)),
            "controller_orders": orders, "steps_model": steps_model,
            "steps": "predicted on the model (no plant to run a new controller on)",
            "truth": "left out: no exact FRF of the plant (recorded data)",
        }
    J_truth = _stable_only(tr.J_truth, tr.stable_on_twin)
    return {
        "gamma4": d.gamma4,
        "gamma9": d.gamma9,
        "J_model": stage.J_model,
        "dc_prefilter": stage.dc_prefilter,
        "ratio_model_dc": _ratio(stage.J_model, Ctrl.K4_NP, Ctrl.K9_NP_DC),
        "ratio_truth_dc": _ratio_if_stable(J_truth, Ctrl.K4_NP, Ctrl.K9_NP_DC),
        "J_truth": J_truth,
        "ratio_model": _ratio(d.J_table, Ctrl.K4_NP, Ctrl.K9_NP),
        "ratio_truth": _ratio_if_stable(J_truth, Ctrl.K4_NP, Ctrl.K9_NP),
        "stable_on_twin": tr.stable_on_twin,
        "J9_thesis_criterion": {"model": stage.J9_thesis_model, "truth": tr.J9_thesis_truth},
        "controller_orders": orders,
        "steps_model": steps_model,
        "steps_twin": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y),
                           "stable": s.stable} for k, s in tr.steps_twin.items()},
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
    ctrl = ControllerFigure(f, {name: (K.data[:, 0, 0], K.data[:, 0, 1]) if K.shape[1] == 2
                                else K.data[:, 0, 0] for name, K in r.controllers.items()})
    cl = ClosedLoopFigure(f, {name: (m.response(0, 0), m.response(1, 0)) for name, m in r.model.items()},
                          dict(r.truth_rz_z_mag))
    return ctrl.to_json(), cl.to_json()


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
    runs = {"model": {k: (v.z, v.y) for k, v in stage.steps_model.items()}}
    on_twin = {} if stage.truth is None else stage.truth.steps_twin
    twin = {k: (v.z, v.y) for k, v in on_twin.items() if v.stable and v.z.size == t.size}
    if twin:
        runs["twin"] = twin
    return StepFigure(t, runs).to_json()
