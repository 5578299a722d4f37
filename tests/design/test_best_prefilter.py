"""DC prefilter, best achievable design and criteria on frequency-response data.

References: the prefilter's definition (``r_z -> z`` is linear in ``K1``, so ``[c K1, K2]`` with
``c = 1/T(0)`` has DC gain exactly one); the H-infinity optimum's closed-loop norm on its own
model equals the achieved gamma (eq. 3.14, App. A), so J9 evaluated on that model's FRF (dense
grid, refined near the peaks) must equal ``gamma9`` to the bisection tolerance.
"""

import control
import numpy as np
import pytest

from inferctl.design.best import best_achievable
from inferctl.design.criteria import closed_loop_rz
from inferctl.design.evaluate import criteria_on_frd, to_sampling_time
from inferctl.design.nominal import design_nominal
from inferctl.design.prefilter import dc_prefilter, scale_reference
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse

# Gz = Gy = 1/(s^2 + 0.2 s + 100): a lightly damped 1.6 Hz mode, one output pair
G = control.ss([[0.0, 1.0], [-100.0, -0.2]], [[0.0], [1.0]], [[1.0, 0.0], [1.0, 0.0]], [[0.0], [0.0]])
W = Weights().for_plant(G[1, 0], bandwidth_hz=0.5)


@pytest.fixture(scope="module")
def design():
    return design_nominal(G, W)


def test_dc_prefilter_gives_unit_static_tracking(design):
    c = dc_prefilter(G, design.K9)
    K9dc = scale_reference(design.K9, c)
    dc = complex(np.asarray(closed_loop_rz(G, K9dc)(0.0))[0, 0])
    assert dc.real == pytest.approx(1.0, abs=1e-9)
    assert abs(dc.imag) < 1e-12
    # the feedback column is untouched
    np.testing.assert_array_equal(np.asarray(K9dc.B)[:, 1], np.asarray(design.K9.B)[:, 1])


def test_best_achievable_meets_its_gamma_on_its_own_frf():
    ts = 1e-3
    Gd = control.sample_system(G, ts, method="zoh")
    om = 2 * np.pi * np.geomspace(0.01, 0.999 * 500, 2000)

    def evaluate(w):
        return FrequencyResponse.from_system(Gd, w)

    best = best_achievable(Gd, W, evaluate(om), evaluate=evaluate, gamma_rel_tol=1e-5)
    assert best.n_states_model == 2
    assert best.J9_truth == pytest.approx(best.gamma9, rel=1e-3)
    # grid maximum without refinement never exceeds the refined value
    coarse = criteria_on_frd(evaluate(om), {"K9": to_sampling_time(best.K9, ts)}, W)["K9"]["J9"]
    assert coarse <= best.J9_truth * (1 + 1e-12)
