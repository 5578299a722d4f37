"""Robust generalized plants (eq. 6.25-6.27 in 3.12 / 3.4) against the nominal plants of design."""

from __future__ import annotations

import sys
from pathlib import Path

import control
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validate"))
from _vsetup import controller, plant

from inferctl.design.problems import four_block_plant, nine_block_plant
from inferctl.design.weights import Weights
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.lft import lft_upper
from inferctl.robust.plants import robust_four_block_plant, robust_nine_block_plant
from inferctl.validate.interconnect import plant_from_delta_ss, uncertain_plant_weighted
from inferctl.validate.youla import dual_youla_identified

W = np.logspace(-1, 3, 40)
WEIGHTS = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)  # W1 = 1: shaped = physical * diag(a, 1)


def _fr(sys: control.StateSpace) -> np.ndarray:
    return np.asarray(FrequencyResponse.from_system(sys, W).data)


@pytest.fixture(scope="module")
def dy():  # type: ignore[no-untyped-def]
    return dual_youla_identified(plant(), controller(), WEIGHTS)


def test_nine_block_without_uncertainty_is_nominal(dy) -> None:  # type: ignore[no-untyped-def]
    Q = uncertain_plant_weighted(dy, control.tf([0.3], [1.0]), control.tf([0.2], [1.0]))
    P, st = robust_nine_block_plant(Q, WEIGHTS)
    assert (st.n_z, st.n_w) == (P.n_z, P.n_w) == (5, 5)
    nominal = nine_block_plant(plant(), WEIGHTS)
    np.testing.assert_allclose(_fr(P.sys)[:, 2:, 2:], _fr(nominal.sys), rtol=1e-9, atol=1e-12)


def test_four_block_without_uncertainty_is_nominal(dy) -> None:  # type: ignore[no-untyped-def]
    Q = uncertain_plant_weighted(dy, control.tf([0.3], [1.0]), control.tf([0.2], [1.0]))
    P, st = robust_four_block_plant(Q, WEIGHTS)
    assert (st.n_z, st.n_w) == (P.n_z, P.n_w) == (3, 3)
    nominal = four_block_plant(plant(), WEIGHTS)
    np.testing.assert_allclose(_fr(P.sys)[:, 1:, 1:], _fr(nominal.sys), rtol=1e-9, atol=1e-12)


def test_nine_block_with_uncertainty_is_nominal_of_perturbed_model(dy) -> None:  # type: ignore[no-untyped-def]
    # closing Delta_bar = diag(dz, du) (static) gives the nominal plant of the perturbed model
    # G = F_u(Q, W Delta_bar) of the set (eq. 6.25), shaped -> physical: z / alpha
    wz, wu, dz, du = 0.3, 0.2, 0.7, -0.5
    Q = uncertain_plant_weighted(dy, control.tf([wz], [1.0]), control.tf([wu], [1.0]))
    P, _ = robust_nine_block_plant(Q, WEIGHTS)
    closed = lft_upper(P.sys, control.ss([], [], [], np.diag([dz, du])), n_u=4, n_y=5)
    Gs = plant_from_delta_ss(dy, control.ss([], [], [], [[wz * dz]]),
                             control.ss([], [], [], [[wu * du]]))
    Gphys = control.ss(Gs.A, Gs.B, np.diag([1 / WEIGHTS.alpha, 1.0]) @ np.asarray(Gs.C),
                       np.diag([1 / WEIGHTS.alpha, 1.0]) @ np.asarray(Gs.D))
    np.testing.assert_allclose(_fr(closed), _fr(nine_block_plant(Gphys, WEIGHTS).sys), rtol=1e-8,
                               atol=1e-11)
