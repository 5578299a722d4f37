"""Robust MIMO design ``K9_RP`` on the twin, ``a1, a3 / s1, s3`` (issue 20 item 5, step 5, test b).

The chain of ``test_mimo_validation_twin.py`` (short records, order 18, one validation set,
full-block consistent gammas at p = 0.99 with the Hotelling quantile, scalar overbounds), then
skewed-mu D-K (eq. 7.6) with full-block scalar D-scales on the validated set.  References, all
properties without a tolerance: (1) ``J_WC(K9_RP) <= J_WC(K9_NP)`` on the same set and grid
(the D-K minimizes the worst case; ``K9_NP`` minimizes the nominal ``J``); (2) the guarantee
``J(truth, K9_RP) <= J_WC(K9_RP)`` on the twin's exact FRF, on the analysis grid, where the truth
lies in the set (asserted on every line: ``||Delta_true|| <= |W|`` there, else the guarantee
does not apply); (3) ``lower <= upper`` of the skewed mu; the peak sequence of the D-K never
increases.  One D-K iteration (skewed K-step, analysis, D-step) on every 4th line (plus the points
outside the lines) to keep it short; docs/mimo.md gives the numbers of a 3-iteration run.
"""

from __future__ import annotations

import numpy as np
from mimo_support import twin_controller

from inferctl.design.mimo_nominal import design_nominal_mimo, mimo_J9
from inferctl.design.mimo_weights import mimo_weights_for_plant
from inferctl.experiment.mimo_frf import run_mimo_experiments
from inferctl.experiment.mimo_multisine import design_orthogonal_multisine
from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import mimo_control_relevant_factors
from inferctl.identify.mimo_fit import MimoFitOptions, fit_mimo_control_relevant
from inferctl.plant.twin import DigitalTwin, TwinParams
from inferctl.robust.dk import DKOptions
from inferctl.robust.mimo_design import MimoRobustOptions, design_robust_mimo
from inferctl.robust.mimo_gamma import mimo_consistent_gamma
from inferctl.validate.mimo_consistent import mimo_block_problem, mimo_ellipsoid, mimo_validation_data
from inferctl.validate.mimo_youla import mimo_delta_from_plant, mimo_youla_grid
from inferctl.validate.overbound import fit_overbound


def test_k9_rp_beats_k9_np_in_the_worst_case_and_the_guarantee_holds_on_the_truth():
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("a1_a3")
    K = twin_controller(twin, "a1_a3")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4.0, f_max_hz=496.0,
                                    rms=0.9, seed=1, matrix="hadamard")
    res = run_mimo_experiments(ct, K, d, n_periods=6, n_transient=2, seed=5, noise_bins=0)
    val = run_mimo_experiments(ct, K, d.realization(2), n_periods=10, n_transient=2, seed=50)
    fit = fit_mimo_control_relevant(
        mimo_control_relevant_factors(res.closed_loop, K, 1), order=18,
        options=MimoFitOptions(lawson=LawsonOptions(n_lawson=4, max_gn=10),
                               weighting="covariance"), input_names=ct.input_names)
    w = val.closed_loop.omega_rad_s
    grid = mimo_youla_grid(fit.model, K, 1, w)
    truth = mimo_delta_from_plant(grid, ct.frf(w))
    data = mimo_validation_data(val, "new_phases")
    obs = {}
    for blk in ("z", "u"):
        el = mimo_ellipsoid(mimo_block_problem(grid, data, blk), probability=0.99,
                            quantile="hotelling")
        obs[blk] = fit_overbound(w, mimo_consistent_gamma(el).upper, 1e-3)
    inside = np.ones(w.size, bool)
    for blk, true_norm in zip(("z", "u"), truth.norms(), strict=True):
        inside &= true_norm <= obs[blk].magnitude(w)
    W = mimo_weights_for_plant(res.plant, n_y=2, model=fit.model)
    des = design_nominal_mimo(fit.model, W, n_z=1, gamma_rel_tol=1e-2)
    rd = design_robust_mimo(fit.model, K, 1, W, obs["z"], obs["u"], w, nominal=des,
                            options=MimoRobustOptions(
                                dk=DKOptions(max_iter=1, max_order=3, gamma_rel_tol=1e-2),
                                problems=("nine",), dk_stride=4))
    info = rd.dk["K9_RP"]
    assert all(b <= a for a, b in zip(info.best_peaks, info.best_peaks[1:], strict=False))
    wc_rp, wc_np = rd.worst_case["K9_RP"], rd.worst_case["K9_NP"]
    assert wc_rp.robustly_stable and np.isfinite(wc_rp.value), wc_rp.reason
    assert wc_rp.lower <= wc_rp.value * (1 + 1e-9)
    assert wc_rp.value <= wc_np.value
    j_truth = mimo_J9(ct.frf(w), W, rd.shaped["K9_RP"], n_z=1)
    assert np.all(inside), "the truth is outside the overbounds on some line"
    assert j_truth.value <= wc_rp.value  # the guarantee on the grid
