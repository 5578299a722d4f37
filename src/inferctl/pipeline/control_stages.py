"""Controller stages: nominal H-infinity designs, J tables on model and truth, twin step responses.

Thesis Sec. 4.5.2 ("Controller synthesis simulation", on the engineer's FEM model) and Ch. 5
(on the identified model), with what the thesis could not do: every controller is also
graded on the twin's exact FRF and run on the twin.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, cast

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design.criteria import J4, J9
from inferctl.design.nominal import NominalDesign, StepMetrics, design_nominal, step_metrics, step_responses
from inferctl.design.weights import Weights, discretize
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import is_stable
from inferctl.lti.timebase import Continuous, timebase_of
from inferctl.plant.twin import DigitalTwin


@dataclass(frozen=True, eq=False)
class StepRun:
    """A step of ``r_z`` (Fig. 5.4/5.5) simulated on a model or run on the twin.

    ``stable`` is False (and the arrays empty) when the loop is unstable on that plant.
    """

    t_s: NDArray[np.float64]
    r_z: NDArray[np.float64]
    z: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    metrics_z: StepMetrics | None
    metrics_y: StepMetrics | None
    stable: bool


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
        Static gain ``c`` on the reference column of ``K9_NP`` that gives ``z = r_z`` at DC on
        the model (``K9_NP_dc = [c K1, K2]``), see :func:`dc_prefilter`.
    controllers_discrete : dict
        Controllers at the twin's rate (Tustin of continuous designs), incl. ``K_exp``.
    controllers_model : dict
        The same controllers in the model's time base.
    J_truth : dict
        ``{name: {"J4": ..., "J9": ...}}`` on the twin's exact FRF (dense grid).
    stable_on_twin : dict
        ``{name: bool}``: closed-loop stability with the twin's exact linear model.
    steps_model, steps_twin : dict of StepRun
        Step responses on the model and on the twin (noise and nonlinearity included).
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


def truth_grid_rad_s(twin: DigitalTwin, n: int = 2000) -> NDArray[np.float64]:
    """Dense log grid 0.5 Hz .. 0.999 Nyquist (rad/s) for criteria on the twin's exact FRF."""
    return 2 * np.pi * np.logspace(np.log10(0.5), np.log10(0.999 * twin.fs_hz / 2), n)


def to_twin_rate(K: control.StateSpace, ts_s: float) -> control.StateSpace:
    """Return the controller at the twin's sampling time (Tustin of a continuous one, else as is)."""
    if isinstance(timebase_of(K), Continuous):
        Kd = discretize(K, ts_s)
        Kd = control.ss(Kd)
        return control.ss(Kd.A, Kd.B, Kd.C, Kd.D, ts_s, inputs=K.input_labels,
                          outputs=K.output_labels)
    return K


def refined_criterion(
    criterion: Any, truth: FrequencyResponse, evaluate: Any, *, n_peaks: int = 3, n_fine: int = 48
) -> float:
    """Refine a grid criterion near its peaks where the plant can be evaluated anywhere.

    ``criterion(G_frd)`` returns the per-frequency ``sigma_max`` of a criterion on a
    frequency response; ``evaluate(omega_rad_s)`` gives the plant's response at any frequency
    (the twin's exact FRF).  Around the ``n_peaks`` largest local maxima of the coarse grid the
    criterion is evaluated again on ``n_fine`` log-spaced points between the neighbouring grid
    frequencies, so a lightly damped peak between two grid points is not missed.  Measured
    data allow no such refinement; there the grid maximum is the answer.
    """
    sig = criterion(truth)
    om = truth.omega_rad_s
    inner = np.flatnonzero((sig[1:-1] >= sig[:-2]) & (sig[1:-1] >= sig[2:])) + 1
    peaks = inner[np.argsort(sig[inner])[::-1][:n_peaks]] if inner.size else np.array([int(np.argmax(sig))])
    best = float(np.max(sig))
    for k in peaks:
        lo, hi = om[max(k - 1, 0)], om[min(k + 1, om.size - 1)]
        fine = np.geomspace(lo, hi, n_fine)
        best = max(best, float(np.max(criterion(evaluate(fine)))))
    return best


def j_on_truth(truth: FrequencyResponse, controllers: Mapping[str, control.StateSpace],
               weights: Weights, evaluate: Any = None) -> dict[str, dict[str, float | None]]:
    """J4 and J9 of each (discrete) controller on the twin's exact FRF (eq. 3.5, 3.14 on data).

    With ``evaluate`` (the twin's exact FRF as a function of rad/s), the values are refined
    near the peaks (:func:`refined_criterion`).
    """
    out: dict[str, dict[str, float | None]] = {}
    for name, K in controllers.items():
        def c9(G: FrequencyResponse, K: control.StateSpace = K) -> NDArray[np.float64]:
            return J9(G, K, weights).sigma_max

        def c4(G: FrequencyResponse, K: control.StateSpace = K) -> NDArray[np.float64]:
            return J4(G, K, weights).sigma_max

        if evaluate is None:
            j9, j4 = float(np.max(c9(truth))), float(np.max(c4(truth))) if K.ninputs == 1 else None
        else:
            j9 = refined_criterion(c9, truth, evaluate)
            j4 = refined_criterion(c4, truth, evaluate) if K.ninputs == 1 else None
        out[name] = {"J4": j4, "J9": j9}
    return out


