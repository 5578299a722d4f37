"""The main job: the whole method on the twin, cached stage by stage, writing the report.

Stages and what they depend on (a changed input recomputes only its downstream stages):

====================  =============================================  ====================
stage                 inputs                                         thesis
====================  =============================================  ====================
kexp                  twin, kexp, experiment, seed                   Sec. 4.5.2, eq. 4.19
experiment            kexp key, experiment, seed                     Sec. 2.2.3
fem_design            experiment key, weights, synthesis, step       Sec. 4.5.2
identification        experiment key, weights, identification        Ch. 4
nominal               identification key, synthesis, step            Ch. 5
best_achievable       experiment key, weights, synthesis             (not in the thesis)
====================  =============================================  ====================
"""

from __future__ import annotations

import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from inferctl import __version__
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.progress import Reporter
from inferctl.pipeline.store import StageCache, atomic_write_json, atomic_write_text, source_digest

#: Bump a stage's version when its algorithm changes, so old cache entries are not reused.
STAGE_VERSIONS = {
    "kexp": "1",
    "experiment": "1",
    "fem_design": "3",
    "identification": "1",
    "nominal": "3",
    "best_achievable": "1",
}


@dataclass(frozen=True)
class RunResult:
    """Where the run wrote its outputs, and which stages came from the cache."""

    report_path: Path
    results_path: Path
    cache_hits: tuple[str, ...]
    cache_misses: tuple[str, ...]
    timings_s: dict[str, float]


