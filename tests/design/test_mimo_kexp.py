"""``K_exp`` per collocated loop (issue 20 wiring, :mod:`inferctl.design.mimo_kexp`).

References: the pairing of the presets follows from the sensor/actuator layout (s1 at a1, s3 at
a3; a2 at the centre has no measured partner); the per-loop controller is exact algebra (its FRF
entry ``(j, i)`` of a pair equals the SISO ``K``'s FRF, every other entry is zero: 1e-12 of the
peak, rounding of a block-diagonal realization).
"""

import control
import numpy as np
import pytest

from inferctl.design.mimo_kexp import collocated_pairs, kexp_per_loop
from inferctl.errors import DataError
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.channels import Channels, channels_from_mapping


def test_presets_pair_the_collocated_channels():
    assert collocated_pairs(Channels.preset("siso")) == ((0, 0),)
    assert collocated_pairs(Channels.preset("a1_a3")) == ((0, 0), (1, 1))
    assert collocated_pairs(Channels.preset("over_actuated")) == ((0, 0), (2, 1))


def test_a_sensor_without_an_actuator_is_refused():
    ch = channels_from_mapping({"inputs": ["a1", "a3"], "outputs": ["s1", "s2"],
                                "performance": [{"name": "z", "weights": [0, 0, 1]}]})
    with pytest.raises(DataError, match="not collocated"):
        collocated_pairs(ch)


def test_the_per_loop_controller_is_the_siso_one_on_each_pair():
    K = control.ss(control.c2d(control.tf([1.0, 2.0], [1.0, 30.0, 200.0]), 1e-3))
    Km = kexp_per_loop(K, ((0, 0), (2, 1)), 3, 2)
    w = np.linspace(1.0, 3000.0, 50)
    F = FrequencyResponse.from_system(Km, w).data
    k = FrequencyResponse.from_system(K, w).data[:, 0, 0]
    want = np.zeros_like(F)
    want[:, 0, 0] = k
    want[:, 2, 1] = k
    np.testing.assert_allclose(F, want, rtol=0, atol=1e-12 * np.max(np.abs(k)))
    with pytest.raises(DataError, match="outside"):
        kexp_per_loop(K, ((3, 0),), 3, 2)
