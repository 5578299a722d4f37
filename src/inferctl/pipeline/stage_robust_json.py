"""``results.json`` of the robust stage: Table 7.1, D-K diagnostics, the guarantee, Fig. 7.1-7.7 data.

The model-based part (designs, ``J`` on the model, ``J_WC`` on the sets, D-K iterations,
reductions, steps on the model) is written for every plant; the grading on the truth
(``J_truth``, the guarantee, the conservatism, stability and steps on the twin) only when the
stage has it, otherwise ``robust.truth`` says what is left out and why.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict
from typing import TYPE_CHECKING, Any

import numpy as np

from inferctl.design.evaluate import rms_step_difference
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.nominal import StepMetrics
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import StepSection
from inferctl.pipeline.control_stages import ControllerStage
from inferctl.pipeline.stage_robust_truth import (
    NO_TRUTH_ROBUST,
    NOMINAL_NAMES,
    RobustTruthGrading,
    guarantee_failures,
    guarantee_table,
)
from inferctl.pipeline.summary_results import step_metrics_json, summary_results
from inferctl.report.figures import ClosedLoopFigure, ControllerFigure, StepFigure
from inferctl.robust import DKInfo

if TYPE_CHECKING:
    from inferctl.pipeline.stage_robust import RobustStage, RobustSynthesis

__all__: list[str] = []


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
            "n_freq": int(d.omega_rad_s.size),
            # issue 16: the D-step's fit loss (what the fit costs the next K-step) against the
            # improvement it bought, the probes added at continuous peaks, per iteration
            "fit_loss_per_iteration": [it.fit_loss for it in d.iterations],
            "dscale_peak_region_errors_log10": [list(it.peak_region_errors_log10)
                                                for it in d.iterations],
            "improvement_per_iteration": _improvements(d),
            "kstep_syntheses_per_iteration": [it.n_kstep for it in d.iterations],
            "probe_freqs_hz_per_iteration": [list(it.probe_omega_rad_s / (2 * np.pi))
                                             for it in d.iterations],
            "timings_s": {"per_iteration": [it.time_s for it in d.iterations]},
            "converged": d.stop_reason.startswith("converged")}


def _improvements(d: DKInfo) -> list[float | None]:
    """Relative decrease of the peak against the previous iteration's (``None``: not finite)."""
    out: list[float | None] = [None]
    for a, b in zip(d.iterations, d.iterations[1:], strict=False):
        ok = math.isfinite(a.mu_peak) and math.isfinite(b.mu_peak) and a.mu_peak > 0
        out.append((a.mu_peak - b.mu_peak) / a.mu_peak if ok else None)
    return out


def _intervals(rd: Any) -> dict[str, Any]:
    """``J_WC`` certified over all frequencies: ``[lower, upper]`` and the gap (issue 16)."""
    out: dict[str, Any] = {}
    for name, sets in rd.intervals.items():
        out[name] = {p: None if iv is None else
                     {"lower": iv.lower, "upper": iv.upper, "gap_rel": iv.gap,
                      "grid_upper": iv.grid_upper, "lower_freq_hz": iv.lower_freq_hz,
                      "n_probes": iv.n_probes, "n_norms": iv.n_norms, "reason": iv.reason,
                      "J_model": rd.J_model.get(name, {}).get("J9" if p == "P9" else "J4"),
                      "J_model_peak_hz": rd.J_model_peak_hz.get(name, {}).get(
                          "J9" if p == "P9" else "J4")}
                     for p, iv in sets.items()}
    return out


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
    syn, tr = st.synthesis, st.truth
    rd = syn.design
    f = syn.omega_rad_s / (2 * np.pi)
    ctrl = ControllerFigure(f)
    cl = ClosedLoopFigure(f)
    r = nom.responses
    n_ctrl, n_cl, n_truth = r.controllers, r.model, r.truth_rz_z_mag
    truth_mag = {} if tr is None else tr.truth_rz_z_mag
    for (ks, cls, mags), names in (((n_ctrl, n_cl, n_truth), NOMINAL_NAMES),
                                   ((syn.controller_frf, syn.closed_loop_model, truth_mag),
                                    tuple(syn.controller_frf))):
        for name in names:
            K = ks[name]
            ctrl.responses[name] = ((K.data[:, 0, 0], K.data[:, 0, 1]) if K.shape[1] == 2
                                    else K.data[:, 0, 0])
            cl.model[name] = (cls[name].response(0, 0), cls[name].response(1, 0))
            if name in mags:
                cl.truth_mag[name] = mags[name]
    t = next(iter(syn.steps_model.values())).t_s
    steps = StepFigure(t, {"model": {}, "twin": {}})
    twin_nom = {} if nom.truth is None else nom.truth.steps_twin
    runs = {**{k: (nom.steps_model[k], twin_nom.get(k)) for k in (Ctrl.K9_NP,)},
            **{k: (syn.steps_model[k], None if tr is None else tr.steps_twin[k])
               for k in syn.steps_model}}
    for k, (m, tw) in runs.items():
        steps.runs["model"][k] = (m.z, m.y)
        if tw is not None and tw.stable and tw.z.size == t.size:
            steps.runs["twin"][k] = (tw.z, tw.y)
    # nested per controller name (and per set P4/P9 for the worst case)
    mu = {key: {"freqs_hz": d.omega_rad_s / (2 * np.pi), "curves": [it.mu_curve for it in d.iterations]}
          for key, d in ((Ctrl.K4_RP, rd.dk4), (Ctrl.K9_RP, rd.dk9))}
    wc = {name: {pset: {"freqs_hz": w.omega_rad_s / (2 * np.pi), "upper": w.upper_curve}
                 for pset, w in sets.items() if w is not None}
          for name, sets in rd.worst_case.items()}
    hsv = {name: red.reduced.hankel_singular_values for name, red in rd.reductions.items()}
    return {"fig7_1": ctrl.to_json(), "fig7_2": cl.to_json(), "fig7_3_7_4": steps.to_json(),
            "fig7_mu": mu, "fig7_wc": wc, "fig7_hsv": hsv}


