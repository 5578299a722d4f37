"""MIMO closed-loop experiments on the twin (issue 20, item 2): design, FRF, covariance, BLA.

The statistical constant.  With ``e`` the estimate's error at one (line, entry) and ``s`` its
estimated std: ``e / sigma`` is circular complex Gaussian of unit variance, so ``|e|^2 / sigma^2``
is Exp(1) (chi-square with 2 degrees of freedom over 2), and ``s^2 / sigma^2`` is
``chi2(2 nu) / (2 nu)`` with ``nu`` the complex samples behind ``s^2``.  Hence ``|e|^2 / s^2`` is
F(2, 2 nu), whose CDF is ``1 - (1 + x / nu)^-nu``: the median of ``|e| / s`` is
``c(nu) = sqrt(nu (2^(1/nu) - 1))`` (``sqrt(ln 2) = 0.8326`` for ``nu -> inf``).  Here the
covariance is the period-to-period sample covariance (``noise_bins=0``, ``M = 8`` kept periods,
``M - 1 = 7`` per experiment); with an orthogonal design and stationary noise every entry of
``T_hat`` averages the ``n_exp`` experiments' estimates with equal weights, so ``nu = n_exp (M - 1)``
for the closed loop, and between that and infinity for the plant (a combination of rows).
Monte Carlo tolerance: the sample median of ``N`` values has the std ``1 / (2 f sqrt(N))`` with
``f ~ 0.83`` the density at the median; the columns of ``T_hat`` are independent (orthogonal
transform of independent experiments) and the rows of one column are correlated, so
``N >= F m`` and the std is at most ``0.6 / sqrt(F m)``; we allow 4 of them.
"""

import math

import numpy as np
import pytest
from _mimo_sim import diag_controller, exact_closed_loop

from inferctl.errors import DataError
from inferctl.experiment.mimo_frf import mimo_bla, mimo_closed_loop_frf, run_mimo_experiments
from inferctl.experiment.mimo_multisine import (
    OrthogonalMultisine,
    design_orthogonal_multisine,
    orthogonal_matrix,
)
from inferctl.plant.twin import DigitalTwin, TwinParams

TS = 1e-3
M_KEPT, N_TR = 8, 2


def c_median(nu: float) -> float:
    """Median of |e|/s for an F(2, 2 nu) ratio |e|^2/s^2 (module docstring)."""
    return math.sqrt(nu * (2 ** (1 / nu) - 1)) if math.isfinite(nu) else math.sqrt(math.log(2))


@pytest.fixture(scope="module")
def twin_lin_bracket() -> DigitalTwin:
    # noise, drift and quantization on; bracket linear, so the error is noise only
    return DigitalTwin.build(TwinParams(bracket_k3_n_m3=0.0))


def _design(names, matrix="dft", seed=1):
    return design_orthogonal_multisine(names, period_s=1.0, f_min_hz=2.0, f_max_hz=498.0,
                                       rms=0.9, seed=seed, matrix=matrix)


# ---------------------------------------------------------------------- design
def test_orthogonal_matrices():
    for m, kind in ((1, "dft"), (2, "hadamard"), (3, "dft"), (4, "hadamard"), (5, "dft")):
        T = orthogonal_matrix(m, kind)
        assert np.allclose(T @ T.conj().T, m * np.eye(m), atol=1e-12)
        assert np.allclose(np.abs(T), 1.0)
    with pytest.raises(DataError, match="power of two"):
        orthogonal_matrix(3, "hadamard")


def test_design_signals_have_the_planned_spectra_and_rms():
    d = _design(("a1", "a2", "a3"))
    R = d.reference_spectra()
    for e in range(3):
        x = d.signals(e, 1)
        X = np.fft.rfft(x, axis=0)[d.harmonics]            # eq. (2.4), one period
        assert np.allclose(X, R[:, :, e], rtol=0, atol=1e-9 * np.abs(R).max())
        assert np.allclose(np.sqrt(np.mean(x**2, axis=0)), 0.9, rtol=1e-12)   # Parseval
    RRh = R @ np.conj(np.swapaxes(R, 1, 2))
    u2 = np.abs(R[:, :, 0]) ** 2
    assert np.allclose(RRh, 3 * u2[:, :, None] * np.eye(3), atol=1e-9 * np.abs(RRh).max())
    with pytest.raises(DataError, match="full row rank"):
        OrthogonalMultisine(d.base, np.ones((3, 3)), d.input_names)


# ---------------------------------------------------------------------- the estimator
@pytest.mark.parametrize(("preset", "matrix"), [("a1_a3", "hadamard"), ("over_actuated", "dft")])
def test_mimo_frf_matches_the_exact_closed_loop(twin_lin_bracket, preset, matrix):
    ct = twin_lin_bracket.with_channels(preset)
    K = diag_controller(twin_lin_bracket, preset)
    assert np.max(np.abs(ct.linear_closed_loop(K).poles())) < 1.0
    d = _design(ct.input_names, matrix)
    res = run_mimo_experiments(ct, K, d, n_periods=M_KEPT + N_TR, n_transient=N_TR, seed=5,
                               noise_bins=0)
    T, G = exact_closed_loop(ct, K, d.omega_rad_s)
    m = ct.channels.n_inputs
    assert res.closed_loop.shape == (3 + m, m)
    assert res.closed_loop.outputs == ("z", "s1", "s3", *ct.input_names)
    n_lines = d.harmonics.size
    tol = 4 * 0.6 / math.sqrt(n_lines * m)
    rows = list(range(3 + m))
    if preset == "over_actuated":
        # a2 has no feedback, u_a2 = r_u_a2: its row of T_hat is [0, 1, 0] without noise (its
        # std is 0, the error rounding), so it is checked exactly and left out of the statistic
        assert np.allclose(res.closed_loop.data[:, 4, :], [0.0, 1.0, 0.0], atol=1e-12)
        rows.remove(4)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_cl = (np.abs(res.closed_loop.data - T) / res.closed_loop.std())[:, rows, :]
    assert abs(np.median(r_cl) - c_median(m * (M_KEPT - 1))) < tol
    r_g = np.abs(res.plant.data - G) / res.plant.std()
    lo, hi = c_median(math.inf), c_median(m * (M_KEPT - 1))
    assert lo - tol < np.median(r_g) < hi + tol
    # the full covariance is Hermitian positive semi-definite per line
    cov = res.closed_loop.covariance
    assert np.allclose(cov, np.conj(np.swapaxes(cov, 1, 2)))
    assert np.min(np.linalg.eigvalsh(cov)) > -1e-9 * np.max(np.abs(cov))


