"""Eigenvalues of a real Hamiltonian matrix by Van Loan's square-reduced method.

A Hamiltonian matrix ``H = [[A, G], [Q, -A^T]]`` (``G``, ``Q`` symmetric) has eigenvalues in
pairs ``(lambda, -lambda)``.  Its square ``W = H^2`` is skew-Hamiltonian, and an orthogonal
symplectic similarity (the PVL reduction, :mod:`inferctl.lti._pvl`) brings ``W`` to block upper
triangular form with an ``n x n`` upper Hessenberg block ``M'``; then
``eig(H) = +-sqrt(eig(M'))`` (Van Loan 1984).  The QR iteration runs on an ``n x n`` matrix
instead of ``2n x 2n`` (about 8 times fewer flops), and a real eigenvalue ``mu < 0`` of ``M'`` -
an imaginary-axis pair ``+-j sqrt(-mu)`` of ``H`` - stays exactly real under rounding, which is
what the level-set test of the H-infinity norm (thesis Thm 3.1) needs.  The price is accuracy
for eigenvalues much smaller than ``||H||``: their error is about ``eps ||H||^2 / |lambda|``
instead of ``eps ||H||`` (see ``docs/norms.md``).

Without numba the reduction would run as slow Python; :func:`hamiltonian_eigvals` then uses
LAPACK on the full ``2n x 2n`` matrix (same results to rounding).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import ShapeError
from inferctl.lti._pvl import HAVE_NUMBA, hessenberg_eigvals, pvl_reduce

__all__ = ["hamiltonian_eigvals", "square_reduced_eigvals"]

Array = NDArray[np.float64]


def _check_blocks(A: Array, G: Array, Q: Array) -> int:
    n = A.shape[0]
    if A.shape != (n, n) or G.shape != (n, n) or Q.shape != (n, n):
        raise ShapeError(f"Hamiltonian blocks must be n x n, got A {A.shape}, G {G.shape}, Q {Q.shape}")
    return n


def square_reduced_eigvals(A: Array, G: Array, Q: Array) -> NDArray[np.complex128]:
    """Eigenvalues ``mu`` of ``H^2`` (each once) for ``H = [[A, G], [Q, -A^T]]``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Upper-left block of ``H``.
    G, Q : ndarray, shape (n, n)
        Symmetric off-diagonal blocks of ``H`` (upper right, lower left).

    Returns
    -------
    ndarray of complex, shape (n,)
        ``mu_i = lambda_i^2``; the eigenvalues of ``H`` are ``+-sqrt(mu_i)``.  A real negative
        ``mu`` is an imaginary-axis pair ``+-j sqrt(-mu)``.

    Raises
    ------
    ShapeError
        If the blocks are not all ``n x n``.
    """
    n = _check_blocks(A, G, Q)
    if n == 0:
        return np.zeros(0, dtype=complex)
    scale = max(float(np.max(np.sum(np.abs(A), axis=1) + np.sum(np.abs(G), axis=1))),
                float(np.max(np.sum(np.abs(Q), axis=1) + np.sum(np.abs(A), axis=0))), 1e-300)
    a, g, q = A / scale, G / scale, Q / scale
    if not HAVE_NUMBA:  # pragma: no cover - exercised only without numba
        H = np.block([[a, g], [q, -a.T]])
        lam = np.linalg.eigvals(H)
        lam = lam[np.argsort(-lam.real, kind="stable")][:n]
        return np.asarray(lam * lam * scale * scale, dtype=complex)
    # blocks of W = H^2 = [[a^2 + g q, a g - g a^T], [q a - a^T q, (a^2 + g q)^T]]
    M = np.ascontiguousarray(a @ a + g @ q)
    ag = a @ g
    qa = q @ a
    Gw = np.ascontiguousarray(ag - ag.T)
    Qw = np.ascontiguousarray(qa - qa.T)
    pvl_reduce(M, Gw, Qw)
    wr, wi, info = hessenberg_eigvals(np.ascontiguousarray(np.triu(M, -1).T))
    mu = wr + 1j * wi if info == 0 else np.linalg.eigvals(M)
    return np.asarray(mu * (scale * scale), dtype=complex)


def hamiltonian_eigvals(A: Array, G: Array, Q: Array) -> NDArray[np.complex128]:
    """Return the ``n`` eigenvalues with ``Re >= 0`` of the Hamiltonian ``H = [[A, G], [Q, -A^T]]``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Upper-left block.
    G, Q : ndarray, shape (n, n)
        Symmetric upper-right and lower-left blocks.

    Returns
    -------
    ndarray of complex, shape (n,)
        ``lambda_i = sqrt(mu_i)`` (principal branch) for ``mu`` from
        :func:`square_reduced_eigvals`; the spectrum of ``H`` is ``{lambda_i, -lambda_i}``.
        With the compiled reduction, imaginary-axis eigenvalues come out with real part exactly ``0``.

    Raises
    ------
    ShapeError
        If the blocks are not all ``n x n``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[-1.0]]); G = np.array([[1.0]]); Q = np.array([[-3.0]])
    >>> lam = hamiltonian_eigvals(A, G, Q)   # H = [[-1, 1], [-3, 1]], eigenvalues +-j sqrt(2)
    >>> bool(np.allclose(lam, 1j * np.sqrt(2.0)))
    True
    """
    mu = square_reduced_eigvals(A, G, Q)
    return np.asarray(np.sqrt(mu), dtype=complex)
