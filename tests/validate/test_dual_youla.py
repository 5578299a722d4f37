"""Dual-Youla parametrization (thesis Def. 6.1, Thm 6.1, eq. 6.9-6.27, 6.40-6.45).

References: the algebraic identities of Sec. 6.1 checked against direct evaluation of
``[Gz; Gy; 1] (1 + K Gy)^{-1}`` (closed forms on the grid), and the closed-loop poles of the
perturbed plant computed by python-control's ``feedback``.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from _vsetup import TS, column_ss, controller, evaluate, grid_rad_s, plant
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.errors import AssumptionError
from inferctl.identify.model import closed_loop_check
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.lft import lft_upper
from inferctl.validate.interconnect import (
    plant_from_delta_ss,
    uncertain_plant,
    uncertain_plant_weighted,
    weighted_interconnection,
)
from inferctl.validate.youla import (
    closed_loop_column,
    delta_from_plant,
    dual_youla,
    plant_from_delta,
    youla_grid,
)

coef = st.floats(-0.9, 0.9)


def _delta(dt: float, k: float, a: float, b: float) -> control.StateSpace:
    """Stable first-order perturbation ``k (s + 1 + a) / (s + 2 + b)`` (Tustin if discrete)."""
    d = control.ss(control.tf([k, k * (1 + a)], [1, 2 + b]))
    return d if dt == 0 else control.c2d(d, dt, "tustin")


def _direct_closed_loop(G: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``[Gz S, Gy S, S]`` with ``S = 1/(1 + K Gy)``, shape (n, 3) (closed form)."""
    S = 1.0 / (1.0 + K * G[:, 1])
    return np.stack([G[:, 0] * S, G[:, 1] * S, S], axis=1)


def test_bezout_exact_and_factors(dy_c):
    w = grid_rad_s()
    g = youla_grid(dy_c, w)
    assert g.bezout_max < 1e-10
    # factors reproduce the model: N D^{-1} = G (eq. 4.8)
    G = evaluate(plant(), w).data[:, :, 0]
    assert np.max(np.abs(g.Ny / g.D - G[:, 1]) / np.abs(G[:, 1])) < 1e-10
    assert np.max(np.abs(g.Nz / g.D - G[:, 0]) / np.abs(G[:, 0])) < 1e-10
    # controller factors: Nk / Dk = K, and Ne = Dk [beta1 K, K, 1]
    K = evaluate(controller(), w).data[:, 0, 0]
    assert np.max(np.abs(g.Nk / g.Dk - K) / np.abs(K)) < 1e-10
    np.testing.assert_allclose(g.Ne[:, 1], g.Nk, rtol=1e-10)
    np.testing.assert_allclose(g.Ne[:, 0], 1.25 * g.Nk, rtol=1e-10)
    np.testing.assert_allclose(g.Ne[:, 2], g.Dk, rtol=1e-10)


@settings(max_examples=25)
@given(kz=st.floats(-2, 2), ku=st.floats(-0.5, 0.5), a=coef, b=coef)
def test_round_trip_plant_delta_plant(dy_c, kz, ku, a, b):
    """plant -> Delta -> plant (eq. 6.15 then 6.25) and Delta -> plant -> Delta."""
    w = grid_rad_s()
    g = youla_grid(dy_c, w)
    dz = evaluate(_delta(0, kz, a, b), w).data[:, 0, 0]
    du = evaluate(_delta(0, ku, b, a), w).data[:, 0, 0]
    G = plant_from_delta(g, dz, du)
    d = delta_from_plant(g, G)
    np.testing.assert_allclose(d.delta_z, dz, atol=1e-10 * (1 + np.abs(dz).max()))
    np.testing.assert_allclose(d.delta_u, du, atol=1e-10 * (1 + np.abs(du).max()))
    G2 = plant_from_delta(g, d.delta_z, d.delta_u)
    np.testing.assert_allclose(G2.data, G.data, rtol=1e-9)


