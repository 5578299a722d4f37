"""The tracking inferential criterion (inferctl.design.tracking, docs/tracking.md).

References:
- the generalized plant against an independent per-frequency evaluation of its defining formula
  (eq. 3.13 with the r_z column changed), as test_problems does for the thesis criterion;
- the static tracking bound |rho/kappa - 1| <= J/(beta1 g0 sqrt(alpha^2 beta2^2 + kappa^2)),
  derived in docs/tracking.md from the DC column, checked on synthesized controllers;
- kappa_from_frf against the closed form of a ratio kappa + c w^2 (exact) and the twin-like
  two-mode plant's exact DC ratio (error O(w^4), bounded below).
"""

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import tf_matrix_ss
from inferctl.design import criteria as cr
from inferctl.design import problems as pr
from inferctl.design.hinfsyn import hinfsyn
from inferctl.design.tracking import TrackingSpec, dc_ratio, kappa_from_frf, tracking_error_bound
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.lft import lft_lower

TWO_PI = 2 * np.pi
EPS = np.finfo(float).eps


def _fr(sys, pts):
    return np.moveaxis(np.asarray(sys(pts, squeeze=False)), -1, 0)


def plant(gain_y: float = 0.8, dt: float | None = None) -> control.StateSpace:
    """Gz = 1/(s^2/w^2 + 2 z s/w + 1) (5 Hz suspension), Gy = gain_y * Gz * (s/60 + 1)/(s/90 + 1)."""
    w, zeta = TWO_PI * 5, 0.05
    gz = control.tf([1.0], [1 / w**2, 2 * zeta / w, 1.0])
    gy = gain_y * gz * control.tf([1 / (TWO_PI * 60), 1.0], [1 / (TWO_PI * 90), 1.0])
    G = tf_matrix_ss([[gz], [gy]])
    return G if dt is None else control.sample_system(G, dt, method="zoh")


def weights(G: control.StateSpace, spec: TrackingSpec | None) -> Weights:
    return Weights(alpha=1.0, beta1=1.25, beta2=1.25, tr_fb_hz=2.0, tracking=spec).for_plant(G[1, 0], 1.0)


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_generalized_plant_equals_its_formula(dt):
    G = plant(dt=dt)
    spec = TrackingSpec(corner_hz=0.1, dc_gain=50.0, kappa=0.8)
    wts = weights(G, spec)
    rng = np.random.default_rng(1)
    np.random.seed(1)  # noqa: NPY002 (control.rss draws from the global state)
    while True:
        Ks = control.rss(3, 1, 2)
        if np.all(np.real(control.poles(Ks)) < -0.05):
            break
    Ks = Ks if dt is None else control.sample_system(Ks, dt, method="tustin")
    del rng
    cl = lft_lower(pr.nine_block_plant(G, wts), Ks)
    w = np.geomspace(0.01, 0.9 * np.pi / dt if dt else 300, 50)
    pts = np.exp(1j * w * dt) if dt else 1j * w
    gs = control.series(wts.w1_ss(dt), G)
    S = control.feedback(control.ss([], [], [], [[1.0]], dt or 0), control.series(Ks[0, 1], gs[1, 0]))
    left = np.concatenate([_fr(gs[0, 0], pts), _fr(gs[1, 0], pts), np.ones((w.size, 1, 1))], 1)
    right = np.concatenate([_fr(Ks, pts), np.ones((w.size, 1, 1))], 2)
    M = left @ (_fr(S, pts) * right)
    tr = _fr(wts.tr_ss(dt), pts)[:, 0, 0]
    M[:, 0, 0] -= tr
    M[:, 1, 0] -= spec.kappa * tr  # the y reference model
    M = wts.W_matrix() @ M @ wts.V_matrix()
    M[:, :, 0] *= _fr(wts.wr_ss(dt), pts)[:, :, 0]
    got = _fr(cl, pts)
    # both sides evaluate resolvents (z I - A)^{-1} next to W1's integrator and W_r's slow pole:
    # a backward-stable solve is accurate to n eps ||A|| ||(z I - A)^{-1}|| relative
    A = np.asarray(cl.A)
    cond = max(np.linalg.norm(A, 2) * np.linalg.norm(np.linalg.inv(p * np.eye(A.shape[0]) - A), 2)
               for p in pts)
    assert np.max(np.abs(got - M)) <= 10 * A.shape[0] * EPS * cond * np.max(np.abs(M))


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_criterion_on_data_equals_state_space(dt):
    G = plant(dt=dt)
    wts = weights(G, TrackingSpec(corner_hz=0.1, dc_gain=50.0, kappa=dc_ratio(G)))
    res = hinfsyn(pr.nine_block_plant(G, wts), gamma_rel_tol=1e-4)
    K = pr.final_controller(res.controller, wts)
    w = np.geomspace(0.02, 0.9 * np.pi / dt if dt else 300, 80)
    frd = FrequencyResponse.from_system(G, w)
    on_data = cr.J9(frd, K, wts)
    on_ss = cr.J9(G, None, wts, K_s=res.controller, omega_rad_s=w)
    np.testing.assert_allclose(on_data.sigma_max, on_ss.sigma_max, rtol=1e-7)


