"""Worst-case performance J_WC (Sec. 7.2) and controller reduction (issue 9 item 7)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import sp_distillation as sp

from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.dk import DKOptions, closed_loop_response, dk_iteration
from inferctl.robust.reduce import coprime_balanced_truncation, reduce_controller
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
