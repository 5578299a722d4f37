"""The four validation data sets of thesis Sec. 6.2.2 and the experiment runner."""

import numpy as np
import pytest
from _exp_sim import TS, LoopPlant, default_loop

from inferctl.errors import DataError
from inferctl.experiment import (
    DATASET_NAMES,
    DENSE_NAME,
    DenseGrid,
    MultisineSpec,
    RecordedPlant,
    design_multisine,
    experiment_seeds,
    run_experiment,
    run_validation_experiments,
    save_record,
    validation_experiments,
)


def test_validation_experiments_thesis_defaults():
    sets = validation_experiments(MultisineSpec(), seed=11)
    assert tuple(sets) == DATASET_NAMES
    ident, same, newph, off = (sets[k] for k in DATASET_NAMES)
    # Sec. 6.2.2: lines every 1 Hz up to Nyquist (T = 1 s at 1 kHz)
    np.testing.assert_allclose(ident.freqs_hz, np.arange(1, 500))
    assert same is ident  # same input, new noise
    np.testing.assert_array_equal(newph.harmonics, ident.harmonics)
    np.testing.assert_allclose(newph.amplitudes, ident.amplitudes)
    assert np.max(np.abs(np.angle(np.exp(1j * (newph.phases - ident.phases))))) > 1.0
    # offset grid: 0.5, 1.5, ..., 499.5 Hz with a 2 s period, same rms
    assert off.period_s == pytest.approx(2.0)
    np.testing.assert_allclose(off.freqs_hz, np.arange(500) + 0.5)
    assert off.rms == pytest.approx(ident.rms, rel=1e-12)
    # reproducible
    again = validation_experiments({"rms": 1.0}, seed=11)
    np.testing.assert_array_equal(again["new_phases"].phases, newph.phases)


def test_seeds_are_distinct_per_data_set():
    s = experiment_seeds(3)
    noise = [s[f"{k}.noise"] for k in DATASET_NAMES]
    assert len(set(noise)) == 4
    assert s["new_noise.phase"] == s["identification.phase"]
    assert s["new_phases.phase"] != s["identification.phase"]


def test_unknown_setting_is_rejected():
    with pytest.raises(DataError, match=r"unknown multisine setting\(s\) \['period'\]"):
        validation_experiments({"period": 2.0}, seed=0)


def test_run_experiment_recovers_plant():
    loop = default_loop()
    plant = LoopPlant(loop, sigma=1e-3)
    ms = design_multisine(ts_s=TS, period_s=1.0, rms=0.5, seed=2)
    calls = []
    res = run_experiment(plant, None, ms, n_periods=8, n_transient=2, seed=42, amplitude=2.0,
                         progress=lambda msg, frac: calls.append((msg, frac)))
    assert plant.calls == [42]
    assert res.seed == 42
    assert res.frf.n_periods_used == 6
    assert res.multisine.rms == pytest.approx(1.0)  # amplitude scales the design
    np.testing.assert_array_equal(res.record.r_y, 0.0)
    np.testing.assert_allclose(res.record.r_u, 2.0 * ms.signal(8), rtol=1e-12)
    truth = loop.freq(ms.omega_rad_s)
    g = res.frf.plant.data[:, :, 0]
    err = np.abs(g - np.stack([truth["Gz"], truth["Gy"]], axis=1))
    assert np.max(err / res.frf.plant.std()[:, :, 0]) < 5.0  # within 5 estimated std
    assert calls[0][1] == 0.0
    assert calls[-1] == ("done", 1.0)


def test_run_experiment_checks():
    plant = LoopPlant(default_loop())
    with pytest.raises(DataError, match=r"sampling-time mismatch: plant has ts_s = 0\.015625 s"):
        run_experiment(plant, None, design_multisine(), n_periods=4, n_transient=1, seed=0)
    ms = design_multisine(ts_s=TS, period_s=1.0)
    with pytest.raises(DataError, match="n_periods - n_transient >= 2"):
        run_experiment(plant, None, ms, n_periods=3, n_transient=2, seed=0)


