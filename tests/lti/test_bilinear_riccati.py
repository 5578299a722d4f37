"""Bilinear maps (round trip, norm equality) and the Hamiltonian ARE solver (scipy oracle)."""

import control
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.lti.bilinear import c2d, d2c
from inferctl.lti.norms import hankel_singular_values, hinf_norm
from inferctl.lti.riccati import care, care_stabilizing


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([1e-3, 0.01, 0.5]))
def test_round_trip_and_frequency_map(seed, ts):
    rng = np.random.default_rng(seed)
    np.random.seed(seed % 2**32)  # noqa: NPY002 - control.rss uses the global generator
    G = control.rss(int(rng.integers(1, 7)), 2, 2)
    Gd = c2d(G, ts)
    Gc = d2c(Gd)
    w = np.array([0.3, 1.0, 7.0])
    assert np.allclose(G(1j * w), Gc(1j * w), rtol=1e-7, atol=1e-10)
    # identity of the map: H_d(exp(j w ts)) = H_c(j (2/ts) tan(w ts / 2))
    theta = np.array([0.1, 1.0, 3.0])
    lhs = Gd(np.exp(1j * theta))
    rhs = G(1j * (2 / ts) * np.tan(theta / 2))
    assert np.allclose(lhs, rhs, rtol=1e-7, atol=1e-10)


def test_norm_and_hankel_values_preserved():
    np.random.seed(4)  # noqa: NPY002 - control.rss uses the global generator
    G = control.rss(6, 2, 3)
    Gd = c2d(G, 1e-3)
    assert hinf_norm(Gd).value == pytest.approx(hinf_norm(G).value, rel=1e-9)
    assert np.allclose(hankel_singular_values(Gd), hankel_singular_values(G), rtol=1e-7)


def test_care_matches_scipy_and_reports_failures():
    rng = np.random.default_rng(2)
    for n in (2, 5, 12):
        A = rng.standard_normal((n, n))
        B = rng.standard_normal((n, 2))
        r = care(A, B, np.eye(n), np.eye(2))
        assert r.ok
        X = sla.solve_continuous_are(A, B, np.eye(n), np.eye(2))
        assert np.allclose(r.X, X, rtol=1e-9, atol=1e-10)
    # Hamiltonian with eigenvalues on the imaginary axis: A = 0, P = -1, Q = 1 -> eig = +-j
    r = care_stabilizing(np.zeros((1, 1)), -np.eye(1), np.eye(1))
    assert not r.ok and r.reason == "imaginary-axis eigenvalues"
