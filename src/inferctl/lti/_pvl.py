"""Compiled kernel: Paige-Van Loan (PVL) reduction of a skew-Hamiltonian matrix.

A real ``2n x 2n`` matrix ``W = [[M, G], [Q, M^T]]`` with skew-symmetric ``G`` and ``Q`` is
skew-Hamiltonian.  Orthogonal symplectic similarities (``diag(P, P)`` with a Householder ``P``,
and Givens rotations coupling coordinate ``j`` with ``n + j``) keep that structure.  The loop
below chooses them column by column (Van Loan 1984, Sec. 3; Benner, Kressner & Mehrmann 2005,
Alg. 3) so that ``Q`` becomes zero and ``M`` upper Hessenberg::

    U^T W U = [[M', G'], [0, M'^T]],   M' upper Hessenberg,

whence ``eig(W) = eig(M')`` (each twice).  Only the blocks ``M``, ``G``, ``Q`` are stored; the
skew symmetry of ``G`` and ``Q`` turns each two-sided Householder update into a rank-2 update
(``P X P = X + tau (v u^T - u v^T)``, ``u = X v``), and the zero pattern already created is
skipped.  The same body runs compiled with numba or, without numba, as plain Python (correct
but slow: callers use LAPACK on the full matrix instead, see :data:`HAVE_NUMBA`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["HAVE_NUMBA", "pvl_reduce"]

try:
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def njit(*_args: object, **_kwargs: object) -> Callable:  # type: ignore[no-redef]
        """Stand-in decorator: return the function unchanged."""

        def wrap(f: Callable) -> Callable:
            return f

        return wrap


@njit(cache=True)
def _householder(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Return ``(v, tau)`` with ``v[0] = 1`` and ``(I - tau v v^T) x`` a multiple of ``e_1``."""
    n = x.shape[0]
    v = x.copy()
    sigma = 0.0
    for i in range(1, n):
        sigma += x[i] * x[i]
    v[0] = 1.0
    if sigma == 0.0:
        return v, 0.0
    mu = np.sqrt(x[0] * x[0] + sigma)
    beta = -mu if x[0] >= 0.0 else mu
    v0 = x[0] - beta
    for i in range(1, n):
        v[i] = x[i] / v0
    return v, (beta - x[0]) / beta


@njit(cache=True, fastmath=True)
def _reflect_general(X: NDArray[np.float64], lo: int, v: NDArray[np.float64], tau: float, c0: int) -> None:
    """``X <- P X P`` for a general ``X``; ``P`` acts on indices ``lo..``; rows ``lo..`` from column ``c0``."""
    L = v.shape[0]
    N = X.shape[1]
    w = np.zeros(N)
    for i in range(L):
        vi = v[i]
        for j in range(c0, N):
            w[j] += vi * X[lo + i, j]
    for i in range(L):
        t = tau * v[i]
        for j in range(c0, N):
            X[lo + i, j] -= t * w[j]
    for i in range(X.shape[0]):
        s = 0.0
        for j in range(L):
            s += X[i, lo + j] * v[j]
        s *= tau
        for j in range(L):
            X[i, lo + j] -= s * v[j]


@njit(cache=True, fastmath=True)
def _reflect_skew(X: NDArray[np.float64], lo: int, v: NDArray[np.float64], tau: float, r0: int) -> None:
    """``X <- P X P`` for a skew-symmetric ``X`` supported on ``[r0:, r0:]`` (rank-2 update)."""
    L = v.shape[0]
    N = X.shape[0]
    u = np.zeros(N)
    for i in range(r0, N):
        s = 0.0
        for j in range(L):
            s += X[i, lo + j] * v[j]
        u[i] = tau * s
    for i in range(L):
        vi = v[i]
        for j in range(r0, N):
            X[lo + i, j] += vi * u[j]
    for i in range(r0, N):
        ui = u[i]
        for j in range(L):
            X[i, lo + j] -= ui * v[j]


@njit(cache=True)
def _symplectic_givens(
    M: NDArray[np.float64], G: NDArray[np.float64], Q: NDArray[np.float64], j: int, c: float, s: float
) -> None:
    """Similarity with the rotation ``[[c, s], [-s, c]]`` in the coordinates ``(j, n + j)``."""
    n = M.shape[0]
    r1 = np.empty(2 * n)
    r2 = np.empty(2 * n)
    for i in range(n):  # rows j and n+j of W: [M_j., G_j.] and [Q_j., (M^T)_j.]
        a1 = M[j, i]
        a2 = Q[j, i]
        r1[i] = c * a1 - s * a2
        r2[i] = s * a1 + c * a2
        b1 = G[j, i]
        b2 = M[i, j]
        r1[n + i] = c * b1 - s * b2
        r2[n + i] = s * b1 + c * b2
    c1 = np.empty(2 * n)
    c2 = np.empty(2 * n)
    for i in range(n):  # columns j and n+j of W: [M_.j; Q_.j] and [G_.j; (M^T)_.j]
        c1[i] = M[i, j]
        c1[n + i] = Q[i, j]
        c2[i] = G[i, j]
        c2[n + i] = M[j, i]
    c1[j] = r1[j]
    c1[n + j] = r2[j]
    c2[j] = r1[n + j]
    c2[n + j] = r2[n + j]
    for i in range(2 * n):
        a = c1[i]
        b = c2[i]
        c1[i] = c * a - s * b
        c2[i] = s * a + c * b
    r1[j] = c1[j]
    r2[j] = c1[n + j]
    r1[n + j] = c2[j]
    for i in range(n):
        M[j, i] = r1[i]
        G[j, i] = r1[n + i]
        Q[j, i] = r2[i]
    for i in range(n):
        M[i, j] = c1[i]
        Q[i, j] = c1[n + i]
        G[i, j] = c2[i]


@njit(cache=True)
def pvl_reduce(M: NDArray[np.float64], G: NDArray[np.float64], Q: NDArray[np.float64]) -> None:
    """Reduce ``W = [[M, G], [Q, M^T]]`` in place so that ``Q = 0`` and ``M`` is upper Hessenberg.

    Parameters
    ----------
    M, G, Q : ndarray, shape (n, n), C-contiguous float64
        Blocks of the skew-Hamiltonian matrix (``G``, ``Q`` skew-symmetric); overwritten.

    Returns
    -------
    None
        ``M`` holds the Hessenberg block whose eigenvalues are those of ``W``.
    """
    n = M.shape[0]
    for k in range(n - 1):
        lo = k + 1
        if n - lo > 1:  # 1. zero Q[k+2:, k] with diag(P, P)
            v, tau = _householder(Q[lo:, k].copy())
            if tau != 0.0:
                _reflect_general(M, lo, v, tau, k)
                _reflect_skew(G, lo, v, tau, 0)
                _reflect_skew(Q, lo, v, tau, k)
        a = M[lo, k]  # 2. zero Q[k+1, k] against M[k+1, k] (symplectic Givens)
        b = Q[lo, k]
        if b != 0.0:
            h = np.hypot(a, b)
            _symplectic_givens(M, G, Q, lo, a / h, -b / h)
        if n - lo > 1:  # 3. zero M[k+2:, k] with diag(P, P)
            v, tau = _householder(M[lo:, k].copy())
            if tau != 0.0:
                _reflect_general(M, lo, v, tau, k)
                _reflect_skew(G, lo, v, tau, 0)
                _reflect_skew(Q, lo, v, tau, k)
