"""Order selection by the grid H-infinity fit error (Sec. 4.5.3)."""

from __future__ import annotations

import numpy as np

from inferctl.identify import FitOptions, LawsonOptions, control_relevant_factors, select_order


def test_selects_true_order_on_noise_free_data(beam_case):
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    sel = select_order(
        fac, beam_case.De, beam_case.Ne2, 1.0, orders=[5, 8, 11, 12],
        options=FitOptions(lawson=LawsonOptions(n_lawson=8)), K_exp=beam_case.K,
    )
    assert sel.chosen_order == 11  # noise-free order-11 data: exact from order 11 on
    assert sel.hinf_fit_error[2] < 1e-8 * sel.hinf_fit_error[0]
    assert np.all(np.diff(sel.hinf_fit_error[:3]) < 0)
    assert "within a factor" in sel.reason
