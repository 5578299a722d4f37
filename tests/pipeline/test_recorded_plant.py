"""``[plant]`` in the configuration and the user's ``K_exp`` on recorded data (issue 10, item 3).

References: the schema's contract (every bad value is one message naming the key); the plan's
``K_exp`` (a plan made with ``kexp=K`` must be run with exactly ``K``: the same float gain and
matrices, through the JSON files that store them exactly); the loop of the twin, which is
``u = K_exp (r_y - y) + r_u`` to rounding (residual below 1e-12 A for the controller it ran with,
and far above the record's tolerance for any other).
"""

import json
from pathlib import Path

import control
import numpy as np
import pytest

from inferctl.cli.main import main
from inferctl.design.kexp import design_kexp
from inferctl.design.loop_controller import loop_controller
from inferctl.errors import DataError
from inferctl.experiment.plan import load_recorded
from inferctl.pipeline.config import ConfigError, load_config
from inferctl.pipeline.kexp_steps import kexp_params
from inferctl.pipeline.plan_kexp import planned_kexp
from inferctl.pipeline.run import run_pipeline
from inferctl.pipeline.stage_plan import plan_experiments, simulate_all
from inferctl.pipeline.stages import build_twin, engineer_model_stage

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
}
SHORT_TOML = """
[experiment]
duration_s = 40.0
n_transient_periods = 5
n_realizations = 2
detection_duration_s = 40.0
[identification]
order = 13
n_lawson = 10
order_range = [12, 13]
[step]
t_end_s = 0.4
[validation]
n_periods = 40
"""


def _user_kexp(cfg, crossover_hz):
    """A K_exp of eq. (4.19) tuned on the FEM model for another crossover than the run's 11 Hz."""
    fem = engineer_model_stage(cfg)
    return design_kexp(fem.sys[1, 0], params=kexp_params(cfg), crossover_hz=crossover_hz,
                       ts_s=1e-3)


@pytest.fixture(scope="module")
def user_plan(tmp_path_factory):
    cfg = load_config(overrides=SHORT)
    d = tmp_path_factory.mktemp("userplan")
    K = _user_kexp(cfg, 8.0)
    # the twin plays the target: detection records first, then the shaped identification
    plan, _ = simulate_all(cfg, d / "plan", build_twin(cfg), kexp=K)
    return cfg, d, K, plan


@pytest.mark.parametrize(("plant", "match"), [
    ({"kind": "hardware"}, 'plant.kind = "hardware": must be "twin" | "recorded"'),
    ({"data_dir": 3}, "plant.data_dir = 3: must be a string"),
    ({"kind": "recorded"}, 'plant.data_dir = "": must name the plan folder'),
    ({"kind": "recorded", "data_dir": "/nonexistent/plan"},
     'plant.data_dir = "/nonexistent/plan": the folder'),
])
def test_bad_plant_section_names_the_key(plant, match):
    with pytest.raises(ConfigError, match=match) as exc:
        load_config(overrides={"plant": plant})
    assert len(exc.value.problems) == 1 and "\n" not in exc.value.problems[0]


def test_data_dir_is_relative_to_the_config_files_folder(tmp_path, monkeypatch):
    (tmp_path / "setup" / "plan").mkdir(parents=True)
    f = tmp_path / "setup" / "my.toml"
    f.write_text('[plant]\nkind = "recorded"\ndata_dir = "plan"\n')
    monkeypatch.chdir(tmp_path)  # not the config's folder
    cfg = load_config(f)
    assert cfg.data["plant"] == {"kind": "recorded", "data_dir": str(tmp_path / "setup" / "plan"),
                                 "channels": "siso"}
    assert load_config().data["plant"] == {"kind": "twin", "data_dir": "",  # the default
                                           "channels": "siso"}


def test_plan_with_a_user_kexp_records_it_and_has_no_pilot(user_plan):
    _, d, K, plan = user_plan
    man = plan.manifest
    assert man["kexp"]["source"] == "user" and "pilot" not in man["experiments"]
    assert {"detection_1", "identification_2", "offset_grid"} <= set(man["experiments"])
    assert man["pending"]["experiments"] == []
    assert man["kexp"]["controller"]["gain"] == K.k
    assert not (d / "plan" / "controllers" / "K_exp_pilot.json").exists()
    got = planned_kexp(d / "plan")
    assert got is not None and got.k == K.k and got.params == K.params
    for m in ("A", "B", "C", "D"):  # exactly the controller the records were run with
        np.testing.assert_array_equal(getattr(got.K_discrete, m), getattr(K.K_discrete, m))
    # the record checks (u = K(e) + r_u) use it: the twin's loop, to rounding
    for name, chk in load_recorded(d / "plan").checks.items():
        assert chk.controller_residual_a < 1e-12 < chk.controller_tolerance_a, name


def test_recorded_run_uses_the_users_kexp_without_retuning(user_plan):
    cfg, d, K, _ = user_plan
    res = run_pipeline(cfg, d / "run", plant=d / "plan", progress=False, use_cache=False,
                       until="kexp_margins")
    r = json.loads(res.results_path.read_text())
    assert r["kexp"]["gain"] == K.k  # the user's gain, bit for bit (a re-tune gives ~11 Hz)
    assert r["kexp"]["source"].startswith("given with the records")
    assert r["kexp"]["pilot_periods"] == 0 and r["kexp"]["safety"]["pilot_attempts"] == []
    assert r["kexp"]["margins"]["crossover_hz"] == pytest.approx(8.0, rel=0.05)  # measured FRF