def test_orthogonal_design_has_the_smallest_covariance(twin_lin_bracket):
    # At equal input power (||T||_F^2 = 4), sum over entries of Var(T_hat) is proportional to
    # tr((T T^H)^-1) (module docstring of mimo_frf): 1 for Hadamard, rho for the skewed T.
    ct = twin_lin_bracket.with_channels("a1_a3")
    K = diag_controller(twin_lin_bracket, "a1_a3")
    Tn = np.array([[1.0, 0.8], [1.0, -0.3]])
    Tn *= 2 / np.linalg.norm(Tn)
    rho = float(np.trace(np.linalg.inv(Tn @ Tn.T)))
    assert rho > 1.5
    out = {}
    for name, mat in (("orth", "hadamard"), ("skew", Tn)):
        d = _design(ct.input_names, mat)
        res = run_mimo_experiments(ct, K, d, n_periods=M_KEPT + N_TR, n_transient=N_TR, seed=5,
                                   noise_bins=0)
        T, _ = exact_closed_loop(ct, K, d.omega_rad_s)
        out[name] = (np.sum(res.closed_loop.std() ** 2), np.sum(np.abs(res.closed_loop.data - T) ** 2))
    # same noise sequences (same seeds, linear loop): the estimated variances differ only
    # through R (5 %: the quantizer's error is not exactly the same); the actual squared errors
    # follow with the Monte Carlo spread of a sum over ~1000 independent columns (15 %).
    assert out["skew"][0] / out["orth"][0] == pytest.approx(rho, rel=0.05)
    assert out["skew"][1] / out["orth"][1] == pytest.approx(rho, rel=0.15)


def test_estimator_errors_name_the_problem(twin_lin_bracket):
    ct = twin_lin_bracket.with_channels("a1_a3")
    K = diag_controller(twin_lin_bracket, "a1_a3")
    d = design_orthogonal_multisine(ct.input_names, period_s=0.1, f_min_hz=10, f_max_hz=400,
                                    rms=0.5, matrix="hadamard")
    recs = [ct.run_closed_loop(K, r_u=d.signals(e, 5), seed=e) for e in range(2)]
    with pytest.raises(DataError, match="2 experiments, got 1"):
        mimo_closed_loop_frf(recs[:1], d, n_transient=1)
    with pytest.raises(DataError, match="records out of order"):
        mimo_closed_loop_frf(recs[::-1], d, n_transient=1)
    other = design_orthogonal_multisine(("a3", "a1"), period_s=0.1, f_min_hz=10, f_max_hz=400)
    with pytest.raises(DataError, match=r"inputs \['a1', 'a3'\] but the design excites"):
        mimo_closed_loop_frf(recs, other, n_transient=1)


# ---------------------------------------------------------------------- BLA per channel pair
def test_mimo_bla_detects_distortion_per_pair_and_not_on_a_linear_twin(twin_lin_bracket):
    # Linear bracket: var_total and var_noise estimate the same variance, so the F-test at the
    # 0.999 quantile flags a (line, pair) with probability 1e-3; among the 5 x 2 x 124 pairs we
    # allow 1 % (the binomial 1 - 1e-6 quantile of 1240 draws at 1e-3 is 8 = 0.65 %).
    # A bracket at 10x the default cubic stiffness (SPEC: 53 % BLA deviation at 185 Hz) must
    # be flagged somewhere in 150-200 Hz.
    for twin, linear in ((twin_lin_bracket, True),
                         (DigitalTwin.build(TwinParams(bracket_k3_n_m3=3e13)), False)):
        ct = twin.with_channels("a1_a3")
        K = diag_controller(twin, "a1_a3")
        base = design_orthogonal_multisine(ct.input_names, period_s=0.25, f_min_hz=4,
                                           f_max_hz=496, rms=1.25, seed=3, matrix="hadamard")
        res = [run_mimo_experiments(ct, K, base.realization(100 + r), n_periods=6, n_transient=2,
                                    seed=10 * r) for r in range(4)]
        bla = mimo_bla(res)
        ratio = bla.distortion_ratio()
        assert ratio.shape == (base.harmonics.size, 3, 2)
        flagged = ratio > 1.0
        if linear:
            assert flagged.mean() < 0.01
        else:
            band = (base.freqs_hz >= 150) & (base.freqs_hz <= 200)
            assert flagged[band].any()
        one = bla.pair("s1", "a1")
        assert one.plant.shape == (1, 1) and one.var_total.shape == (base.harmonics.size, 1)
