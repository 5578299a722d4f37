"""Lawson's convergence test (not a fixed cap) and an order scan that cannot get worse (issue 12)."""

from __future__ import annotations

import numpy as np
from identify_support import make_case

from inferctl.identify import FitOptions, LawsonOptions, control_relevant_factors, select_order
from inferctl.identify.fit import fit_control_relevant
from inferctl.lti.frd import FrequencyResponse

COARSE = make_case(np.arange(1.0, 500.0, 3.0))


def _noisy(case, rel: float = 0.01, seed: int = 3):
    rng = np.random.default_rng(seed)
    d = case.cl.data
    noise = rel * np.abs(d) * (rng.standard_normal(d.shape) + 1j * rng.standard_normal(d.shape))
    cl = FrequencyResponse(case.cl.omega_rad_s, d + noise, case.cl.outputs, case.cl.inputs,
                           case.cl.timebase)
    return control_relevant_factors(cl, case.De, W=[1.25, 1, 1])


def test_exact_data_stop_as_exact(beam_case):
    """Reference: noise-free order-11 data are reproduced by an order-11 model (closed form)."""
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    fit = fit_control_relevant(fac, beam_case.De, beam_case.Ne2, 1.0, order=11,
                               options=FitOptions(lawson=LawsonOptions(n_lawson=50)),
                               K_exp=beam_case.K)
    assert fit.stop_reason == "exact" and fit.n_iter < 50 and fit.converged


def test_noisy_fit_stops_on_convergence_not_on_the_cap():
    """Reference: the same fit run to a 60-iteration cap without the early stop: the converged
    fit's max error is within 2 % of it, in fewer iterations."""
    c = COARSE
    fac = _noisy(c)
    args = (fac, c.De, c.Ne2, 1.0)
    short = fit_control_relevant(*args, order=8, K_exp=c.K,
                                 options=FitOptions(lawson=LawsonOptions(n_lawson=40)))
    long = fit_control_relevant(*args, order=8, K_exp=c.K, options=FitOptions(
        lawson=LawsonOptions(n_lawson=40, hinf_rtol=0.0, patience=1000)))
    assert short.stop_reason != "cap" and short.n_iter < 40
    assert short.hinf_fit_error <= 1.02 * long.hinf_fit_error


def test_order_scan_is_monotone():
    """Reference: a model of order n is one of order n + 1 with a cancelling pole-zero pair, so
    the best fit error cannot grow with the order; the scan (with restarts) must show that
    within its 5 % tolerance for every order it could fit, and list the others (on this coarse
    grid the fits of orders 10-12 are not stabilized by K_exp: the warning ``orders_dropped``)."""
    c = COARSE
    fac = _noisy(c)
    sel = select_order(fac, c.De, c.Ne2, 1.0, orders=range(8, 13),
                       options=FitOptions(lawson=LawsonOptions(n_lawson=15)), K_exp=c.K)
    e = sel.hinf_fit_error
    assert np.isfinite(e[0])
    for i in range(1, e.size):
        assert (e[i] <= 1.05 * np.min(e[:i]) or int(sel.orders[i]) in sel.non_monotone
                or sel.stable_under_K_exp[i] is None)  # None: the fit itself failed
    assert set(sel.non_monotone) <= set(sel.restarted)
    assert [int(o) for o, s in zip(sel.orders, sel.stable_under_K_exp, strict=True)
            if s is not True] == [int(o) for o, x in zip(sel.orders, e, strict=True) if np.isinf(x)]
