"""Automatic parametric overbounds (thesis Sec. 6.3, 8.2): log-Chebyshev fit per order.

References (provenance of every number):

* spectral factorization: a known minimum-phase filter, its squared magnitude in closed form
  (the autocorrelation of its coefficients);
* the LP fit: bounds equal to the magnitude of a known stable filter ``W0`` of order ``m`` must
  give ``t^* = 1`` (up to the bisection's relative width and the cover margin) at every order
  ``>= m``, since ``W0`` itself is feasible;
* monotonicity: nested parametrizations, a property over random positive data (hypothesis);
* uniqueness: the central fit is the minimizer of a strictly convex function, so two different
  strictly feasible starts reach the same point (to the Newton stop tolerance).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev as cheb

from inferctl.errors import DataError
from inferctl.validate import logcheb
from inferctl.validate.logcheb import FitProblem, central_fit, embed, minimax_ratio
from inferctl.validate.overbound import FACTOR_RTOL, OverboundOptions, fit_overbound, spectral_factor

TS = 1e-3


def _cheb_of(b: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients (in cos t) of |B(e^{jt})|^2: the autocorrelation of b."""
    r = np.correlate(b, b, mode="full")[b.size - 1:]  # r_0, r_1, ...
    return np.concatenate([[r[0]], 2 * r[1:]])


def test_spectral_factor_recovers_minimum_phase_filter():
    b = 2.0 * np.real(np.poly([0.5, 0.3j, -0.3j, -0.8]))
    got = spectral_factor(_cheb_of(b))
    # roots of a degree-4 colleague matrix with well-separated roots: backward stable, so
    # coefficients to ~1e3 eps relative
    np.testing.assert_allclose(got, b, rtol=1e-10, atol=1e-12)
    t = np.linspace(0, np.pi, 50)
    np.testing.assert_allclose(np.abs(np.polyval(got, np.exp(1j * t))) ** 2,
                               cheb.chebval(np.cos(t), _cheb_of(b)), rtol=1e-10)


def test_spectral_factor_lower_degree_pads_roots_at_origin():
    b = np.real(np.poly([0.6, -0.2]))
    c = np.concatenate([_cheb_of(b), [0.0, 0.0]])  # degree 4 with zero top coefficients
    got = spectral_factor(c)
    assert got.size == 5
    np.testing.assert_allclose(got[:3], b, rtol=1e-10)
    np.testing.assert_allclose(got[3:], 0.0, atol=0.0)


def test_spectral_factor_rejects_sign_change():
    with pytest.raises(DataError, match="not positive"):
        spectral_factor(np.array([0.2, 1.0]))  # 0.2 + cos t < 0 near t = pi


def _resonant_filter() -> tuple[np.ndarray, np.ndarray]:
    """A 4th-order stable filter with a resonance near 185 Hz and a notch near 60 Hz (1 kHz)."""
    pole = 0.97 * np.exp(1j * 2 * np.pi * 185 * TS)
    zero = 0.95 * np.exp(1j * 2 * np.pi * 60 * TS)
    den = np.real(np.poly([pole, np.conj(pole), 0.9, 0.5]))
    num = 0.05 * np.real(np.poly([zero, np.conj(zero), 0.2, -0.4]))
    return num, den


def _mag(num: np.ndarray, den: np.ndarray, w: np.ndarray) -> np.ndarray:
    z = np.exp(1j * w * TS)
    return np.abs(np.polyval(num, z) / np.polyval(den, z))


def _problem(w: np.ndarray, g: np.ndarray, n_dense: int = 300) -> FitProblem:
    return FitProblem(np.cos(w * TS), (g / g.max()) ** 2, np.cos(np.linspace(0, np.pi, n_dense)))


def test_minimax_is_one_for_an_exact_rational_bound():
    num, den = _resonant_filter()
    w = 2 * np.pi * np.arange(1.0, 500.0, 2.0)
    p = _problem(w, _mag(num, den, w))
    rtol = 2e-3
    prev = None
    for n in (3, 4, 5):
        warm = {} if prev is None else {"t_hi": prev.t_opt, "y_hi": embed(prev.y_vertex, n - 1)}
        of = minimax_ratio(p, n, rtol=rtol, **warm)
        if n >= 4:  # W0 (order 4) is feasible: t* = 1 up to the bracket and the cover margin
            assert of.t_opt <= (1 + p.cover_margin) * (1 + rtol) * (1 + 1e-9)
        else:
            assert of.t_opt > 1.01  # order 3 cannot follow the resonance and the notch
        prev = of


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(0.05, 1.0), min_size=40, max_size=40), st.integers(0, 2 ** 31 - 1))
def test_minimax_is_monotone_in_the_order(vals: list[float], seed: int):
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * np.sort(rng.uniform(1.0, 499.0, 40))
    p = _problem(w, np.asarray(vals), n_dense=200)
    prev = None
    for n in range(1, 5):
        warm = {} if prev is None else {"t_hi": prev.t_opt, "y_hi": embed(prev.y_vertex, n - 1)}
        of = minimax_ratio(p, n, rtol=1e-3, **warm)
        if prev is not None:  # nested sets: never worse (the warm bracket's upper end is feasible)
            assert of.t_opt <= prev.t_opt
        prev = of


