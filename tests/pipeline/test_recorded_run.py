"""The whole method on recorded data (issue 10): records made by the twin, loaded without it.

Reference: the twin run of the same configuration.  The recorded plant serves the very records
the twin produced, so the FRF is bit-identical and everything downstream (K_exp, weights,
identification, nominal and robust designs, validation, exported controllers) must agree to 1e-9
relative; truth-only results are left out, not faked.
"""

import gc
import json

import numpy as np
import pytest

from helpers.shared_cache import shared_out
from inferctl.experiment.plan import load_recorded
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stage_plan import plan_experiments, simulate_all, simulate_plan
from inferctl.pipeline.stages import build_twin
from inferctl.plant.twin import DigitalTwin
from inferctl.report.sections_recorded import NO_TRUTH_NOTE

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
    # the knobs of tests/pipeline/test_robust_stage.py: a short D-K iteration
    "robust": {"dk_max_iter": 2, "dscale_max_order": 2, "n_freq": 40, "reduce": False},
}
#: Results of the robust stage that need the twin's truth (left out on recorded data).
ROBUST_TRUTH_KEYS = {"guarantee", "guarantee_holds", "conservatism", "stable_on_twin",
                     "steps_twin", "rms_model_vs_twin_rel_step", "twin_run_errors"}


def _records_from_twin(cfg, plan_dir):
    plan_experiments(cfg, plan_dir)                      # pilot signal and K_exp_pilot
    twin = build_twin(cfg)
    simulate_plan(cfg, plan_dir, twin, experiments=("pilot",))
    plan = plan_experiments(cfg, plan_dir)               # K_exp tuned on the pilot FRF
    assert plan.manifest["pending"]["experiments"] == ["identification_1", "identification_2",
                                                       "new_noise"]
    simulate_plan(cfg, plan_dir, twin)                   # detection (and what needs no shaping)
    plan, _ = simulate_all(cfg, plan_dir, twin)          # shaped identification from the records
    assert plan.manifest["pending"]["experiments"] == []
    return plan


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cfg = load_config(overrides=SHORT)
    d = tmp_path_factory.mktemp("recorded")
    with shared_out(tmp_path_factory, "twin", path=d / "twin") as twin_out:  # the session's short run
        run_pipeline(cfg, twin_out, progress=False)
    plan = _records_from_twin(cfg, d / "plan")
    gc.collect()
    assert not [o for o in gc.get_objects() if isinstance(o, DigitalTwin)]  # no twin reachable
    plant = load_recorded(d / "plan")
    res = run_pipeline(cfg, d / "rec", progress=False, use_cache=False, plant=plant)
    assert not [o for o in gc.get_objects() if isinstance(o, DigitalTwin)]
    twin = json.loads((d / "twin" / "results.json").read_text())
    rec = json.loads((d / "rec" / "results.json").read_text())
    return d, twin, rec, res, plan


