"""The whole method on recorded data (issue 10): records made by the twin, loaded without it.

Reference: the twin run of the same configuration.  The recorded plant serves the very records
the twin produced, so the FRF is bit-identical and everything downstream (K_exp, weights,
identification, designs, exported controllers) must agree to 1e-9 relative; truth-only results
are left out, not faked.
"""

import gc
import json

import numpy as np
import pytest

from inferctl.experiment.plan import load_recorded
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stage_plan import plan_experiments, simulate_all, simulate_plan
from inferctl.pipeline.stage_recorded_report import NO_TRUTH_NOTE
from inferctl.pipeline.stages import build_twin
from inferctl.plant.twin import DigitalTwin

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
}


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
    # the twin run up to validation: the robust stage is not (yet) in the recorded graph
    run_pipeline(cfg, d / "twin", progress=False, use_cache=False, until="validation")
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
        for k in a.keys() & b.keys() - {"timings_s", "stage_timings_s"}:  # seconds, not results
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
                    "nominal", "validation", "frf", "figures"):
        bad = []
        _diff(twin[section], rec[section], section, bad)
        assert bad == [], bad[:10]
    assert rec["identification"] and rec["nominal"]["J_model"]["K9_NP"]["J9"] > 0
    assert rec["nominal"]["gamma9"] == pytest.approx(twin["nominal"]["gamma9"], rel=1e-9)
    assert plan.kexp.k == pytest.approx(twin["kexp"]["gain"], rel=1e-12)  # plan = run's K_exp


def test_exported_controllers_are_the_twin_runs(runs):
    d, *_ = runs
    for name in ("K_exp_identified", "K4_NP_identified", "K9_NP_identified",
                 "K9_NP_dc_identified"):
        a = json.loads((d / "twin" / "controllers" / f"{name}.json").read_text())
        b = json.loads((d / "rec" / "controllers" / f"{name}.json").read_text())
        for key in ("A", "B", "C", "D"):
            np.testing.assert_allclose(np.array(b[key]), np.array(a[key]), rtol=1e-9, atol=0)


def test_truth_only_results_are_left_out_with_a_note(runs):
    d, twin, rec, res, _ = runs
    assert "twin" in twin and "twin" not in rec
    assert "best_achievable" in twin and "best_achievable" not in rec
    assert "best_achievable" not in res.stages and "robust" not in res.stages
    for section in ("nominal", "fem_design"):
        assert "J_truth" in twin[section] and "J_truth" not in rec[section]
        assert rec[section]["steps"].startswith("predicted on the model")
    assert "Gy_true" not in rec["frf"] and "margins_truth" not in rec["kexp"]
    assert not any(k.endswith("_twin") for k in rec["figures"]["fig5_4_5_5"])
    html = (d / "rec" / "report.html").read_text()
    assert NO_TRUTH_NOTE.split(":")[0] in html and "predicted on the model" in html
    assert "Periodicity" in html
    checks = rec["plant_source"]["records"]
    assert set(checks) == {"pilot", "detection_1", "detection_2", "identification_1",
                           "identification_2", "new_noise", "new_phases", "offset_grid"}
    for c in checks.values():  # the twin's loop is u = K(r_y - y) + r_u to rounding
        assert c["controller_residual_a"] < 1e-12 < c["controller_tolerance_a"]
