"""H-infinity, H2, Hankel norms against closed forms, slycot ab13dd and an mpmath dense grid."""

import math

import control
import numpy as np
import pytest

from inferctl.errors import AssumptionError
from inferctl.lti.norms import h2_norm, hankel_norm, hinf_norm


@pytest.mark.parametrize("zeta", [1e-4, 1e-3, 0.05, 0.3, 0.6])
@pytest.mark.parametrize("wn", [1e-2, 1.0, 2 * math.pi * 430])
def test_second_order_peak_closed_form(zeta, wn):
    # closed form: |G| peaks at wn sqrt(1 - 2 zeta^2) with value 1/(2 zeta sqrt(1 - zeta^2))
    G = control.ss(control.tf([wn**2], [1, 2 * zeta * wn, wn**2]))
    r = hinf_norm(G)
    assert r.value == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-9)
    assert r.peak_omega_rad_s == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-6)
    assert r.peak_hz == pytest.approx(r.peak_omega_rad_s / (2 * math.pi))


def test_lightly_damped_mode_among_others():
    # a weak 1e-4-damped mode (residue 1e-3) hidden next to a big well-damped one: peak = 5.0
    big = control.tf([1], [1, 1.0, 1])
    weak = control.tf([1e-3 * 100.0**2], [1, 2e-4 * 100.0, 100.0**2])
    r = hinf_norm(control.ss(big + weak))
    # closed form of the weak peak 1e-3/(2 zeta sqrt(1-zeta^2)) = 5.0 plus |big(j100)| ~ 1e-4
    assert r.value == pytest.approx(5.0, rel=1e-3)
    assert r.peak_omega_rad_s == pytest.approx(100.0, rel=1e-6)


def test_unstable_is_infinite_or_raises():
    G = control.ss(control.tf([1], [1, -1]))
    r = hinf_norm(G)
    assert math.isinf(r.value) and not r.stable
    with pytest.raises(AssumptionError) as ei:
        hinf_norm(G, unstable="raise")
    assert ei.value.condition == "stable"


def _ab13dd(sys, dico):
    slycot = pytest.importorskip("slycot")
    A, B, C, D = (np.asarray(M) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    p, m = D.shape
    return slycot.ab13dd(dico, "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, tol=1e-12)[0]


@pytest.mark.oracle
def test_against_slycot_ab13dd_continuous_and_discrete():
    rng = np.random.default_rng(11)
    np.random.seed(11)  # noqa: NPY002 - control.rss draws from numpy's global generator
    worst = 0.0
    for k in range(100):
        n = int(rng.integers(2, 12))
        G = control.rss(n, int(rng.integers(1, 4)), int(rng.integers(1, 4)), strictly_proper=k % 3 == 0)
        dico = "C"
        if k % 4 == 0:
            G = control.c2d(G, 0.05)
            dico = "D"
        ref = _ab13dd(G, dico)
        worst = max(worst, abs(hinf_norm(G).value - ref) / ref)
    assert worst < 1e-8


def test_mpmath_dense_grid():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 30
    # G = 1/(s^2 + 0.02 s + 1) + 0.5/(s + 2): evaluate |G| on a dense grid near the peak in mpmath
    G = control.ss(control.tf([1], [1, 0.02, 1]) + control.tf([0.5], [1, 2]))
    r = hinf_norm(G)

    def mag(w):
        s = mpmath.mpc(0, w)
        return abs(1 / (s**2 + mpmath.mpf("0.02") * s + 1) + mpmath.mpf("0.5") / (s + 2))

    grid = [r.peak_omega_rad_s * (1 + mpmath.mpf(k) * mpmath.mpf("1e-6")) for k in range(-2000, 2001)]
    ref = max(mag(w) for w in grid)
    assert r.value == pytest.approx(float(ref), rel=1e-9)
    assert r.value >= float(ref) * (1 - 1e-12)


def test_h2_and_hankel_closed_forms():
    # 1/(s + a): H2^2 = 1/(2a); Hankel singular value = 1/(2a)
    a = 3.0
    G = control.ss(control.tf([1], [1, a]))
    assert h2_norm(G) == pytest.approx(math.sqrt(1 / (2 * a)), rel=1e-12)
    assert hankel_norm(G) == pytest.approx(1 / (2 * a), rel=1e-12)
    assert math.isinf(h2_norm(control.ss(control.tf([1, 1], [1, a]))))
    # discrete: y = 0.5 y[k-1] + u[k-1]: impulse response 0.5^(k-1), H2^2 = 1/(1 - 0.25)
    Gd = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 1.0)
    assert h2_norm(Gd) == pytest.approx(math.sqrt(1 / 0.75), rel=1e-12)
