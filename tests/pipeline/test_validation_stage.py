"""End-to-end: the ``validation`` stage (thesis Ch. 6) in the main job, on a short run.

References: issue 8 item 8 (the keys of ``results["validation"]``) and its "What it must
show" (``min_ratio >= 1``: the overbound lies above every point of the selected gamma;
coverages are fractions); Sec. 6.2.2 (four data sets, the first one the identification
experiment itself; the offset grid's lines at 0.5 Hz + k Hz with a 2 s period, so half as
many periods); the disc geometry of docs/validation.md Sec. 3 (the smallest ``|Delta|`` of a
set is at most its largest, so ``gamma <= gamma_consistent`` and the coverage of the
consistent gamma is at least that of the smallest); SPEC's cache contract (a changed
validation option recomputes only the validation).
"""

import json

import numpy as np
import pytest

from helpers.shared_cache import shared_out
from inferctl.errors import DataError
from inferctl.experiment.datasets import (
    DATASET_NAMES,
    DENSE_NAME,
    MultisineSpec,
    run_validation_experiments,
    validation_experiments,
)
from inferctl.experiment.schedule import LOW_AMPLITUDE_NAME
from inferctl.pipeline.config import load_config
from inferctl.pipeline.run import run_pipeline

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 13, "n_lawson": 10, "order_range": [12, 13]},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 40},
}

OVERBOUND_KEYS = {"order", "tightness_median", "tightness_p90", "min_ratio", "model"}
COVERAGE_KEYS = {"gamma_u", "gamma_z", "gamma_u_consistent", "gamma_z_consistent", "overbound_u",
                 "overbound_z"}


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    with shared_out(tmp_path_factory, "val") as out:  # the session's short run, to validation
        res = run_pipeline(load_config(overrides=SHORT), out, progress=False, until="validation")
    return out, res, json.loads((out / "results.json").read_text())


def _arr(x):
    return np.array([np.nan if v is None else v for v in x], dtype=float)


def test_results_have_the_validation_section_of_issue_8(first_run):
    _, res, r = first_run
    assert res.stages[-1] == "validation"
    v = r["validation"]
    assert v["probability"] == 0.99 and v["bound"] == "consistent"
    # the four data sets of Sec. 6.2.2 and the dense fifth (issue 16 item 4, default config)
    assert tuple(v["datasets"]) == (*DATASET_NAMES, DENSE_NAME)
    for name in (*DATASET_NAMES, DENSE_NAME):
        d = v["per_dataset"][name]
        f = _arr(d["freqs_hz"])
        for k in ("gamma_u", "gamma_z", "gamma_u_consistent", "gamma_z_consistent"):
            assert _arr(d[k]).shape == f.shape, (name, k)
        for blk in ("u", "z"):  # min |Delta| <= max |Delta| over the same consistent set
            assert np.all(_arr(d[f"gamma_{blk}"]) <= _arr(d[f"gamma_{blk}_consistent"]) * (1 + 1e-9))
    # Sec. 6.2.2: the identification data set is the experiment stage's FRF, the offset grid
    # has lines at k + 0.5 Hz (2 s period, half as many periods)
    np.testing.assert_allclose(_arr(v["per_dataset"]["identification"]["freqs_hz"]),
                               _arr(r["frf"]["freqs_hz"]), rtol=1e-12)
    gy = r["figures"]["fig6_6"]["Gy"]
    gy_frf = r["frf"]["Gy"]
    np.testing.assert_allclose(np.asarray(gy["real"]) + 1j * np.asarray(gy["imag"]),
                               np.asarray(gy_frf["real"]) + 1j * np.asarray(gy_frf["imag"]),
                               rtol=1e-5)  # figure data: 6 significant digits
    np.testing.assert_allclose(_arr(v["per_dataset"]["offset_grid"]["freqs_hz"]),
                               np.arange(1.0, 499.0) + 0.5)
    # dense set: 20 s periods, ceil(5 / 20) = 1 dropped, at least 2 kept: max(40 // 20, 1 + 2)
    np.testing.assert_allclose(_arr(v["per_dataset"][DENSE_NAME]["freqs_hz"]),
                               np.arange(20, 601) / 20.0, rtol=1e-12)
    assert v["n_periods"] == {"identification": 40, "new_noise": 40, "new_phases": 40,
                              "offset_grid": 20, DENSE_NAME: 3}
    for blk, max_order in (("u", 8), ("z", 15)):
        ob = v[f"overbound_{blk}"]
        assert set(ob) >= OVERBOUND_KEYS
        assert 1 <= ob["order"] <= max_order
        assert ob["min_ratio"] >= 1.0 - 1e-9          # |W| >= gamma at every data point
        assert ob["tightness_p90"] >= ob["tightness_median"] >= ob["min_ratio"] - 1e-9
        assert len(ob["model"]["poles_hz"]) == ob["order"]
        assert ob["model"]["ts_s"] == pytest.approx(1e-3)
    cov = v["coverage_truth"]
    assert set(cov) == COVERAGE_KEYS
    assert all(0.0 <= c <= 1.0 for c in cov.values())
    for blk in ("u", "z"):
        assert cov[f"gamma_{blk}_consistent"] >= cov[f"gamma_{blk}"]
    assert set(v["truth_outside_hz"]) == COVERAGE_KEYS
    assert {"fig6_5", "fig6_6", "fig6_9", "fig6_10", "fig6_11", "fig6_12"} <= set(r["figures"])
    html = (first_run[0] / "report.html").read_text()
    assert "Model validation (Ch. 6)" in html
    for fig in ("Fig. 6.5", "Fig. 6.6", "Fig. 6.9", "Fig. 6.10", "Fig. 6.11", "Fig. 6.12"):
        assert f"<b>{fig}.</b>" in html, fig


