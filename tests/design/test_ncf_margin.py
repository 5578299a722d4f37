"""ncf_margin against RobustAndOptimalControl.jl's test values, closed forms and a dense grid.

Reference values: JuliaControl/RobustAndOptimalControl.jl, test/test_glover_mcfarlane.jl
(``ncfmargin(p, cL) ~ 0.7069`` for ``p = 4/(s - 0.001)``, ``cL = 1``; ``ncfmargin(P, K) ~ 0.4472`` for
``P = (s + 5)/(s^2 + 2 s + 10)`` with the 4-state loop-shaping controller ``K = -K0`` printed there).
"""

import math

import control
import numpy as np
import pytest

from inferctl.design.loopshaping import ncf_synthesis
from inferctl.design.ncf_margin import four_block_loop, ncf_margin
from inferctl.errors import DataError, ShapeError

# K0 of test_glover_mcfarlane.jl (4 decimals); the test there asserts nugap(K, -K0) < 1e-4
K0 = control.ss(
    [[0.0, -0.7189, 0.0453, -2.9175], [0.0, -2.0493, -2.5616, 2.0], [0.0, 3.601, -0.4988, 0.0],
     [0.0, -1.2189, -0.5797, -2.9175]],
    [[0.0], [0.0985], [0.7981], [1.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])
P_GMF = control.tf([1, 5], [1, 2, 10])


def test_unstable_first_order_plant_static_controller():
    # peer value 0.7069 (atol 1e-3); closed form: sigma_max^2 = 2 |S|^2 (1 + |P|^2)
    # = 2 (w^2 + eps^2 + 16) / ((4 - eps)^2 + w^2), largest at w = 0
    eps = 1e-3
    r = ncf_margin(control.tf([4], [1, -eps]), control.tf([1], [1]))
    assert r.margin == pytest.approx(0.7069, abs=1e-3)
    assert r.margin == pytest.approx((4 - eps) / math.sqrt(2 * (16 + eps**2)), rel=1e-10)
    assert r.stable and r.peak_omega_rad_s == 0.0
    assert r.closed_loop_norm == pytest.approx(1 / r.margin)


def test_glover_mcfarlane_controller_with_integrator():
    # peer value 0.4472 (atol 1e-3); closed form: K has an integrator, so at DC the four-block
    # matrix is [[0, 0], [1/P(0), 1]] with P(0) = 1/2: norm sqrt(5), margin 1/sqrt(5)
    r = ncf_margin(P_GMF, -K0)
    assert r.margin == pytest.approx(0.4472, abs=1e-3)
    assert r.margin == pytest.approx(1 / math.sqrt(5), rel=1e-9)
    # the same controller in positive feedback
    assert ncf_margin(P_GMF, K0, sign="positive").margin == pytest.approx(r.margin, rel=1e-12)
    # K0 in negative feedback destabilizes the loop: margin 0
    bad = ncf_margin(P_GMF, K0)
    assert bad.margin == 0.0 and not bad.stable and math.isinf(bad.closed_loop_norm)


def test_discrete_tustin_image_has_the_same_margin():
    # the Tustin map z = (1 + s ts/2)/(1 - s ts/2) is a change of variable: same sup, same margin
    ts = 0.01
    Pd = control.c2d(control.ss(P_GMF), ts, "tustin")
    Kd = control.c2d(-K0, ts, "tustin")
    assert ncf_margin(Pd, Kd).margin == pytest.approx(ncf_margin(P_GMF, -K0).margin, rel=1e-9)


def test_against_dense_grid_of_the_four_block():
    # independent evaluation: [I; K](I + P K)^{-1}[I, P] built from python-control's algebra
    np.random.seed(2)  # noqa: NPY002 - control.rss draws from numpy's global generator
    G = control.rss(4, 2, 2)
    K = control.ss(-np.eye(2) * 3.0, np.eye(2), 0.5 * np.eye(2), np.zeros((2, 2)))
    r = ncf_margin(G, K)
    assert r.stable
    # the grid includes w = 0: here the peak is at DC (a closed-loop pole at -0.024 rad/s makes
    # the log grid's first point, 1e-3 rad/s, already 8e-4 below it)
    w = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 4000)])
    T = four_block_loop(G, K)
    Gw = np.moveaxis(np.asarray(G(1j * w, squeeze=False)), -1, 0)
    Kw = np.moveaxis(np.asarray(K(1j * w, squeeze=False)), -1, 0)
    eye2 = np.broadcast_to(np.eye(2), Gw.shape)
    S = np.linalg.inv(eye2 + Gw @ Kw)
    top = np.concatenate([S, S @ Gw], axis=2)
    blk = np.concatenate([top, np.concatenate([Kw @ S, Kw @ S @ Gw], axis=2)], axis=1)
    sig = np.linalg.svd(blk, compute_uv=False)[:, 0]
    Tw = np.moveaxis(np.asarray(T(1j * w, squeeze=False)), -1, 0)
    assert np.max(np.abs(Tw - blk)) <= 1e-9 * np.max(np.abs(blk))
    # upper side: no grid point above the norm, up to its rtol (1e-10, ncf_margin's default);
    # lower side: the peak (at w = 0) is on the grid, so they agree to that rtol plus the
    # rounding of the dense evaluation (~eps cond(I + G K) ||blk||, measured 1.4e-14)
    assert 1 / r.margin >= np.max(sig) * (1 - 1e-10)
    assert 1 / r.margin == pytest.approx(np.max(sig), rel=1e-9)


def test_optimal_loop_shaping_margin_is_one_over_gamma_opt():
    # McFarlane-Glover: b_opt = 1/gamma_opt = sqrt(1 - ||[N M]||_H^2) (thesis eq. (3.6)); the
    # central controller at gamma achieves b >= 1/gamma, and no controller beats b_opt
    Gs = control.ss(control.tf([200], [10, 1]) * control.tf([1], [0.05, 1]) ** 2
                    * control.tf([1, 2], [1, 1e-6]))
    res = ncf_synthesis(Gs, factor=1.1)
    b = ncf_margin(Gs, res.controller).margin
    assert b >= (1 / res.gamma) * (1 - 1e-6)
    assert b <= (1 / res.gamma_opt) * (1 + 1e-9)


def test_bad_input():
    with pytest.raises(ShapeError):
        ncf_margin(control.rss(2, 2, 1), control.tf([1], [1]))
    with pytest.raises(DataError):
        ncf_margin(control.tf([1], [1, 1]), control.tf([1], [1, 1], 0.1))
    with pytest.raises(DataError):  # I + D_P D_K = 0
        ncf_margin(control.tf([1], [1]), control.tf([-1], [1]))
    with pytest.raises(DataError):
        ncf_margin(control.tf([1], [1, 1]), control.tf([1], [1]), sign="pos")  # type: ignore[arg-type]
