"""The iteration of identification and control on the twin, and the same step from records (issue 21).

References: step 0 is the normal run (the short run of tests/pipeline/test_robust_stage.py with
the reduction on); step 1's experiments run with the loop part ``K2`` of step 0's ``K9_RP_red``
(its exported file, matrix for matrix: the JSON files store the floats exactly); the recorded
path (``plan --kexp-from``, records played by the twin with the twin run's noise seeds, a run on
the records) serves the very samples of the twin's step, so its identification, validation and
robust designs must agree with the twin's step to 1e-9 relative (the tolerance of
tests/pipeline/test_recorded_run.py for the same reason: only the order of float operations may
differ); the truth-only values are left out on the records.

The module takes 7-12 minutes on two cores (two full short runs, the robust stage with a
35-state controller in the dual-Youla set, and the recorded step), more than the whole default
suite's budget, so it runs only with ``INFERCTL_FULL_TESTS=1`` (docs/iterate.md); the rules of
the iteration are tested fast in ``tests/pipeline/test_iterate_rules.py``.
"""

import json
import math
import os
import shutil

import numpy as np
import pytest

from helpers.shared_cache import shared_out
from inferctl.cli.main import main
from inferctl.design.loop_controller import LoopController
from inferctl.experiment.plan import load_controller
from inferctl.pipeline.config import load_config
from inferctl.pipeline.iterate import (
    IterateOptions,
    iterate,
    iteration_from_folders,
    step_controller,
)
from inferctl.pipeline.plan_kexp import planned_kexp
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stage_plan import simulate_all
from inferctl.pipeline.stages import build_twin

SHORT = {  # tests/pipeline/test_robust_stage.py's configuration (stages up to validation shared),
    # with the reduced K9_RP: the loop controller's order enters the dual-Youla set of every step
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
    "robust": {"dk_max_iter": 2, "dscale_max_order": 2, "n_freq": 40, "reduce": True},
}
CTRL = "K9_RP_red"
OPTS = IterateOptions(max_steps=2, rel_tol=0.0, controller=CTRL)
LABEL0 = f"{CTRL} of step 0 (K2 in the loop, r_z = 0; [K1, K2] in the criterion)"

# two short main jobs and one run on records: about 7-12 min on two cores, opt-in
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(os.environ.get("INFERCTL_FULL_TESTS") != "1",
                                 reason="7-12 min on two cores: set INFERCTL_FULL_TESTS=1 "
                                        "(docs/iterate.md)")]


@pytest.fixture(scope="module")
def it(tmp_path_factory):
    cfg = load_config(overrides=SHORT)
    d = tmp_path_factory.mktemp("iterate")
    with shared_out(tmp_path_factory, "iterate", path=d / "it" / "step_0"):
        res = iterate(cfg, d / "it", options=OPTS)
    return cfg, d, res


def _results(folder):
    return json.loads((folder / "results.json").read_text())


def test_two_steps_on_the_twin_with_the_previous_controller_in_the_loop(it):
    _, d, res = it
    assert [r.step for r in res.records] == [0, 1], res.stop_reason
    r0, r1 = _results(d / "it" / "step_0"), _results(d / "it" / "step_1")
    assert "loop_controller" not in r0["kexp"] and r0["kexp"]["pilot_periods"] > 0
    assert r1["kexp"]["loop_controller"] == LABEL0 and r1["kexp"]["pilot_periods"] == 0
    assert res.records[1].in_loop == LABEL0
    # the loop part of step 0's K9_RP_red, matrix for matrix, from its exported file
    K = step_controller(d / "it" / "step_0", CTRL)
    c = load_controller(d / "it" / "step_0" / "controllers" / f"{CTRL}_robust.json")
    np.testing.assert_array_equal(K.K_discrete.B, np.asarray(c.B)[:, [1]])
    np.testing.assert_array_equal(K.K_discrete.A, c.A)
    # the record is the step's results.json
    doc = json.loads((d / "it" / "iteration.json").read_text())
    assert [s["step"] for s in doc["steps"]] == [0, 1] and doc["stop_reason"] == res.stop_reason
    for rec, r in zip(res.records, (r0, r1), strict=True):
        J = r["robust"]["J"][CTRL]
        assert rec.J_wc == (math.inf if J["J_wc"]["P9"] is None else J["J_wc"]["P9"])
        assert rec.J_truth == J["J_truth"]["J9"]
        assert rec.ratio_best == pytest.approx(J["J_truth"]["J9"] / r["best_achievable"]["J9_truth"],
                                               rel=1e-15)
    # monotone safeguard: the best step has the smallest guaranteed J_WC
    assert res.best.J_wc == min(r.J_wc for r in res.records)
    assert (d / "it" / "iteration.html").read_text().count("<table") >= 1


