"""``inferctl sweep``: spec parsing, a two-worker local Dask cluster, failures, resume, outputs."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from inferctl.errors import DataError
from inferctl.pipeline.sweep import SweepOptions, run_sweep
from inferctl.pipeline.sweep_spec import load_sweep, nested_overrides, sweep_from_dict

SWEEP = """
[sweep]
name = "short"
[sweep.base]
"experiment.duration_s" = 30.0
"experiment.n_realizations" = 2
"experiment.detection_duration_s" = 30.0
[[sweep.axis]]
key = "twin.params.delay_samples"
values = [1, 2]
[[sweep.variant]]
name = "strict"
set = { "kexp.min_phase_margin_deg" = 80.0 }
"""


def test_spec_product_list_and_errors(tmp_path: Path) -> None:
    """Reference: the product of the axes (2 x 2 = 4) and the listed variants, in file order."""
    spec = sweep_from_dict({"sweep": {
        "axis": [{"key": "twin.params.delay_samples", "values": [1, 2]}], "seeds": [1, 2],
        "variant": [{"name": "a b", "set": {"seed": 3}}]}})
    assert [v.name for v in spec.variants] == [
        "a-b", "delay_samples=1_seed=1", "delay_samples=1_seed=2", "delay_samples=2_seed=1",
        "delay_samples=2_seed=2"]
    assert spec.swept_keys == ("seed", "twin.params.delay_samples")
    assert nested_overrides({"a.b": 1, "a.c": 2}) == {"a": {"b": 1, "c": 2}}
    with pytest.raises(DataError, match=r"sweep variant 'x': .*twin\.params\.nope"):
        sweep_from_dict({"sweep": {"variant": [{"name": "x", "set": {"twin.params.nope": 1}}]}})
    with pytest.raises(DataError, match="unique"):
        sweep_from_dict({"sweep": {"variant": [{"name": "x"}, {"name": "x"}]}})


def test_two_worker_sweep_failure_and_resume(tmp_path: Path) -> None:
    """Three short variants on a two-worker LocalCluster.

    References: the default twin's K_exp margins on the exact FRF (README "Latest results":
    9.86 dB / 19.3 deg / 10.0 dB, up to the FRF estimate's noise of a 30 s run); with two samples
    of delay the safe tuning moves the corners (kexp_safe); the strict variant cannot meet 80 deg
    and fails with the delay named; a second run skips all three.
    """
    f = tmp_path / "sweep.toml"
    f.write_text(SWEEP, encoding="utf-8")
    spec = load_sweep(f)
    out = tmp_path / "out"
    res = run_sweep(spec, out, SweepOptions(n_workers=2, until="kexp_margins", progress=False))
    rows = {r["name"]: r for r in res.rows}
    assert set(rows) == {"delay_samples=1", "delay_samples=2", "strict"}
    d1, d2, bad = rows["delay_samples=1"], rows["delay_samples=2"], rows["strict"]
    assert d1["status"] == "ok" and d2["status"] == "ok"
    assert d1["gm_db"] == pytest.approx(9.86, abs=0.3)
    assert d1["pm_deg"] == pytest.approx(19.3, abs=1.0)
    assert not d1["kexp_corners_adapted"] and d2["kexp_corners_adapted"]
    assert d2["pm_deg"] >= 15.0
    assert bad["status"] == "error" and "delay of" in bad["error"]
    assert (out / "variants" / "delay_samples=1" / "results.json").is_file()
    table = pq.read_table(res.parquet_path).to_pylist()
    assert [r["name"] for r in table] == ["strict", "delay_samples=1", "delay_samples=2"]
    with res.csv_path.open(encoding="utf-8") as fh:
        assert len(list(csv.DictReader(fh))) == 3
    assert "data:image/png;base64" in res.report_path.read_text(encoding="utf-8")
    again = run_sweep(spec, out, SweepOptions(n_workers=2, until="kexp_margins", progress=False))
    assert set(again.skipped) == set(rows)
    status = json.loads((out / "variants" / "strict" / "variant.json").read_text(encoding="utf-8"))
    assert status["status"] == "error"
