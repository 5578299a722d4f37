"""RMFD fit with SK + Gauss-Newton + Lawson (Sec. 4.4, eq. (4.10), Fig. 4.14-4.16).

References: exact recovery of noise-free rational data (the model set contains the data);
Chebyshev's alternation theorem for real rational minimax approximation (type (m, m) best
approximation of exp on [-1, 1] equioscillates at 2m + 2 = n_par + 1 points).
"""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.identify import (
    FitOptions,
    LawsonOptions,
    RationalProblem,
    control_relevant_factors,
    equiripple,
    fit_control_relevant,
    lawson_fit,
    local_maxima,
    model_factors,
)
from inferctl.lti.frd import FrequencyResponse


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_true_order_recovers_beam_like_plant(beam_case):
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    fit = fit_control_relevant(
        fac, beam_case.De, beam_case.Ne2, 1.0, order=beam_case.G.nstates, K_exp=beam_case.K
    )
    assert _rel(fit.factors_model.data, fac.data.data) < 1e-8
    # the state-space model reproduces the plant itself (independent of the fit's grid values)
    Gt = FrequencyResponse.from_system(beam_case.G, beam_case.omega)
    Gm = FrequencyResponse.from_system(fit.model, beam_case.omega)
    assert _rel(Gm.data, Gt.data) < 1e-6
    assert fit.model.output_labels == ["z", "y"]
    assert fit.stable_under_K_exp is True
    # model factors recomputed from the state-space model agree with the fitted factors
    mf = model_factors(fit.model, beam_case.De, beam_case.Ne2, 1.0)
    assert _rel(mf.data, fit.factors_model.data) < 1e-8
    true_poles = np.sort_complex(beam_case.G.poles())
    fit_poles = np.sort_complex(fit.model.poles())
    np.testing.assert_allclose(fit_poles, true_poles, atol=1e-7)


@pytest.mark.parametrize("n", [4, 12, 20])
def test_random_stable_models_recovered_up_to_order_20(n):
    rng = np.random.default_rng(n)
    poles = rng.uniform(0.5, 0.98, n // 2) * np.exp(1j * rng.uniform(0.02, 3.0, n // 2))
    a = np.real(np.poly(np.concatenate([poles, poles.conj()])))
    b1, b2 = rng.standard_normal((2, n + 1))
    z = np.exp(1j * np.linspace(0.006, np.pi, 499))
    A, B, C = (np.polyval(p, z) for p in (a, b1, b2))
    De = 1.0 / (1.0 + 0.5 / z)
    c = 0.3 / (1.0 - 0.2 / z)
    d = De * A + c * B
    F = np.stack([C / d, B / d, A / d], axis=1)
    L = np.stack([0 * z, c, De], axis=1)
    prob = RationalProblem(z, F, L, np.diag([1.25, 1.0, 1.0]), (n, n, n))
    res = lawson_fit(prob, LawsonOptions(n_lawson=3))
    model = res.values / np.sum(L * res.values, axis=1)[:, None]
    assert _rel(model, F) < 1e-8
    # poles = roots of A: eigenvalues of the comrade realization
    Am, *_ = res.basis.realize(np.zeros((1, n + 1)), res.theta[-1])
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(Am)), np.sort_complex(np.roots(a)), atol=1e-6
    )


@pytest.mark.parametrize("m", [1, 2, 3])
def test_lawson_equioscillation_real_rational_minimax(m):
    x = np.cos(np.linspace(0.0, np.pi, 600))[::-1]
    F = np.stack([np.exp(x), np.ones_like(x)], axis=1).astype(complex)
    L = np.tile([0.0, 1.0], (x.size, 1)).astype(complex)
    prob = RationalProblem(x.astype(complex), F, L, np.eye(2), (m, m))
    res = lawson_fit(prob, LawsonOptions(n_lawson=150, lawson_tol=1e-12))
    # alternation theorem: 2m + 2 = n_par + 1 extremal points of equal height
    idx, n1 = equiripple(res.sigma, prob.n_par + 1)
    assert n1 == prob.n_par + 1
    top = res.sigma[idx]
    assert np.min(top) > 0.99 * np.max(top)
    # signs alternate at the extremal points
    e = np.real(res.eps[idx, 0])
    assert np.all(np.sign(e[1:]) == -np.sign(e[:-1]))
    # Lawson improves on the least-squares start (iteration 1).  Monotone decrease of the
    # max error is not guaranteed for rational problems: after the first iterations it
    # rises by at most 0.1 % (measured 0.03 % at m = 3), and the end is within 0.1 % of the best.
    assert res.hinf.min() < res.hinf[0]
    assert np.all(np.diff(res.hinf[3:]) <= 1e-3 * res.hinf[0])
    assert res.hinf[-1] <= (1 + 1e-3) * res.hinf.min()
    assert np.isclose(np.sum(res.final_weights), 1.0)


