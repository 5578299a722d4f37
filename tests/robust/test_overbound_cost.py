"""J_WC with the parametric overbound against the frequency-wise bound (issue 16, item 2).

References: with ``gamma = |W|`` on the grid both evaluations are the same matrices (ratio 1 to
rounding); the parametric one equals ``robust.worst_case_performance`` on the plant built with
the weights absorbed (``uncertain_plant_weighted``, an independent path: the weights enter as
state-space blocks there, as row scalings here); ``mu`` is monotone in the radius of a fixed
block, so smaller ``gamma`` gives ``ratio >= 1``.  The model set is the closed-form one of
``_vsetup.py`` (continuous), the graded controller ``K_exp``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import control
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validate"))
from _vsetup import controller, plant

from inferctl.design.problems import as_controller_12, shaped_controller
from inferctl.design.weights import Weights
from inferctl.errors import DataError
from inferctl.robust.overbound_cost import overbound_cost
from inferctl.robust.plants import robust_nine_block_plant
from inferctl.robust.worst_case import worst_case_performance
from inferctl.validate.interconnect import uncertain_plant_weighted
from inferctl.validate.youla import dual_youla_identified

WEIGHTS = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)
W_U, W_Z = control.tf([0.2], [1.0]), control.tf([0.3], [1.0])
OM = 2 * np.pi * np.geomspace(0.05, 200.0, 40)


@pytest.fixture(scope="module")
def setup():  # type: ignore[no-untyped-def]
    ks = shaped_controller(controller(), WEIGHTS)
    return plant(), ks


def test_gamma_equal_to_w_gives_ratio_one_and_matches_robust(setup) -> None:  # type: ignore[no-untyped-def]
    model, ks = setup
    c = overbound_cost(model, ks, WEIGHTS, ks, OM, W_U, W_Z, np.full(OM.size, 0.2),
                       np.full(OM.size, 0.3))
    assert c.parametric.robustly_stable and c.frequency_wise.robustly_stable
    assert c.ratio == pytest.approx(1.0, rel=1e-12)  # identical matrices
    dy = dual_youla_identified(model, ks, WEIGHTS)
    P9, st9 = robust_nine_block_plant(uncertain_plant_weighted(dy, W_Z, W_U), WEIGHTS)
    ref = worst_case_performance(P9, as_controller_12(ks, ks.dt), st9, OM)
    # same closed loop by two realizations: agreement to the skewed-mu bound's own tolerance
    assert c.parametric.value == pytest.approx(ref.value, rel=1e-6)


def test_tighter_gamma_costs_less(setup) -> None:  # type: ignore[no-untyped-def]
    model, ks = setup
    c = overbound_cost(model, ks, WEIGHTS, ks, OM, W_U, W_Z, np.full(OM.size, 0.1),
                       np.full(OM.size, 0.15))
    assert c.ratio >= 1.0
    js = c.to_json()
    assert js["ratio"] == pytest.approx(c.ratio) and js["n_freq"] == OM.size
    with pytest.raises(DataError, match="non-negative"):
        overbound_cost(model, ks, WEIGHTS, ks, OM, W_U, W_Z, -np.ones(OM.size), np.ones(OM.size))
