"""The self-check and the run's answer on a real (short) run of the main job.

The configuration is the short run of ``tests/pipeline/test_robust_stage.py`` (40 s experiments,
order 13, 2 D-K iterations on 40 frequencies): every stage of the default graph runs, robust
included, in about a minute unloaded.  References: issue 18 (the invariants hold on a real run;
the first screen, the manifest and ``controllers/README.md`` name the recommended controller,
which passes its own rule); the step metrics of ``design.step_metrics`` agree with the older
``steps_twin`` figures (same series: final value within the noise of one sample, 2 % settling
the same band as the older figure, which takes the last sample, not a 10 % mean).
"""

import json

import pytest

from helpers.shared_cache import shared_out
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline
from inferctl.report.invariants import check_invariants

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
    "robust": {"dk_max_iter": 2, "dscale_max_order": 2, "n_freq": 40, "reduce": False},
}

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    with shared_out(tmp_path_factory, "invariants") as out:  # the session's short run
        run_pipeline(load_config(overrides=SHORT), out, progress=False)
    return out, json.loads((out / "results.json").read_text())


def test_invariants_hold_on_a_real_run(run):
    """On main 1ad9c75 this finds K_exp's J_WC(P9) 154.49 < J9 154.58 and J_WC(P4) 95.75 < J4
    95.96: the worst-case grid misses the nominal's peak, fixed in robust/ by another change."""
    _, r = run
    found = [str(v) for v in check_invariants(r)]
    assert found == [], found
    assert r["invariants"] == []  # what the run stored and showed in the report


def test_the_run_names_the_recommended_controller_everywhere(run):
    out, r = run
    rec = r["summary"]["recommended"]
    name = rec["name"]
    cand = r["summary"]["candidates"][name]
    assert cand["robustly_stable"] and cand["stable_on_twin"]
    assert cand["tracks"] or rec["caveat"] == "no controller tracks z"
    assert (out / rec["export_file"]).is_file()
    assert json.loads((out / rec["export_file"]).read_text())["recommended"] is True
    assert f"Deploy {name}" in (out / "report.html").read_text()
    assert json.loads((out / "manifest.json").read_text())["recommended"]["name"] == name
    readme = (out / "controllers" / "README.md").read_text()
    assert rec["export_file"] in readme
    for p in (out / "controllers").glob("*.json"):
        assert f"| `{p.stem}` |" in readme


def test_step_metrics_for_every_controller_on_model_and_twin(run):
    _, r = run
    step = r["config"]["step"]["step_m"]
    window = r["config"]["step"]["t_end_s"] - r["config"]["step"]["t_step_s"]
    for sec in ("nominal", "robust"):
        sm = r[sec]["step_metrics"]
        assert set(sm["model"]) == set(r[sec]["steps_model"])
        assert set(sm["twin"]) == set(r[sec]["steps_twin"])
        for name, m in sm["twin"].items():
            old = r[sec]["steps_twin"][name]["z"]
            if m is None:
                assert old is None
                continue
            # the older figure is the last sample, the new one the mean of the last 10 %; once the
            # loop has settled (before the last 10 %) both lie in the +-2 % band around the step
            if old["settling_time_s"] is not None and old["settling_time_s"] < 0.9 * window:
                assert abs(m["final_ratio"] - old["final_m"] / step) <= 2 * 0.02 + 1e-12
                assert m["settling_time_s"] is not None
            assert m["tracks"] == (abs(m["final_ratio"] - 1) <= 0.01)
