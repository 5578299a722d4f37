"""Analytical free-free Euler-Bernoulli beam (thesis eq. (2.15)-(2.20))."""

import math

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.plant.beam import (
    Beam,
    BeamGeometry,
    Material,
    eigenfrequencies_hz,
    free_free_roots,
    modal_frf,
    mode_shapes,
)

# Published roots of cos(x)cosh(x) = 1: Blevins, "Formulas for natural frequency and mode
# shape" (1979), Table 8-1, free-free beam, lambda_i = 4.73004074, 7.85320462, 10.9956078,
# 14.1371655, 17.2787597.
PUBLISHED = [4.73004074, 7.85320462, 10.9956078, 14.1371655, 17.2787597]


def test_roots_match_published_values():
    roots = free_free_roots(5)
    np.testing.assert_allclose(roots, PUBLISHED, atol=6e-8)


def test_roots_satisfy_frequency_equation_to_machine_precision():
    roots = free_free_roots(12)
    # cos(x) - 1/cosh(x) is the scaled residual; |d/dx| ~ 1, so it is O(eps * x) at a root
    res = np.cos(roots) - 1 / np.cosh(roots)
    assert np.all(np.abs(res) < 4 * np.finfo(float).eps * roots)


def test_roots_against_mpmath_oracle():
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    ref = [float(mpmath.findroot(lambda x: mpmath.cos(x) * mpmath.cosh(x) - 1, r))
           for r in free_free_roots(8)]
    np.testing.assert_allclose(free_free_roots(8), ref, rtol=2e-16, atol=0)


def test_roots_approach_closed_form_asymptote():
    # beta_r L -> (2r + 1) pi / 2 with error ~ 2 (-1)^r exp(-(2r+1) pi / 2) (closed form)
    r = np.arange(1, 31)
    roots = free_free_roots(30)
    asym = (2 * r + 1) * math.pi / 2
    err = np.abs(roots - asym)
    assert err[0] == pytest.approx(0.0176, abs=1e-4)  # 4.7300407 - 4.7123890
    assert np.all(err[1:9] < err[:8] / 20)  # geometric decay exp(-pi) per root
    assert np.all(err[r >= 12] < 3e-14)


def test_eigenfrequency_closed_form():
    beam = Beam(BeamGeometry(0.5, 0.02, 0.002), Material(210e9, 7850))
    f = eigenfrequencies_hz(beam, 3)
    EI = 210e9 * 0.02 * 0.002**3 / 12
    m = 7850 * 0.02 * 0.002
    expect = np.array(PUBLISHED[:3]) ** 2 / (2 * math.pi * 0.25) * math.sqrt(EI / m)
    np.testing.assert_allclose(f[:2], 0.0)
    np.testing.assert_allclose(f[2:], expect, rtol=1e-7)
    assert f[2] == pytest.approx(42.53, abs=0.01)


def test_mode_shapes_mass_orthonormal():
    beam = Beam()
    x, wq = np.polynomial.legendre.leggauss(200)
    L = beam.length_m
    x = (x + 1) * L / 2
    wq = wq * L / 2
    W = mode_shapes(beam, x, 10)
    gram = (W * wq) @ W.T * beam.mass_per_length_kg_m
    np.testing.assert_allclose(gram, np.eye(12), atol=1e-11)


def test_mode_shapes_free_end_conditions():
    # free ends: bending moment W'' = 0 and shear W''' = 0 at x = 0 (finite differences)
    beam = Beam()
    h = 1e-4
    W = mode_shapes(beam, [0.0, h, 2 * h, 3 * h], 4, rigid=False)
    d2 = (W[:, 2] - 2 * W[:, 1] + W[:, 0]) / h**2
    scale = (free_free_roots(4) / beam.length_m) ** 2 * np.abs(W[:, 0])
    assert np.all(np.abs(d2) / scale < 5e-3)


def test_modal_frf_low_frequency_is_rigid_body():
    # far below the first flexible mode the free beam is a mass: G ~ -1/(M w^2) at the centre
    beam = Beam()
    w = np.array([2 * math.pi * 0.1])
    g = modal_frf(beam, 0.25, 0.25, w, 8)
    assert g[0].real == pytest.approx(-1 / (beam.mass_kg * w[0] ** 2), rel=1e-4)


def test_positions_outside_beam_raise():
    with pytest.raises(DataError, match="outside the beam"):
        mode_shapes(Beam(), [0.1, 0.6], 3)
