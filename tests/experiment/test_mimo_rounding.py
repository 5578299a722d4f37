"""Noise-free channels of a MIMO estimate (:mod:`inferctl.experiment.mimo_rounding`).

References: on the over-actuated twin the row ``u_a2`` of the closed loop is ``u_a2 = r_a2``
exactly (``a2`` has no feedback), so its true variance is 0; its estimated std is rounding
(measured 7e-18 with 10 periods, far below 1e-12 of the row's largest entry 1); every other
entry carries sensor noise (relative std >= 1e-9 on the twin), so it must be left bit-identical.
"""

import numpy as np

from helpers.twin_kexp import kexp_per_loop
from inferctl.experiment.mimo_frf import run_mimo_experiments
from inferctl.experiment.mimo_multisine import design_orthogonal_multisine
from inferctl.experiment.mimo_rounding import drop_rounding_noise
from inferctl.plant.twin import DigitalTwin, TwinParams


def test_the_row_of_an_input_without_feedback_becomes_noise_free():
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("over_actuated")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4.0, f_max_hz=496.0,
                                    rms=0.9, seed=1, matrix="dft")
    res = run_mimo_experiments(ct, kexp_per_loop(twin, "over_actuated"), d, n_periods=12,
                               n_transient=2, seed=5, noise_bins=0)
    out = drop_rounding_noise(res)
    i_a2 = list(res.closed_loop.outputs).index("a2")
    sd_before, sd = res.closed_loop.std(), out.closed_loop.std()
    assert np.all(sd[:, i_a2, :] == 0.0)
    others = [i for i in range(sd.shape[1]) if i != i_a2]
    assert np.array_equal(sd[:, others, :], sd_before[:, others, :])
    assert np.array_equal(out.closed_loop.data, res.closed_loop.data)
    assert np.all(sd_before[:, others, :] > 1e-9 * np.abs(res.closed_loop.data[:, others, :]).max(
        axis=2, keepdims=True))
    assert drop_rounding_noise(out) is out          # nothing left to drop