def run_pipeline(cfg: RunConfig, out_dir: str | Path, *, use_cache: bool = True,
                 progress: bool = True) -> RunResult:
    """Run thesis Ch. 2-5 on the digital twin and write ``report.html`` and ``results.json``.

    Parameters
    ----------
    cfg : RunConfig
        Configuration (``inferctl config`` prints the defaults).
    out_dir : str or Path
        Output folder; ``out_dir/cache`` holds the stage cache.
    use_cache : bool
        Reuse cached stage results whose inputs are unchanged.
    progress : bool
        Draw progress bars on stderr.
    """
    from inferctl.pipeline import control_stages as cs
    from inferctl.pipeline import identify_stage as ids
    from inferctl.pipeline import stages as st
    from inferctl.report.build import build_report

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cache = StageCache(out / "cache", enabled=use_cache, code_digest=source_digest())
    rep = Reporter(enabled=progress)
    t_start = time.perf_counter()
    d = cfg.data
    with rep.session():
        with rep.stage("twin and engineer's FEM model"):
            twin = st.build_twin(cfg)
            fem = st.engineer_model_stage(cfg)
        base = {"twin": d["twin"], "seed": cfg.seed}

        with rep.stage("K_exp: pilot experiment and tuning", total=1.0) as upd:
            kx, k_kexp = cache.run(
                "kexp", STAGE_VERSIONS["kexp"],
                {**base, "kexp": d["kexp"], "experiment": d["experiment"]},
                lambda: st.kexp_stage(cfg, twin, fem, progress=_frac(upd)),
            )

        n_per = round(d["experiment"]["duration_s"] / d["experiment"]["period_s"])
        with rep.stage(f"identification experiment ({n_per} periods)", total=1.0) as upd:
            exp, k_exp = cache.run(
                "experiment", STAGE_VERSIONS["experiment"],
                {"up": k_kexp, "experiment": d["experiment"]},
                lambda: st.identification_experiment(cfg, twin, kx.kexp, progress=_frac(upd)),
            )
        accuracy = st.frf_accuracy(exp, f_max_hz=d["experiment"]["frf_error_f_max_hz"])
        margins = st.kexp_margins(exp, kx.kexp, fem)
        weights = st.weights_stage(cfg, exp.frf.plant["y", "u"])
        truth_dense = twin.frf(cs.truth_grid_rad_s(twin))
        w_in = {"up": k_exp, "weights": d["weights"]}

        with rep.stage("K4_NP, K9_NP on the FEM model"):
            fem_stage, _ = cache.run(
                "fem_design", STAGE_VERSIONS["fem_design"],
                {**w_in, "synthesis": d["synthesis"], "step": d["step"]},
                lambda: cs.controller_stage(
                    fem.sys, weights, twin, truth_dense,
                    {"model": kx.kexp.K_continuous, "discrete": kx.kexp.K_discrete},
                    gamma_rel_tol=d["synthesis"]["gamma_rel_tol"], step=d["step"],
                    seed=st.seed_for(cfg, "step_noise")),
            )

        idc = d["identification"]
        with rep.stage("control-relevant identification", total=1.0) as upd:
            ident, k_id = cache.run(
                "identification", STAGE_VERSIONS["identification"],
                {**w_in, "identification": idc},
                lambda: ids.identification_stage(
                    exp, kx.kexp, weights, order=idc["order"], n_lawson=int(idc["n_lawson"]),
                    order_range=tuple(idc["order_range"]) if idc["order_range"] else None,
                    progress=upd),
            )

        with rep.stage("K4_NP, K9_NP on the identified model"):
            nominal, _ = cache.run(
                "nominal", STAGE_VERSIONS["nominal"],
                {"up": k_id, "synthesis": d["synthesis"], "step": d["step"]},
                lambda: cs.controller_stage(
                    ident.model, weights, twin, truth_dense,
                    {"model": kx.kexp.K_discrete, "discrete": kx.kexp.K_discrete},
                    gamma_rel_tol=d["synthesis"]["gamma_rel_tol"], step=d["step"],
                    seed=st.seed_for(cfg, "step_noise")),
            )

        with rep.stage("best achievable on the twin's own model"):
            best, _ = cache.run(
                "best_achievable", STAGE_VERSIONS["best_achievable"],
                {**w_in, "synthesis": d["synthesis"]},
                lambda: cs.best_achievable(twin, weights, truth_dense,
                                           gamma_rel_tol=d["synthesis"]["gamma_rel_tol"]),
            )

        results = _results_json(cfg, twin, fem, kx, exp, accuracy, margins, weights, fem_stage,
                                ident, nominal, best)
        results["run"] = {
            "version": __version__,
            "python": platform.python_version(),
            "machine": platform.machine(),
            "cache_hits": list(cache.hits),
            "cache_misses": list(cache.misses),
            "timings_s": dict(rep.timings_s),
        }
        with rep.stage("report"):
            html = build_report(cfg, results, twin=twin, fem=fem, kexp=kx, exp=exp,
                                weights=weights, fem_stage=fem_stage, ident=ident,
                                nominal=nominal, best=best, truth_dense=truth_dense)
    results["run"]["total_s"] = time.perf_counter() - t_start
    results["run"]["timings_s"] = dict(rep.timings_s)
    from inferctl.report.export import export_controllers

    exported = export_controllers(
        {f"{k}_identified": K for k, K in nominal.controllers_discrete.items()}
        | {"K9_best_twin": best.K9}, out / "controllers")
    results["run"]["controllers_exported"] = [str(p_.relative_to(out)) for p_ in exported]
    results_path = out / "results.json"
    report_path = out / "report.html"
    atomic_write_json(results_path, results)
    atomic_write_text(report_path, html)
    return RunResult(report_path, results_path, tuple(cache.hits), tuple(cache.misses),
                     dict(rep.timings_s))


def _frac(update: Any) -> Any:
    """Adapt a ``(done, total)`` bar update to callbacks of other signatures."""

    def cb(*args: Any) -> None:
        nums = [a for a in args if isinstance(a, (int, float)) and not isinstance(a, bool)]
        if len(nums) >= 2:
            update(float(nums[0]), float(nums[1]))
        elif len(nums) == 1:
            update(float(nums[0]), 1.0)

    return cb


