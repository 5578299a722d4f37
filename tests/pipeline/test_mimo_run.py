"""The MIMO main job end to end (issue 20): over-actuated twin run, its plan, the recorded run.

A SHORT configuration (``a1, a2, a3`` in, ``s1, s3`` measured, ``z = s2``; 124 lines, 4 + 8 kept
periods, one order, 4 Lawson iterations, one D-K iteration of ``K9_RP`` only) keeps it under a
minute.  References:

- the recorded run serves the very samples the twin wrote (``.npz`` of float64, read back
  bitwise), so every FRF is bit-identical and every number downstream must agree with the twin
  run to 1e-9 relative (as ``test_recorded_run.py`` for SISO; the slack covers nothing but the
  order of operations, which is the same); truth-only results are absent (``None``), not faked;
- the guarantee ``J(truth) <= J_WC`` is a property wherever ``J_WC`` is finite and the truth is
  inside the overbounds (no tolerance), and issue 20 requires the set to hold the truth on
  >= 97 % of the lines;
- the default configuration still picks the SISO graph (its numbers: ``test_pipeline_run.py``).
"""

import json

import numpy as np
import pytest

from inferctl.pipeline.config import ConfigError, load_config
from inferctl.pipeline.graph import STAGES
from inferctl.pipeline.mimo_graph import MIMO_STAGES, graph_for
from inferctl.pipeline.mimo_plan import plan_mimo_experiments, simulate_mimo_plan
from inferctl.pipeline.run import run_pipeline

SHORT = {
    "twin": {"nonlinearity": False},
    "plant": {"channels": "over_actuated"},
    "mimo": {"n_periods": 6, "n_transient_periods": 2, "validation_n_periods": 10,
             "nu_range": [7, 7], "n_lawson": 4, "dk_max_iter": 1, "dk_max_order": 1,
             "dk_stride": 8, "robust_problems": "nine"},
}


def _close(a, b, path, out):
    """Collect the leaves of ``a`` that differ from ``b`` by more than 1e-9 relative."""
    if isinstance(a, dict):
        for k, v in a.items():
            _close(v, b[k], f"{path}.{k}", out)
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            _close(u, v, f"{path}[{i}]", out)
    elif isinstance(a, float) and isinstance(b, float):
        if not (a == b or abs(a - b) <= 1e-9 * max(abs(a), abs(b))):
            out.append((path, a, b))
    elif a != b:
        out.append((path, a, b))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    cfg = load_config(overrides=SHORT)
    d = tmp_path_factory.mktemp("mimo")
    run_pipeline(cfg, d / "twin", progress=False, use_cache=False)
    plan_mimo_experiments(cfg, d / "plan")
    simulate_mimo_plan(cfg, d / "plan")
    run_pipeline(cfg, d / "rec", progress=False, use_cache=False, plant=d / "plan")
    twin = json.loads((d / "twin" / "results.json").read_text())
    rec = json.loads((d / "rec" / "results.json").read_text())
    return twin, rec, d


def test_the_graph_is_chosen_by_the_channels():
    assert graph_for(load_config()) is STAGES
    assert graph_for(load_config(overrides=SHORT)) is MIMO_STAGES


def test_the_twin_run_is_graded_on_the_truth(runs):
    twin, _, _ = runs
    assert [s["name"] for s in twin["stages"]] == [s.name for s in MIMO_STAGES]
    assert twin["mimo_plant"]["kexp"]["truth_spectral_radius"] < 1
    assert twin["mimo_identification"]["chosen_order"] == 21
    for blk in ("delta_z", "delta_u"):
        assert twin["mimo_validation"][blk]["truth_in_overbound"] >= 0.97
    g = twin["mimo_truth"]["guarantee"]
    assert twin["mimo_truth"]["truth_inside_overbounds"] == 1.0
    # [mimo] compare is off by default: the comparison stage says so instead of running
    assert twin["mimo_comparison"]["computed"] is False
    assert g["K9_NP"]["J_wc"] is not None     # finite on the column-scaled set
    for name, row in g.items():
        if row["J_wc"] is not None:
            assert row["holds"] is True, name
            assert row["J_truth"] <= row["J_wc"], name
    # on this short set (4 + 8 kept periods) the one-iteration D-K may find no robustly stable
    # K9_RP; the stage then records why instead of failing the run
    rob = twin["mimo_robust"]
    assert ("K9_RP" in rob["J_wc"]) != ("K9_RP" in rob["failures"])
    for wc in rob["J_wc"].values():
        if wc["upper"] is not None:
            assert wc["lower"] <= wc["upper"] * (1 + 1e-9)


def test_the_recorded_run_reproduces_the_twin_run(runs):
    twin, rec, d = runs
    assert rec["mimo_plant"]["kind"] == "recorded" and "mimo_truth" not in rec
    assert set(rec["mimo_plant"]["record_checks"]) == {p.stem for p in (d / "plan" / "records").glob("*.npz")}
    diffs: list = []
    for sec in ("mimo_experiment", "mimo_identification", "mimo_nominal", "mimo_validation",
                "mimo_robust"):
        a, b = twin[sec], rec[sec]
        for key, value in a.items():
            if b[key] is None and value is not None:   # truth-only: left out on recorded data
                assert key in ("truth", "model_truth", "J_truth", "truth_spectral_radius"), key
                continue
            kept = value
            if isinstance(value, dict):
                kept = {k: v for k, v in value.items()
                        if not (b[key].get(k) is None and v is not None)}
            _close(kept, b[key], f"{sec}.{key}", diffs)
    assert not diffs, diffs[:5]
    assert rec["mimo_validation"]["delta_u"]["truth_in_overbound"] is None


def test_a_plan_of_other_channels_is_refused(runs):
    _, _, d = runs
    other = load_config(overrides={**SHORT, "plant": {"channels": "a1_a3"},
                                   "mimo": {**SHORT["mimo"], "nu_range": [9, 9]}})
    with pytest.raises(Exception, match="channels"):
        run_pipeline(other, d / "rec_other", progress=False, plant=d / "plan")


@pytest.mark.parametrize(("over", "key"), [
    ({"plant": {"channels": "a1_a9"}}, "plant.channels"),
    ({"plant": {"channels": {"inputs": ["a1", "a1"], "outputs": ["s1"],
                             "performance": ["s2"]}}}, "plant.channels"),
    ({"plant": {"channels": "over_actuated"}, "mimo": {"matrix": "hadamard"}}, "mimo.matrix"),
    ({"plant": {"channels": "a1_a3"}, "mimo": {"nu_range": [80, 90]}}, "mimo.nu_range"),
    ({"plant": {"channels": "a1_a3"}, "mimo": {"n_periods": 3}}, "mimo.n_periods"),
])
def test_bad_mimo_configuration_is_one_line_naming_the_key(over, key):
    with pytest.raises(ConfigError) as exc:
        load_config(overrides=over)
    msg = exc.value.problems[0]
    assert msg.startswith(key) and "\n" not in msg


def test_a_channels_table_is_accepted():
    cfg = load_config(overrides={"plant": {"channels": {
        "inputs": ["a1", "a3"], "outputs": ["s1", "s3"], "performance": ["s2"]}}})
    assert graph_for(cfg) is MIMO_STAGES
    assert np.isfinite(cfg.data["mimo"]["null_scale"])
