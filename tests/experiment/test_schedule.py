"""The experiment schedule (issue 19, item 2): one entry per record, the twin run's signals.

Reference: the library's own constructions the pipeline used before the schedule existed:
:func:`~inferctl.experiment.datasets.validation_experiments` and
:func:`~inferctl.experiment.datasets.experiment_seeds` (seeds of Sec. 6.2.2),
:func:`~inferctl.experiment.shaping.realization_multisines` (the BLA realizations), equal to
the sample; and the config checks' period count.
"""

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.experiment.datasets import experiment_seeds, validation_experiments
from inferctl.experiment.schedule import (
    STREAMS,
    VALIDATION_SETS,
    ExperimentConfig,
    ValidationSet,
    experiment_schedule,
    stream_seed,
)
from inferctl.experiment.shaping import realization_multisines

CFG = ExperimentConfig(seed=2010, period_s=1.0, f_min_hz=1.0, f_max_hz=499.0, rms_a=1.25,
                       phases="random", duration_s=40.0, detection_duration_s=40.0,
                       n_realizations=2, n_transient_periods=5, validation_periods=40)


def test_entries_and_periods():
    s = experiment_schedule(CFG, 1e-3)
    assert [e.name for e in s.entries] == ["pilot", "detection_1", "detection_2", "identification_1",
                                           "identification_2", "new_noise", "new_phases",
                                           "offset_grid"]
    assert [e.n_periods for e in s.entries] == [24, 20, 20, 20, 20, 40, 40, 20]
    assert [e.n_transient for e in s.entries] == [5, 5, 5, 5, 5, 5, 5, 3]
    assert [e.shaped for e in s.entries] == [False] * 3 + [True] * 3 + [False] * 2
    det = s.group("detection")
    assert det[1].noise_seed == det[0].noise_seed + 1 == stream_seed(2010, "bla_noise") + 1


def test_validation_signals_and_seeds_are_the_librarys():
    s = experiment_schedule(CFG, 1e-3)
    val_seed = stream_seed(2010, "validation")
    ref = validation_experiments(CFG.spec(1e-3), val_seed)
    seeds = experiment_seeds(val_seed)
    for name in ("new_phases", "offset_grid"):
        e = s.entry(name)
        np.testing.assert_array_equal(e.excitation().signal(1), ref[name].signal(1))
        assert e.noise_seed == seeds[f"{name}.noise"]
    assert s.entry("new_noise").noise_seed == seeds["new_noise.noise"]


def test_realizations_of_the_shaped_input():
    s = experiment_schedule(CFG, 1e-3)
    ident = s.group("identification")
    with pytest.raises(DataError, match="shaped excitation"):
        ident[1].excitation()
    base = ident[0].base.scaled(0.5)  # any shaped excitation
    ref = realization_multisines(base, 2, stream_seed(2010, "id_realizations"))
    for e, ms in zip(ident, ref, strict=True):
        np.testing.assert_array_equal(e.excitation(base).signal(1), ms.signal(1))
    assert s.entry("new_noise").excitation(base) is base


def test_a_fifth_validation_set_is_one_entry():
    extra = ValidationSet("long_period", "validation: the identification lines at a 4x period",
                          period_factor=4)
    a = experiment_schedule(CFG, 1e-3)
    b = experiment_schedule(CFG, 1e-3, validation_sets=(*VALIDATION_SETS, extra))
    assert [e.name for e in b.entries] == [*(e.name for e in a.entries), "long_period"]
    for x, y in zip(a.entries, b.entries, strict=False):  # nothing else changes
        assert (x.noise_seed, x.n_periods, x.n_transient) == (y.noise_seed, y.n_periods, y.n_transient)
    e = b.entry("long_period")
    assert e.excitation().period_s == 4.0 and (e.n_periods, e.n_transient) == (10, 2)
    assert e.noise_seed == stream_seed(2010, "long_period_noise")


def test_nine_streams():
    assert len(STREAMS) == len(set(STREAMS)) == 9
    assert len({stream_seed(2010, s) for s in STREAMS}) == 9
