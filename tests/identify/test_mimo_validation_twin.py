"""MIMO validation and robust analysis on the twin, ``a1, a3 / s1, s3`` (issue 20 item 5, test c).

The chain of ``test_mimo_identified_design.py`` (short records, order 18) plus one validation data
set (new phases, new noise, 8 kept periods), the full-block consistent gammas (Hotelling quantile,
p = 0.99: the covariance is estimated), scalar overbounds, and ``J_WC`` of ``K9_NP``/``K4_NP``
designed on the identified model.  References: the twin's exact FRF gives the true ``Delta``
(eq. 6.15) and the true criterion; the guarantee ``J(truth) <= J_WC`` must hold on the analysis
grid wherever the truth is in the set (it is a property, no tolerance), and the set must contain
the truth on >= 97 % of the lines (issue 20).  The nominal closed loop of the robust
interconnection with zero overbounds equals ``mimo_J9``/``mimo_J4`` on the model's FRF (two
independent assemblies of eq. 3.12-3.14: 1e-9 relative, rounding of 9x8 products).
"""

from __future__ import annotations

import numpy as np
from mimo_support import identified_a1_a3

from inferctl.design.mimo_nominal import mimo_J4, mimo_J9
from inferctl.experiment.mimo_frf import run_mimo_experiments
from inferctl.lti.frd import FrequencyResponse
from inferctl.robust.mimo_analysis import mimo_robust_response, mimo_worst_case
from inferctl.robust.mimo_gamma import mimo_consistent_gamma
from inferctl.validate.mimo_consistent import mimo_block_problem, mimo_ellipsoid, mimo_validation_data
from inferctl.validate.mimo_youla import mimo_delta_from_plant, mimo_youla_grid
from inferctl.validate.overbound import fit_overbound


def test_validated_set_contains_the_truth_and_guarantees_j_wc():
    run = identified_a1_a3()
    ct, K, fit = run.ct, run.K, run.fit
    val = run_mimo_experiments(ct, K, run.design.realization(2), n_periods=10, n_transient=2,
                               seed=50)
    w = val.closed_loop.omega_rad_s
    grid = mimo_youla_grid(fit.model, K, 1, w)
    truth = mimo_delta_from_plant(grid, ct.frf(w))
    data = mimo_validation_data(val, "new_phases")
    weights_of = {}
    for blk, true_norm in zip(("z", "u"), truth.norms(), strict=True):
        el = mimo_ellipsoid(mimo_block_problem(grid, data, blk), probability=0.99,
                            quantile="hotelling")
        g = mimo_consistent_gamma(el)
        assert np.all(g.lower <= g.upper * (1 + 1e-9))
        assert np.mean(true_norm <= g.upper) >= 0.97
        ob = fit_overbound(w, g.upper, 1e-3)
        mag = ob.magnitude(w)
        assert np.all(mag >= g.upper * (1 - 1e-9))
        assert np.mean(true_norm <= mag) >= 0.97
        weights_of[blk] = mag
    W, des = run.W, run.des
    Gm = FrequencyResponse.from_system(fit.model, w)
    frt = ct.frf(w)
    cases = (("nine", des.K9_s, mimo_J9(Gm, W, des.K9_s, n_z=1), mimo_J9(frt, W, des.K9_s, n_z=1),
              slice(4, None), slice(3, None)),
             ("four", des.K4_s, mimo_J4(Gm, W, des.K4_s), mimo_J4(frt, W, des.K4_s),
              slice(2, None), slice(2, None)))
    for problem, Ks, j_model, j_truth, rows, cols in cases:
        nom = mimo_robust_response(grid, W, Ks, 0.0, 0.0, problem=problem)
        sv = np.linalg.svd(nom.M[:, rows, cols], compute_uv=False)[:, 0]
        np.testing.assert_allclose(sv, j_model.sigma_max, rtol=1e-9)
        wc = mimo_worst_case(grid, W, Ks, weights_of["z"], weights_of["u"], model=fit.model,
                             problem=problem)
        assert wc.robustly_stable and np.isfinite(wc.value), wc.reason
        assert wc.lower <= wc.value * (1 + 1e-9)
        assert j_model.value <= wc.value
        assert j_truth.value <= wc.value  # the guarantee on the grid
