"""End-to-end: the main job on a short experiment, its results, and the stage cache.

References: the thesis's mode list (Fig. 2.3, within 5 %), its K_exp crossover (11 Hz,
Sec. 4.5.2), and the cache contract of SPEC ("changing a weight recomputes only what depends
on it").
"""

import json

import numpy as np
import pytest

from helpers.shared_cache import shared_out
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    with shared_out(tmp_path_factory, "run") as out:  # the session's short run, to validation
        res = run_pipeline(load_config(overrides=SHORT), out, progress=False, until="validation")
    return out, res


def test_results_json_has_the_issue_fields(first_run):
    out, _ = first_run
    r = json.loads((out / "results.json").read_text())
    modes = np.array(r["twin"]["modes_hz"])
    assert np.all(np.diff(modes) > 0)
    for f_thesis in (35.0, 185.0, 430.0):  # translational modes of Fig. 2.3
        assert np.min(np.abs(modes - f_thesis) / f_thesis) < 0.05
    m = r["kexp"]["margins"]
    assert m["crossover_hz"] == pytest.approx(11.0, rel=2e-3)
    for key in ("gain_margin_db", "gain_margin_hz", "phase_margin_deg", "phase_margin_hz",
                "modulus_margin_db", "modulus_margin_hz"):
        assert np.isfinite(m[key])
    assert 0 < r["frf"]["max_rel_error_vs_truth"] < 1.0
    ident = r["identification"]
    assert ident["order"] == 13
    assert len(ident["criterion_per_iteration"]) == ident["lawson_iterations"]
    assert ident["condition_number"] >= 1.0
    nom = r["nominal"]
    for name in ("K_exp", "K4_NP", "K9_NP"):
        assert nom["J_model"][name]["J9"] > 0
        assert nom["J_truth"][name]["J9"] > 0
    # synthesis re-check: J9 of K9_NP on its own model equals gamma9 (eq. 3.14 vs App. A)
    assert nom["J_model"]["K9_NP"]["J9"] == pytest.approx(nom["gamma9"], rel=1e-3)
    assert nom["ratio_model"] == pytest.approx(
        nom["J_model"]["K4_NP"]["J9"] / nom["J_model"]["K9_NP"]["J9"], rel=1e-12)
    # Ch. 5 on the twin: K9_NP designed on the identified model beats K4_NP on the twin's exact
    # FRF (thesis Table 5.1: factor 4.16 on its model; this 40 s run measured 3.80 on the
    # truth), comes close to the best achievable (1.054 measured), and the model predicts the
    # twin's step responses (Fig. 5.4 vs 5.5; measured RMS/step 0.002-0.007).
    assert all(nom["stable_on_twin"].values())
    assert nom["ratio_truth"] > 2.0
    assert nom["J9_truth_K9_NP_over_best"] < 1.2
    for name, rms in nom["rms_model_vs_twin_rel_step"].items():
        assert rms["z"] < 0.02, name
        assert rms["y"] < 0.02, name
    assert set(r["figures"]) >= {"fig2_3", "fig4_13", "fig4_16", "fig5_4_5_5"}
    assert [s["name"] for s in r["stages"]] == ["plant", "kexp", "bla", "experiment", "kexp_margins",
                                                 "weights", "fem_design", "identification",
                                                 "best_achievable", "nominal", "checks",
                                                 "validation"]
    html = (out / "report.html").read_text()
    assert "Table 5.1" in html
    assert "Table 4.1" in html
    assert html.count("data:image/png;base64,") >= 15


def test_changing_a_weight_recomputes_only_downstream_stages(first_run):
    out, _ = first_run
    cfg = load_config(overrides={**SHORT, "weights": {"beta1": 1.5}})
    res = run_pipeline(cfg, out, progress=False, until="validation")
    assert set(res.cache_hits) == {"kexp", "bla", "experiment"}
    assert set(res.cache_misses) == {"fem_design", "identification", "nominal", "best_achievable",
                                     "validation"}
    res2 = run_pipeline(cfg, out, progress=False, until="validation")
    assert set(res2.cache_misses) == set()


def test_until_stops_after_a_stage_and_writes_what_ran(first_run):
    out, _ = first_run
    res = run_pipeline(load_config(overrides=SHORT), out, progress=False, until="weights")
    assert res.stages == ("plant", "kexp", "bla", "experiment", "kexp_margins", "weights")
    assert set(res.cache_hits) == {"kexp", "bla", "experiment"} and not res.cache_misses
    r = json.loads((out / "results.json").read_text())
    assert [s["name"] for s in r["stages"]] == list(res.stages)
    assert {"twin", "kexp", "frf", "weights"} <= set(r) and "nominal" not in r
    assert r["kexp"]["margins"]["crossover_hz"] == pytest.approx(11.0, rel=2e-3)  # Sec. 4.5.2
    html = (out / "report.html").read_text()
    assert "Table 4.1" in html and "Table 5.1" not in html