def test_run_validation_experiments_on_twin_stand_in_and_recorded_plant(tmp_path):
    loop = default_loop()
    plant = LoopPlant(loop, sigma=1e-3)
    spec = MultisineSpec(ts_s=TS, period_s=1.0, rms=1.0)
    res = run_validation_experiments(plant, None, spec, seed=5, n_periods=8, n_transient=2)
    assert tuple(res) == DATASET_NAMES
    seeds = experiment_seeds(5)
    assert plant.calls == [seeds[f"{k}.noise"] for k in DATASET_NAMES]
    # offset grid: period doubled, half the periods -> same duration
    assert res["offset_grid"].frf.n_periods_used == 3
    assert res["offset_grid"].record.u.size == res["identification"].record.u.size
    np.testing.assert_allclose(res["offset_grid"].frf.freqs_hz, np.arange(32) + 0.5)
    for name, r in res.items():
        truth = loop.freq(r.multisine.omega_rad_s)
        err = np.abs(r.frf.plant.data[:, 1, 0] - truth["Gy"])
        assert np.max(err / r.frf.plant.std()[:, 1, 0]) < 6.0, name
    # same input, new noise: equal r_u, different y
    np.testing.assert_array_equal(res["new_noise"].record.r_u, res["identification"].record.r_u)
    assert np.max(np.abs(res["new_noise"].record.y - res["identification"].record.y)) > 0
    # the same experiments replayed from files through RecordedPlant give identical FRFs
    files = {k: save_record(tmp_path / f"{k}.npz", r.record) for k, r in res.items()}
    replay = run_validation_experiments(RecordedPlant.from_files(files), None, spec, seed=5,
                                        n_periods=8, n_transient=2)
    for k in DATASET_NAMES:
        np.testing.assert_array_equal(replay[k].frf.plant.data, res[k].frf.plant.data)


def test_dense_fifth_data_set_lines_and_seeds():
    """Issue 16 item 4: the dense set's lines, and the four thesis sets' seeds unchanged."""
    four = validation_experiments(MultisineSpec(), seed=11)
    five = validation_experiments(MultisineSpec(), seed=11, dense=DenseGrid(20.0, 30.0))
    assert tuple(five) == (*DATASET_NAMES, DENSE_NAME)
    for k in DATASET_NAMES:  # spawn keys do not depend on the count of children
        np.testing.assert_array_equal(five[k].phases, four[k].phases)
    d = five[DENSE_NAME]
    assert d.period_s == pytest.approx(20.0)
    # every harmonic of 1/20 Hz from the lowest identification line (1 Hz) to 30 Hz
    np.testing.assert_allclose(d.freqs_hz, np.arange(20, 601) / 20.0, rtol=0, atol=1e-12)
    assert d.rms == pytest.approx(four["identification"].rms, rel=1e-12)
    seeds = experiment_seeds(11)
    assert seeds[f"{DENSE_NAME}.noise"] not in {seeds[f"{k}.noise"] for k in DATASET_NAMES}


@pytest.mark.parametrize("zeta", [0.002, 0.008, 0.03])
@pytest.mark.parametrize("f0", [4.37, 9.93, 21.1])
def test_dense_spacing_bounds_a_resonance_peak(f0, zeta):
    """The docstring's between-line bound for one resonance (closed form of a second-order system).

    |H|max / max over lines <= sqrt(1 + (1 / (2 T zeta f0))^2) from the Lorentzian shape near the
    peak; the exact second-order response deviates from it by a relative O(d / f0) with
    d <= 1 / (2 T), the tolerance used here (first-order term of the expansion, times 2).
    """
    period = 20.0
    lines = np.arange(20, 601) / period
    w0 = 2 * np.pi * f0

    def mag(f):
        w = 2 * np.pi * np.asarray(f)
        return 1.0 / np.abs(w0**2 - w**2 + 2j * zeta * w0 * w)

    fine = np.linspace(f0 - 0.5, f0 + 0.5, 200001)
    peak = mag(fine).max()
    bound = np.sqrt(1 + (1 / (2 * period * zeta * f0)) ** 2)
    assert peak / mag(lines).max() <= bound * (1 + 2 * (1 / (2 * period)) / f0)
