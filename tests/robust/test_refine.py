"""``robust_set_plants`` and ``refine_worst_case`` on the small model set of tests/validate/_vsetup.py.

References: :func:`~inferctl.robust.design_robust` builds the same plants (same calls: the
frequency responses must agree exactly); ``J_WC`` is the peak of the skewed-mu upper bound over
frequency (Def. 7.1), so the refined value is at least the analysis-grid peak and within 1 % of
the peak on a grid 50 times denser (an independent, brute-force evaluation).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import control
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validate"))
from _vsetup import controller, plant

from inferctl.design.problems import as_controller_12
from inferctl.design.weights import Weights
from inferctl.robust import (
    DKOptions,
    RobustOptions,
    design_robust,
    refine_worst_case,
    robust_set_plants,
    worst_case_performance,
)

WEIGHTS = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)
W_U, W_Z = control.tf([0.2], [1.0]), control.tf([0.3], [1.0])


@pytest.fixture(scope="module")
def design_and_plants():  # type: ignore[no-untyped-def]
    rd = design_robust(plant(), controller(), WEIGHTS, W_U, W_Z,
                       RobustOptions(n_freq=30, dk=DKOptions(max_iter=1), reduce=False))
    return rd, robust_set_plants(plant(), controller(), WEIGHTS, W_U, W_Z)


def test_set_plants_are_the_designs(design_and_plants) -> None:  # type: ignore[no-untyped-def]
    rd, plants = design_and_plants
    s = 1j * np.geomspace(0.1, 100.0, 7)
    for key in ("P4", "P9"):
        P, st = plants[key]
        np.testing.assert_array_equal(np.asarray(P.sys(s)), np.asarray(rd.plants[key].sys(s)))
        assert st.blocks


def test_refined_worst_case_brackets_the_peak(design_and_plants) -> None:  # type: ignore[no-untyped-def]
    rd, plants = design_and_plants
    ref = refine_worst_case(rd, plants)
    for name in ("K_exp", "K9_RP"):
        w = rd.worst_case[name]["P9"]
        if w is None or not math.isfinite(w.value):
            continue
        got = ref.J_wc[name]["P9"]
        assert got >= w.value
        P, st = plants["P9"]
        Ks = rd.shaped[name]
        om = np.geomspace(w.omega_rad_s[0], w.omega_rad_s[-1], 50 * w.omega_rad_s.size)
        dense = worst_case_performance(P, as_controller_12(Ks, Ks.dt), st, om).value
        # the peak is found (on this set the grid alone misses it by 1.4 % for K_exp)
        assert got == pytest.approx(dense, rel=1e-2), name
