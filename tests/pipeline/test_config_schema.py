"""The typed configuration schema: every case of issue 11 is an error (or a warning) with a
message naming the key, the value, the rule and a fix, raised before anything is computed.

References: the twin samples at 1 kHz (TwinParams.ts_s = 1 ms, Sec. 2.1), so Nyquist is
500 Hz; the default excitation has 499 harmonics 1..499 Hz (Sec. 2.2.3), so the highest
order the schema allows is 499 // 2 = 249.
"""

import tomllib

import pytest

from inferctl.errors import DataError
from inferctl.pipeline.config import ConfigError, default_config, default_config_text, load_config
from inferctl.pipeline.config_schema import KEYS, MIN_USEFUL_PERIODS

CASES = [
    # (overrides, substrings the message must contain)
    ({"seed": -1}, ["seed = -1", "integer >= 0", "fix: e.g. seed = 2010"]),
    ({"seed": 7.9}, ["seed = 7.9", "must be an integer", "would be truncated", "fix:"]),
    ({"seed": float("nan")}, ["seed = nan", "must be an integer", "fix:"]),
    ({"seed": True}, ["seed = true", "got a boolean"]),
    ({"experiment": {"duration_s": float("nan")}}, ["experiment.duration_s = nan", "finite number > 0"]),
    ({"experiment": {"duration_s": float("inf")}}, ["experiment.duration_s = inf", "finite number"]),
    ({"experiment": {"duration_s": 0}}, ["experiment.duration_s = 0", "> 0", "fix:"]),
    ({"experiment": {"period_s": 0}}, ["experiment.period_s = 0", "> 0", "fix:"]),
    ({"experiment": {"f_max_hz": 600}},
     ["experiment.f_max_hz = 600.0", "Nyquist frequency 500 Hz", "fix: experiment.f_max_hz = 499"]),
    ({"experiment": {"f_max_hz": 500}}, ["experiment.f_max_hz = 500.0", "below the Nyquist"]),
    ({"twin": {"noise": "no"}}, ['twin.noise = "no"', "true or false", "fix: e.g. twin.noise = true"]),
    ({"identification": {"n_lawson": 2.5}},
     ["identification.n_lawson = 2.5", "must be an integer", "would be truncated"]),
    ({"identification": {"order": 500}},
     ["identification.order = 500", "at most 249", "499 excited frequencies", "fix:"]),
    ({"kexp": {"crossover_hz": 600}},
     ["kexp.crossover_hz = 600.0", "Nyquist frequency 500 Hz", "excited grid 1..499 Hz", "fix:"]),
    ({"kexp": {"crossover_hz": 0.5}}, ["kexp.crossover_hz = 0.5", "inside the excited FRF grid 1..499"]),
    ({"identification": {"order_range": [14, 5]}},
     ["identification.order_range = [14, 5]", "ascending", "fix: identification.order_range = [5, 14]"]),
    ({"identification": {"order_range": []}}, ['order = "auto" needs a range', "fix:"]),
    ({"identification": {"order": 0}}, ["identification.order = 0", '"auto" or an integer >= 1']),
    ({"experiment": {"duration_s": 10.5}}, ["experiment.duration_s = 10.5", "integer number of periods"]),
    ({"experiment": {"duration_s": 11.0, "n_realizations": 1, "detection_duration_s": 0.0}},
     ["11 periods, 1 after the 10 transient", "at least 2", "experiment.duration_s >= 12"]),
    ({"experiment": {"duration_s": 40.0}}, ["5 periods per realization (experiment.n_realizations = 8)",
                                            "experiment.duration_s >= 96"]),
    ({"experiment": {"n_realizations": 1}}, ["experiment.detection_duration_s = 1200.0 needs "
                                             "experiment.n_realizations >= 2"]),
    ({"experiment": {"distortion_ratio_max": 0.5}}, ["experiment.distortion_ratio_max = 0.5",
                                                     "0 (off) or > 1"]),
    ({"weights": {"alpha": "one"}}, ['weights.alpha = "one"', "finite number > 0"]),
    ({"weights": {"beta3": 2.0}}, ["weights.beta3 = 2.0", "unknown configuration key"]),
    ({"twin": {"params": {"zeta": 0.01}}}, ["twin.params.zeta is not a parameter of the twin", "fix:"]),
    ({"twin": {"params": {"ts_s": 0}}}, ["twin.params.ts_s = 0", ">= 1e-06 and <= 1", "fix:"]),
    ({"twin": {"params": {"sensor_gains": [1.0, 1.0]}}},
     ["twin.params.sensor_gains = [1.0, 1.0]", "list of 3 finite numbers", "fix: e.g."]),
    ({"twin": {"params": {"material": {"density_kg_m3": -1.0}}}},
     ["twin.params.material.density_kg_m3 = -1.0", "must be a finite number >= 10"]),
    ({"twin": {"params": {"delay_samples": 1.5}}}, ["twin.params.delay_samples = 1.5", "integer"]),
    ({"experiment": "x"}, ['experiment = "x"', "must be a table"]),
    ({"step": {"t_step_s": 2.0}}, ["step.t_step_s = 2.0", "before step.t_end_s"]),
]