@settings(max_examples=20)
@given(kz=st.floats(-3, 3), ku=st.floats(-3, 3), a=coef, b=coef)
def test_every_stable_delta_is_stabilized(dy_c, kz, ku, a, b):
    """Thm 6.1: any stable Delta gives a plant that K stabilizes (poles by python-control)."""
    P = plant_from_delta_ss(dy_c, _delta(0, kz, a, b), _delta(0, ku, b, a))
    assert closed_loop_check(P, controller()).stable


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
@settings(max_examples=25)
@given(kz=st.floats(-2, 2), ku1=st.floats(-0.5, 0.5), ku2=st.floats(-0.5, 0.5), a=coef)
def test_closed_loop_z_independent_of_delta_u(dy_c, kz, ku1, ku2, a):
    """Eq. (6.40)-(6.45): Gz S computed directly from the plant does not depend on Delta_u."""
    w = grid_rad_s()
    g = youla_grid(dy_c, w)
    K = evaluate(controller(), w).data[:, 0, 0]
    dz = evaluate(_delta(0, kz, a, 0.3), w).data[:, 0, 0]
    cols = []
    for ku in (ku1, ku2):
        du = evaluate(_delta(0, ku, -a, 0.1), w).data[:, 0, 0]
        G = plant_from_delta(g, dz, du).data[:, :, 0]
        direct = _direct_closed_loop(G, K)
        # the r_u column [Gz S; Gy S; S] is [Nz+dz; Ny+Dk du; D-Nk du] Dk (eq. 6.45)
        np.testing.assert_allclose(closed_loop_column(g, dz, du), direct, rtol=1e-9, atol=1e-12)
        cols.append(direct)
    np.testing.assert_allclose(cols[0][:, 0], cols[1][:, 0], rtol=1e-9, atol=1e-13)


def test_state_space_lft_matches_grid(dy_d):
    """F_u(Q, Delta) (state space) equals the grid formula (6.25) at 1 kHz."""
    w = grid_rad_s(dt=TS)
    g = youla_grid(dy_d, w)
    dz, du = _delta(TS, 0.7, 0.2, -0.3), _delta(TS, -0.2, 0.5, 0.1)
    P = plant_from_delta_ss(dy_d, dz, du)
    want = plant_from_delta(g, evaluate(dz, w).data[:, 0, 0], evaluate(du, w).data[:, 0, 0])
    np.testing.assert_allclose(evaluate(P, w).data, want.data, rtol=1e-8)
    Q = uncertain_plant(dy_d)
    assert Q.input_labels == ["w_z", "w_u", "u"] and Q.output_labels == ["v_z", "v_u", "z", "y"]
    # with overbounds absorbed: Delta = W Delta_bar
    Wz, Wu = _delta(TS, 0.3, 0.0, 0.5), _delta(TS, 0.1, -0.2, 0.2)
    QW = uncertain_plant_weighted(dy_d, Wz, Wu)
    PW = lft_upper(QW, control.append(dz, du), n_u=1, n_y=2)
    ev = lambda s: evaluate(s, w).data[:, 0, 0]  # noqa: E731
    want = plant_from_delta(g, ev(Wz) * ev(dz), ev(Wu) * ev(du))
    np.testing.assert_allclose(evaluate(PW, w).data, want.data, rtol=1e-8)


def test_weighted_interconnection_6_26(dy_d):
    """M_hat closed with Delta = weighted nine-block closed loop W [G; 1] S [b1 K, K, 1] V."""
    w = grid_rad_s(dt=TS)
    M = evaluate(weighted_interconnection(dy_d), w).data
    assert np.max(np.abs(M[:, :2, :2])) == 0.0  # upper-left block is zero (eq. 6.26)
    g = youla_grid(dy_d, w)
    dz = evaluate(_delta(TS, 0.4, 0.1, 0.2), w).data[:, 0, 0]
    du = evaluate(_delta(TS, 0.3, -0.4, 0.0), w).data[:, 0, 0]
    # F_u(M, diag(dz, du)) per frequency; M11 = 0 so it is M22 + M21 Delta M12
    F = M[:, 2:, 2:] + np.einsum("fij,fj,fjk->fik", M[:, 2:, :2], np.stack([dz, du], 1), M[:, :2, 2:])
    G = plant_from_delta(g, dz, du).data[:, :, 0]
    K = evaluate(controller(TS), w).data[:, 0, 0]
    col = _direct_closed_loop(G, K)
    row = np.stack([1.25 * K, K, np.ones_like(K)], axis=1)
    want = np.diag([1.25, 1, 1])[None] @ (col[:, :, None] * row[:, None, :])
    np.testing.assert_allclose(F, want, rtol=1e-8, atol=1e-12)


def test_truth_delta_of_a_stabilized_plant_is_recovered(dy_c):
    """Delta of another stabilized plant, computed by (6.15), reproduces that plant exactly."""
    w = grid_rad_s()
    g = youla_grid(dy_c, w)
    other = column_ss([[4, 20], [12]], [1, 3, 12])
    assert closed_loop_check(other, controller()).stable

    G0 = FrequencyResponse(w, evaluate(other, w).data, ("z", "y"), ("u",))
    d = delta_from_plant(g, G0)
    np.testing.assert_allclose(plant_from_delta(g, d.delta_z, d.delta_u).data, G0.data, rtol=1e-10)


def test_model_not_stabilized_is_named():
    """Thm 6.1's premise: a model that K does not stabilize raises the named condition."""
    with pytest.raises(AssumptionError, match="K_exp stabilizes the model") as err:
        dual_youla(plant(), -50 * controller())
    assert err.value.condition == "K_exp stabilizes the model"
