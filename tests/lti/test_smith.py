"""Gramian factors by the squared Smith iteration, and the Hankel singular values from them.

Oracles:
- mpmath at 60 digits: the Lyapunov equations solved exactly (Kronecker form) and
  ``sqrt(eig(P Q))`` in the same precision, on non-normal realizations with a pole at
  ``|z| = 1 - 3e-5`` (like the D-K controllers' coprime factors);
- scipy's Bartels-Stewart Lyapunov solvers on well-conditioned systems (``P = Lc Lc^T``);
- the bilinear map, which leaves the Gramians unchanged;
- a first-order closed form.

Error bound used for the tolerances: a factor computed by products and orthogonal compressions
has an absolute error of about ``n eps ||A||^k`` times its norm per doubling; the Hankel
singular values then have absolute errors of order ``c n eps ||Lc|| ||Lo||`` (``c`` a few
hundred for the ~20 doublings here), where the eigendecomposition route has
``sqrt(eps ||P|| ||Q||)``.
"""

from __future__ import annotations

import control
import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from inferctl.errors import AssumptionError
from inferctl.lti import smith
from inferctl.lti.bilinear import c2d_matrices
from inferctl.lti.smith import gramian_factors, hankel_singular_values

EPS = float(np.finfo(float).eps)
TS = 1e-3


