"""The actuator comparison's grading (issue 20 item 6), against independent oracles.

References: (1) on the SISO thesis loop the MIMO best achievable design (nine-block problem of
:mod:`inferctl.design.mimo_problems` on the twin's exact model) equals the SISO library's
:func:`inferctl.design.best.best_achievable`
(thesis criterion, the same ``W1``): two syntheses of the same nine-block problem (different code,
different realizations), each within its bisection tolerance of the optimum, so the truth's ``J9``
agree to the looser tolerance (1e-3, plus 1e-6 for the norm computations); (2) on a decoupled toy
whose extra input and output do not touch ``z`` or the first loop, the MIMO ``r_z -> z`` loop and
DC prefilter equal the SISO ones (:func:`inferctl.design.criteria.closed_loop_rz`,
:func:`inferctl.design.prefilter.dc_prefilter`) to rounding; (3) step figures of a first-order
discrete loop in closed form ``z_k = 1 - a^k``; (4) the JSON round trip is exact.
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

from helpers import tf_matrix_ss
from helpers.twin_kexp import kexp
from helpers.twin_kexp import kexp_per_loop as helper
from inferctl.design.best import best_achievable
from inferctl.design.criteria import closed_loop_rz as siso_closed_loop_rz
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.mimo_nominal import mimo_J9
from inferctl.design.mimo_problems import mimo_nine_block_plant
from inferctl.design.mimo_weights import mimo_weights_for_plant
from inferctl.design.prefilter import dc_prefilter
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.robust.mimo_compare import (
    closed_loop_rz,
    compare_configurations,
    mimo_dc_prefilter,
    step_figures,
)
from inferctl.robust.mimo_compare_chain import kexp_per_loop
from inferctl.robust.mimo_compare_types import (
    ActuatorComparison,
    CompareOptions,
    CompareSpec,
    ConfigurationResult,
    DesignFigures,
    ScanPoint,
    comparison_markdown,
)

TS = 1e-3


def test_siso_best_equals_the_siso_library():
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("siso")
    G = ct.linear_model(f_max_hz=700.0)  # the twin's modes to 700 Hz: a smaller exact model
    f = np.geomspace(1.0, 499.0, 400)
    W = mimo_weights_for_plant(ct.frf(2 * np.pi * f), n_y=1, bandwidth_hz=60.0)
    loop = W.loops[0]
    Ws = Weights(w1=dataclasses.replace(loop, gain=loop.gain * abs(float(W.decoupler[0, 0]))))
    tol = 1e-3
    res = hinfsyn(mimo_nine_block_plant(G, W, n_z=1), gamma_rel_tol=tol)
    j_mimo = mimo_J9(G, W, res.controller, n_z=1).value
    fine = np.geomspace(0.1, 499.9, 3000)
    siso = best_achievable(G, Ws, FrequencyResponse.from_system(G, 2 * np.pi * fine),
                           gamma_rel_tol=tol)
    assert j_mimo == pytest.approx(siso.J9_truth, rel=tol + 1e-6)
    assert j_mimo == pytest.approx(siso.gamma9, rel=tol + 1e-6)


def _toy() -> tuple[control.StateSpace, control.StateSpace, control.StateSpace, control.StateSpace]:
    """SISO ``[gz; gy]`` and a 2-input version whose second input only drives a second output."""
    g1 = control.tf([0.2, 0.02], [1.0, -0.9, 0.18], TS)  # poles 0.6, 0.3 (well conditioned at z = 1)
    gz = control.tf([0.3], [1.0, -0.5], TS)
    h = control.tf([0.5], [1.0, -0.2], TS)
    G1 = tf_matrix_ss([[gz], [g1]], TS)
    G2 = control.ss(control.append(G1, control.ss(h)))  # u1 -> [z; y1], u2 -> y2
    k = control.tf([0.8, -0.2], [1.0, -0.4], TS)
    c = {v: control.tf([v], [1.0], TS) for v in (0.0, 0.8, 1.5)}
    K1 = tf_matrix_ss([[c[0.8], k]], TS)
    Kx = tf_matrix_ss([[c[0.8], k, c[0.0]], [c[0.0], c[0.0], c[1.5]]], TS)
    return G1, K1, G2, Kx


def test_decoupled_toy_reference_loop_and_prefilter_equal_siso():
    G1, K1, G2, Kx = _toy()
    c_siso = dc_prefilter(G1, K1)
    C1 = mimo_dc_prefilter(G1, K1, 1)
    C2 = mimo_dc_prefilter(G2, Kx, 1)
    assert C1.shape == (1, 1) and C1[0, 0] == pytest.approx(c_siso, rel=1e-10)
    assert C2[0, 0] == pytest.approx(c_siso, rel=1e-10)
    w = 2 * np.pi * np.geomspace(0.1, 400.0, 50)
    ref = FrequencyResponse.from_system(siso_closed_loop_rz(G1, K1), w).data[:, :1]
    for G, K in ((G1, K1), (G2, Kx)):
        got = FrequencyResponse.from_system(closed_loop_rz(G, K, 1), w).data
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=0)


def test_step_figures_of_a_first_order_loop():
    a, b, step, n0 = 0.9, 0.3, 2e-5, 100
    # x+ = a x + (1 - a) r ; z = x ; u = b (r - x)  =>  z_k = step (1 - a^(k - n0)) after the step
    cl = control.ss([[a]], [[1 - a, 0.0]], [[1.0], [0.0], [-b]], [[0.0, 0.0], [0.0, 0.0], [b, 0.0]], TS)
    spec = CompareSpec(step_m=step, t_step_s=n0 * TS, t_end_s=1.0)
    Tu = np.array([[1.0], [0.0], [1.0]])
    fig = step_figures(cl, Tu, 1, 1, spec)
    k = np.arange(0, 1000 - n0 + 1)
    z = step * (1 - a ** k)
    u = b * step * a ** k
    assert fig.z_end == pytest.approx(z[-1] / step, rel=1e-12)
    assert fig.overshoot_pct == 0.0
    # 10-90 % rise of 1 - a^k, linear interpolation between samples (design.step_metrics)
    k10, k90 = np.log(0.9) / np.log(a), np.log(0.1) / np.log(a)
    assert fig.rise_time_s == pytest.approx((k90 - k10) * TS, abs=TS)
    assert fig.u_peak_a == pytest.approx((b * step, 0.0, b * step), rel=1e-12)
    rms = math.sqrt(np.mean(u ** 2))
    assert fig.u_rms_a[0] == pytest.approx(rms, rel=1e-12) and fig.u_rms_a[1] == 0.0


def _design(name: str, wc: float) -> DesignFigures:
    g = None if not math.isfinite(wc) else True
    return DesignFigures(name, 3.5, 3.7, 2.3, wc, 2.0, g, g, 2.6, 0.38, 1.0, 1.0, 23.0, 9.8e-3,
                         0.18, (3.9, 2.8, 1.6), (0.17, 0.22, 0.17), 1e-3, (-0.999, 0.0))


def test_json_round_trip_and_table():
    conf = ConfigurationResult("over_actuated", ("a1", "a2", "a3"), ("s1", "s3"), ("s2",), 21,
                               (-0.9999987,), 64, (_design("best", math.nan),
                                                   _design("K9_NP", math.inf)),
                               (ScanPoint(40.0, 3.0, 3.2, 7.0), ScanPoint(60.0, 3.4, 3.6, math.inf)),
                               40.0, 0.99, 12.5, (("K9_NP", 0), ("K9_RP", 4)))
    comp = ActuatorComparison(CompareSpec(), (conf,))
    text = comp.to_json()
    back = ActuatorComparison.from_json(text)
    assert back.to_json() == text
    d = back.configuration("over_actuated").design("K9_NP")
    assert math.isinf(d.J_wc) and d.guarantee is None and d.u_peak_a == (3.9, 2.8, 1.6)
    assert math.isnan(back.configuration("over_actuated").design("best").J_wc)
    assert back.configuration("over_actuated").controller_poles_removed == (("K9_NP", 0),
                                                                           ("K9_RP", 4))
    md = comparison_markdown(back)
    assert "| (c) a1, a2, a3 / s1, s3 | K9_NP |" in md and "40: 7, 60: inf" in md
    with pytest.raises(DataError):
        ActuatorComparison.from_json('{"spec": {}}')
    with pytest.raises(DataError):
        back.configuration("siso")


@pytest.mark.parametrize("preset", ["siso", "a1_a3", "over_actuated"])
def test_kexp_per_loop_is_the_tests_controller(preset):
    # reference: tests/helpers/twin_kexp.py, the K_exp of every MIMO twin test (same formulas)
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    got = kexp_per_loop(twin, twin.with_channels(preset))
    ref = kexp(twin) if preset == "siso" else helper(twin, preset)
    w = 2 * np.pi * np.geomspace(0.5, 499.0, 40)
    np.testing.assert_allclose(FrequencyResponse.from_system(got, w).data,
                               FrequencyResponse.from_system(ref, w).data, rtol=1e-12, atol=0)


def test_bad_specification_and_options_are_one_line_errors():
    with pytest.raises(DataError, match="bandwidth_hz"):
        CompareSpec(bandwidth_hz=-60.0)
    with pytest.raises(DataError, match="t_step_s"):
        CompareSpec(t_step_s=2.0)
    with pytest.raises(DataError, match="n_transient"):
        CompareOptions(n_periods=2, n_transient=2)
    with pytest.raises(DataError, match="probability"):
        CompareOptions(probability=1.0)
    with pytest.raises(DataError, match="no model order"):
        CompareOptions(orders=(("siso", 13),)).order_of("a1_a3")
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    with pytest.raises(DataError, match="distinct"):
        compare_configurations(twin, ("siso", "siso"))