@pytest.mark.parametrize(("overrides", "parts"), CASES, ids=[str(c[0]) for c in CASES])
def test_each_case_is_an_error_naming_key_value_rule_fix(overrides, parts):
    with pytest.raises(ConfigError) as exc:
        load_config(overrides=overrides)
    msg = str(exc.value)
    assert isinstance(exc.value, DataError)
    assert "\n" not in msg
    for part in parts:
        assert part in msg, (part, msg)


def test_twelve_seconds_is_a_warning_not_an_error():
    # --duration 12: 12 periods - 10 transient = 2 for the covariance (issue 11: FRF error 0.40)
    cfg = load_config(overrides={"experiment": {"duration_s": 12.0, "n_realizations": 1,
                                                "detection_duration_s": 0.0}})
    assert len(cfg.warnings) == 1
    assert "only 2 periods for the FRF covariance" in cfg.warnings[0]
    assert f"experiment.duration_s >= {10 + MIN_USEFUL_PERIODS}" in cfg.warnings[0]
    assert load_config().warnings == ()


def test_values_are_not_changed_silently():
    # an int where a float goes is converted; nothing else is
    cfg = load_config(overrides={"experiment": {"duration_s": 600}, "seed": 7})
    assert cfg.data["experiment"]["duration_s"] == 600.0
    assert isinstance(cfg.data["experiment"]["duration_s"], float)
    assert cfg.data["seed"] == 7 and isinstance(cfg.data["seed"], int)


def test_all_problems_are_collected():
    with pytest.raises(ConfigError) as exc:
        load_config(overrides={"seed": -1, "twin": {"noise": "no"}})
    assert len(exc.value.problems) == 2
    assert "and 1 more problem" in str(exc.value)


def test_default_text_has_a_comment_per_key_and_parses_to_the_defaults():
    text = default_config_text()
    assert tomllib.loads(text) == default_config()
    for full, key in KEYS.items():
        name = full.rsplit(".", 1)[-1]
        assert f"# {name}: {key.meaning} [{key.unit}]; allowed: " in text, full
    # [twin.params]: every parameter of TwinParams commented out with its default (ts_s = 1 ms)
    assert "# ts_s = 0.001    # sampling time in s (1 ms); float, default 0.001" in text
    assert "# zeta_flexible = 0.008    # damping ratio of the flexible modes" in text
    assert "# material.youngs_modulus_pa = 194800000000.0" in text


def test_twin_params_types():
    cfg = load_config(overrides={"twin": {"params": {"zeta_flexible": 0.01, "delay_samples": 2}}})
    assert cfg.data["twin"]["params"] == {"zeta_flexible": 0.01, "delay_samples": 2}
    with pytest.raises(ConfigError, match="zeta_flexible"):
        load_config(overrides={"twin": {"params": {"zeta_flexible": "high"}}})


def test_twin_sampling_time_sets_nyquist():
    # ts_s = 2 ms -> Nyquist 250 Hz: the default f_max 499 Hz is now above it
    with pytest.raises(ConfigError, match="Nyquist frequency 250 Hz"):
        load_config(overrides={"twin": {"params": {"ts_s": 2e-3}}})


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "nope.toml")
    p = tmp_path / "bad.toml"
    p.write_text("seed = = 3\n")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        load_config(p)
    p.write_bytes(b"\xff\xfe seed = 3")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        load_config(p)
