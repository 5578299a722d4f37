"""Gramian factors ``P = Lc Lc^T``, ``Q = Lo Lo^T`` computed as factors, and Hankel singular values.

Why factors.  The square-root balanced truncation needs ``P`` and ``Q`` only through their
factors, and the Hankel singular values are the singular values of ``Lo^T Lc``.  Solving the
Lyapunov equations for ``P`` and ``Q`` and factoring afterwards (eigendecomposition of each)
gives every eigenvalue of ``P`` an absolute error of about ``eps ||P||``; a Hankel singular value
then carries an absolute error of about ``sqrt(eps ||P|| ||Q||)``.  For the D-K controllers'
coprime factors (poles at ``|z| = 0.99997``, ``||P|| = 1.8e7``, ``||Q|| = 58``) that is ``5e-4``:
every value below it was decided by rounding, and on the same controller the default and the
Sandybridge OpenBLAS kernels gave values differing by up to 2.8x at the 24th (issue 16).  A
factor computed directly has an absolute error of about ``eps ||Lc||`` instead, so the Hankel
singular values are accurate to about ``eps ||Lc|| ||Lo||`` (``1e-12`` there; the same two
kernels agree to ``3.5e-10`` relative down to ``3e-5``).

How.  Discrete time, the squared Smith iteration on the factor (Smith 1968; Penzl 1999,
"A cyclic low-rank Smith method"): ``P = sum_k A^k B B^T A^{kT}``, and with ``A_j = A^{2^j}``,
``Z_{j+1} = [Z_j, A_j Z_j]`` doubles the number of terms summed per step; each ``Z_j`` is
compressed by an SVD to at most ``n`` columns (exact: the column space never exceeds the state
dimension).  After ``j`` steps ``2^j`` terms are summed, so a spectral radius ``rho`` needs about
``log2(36 / (1 - rho))`` steps (21 for ``rho = 1 - 3e-5``); the iteration is bounded by
:data:`MAX_DOUBLINGS`.  Continuous time: the bilinear map ``s = a (z - 1)/(z + 1)`` with the
``sqrt(2 a)`` input/output scaling of :func:`inferctl.lti.bilinear.c2d_matrices` leaves both
Gramians unchanged (a property of this scaled map, checked in
``tests/lti/test_smith.py``), so the discrete iteration serves both.  Uses no SLICOT.

When the squaring fails.  ``A^(2^j)`` is formed by repeated squaring, and each product rounds
with a relative error ``eps``.  For a stable but non-normal ``A`` (eigenvector condition
``kappa``) whose powers first grow, the rounding moves the eigenvalues of the computed power by
about ``eps kappa ||A^(2^j)||``; when that exceeds ``1 - rho^(2^j)`` the computed powers grow
without bound although ``A`` is stable (measured: a D-K controller's coprime factor on seed 2011
with the warped overbounds, ``rho = 0.99997``, ``kappa = 4.8e7``, ``||A^(2^j)||`` 1e6 at
``j = 9``, then 1e100 at ``j = 16``), or grow and come back so that the sum stops on wrong
terms.  Every factor is therefore checked by its backward error (:data:`BACKWARD_TOL`), and one
that fails, or powers that overflow, are refused with :class:`~inferctl.errors.AssumptionError`.
A fallback to the Schur method (:func:`scipy.linalg.solve_discrete_lyapunov`) was tried and not
kept: it is backward stable, but for these ``A`` the Lyapunov operator's condition is about
``kappa^2 / (1 - rho^2)``, and under some OpenBLAS kernels its ``P`` had eigenvalues down to
-23 times the largest, while a Kronecker solve's own error bound (``cond(I - A (x) A) eps``)
was above 100 %, so no accurate Gramian was available to check it against.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import AssumptionError
from inferctl.lti.bilinear import c2d_matrices
from inferctl.lti.ssops import stable_data
from inferctl.lti.timebase import Continuous

__all__ = ["BACKWARD_TOL", "MAX_DOUBLINGS", "gramian_factors", "hankel_singular_values"]

Array = NDArray[np.float64]

#: Backward error ``||A P A^T - P + B B^T|| / (||A||^2 ||P|| + ||B||^2)`` (Frobenius) accepted:
#: ``1e3`` times ``n eps`` for ``n`` up to about 500 states (the squared Smith sum's own is
#: about ``log2(terms) eps``; measured 2e-14 to 1e-11 on the family of the tests).
BACKWARD_TOL = 1e-10

#: Bound on the squared Smith doublings: ``2^64`` terms sum a spectral radius up to
#: ``1 - 2e-18``, below which the system is not stable in floating point anyway.
MAX_DOUBLINGS = 64


def _compress(Z: Array) -> Array:
    """``Z`` with the same ``Z Z^T`` to rounding, at most ``n`` columns (thin SVD)."""
    U, s, _ = np.linalg.svd(Z, full_matrices=False)
    keep = int(np.sum(s > np.finfo(float).eps * 1e-3 * s[0])) if s.size and s[0] > 0 else 0
    return np.asarray(U[:, :keep] * s[:keep])


def _overflow_error() -> AssumptionError:
    return AssumptionError(
        "stable", "the Gramian sum overflowed (||A^k|| beyond 1e308 before it decays): the "
        "system is stable but too non-normal for its Gramians in floating point")


def _backward_error(A: Array, B: Array, P: Array) -> float:
    """Return ``||A P A^T - P + B B^T|| / (||A||^2 ||P|| + ||B||^2)`` (Frobenius), ``inf`` if not finite."""
    with np.errstate(over="ignore", invalid="ignore"):
        res = float(np.linalg.norm(A @ P @ A.T - P + B @ B.T))
        scale = float(np.linalg.norm(A) ** 2 * np.linalg.norm(P) + np.linalg.norm(B) ** 2)
    return res / scale if np.isfinite(res) and np.isfinite(scale) and scale > 0 else np.inf


def _smith_factor(A: Array, B: Array) -> Array | None:
    """Factor ``Z`` of the discrete controllability Gramian, ``Z Z^T = A Z Z^T A^T + B B^T``.

    ``None`` when the computed powers ``A^(2^j)`` overflow (module docstring).
    """
    Z = _compress(B)
    Aj = A.copy()
    for _ in range(MAX_DOUBLINGS):
        with np.errstate(over="ignore", invalid="ignore"):
            W = Aj @ Z
            w_norm = np.linalg.norm(W)
        if not (np.all(np.isfinite(W)) and np.isfinite(w_norm)):
            return None  # the computed A^(2^j) grew without bound: rounding of a non-normal A
        if w_norm <= np.finfo(float).eps * np.linalg.norm(Z):
            return Z
        Z = _compress(np.hstack([Z, W]))
        with np.errstate(over="ignore", invalid="ignore"):
            Aj = Aj @ Aj
    raise AssumptionError(
        "stable", f"the Gramian sum did not converge in {MAX_DOUBLINGS} doublings (2^{MAX_DOUBLINGS}"
        " terms): a pole is on the stability boundary to rounding")


def _discrete_factor(A: Array, B: Array) -> Array:
    """Squared Smith factor, checked by its backward error (module docstring).

    Both ways the squaring fails on a non-normal ``A`` are refused: powers that overflow, and
    a sum whose backward error exceeds :data:`BACKWARD_TOL`.
    """
    Z = _smith_factor(A, B)
    if Z is None:
        raise _overflow_error()
    err = _backward_error(A, B, Z @ Z.T)
    if not err <= BACKWARD_TOL:
        raise AssumptionError(
            "stable", f"the Gramian sum has a backward error of {err:.2g} (more than "
            f"{BACKWARD_TOL:g}): the system is stable but too non-normal for its Gramians in "
            "floating point")
    return Z


def _bilinear_scale(A: Array) -> float:
    """Return a bilinear scaling ``a`` in rad/s: the geometric mean of the extreme pole moduli."""
    mag = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    mag = mag[mag > 0]
    return float(np.sqrt(mag.min() * mag.max())) if mag.size else 1.0


def gramian_factors(sys: object) -> tuple[Array, Array]:
    """Factors ``(Lc, Lo)`` of the Gramians of a stable system: ``P = Lc Lc^T``, ``Q = Lo Lo^T``.

    Continuous: ``A P + P A^T + B B^T = 0``, ``A^T Q + Q A + C^T C = 0``; discrete:
    ``A P A^T - P + B B^T = 0``, ``A^T Q A - Q + C^T C = 0``.  Computed as factors by the squared
    Smith iteration (module docstring), so small singular values of the factors keep an absolute
    error of ``eps`` times the largest instead of ``sqrt(eps)``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system, continuous (rad/s) or discrete.

    Returns
    -------
    tuple of ndarray
        ``Lc`` of shape ``(n, r_c)`` and ``Lo`` of shape ``(n, r_o)``, ``r_c, r_o <= n``.

    Raises
    ------
    AssumptionError
        ``"stable"`` if the system is not stable (the Gramians do not exist).
    """
    (A, B, C, _), st = stable_data(sys, "Gramians")
    if A.shape[0] == 0:
        return np.zeros((0, 0)), np.zeros((0, 0))
    if isinstance(st.timebase, Continuous):
        A, B, C, _ = c2d_matrices(A, B, C, np.zeros((C.shape[0], B.shape[1])), _bilinear_scale(A))
    return _discrete_factor(A, B), _discrete_factor(A.T, C.T)


def hankel_singular_values(sys: object) -> Array:
    """Hankel singular values ``sigma_i = sqrt(lambda_i(P Q))`` of a stable system, decreasing.

    The singular values of ``Lo^T Lc`` (:func:`gramian_factors`), so each is accurate to about
    ``eps ||Lc|| ||Lo||`` absolutely.  The largest is the Hankel norm ``||G||_H`` of thesis eq.
    (3.6).  Zero values are padded to the state dimension ``n``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system.

    Returns
    -------
    ndarray, shape (n,)
        Hankel singular values, largest first.
    """
    Lc, Lo = gramian_factors(sys)
    n = Lc.shape[0]
    s = np.linalg.svd(Lo.T @ Lc, compute_uv=False) if Lc.size and Lo.size else np.zeros(0)
    return np.concatenate([s, np.zeros(n - s.size)])