def test_central_fit_is_unique():
    """Two strictly feasible starts reach the same barrier minimizer (strict convexity)."""
    num, den = _resonant_filter()
    w = 2 * np.pi * np.arange(1.0, 500.0, 3.0)
    rng = np.random.default_rng(1)
    p = _problem(w, _mag(num, den, w) * rng.uniform(1.0, 1.5, w.size), n_dense=200)
    n = 3
    of = minimax_ratio(p, n)
    G, h, size = p.rows(n, 1.5 * of.t_opt)
    y0 = logcheb._strict_start(G, h, size)
    assert y0 is not None
    ya = logcheb._newton_barrier(G, h, np.zeros(G.shape[1]), y0)
    y1 = ya + 0.2 * (y0 - ya)  # another strictly feasible point (the set is convex)
    yb = logcheb._newton_barrier(G, h, np.zeros(G.shape[1]), y1)
    # Newton stops at half-decrement 1e-9: distance in the Hessian norm <~ 2 sqrt(1e-9)
    s = h - G @ ya
    H = (G / s[:, None]).T @ (G / s[:, None])
    assert float(np.sqrt((ya - yb) @ H @ (ya - yb))) < 1e-3
    assert central_fit(p, n, 1.5 * of.t_opt) is not None


def test_fit_covers_every_point_and_is_tight():
    num, den = _resonant_filter()
    rng = np.random.default_rng(0)
    f = np.concatenate([np.arange(1.0, 500.0), np.arange(0.5, 500.0)])  # two grids
    w = 2 * np.pi * f
    gamma = _mag(num, den, w) * rng.uniform(1.0, 1.3, f.size)
    ob = fit_overbound(w, gamma, TS, options=OverboundOptions(max_order=6, tightness_target=1.3))
    assert ob.min_ratio >= 1.0
    assert np.all(ob.magnitude(w) >= gamma)  # the constraint, in floating point
    assert ob.lift == 1.0  # the fit's own margin sufficed
    assert ob.factor_error <= FACTOR_RTOL
    # W0 (order 4) times 1.3 covers gamma with ratios in [1, 1.3]: every order >= 4 reaches a
    # largest ratio <= 1.3 (bisection width 2e-3 in t), and the fit's median is below it
    for r in ob.per_order:
        if r.order >= 4:
            assert r.minimax <= 1.3 * (1 + 2e-3)
    # the order is the cap (no data-driven choice, issue 16): every order factorizes here
    assert ob.order == 6 and ob.tightness_median <= 1.3
    assert [r.order for r in ob.per_order] == [1, 2, 3, 4, 5, 6]
    assert np.all(np.abs(np.roots(ob.denominator)) < 1)  # stable
    assert np.all(np.abs(np.roots(ob.numerator)) < 1)  # minimum phase
    minimax = [r.minimax for r in ob.per_order]
    assert all(b <= a for a, b in itertools.pairwise(minimax))
    zpk = ob.zpk_hz()
    # the resonance is found: a pole pair within 5 Hz of 185 Hz
    assert min(abs(pz[1] - 185.0) for pz in zpk["poles_hz"]) < 5.0  # type: ignore[union-attr]


def test_zero_gamma_points_and_bad_input():
    w = 2 * np.pi * np.arange(1.0, 100.0)
    g = np.where(np.arange(w.size) % 3 == 0, 0.0, 1.0 + 0.1 * np.sin(w / 50))
    ob = fit_overbound(w, g, TS, options=OverboundOptions(max_order=2))
    assert ob.min_ratio >= 1.0
    with pytest.raises(DataError, match="non-negative"):
        fit_overbound(w, -g, TS)
    with pytest.raises(DataError, match="Nyquist"):
        fit_overbound(2 * np.pi * np.array([100.0, 600.0]), np.ones(2), TS)
    with pytest.raises(DataError, match="NaN"):
        fit_overbound(w, np.where(g > 0, g, np.nan), TS)