@pytest.mark.parametrize(("gain_y", "dc_gain"), [(0.8, 1000.0), (1.3, 1000.0), (-0.6, 300.0)])
def test_synthesis_tracks_within_the_dc_bound(gain_y, dc_gain):
    """The optimum of the tracking criterion has rho = kappa at DC (docs/tracking.md)."""
    G = plant(gain_y)
    kappa = dc_ratio(G)
    np.testing.assert_allclose(kappa, gain_y, rtol=1e-9)
    spec = TrackingSpec(corner_hz=0.1, dc_gain=dc_gain, kappa=kappa)
    wts = weights(G, spec)
    # the criterion alone: any controller with value J tracks to the DC bound
    res = hinfsyn(pr.nine_block_plant(G, wts), gamma_rel_tol=1e-4)
    K = pr.final_controller(res.controller, wts)
    loop = pr.inferential_loop(G, K)  # [r_z, r_y, r_u] -> [z, y, u]
    z_dc = float(np.real(np.asarray(loop(1j * 1e-7))[0, 0]))
    bound = tracking_error_bound(res.gamma, spec, 1.0, 1.25, 1.25)
    assert abs(z_dc - 1.0) <= bound
    # the parametrization (synthesis_form): the DC ratio is kappa + K_a(0)/(g0 K_b(0))
    P_syn, T = pr.synthesis_form(pr.nine_block_plant(G, wts), wts, kappa)
    res_p = hinfsyn(P_syn, gamma_rel_tol=1e-4)
    ka, kb = (complex(np.asarray(res_p.controller(1j * 1e-7))[0, j]) for j in (0, 1))
    loop_p = pr.inferential_loop(G, pr.final_controller(pr.standard_controller(res_p.controller, T), wts))
    z_dc_p = float(np.real(np.asarray(loop_p(1j * 1e-7))[0, 0]))
    np.testing.assert_allclose(z_dc_p - 1.0, (ka / (dc_gain * kb * kappa)).real, rtol=1e-3, atol=1e-9)
    assert abs(z_dc_p - 1.0) <= bound
    # and the thesis criterion does not: its DC gain is off by far more than that bound
    res_t = hinfsyn(pr.nine_block_plant(G, weights(G, None)), gamma_rel_tol=1e-4)
    loop_t = pr.inferential_loop(G, pr.final_controller(res_t.controller, weights(G, None)))
    z_dc_t = float(np.real(np.asarray(loop_t(1j * 1e-7))[0, 0]))
    assert abs(z_dc_t - 1.0) > 10 * bound


@settings(max_examples=30, deadline=None)
@given(kappa=st.floats(-5, 5).filter(lambda k: abs(k) > 1e-2), c=st.floats(-1e-2, 1e-2),
       f1=st.floats(0.1, 2.0), df=st.floats(0.1, 2.0))
def test_kappa_from_frf_is_exact_for_a_quadratic_ratio(kappa, c, f1, df):
    om = TWO_PI * np.array([f1, f1 + df])
    gz = (1.0 + 0.3j) / (1.0 + 1j * om)
    gy = gz * (kappa + c * om**2)
    frd = FrequencyResponse(om, np.stack([gz, gy], 1)[:, :, None], ("z", "y"), ("u",))
    # two-point extrapolation of an exact quadratic: rounding only, amplified by w2^2/(w2^2 - w1^2)
    amp = om[1] ** 2 / (om[1] ** 2 - om[0] ** 2)
    assert abs(kappa_from_frf(frd) - kappa) <= 20 * EPS * amp * (abs(kappa) + abs(c) * om[1] ** 2)


def test_kappa_from_frf_on_a_suspension_mode():
    G = plant(0.8)
    om = TWO_PI * np.array([1.0, 2.0, 3.0])
    frd = FrequencyResponse.from_system(G, om)
    # r(w) = kappa (1 + j w/(2 pi 60))/(1 + j w/(2 pi 90)): the O(w^4) remainder of the
    # extrapolation from 1 and 2 Hz is below (w2/w_60)^4 = (2/60)^4 = 1.2e-6 relative
    assert abs(kappa_from_frf(frd) / 0.8 - 1.0) <= (2.0 / 60.0) ** 4


def test_bad_specs_are_clear_errors():
    with pytest.raises(DataError, match="dc_gain"):
        TrackingSpec(dc_gain=1.0)
    with pytest.raises(DataError, match="kappa"):
        TrackingSpec(kappa=0.0)
    G = plant()
    frd = FrequencyResponse.from_system(G, np.array([1.0, 2.0]))
    with pytest.raises(DataError, match="kappa"):
        cr.J9(frd, control.ss([], [], [], [[1.0, 1.0]]), weights(G, TrackingSpec()))
    assert math.isfinite(dc_ratio(G))


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_synthesis_form_is_the_same_closed_loop(dt):
    """F_l(P_syn, K) = F_l(P, K T): the transform is a pre-compensator of the controller."""
    G = plant(dt=dt)
    wts = weights(G, TrackingSpec(corner_hz=0.5, dc_gain=100.0, kappa=dc_ratio(G)))
    P = pr.nine_block_plant(G, wts)
    P_syn, T = pr.synthesis_form(P, wts, dc_ratio(G))
    np.random.seed(3)  # noqa: NPY002 (control.rss draws from the global state)
    while True:
        Ks = control.rss(3, 1, 2)
        if np.all(np.real(control.poles(Ks)) < -0.05):
            break
    Ks = Ks if dt is None else control.sample_system(Ks, dt, method="tustin")
    w = np.geomspace(0.01, 0.9 * np.pi / dt if dt else 300, 40)
    pts = np.exp(1j * w * dt) if dt else 1j * w
    a = _fr(lft_lower(P_syn, Ks), pts)
    b = _fr(lft_lower(P, pr.standard_controller(Ks, T)), pts)
    A = np.asarray(lft_lower(P_syn, Ks).A)
    cond = max(np.linalg.norm(A, 2) * np.linalg.norm(np.linalg.inv(p * np.eye(A.shape[0]) - A), 2)
               for p in pts)
    assert np.max(np.abs(a - b)) <= 10 * A.shape[0] * EPS * cond * np.max(np.abs(b))
    assert pr.synthesis_form(P, weights(G, None), 0.0) == (P, None)
