"""Record validation, file round trips and the RecordedPlant (Plant interface for real setups)."""

import numpy as np
import pytest
from _exp_sim import TS, LoopPlant, Rec, default_loop

from inferctl.errors import DataError
from inferctl.experiment import (
    Plant,
    Record,
    RecordedPlant,
    SignalRecord,
    load_record,
    save_record,
    validate_record,
)

NAMES = ("r_z", "r_y", "r_u", "u", "y", "z")


def _rec(n=32, seed=0, ts=TS):
    rng = np.random.default_rng(seed)
    return Rec(ts, *(rng.standard_normal(n) for _ in NAMES))


def test_protocols_are_structural():
    assert isinstance(_rec(), Record)
    assert isinstance(LoopPlant(default_loop()), Plant)
    assert isinstance(RecordedPlant({"a": _rec()}), Plant)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_round_trip_is_exact(tmp_path, suffix):
    rec = _rec()
    path = save_record(tmp_path / f"sub/exp{suffix}", rec)
    back = load_record(path)
    assert back.ts_s == pytest.approx(TS, rel=1e-12)
    for k in NAMES:
        np.testing.assert_array_equal(getattr(back, k), getattr(rec, k))  # %.17g is exact
    # atomic write: no temporary file is left next to the result
    assert sorted(p.name for p in path.parent.iterdir()) == [f"exp{suffix}"]


def test_validation_messages():
    r = _rec()
    with pytest.raises(DataError, match=r"unequal lengths \{'r_z': 32, 'r_y': 32, 'r_u': 32, "
                                         r"'u': 32, 'y': 32, 'z': 31\}"):
        validate_record(Rec(TS, r.r_z, r.r_y, r.r_u, r.u, r.y, r.z[:-1]))
    z = r.z.copy()
    z[[3, 5]] = [np.inf, np.nan]
    with pytest.raises(DataError, match=r"record\.z contains 2 NaN/inf sample\(s\) \(first at index 3"):
        validate_record(Rec(TS, r.r_z, r.r_y, r.r_u, r.u, r.y, z))
    with pytest.raises(DataError, match=r"record\.ts_s must be finite and > 0, got -1"):
        validate_record(Rec(-1, r.r_z, r.r_y, r.r_u, r.u, r.y, r.z))
    with pytest.raises(DataError, match=r"lacks attribute\(s\) \['z'\]"):
        validate_record(_NoZ(r))
    with pytest.raises(DataError, match=r"record\.u must be 1-D, got shape \(32, 1\)"):
        SignalRecord(TS, r.r_z, r.r_y, r.r_u, r.u[:, None], r.y, r.z)


class _NoZ:
    def __init__(self, r):
        for k in ("ts_s", "r_z", "r_y", "r_u", "u", "y"):
            setattr(self, k, getattr(r, k))


def test_file_errors(tmp_path):
    with pytest.raises(DataError, match=r"must end in \.npz or \.csv"):
        save_record(tmp_path / "x.txt", _rec())
    with pytest.raises(DataError, match="does not exist"):
        load_record(tmp_path / "missing.npz")
    np.savez(tmp_path / "bad.npz", ts_s=TS, u=np.zeros(3))
    with pytest.raises(DataError, match=r"lacks \['r_z', 'r_y', 'r_u', 'y', 'z'\]"):
        load_record(tmp_path / "bad.npz")
    t = np.array([0.0, 1.0, 2.5, 3.0]) * TS
    rows = np.column_stack([t, np.zeros((4, 6))])
    np.savetxt(tmp_path / "nonuni.csv", rows, delimiter=",", header="t_s," + ",".join(NAMES),
               comments="")
    with pytest.raises(DataError, match="time stamps are not uniform"):
        load_record(tmp_path / "nonuni.csv")
    np.savetxt(tmp_path / "nohead.csv", rows[:, :5], delimiter=",", header="t_s,r_z,r_y,r_u,u",
               comments="")
    with pytest.raises(DataError, match=r"lacks column\(s\) \['y', 'z'\]"):
        load_record(tmp_path / "nohead.csv")


def test_recorded_plant_serves_matching_record(tmp_path):
    a, b = _rec(seed=1), _rec(seed=2)
    plant = RecordedPlant.from_files({"a": save_record(tmp_path / "a.npz", a),
                                      "b": save_record(tmp_path / "b.csv", b)})
    assert plant.names == ("a", "b")
    assert plant.ts_s == pytest.approx(TS)
    got = plant.run_closed_loop(None, b.r_z, b.r_y, b.r_u, seed=5)
    np.testing.assert_array_equal(got.y, b.y)
    with pytest.raises(DataError, match=r"no recorded experiment matches.*'a': r_z differs"):
        plant.run_closed_loop(None, b.r_z + 1.0, b.r_y, b.r_u, seed=None)
    with pytest.raises(DataError, match="r_z has 32 samples, requested"):
        plant.run_closed_loop(None, b.r_z[:10], b.r_y[:10], b.r_u[:10], seed=None)
    with pytest.raises(KeyError, match="records are"):
        plant.record("c")


def test_recorded_plant_sampling_time_mismatch():
    with pytest.raises(DataError, match=r"sampling-time mismatch: record 'b' has ts_s = 0\.001 s "
                                         r"but record 'a' has ts_s = 0\.015625 s"):
        RecordedPlant({"a": _rec(), "b": _rec(ts=1e-3)})