def test_changing_the_probability_recomputes_only_the_validation(first_run):
    out, first, r0 = first_run
    # the first run computed or (shared session cache) loaded the validation stage
    assert "validation" in set(first.cache_misses) | set(first.cache_hits)
    cfg = load_config(overrides={**SHORT, "validation": {"n_periods": 40, "probability": 0.9}})
    res = run_pipeline(cfg, out, progress=False, until="validation")
    assert set(res.cache_misses) == {"validation"}
    assert set(res.cache_hits) == (set(first.cache_hits) | set(first.cache_misses)) - {"validation"}
    r = json.loads((out / "results.json").read_text())
    assert r["validation"]["probability"] == 0.9
    # same data, same model: only the disturbance radii changed
    assert r["validation"]["per_dataset"]["new_phases"]["freqs_hz"] == \
        r0["validation"]["per_dataset"]["new_phases"]["freqs_hz"]


def test_the_low_amplitude_set_joins_by_the_maximum(first_run):
    # docs/validation.md section 13: the sixth set is the identification input at 0.5 of its
    # amplitude; the other five sets are the same records as the first run (same seeds), so
    # their joint gamma is the first run's, and the rule max(joint, low set's own) is exact
    out, _first, r0 = first_run
    cfg = load_config(overrides={**SHORT, "validation": {"n_periods": 40, "low_amplitude": 0.5}})
    res = run_pipeline(cfg, out, progress=False, until="validation")
    assert set(res.cache_misses) == {"validation"}
    v = json.loads((out / "results.json").read_text())["validation"]
    assert tuple(v["datasets"]) == (*DATASET_NAMES, DENSE_NAME, LOW_AMPLITUDE_NAME)
    low = v["per_dataset"][LOW_AMPLITUDE_NAME]
    assert low["freqs_hz"] == r0["validation"]["per_dataset"]["identification"]["freqs_hz"]
    f_env = np.asarray(v["envelope"]["freqs_hz"])
    assert f_env.tolist() == r0["validation"]["envelope"]["freqs_hz"]
    idx = np.searchsorted(np.round(f_env * 1e6), np.round(np.asarray(low["freqs_hz"]) * 1e6))
    for c in ("u", "z"):
        before = _arr(r0["validation"]["envelope"][f"gamma_{c}_consistent"])
        after = _arr(v["envelope"][f"gamma_{c}_consistent"])
        expect = before.copy()
        expect[idx] = np.maximum(before[idx], _arr(low[f"gamma_{c}_consistent"]))
        np.testing.assert_allclose(after, expect, rtol=1e-12)
        assert np.any(after > before)  # the half-level data widen the set somewhere


@pytest.mark.parametrize(("over", "match"), [
    ({"probability": 1.5}, "validation.probability"),
    ({"bound": "largest"}, "validation.bound"),
    ({"n_periods": 6}, "validation.n_periods"),
    ({"max_order_z": 0}, "validation.max_order_z"),
    ({"tightness_target": 0.5}, "validation.tightness_target"),
    ({"low_amplitude": 1.0}, "validation.low_amplitude"),
    ({"low_amplitude": -0.5}, "validation.low_amplitude"),
])
def test_bad_validation_options_name_the_key(over, match):
    with pytest.raises(DataError, match=match):
        load_config(overrides={"validation": over})


def test_the_identification_input_can_be_reused_and_names_are_checked():
    spec = MultisineSpec(ts_s=1e-3, period_s=1.0, f_min_hz=1.0, f_max_hz=20.0)
    ms = spec.design(seed=123)
    sig = validation_experiments(spec, 7, identification=ms)
    assert sig["identification"] is ms and sig["new_noise"] is ms  # Sec. 6.2.2: same input
    np.testing.assert_array_equal(sig["new_phases"].freqs_hz, ms.freqs_hz)
    with pytest.raises(DataError, match="names must be a non-empty subset"):
        run_validation_experiments(None, None, spec, n_periods=4, n_transient=1, names=("bogus",))
