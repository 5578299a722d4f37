"""MIMO control-relevant identification (issue 20, item 3): factors, RMFD fit, realization, scan.

References and tolerances:

* exact data of a rational plant of McMillan degree ``m nu`` (``mimo_support.rational_plant``,
  generic ``B``: controllability indices all ``nu``) lie in the model set of the common-degree
  RMFD, so the fit reproduces them; the tolerance 1e-8 (relative, on the grid) is the round-off
  of SK/LM with regressions of condition ~1e4-1e6 (reported by the fit), far above eps;
* the model factors of the *realized* state space, evaluated by the SISO-proven
  :func:`~inferctl.identify.crfactors.model_factors` (an independent path through ``De``,
  ``Ne2``) equal the fit's ``P X^{-1}``: a check of the block-comrade realization;
* noisy data: Monte Carlo bounds derived in :func:`test_noisy_factors_median_error_in_std_units`;
* the twin: the data's own median ``|T_hat - T| / std`` is ``c(nu) = sqrt(nu (2^(1/nu) - 1))``
  (F(2, 2 nu) statistic of an estimated variance, ``tests/experiment/test_mimo_frf.py``); a
  model worth having is closer to the truth than the data in every pair: median below ``c``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from mimo_support import (
    TS,
    closed_loop_frf,
    rational_plant,
    static_dynamic_controller,
    twin_controller,
)

from inferctl.errors import DataError, ShapeError
from inferctl.experiment.mimo_frf import run_mimo_experiments
from inferctl.experiment.mimo_multisine import design_orthogonal_multisine
from inferctl.identify import fit_control_relevant
from inferctl.identify.basis import arnoldi_basis
from inferctl.identify.crfactors import CRFactors, model_factors
from inferctl.identify.lawson_update import LawsonOptions
from inferctl.identify.mimo_crfactors import mimo_control_relevant_factors
from inferctl.identify.mimo_fit import (
    MimoFitOptions,
    fit_mimo_control_relevant,
    pair_diagnostics,
    select_mimo_order,
)
from inferctl.identify.mimo_model import realize_rmfd
from inferctl.lti.frd import FrequencyResponse
from inferctl.plant.twin import DigitalTwin, TwinParams

W_GRID = 2 * np.pi * np.linspace(1.0, 499.0, 200)


def _setup(m: int, nu: int = 2):
    G = rational_plant(m, nu, seed=m)
    K = static_dynamic_controller(m)
    cl, Gf = closed_loop_frf(G, K, W_GRID)
    return mimo_control_relevant_factors(cl, K, 1), Gf, K


# ---------------------------------------------------------------------- (a) exact data
@pytest.mark.parametrize("m", [2, 3])
def test_exact_data_of_a_rational_plant_are_recovered(m):
    setup, Gf, _ = _setup(m)
    fit = fit_mimo_control_relevant(setup, order=2 * m,
                                    options=MimoFitOptions(lawson=LawsonOptions(n_lawson=3)))
    assert fit.order == 2 * m and fit.model.nstates == 2 * m
    assert fit.n_par == 3 * m * 3 + m * m * 2          # n_num m (nu + 1) + m^2 nu
    Gm = FrequencyResponse.from_system(fit.model, W_GRID).data
    assert np.max(np.abs(Gm - Gf)) <= 1e-8 * np.max(np.abs(Gf))
    F = setup.factors.data.data
    assert np.max(np.abs(fit.factors_model.data - F)) <= 1e-8 * np.max(np.abs(F))
    # the realization, through the independent eq. (4.8) evaluation of model_factors
    Fm = model_factors(fit.model, setup.De, setup.Ne2, setup.V2, n_y=2).data
    assert np.max(np.abs(Fm - F)) <= 1e-8 * np.max(np.abs(F))
    assert fit.stable_under_K_exp and fit.observability_margin > 1e-6   # minimal
    assert fit.stop_reason == "exact"


def test_block_comrade_realization_is_the_siso_one_for_one_input():
    rng = np.random.default_rng(3)
    pts = np.exp(1j * np.linspace(0.1, 3.0, 40))
    basis = arnoldi_basis(pts, np.ones(40), 4)
    theta = rng.standard_normal((5, 3, 1))
    theta[4, 2, 0] = 1.0
    A, B, C, D = realize_rmfd(basis, theta, 2)
    A1, B1, C1, D1 = basis.realize(theta[:, :2, 0].T, theta[:, 2, 0])
    for x, y in ((A, A1), (B, B1), (C, C1), (D, D1)):
        assert np.allclose(x, y, rtol=0, atol=1e-13)


def test_one_input_fit_agrees_with_the_siso_fit():
    # m = 1: the MIMO code path and the SISO fit_control_relevant on the same exact data
    setup, Gf, K = _setup(1, nu=4)
    mimo = fit_mimo_control_relevant(setup, order=4,
                                     options=MimoFitOptions(lawson=LawsonOptions(n_lawson=3)))
    siso = fit_control_relevant(setup.factors, setup.De, setup.Ne2, 1.0, order=4, K_exp=K)
    G1 = FrequencyResponse.from_system(mimo.model, W_GRID).data
    G2 = FrequencyResponse.from_system(siso.model, W_GRID).data
    scale = np.max(np.abs(Gf))
    assert np.max(np.abs(G1 - Gf)) <= 1e-8 * scale and np.max(np.abs(G2 - Gf)) <= 1e-8 * scale


def test_bad_input_names_the_problem():
    setup, _, K = _setup(2)
    with pytest.raises(DataError, match="multiple of the number of inputs m = 2"):
        fit_mimo_control_relevant(setup, order=5)
    with pytest.raises(ShapeError, match="K must be 2x2"):
        mimo_control_relevant_factors(setup.factors.data, K[:1, :], 1)
    with pytest.raises(DataError, match="needs the covariance"):
        fit_mimo_control_relevant(setup, order=4, options=MimoFitOptions(weighting="covariance"))


def test_order_scan_picks_the_true_order_on_exact_data():
    setup, _, _ = _setup(2)
    scan = select_mimo_order(setup, [2, 4, 6],
                             options=MimoFitOptions(lawson=LawsonOptions(n_lawson=3)))
    # order 2 cannot fit a degree-4 plant; 4 and 6 are exact (round-off floor): 4 is chosen
    assert scan.chosen_order == 4
    assert scan.hinf_fit_error[0] > 1e3 * scan.hinf_fit_error[1]


# ---------------------------------------------------------------------- (b) noisy data
def test_noisy_factors_median_error_in_std_units():
    """Known independent circular Gaussian noise of std ``s`` on every factor entry.

    With ``weighting="covariance"`` and one Lawson iteration the fit is the weighted least
    squares (maximum likelihood for this noise).  To first order the whitened residual is
    ``(I - Pi) e`` with ``Pi`` an orthogonal projection of rank ``n_par`` in the ``2 N R m``
    real equations: entry variances ``1 - h_i`` with mean leverage ``n_par / (2 N R m)``.  The
    median of ``|e| / s`` (Rayleigh) is ``sqrt(ln 2)``; shrinking by the leverages lowers it by at
    most ``sqrt(1 - n_par / (N R m))`` (twice the mean leverage, for unequal ones).  MC std of a
    sample median of ``N R m`` independent values: ``1 / (2 f sqrt(N R m))`` with the Rayleigh
    density ``f = 0.833`` at the median, i.e. ``0.6 / sqrt(N R m)``; 4 of them.  The model's error
    to the truth ``d`` has ``E sum |d|^2 / s^2 = n_par / 2`` (complex: half per real parameter);
    on the empirical distribution Markov's inequality gives median ``<= sqrt(2 mean)``; with a
    factor 2 for the chi-square fluctuation of ``n_par = 26`` terms the bound is
    ``sqrt(2 n_par / (N R m))``.
    """
    setup, _, _ = _setup(2)
    F = setup.factors.data
    N, R, m = F.data.shape
    s = 0.02 * np.max(np.abs(F.data), axis=0)[None] * np.ones((N, 1, 1))
    rng = np.random.default_rng(11)
    noise = s * (rng.standard_normal(F.data.shape) + 1j * rng.standard_normal(F.data.shape)) / math.sqrt(2)
    cov = np.zeros((N, R * m, R * m))
    idx = np.arange(R * m)
    cov[:, idx, idx] = s.reshape(N, -1) ** 2
    noisy = FrequencyResponse(F.omega_rad_s, F.data + noise, F.outputs, F.inputs, F.timebase, cov)
    setup_n = dataclasses.replace(setup, factors=CRFactors(noisy, setup.factors.W, 3, 2))
    fit = fit_mimo_control_relevant(setup_n, order=4, options=MimoFitOptions(
        lawson=LawsonOptions(n_lawson=1), weighting="covariance"))
    nrm = N * R * m
    tol = 4 * 0.6 / math.sqrt(nrm)
    c = math.sqrt(math.log(2))
    med = float(np.median(np.abs(noisy.data - fit.factors_model.data) / s))
    assert c * math.sqrt(1 - fit.n_par / nrm) - tol < med < c + tol
    d = float(np.median(np.abs(fit.factors_model.data - F.data) / s))
    assert d < math.sqrt(2 * fit.n_par / nrm)
    diag = fit.factor_pairs
    assert diag is not None and diag.median.shape == (R, m)
    assert abs(diag.overall_median() - med) < 3 * 0.6 / math.sqrt(N)   # per-pair: N values each


# ---------------------------------------------------------------------- (c) the twin
def _c_median(nu: float) -> float:
    return math.sqrt(nu * (2 ** (1 / nu) - 1))


@pytest.fixture(scope="module")
def twin_lin() -> DigitalTwin:
    return DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))


@pytest.mark.parametrize(("preset", "matrix", "order"),
                         [("a1_a3", "hadamard", 18), ("over_actuated", "dft", 21)])
def test_twin_closed_loop_of_the_identified_model_per_pair(twin_lin, preset, matrix, order):
    ct = twin_lin.with_channels(preset)
    K = twin_controller(twin_lin, preset)
    d = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4.0, f_max_hz=496.0,
                                    rms=0.9, seed=1, matrix=matrix)
    M, n_tr = 4, 2
    res = run_mimo_experiments(ct, K, d, n_periods=M + n_tr, n_transient=n_tr, seed=5,
                               noise_bins=0)
    setup = mimo_control_relevant_factors(res.closed_loop, K, 1)
    fit = fit_mimo_control_relevant(setup, order=order, options=MimoFitOptions(
        lawson=LawsonOptions(n_lawson=8, max_gn=10), weighting="covariance"),
        input_names=ct.input_names)
    assert fit.stable_under_K_exp and fit.observability_margin > 0
    w = d.omega_rad_s
    G = ct.frf(w).data
    m, p = ct.channels.n_inputs, ct.channels.n_outputs
    Kf = np.moveaxis(np.asarray(K(np.exp(1j * w * TS))), 2, 0)
    T = np.concatenate([G, np.broadcast_to(np.eye(m), (w.size, m, m))], axis=1) @ np.linalg.inv(
        np.eye(m) + Kf @ G[:, -p:, :])
    Gm = FrequencyResponse.from_system(fit.model, w).data
    Tm = np.concatenate([Gm, np.broadcast_to(np.eye(m), (w.size, m, m))], axis=1) @ np.linalg.inv(
        np.eye(m) + Kf @ Gm[:, -p:, :])
    # |T_hat - other| = |Tm - T|: the model's error to the truth in units of the data's std
    model_vs_truth = pair_diagnostics(res.closed_loop, res.closed_loop.data - Tm + T)
    med = model_vs_truth.median
    c = _c_median(m * (M - 1))
    if preset == "over_actuated":     # u_a2 = r_a2: no noise, its row is exact in model and data
        assert np.all(np.isnan(med[4])) and np.allclose(Tm[:, 4, :], [0, 1, 0], atol=1e-9)
        med = np.delete(med, 4, axis=0)
    assert np.all(med < c), (med, c)
    assert np.median(med) < 0.75 * c