def stable_on_twin(twin: DigitalTwin, K: control.StateSpace) -> bool:
    """Return True if ``K`` stabilizes the twin's exact linear model (Def. 3.1)."""
    return is_stable(twin.linear_closed_loop(K))


def step_on_twin(twin: DigitalTwin, K: control.StateSpace, *, step_m: float, t_step_s: float,
                 t_end_s: float, seed: int, stable: bool | None = None) -> StepRun:
    """Step of ``r_z`` on the twin (Fig. 5.5); an unstable loop is reported, not simulated.

    ``stable`` is the result of :func:`stable_on_twin` when the caller has it already.
    """
    if stable is None:
        stable = stable_on_twin(twin, K)
    if not stable:
        e = np.empty(0)
        return StepRun(e, e, e, e, e, None, None, stable=False)
    n = round(t_end_s / twin.ts_s) + 1
    t = np.asarray(np.arange(n) * twin.ts_s, dtype=float)
    r = np.where(t >= t_step_s - 1e-12, step_m, 0.0)
    if K.ninputs == 1:
        rec = twin.run_closed_loop(K, r_y=r, seed=seed)
    else:
        rec = twin.run_closed_loop(K, r_z=r, seed=seed)
    mz = step_metrics(t, rec.z, step_m=step_m, t_step_s=t_step_s)
    my = step_metrics(t, rec.y, step_m=step_m, t_step_s=t_step_s)
    return StepRun(t, r, rec.z, rec.y, rec.u, mz, my, stable=True)


