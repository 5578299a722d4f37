"""The warped variable of the overbound fit (issue 16: a well-posed W_z at orders 10-15).

References (provenance of every number):

* ``warp_angle``: the closed form ``tan(theta'/2) = (1 + a)/(1 - a) tan(theta/2)`` of the
  angle of the Moebius map ``(z - a)/(1 - a z)`` on the circle, and its inverse (``-a``);
* ``unwarp_factor``: the substitution identity ``B(z) = B'(m(z)) (1 - a z)^n`` evaluated
  directly (a property over random stable root sets, hypothesis); tolerances from the
  backward error of ``np.roots``/``np.poly`` on well-separated roots (~1e3 eps);
* the fit: the order-``n`` weights are the same set for every warp (a Moebius map of the
  circle preserves the degree), so ``t^*(n)`` must agree across warps to the bisection's
  width, and a bound that is itself the magnitude of an order-4 filter gives ``t^* = 1`` at
  order 4 under every warp.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.errors import DataError
from inferctl.validate.logcheb import FitProblem, minimax_ratio
from inferctl.validate.overbound import (
    OverboundOptions,
    fit_overbound,
    unwarp_angle,
    unwarp_factor,
    warp_angle,
)

TS = 1e-3


def test_warp_angle_closed_form_and_inverse():
    th = np.linspace(0.0, np.pi, 201)
    for a in (0.0, 0.3, 0.5, 0.9):
        tw = warp_angle(th, a)
        z = np.exp(1j * th)
        direct = np.mod(np.angle((z - a) / (1 - a * z)), 2 * np.pi)
        np.testing.assert_allclose(tw[1:], direct[1:], rtol=0, atol=1e-13)  # atan2 vs atan: ~eps
        assert tw[0] == 0.0 and tw[-1] == pytest.approx(np.pi, abs=1e-15)
        assert np.all(np.diff(tw) > 0)  # monotone
        np.testing.assert_allclose(unwarp_angle(tw, a), th, rtol=0, atol=1e-13)
    # stretch at 0 Hz: (1 + a)/(1 - a) = 3 for a = 0.5
    assert warp_angle(1e-6, 0.5) == pytest.approx(3e-6, rel=1e-10)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(0.05, 0.995), st.floats(0.0, np.pi)), min_size=1, max_size=4),
       st.floats(0.0, 0.9), st.floats(0.1, 10.0))
def test_unwarp_factor_is_the_substitution(pairs: list[tuple[float, float]], a: float, gain: float):
    roots = []
    for rad, ang in pairs:  # conjugate pairs, or one real root where the angle is near 0
        roots += [rad] if ang < 0.1 else [rad * np.exp(1j * ang), rad * np.exp(-1j * ang)]
    b_w = gain * np.real(np.poly(roots))
    b = unwarp_factor(b_w, a)
    n = b_w.size - 1
    assert b.size == n + 1 and np.all(np.isreal(b))
    assert np.all(np.abs(np.roots(b)) < 1.0)  # the unit disc maps onto itself
    rng = np.random.default_rng(0)
    z = np.concatenate([np.exp(1j * rng.uniform(0, np.pi, 8)), 0.7 * np.exp(1j * rng.uniform(0, np.pi, 4))])
    lhs = np.polyval(b, z)
    rhs = np.polyval(b_w, (z - a) / (1 - a * z)) * (1 - a * z) ** n
    scale = np.polyval(np.abs(b), np.abs(z)) + np.abs(rhs)  # the evaluation's own magnitude
    assert np.max(np.abs(lhs - rhs) / scale) < 1e-9  # roots within 0.005 of the circle: ~1e-12


def _resonant(w: np.ndarray) -> np.ndarray:
    """|W0| of a 4th-order filter with a resonance at 185 Hz and a notch at 60 Hz (1 kHz)."""
    pole = 0.97 * np.exp(1j * 2 * np.pi * 185 * TS)
    zero = 0.95 * np.exp(1j * 2 * np.pi * 60 * TS)
    den = np.real(np.poly([pole, np.conj(pole), 0.9, 0.5]))
    num = 0.05 * np.real(np.poly([zero, np.conj(zero), 0.2, -0.4]))
    z = np.exp(1j * w * TS)
    return np.abs(np.polyval(num, z) / np.polyval(den, z))


def test_the_warp_keeps_the_optimal_value_of_every_order():
    rng = np.random.default_rng(3)
    w = 2 * np.pi * np.arange(1.0, 500.0, 2.0)
    gamma = _resonant(w) * rng.uniform(1.0, 1.3, w.size)
    rtol = 2e-3
    # the warp alone (no feasibility margin, which moves t* by its own closed form, below)
    rows = {a: fit_overbound(w, gamma, TS, options=OverboundOptions(max_order=5, warp=a,
                                                                     slack_margin=0.0)).per_order
            for a in (0.0, 0.5, 0.8)}
    for a in (0.5, 0.8):
        for r0, ra in zip(rows[0.0], rows[a], strict=True):
            # both brackets contain the same t*: their upper ends differ by at most the width
            # (in t; sqrt halves it), plus the LP tolerance
            assert ra.minimax == pytest.approx(r0.minimax, rel=rtol + 1e-6), (a, ra.order)
    exact = _resonant(w)
    for a in (0.0, 0.5, 0.8):  # W0 itself is feasible from order 4 on: t* = 1
        ob = fit_overbound(w, exact, TS, options=OverboundOptions(max_order=4, warp=a,
                                                                  slack_margin=0.0))
        assert ob.per_order[-1].minimax <= np.sqrt((1 + 1e-6) * (1 + rtol)) * (1 + 1e-9)
        assert ob.min_ratio >= 1.0 and np.all(np.abs(np.roots(ob.denominator)) < 1)


def test_the_warp_must_be_in_the_unit_interval():
    w = 2 * np.pi * np.arange(1.0, 100.0)
    for a in (-0.1, 1.0):
        with pytest.raises(DataError, match="warp"):
            fit_overbound(w, np.ones(w.size), TS, options=OverboundOptions(max_order=2, warp=a))


def test_the_slack_margin_raises_t_star_by_its_closed_form_at_most():
    """Exact order-4 bound ``g = |W0|``: with margin ``s`` the bisection's cap obeys
    ``t <= (1 + m + 2 s / min_i Q0_i) (1 + rtol)``, ``Q0 = |den0|^2`` normalized to a
    Chebyshev mean of 1 (Parseval: ``sum den0_k^2``), because ``(R, Q) = (c R0, Q0)`` with
    ``c`` halfway between ``1 + m`` and ``t`` has every cover and cap slack at least
    ``(t - 1 - m) / 2 Q0_i``; and the margin can only raise ``t*`` (a smaller feasible set)."""
    pole = 0.97 * np.exp(1j * 2 * np.pi * 185 * TS)
    den0 = np.real(np.poly([pole, np.conj(pole), 0.9, 0.5]))
    w = 2 * np.pi * np.arange(1.0, 500.0, 2.0)
    g = _resonant(w)
    q0 = np.abs(np.polyval(den0, np.exp(1j * w * TS))) ** 2 / float(np.sum(den0 ** 2))
    rtol, s = 2e-3, 1e-4
    base = FitProblem(np.cos(w * TS), (g / g.max()) ** 2, np.cos(np.linspace(0, np.pi, 300)))
    t0 = minimax_ratio(base, 4, rtol=rtol).t_opt
    tm = minimax_ratio(dataclasses.replace(base, slack_margin=s), 4, rtol=rtol).t_opt
    bound = (1 + base.cover_margin + 2 * s / float(np.min(q0))) * (1 + rtol)
    assert t0 / (1 + rtol) <= tm <= bound * (1 + 1e-9)
    assert tm > 1.005  # the margin shows: 2 s / min Q0 is about 1e-2 here
