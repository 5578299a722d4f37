"""A data set at another excitation amplitude joins by the maximum (issue 16, docs/validation.md §13).

References: the closed forms of ``tests/validate/test_intersection.py`` (the farthest point of
two intersecting discs, the Bonferroni radius ``sqrt(-ln((1 - p) / n))`` of a complex Gaussian
component) and the farthest point ``|c| + rho`` of one disc.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers.discs import disc_result as _result
from helpers.discs import gaussian_radius_factor as _f
from inferctl.experiment.schedule import LOW_AMPLITUDE_NAME, ExperimentConfig, experiment_schedule
from inferctl.validate.api import _joint_envelope
from inferctl.validate.result import Envelope, ValidationOptions


def _exact(low_centres, low_radii):
    out = {}
    for block in ("u", "z"):
        out[block] = {"a": _result("a", [1.0, 2.0], [0.0, 0.3], [1.0, 0.5], block=block),
                      "b": _result("b", [1.0, 2.0], [1.5, 0.3], [1.0, 0.5], block=block),
                      "low": _result("low", [1.0, 2.0], low_centres, low_radii, block=block)}
    return out


def _env() -> Envelope:
    f = np.array([1.0, 2.0])
    return Envelope(f, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))


def test_amplitude_set_enters_by_the_maximum():
    p = 0.99
    s = _f(1 - (1 - p) / 2) / _f(p)  # Bonferroni radius ratio of the two sets intersected
    exact = _exact([3.0, 0.0], [0.5, 0.1])
    env = _joint_envelope(_env(), exact, ValidationOptions(probability=p, amplitude_sets=("low",)))
    # 1 Hz: a and b intersect with farthest point s (closed form); the low set's own disc
    # reaches |3| + 0.5 = 3.5, which is larger, so the set covers it
    assert env.gamma_u_consistent[0] == pytest.approx(3.5, rel=1e-12)
    # 2 Hz: a and b coincide (centre 0.3, radius 0.5 s): 0.3 + 0.5 s; the low disc reaches 0.1
    assert env.gamma_z_consistent[1] == pytest.approx(0.3 + 0.5 * s, rel=1e-9)
    # a low set inside the joint set changes nothing at 1 Hz: the joint value s stays
    env2 = _joint_envelope(_env(), _exact([0.1, 0.0], [0.1, 0.1]),
                           ValidationOptions(probability=p, amplitude_sets=("low",)))
    assert env2.gamma_u_consistent[0] == pytest.approx(s, rel=1e-9)


def test_without_the_option_all_sets_are_intersected():
    p = 0.99
    exact = _exact([3.0, 0.0], [0.5, 0.1])
    env = _joint_envelope(_env(), exact, ValidationOptions(probability=p))
    # three sets intersected at 1 Hz: the discs of a (|x| <= k s3) and low (|x - 3| <= 0.5 k s3)
    # do not meet at k = 1 (s3 = 1.113: 1.5 s3 < 3), so every radius grows by kappa until they
    # touch, 1.5 kappa s3 = 3, at x = 2 (inside b's disc |x - 1.5| <= 2): gamma = 2, where the
    # amplitude rule gives 3.5
    assert env.gamma_u_consistent[0] == pytest.approx(2.0, rel=1e-6)


def test_schedule_has_the_low_amplitude_set():
    cfg = ExperimentConfig(2010, 1.0, 1.0, 499.0, 1.25, "random", 40.0, 40.0, 2, 5, 40,
                           low_amplitude=0.5)
    sch = experiment_schedule(cfg, 1e-3)
    low = sch.entry(LOW_AMPLITUDE_NAME)
    nn = sch.entry("new_noise")
    assert low.group == "validation" and low.shaped and low.amplitude == 0.5
    assert low.noise_seed != nn.noise_seed
    shaped = nn.base.scaled(0.8)  # any shaped identification input
    np.testing.assert_array_equal(low.excitation(shaped).amplitudes,
                                  0.5 * nn.excitation(shaped).amplitudes)
    np.testing.assert_array_equal(low.excitation(shaped).phases, nn.excitation(shaped).phases)
    off = ExperimentConfig(2010, 1.0, 1.0, 499.0, 1.25, "random", 40.0, 40.0, 2, 5, 40)
    assert LOW_AMPLITUDE_NAME not in [e.name for e in experiment_schedule(off, 1e-3).entries]
