"""Nominal K4_NP / K9_NP on a toy flexible plant (Ch. 5) and step-response metrics."""

import importlib.util

import control
import numpy as np
import pytest

from inferctl.design import criteria as cr
from inferctl.design import problems as pr
from inferctl.design.kexp import design_kexp
from inferctl.design.nominal import design_nominal, step_metrics, step_responses
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse

TWO_PI = 2 * np.pi


def two_mass():
    m, k, ks = 0.5, (TWO_PI * 35) ** 2 * 0.25, (TWO_PI * 5) ** 2
    c, cs = 2 * 0.02 * np.sqrt(k * 0.25), 0.5
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1
    A[2] = [-(k + ks / 2) / m, k / m, -(c + cs / 2) / m, c / m]
    A[3] = [k / m, -(k + ks / 2) / m, c / m, -(c + cs / 2) / m]
    return control.ss(A, [[0], [0], [1 / m], [0]], [[0, 1, 0, 0], [1, 0, 0, 0]], np.zeros((2, 1)))


def test_step_metrics_closed_forms():
    # first order: x = 1 - exp(-(t - t0)/tau): no overshoot, 2 % settling at tau ln 50
    tau, t0 = 0.02, 0.1
    t = np.arange(0, 0.5, 1e-5)
    x = np.where(t >= t0, 1 - np.exp(-(t - t0) / tau), 0.0)
    m = step_metrics(t, x, step_m=1.0, t_step_s=t0)
    assert m.overshoot_pct == 0.0
    assert m.settling_time_s == pytest.approx(tau * np.log(50), abs=2e-5)
    # second order underdamped: overshoot exp(-zeta pi / sqrt(1 - zeta^2))
    zeta, wn = 0.3, 100.0
    wd = wn * np.sqrt(1 - zeta**2)
    tt = np.clip(t - t0, 0, None)
    x = 1 - np.exp(-zeta * wn * tt) * (np.cos(wd * tt) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * tt))
    m = step_metrics(t, x, step_m=1.0, t_step_s=t0)
    assert m.overshoot_pct == pytest.approx(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), rel=1e-6)


def test_step_response_first_order_loop_exact():
    # Gz = Gy = 1/s, K = k: r_z -> y is k/(s + k); ZOH sampling is exact for the step
    k = 50.0
    G = control.ss([[0.0]], [[1.0]], [[1.0], [1.0]], [[0.0], [0.0]])
    res = step_responses(G, {"P": control.ss([], [], [], [[k]])}, step_m=5e-5, t_end_s=0.3)["P"]
    tt = np.clip(res.t_s - 0.1, 0, None)
    want = np.where(res.t_s >= 0.1, 5e-5 * (1 - np.exp(-k * tt)), 0.0)
    assert np.max(np.abs(res.y - want)) < 1e-15
    assert res.metrics_y.overshoot_pct == 0.0
    assert res.metrics_y.settling_time_s == pytest.approx(np.log(50) / k, abs=1e-3)


HAVE_HINFSYN = importlib.util.find_spec("inferctl.design.hinfsyn") is not None


@pytest.mark.skipif(not HAVE_HINFSYN, reason="inferctl.design.hinfsyn not available yet")
def test_nominal_design_inferential_beats_standard():
    G = two_mass()
    wts = Weights().for_plant(G[1, 0], 60.0)
    kexp = design_kexp(G[1, 0])
    nd = design_nominal(G, wts, extra_controllers={"K_exp": kexp.K_continuous})
    J = nd.J_table
    # recomputed criteria equal the synthesis gammas (within the bisection tolerance)
    assert J["K4_NP"]["J4"] == pytest.approx(nd.gamma4, rel=1e-3)
    assert J["K9_NP"]["J9"] == pytest.approx(nd.gamma9, rel=1e-3)
    # optimality: K9_NP is better on the nine-block criterion, K4_NP on the four-block one
    assert J["K9_NP"]["J9"] <= J["K4_NP"]["J9"]
    assert J["K4_NP"]["J4"] <= J["K_exp"]["J4"]
    assert J["K9_NP"]["J9"] <= J["K_exp"]["J9"]
    assert nd.improvement > 1.0
    # final controllers: K9 has inputs [r_z, e_y]; both stabilize G; J from the final K9 on data
    assert list(nd.K9.input_labels) == ["r_z", "e_y"]
    assert pr.inferential_loop_stability(G, nd.K9).stable
    assert pr.inferential_loop_stability(G, nd.K4).stable
    om = np.geomspace(TWO_PI * 1e-3, TWO_PI * 1e4, 20000)
    Gf = FrequencyResponse.from_system(G, om)
    assert cr.J9(Gf, nd.K9, wts).value == pytest.approx(nd.gamma9, rel=1e-3)
    # step responses run for all controllers on the same model
    steps = step_responses(G, {"K_exp": kexp.K_discrete, "K4": nd.K4, "K9": nd.K9})
    assert steps["K4"].metrics_z.overshoot_pct > steps["K9"].metrics_z.overshoot_pct
