"""The excitation gain that keeps the plant input's spectrum when the loop changes (issue 21).

References: the closed form of the loop ``u = S r_u`` with ``S = 1 / (1 + Gy K)``, so that
``|S_k| a_k = |S_{k-1}| a_{k-1}`` (module docstring of :mod:`inferctl.experiment.loop_gain`);
the log-linear interpolation's midpoint is the geometric mean.  Tolerances: a few ulps of the
products involved (1e-12 relative), the operations being a handful of complex products.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.errors import DataError
from inferctl.experiment.loop_gain import (
    GAIN_MAX,
    GAIN_MIN,
    ExcitationGain,
    input_preserving_gain,
)
from inferctl.experiment.multisine import Multisine
from inferctl.experiment.schedule import ExperimentConfig, experiment_schedule

cplx = st.complex_numbers(min_magnitude=0.05, max_magnitude=20.0, allow_nan=False,
                          allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(cplx, cplx, cplx, cplx), min_size=1, max_size=6))
def test_chained_gains_keep_the_plant_input_of_step_0(vals):
    """Two steps: ``|S_2| a_2 = |S_0|`` at every line where no clip acted (closed form)."""
    f = np.arange(1.0, len(vals) + 1.0)
    gy, k0, k1, k2 = (np.array([v[i] for v in vals]) for i in range(4))
    a1 = input_preserving_gain(f, gy, k0, k1)
    a2 = input_preserving_gain(f, gy, k1, k2, a1)
    s0, s2 = (1.0 / np.abs(1.0 + gy * k) for k in (k0, k2))
    raw1 = np.abs(1 + gy * k1) / np.abs(1 + gy * k0)
    raw2 = raw1 * np.abs(1 + gy * k2) / np.abs(1 + gy * k1)
    free = (raw1 > GAIN_MIN) & (raw1 < GAIN_MAX) & (raw2 > GAIN_MIN) & (raw2 < GAIN_MAX)
    np.testing.assert_allclose((s2 * a2.gain)[free], s0[free], rtol=1e-12)
    assert np.all((a2.gain >= GAIN_MIN) & (a2.gain <= GAIN_MAX))


def test_the_gain_is_clipped_and_a_singular_loop_gets_the_cap():
    g = input_preserving_gain([1.0, 2.0, 3.0], [1.0, 1.0, 1.0], [1e6, -1.0, 1.0], [1.0, 5.0, 1e9])
    assert g.gain.tolist() == [GAIN_MIN, GAIN_MAX, GAIN_MAX]


def test_interpolation_is_log_linear_with_the_ends_held():
    g = ExcitationGain(np.array([1.0, 3.0]), np.array([2.0, 8.0]))
    np.testing.assert_allclose(g.at([0.5, 1.0, 2.0, 3.0, 10.0]), [2.0, 2.0, 4.0, 8.0, 8.0],
                               rtol=1e-14)
    back = ExcitationGain.from_json(g.to_json(), "here")
    assert np.array_equal(back.freqs_hz, g.freqs_hz) and np.array_equal(back.gain, g.gain)


def test_apply_scales_each_line_by_the_gain_at_its_frequency():
    ms = Multisine(1e-3, 1000, np.array([1, 2, 4]), np.array([1.0, 2.0, 3.0]), np.zeros(3))
    g = ExcitationGain(np.array([1.0, 4.0]), np.array([1.0, 8.0]))
    out = g.apply(ms)
    np.testing.assert_allclose(out.amplitudes, [1.0, 2.0 * 8 ** (1 / 3), 24.0], rtol=1e-14)
    assert np.array_equal(out.phases, ms.phases) and np.array_equal(out.harmonics, ms.harmonics)


def test_the_schedule_applies_it_to_every_experiment_but_the_pilot():
    cfg = ExperimentConfig(2010, 1.0, 1.0, 499.0, 1.25, "random", 40.0, 40.0, 2, 5, 40,
                           dense_period_s=4.0, dense_f_max_hz=10.0)
    g = ExcitationGain(np.array([1.0, 499.0]), np.array([10.0, 0.5]))
    plain, gained = (experiment_schedule(cfg, 1e-3, gain=x) for x in (None, g))
    for a, b in zip(plain.entries, gained.entries, strict=True):
        want = a.base.amplitudes * (1.0 if a.group == "pilot" else g.at(a.base.freqs_hz))
        np.testing.assert_allclose(b.base.amplitudes, want, rtol=1e-14)
        assert np.array_equal(a.base.phases, b.base.phases)
    assert len(gained.entries) == len(plain.entries) and any(
        e.name == "dense_low" for e in gained.entries)


@pytest.mark.parametrize(("f", "g", "match"), [
    ([1.0, 1.0], [1.0, 1.0], "ascending"), ([1.0, 2.0], [1.0, 0.0], "> 0"),
    ([1.0, 2.0], [1.0], "one factor per frequency"),
])
def test_bad_gains_are_one_line_errors(f, g, match):
    with pytest.raises(DataError, match=match):
        ExcitationGain(np.array(f), np.array(g))


def test_a_bad_gain_record_names_its_file():
    with pytest.raises(DataError, match=r"plan/manifest.json: excitation_gain must be"):
        ExcitationGain.from_json({"freqs_hz": 1}, "plan/manifest.json")
