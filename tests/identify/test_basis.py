"""Orthonormal polynomial basis on the data (Sec. 4.4, ref. [34]): orthonormality, realness,
conditioning against monomials, and the comrade-matrix realization."""

from __future__ import annotations

import numpy as np
import pytest

from inferctl.errors import DataError
from inferctl.identify.basis import arnoldi_basis, monomial_values


def _grid(n=400):
    w = np.linspace(0.005, np.pi, n)
    return np.exp(1j * w)


def test_orthonormal_and_real_coefficients():
    rng = np.random.default_rng(0)
    z = _grid()
    om = rng.uniform(0.1, 10.0, z.size)
    b = arnoldi_basis(z, om, 20)
    G = np.real(b.values.conj().T @ (om[:, None] * b.values))
    np.testing.assert_allclose(G, np.eye(21), atol=1e-12)
    # real coefficients <=> p(conj x) = conj p(x)
    x = np.array([0.3 + 0.4j, -1.2 + 0.1j])
    np.testing.assert_allclose(b.evaluate(np.conj(x)), np.conj(b.evaluate(x)), rtol=1e-12)
    np.testing.assert_allclose(b.evaluate(z), b.values, atol=1e-9)


def test_condition_number_far_below_monomials():
    z = _grid()
    om = np.ones(z.size)
    b = arnoldi_basis(z, om, 20)

    def cond(M):
        R = np.concatenate([M.real, M.imag])
        s = np.linalg.svd(R, compute_uv=False)
        return s[0] / s[-1]

    # on the whole upper half circle monomials are a Fourier basis (fine); on an arc
    # (1..100 Hz at 1 kHz) they are Vandermonde-like and ill-conditioned
    assert cond(b.values) < 1.01
    arc = np.exp(1j * 2 * np.pi * 1e-3 * np.linspace(1.0, 100.0, 400))
    assert cond(monomial_values(arc, 20)) > 1e10
    assert cond(arnoldi_basis(arc, om, 20).values) < 1.01
    s = 1j * np.linspace(1.0, 3000.0, 400)  # continuous time: far worse for monomials
    assert cond(monomial_values(s, 20)) > 1e30
    assert cond(arnoldi_basis(s, om, 20).values) < 1.01


def test_realization_matches_polynomial_ratio():
    rng = np.random.default_rng(2)
    z = _grid()
    b = arnoldi_basis(z, np.ones(z.size), 12)
    num = rng.standard_normal((2, 13))
    den = rng.standard_normal(13)
    A, B, C, D = b.realize(num, den)
    ratio = (b.values @ num.T) / (b.values @ den)[:, None]
    ss = np.stack(
        [(C @ np.linalg.solve(zk * np.eye(12) - A, B) + D)[:, 0] for zk in z[::37]]
    )
    np.testing.assert_allclose(ss, ratio[::37], rtol=1e-9, atol=1e-9 * np.max(np.abs(ratio)))
    # poles of the realization are the roots of den (via monomials at low degree)
    mono = b.to_monomial(den)
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.roots(mono[::-1])), rtol=1e-6
    )


def test_breakdown_is_a_data_error():
    z = _grid(5)
    with pytest.raises(DataError, match="cannot carry"):
        arnoldi_basis(z, np.ones(5), 12)
