"""Fixtures of the validation tests: the closed-form setups of :mod:`_vsetup`."""

from __future__ import annotations

import pytest
from _vsetup import TS, controller, plant

from inferctl.validate.youla import DualYoula, dual_youla


@pytest.fixture(scope="module")
def dy_c() -> DualYoula:
    """Continuous parametrization with weights ``beta1 = beta2 = 1.25``."""
    return dual_youla(plant(), controller(), beta1=1.25, W=[1.25, 1.0, 1.0])


@pytest.fixture(scope="module")
def dy_d() -> DualYoula:
    """Discrete (1 kHz) parametrization."""
    return dual_youla(plant(TS), controller(TS), beta1=1.25, W=[1.25, 1.0, 1.0])