def _diff(a, b, path, out):
    """Every value present in both, numbers to 1e-9 relative."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a.keys() & b.keys() - {"timings_s", "stage_timings_s", "time_s"}:  # seconds
            _diff(a[k], b[k], f"{path}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} vs {len(b)}")
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            _diff(x, y, f"{path}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if a != b and not abs(a - b) <= 1e-9 * max(abs(a), abs(b)):
            out.append(f"{path}: {a!r} vs {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} vs {b!r}")


def test_recorded_run_reproduces_the_twin_run(runs):
    _, twin, rec, _, plan = runs
    for section in ("kexp", "bla", "experiment", "weights", "identification", "fem_design",
                    "nominal", "validation", "robust", "frf", "figures"):
        bad = []
        _diff(twin[section], rec[section], section, bad)
        assert bad == [], bad[:10]
    assert rec["identification"] and rec["nominal"]["J_model"]["K9_NP"]["J9"] > 0
    assert rec["nominal"]["gamma9"] == pytest.approx(twin["nominal"]["gamma9"], rel=1e-9)
    assert plan.kexp.k == pytest.approx(twin["kexp"]["gain"], rel=1e-12)  # plan = run's K_exp


def test_robust_designs_are_the_twin_runs(runs):
    _, twin, rec, res, _ = runs
    assert "robust" in res.stages
    a, b = twin["robust"], rec["robust"]
    assert set(a) - set(b) == ROBUST_TRUTH_KEYS  # only the rows on the truth are missing
    for key in ("K4_RP", "K9_RP"):  # D-K: gamma and mu peak of every iteration
        da, db = a["dk"][key], b["dk"][key]
        assert db["iterations"] == da["iterations"] >= 1
        for field in ("gamma_per_iteration", "mu_peak_per_iteration", "best_peak_per_iteration"):
            np.testing.assert_allclose(db[field], da[field], rtol=1e-9, atol=0)
    for name in ("K_exp", "K4_NP", "K9_NP", "K4_RP", "K9_RP", "K9_RP_dc"):
        for pset in ("P4", "P9"):  # J_WC (refined) and J on the model
            wa, wb = a["J"][name]["J_wc"][pset], b["J"][name]["J_wc"][pset]
            assert (wa is None) == (wb is None), (name, pset)
            if wa is not None:
                assert wb == pytest.approx(wa, rel=1e-9), (name, pset)
        assert b["J"][name]["J_model"]["J9"] == pytest.approx(a["J"][name]["J_model"]["J9"],
                                                              rel=1e-9)
        assert "J_truth" in a["J"][name] and "J_truth" not in b["J"][name]
    assert b["truth"].startswith("left out") and b["steps"].startswith("predicted on the model")
    assert not any(k.endswith("_twin") for k in rec["figures"]["fig7_3_7_4"])
    assert not any(k.endswith("_truth_mag") for k in rec["figures"]["fig7_2"])


def test_exported_controllers_are_the_twin_runs(runs):
    d, *_ = runs
    for name in ("K_exp_identified", "K4_NP_identified", "K9_NP_identified",
                 "K9_NP_dc_identified", "K4_RP_robust", "K9_RP_robust", "K9_RP_dc_robust"):
        a = json.loads((d / "twin" / "controllers" / f"{name}.json").read_text())
        b = json.loads((d / "rec" / "controllers" / f"{name}.json").read_text())
        for key in ("A", "B", "C", "D"):
            np.testing.assert_allclose(np.array(b[key]), np.array(a[key]), rtol=1e-9, atol=0)


def test_truth_only_results_are_left_out_with_a_note(runs):
    d, twin, rec, res, _ = runs
    assert "twin" in twin and "twin" not in rec
    assert "best_achievable" in twin and "best_achievable" not in rec
    assert "best_achievable" not in res.stages and "robust" in res.stages
    for section in ("nominal", "fem_design"):
        assert "J_truth" in twin[section] and "J_truth" not in rec[section]
        assert rec[section]["steps"].startswith("predicted on the model")
    assert "Gy_true" not in rec["frf"] and "margins_truth" not in rec["kexp"]
    assert not any(k.endswith("_twin") for k in rec["figures"]["fig5_4_5_5"])
    html = (d / "rec" / "report.html").read_text()
    assert NO_TRUTH_NOTE.split(":")[0] in html and "predicted on the model" in html
    assert "Periodicity" in html
    rob = html.split("Robust control (Ch. 7)", 1)[1]
    assert "Table 7.1" in rob and "no truth: recorded data" in rob and "J9 truth" not in rob
    assert "The guarantee on the twin" not in rob and "Fig. 7.4" not in rob
    checks = rec["plant_source"]["records"]
    assert set(checks) == {"pilot", "detection_1", "detection_2", "identification_1",
                           "identification_2", "new_noise", "new_phases", "offset_grid",
                           "dense_low"}
    for c in checks.values():  # the twin's loop is u = K(r_y - y) + r_u to rounding
        assert c["controller_residual_a"] < 1e-12 < c["controller_tolerance_a"]