def _results_json(cfg: RunConfig, twin: Any, fem: Any, kx: Any, exp: Any, accuracy: Any,
                  margins: Any, weights: Any, fem_stage: Any, ident: Any, nominal: Any,
                  best: Any) -> dict[str, Any]:
    from dataclasses import asdict

    from inferctl.pipeline import control_stages as cs
    from inferctl.pipeline import stages as st

    def m(x: Any) -> dict[str, Any]:
        return {k: v for k, v in asdict(x).items() if k not in ("phase_crossovers_hz",)}

    fit = ident.fit
    nom = cs.stage_summary(nominal)
    step = cfg.data["step"]["step_m"]
    nom["rms_model_vs_twin_rel_step"] = {
        k: cs.rms_step_difference(nominal.steps_model[k], nominal.steps_twin[k], step)
        for k in nominal.steps_model
    }
    k9_truth = nominal.J_truth["K9_NP"]["J9"]
    nom["best_achievable_J9_truth"] = best.J9_truth
    nom["J9_truth_K9_NP_over_best"] = k9_truth / best.J9_truth if best.J9_truth else None
    return {
        "config": cfg.data,
        "twin": {
            "modes_hz": [float(f) for f in twin.modes_hz()],
            "mode_kinds": list(getattr(twin, "kinds", ())),
            "fs_hz": twin.fs_hz,
            "snr_y_db": exp.snr_y_db,
            "snr_z_db": exp.snr_z_db,
        },
        "engineer_model": {"modes_hz": [float(f) for f in fem.modes_hz],
                           "n_states": int(fem.sys.nstates)},
        "experiment": {
            "n_periods": exp.n_periods,
            "n_periods_used": exp.frf.n_periods_used,
            "period_s": exp.multisine.period_s,
            "n_freq": int(exp.multisine.n_freq),
            "crest_factor": float(exp.multisine.crest_factor),
            "rms_a": float(exp.multisine.rms),
        },
        "frf": {
            **asdict(accuracy),
            "freqs_hz": exp.frf.freqs_hz,
            "Gy": exp.frf.plant.response("y", 0),
            "Gz": exp.frf.plant.response("z", 0),
            "Gy_std": exp.frf.plant.std()[:, 1, 0],
            "Gz_std": exp.frf.plant.std()[:, 0, 0],
            "Gy_true": exp.truth.response("y", 0),
            "Gz_true": exp.truth.response("z", 0),
        },
        "kexp": {
            "gain": kx.kexp.k,
            "gain_from_fem_model": kx.kexp_model.k,
            "corner_freqs_hz": {"fz": kx.kexp.params.fz_hz, "fp": kx.kexp.params.fp_hz,
                                "fi": kx.kexp.params.fi_hz, "fr": kx.kexp.params.fr_hz},
            "margins": m(margins.from_frf),
            "margins_truth": m(margins.from_truth),
            "margins_fem_model": m(margins.from_fem_model),
            "pilot_periods": kx.pilot_periods,
        },
        "weights": st.weights_to_json(weights),
        "fem_design": {
            **cs.stage_summary(fem_stage),
            "J": fem_stage.design.J_table,
        },
        "identification": {
            "order": int(fit.order_),
            "n_par": int(fit.n_par_),
            "lawson_iterations": int(fit.n_iter_),
            "best_iteration": int(fit.best_iteration_),
            "criterion_per_iteration": fit.criterion_per_iteration_,
            "hinf_per_iteration": fit.hinf_per_iteration_,
            "hinf_fit_error": float(fit.hinf_fit_error_),
            "hinf_fit_freq_hz": float(fit.hinf_fit_freq_hz_),
            "condition_number": float(fit.condition_number_),
            "equiripple_freqs_hz": fit.equiripple_freqs_hz_,
            "n_equiripple_1pct": int(fit.n_equiripple_1pct_),
            "stable_under_K_exp": fit.stable_under_K_exp_,
            "order_selection": {"orders": ident.orders, "hinf_fit_error": ident.order_errors,
                                "stable_under_K_exp": ident.order_stable,
                                "reason": ident.order_reason},
            "freqs_hz": ident.factors.data.freqs_hz,
            "sigma_final": fit.sigma_,
        },
        "nominal": nom,
    }

