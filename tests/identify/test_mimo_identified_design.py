"""MIMO nominal designs on an identified model, graded on the twin (issue 20 item 4).

The chain of the method for ``a1, a3 / s1, s3``: orthogonal multisine experiments under
``K_exp`` (short record as ``test_mimo_fit.py``), the control-relevant RMFD fit, weights from the
measured plant FRF, ``K4_NP``/``K9_NP`` on the identified model.  References: internal
stability of the twin's exact linear closed loop (eigenvalues), and the criterion of the
designs on the twin computed two independent ways (exact linear model in state space and the
twin's exact modal FRF per frequency, at a grid containing the state-space peak: 1e-6, see
``tests/design/test_mimo_design.py``).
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


def test_designs_on_the_identified_2x2_model_stabilize_the_twin():
    twin = DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))
    ct = twin.with_channels("a1_a3")
    K = twin_controller(twin, "a1_a3")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4.0, f_max_hz=496.0,
                                    rms=0.9, seed=1, matrix="hadamard")
    res = run_mimo_experiments(ct, K, d, n_periods=6, n_transient=2, seed=5, noise_bins=0)
    fit = fit_mimo_control_relevant(
        mimo_control_relevant_factors(res.closed_loop, K, 1), order=18,
        options=MimoFitOptions(lawson=LawsonOptions(n_lawson=4, max_gn=10),
                               weighting="covariance"), input_names=ct.input_names)
    W = mimo_weights_for_plant(res.plant, n_y=2, model=fit.model)
    des = design_nominal_mimo(fit.model, W, n_z=1, gamma_rel_tol=1e-2)
    for Kf in (des.K4, des.K9):
        poles = np.linalg.eigvals(np.asarray(ct.linear_closed_loop(Kf).A))
        assert np.max(np.abs(poles)) < 1 - 1e-6
    ss = mimo_J9(ct.linear_model(), W, des.K9_s, n_z=1)
    f = np.unique(np.concatenate([np.geomspace(1.0, 499.0, 300), [ss.peak_hz]]))
    fr = mimo_J9(ct.frf(2 * np.pi * f), W, des.K9_s, n_z=1)
    assert np.isfinite(ss.value) and abs(fr.value / ss.value - 1) < 1e-6
    # the design model's criterion is the synthesis level; the twin's is larger (model error)
    assert des.criteria.J9_K9 <= des.synthesis9.gamma * (1 + 1e-6) < ss.value
