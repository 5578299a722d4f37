"""Stage ``robust``: robust inferential control on the validated model set (thesis Ch. 7).

The library call :func:`~inferctl.robust.design_robust` designs ``K4_RP`` and ``K9_RP`` by
skewed-mu D-K iteration (eq. (7.3)-(7.6)) on the model set of the ``validation`` stage (the
identified model with the overbounds ``W_u``, ``W_z``, Sec. 6.3), grades every controller by
``J`` on the nominal model and ``J_WC`` on the sets (Table 7.1) and reduces the robust
controllers (issue 9, item 7).  This module adds what only the twin can give: the criteria on
the twin's exact FRF, stability on the twin, the step responses on the model and on the twin
(Fig. 7.3, 7.4), and the guarantee ``J(truth, K) <= J_WC(P, K)`` for every controller with a
finite ``J_WC`` (Sec. 7.2: the true system is in the set, so its performance is bounded by the
worst case); the conservatism ``J_WC(P9, K9_RP) / J9(truth, K9_RP)`` (thesis 10.88 / 9.34 on
its model).  It only wires the configuration to those calls and converts the results to JSON.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg

from inferctl.design.evaluate import (
    ClosedLoopResponses,
    StepRun,
    closed_loop_responses,
    criteria_on_frd,
    rms_step_difference,
    stable_on_twin,
    step_on_twin,
    step_run_from_response,
    to_sampling_time,
)
from inferctl.design.nominal import StepMetrics, step_responses
from inferctl.design.problems import as_controller_12, shaped_controller
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.control_stages import ControllerStage
from inferctl.pipeline.stage import Stage, StageInputs
from inferctl.pipeline.stages import seed_for
from inferctl.report.sections_robust import robust_section
from inferctl.robust import (
    BlockStructure,
    DKInfo,
    DKOptions,
    RobustDesign,
    RobustOptions,
    design_robust,
    robust_four_block_plant,
    robust_nine_block_plant,
    worst_case_performance,
)
from inferctl.validate.interconnect import uncertain_plant_weighted
from inferctl.validate.youla import dual_youla_identified

__all__ = ["ROBUST", "RobustStage", "balanced_realization", "compute_robust", "guarantee_table",
           "refine_worst_case", "robust_options", "robust_results"]

#: Controllers graded in the robust stage that come from the ``nominal`` stage.
NOMINAL_NAMES = ("K_exp", "K4_NP", "K9_NP")
#: The nine-block criterion's name per model set.
_CRIT = {"P4": "J4", "P9": "J9"}


@dataclass(frozen=True, eq=False)
class RobustStage:
    """Result of the robust stage.

    Attributes
    ----------
    design : RobustDesign
        The library's result (controllers, D-K diagnostics, Table 7.1, reductions), with
        ``J_wc`` refined near its peaks (:func:`refine_worst_case`).
    J_wc_grid : dict
        ``J_wc`` on the analysis grid alone, before the refinement.
    controllers_discrete : dict of str to control.StateSpace
        Every graded controller at the twin's rate (``K_exp``, ``K4_NP``, ``K9_NP`` from the
        ``nominal`` stage, the robust ones from :attr:`design`).
    J_truth : dict
        ``{name: {"J4": ..., "J9": ...}}`` on the twin's exact FRF (dense grid, refined).
    stable_on_twin : dict of str to bool
        Closed-loop stability with the twin's exact linear model.
    steps_model, steps_twin : dict of StepRun
        Step responses of the robust controllers on the model and on the twin (Fig. 7.3, 7.4).
    twin_run_errors : dict of str to str
        Controllers whose step run on the twin diverged, with the reason.
    responses : ClosedLoopResponses
        Closed loops and controller FRFs of the robust controllers (Fig. 7.1, 7.2).
    design_s, grading_s : float
        Wall time of :func:`design_robust` and of the grading on the twin (s).
    """

    design: RobustDesign
    J_wc_grid: dict[str, dict[str, float | None]]
    controllers_discrete: dict[str, control.StateSpace]
    J_truth: dict[str, dict[str, float | None]]
    stable_on_twin: dict[str, bool]
    steps_model: dict[str, StepRun]
    steps_twin: dict[str, StepRun]
    twin_run_errors: dict[str, str]
    responses: ClosedLoopResponses
    design_s: float
    grading_s: float


def robust_options(cfg: RunConfig) -> RobustOptions:
    """Options of :func:`~inferctl.robust.design_robust` from the ``[robust]`` section.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[robust]`` (checked by :func:`~inferctl.pipeline.config.load_config`); the
        K-step has its own bisection tolerance ``kstep_gamma_rel_tol``.

    Returns
    -------
    RobustOptions
        D-K iteration bounds, D-scale order, analysis grid, reduction tolerance.
    """
    r = cfg.section("robust")
    dk = DKOptions(max_iter=int(r["dk_max_iter"]), max_order=int(r["dscale_max_order"]),
                   rel_tol=float(r["dk_rel_tol"]), max_stall=int(r["dk_max_stall"]),
                   gamma_rel_tol=float(r["kstep_gamma_rel_tol"]))
    return RobustOptions(dk=dk, n_freq=int(r["n_freq"]), dc_tracking=bool(r["dc_tracking"]),
                         reduce=bool(r["reduce"]), reduce_rel_tol=float(r["reduce_rel_tol"]))


def balanced_realization(K: control.StateSpace) -> control.StateSpace:
    """Rescale the states of ``K`` so that its realization is well conditioned (same transfer function).

    The D-K controllers come out of the scaled-plant synthesis with input and output matrices
    up to ~1e9 (plant, weights and D-scales absorbed); run sample by sample on the twin
    (real Schur form, double precision) such a realization diverges although the closed loop
    is stable.  A diagonal similarity ``T`` from the Parlett-Reinsch balancing of the system
    matrix ``[[A, B], [C, 0]]`` (:func:`scipy.linalg.matrix_balance`, states only) gives
    ``(T^-1 A T, T^-1 B, C T, D)``.

    Parameters
    ----------
    K : control.StateSpace
        Controller (any time base).

    Returns
    -------
    control.StateSpace
        The same controller, states rescaled; input/output labels kept.
    """
    n, m, p = K.nstates, K.ninputs, K.noutputs
    if n == 0:
        return K
    q = max(m, p)
    M = np.zeros((n + q, n + q))
    M[:n, :n], M[:n, n:n + m], M[n:n + p, :n] = K.A, K.B, K.C
    _, (scale, _perm) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    t = np.asarray(scale[:n], dtype=float)
    return control.ss(K.A * t[None, :] / t[:, None], K.B / t[:, None], K.C * t[None, :], K.D, K.dt,
                      inputs=K.input_labels, outputs=K.output_labels)


def _structures(inp: StageInputs) -> dict[str, tuple[Any, BlockStructure]]:
    """Build the robust plants and block structures as :func:`design_robust` does."""
    w, v = inp.up["weights"], inp.up["validation"].result
    dy = dual_youla_identified(inp.up["identification"].model,
                               shaped_controller(inp.up["kexp"].kexp.K_discrete, w), w)
    Q = uncertain_plant_weighted(dy, v.overbound_z.weight, v.overbound_u.weight)
    return {"K4_RP": robust_four_block_plant(Q, w), "K9_RP": robust_nine_block_plant(Q, w)}


def refine_worst_case(inp: StageInputs, rd: RobustDesign, *, n_peaks: int = 3,
                      n_fine: int = 16) -> RobustDesign:
    """Refine every finite ``J_WC`` near the peaks of its skewed-mu curve (as :func:`refined_criterion`).

    ``J_WC`` is the peak of the skewed-mu upper bound over a grid; a lightly damped peak
    between two grid points is missed (on the default grid ``J_WC(P9, K9_NP)`` moved from 7.1 to
    8.8 between 120 and 150 points).  Around the ``n_peaks`` largest local maxima the bound is
    evaluated again on ``n_fine`` log-spaced points between the neighbouring grid frequencies;
    the value never decreases.  Each refined value is an upper bound on the worst case at
    more frequencies, which is what the guarantee against the twin needs.

    Parameters
    ----------
    inp : StageInputs
        As for :func:`compute_robust`.
    rd : RobustDesign
        The graded design.
    n_peaks, n_fine : int
        Local maxima refined, points per refined interval.

    Returns
    -------
    RobustDesign
        ``rd`` with the refined ``J_wc`` (the curves in ``worst_case`` stay on the grid).
    """
    built = _structures(inp)
    plants = {"P4": built["K4_RP"], "P9": built["K9_RP"]}
    J_wc = {n: dict(v) for n, v in rd.J_wc.items()}
    for name, sets in rd.worst_case.items():
        for pset, w in sets.items():
            if w is None or not math.isfinite(w.value):
                continue
            P, st = plants[pset]
            Ks = rd.shaped[name]
            K = as_controller_12(Ks, Ks.dt) if pset == "P9" else Ks
            sig, om = np.asarray(w.upper_curve, dtype=float), np.asarray(w.omega_rad_s, dtype=float)
            inner = np.flatnonzero((sig[1:-1] >= sig[:-2]) & (sig[1:-1] >= sig[2:])) + 1
            top = np.argsort(np.where(np.isfinite(sig), sig, -np.inf))[::-1][:1]
            peaks = np.unique(np.concatenate([inner[np.argsort(sig[inner])[::-1][:n_peaks]], top]))
            fine = np.concatenate([np.geomspace(om[max(k - 1, 0)], om[min(k + 1, om.size - 1)],
                                                n_fine) for k in peaks])
            J_wc[name][pset] = max(w.value, worst_case_performance(P, K, st, np.unique(fine)).value)
    return dataclasses.replace(rd, J_wc=J_wc)


def _steps(inp: StageInputs, model: Mapping[str, control.StateSpace],
           discrete: Mapping[str, control.StateSpace], stable: Mapping[str, bool]
           ) -> tuple[dict[str, StepRun], dict[str, StepRun], dict[str, str]]:
    """Step of ``r_z`` on the identified model (simulated) and on the twin (run, if stable).

    A twin run that diverges is reported in the third return value (name: reason), not raised.
    """
    s = inp.cfg.section("step")
    twin = inp.up["plant"].twin
    G = inp.up["identification"].model
    sm = step_responses(G, model, step_m=s["step_m"], t_step_s=s["t_step_s"],
                        t_end_s=s["t_end_s"], ts_s=twin.ts_s)
    on_model = {k: step_run_from_response(v) for k, v in sm.items()}
    on_twin: dict[str, StepRun] = {}
    errors: dict[str, str] = {}
    for k, K in discrete.items():
        try:
            on_twin[k] = step_on_twin(twin, K, step_m=s["step_m"], t_step_s=s["t_step_s"],
                                      t_end_s=s["t_end_s"], seed=seed_for(inp.cfg, "step_noise"),
                                      stable=stable[k])
        except (ZeroDivisionError, FloatingPointError, OverflowError, ValueError) as exc:
            # the compiled twin kernel (fastmath) raises on a non-finite state: the run diverged
            e = np.empty(0)
            on_twin[k] = StepRun(e, e, e, e, e, None, None, stable=False)
            errors[k] = (f"the step run on the (nonlinear) twin diverged ({type(exc).__name__}) "
                         "although the linear closed loop with the twin's exact model is stable")
    return on_model, on_twin, errors


def compute_robust(inp: StageInputs) -> RobustStage:
    """Design ``K4_RP``, ``K9_RP`` on the validated set and grade every controller on the twin.

    Parameters
    ----------
    inp : StageInputs
        Needs ``plant``, ``kexp``, ``experiment``, ``weights``, ``identification``,
        ``nominal``, ``validation``; reads ``[robust]``, ``[step]`` and the seed.

    Returns
    -------
    RobustStage
        The design and its grading on the twin.
    """
    p, kx, w = inp.up["plant"], inp.up["kexp"].kexp, inp.up["weights"]
    G = inp.up["identification"].model
    nom: ControllerStage = inp.up["nominal"]
    val = inp.up["validation"].result
    t0 = time.perf_counter()
    rd = design_robust(G, kx.K_discrete, w, val.overbound_u.weight, val.overbound_z.weight,
                       robust_options(inp.cfg),
                       nominal_shaped={"K4_NP": nom.design.K4_s, "K9_NP": nom.design.K9_s})
    inp.progress(0.6, 1.0)
    J_wc_grid = {n: dict(v) for n, v in rd.J_wc.items()}
    rd = refine_worst_case(inp, rd)
    t1 = time.perf_counter()
    inp.progress(0.8, 1.0)
    twin = p.twin
    robust_model = dict(rd.controllers)
    # well-conditioned realizations (the library's are scaled up to ~1e9, see balanced_realization)
    robust_discrete = {k: balanced_realization(to_sampling_time(K, twin.ts_s))
                       for k, K in robust_model.items()}
    stable = {k: stable_on_twin(twin, K) for k, K in robust_discrete.items()}
    J_truth = {**{k: nom.J_truth[k] for k in NOMINAL_NAMES},
               **criteria_on_frd(p.truth_dense, robust_discrete, w, twin.frf)}
    stable_all = {**{k: nom.stable_on_twin[k] for k in NOMINAL_NAMES}, **stable}
    steps_model, steps_twin, twin_errors = _steps(inp, robust_model, robust_discrete, stable)
    responses = closed_loop_responses(G, p.truth_dense, robust_model, robust_discrete,
                                      inp.up["experiment"].frf.plant.omega_rad_s)
    discrete = {**{k: nom.controllers_discrete[k] for k in NOMINAL_NAMES}, **robust_discrete}
    inp.progress(1.0, 1.0)
    return RobustStage(rd, J_wc_grid, discrete, J_truth, stable_all, steps_model, steps_twin,
                       twin_errors, responses, t1 - t0, time.perf_counter() - t1)


def _num(x: float | None) -> float | None:
    return None if x is None else float(x)


def guarantee_table(st: RobustStage) -> dict[str, dict[str, Any]]:
    """Check the guarantee of Sec. 7.2 on the twin: ``J(truth, K) <= J_WC(P, K)``.

    For every controller and model set (``P4`` with ``J4``, ``P9`` with ``J9``) with a finite
    ``J_WC``: the twin must be stabilized and its criterion must not exceed the worst case.

    Parameters
    ----------
    st : RobustStage
        The graded design.

    Returns
    -------
    dict
        ``{name: {"stable_on_truth", "J_truth", "J_wc", "holds", "slack", "slack_rel",
        "applies", "P4": {...} or None}}``; the top-level fields are those of ``P9``; ``slack``
        is ``J_wc - J_truth`` and ``slack_rel`` is ``J_wc / J_truth - 1``; ``applies`` is
        False where ``J_WC`` is infinite (no guarantee is given, ``holds`` is None).
    """
    out: dict[str, dict[str, Any]] = {}
    for name, wc in st.design.J_wc.items():
        stable = bool(st.stable_on_twin.get(name, False))
        per: dict[str, dict[str, Any] | None] = {}
        for pset, crit in _CRIT.items():
            jwc = _num(wc.get(pset))
            jt = _num(st.J_truth.get(name, {}).get(crit))
            if jwc is None:
                per[pset] = None
                continue
            applies = math.isfinite(jwc)
            holds = (stable and jt is not None and jt <= jwc) if applies else None
            slack = jwc - jt if applies and jt is not None and stable else None
            rel = jwc / jt - 1 if slack is not None and jt else None
            per[pset] = {"stable_on_truth": stable, "J_truth": jt if stable else None,
                         "J_wc": jwc, "applies": applies, "holds": holds, "slack": slack,
                         "slack_rel": rel}
        main = per["P9"] or {}
        out[name] = {**main, "P4": per.get("P4")}
    return out


def _failures(g: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Warnings for every controller and set whose guarantee fails (the truth escaped the set)."""
    msgs = []
    for name, row in g.items():
        for pset, r in (("P9", row), ("P4", row.get("P4"))):
            if r and r.get("applies") and not r.get("holds"):
                why = ("not stable on the twin" if not r["stable_on_truth"] else
                       f"{_CRIT[pset]}(truth) = {r['J_truth']:.4g} > J_WC({pset}) = {r['J_wc']:.4g}")
                msgs.append(f"GUARANTEE FAILS for {name} on {pset}: {why}; the twin is not in the "
                            "validated model set (or the J_WC grid missed its peak)")
    return msgs