def test_lower_order_equiripple_and_diagnostics(beam_case):
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    fit = fit_control_relevant(fac, beam_case.De, beam_case.Ne2, 1.0, order=9, K_exp=beam_case.K)
    assert fit.n_par == 9 + 2 * 10
    assert fit.hinf_fit_error < 0.85 * fit.hinf_per_iteration[0]
    assert fit.hinf_fit_error == pytest.approx(np.max(fit.sigma))
    assert set(fit.lawson_weights) >= {4, 5, 15, 50}
    assert set(fit.error_sigma) >= {4, 5, 15, 50}
    assert 1 <= fit.equiripple_points.size <= fit.n_par + 1
    # the extremal points equalize: several maxima within 1 % (complex data: between 2 and n_par+1)
    assert 2 <= fit.n_equiripple_1pct <= fit.n_par + 1
    assert fit.criterion_per_iteration.size == fit.n_iter
    assert fit.condition_number < 1e8


def test_errors(beam_case):
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    small = control_relevant_factors(
        FrequencyResponse(beam_case.omega[:12], beam_case.cl.data[:12], ("z", "y", "u"),
                          ("r_u",), beam_case.cl.timebase),
        FrequencyResponse(beam_case.omega[:12], beam_case.De.data[:12], timebase=beam_case.De.timebase),
    )
    De12 = FrequencyResponse(beam_case.omega[:12], beam_case.De.data[:12], timebase=beam_case.De.timebase)
    Ne12 = FrequencyResponse(beam_case.omega[:12], beam_case.Ne2.data[:12], timebase=beam_case.De.timebase)
    with pytest.raises(DataError, match=r"n_par = 26 .* 2\*n_freq = 24"):
        fit_control_relevant(small, De12, Ne12, order=8)
    with pytest.raises(DataError, match="same grid"):
        fit_control_relevant(fac, De12, Ne12, order=4)
    with pytest.raises(DataError, match="does not stabilize"):
        fit_control_relevant(
            fac, beam_case.De, beam_case.Ne2, order=11, K_exp=30.0 * beam_case.K,
            options=FitOptions(lawson=LawsonOptions(n_lawson=2), on_unstable="raise"),
        )
    flagged = fit_control_relevant(
        fac, beam_case.De, beam_case.Ne2, order=11, K_exp=30.0 * beam_case.K,
        options=FitOptions(lawson=LawsonOptions(n_lawson=2)),
    )
    assert flagged.stable_under_K_exp is False


def test_lawson_monotone_and_equiripple_on_beam_like_order_9(beam_case):
    """Order 9 on the noise-free order-11 beam-like data (measured values in the comments).

    References: the safeguards of :func:`lawson_fit` (an accepted Lawson step raises the max
    error by at most ``monotone_tol`` relative to the previous iterate, or ``stall_tol``
    relative to the best so far) and of the trust-region polish (accepted steps strictly
    lower the max error), and the stationarity of a minimax point: 0 in the convex hull of
    the gradients of the active ``sigma_k`` (Madsen, 1975).  Measured: first iterate 3.55e-3,
    Lawson best 2.72e-3, after the polish 2.716e-3 with 4 local maxima within 5 % (a minimax
    point with few active points: the beam's two unmodelled modes dominate, so the
    ``n_par + 1`` alternation of the real Haar case does not apply).
    """
    fac = control_relevant_factors(beam_case.cl, beam_case.De, W=[1.25, 1, 1])
    fit = fit_control_relevant(fac, beam_case.De, beam_case.Ne2, 1.0, order=9, K_exp=beam_case.K)
    h = fit.hinf_per_iteration
    assert fit.hinf_fit_error <= h[0]
    assert fit.hinf_fit_error <= 0.8 * h[0]
    running_best = np.minimum.accumulate(h)
    assert np.all(h[1:] <= 1.02 * running_best[:-1] + 1e-15)
    hp = fit.hinf_polish_per_iteration
    assert hp.size >= 1 and np.all(np.diff(hp) <= 0)
    assert fit.hinf_fit_error <= np.min(h) + 1e-15
    lm = local_maxima(fit.sigma)
    assert np.sum(fit.sigma[lm] >= 0.95 * fit.hinf_fit_error) >= 3
    assert fit.stable_under_K_exp is True
