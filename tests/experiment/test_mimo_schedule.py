"""The MIMO schedule and the recorded MIMO plant (issue 20 wiring, :mod:`inferctl.experiment.mimo_schedule`).

References: the schedule is a pure function (same options and seed, same excitations; the
validation design has the identification's lines and amplitudes with other phases, as
``OrthogonalMultisine.realization`` defines); a :class:`RecordedMimoPlant` serving the twin's own
records gives the bit-identical FRF estimate (same samples, same operations: ``np.array_equal``),
and refuses an excitation it has no record of.
"""

import numpy as np
import pytest

from helpers.twin_kexp import kexp_per_loop
from inferctl.errors import DataError
from inferctl.experiment.mimo_schedule import (
    MimoExperimentOptions,
    RecordedMimoPlant,
    mimo_schedule,
    run_mimo_group,
)
from inferctl.plant.twin import DigitalTwin, TwinParams

OPTS = MimoExperimentOptions(0.25, 4.0, 496.0, 0.9, "hadamard", 4, 1, 4)


def test_the_schedule_is_a_pure_function_of_its_options():
    a = mimo_schedule(("a1", "a3"), 1e-3, OPTS, 7)
    b = mimo_schedule(("a1", "a3"), 1e-3, OPTS, 7)
    assert [e.name for e in a.entries] == [e.name for e in b.entries]
    for x, y in zip(a.entries, b.entries, strict=True):
        assert np.array_equal(x.r_u(), y.r_u()) and x.noise_seed == y.noise_seed
    ident, val = a.group("identification"), a.group("validation")
    assert np.array_equal(ident[0].design.harmonics, val[0].design.harmonics)
    assert not np.allclose(ident[0].r_u(), val[0].design.signals(0, OPTS.n_periods))
    assert len({e.noise_seed for e in a.entries}) == len(a.entries)
    with pytest.raises(DataError, match="no 'pilot'"):
        a.group("pilot")


def test_recorded_plant_reproduces_the_twin_estimate():
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("a1_a3")
    K = kexp_per_loop(twin, "a1_a3")
    entries = mimo_schedule(ct.input_names, ct.ts_s, OPTS, 3).group("identification")
    recs = {e.name: ct.run_closed_loop(K, r_u=e.r_u(), seed=e.noise_seed) for e in entries}
    direct = run_mimo_group(ct, K, entries, noise_bins=0)
    plant = RecordedMimoPlant(dict(reversed(list(recs.items()))))
    served = run_mimo_group(plant, K, entries, noise_bins=0)
    assert np.array_equal(direct.closed_loop.data, served.closed_loop.data)
    assert np.array_equal(direct.closed_loop.covariance, served.closed_loop.covariance)
    assert plant.truth is None and len(plant.digest) == 64
    with pytest.raises(DataError, match="no record has the requested r_u"):
        plant.run_closed_loop(K, r_u=2 * entries[0].r_u())