def test_records_of_a_user_plan_without_its_kexp_are_an_error(user_plan):
    cfg, d, _, _ = user_plan
    with pytest.raises(DataError, match="no pilot experiment to tune K_exp on"):
        run_pipeline(cfg, d / "run2", plant=load_recorded(d / "plan"), progress=False,
                     use_cache=False, until="kexp")


def test_a_kexp_that_did_not_run_in_the_records_is_an_error(user_plan):
    cfg, d, _, _ = user_plan
    other = _user_kexp(cfg, 6.0)
    with pytest.raises(DataError, match=r"identification_1\.npz: the record was not made with "
                                        "the K_exp of this run"):
        run_pipeline(cfg, d / "run3", plant=load_recorded(d / "plan"), kexp=other,
                     progress=False, use_cache=False, until="experiment")


def test_an_edited_kexp_file_is_an_error(user_plan, tmp_path):
    _, d, _, _ = user_plan
    plan = tmp_path / "plan"
    (plan / "controllers").mkdir(parents=True)
    for f in ("manifest.json",):
        (plan / f).write_text((d / "plan" / f).read_text())
    (plan / "signals").symlink_to(d / "plan" / "signals")
    c = json.loads((d / "plan" / "controllers" / "K_exp.json").read_text())
    c["D"] = (2 * np.asarray(c["D"])).tolist()
    (plan / "controllers" / "K_exp.json").write_text(json.dumps(c))
    with pytest.raises(DataError, match=r"K_exp\.json is not the K_exp of the manifest"):
        planned_kexp(plan)


def test_plant_section_and_cli_override_both_ways(user_plan, capsys):
    _, d, K, _ = user_plan
    rec_cfg = d / "rec.toml"
    rec_cfg.write_text(SHORT_TOML + '[plant]\nkind = "recorded"\ndata_dir = "plan"\n')
    twin_cfg = d / "twin.toml"
    twin_cfg.write_text(SHORT_TOML)
    # the config file's [plant]: the records of d/plan (relative to the file's folder)
    assert main(["run", "--config", str(rec_cfg), "--out", str(d / "o1"), "--until", "kexp",
                 "--quiet", "--no-cache"]) == 0
    r1 = json.loads((d / "o1" / "results.json").read_text())
    assert r1["plant_source"]["kind"] == "RecordedPlant" and r1["kexp"]["gain"] == K.k
    # --plant twin overrides the file's recorded plant
    assert main(["run", "--config", str(rec_cfg), "--plant", "twin", "--out", str(d / "o2"),
                 "--until", "plant", "--quiet", "--no-cache"]) == 0
    r2 = json.loads((d / "o2" / "results.json").read_text())
    assert "twin" in r2 and "plant_source" not in r2
    # --data on a twin config runs on the records
    assert main(["run", "--config", str(twin_cfg), "--data", str(d / "plan"), "--out",
                 str(d / "o3"), "--until", "kexp", "--quiet", "--no-cache"]) == 0
    r3 = json.loads((d / "o3" / "results.json").read_text())
    assert r3["kexp"]["gain"] == K.k
    assert Path(r3["config"]["plant"]["data_dir"]) == (d / "plan").resolve()
    # bad value on the command line, and --data with --plant twin: usage/config errors
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["run", "--plant", "hardware"])
    assert exc.value.code == 2
    assert main(["run", "--plant", "twin", "--data", str(d / "plan"), "--quiet"]) == 3
    assert "--data" in capsys.readouterr().err


def test_a_two_dof_loop_controller_travels_with_the_plan(tmp_path):
    # reference: the plan's files are the controller exactly (JSON keeps float64 to the bit);
    # the e_y part of K_exp_2dof.json must be K_exp.json (the loop the records run with)
    cfg = load_config(overrides=SHORT)
    K2 = _user_kexp(cfg, 8.0).K_discrete
    A, B, C, D = (np.asarray(m) for m in (K2.A, K2.B, K2.C, K2.D))
    K12 = control.ss(A, np.hstack([0.5 * B, B]), C, np.hstack([0.5 * D, D]), 1e-3)
    plan = plan_experiments(cfg, tmp_path / "plan", kexp=loop_controller(K12, label="2dof"))
    assert plan.manifest["kexp"]["controller"]["two_dof"] == "controllers/K_exp_2dof.json"
    got = planned_kexp(tmp_path / "plan")
    assert got is not None and got.K_two_dof is not None
    for m in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(got.K_two_dof, m), getattr(K12, m))
        np.testing.assert_array_equal(getattr(got.K_discrete, m), getattr(K2, m))
    # an edited loop part is refused
    p = tmp_path / "plan" / "controllers" / "K_exp_2dof.json"
    d = json.loads(p.read_text())
    d["D"][0][1] *= 1.001
    p.write_text(json.dumps(d))
    with pytest.raises(DataError, match=r"K_exp_2dof\.json: its e_y part"):
        planned_kexp(tmp_path / "plan")