def _truth_part(syn: RobustSynthesis, tr: RobustTruthGrading, step: float) -> dict[str, Any]:
    """Return the rows on the twin's truth: guarantee, conservatism, stability, steps on the twin."""
    rd = syn.design
    g = guarantee_table(rd.J_wc, tr)
    return {
        "guarantee": g,
        "guarantee_holds": all(r.get("holds") is not False and
                               (r.get("P4") or {}).get("holds") is not False for r in g.values()),
        "conservatism": _ratio(rd.J_wc[Ctrl.K9_RP]["P9"], tr.J_truth.get(Ctrl.K9_RP, {}).get("J9")),
        "stable_on_twin": tr.stable_on_twin,
        "steps_twin": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y),
                           "stable": s.stable} for k, s in tr.steps_twin.items()},
        "rms_model_vs_twin_rel_step": {k: rms_step_difference(syn.steps_model[k], tr.steps_twin[k],
                                                              step) for k in syn.steps_model},
        "twin_run_errors": tr.twin_run_errors,
        "warnings": guarantee_failures(g) + [f"{k}: {v}" for k, v in tr.twin_run_errors.items()],
    }


def robust_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """``results.json``: ``robust`` (issue 9, item 8) and the data of Fig. 7.1-7.4.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]``.
    out : Mapping
        Stage results; reads ``keys.ROBUST.of(out)`` and ``keys.NOMINAL.of(out)``.

    Returns
    -------
    dict
        Top-level results sections ``robust``, ``figures`` and ``summary`` (the controller to
        deploy, the headline ratios,
        :func:`~inferctl.pipeline.summary_results.summary_results`).  Without truth,
        ``robust.truth`` holds the note and the rows on the truth are absent.
    """
    st: RobustStage = keys.ROBUST.of(out)
    syn, tr = st.synthesis, st.truth
    rd = syn.design
    names = list(rd.J_wc)
    J: dict[str, dict[str, Any]] = {}
    for n in names:
        J[n] = {"J_model": rd.J_model[n], "J_wc": rd.J_wc[n]}
        if tr is not None:  # no J on the truth for a loop that is unstable on it
            J[n]["J_truth"] = (tr.J_truth.get(n) if tr.stable_on_twin.get(n, True)
                               else dict.fromkeys(tr.J_truth.get(n) or {"J4": 0, "J9": 0}))
        J[n]["J_wc_grid"] = syn.J_wc_grid.get(n)
    wc9 = {n: rd.J_wc[n]["P9"] for n in names}
    step = StepSection.of(cfg).step_m
    truth = {"warnings": []} if tr is None else _truth_part(syn, tr, step)
    section: dict[str, Any] = {
        "controllers": names,
        "J": J,
        "table_7_1": [list(row) for row in rd.table_7_1()],
        "thesis_criterion": rd.J_thesis,
        "steps_set": {k: asdict(v) for k, v in syn.steps_set.items()},
        "ratio_wc": _ratio(wc9.get(Ctrl.K4_RP), wc9.get(Ctrl.K9_RP)),
        "ratio_wc_np": _ratio(wc9.get(Ctrl.K9_NP), wc9.get(Ctrl.K9_RP)),
        "conservatism_model": _ratio(wc9.get(Ctrl.K9_RP), rd.J_model[Ctrl.K9_RP]["J9"]),
        "worst_case": {n: {p: None if w is None else
                           {"value": w.value, "lower": w.lower, "robustly_stable": w.robustly_stable,
                            "reason": w.reason, "peak_freq_hz": w.peak_freq_hz,
                            "rs_peak": w.rs_peak}
                           for p, w in sets.items()} for n, sets in rd.worst_case.items()},
        "dk": {Ctrl.K4_RP: _dk_json(rd.dk4), Ctrl.K9_RP: _dk_json(rd.dk9)},
        "reduction": {n: {"full_order": int(rd.shaped[n].nstates), "order": red.reduced.order,
                          "J_wc_full": red.full_value, "J_wc_reduced": red.value,
                          "error_bound": red.reduced.error_bound,
                          "tried": [list(x) for x in red.tried]}
                      for n, red in rd.reductions.items()},
        "controller_orders": {k: int(K.nstates) for k, K in syn.controllers_discrete.items()},
        "steps_model": {k: {"z": _metrics(s.metrics_z), "y": _metrics(s.metrics_y)}
                        for k, s in syn.steps_model.items()},
        "step_metrics": {"model": step_metrics_json(syn.steps_model, cfg),
                         **({} if tr is None else {"twin": step_metrics_json(tr.steps_twin, cfg)})},
        "analysis_n_freq": int(rd.omega_rad_s.size),
        "J_wc_interval": _intervals(rd),
        **truth,
        "stage_timings_s": {"design": syn.design_s,
                            **({} if tr is None else {"grading": tr.grading_s})},
    }
    if tr is None:
        section["truth"] = NO_TRUTH_ROBUST
        section["steps"] = "predicted on the model (no plant to run a new controller on)"
    return {"robust": section, "figures": _figures(st, keys.NOMINAL.of(out)), **summary_results(cfg, out)}
