"""MIMO records (issue 20, item 2): file format, SISO files still read, checks that name channels."""

from dataclasses import replace

import numpy as np
import pytest
from _mimo_sim import diag_controller

from inferctl.errors import DataError
from inferctl.experiment.mimo_multisine import design_orthogonal_multisine
from inferctl.experiment.mimo_records import (
    MimoSignalRecord,
    load_mimo_record,
    save_mimo_record,
    validate_mimo_record,
)
from inferctl.experiment.mimo_records_check import ExpectedMimoRecord, check_mimo_record
from inferctl.experiment.protocol import SignalRecord, load_record, save_record
from inferctl.experiment.records_check import ControllerMatrices
from inferctl.plant.twin import DigitalTwin

N_PER, N_PERIODS, N_TR = 200, 6, 2


@pytest.fixture(scope="module")
def setup():
    twin = DigitalTwin.build()
    ct = twin.with_channels("over_actuated")
    K = diag_controller(twin, "over_actuated")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.2, f_min_hz=5, f_max_hz=400,
                                    rms=0.6, seed=2)
    rec = validate_mimo_record(ct.run_closed_loop(K, r_u=d.signals(1, N_PERIODS), seed=4))
    km = ControllerMatrices(*(np.asarray(getattr(K, k), dtype=float) for k in "ABCD"), 1e-3)
    exp = ExpectedMimoRecord("exp1.npz", 1e-3, ct.input_names, ct.output_names,
                             d.signals(1, 1), N_PERIODS, N_TR, km)
    return rec, exp


def _with(rec: MimoSignalRecord, **cols) -> MimoSignalRecord:
    return validate_mimo_record(replace(rec, **cols))


def test_a_twin_record_passes_its_check(setup):
    rec, exp = setup
    chk = check_mimo_record(rec, exp)
    assert chk.controller_residual_a <= chk.controller_tolerance_a
    assert set(chk.periodicity) == {"u:a1", "u:a2", "u:a3", "y:s1", "y:s3"}


def test_file_round_trip_and_siso_files_still_read(setup, tmp_path):
    rec, _ = setup
    p = save_mimo_record(tmp_path / "r.npz", rec)
    back = load_mimo_record(p)
    assert back.input_names == ("a1", "a2", "a3") and back.output_names == ("s1", "s3")
    for k in ("r_z", "r_y", "r_u", "u", "y", "z"):
        assert np.array_equal(getattr(back, k), getattr(rec, k))
    n = 50
    siso = SignalRecord(1e-3, *(np.arange(n, dtype=float) * (i + 1) for i in range(6)))
    for suffix in (".npz", ".csv"):
        f = save_record(tmp_path / f"s{suffix}", siso)
        one = load_mimo_record(f)
        assert (one.input_names, one.output_names, one.performance_names) == (("u",), ("y",), ("z",))
        assert np.array_equal(one.u[:, 0], load_record(f).u)
    with pytest.raises(DataError, match="must be 1-D"):   # a MIMO file is not a SISO record
        load_record(p)


def test_swapped_measured_outputs_are_named(setup):
    rec, exp = setup
    with pytest.raises(DataError, match="measured outputs 's1' and 's3' look swapped"):
        check_mimo_record(_with(rec, y=rec.y[:, ::-1]), exp)


def test_swapped_inputs_among_three_are_named(setup):
    rec, exp = setup
    with pytest.raises(DataError, match="inputs 'a1' and 'a3' look swapped"):
        check_mimo_record(_with(rec, u=rec.u[:, [2, 1, 0]]), exp)


def test_swapped_excitation_channels_are_named(setup):
    rec, exp = setup
    with pytest.raises(DataError, match="r_u channels 'a2' and 'a3' look swapped"):
        check_mimo_record(_with(rec, r_u=rec.r_u[:, [0, 2, 1]]), exp)


def test_scaled_channels_are_named(setup):
    rec, exp = setup
    y = rec.y.copy()
    y[:, 1] *= 1e3                                       # s3 logged in mm
    with pytest.raises(DataError, match=r"input 'a3'.*scaled"):
        check_mimo_record(_with(rec, y=y), exp)
    r_u = rec.r_u.copy()
    r_u[:, 0] *= 2.0
    with pytest.raises(DataError, match="r_u channel 'a1' is 2 x the planned signal"):
        check_mimo_record(_with(rec, r_u=r_u), exp)


def test_names_in_another_order_are_reported(setup):
    rec, exp = setup
    other = replace(exp, output_names=("s3", "s1"))
    with pytest.raises(DataError, match="the same channels in another order"):
        check_mimo_record(rec, other)


def test_bad_records_raise_one_line_errors(setup):
    rec, _ = setup
    with pytest.raises(DataError, match="has 2 column"):
        validate_mimo_record(replace(rec, u=rec.u[:, :2]))
    u = rec.u.copy()
    u[7, 1] = np.nan
    with pytest.raises(DataError, match="channel 'a2' contains NaN"):
        validate_mimo_record(replace(rec, u=u))