def _dk_json(d: DKInfo) -> dict[str, Any]:
    return {"iterations": len(d.iterations), "best_iteration": d.best_iteration,
            "mu_peak_per_iteration": [it.mu_peak for it in d.iterations],
            "rs_peak_per_iteration": [it.rs_peak for it in d.iterations],
            "best_peak_per_iteration": list(d.best_peaks),
            "gamma_per_iteration": [it.gamma for it in d.iterations],
            "alpha_per_iteration": [it.alpha for it in d.iterations],
            "controller_order_per_iteration": [it.controller_order for it in d.iterations],
            "dscale_orders": [list(it.d_orders) for it in d.iterations],
            "dscale_fit_errors_log10": [list(it.fit_errors_log10) for it in d.iterations],
            "stop_reason": d.stop_reason, "skewed": d.skewed, "time_s": d.time_s,
            "n_freq": int(d.omega_rad_s.size)}


def _metrics(m: StepMetrics | None) -> dict[str, float] | None:
    if m is None:
        return None
    return {"overshoot_pct": m.overshoot_pct, "settling_time_s": m.settling_time_s,
            "final_m": m.final_m}


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return None
    return float(a) / float(b)


def _figures(st: RobustStage, nom: ControllerStage) -> dict[str, Any]:
    """Return the data of Fig. 7.1-7.4, the mu curves per D-K iteration, the worst-case curves, the HSVs."""
    rd = st.design
    r, rn = st.responses, nom.responses
    f = r.omega_rad_s / (2 * np.pi)
    ctrl: dict[str, Any] = {"freqs_hz": f}
    cl: dict[str, Any] = {"freqs_hz": f}
    for src, names in ((rn, NOMINAL_NAMES), (r, tuple(r.controllers))):
        for name in names:
            K = src.controllers[name]
            if K.shape[1] == 2:
                ctrl[f"{name}_K1"], ctrl[f"{name}_K2"] = K.data[:, 0, 0], K.data[:, 0, 1]
            else:
                ctrl[name] = K.data[:, 0, 0]
            cl[f"{name}_rz_z_model"] = src.model[name].response(0, 0)
            cl[f"{name}_rz_y_model"] = src.model[name].response(1, 0)
            cl[f"{name}_rz_z_truth_mag"] = src.truth_rz_z_mag[name]
    t = next(iter(st.steps_model.values())).t_s
    steps: dict[str, Any] = {"t_s": t}
    runs = {**{k: (nom.steps_model[k], nom.steps_twin[k]) for k in ("K9_NP",)},
            **{k: (st.steps_model[k], st.steps_twin[k]) for k in st.steps_model}}
    for k, (m, tw) in runs.items():
        steps[f"{k}_z_model"], steps[f"{k}_y_model"] = m.z, m.y
        if tw.stable and tw.z.size == t.size:
            steps[f"{k}_z_twin"], steps[f"{k}_y_twin"] = tw.z, tw.y
    # flat figure dicts of arrays (the results schema: a figure maps names to arrays)
    mu: dict[str, Any] = {}
    for key, d in (("K4_RP", rd.dk4), ("K9_RP", rd.dk9)):
        mu[f"{key}_freqs_hz"] = d.omega_rad_s / (2 * np.pi)
        mu[f"{key}_curves"] = [it.mu_curve for it in d.iterations]
    wc: dict[str, Any] = {}
    for name, sets in rd.worst_case.items():
        for pset, w in sets.items():
            if w is not None:
                wc[f"{name}_{pset}_freqs_hz"] = w.omega_rad_s / (2 * np.pi)
                wc[f"{name}_{pset}_upper"] = w.upper_curve
    hsv = {f"{name}_hsv": red.reduced.hankel_singular_values for name, red in rd.reductions.items()}
    return {"fig7_1": ctrl, "fig7_2": cl, "fig7_3_7_4": steps, "fig7_mu": mu, "fig7_wc": wc,
            "fig7_hsv": hsv}


