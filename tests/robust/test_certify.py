"""Certified J_WC interval over all frequencies, against closed forms (no grid dependence)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from helpers import tf_matrix_ss
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.robust.blocks import BlockStructure, full_block
from inferctl.robust.certify import certify_worst_case
from inferctl.robust.design import with_frequency
from inferctl.robust.worst_case import worst_case_performance

ST = BlockStructure((full_block(1, fixed=True), full_block(1)))


def _plant(m_delta: control.TransferFunction, m_perf: control.TransferFunction) -> GeneralizedPlant:
    """``[w_Delta, w_P, u] -> [z_Delta, z_P, y]`` with ``F_l(P, 0) = diag(m_delta, m_perf)``."""
    z = control.tf([0.0], [1.0])
    one = control.tf([1.0], [1.0])
    rows = [[m_delta, z, z], [z, m_perf, z], [z, z, one * 0.0]]
    return GeneralizedPlant(tf_matrix_ss(rows), n_u=1, n_y=1)


K0 = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)))


def test_resonance_between_grid_points_is_bracketed() -> None:
    # diagonal M: mu_s = |m_P| (Def. 7.1 with |m_Delta| < 1), so J_WC = ||m_P||_inf in closed
    # form: 1/(2 zeta sqrt(1 - zeta^2)) for 1/(s^2 + 2 zeta s + 1)
    zeta = 0.01
    P = _plant(control.tf([0.5], [1.0, 1.0]), control.tf([1.0], [1.0, 2 * zeta, 1.0]))
    true = 1.0 / (2 * zeta * math.sqrt(1 - zeta**2))
    grid = np.geomspace(0.1, 10.0, 20)  # steps of 27 % (0.886, 1.129 rad/s around the 2 %-wide peak)
    on_grid = worst_case_performance(P, K0, ST, grid).value
    assert on_grid < 0.5 * true  # the grid alone is far below the true peak
    iv = certify_worst_case(P, K0, ST, grid)
    # the certificate is an H-infinity norm (relative accuracy 1e-10) of a D-scaled loop at a
    # level ``grid peak * (1 + 1e-3 * 2^j)``: within 0.2 % once the peak is probed
    assert iv.lower <= true * (1 + 1e-9)
    assert iv.upper >= true * (1 - 1e-9)
    assert iv.gap < 5e-3
    assert iv.n_probes >= 1


def test_nominal_peak_at_dc_below_the_grid() -> None:
    # issue 18: the nominal criterion peaks at DC (2/(s+1): 2 at 0 rad/s) below the grid's
    # first point; the worst case must not be reported below the nominal value
    P = _plant(control.tf([0.2], [1.0, 1.0]), control.tf([2.0], [1.0, 1.0]))
    grid = np.geomspace(10.0, 1e3, 30)
    assert worst_case_performance(P, K0, ST, grid).value < 0.25  # 2 / sqrt(101)
    iv = certify_worst_case(P, K0, ST, with_frequency(grid, 0.0))
    assert iv.upper >= 2.0 * (1 - 1e-9)
    assert iv.lower <= 2.0 * (1 + 1e-9)
    # the grid with the nominal peak (DC itself, from the closed loop's state space) gives the
    # nominal value there: |m_P(0)| = 2 (the mu bound is exact for diagonal M; centers' rtol 1e-6)
    wc = worst_case_performance(P, K0, ST, with_frequency(grid, 0.0)).value
    assert wc == pytest.approx(2.0, rel=1e-5)


def test_not_robustly_stable_is_not_certified() -> None:
    # |m_Delta(0)| = 1.5 > 1: the set is not robustly stable, no finite upper bound
    P = _plant(control.tf([1.5], [1.0, 1.0]), control.tf([1.0], [1.0, 1.0]))
    iv = certify_worst_case(P, K0, ST, np.geomspace(0.01, 100.0, 30))
    assert math.isinf(iv.upper) and iv.reason