def _mp_hsv(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Hankel singular values of a discrete system in 60-digit arithmetic (Kronecker solve)."""
    with mpmath.workdps(60):
        n = A.shape[0]
        Am, Bm, Cm = mpmath.matrix(A.tolist()), mpmath.matrix(B.tolist()), mpmath.matrix(C.tolist())
        K = mpmath.matrix(n * n, n * n)
        for i in range(n):
            for j in range(n):
                for k in range(n):
                    for m in range(n):
                        K[i * n + k, j * n + m] = Am[i, j] * Am[k, m]
        Ik = mpmath.eye(n * n)

        def solve(Q: mpmath.matrix, At: bool) -> mpmath.matrix:
            Kt = K.T if At else K
            x = mpmath.lu_solve(Ik - Kt, mpmath.matrix([Q[i, j] for i in range(n) for j in range(n)]))
            return mpmath.matrix([[x[i * n + j] for j in range(n)] for i in range(n)])

        P = solve(Bm * Bm.T, At=False)
        Q = solve(Cm.T * Cm, At=True)
        ev = mpmath.eig(P * Q, left=False, right=False)
        return np.sort(np.array([float(mpmath.sqrt(abs(mpmath.re(e)))) for e in ev]))[::-1]


def _slow_nonnormal(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """An 8-state discrete system shaped like the D-K controllers' coprime factors.

    ``A = V Lambda V^{-1}`` with ``cond(V) = 1e3``: poles at ``1 - 3e-5``, ``1 - 1e-4``, ``0.999``,
    a pair at ``|z| = 0.99995`` next to ``z = -1`` and three damped ones.  ``||P|| ||Q||`` is
    2e4-5e4 times ``sigma_1^2``, and the eigendecomposition route loses 1e-4 to 3e-2 relative.
    Returns the realization and ``1 - rho`` (the distance of the slowest pole to the circle).
    """
    rng = np.random.default_rng(seed)
    n = 8
    U = np.linalg.qr(rng.standard_normal((n, n)))[0]
    W = np.linalg.qr(rng.standard_normal((n, n)))[0]
    V = U @ np.diag(np.logspace(0.0, 3.0, n)) @ W
    L = np.diag([1 - 3e-5, 1 - 1e-4, 0.999, 0.9, -0.5, 0.0, 0.0, 0.3])
    r, th = 0.99995, np.pi - 5e-5
    L[5:7, 5:7] = r * np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    A = V @ L @ np.linalg.inv(V)
    return A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), 3e-5


@pytest.mark.parametrize("seed", [1, 3])
def test_hsv_of_a_slow_nonnormal_realization_match_60_digit_arithmetic(seed: int) -> None:
    A, B, C, gap = _slow_nonnormal(seed)
    ref = _mp_hsv(A, B, C)  # exact for the floating-point A, B, C
    ours = hankel_singular_values(control.ss(A, B, C, np.zeros((2, 2)), TS))
    # first-order bound: rounding moves the eigenvalues of A by about cond(V) n eps ||A|| (n eps
    # is the pessimistic sum of the per-operation errors), and the slow mode's Gramian entries
    # relatively by that over 1 - rho
    cond_v, n = 1e3, 8
    rtol = cond_v * n * EPS * np.linalg.norm(A, 2) / gap
    assert rtol < 1e-4  # meaningful: the Lyapunov route misses by 1.3e-3 and 3e-2 here
    assert np.all(np.abs(ours - ref) <= rtol * ref)


def test_factors_reproduce_scipy_lyapunov_on_a_well_conditioned_system() -> None:
    rng = np.random.default_rng(5)
    A = rng.standard_normal((8, 8))
    A *= 0.8 / max(abs(np.linalg.eigvals(A)))
    B, C = rng.standard_normal((8, 3)), rng.standard_normal((2, 8))
    Lc, Lo = gramian_factors(control.ss(A, B, C, np.zeros((2, 3)), TS))
    P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
    Q = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    # both solvers are backward stable; the Lyapunov operator's condition here is below 1e2
    assert np.linalg.norm(Lc @ Lc.T - P) <= 1e4 * EPS * np.linalg.norm(P)
    assert np.linalg.norm(Lo @ Lo.T - Q) <= 1e4 * EPS * np.linalg.norm(Q)


def test_continuous_factors_are_the_continuous_gramians() -> None:
    # the bilinear map with the sqrt(2a) scaling leaves both Gramians unchanged
    rng = np.random.default_rng(7)
    A = rng.standard_normal((6, 6))
    A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(6)
    B, C = rng.standard_normal((6, 2)), rng.standard_normal((3, 6))
    Lc, Lo = gramian_factors(control.ss(A, B, C, np.zeros((3, 2))))
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Q = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    cond = np.linalg.cond(A)
    assert np.linalg.norm(Lc @ Lc.T - P) <= 1e3 * cond * EPS * np.linalg.norm(P)
    assert np.linalg.norm(Lo @ Lo.T - Q) <= 1e3 * cond * EPS * np.linalg.norm(Q)


@settings(max_examples=15, deadline=None)
@given(a=st.floats(0.1, 100.0), seed=st.integers(0, 2**16))
def test_bilinear_map_leaves_the_factors_gramians_unchanged(a: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((4, 4))
    A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(4)
    B, C = rng.standard_normal((4, 1)), rng.standard_normal((1, 4))
    Ad, Bd, Cd, _ = c2d_matrices(A, B, C, np.zeros((1, 1)), a)
    Pc = gramian_factors(control.ss(A, B, C, 0.0))[0]
    Pd = gramian_factors(control.ss(Ad, Bd, Cd, 0.0, TS))[0]
    # Ad's eigenvalues lie within 1 - O(min(|lambda|, a)/max) of the unit circle; cond(aI - A)
    # bounds the map's rounding
    cond = np.linalg.cond(a * np.eye(4) - A)
    assert np.linalg.norm(Pc @ Pc.T - Pd @ Pd.T) <= 1e4 * cond * EPS * np.linalg.norm(Pc) ** 2


def test_first_order_closed_form() -> None:
    # G = b/(s + a): P = b^2/(2a), Q = 1/(2a), sigma = |b|/(2a); discrete b/(z - p):
    # P = b^2/(1 - p^2), Q = 1/(1 - p^2), sigma = |b|/(1 - p^2)
    assert hankel_singular_values(control.ss(-2.0, 3.0, 1.0, 0.0))[0] == pytest.approx(0.75, rel=1e-13)
    assert hankel_singular_values(control.ss(0.5, 3.0, 1.0, 0.0, TS))[0] == pytest.approx(4.0, rel=1e-13)


def test_unstable_system_is_refused() -> None:
    with pytest.raises(AssumptionError, match="stable"):
        gramian_factors(control.ss(1.01, 1.0, 1.0, 0.0, TS))


def test_a_stable_but_overflowing_transient_is_refused_with_a_message() -> None:
    """``A = 0.99 I + c N`` (``N`` the 8x8 shift, ``c = 1e50``) is stable (every eigenvalue
    0.99), but ``A^k`` holds ``C(k, 7) 0.99^(k-7) c^7 > 1e308`` for ``k >= 7``: the squared
    Smith iteration overflows, and must say so instead of failing in LAPACK's SVD."""
    n = 8
    A = 0.99 * np.eye(n) + 1e50 * np.eye(n, k=1)
    sys = control.ss(A, np.ones((n, 1)), np.ones((1, n)), np.zeros((1, 1)), 1.0)
    with pytest.raises(AssumptionError, match="overflowed"):
        gramian_factors(sys)


def _non_normal(log_cond: float, seed: int) -> control.StateSpace:
    """``A = V T V^-1``, poles ``0.99997, 0.9999, 0.999 e^(+-0.06jk)``, ``cond(V) = 10^log_cond``."""
    rng = np.random.default_rng(seed)
    n = 12
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    W, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V = U @ np.diag(np.logspace(0, -log_cond, n)) @ W.T
    T = np.zeros((n, n))
    T[0, 0], T[1, 1] = 0.99997, 0.9999
    for i in range(5):
        lam = 0.999 * np.exp(0.06j * (i + 1))
        k = 2 + 2 * i
        T[k:k + 2, k:k + 2] = [[lam.real, lam.imag], [-lam.imag, lam.real]]
    A = V @ T @ np.linalg.inv(V)
    return control.ss(A, rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.zeros((1, 1)), TS)


def test_a_non_normal_factor_whose_computed_powers_diverge_is_refused() -> None:
    """The shape of the seed-2011 coprime factor (docs in ``inferctl.lti.smith``), with
    ``cond(V) = 1e6``: in exact arithmetic ``||A^(2^20)|| <= cond(V) 0.99997^(2^20) < 1e-6``,
    but the computed squares pass 1e100 (or overflow; how far depends on the kernel's rounding,
    measured under the default, Sandybridge, Haswell and Prescott kernels), so the squared
    Smith sum is not the Gramian.  Reference: the refusal, with the one-line message, for both
    seeds of the family (1 and 2); no factor is returned."""
    for seed in (1, 2):
        sys = _non_normal(6.0, seed)
        Aj = np.asarray(sys.A).copy()
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(20):
                Aj = Aj @ Aj
            size = float(np.max(np.abs(Aj)))
        assert not size < 1e100
        with pytest.raises(AssumptionError, match="too non-normal for its Gramians"):
            gramian_factors(sys)


def test_a_mildly_non_normal_factor_keeps_a_small_backward_error() -> None:
    """``cond(V) = 10^4.5`` of the same family: the squaring works; reference: the backward
    error of both factors is at most ``BACKWARD_TOL`` (measured 2e-14 to 1e-12)."""
    sys = _non_normal(4.5, 0)
    A, B, C = (np.asarray(x) for x in (sys.A, sys.B, sys.C))
    Lc, Lo = gramian_factors(sys)
    assert smith._backward_error(A, B, Lc @ Lc.T) <= smith.BACKWARD_TOL
    assert smith._backward_error(A.T, C.T, Lo @ Lo.T) <= smith.BACKWARD_TOL
