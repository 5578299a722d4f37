"""L-infinity norm of unstable systems: closed forms, poles on the boundary, slycot AB13DD oracle."""

import math

import control
import numpy as np
import pytest

from inferctl.lti.norms import hinf_norm, linf_norm


def test_first_order_unstable_closed_forms():
    # |1/(j w - 1)| = 1/sqrt(1 + w^2): sup 1 at w = 0;  |(s + 2)/(s - 1)|^2 = (w^2 + 4)/(w^2 + 1): sup 2
    r = linf_norm(control.tf([1], [1, -1]))
    assert r.value == pytest.approx(1.0, rel=1e-12)
    assert r.peak_omega_rad_s == 0.0
    assert not r.stable
    assert linf_norm(control.tf([1, 2], [1, -1])).value == pytest.approx(2.0, rel=1e-12)
    # the H-infinity norm of the same system stays infinite
    assert math.isinf(hinf_norm(control.tf([1], [1, -1])).value)


@pytest.mark.parametrize("zeta", [1e-3, 1e-2, 0.2])
def test_anti_damped_resonance_has_the_mirror_peak(zeta):
    # 1/(s^2 - 2 zeta s + 1) has the magnitude of its stable mirror: 1/(2 zeta sqrt(1 - zeta^2))
    r = linf_norm(control.tf([1], [1, -2 * zeta, 1]))
    assert r.value == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=1e-9)
    assert r.peak_omega_rad_s == pytest.approx(math.sqrt(1 - 2 * zeta**2), rel=1e-6)


def test_stable_system_linf_equals_hinf():
    G = control.tf([1, 3], [1, 0.4, 4]) * control.tf([2], [1, 5])
    assert linf_norm(G).value == pytest.approx(hinf_norm(G).value, rel=1e-12)


def test_poles_on_the_boundary_give_inf():
    r = linf_norm(control.tf([1], [1, 0]))  # integrator
    assert math.isinf(r.value) and math.isnan(r.peak_omega_rad_s)
    assert math.isinf(linf_norm(control.tf([1], [1, 0, 4])).value)  # poles at +-2j
    assert math.isinf(linf_norm(control.tf([1], [1, -1], 0.1)).value)  # z = 1
    assert math.isinf(linf_norm(control.tf([1], [1, 1], 0.1)).value)  # z = -1 (Nyquist)


def test_discrete_unstable_closed_form():
    # 1/(z - 2): |e^{j t} - 2| is smallest (1) at t = 0: sup = 1 at 0 rad/s
    r = linf_norm(control.tf([1], [1, -2], 0.01))
    assert r.value == pytest.approx(1.0, rel=1e-12)
    assert r.peak_omega_rad_s == pytest.approx(0.0, abs=1e-6)
    # 1/(z + 2): sup 1 at Nyquist (pi / ts_s)
    r = linf_norm(control.tf([1], [1, 2], 0.01))
    assert r.value == pytest.approx(1.0, rel=1e-12)
    assert r.peak_omega_rad_s == pytest.approx(math.pi / 0.01, rel=1e-9)


def _ab13dd(sys, dico):
    slycot = pytest.importorskip("slycot")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    p, m = D.shape
    return slycot.ab13dd(dico, "I", "N", "D", n, m, p, A, np.eye(n), B, C, D, tol=1e-12)[0]


@pytest.mark.oracle
def test_unstable_random_systems_against_ab13dd():
    # AB13DD computes the L-infinity norm of any system without boundary poles (SLICOT docs)
    rng = np.random.default_rng(5)
    worst = 0.0
    for k in range(60):
        n = int(rng.integers(2, 10))
        A = rng.standard_normal((n, n))
        A -= np.eye(n) * (np.max(np.linalg.eigvals(A).real) - 0.5)  # at least one unstable pole
        G = control.ss(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)),
                       rng.standard_normal((2, 2)) * (k % 2))
        dico = "C"
        if k % 3 == 0:
            G = control.c2d(G, 0.05)
            dico = "D"
        ref = _ab13dd(G, dico)
        r = linf_norm(G)
        assert not r.stable
        worst = max(worst, abs(r.value - ref) / ref)
    assert worst < 1e-9
