"""Consistency checks of recorded experiments against the plan (issue 10, item 4).

Records come from the twin through the plan (:func:`simulate_plan`), then are corrupted the
way real records go wrong.  Each corruption must give a DataError naming the file and the
channel (reference: the corruption applied, e.g. a factor 1e6 for y logged in um).
"""

import shutil

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.experiment.plan import load_recorded
from inferctl.experiment.protocol import SignalRecord, load_record, save_record
from inferctl.experiment.records_check import (
    ControllerMatrices,
    controller_output,
    periodicity_statistic,
)
from inferctl.pipeline.config import load_config
from inferctl.pipeline.stage_plan import plan_experiments, simulate_plan
from inferctl.pipeline.stages import build_twin

SHORT = {"experiment": {"duration_s": 8.0, "n_transient_periods": 2, "n_realizations": 1,
                        "detection_duration_s": 0.0},
         "validation": {"n_periods": 8}}


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    cfg = load_config(overrides=SHORT)
    d = tmp_path_factory.mktemp("plan")
    plan_experiments(cfg, d)
    twin = build_twin(cfg)
    simulate_plan(cfg, d, twin, experiments=("pilot",))
    plan_experiments(cfg, d)
    simulate_plan(cfg, d, twin)
    return d


@pytest.fixture
def copy(plan_dir, tmp_path):
    dst = tmp_path / "plan"
    shutil.copytree(plan_dir, dst)
    return dst


def _edit(path, **changes):
    rec = load_record(path)
    sig = {k: getattr(rec, k) for k in ("r_z", "r_y", "r_u", "u", "y", "z")}
    ts = changes.pop("ts_s", rec.ts_s)
    orig = dict(sig)
    for k, v in changes.items():
        sig[k] = v(orig) if callable(v) else v
    save_record(path, SignalRecord(ts, **sig))


def test_clean_records_pass_with_rounding_residual(plan_dir):
    plant = load_recorded(plan_dir)
    assert set(plant.names) == {"pilot", "identification", "new_noise", "new_phases", "offset_grid",
                                 "dense_low"}
    for c in plant.checks.values():
        assert c.controller_residual_a < 1e-12       # the twin's loop, to double rounding
        assert np.max(c.periodicity["y"][2:]) < 0.05  # ~ 10^(-49 dB / 20) = 3.5e-3


def test_truncated_npz_names_the_file(copy):
    p = copy / "records" / "identification.npz"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    with pytest.raises(DataError, match=r"identification\.npz.*truncated or corrupt"):
        load_recorded(copy)


def test_empty_npz_names_the_file(copy):
    (copy / "records" / "new_phases.npz").write_bytes(b"")
    with pytest.raises(DataError, match=r"new_phases\.npz is empty"):
        load_recorded(copy)


def test_swapped_u_and_y(copy):
    p = copy / "records" / "identification.npz"
    _edit(p, u=lambda s: s["y"], y=lambda s: s["u"])
    with pytest.raises(DataError, match=r"identification\.npz: channel u .*swapped"):
        load_recorded(copy)


def test_mislabelled_y_and_z(copy):
    p = copy / "records" / "new_noise.npz"
    _edit(p, y=lambda s: s["z"], z=lambda s: s["y"])
    with pytest.raises(DataError, match=r"new_noise\.npz: channel u .*y<-z"):
        load_recorded(copy)


def test_scaled_y_channel(copy):
    p = copy / "records" / "identification.npz"
    _edit(p, y=lambda s: 1e6 * s["y"])                  # logged in um instead of m
    with pytest.raises(DataError, match=r"identification\.npz: channel u .*1e-06 x K.*scaled"):
        load_recorded(copy)


def test_scaled_excitation(copy):
    p = copy / "records" / "identification.npz"
    _edit(p, r_u=lambda s: 1e3 * s["r_u"])              # mA instead of A
    with pytest.raises(DataError, match=r"identification\.npz: channel r_u .*1000 x the planned"):
        load_recorded(copy)


def test_wrong_sampling_time(copy):
    _edit(copy / "records" / "offset_grid.npz", ts_s=2e-3)
    with pytest.raises(DataError, match=r"offset_grid\.npz: sampling time ts_s = 0\.002 s"):
        load_recorded(copy)


def test_truncated_record_length(copy):
    p = copy / "records" / "new_phases.npz"
    rec = load_record(p)
    save_record(p, SignalRecord(rec.ts_s, *(getattr(rec, k)[:-500] for k in
                                            ("r_z", "r_y", "r_u", "u", "y", "z"))))
    with pytest.raises(DataError, match=r"new_phases\.npz: 7500 samples, the plan asks for 8000"):
        load_recorded(copy)


def test_missing_experiment(copy):
    (copy / "records" / "new_phases.npz").unlink()
    with pytest.raises(DataError, match=r"missing experiment 'new_phases': record file .*"
                                        r"new_phases\.npz"):
        load_recorded(copy)


def test_non_periodic_record(copy):
    """A loop that is not in steady state: a twin with a 10^4 x sensor drift, same plan."""
    cfg = load_config(overrides={**SHORT, "twin": {"params": {"drift_std_m": 300e-6}}})
    simulate_plan(cfg, copy, build_twin(cfg), experiments=("identification",))
    with pytest.raises(DataError, match=r"identification\.npz: channel y does not repeat"):
        load_recorded(copy)


def test_csv_records_are_accepted(copy):
    p = copy / "records" / "new_noise.npz"
    save_record(p.with_suffix(".csv"), load_record(p))
    p.unlink()
    plant = load_recorded(copy)
    assert plant.checks["new_noise"].file.endswith("new_noise.csv")


def test_controller_output_and_periodicity_closed_forms():
    # first-order K: x+ = 0.5 x + e, u = x + 2 e; impulse response 2, 1, 0.5, ...
    K = ControllerMatrices(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
                           np.array([[2.0]]), 1e-3)
    e = np.zeros(4)
    e[0] = 1.0
    np.testing.assert_allclose(controller_output(K, np.zeros(4), e), [2.0, 1.0, 0.5, 0.25])
    x = np.tile(np.sin(2 * np.pi * np.arange(8) / 8), 3)
    np.testing.assert_allclose(periodicity_statistic(x, 8, 1), 0.0, atol=1e-15)

