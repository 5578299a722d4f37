"""results.json against the packaged JSON Schema, and the report's figure fixes (issue 11).

The run is the default configuration shortened (40 s experiment, fixed order 9, no order
scan, 6 Lawson iterations, 20-period validation sets) so that it takes seconds; it has every
section and figure of the default run (the schema was also checked against a full default run:
0 errors).
"""

import json
import re
from importlib import resources

import numpy as np
import pytest

from inferctl.pipeline.config import load_config
from inferctl.pipeline.outputs import verify_output
from inferctl.pipeline.results_format import SCHEMA_VERSION
from inferctl.pipeline.run import run_pipeline
from inferctl.report.plots import Curve, bode, magnitude_limits_db

jsonschema = pytest.importorskip("jsonschema")
pytestmark = pytest.mark.slow

SHORT = {
    "experiment": {"duration_s": 40.0, "n_transient_periods": 5, "n_realizations": 2,
                   "detection_duration_s": 40.0},
    "identification": {"order": 9, "n_lawson": 6, "order_range": []},
    "step": {"t_end_s": 0.4},
    "validation": {"n_periods": 20},
}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    res = run_pipeline(load_config(overrides=SHORT), out, progress=False)
    return out, res, json.loads((out / "results.json").read_text())


def _schema():
    text = resources.files("inferctl").joinpath("schema/results.schema.json").read_text("utf-8")
    return json.loads(text)


def test_results_validate_against_the_packaged_schema(short_run):
    out, res, r = short_run
    schema = _schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    errors = list(jsonschema.Draft202012Validator(schema).iter_errors(r))
    assert errors == [], [f"{e.json_path}: {e.message[:200]}" for e in errors[:5]]
    assert r["schema_version"] == SCHEMA_VERSION == schema["properties"]["schema_version"]["const"]
    assert verify_output(out) == res.run_id == r["run"]["run_id"]


def test_schema_rejects_the_old_shapes(short_run):
    _, _, r = short_run
    v = jsonschema.Draft202012Validator(_schema())
    old = json.loads(json.dumps(r))
    old["fem_design"]["J"] = old["fem_design"]["J_model"]  # the duplicate of issue 11
    assert not v.is_valid(old)
    old = json.loads(json.dumps(r))
    old["figures"]["fig4_13"]["data"] = {"real": [[1.0, 2.0, 3.0]], "imag": [[0.0, 0.0, 0.0]]}
    assert not v.is_valid(old)  # unnamed columns
    old = json.loads(json.dumps(r))
    del old["schema_version"]
    assert not v.is_valid(old)


def test_no_snapshot_of_an_iteration_that_did_not_run(short_run):
    out, _, r = short_run
    n_iter = r["identification"]["lawson_iterations"]
    assert n_iter <= 6
    for fid in ("fig4_15", "fig4_16"):
        its = r["figures"][fid]["snapshots"]["iterations"]
        assert its and max(its) <= n_iter, (fid, its)
    html = (out / "report.html").read_text()
    assert "iterations 4, 5" in html and "iteration 15" not in html and "iteration 50" not in html


def test_units_named_columns_and_notes(short_run):
    _, _, r = short_run
    units = r["units"]
    for key in ("frf.Gy", "frf.Gz", "frf.Gy_std", "frf.Gz_true", "kexp.gain", "weights.w1.gain",
                "figures.fig4_11.*", "figures.fig5_4_5_5.*"):
        assert key in units
    assert units["frf.Gy"] == "m/A" and units["kexp.gain"] == "A/m" and units["figures.fig4_11.*"] == "m"
    assert set(r["figures"]["fig4_13"]["data"]) == {"N_z", "N_y", "D"}
    assert "J" not in r["fem_design"]
    assert "had not settled" in r["notes"]["settling_time_s"]


def test_report_ids_are_valid_and_unique(short_run):
    out, res, _ = short_run
    html = (out / "report.html").read_text()
    ids = re.findall(r"id='([^']*)'", html)
    assert ids and len(ids) == len(set(ids))
    assert all(re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", i) for i in ids), ids
    assert f"run {res.run_id}" in html


def test_bode_axis_from_the_data_with_a_band_at_zero():
    # Fig. 2.3 case: a lower 3-sigma bound of 0 is -inf dB (the old axis went to -620 dB)
    f = np.logspace(0, 2.7, 200)
    g = 1e-4 / (1 + 1j * f / 10)  # -80 .. -130 dB
    band = (np.maximum(np.abs(g) - 3 * 2 * np.abs(g), 1e-30), 3 * np.abs(g))
    fig = bode([Curve("G", f, g, "-", band)], ylabel="magnitude [dB re 1 m/A]")
    lo, hi = fig.axes[0].get_ylim()
    data_db = 20 * np.log10(np.abs(g))
    assert lo == pytest.approx(data_db.min() - 10) and hi == pytest.approx(data_db.max() + 10)
    assert fig.axes[0].get_ylabel() == "magnitude [dB re 1 m/A]"
    assert magnitude_limits_db([np.array([1.0, 1e-12])], max_span_db=200) == (-200 + 10, 10)