def robust_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``robust`` (issue 9, item 8) and the data of Fig. 7.1-7.4.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]``.
    out : Mapping
        Stage results; reads ``out["robust"]`` and ``out["nominal"]``.

    Returns
    -------
    dict
        Top-level results sections ``robust`` and ``figures``.
    """
    st: RobustStage = out["robust"]
    rd = st.design
    names = list(rd.J_wc)
    J = {n: {"J_model": rd.J_model[n], "J_wc": rd.J_wc[n], "J_truth": st.J_truth.get(n),
             "J_wc_grid": st.J_wc_grid.get(n)} for n in names}
    g = guarantee_table(st)
    wc9 = {n: rd.J_wc[n]["P9"] for n in names}
    j9_truth_rp = st.J_truth.get("K9_RP", {}).get("J9")
    step = float(cfg.data["step"]["step_m"])
    section: dict[str, Any] = {
        "controllers": names,
        "J": J,
        "table_7_1": [list(row) for row in rd.table_7_1()],
        "ratio_wc": _ratio(wc9.get("K4_RP"), wc9.get("K9_RP")),
        "ratio_wc_np": _ratio(wc9.get("K9_NP"), wc9.get("K9_RP")),
        "guarantee": g,
        "guarantee_holds": all(r.get("holds") is not False and
                               (r.get("P4") or {}).get("holds") is not False for r in g.values()),
        "conservatism": _ratio(wc9.get("K9_RP"), j9_truth_rp),
        "conservatism_model": _ratio(wc9.get("K9_RP"), rd.J_model["K9_RP"]["J9"]),
        "worst_case": {n: {p: None if w is None else
                           {"value": w.value, "lower": w.lower, "robustly_stable": w.robustly_stable,
                            "reason": w.reason, "peak_freq_hz": w.peak_freq_hz,
                            "rs_peak": w.rs_peak}
                           for p, w in sets.items()} for n, sets in rd.worst_case.items()},
        "dk": {"K4_RP": _dk_json(rd.dk4), "K9_RP": _dk_json(rd.dk9)},
        "reduction": {n: {"full_order": int(rd.shaped[n].nstates), "order": red.reduced.order,
                          "J_wc_full": red.full_value, "J_wc_reduced": red.value,
                          "error_bound": red.reduced.error_bound,
                          "tried": [list(x) for x in red.tried]}
                      for n, red in rd.reductions.items()},
        "stable_on_twin": st.stable_on_twin,
        "controller_orders": {k: int(K.nstates) for k, K in st.controllers_discrete.items()},
        "steps_model": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y)}
                        for k, s in st.steps_model.items()},
        "steps_twin": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y),
                           "stable": s.stable} for k, s in st.steps_twin.items()},
        "rms_model_vs_twin_rel_step": {k: rms_step_difference(st.steps_model[k], st.steps_twin[k],
                                                              step) for k in st.steps_model},
        "analysis_n_freq": int(rd.omega_rad_s.size),
        "twin_run_errors": st.twin_run_errors,
        "warnings": _failures(g) + [f"{k}: {v}" for k, v in st.twin_run_errors.items()],
        "stage_timings_s": {"design": st.design_s, "grading": st.grading_s},
    }
    return {"robust": section, "figures": _figures(st, out["nominal"])}


def _export_robust(st: RobustStage) -> dict[str, control.StateSpace]:
    return {f"{k}_robust": K for k, K in st.controllers_discrete.items() if "_RP" in k}


ROBUST = Stage(
    name="robust", version="1", label="K4_RP, K9_RP by skewed-mu D-K", thesis="Ch. 7, Table 7.1",
    what="K4_RP, K9_RP (and K9_RP_dc, reduced ones) by skewed-mu D-K iteration (eq. 7.6) on the "
         "validated model set, Table 7.1 (J on the model, J_WC on the sets), graded on the twin's "
         "exact FRF and the twin (Fig. 7.3, 7.4), the guarantee J(truth) <= J_WC checked",
    needs=("plant", "kexp", "experiment", "weights", "identification", "nominal", "validation"),
    config=("robust", "step", "seed"),
    compute=compute_robust, results=robust_results, report=robust_section,
    exports=_export_robust,
)