def controller_stage(
    G: control.StateSpace,
    weights: Weights,
    twin: DigitalTwin,
    truth: FrequencyResponse,
    kexp: Mapping[str, control.StateSpace],
    *,
    gamma_rel_tol: float,
    step: Mapping[str, float],
    seed: int,
) -> ControllerStage:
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
    step : mapping
        ``step_m``, ``t_step_s``, ``t_end_s``.
    seed : int
        Noise seed of the twin runs.
    """
    design = design_nominal(G, weights, gamma_rel_tol=gamma_rel_tol,
                            extra_controllers={"K_exp": kexp["model"]})
    ts = twin.ts_s
    c = dc_prefilter(G, design.K9)
    K9dc = _scale_reference(design.K9, c)
    J_model = {**design.J_table,
               "K9_NP_dc": {"J4": None,
                            "J9": J9(G, None, weights, K_s=_scale_reference(design.K9_s, c)).value}}
    discrete = {
        "K_exp": kexp["discrete"],
        "K4_NP": to_twin_rate(design.K4, ts),
        "K9_NP": to_twin_rate(design.K9, ts),
        "K9_NP_dc": to_twin_rate(K9dc, ts),
    }
    model_ctrl = {"K_exp": kexp["model"], "K4_NP": design.K4, "K9_NP": design.K9,
                  "K9_NP_dc": K9dc}
    sm = step_responses(G, model_ctrl, step_m=step["step_m"], t_step_s=step["t_step_s"],
                        t_end_s=step["t_end_s"], ts_s=ts)
    steps_model = {
        k: StepRun(v.t_s, v.r_z, v.z, v.y, v.u, v.metrics_z, v.metrics_y, stable=True)
        for k, v in sm.items()
    }
    stable = {k: stable_on_twin(twin, K) for k, K in discrete.items()}
    steps_twin = {
        k: step_on_twin(twin, K, step_m=step["step_m"], t_step_s=step["t_step_s"],
                        t_end_s=step["t_end_s"], seed=seed, stable=stable[k])
        for k, K in discrete.items()
    }
    return ControllerStage(design, J_model, c, discrete, model_ctrl,
                           j_on_truth(truth, discrete, weights, twin.frf), stable, steps_model,
                           steps_twin)


def dc_prefilter(G: control.StateSpace, K9: control.StateSpace) -> float:
    """Return the static gain on ``K1`` that makes the model's DC gain ``r_z -> z`` one.

    The nine-block criterion (3.14) does not force static tracking of ``z``: at DC the
    ``r_z`` column of (3.13) is ``[beta2 beta1 (rho - 1); beta1 rho; 0]`` with
    ``rho = K1(0)/K2(0)`` (for ``Gz(0) = Gy(0)``), whose norm is least at
    ``rho = beta2^2 / (1 + beta2^2)`` (0.61 for beta2 = 1.25), and the H-infinity optimum,
    whose peak lies elsewhere, leaves ``rho`` free.  The thesis asks for tracking below the
    bandwidth (Sec. 4.5.2: ``Tr`` is one there), so the report also grades
    ``K9_NP_dc = [c K1, K2]`` with ``c = 1 / T_{r_z z}(0)``.
    """
    from inferctl.design.criteria import closed_loop_rz

    cl = cast(control.StateSpace, closed_loop_rz(G, K9))  # a model G gives a state-space loop
    tb = timebase_of(cl)
    dc = complex(np.asarray(cl(tb.point(0.0) if not isinstance(tb, Continuous) else 0.0))[0, 0])
    return float(1.0 / dc.real) if abs(dc.real) > 1e-12 else 1.0


def _scale_reference(K: control.StateSpace, c: float) -> control.StateSpace:
    S = np.diag([c, 1.0])
    return control.ss(K.A, np.asarray(K.B) @ S, K.C, np.asarray(K.D) @ S, K.dt,
                      inputs=K.input_labels, outputs=K.output_labels)


def rms_step_difference(a: StepRun, b: StepRun, step_m: float) -> dict[str, float | None]:
    """RMS difference of z and y between two step runs, relative to the step size (Fig. 5.4 vs 5.5)."""
    if not (a.stable and b.stable) or a.z.size != b.z.size:
        return {"z": None, "y": None}
    return {
        "z": float(np.sqrt(np.mean((a.z - b.z) ** 2)) / step_m),
        "y": float(np.sqrt(np.mean((a.y - b.y) ** 2)) / step_m),
    }


def _ratio(table: Mapping[str, Mapping[str, float | None]], num: str, den: str) -> float:
    """``J9(num) / J9(den)`` from a J table (both entries are always computed)."""
    a, b = table[num]["J9"], table[den]["J9"]
    if a is None or b is None:
        raise ValueError(f"J9 missing for {num} or {den}")
    return float(a) / float(b)


def stage_summary(stage: ControllerStage) -> dict[str, Any]:
    """JSON view of a controller stage (J tables, gammas, stability, step metrics)."""

    def metrics(m: StepMetrics | None) -> dict[str, float] | None:
        if m is None:
            return None
        return {"overshoot_pct": m.overshoot_pct, "settling_time_s": m.settling_time_s,
                "final_m": m.final_m}

    d = stage.design
    return {
        "gamma4": d.gamma4,
        "gamma9": d.gamma9,
        "J_model": stage.J_model,
        "dc_prefilter": stage.dc_prefilter,
        "ratio_model_dc": _ratio(stage.J_model, "K4_NP", "K9_NP_dc"),
        "ratio_truth_dc": _ratio(stage.J_truth, "K4_NP", "K9_NP_dc"),
        "J_truth": stage.J_truth,
        "ratio_model": _ratio(d.J_table, "K4_NP", "K9_NP"),
        "ratio_truth": _ratio(stage.J_truth, "K4_NP", "K9_NP"),
        "stable_on_twin": stage.stable_on_twin,
        "controller_orders": {k: int(K.nstates) for k, K in stage.controllers_discrete.items()},
        "steps_model": {k: {"z": metrics(s.metrics_z), "y": metrics(s.metrics_y)}
                        for k, s in stage.steps_model.items()},
        "steps_twin": {k: {"z": metrics(s.metrics_z), "y": metrics(s.metrics_y),
                           "stable": s.stable} for k, s in stage.steps_twin.items()},
    }


@dataclass(frozen=True, eq=False)
class BestAchievable:
    """Nine-block synthesis on the twin's own exact linear model: the best ``J9`` on the truth.

    The thesis could not compute this; it tells how close the controller designed on the
    identified model comes to what is achievable on the real plant.
    """

    K9: control.StateSpace
    gamma9: float
    J9_truth: float
    n_states_model: int


def best_achievable(twin: DigitalTwin, weights: Weights, truth: FrequencyResponse, *,
                    gamma_rel_tol: float) -> BestAchievable:
    """Synthesize ``K9`` on :meth:`DigitalTwin.linear_model` and grade it on the truth FRF."""
    from inferctl.design.hinfsyn import hinfsyn
    from inferctl.design.problems import final_controller, nine_block_plant

    G = twin.linear_model()
    res = hinfsyn(nine_block_plant(G, weights), gamma_rel_tol=gamma_rel_tol)
    K9 = final_controller(res.controller, weights, timebase_of(G))
    K9 = control.ss(K9.A, K9.B, K9.C, K9.D, K9.dt, inputs=["r_z", "e_y"], outputs=["u_c"])
    j9 = j_on_truth(truth, {"K9": K9}, weights, twin.frf)["K9"]["J9"]
    return BestAchievable(K9, float(res.gamma), float(j9 if j9 is not None else np.inf),
                          int(G.nstates))
