"""``results.json``: step metrics of every step run and the run's ``summary`` (issues 17, 18).

Both are computed here, from the stages' results, by the stages' results functions (the
report only renders them):

* :func:`step_metrics_json`: :func:`~inferctl.design.step_metrics.step_metrics` of ``z`` (with
  the peak ``|u|``) for each step run of a stage, on the model and on the twin;
* :func:`summary_results`: the controller to deploy
  (:func:`~inferctl.design.recommend.recommend_controller` over the controllers of Table 7.1),
  the table of candidates with the tests each passes, the nominal and robust headline ratios
  against the thesis, the coverage of the truth by the model set (twin only) and the
  guarantee.  Called by the ``robust`` stage's results function, the last stage of both graphs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from inferctl.design.evaluate import StepRun
from inferctl.design.names import ControllerName as Ctrl
from inferctl.design.recommend import (
    Candidate,
    Recommendation,
    eligibility,
    recommend_controller,
    tie_tolerance,
)
from inferctl.design.step_metrics import StepMetrics, step_metrics, step_metrics_dict
from inferctl.lti.frd import FrequencyResponse
from inferctl.pipeline import keys
from inferctl.pipeline.config import RunConfig
from inferctl.pipeline.config_sections import RobustSection, StepSection
from inferctl.report.export_status import export_stem
from inferctl.report.figures import FineResponse

__all__: list[str] = []

#: Points of the fine log grid on which models are drawn beside the data lines (Fig. 2.5, 4.17):
#: at 4.55 Hz the spacing is 0.3 % (0.014 Hz), below the half-power width 2 zeta f of a mode with
#: zeta >= 0.2 %, so a lightly damped peak is not flattened as on the 1 Hz data grid.
N_FINE = 2000

#: The thesis's headline ratios (Sec. 5.2 and 7.2).
THESIS_HEADLINE = {"ratio_nominal": 4.16, "ratio_wc": 4.55, "ratio_wc_np": 6.48}
_NOMINAL_EXPORTS = (Ctrl.K_EXP, Ctrl.K4_NP, Ctrl.K9_NP, Ctrl.K9_NP_DC)


def export_name(name: str) -> str:
    """File stem of a Table 7.1 controller in ``OUT/controllers`` (``K9_RP`` -> ``K9_RP_robust``).

    Parameters
    ----------
    name : str
        Controller name.

    Returns
    -------
    str
        ``<name>_identified`` for the nominal ones (and ``K_exp``), ``<name>_robust`` otherwise.
    """
    return export_stem(name, "nominal" if name in _NOMINAL_EXPORTS else "robust")


def fine_grid_hz(freqs_hz: Any) -> Any:
    """Log-spaced grid of :data:`N_FINE` points over the span of a data grid (Hz).

    Parameters
    ----------
    freqs_hz : array_like
        The data grid (positive frequencies).

    Returns
    -------
    ndarray
        The fine grid (Hz).
    """
    f = np.asarray(freqs_hz, dtype=float)
    f = f[f > 0]
    return np.geomspace(float(f[0]), float(f[-1]), N_FINE)


def fine_model_response(sys: Any, freqs_hz: Any) -> dict[str, Any]:
    """Return a model's ``[Gz; Gy]`` on :func:`fine_grid_hz` of a data grid, for a figure's data.

    Parameters
    ----------
    sys : control.StateSpace
        The model ``u -> [z, y]`` (continuous or discrete: the grid stays below Nyquist).
    freqs_hz : array_like
        The data grid (Hz).

    Returns
    -------
    dict
        :meth:`FineResponse.to_json <inferctl.report.figures.FineResponse.to_json>`:
        ``{"freqs_hz", "Gz", "Gy"}`` (the figure's ``fine`` entry).
    """
    fine = fine_grid_hz(freqs_hz)
    G = FrequencyResponse.from_system(sys, 2 * np.pi * fine)
    return FineResponse(fine, G.data[:, 0, 0], G.data[:, 1, 0]).to_json()


def step_metrics_of(run: StepRun | None, cfg: RunConfig) -> StepMetrics | None:
    """Step figures of ``z`` of one run (``None`` for an unstable or missing run).

    Parameters
    ----------
    run : StepRun or None
        The run.
    cfg : RunConfig
        Reads ``[step]`` (height and time).

    Returns
    -------
    StepMetrics or None
        The figures.
    """
    if run is None or not run.stable or run.z.size < 2:
        return None
    s = StepSection.of(cfg)
    u = run.u if run.u.shape == run.z.shape else None
    return step_metrics(run.t_s, run.z, u, step=s.step_m, t_step_s=s.t_step_s)


def step_metrics_json(runs: Mapping[str, StepRun], cfg: RunConfig) -> dict[str, dict[str, Any] | None]:
    """JSON of :func:`step_metrics_of` per controller.

    Parameters
    ----------
    runs : mapping
        ``{name: StepRun}``.
    cfg : RunConfig
        Reads ``[step]``.

    Returns
    -------
    dict
        ``{name: {final_ratio, overshoot_pct, settling_time_s, rise_time_s, peak_u, step,
        band, tracks} or None}``.
    """
    return {k: step_metrics_dict(step_metrics_of(v, cfg)) for k, v in runs.items()}


def _j9(table: Mapping[str, Any] | None, name: str) -> float | None:
    row = (table or {}).get(name) or {}
    v = row.get("J9")
    return None if v is None else float(v)


def _num(x: float | None) -> float | None:
    return None if x is None else float(x)


def _candidates(cfg: RunConfig, out: Mapping[str, Any]) -> tuple[list[Candidate], bool]:
    st, nom = keys.ROBUST.of(out), keys.NOMINAL.of(out)
    syn, tr = st.synthesis, st.truth
    rd = syn.design
    has_twin = tr is not None
    nom_tr = nom.truth
    nom_twin = {} if nom_tr is None else nom_tr.steps_twin
    cands = []
    for name in rd.J_wc:
        if name in syn.steps_model:
            sm, stw = syn.steps_model.get(name), None if tr is None else tr.steps_twin.get(name)
        else:
            sm, stw = nom.steps_model.get(name), nom_twin.get(name)
        stable = None
        if tr is not None:
            nom_stable = {} if nom_tr is None else nom_tr.stable_on_twin
            stable = tr.stable_on_twin.get(name, nom_stable.get(name))
        jt = _j9(tr.J_truth, name) if tr is not None and stable else None
        K = syn.controllers_discrete.get(name)
        cands.append(Candidate(name, _num(rd.J_wc[name].get("P9")), _num(rd.J_wc[name].get("P4")),
                               _j9(rd.J_model, name), jt, stable, step_metrics_of(sm, cfg),
                               step_metrics_of(stw, cfg) if has_twin else None,
                               None if K is None else int(K.nstates)))
    return cands, has_twin


def _recommended_json(r: Recommendation) -> dict[str, Any]:
    perf = ("J9 measured on the twin's exact FRF" if r.has_twin
            else "J9 predicted on the identified model (recorded data: no truth)")
    return {"name": r.name, "reason": r.reason, "caveat": r.caveat, "tracks": r.tracks,
            "J_wc_P9": r.J_wc_p9, "J_truth": r.J_truth, "J_model": r.J_model,
            "performance": r.J_truth if r.has_twin else r.J_model, "performance_label": perf,
            "steps_model": step_metrics_dict(r.steps_model),
            "steps_twin": step_metrics_dict(r.steps_twin), "has_twin": r.has_twin,
            "tie_rtol": r.tie_rtol,
            "export_file": f"controllers/{export_name(r.name)}.json"}


def _finite_or_none(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and math.isfinite(x) else None


def _ratio(a: Any, b: Any) -> float | None:
    a, b = _finite_or_none(a), _finite_or_none(b)
    return None if a is None or b is None or b == 0 else a / b


def summary_results(cfg: RunConfig, out: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``summary`` section: recommendation, candidates, headline, coverage, guarantee.

    Parameters
    ----------
    cfg : RunConfig
        Reads ``[step]``.
    out : Mapping
        Stage results; reads ``robust``, ``nominal`` and, on the twin, ``validation``.

    Returns
    -------
    dict
        ``{"summary": {...}}``.
    """
    cands, has_twin = _candidates(cfg, out)
    rec = recommend_controller(cands, has_twin=has_twin,
                               tie_rtol=tie_tolerance(RobustSection.of(cfg).reduce_rel_tol))
    rd = keys.ROBUST.of(out).synthesis.design
    nom = keys.NOMINAL.of(out)
    table = {}
    for c in cands:
        flags = eligibility(c, has_twin=has_twin)
        # the flags of the rule: "stable_on_twin" is the test (True on recorded data, no twin)
        table[c.name] = {"J_wc_P9": c.J_wc_p9, "J_wc_P4": c.J_wc_p4, "J_model": c.J_model,
                         "J_truth": c.J_truth, "order": c.order,
                         "final_ratio_model": None if c.steps_model is None else c.steps_model.final_ratio,
                         "final_ratio_twin": None if c.steps_twin is None else c.steps_twin.final_ratio,
                         **flags, "eligible": all(flags.values()),
                         "export_file": f"controllers/{export_name(c.name)}.json"}
    jm = nom.design.J_table
    wc9 = {n: rd.J_wc[n].get("P9") for n in rd.J_wc}
    headline: dict[str, Any] = {
        "ratio_nominal": _ratio(_j9(jm, Ctrl.K4_NP), _j9(jm, Ctrl.K9_NP)),
        "ratio_wc": _ratio(wc9.get(Ctrl.K4_RP), wc9.get(Ctrl.K9_RP)),
        "ratio_wc_np": _ratio(wc9.get(Ctrl.K9_NP), wc9.get(Ctrl.K9_RP)),
        "thesis": dict(THESIS_HEADLINE),
    }
    if nom.truth is not None:
        headline["ratio_nominal_truth"] = _ratio(_j9(nom.truth.J_truth, Ctrl.K4_NP),
                                                 _j9(nom.truth.J_truth, Ctrl.K9_NP))
    summary: dict[str, Any] = {"recommended": _recommended_json(rec), "candidates": table,
                               "headline": headline, "has_twin": has_twin,
                               "data": "twin" if has_twin else "recorded data"}
    truth = keys.VALIDATION.of(out).result.truth if has_twin else None
    if truth is not None:  # fraction of lines where the truth lies in the model set (Ch. 6)
        summary["coverage_truth"] = {k: float(v) for k, v in dict(truth.coverage).items()}
    return {"summary": summary}
