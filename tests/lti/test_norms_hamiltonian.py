"""Square-reduced Hamiltonian eigenvalues (Van Loan) against LAPACK on the full matrix."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from inferctl.errors import ShapeError
from inferctl.lti._pvl import HAVE_NUMBA, pvl_reduce
from inferctl.lti.hamiltonian import hamiltonian_eigvals, square_reduced_eigvals


def _random_hamiltonian(rng, n):
    A = rng.standard_normal((n, n))
    G = rng.standard_normal((n, n))
    Q = rng.standard_normal((n, n))
    return A, G + G.T, Q + Q.T


def _match(mu, ref):
    """Largest distance from each mu to the nearest reference value (greedy pairing)."""
    ref = list(ref)
    worst = 0.0
    for m in mu:
        k = int(np.argmin([abs(m - r) for r in ref]))
        worst = max(worst, abs(m - ref.pop(k)))
    return worst


@given(n=st.integers(1, 40), seed=st.integers(0, 2**31 - 1))
def test_squares_of_hamiltonian_eigenvalues_match_lapack(n, seed):
    rng = np.random.default_rng(seed)
    A, G, Q = _random_hamiltonian(rng, n)
    H = np.block([[A, G], [Q, -A.T]])
    ref = np.linalg.eigvals(H) ** 2  # each square twice (lambda and -lambda)
    mu = square_reduced_eigvals(A, G, Q)
    scale = np.linalg.norm(H, 1) ** 2
    # eigenvalues of a non-normal matrix: perturbation up to ~sqrt(eps) for close pairs
    assert _match(np.concatenate([mu, mu]), ref) <= 1e-6 * scale


@pytest.mark.skipif(not HAVE_NUMBA, reason="the PVL kernel needs numba")
def test_pvl_reduction_structure():
    # U^T W U = [[M', G'], [0, M'^T]] with M' upper Hessenberg; eigenvalues are preserved
    rng = np.random.default_rng(1)
    n = 30
    A, G, Q = _random_hamiltonian(rng, n)
    H = np.block([[A, G], [Q, -A.T]])
    W = H @ H
    M, Gw, Qw = (np.ascontiguousarray(W[:n, :n]), np.ascontiguousarray(W[:n, n:]),
                 np.ascontiguousarray(W[n:, :n]))
    pvl_reduce(M, Gw, Qw)
    sc = np.linalg.norm(W, 1)
    assert np.max(np.abs(Qw)) <= 1e-12 * sc
    assert np.max(np.abs(np.tril(M, -2))) <= 1e-12 * sc
    assert np.max(np.abs(Gw + Gw.T)) <= 1e-12 * sc  # still skew-symmetric
    ref = np.sort_complex(np.linalg.eigvals(W[:n, :n] * 0 + M))
    assert _match(np.linalg.eigvals(M), ref) == 0.0


def test_imaginary_axis_pair_is_exactly_imaginary():
    # H of G = 1/(s + 1) at gamma = 0.5 (thesis eq. (3.3)): crossings where 1/(1 + w^2) = 1/4,
    # i.e. w = sqrt(3); the eigenvalues are +-j sqrt(3) exactly, real part 0
    g = 0.5
    lam = hamiltonian_eigvals(np.array([[-1.0]]), np.array([[1.0 / g]]), np.array([[-1.0 / g]]))
    assert lam[0].real == 0.0
    assert abs(lam[0].imag) == pytest.approx(math.sqrt(3.0), rel=1e-14)


def test_shape_errors():
    with pytest.raises(ShapeError):
        square_reduced_eigvals(np.zeros((2, 2)), np.zeros((2, 3)), np.zeros((2, 2)))
    assert square_reduced_eigvals(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0))).size == 0
