"""Worst-case performance J_WC (Sec. 7.2) and controller reduction (issue 9 item 7)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import sp_distillation as sp

from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.dk import DKOptions, closed_loop_response, dk_iteration
from inferctl.robust.reduce import HSV_RTOL, coprime_balanced_truncation, reduce_controller
from inferctl.robust.skewed import close_fixed_blocks
from inferctl.robust.worst_case import worst_case_of_response, worst_case_performance

GRID = np.logspace(-3, 3, 61)
SKEWED = BlockStructure((full_block(1, fixed=True), full_block(1, fixed=True), full_block(2)))


@pytest.fixture(scope="module")
def design():  # type: ignore[no-untyped-def]
    P, st = sp.plant()
    K, mu_peak, _ = dk_iteration(P, st, DKOptions(omega_rad_s=tuple(GRID), max_iter=3))
    return P, K, mu_peak


def test_worst_case_bounds_every_sampled_model(design) -> None:  # type: ignore[no-untyped-def]
    # Monte Carlo oracle: for random admissible Delta (|delta_i| <= 1 per frequency) the
    # performance sigma(F_u(M, Delta)) never exceeds the skewed-mu upper bound at that frequency
    P, K, _ = design
    wc = worst_case_performance(P, K, SKEWED, GRID)
    assert wc.robustly_stable and wc.reason == ""
    M = closed_loop_response(P, K, GRID)
    rng = np.random.default_rng(7)
    worst = np.zeros(GRID.size)
    for _ in range(200):
        phase = np.exp(1j * rng.uniform(0, 2 * np.pi, (GRID.size, 2)))
        d = phase * np.sqrt(rng.uniform(0, 1, (GRID.size, 2)))
        Q = np.zeros((GRID.size, 2, 2), complex)
        Q[:, 0, 0], Q[:, 1, 1] = d[:, 0], d[:, 1]
        F, _ = close_fixed_blocks(M, SKEWED, Q)
        worst = np.maximum(worst, np.linalg.norm(F, 2, axis=(1, 2)))
    assert np.all(worst <= wc.upper_curve * (1 + 1e-9))
    assert wc.lower <= wc.value * (1 + 1e-12)
    # the lower bound is attained by an admissible model, so it is at least the sampled worst
    assert wc.lower >= 0.999 * worst.max()
    # nominal performance (Delta = 0) is below the worst case
    assert np.linalg.norm(M[:, 2:, 2:], 2, axis=(1, 2)).max() <= wc.value


def test_not_stabilizing_is_infinite() -> None:
    P, _ = sp.plant()
    K = control.ss([[1.0]], np.ones((1, 2)), 10 * np.ones((2, 1)), np.zeros((2, 2)))  # unstable K
    wc = worst_case_performance(P, K, SKEWED, GRID)
    assert math.isinf(wc.value) and "does not stabilize" in wc.reason


def test_not_robustly_stable_is_infinite() -> None:
    M = np.zeros((2, 2, 2), complex)
    M[:, 0, 0] = [0.5, 1.5]
    M[:, 1, 1] = 2.0
    st = BlockStructure((full_block(1, fixed=True), full_block(1)))
    wc = worst_case_of_response(M, st, np.array([1.0, 2.0]))
    assert math.isinf(wc.value) and not wc.robustly_stable
    assert "1.5" in wc.reason


def test_full_order_truncation_is_identity(design) -> None:  # type: ignore[no-untyped-def]
    _, K, _ = design
    red = coprime_balanced_truncation(K, int(K.nstates))
    w = np.logspace(-3, 3, 25)
    a = np.asarray(K(1j * w))
    b = np.asarray(red.controller(1j * w))
    np.testing.assert_allclose(b, a, rtol=1e-7, atol=1e-9 * np.abs(a).max())
    hsv = red.hankel_singular_values
    assert np.all(hsv < 1.0) and np.all(np.diff(hsv) <= 1e-12)  # normalized factors: HSV < 1


def test_reduction_keeps_worst_case_within_2_percent(design) -> None:  # type: ignore[no-untyped-def]
    P, K, _ = design

    def j(Kr: control.StateSpace) -> float:
        return worst_case_performance(P, Kr, SKEWED, GRID).value

    res = reduce_controller(K, j, rel_tol=0.02, min_order=2)
    assert res.reduced.order < K.nstates
    assert res.value <= 1.02 * res.full_value
    tried = dict(res.tried)
    assert tried[res.reduced.order] == res.value
    below = res.reduced.order - 1
    assert below < 2 or tried[below] > 1.02 * res.full_value  # one state fewer is out of tolerance


def test_discrete_full_order_truncation_is_identity(design) -> None:  # type: ignore[no-untyped-def]
    # discrete controllers are reduced on their bilinear continuous equivalent and mapped back
    _, K, _ = design
    Kd = control.c2d(K, 0.5, "tustin")
    red = coprime_balanced_truncation(Kd, int(Kd.nstates))
    z = np.exp(1j * np.logspace(-3, np.log10(3.0), 25))
    a = np.asarray(Kd(z))
    np.testing.assert_allclose(np.asarray(red.controller(z)), a, rtol=1e-6, atol=1e-8 * np.abs(a).max())
    assert red.controller.dt == 0.5
    assert np.all(red.hankel_singular_values < 1.0)


def test_reduction_never_tries_orders_above_the_numerical_order(design) -> None:  # type: ignore[no-untyped-def]
    # the controller plus 6 states that are neither controllable nor observable (zero rows of B,
    # zero columns of C, so also in [N~ M~] after the LCF's output injection): their Hankel
    # singular values are 0 in exact arithmetic (rounding level here), so the numerical order
    # is at most the original one; orders above it are never tried, and the result is within
    # the 2 % tolerance
    P, K, _ = design
    n0 = int(K.nstates)
    A = np.block([[np.asarray(K.A), np.zeros((n0, 6))], [np.zeros((6, n0)), -np.diag(np.arange(1.0, 7.0))]])
    B = np.vstack([np.asarray(K.B), np.zeros((6, K.ninputs))])
    C = np.hstack([np.asarray(K.C), np.zeros((K.noutputs, 6))])
    Kx = control.ss(A, B, C, K.D)

    def j(Kr: control.StateSpace) -> float:
        return worst_case_performance(P, Kr, SKEWED, GRID).value

    res = reduce_controller(Kx, j, rel_tol=0.02, min_order=2)
    hsv = coprime_balanced_truncation(Kx, n0 + 6).hankel_singular_values
    n_num = int(np.sum(hsv > HSV_RTOL * hsv[0]))
    assert n_num <= n0
    assert max(o for o, _ in res.tried if o != n0 + 6) <= n_num
    assert res.value <= 1.02 * res.full_value


def test_reduction_that_only_the_numerical_order_passes_stops_there(design) -> None:  # type: ignore[no-untyped-def]
    # the same augmented controller with a J_WC stand-in that is in tolerance only from the
    # numerical order up: the bisection must climb to n_num and stop, never trying the orders
    # above it that truncate only rounding-level states (the old search tried them: its upper
    # end was the state count)
    _, K, _ = design
    n0 = int(K.nstates)
    A = np.block([[np.asarray(K.A), np.zeros((n0, 6))], [np.zeros((6, n0)), -np.diag(np.arange(1.0, 7.0))]])
    Kx = control.ss(A, np.vstack([np.asarray(K.B), np.zeros((6, K.ninputs))]),
                    np.hstack([np.asarray(K.C), np.zeros((K.noutputs, 6))]), K.D)
    hsv = coprime_balanced_truncation(Kx, n0 + 6).hankel_singular_values
    n_num = int(np.sum(hsv > HSV_RTOL * hsv[0]))

    def j(Kr: control.StateSpace) -> float:
        return 1.0 if int(Kr.nstates) >= n_num else math.inf

    res = reduce_controller(Kx, j, rel_tol=0.02, min_order=2)
    assert res.reduced.order == n_num
    assert [o for o, _ in res.tried if n_num < o < n0 + 6] == []