def test_the_recorded_step_reproduces_the_twins_step(it, tmp_path):
    cfg, d, _ = it
    K = step_controller(d / "it" / "step_0", CTRL)
    plan, _ = simulate_all(cfg, tmp_path / "plan", build_twin(cfg), kexp=K)
    rec_k = plan.manifest["kexp"]["controller"]
    assert {k: rec_k[k] for k in ("kind", "label", "ts_s")} == {"kind": "loop", "label": LABEL0,
                                                                "ts_s": K.ts_s}
    # the excitation gain that keeps step 0's plant input travels with the plan, exactly, and
    # so does the whole [K1, K2] of the criterion
    assert rec_k["excitation_gain"] == K.excitation_gain.to_json()
    assert rec_k["two_dof"] == "controllers/K_exp_2dof.json"
    assert "pilot" not in plan.manifest["experiments"]
    got = planned_kexp(tmp_path / "plan")
    assert isinstance(got, LoopController) and got.label == LABEL0
    np.testing.assert_array_equal(got.K_discrete.A, K.K_discrete.A)
    np.testing.assert_array_equal(got.excitation_gain.gain, K.excitation_gain.gain)
    rec = tmp_path / "rec"
    rec.mkdir()
    (rec / "step_0").symlink_to(d / "it" / "step_0", target_is_directory=True)
    run_pipeline(cfg, rec / "step_1", plant=tmp_path / "plan", progress=False)
    a, b = _results(d / "it" / "step_1"), _results(rec / "step_1")
    assert "twin" not in b and b["kexp"]["loop_controller"] == LABEL0
    for path in (("identification", "hinf_fit_error"), ("validation", "overbound_u", "medians"),
                 ("validation", "overbound_z", "medians"), ("robust", "J", CTRL, "J_model", "J9"),
                 ("robust", "J", CTRL, "J_wc", "P9"), ("figures", "fig6_9", "overbound_u")):
        x, y = a, b
        for p in path:
            x, y = x[p], y[p]
        np.testing.assert_allclose(np.asarray(y, dtype=float), np.asarray(x, dtype=float),
                                   rtol=1e-9, atol=0.0, err_msg=str(path))
    # the iteration continues from the files: the recorded step is accepted as step 1
    res = iteration_from_folders(rec, options=OPTS)
    assert [r.step for r in res.records] == [0, 1]
    assert res.records[1].J_wc == pytest.approx(_results(d / "it" / "step_1")["robust"]["J"]
                                                [CTRL]["J_wc"]["P9"], rel=1e-9)
    assert res.records[1].J_truth is None  # no truth on records


def test_cli_plan_kexp_from_writes_the_next_steps_experiments(it, tmp_path, capsys):
    _, d, _ = it
    assert main(["plan", "--kexp-from", str(d / "it" / "step_0"), "--controller", CTRL,
                 "--out", str(tmp_path / "p")]) == 0
    man = json.loads((tmp_path / "p" / "manifest.json").read_text())
    assert man["kexp"]["source"] == "user" and man["kexp"]["controller"]["label"] == LABEL0
    assert main(["iterate", "--out", str(d / "it"), "--from-folders", "--max-steps", "2",
                 "--rel-tol", "0", "--controller", CTRL]) == 0
    assert "step 1:" in capsys.readouterr().out
    shutil.rmtree(tmp_path / "p")
