"""design_robust end to end on the small closed-form model set of tests/validate/_vsetup.py."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import control
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "validate"))
from _vsetup import controller, plant

from inferctl.design.weights import Weights
from inferctl.robust.design import TABLE_7_1_ROWS, RobustOptions, design_robust
from inferctl.robust.dk import DKOptions

WEIGHTS = Weights(w1=control.tf([1.0], [1.0]), alpha=2.0)


@pytest.fixture(scope="module")
def design():  # type: ignore[no-untyped-def]
    # two processes (K4_RP's D-K chain in a worker beside K9_RP's), whatever scripts/test sets
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("INFERCTL_WORKERS", "2")
        return design_robust(plant(), controller(), WEIGHTS, control.tf([0.2], [1.0]),
                             control.tf([0.3], [1.0]),
                             RobustOptions(n_freq=60, dk=DKOptions(max_iter=2), reduce=True))


def test_table_rows_and_worst_case_above_nominal(design) -> None:  # type: ignore[no-untyped-def]
    rows = {r[0]: r for r in design.table_7_1()}
    assert {"K_exp", "K4_RP", "K9_RP", "K9_RP_dc"} <= set(rows)
    assert set(rows) <= {*TABLE_7_1_ROWS, "K9_RP_dc", "K4_RP_red", "K9_RP_red"}
    for name, j4, j9, wc4, wc9 in rows.values():
        # worst case over the set >= performance of its nominal model (Delta = 0 is in the set);
        # J_WC is a grid peak, J the exact norm: 2 % allowance for the grid
        assert wc9 >= j9 * (1 - 0.02), name
        if j4 is not None:
            assert wc4 >= j4 * (1 - 0.02), name
    assert rows["K9_RP"][3] is None  # 1x2 controller: no four-block value


def test_robust_designs_beat_kexp_in_worst_case(design) -> None:  # type: ignore[no-untyped-def]
    wc = design.J_wc
    assert wc["K4_RP"]["P4"] < wc["K_exp"]["P4"]
    assert wc["K9_RP"]["P9"] < wc["K_exp"]["P9"]
    assert wc["K9_RP"]["P9"] <= wc["K4_RP"]["P9"] * (1 + 1e-2)  # inferential freedom helps (or ties)
    assert math.isfinite(design.dk9.best_peaks[-1]) and design.dk9.stop_reason


def test_reduced_controllers_within_2_percent(design) -> None:  # type: ignore[no-untyped-def]
    for name in ("K4_RP", "K9_RP"):
        red = design.reductions[name]
        assert red.value <= 1.02 * red.full_value
        assert red.reduced.order <= design.shaped[name].nstates
        assert name + "_red" in design.controllers


def test_one_process_gives_the_same_design_bit_for_bit(design, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # the fixture ran with a worker process beside (K4_RP's D-K and reduction there); in one
    # process the same code runs in sequence, so every number must be identical
    monkeypatch.setenv("INFERCTL_WORKERS", "1")
    seq = design_robust(plant(), controller(), WEIGHTS, control.tf([0.2], [1.0]),
                        control.tf([0.3], [1.0]),
                        RobustOptions(n_freq=60, dk=DKOptions(max_iter=2), reduce=True))
    assert seq.J_wc == design.J_wc
    assert seq.J_model == design.J_model
    assert {n: r.reduced.order for n, r in seq.reductions.items()} == \
        {n: r.reduced.order for n, r in design.reductions.items()}
