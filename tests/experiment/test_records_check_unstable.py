"""The record check with an open-loop unstable controller in the loop (issue 21).

Reference: a closed loop simulated here (stable plant, controller with a pole at z = 1.05,
stable closed loop): the recorded ``u_c`` is the controller's output by construction, so the
observer prediction must match it to rounding (1e-9 of its peak after the observer's transient,
whose poles are inside 0.9 here), and a controller 10 % off must miss it by far more.
"""

import numpy as np

from inferctl.experiment.records_check import ControllerMatrices, observer_output


def _loop(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    # plant G(z) = 0.5 / (z - 0.5), controller K(z) = 0.4 / (z - 1.05) (unstable on its own)
    a_g, b_g, a_k, b_k = 0.5, 0.5, 1.05, 0.4
    r_u = rng.standard_normal(n)
    xg = xk = 0.0
    e, uc = np.empty(n), np.empty(n)
    for k in range(n):
        y = xg
        e[k] = -y
        uc[k] = xk
        u = uc[k] + r_u[k]
        xg = a_g * xg + b_g * u
        xk = a_k * xk + b_k * e[k]
    return e, uc


def test_observer_predicts_an_unstable_controllers_output_from_the_record():
    e, uc = _loop()
    assert np.max(np.abs(uc)) < 1e3  # the closed loop is stable
    K = ControllerMatrices(np.array([[1.05]]), np.array([[0.4]]), np.array([[1.0]]),
                           np.array([[0.0]]), 1e-3)
    got = observer_output(K, np.zeros_like(e), e, uc)
    assert np.max(np.abs(got - uc)[200:]) <= 1e-9 * np.max(np.abs(uc))
    wrong = ControllerMatrices(K.A, 1.1 * K.B, K.C, K.D, 1e-3)
    bad = observer_output(wrong, np.zeros_like(e), e, uc)
    assert np.max(np.abs(bad - uc)[200:]) > 1e-3 * np.max(np.abs(uc))
