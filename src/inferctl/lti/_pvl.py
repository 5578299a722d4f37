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
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["HAVE_NUMBA", "hessenberg_eigvals", "pvl_reduce"]

try:
    import llvmlite.binding as _llvm
    from llvmlite import ir as _ir
    from numba import njit, types
    from numba.core import cgutils
    from numba.extending import get_cython_function_address, intrinsic

    # BLAS level 2 from scipy's LAPACK/BLAS (the library numpy/scipy already use), called by
    # symbol name so that the compiled kernel can be cached on disk.
    for _name in ("dgemv", "dger"):
        _llvm.add_symbol(f"inferctl_{_name}", get_cython_function_address("scipy.linalg.cython_blas", _name))
    _llvm.add_symbol("inferctl_dhseqr", get_cython_function_address("scipy.linalg.cython_lapack", "dhseqr"))
    HAVE_NUMBA = True
except (ImportError, ValueError, AttributeError):  # pragma: no cover - only without numba/BLAS
    HAVE_NUMBA = False

    def njit(*_args: object, **_kwargs: object) -> Callable:  # type: ignore[no-redef]
        """Stand-in decorator: return the function unchanged."""

        def wrap(f: Callable) -> Callable:
            return f

        return wrap

    def intrinsic(f: Callable) -> Callable:  # type: ignore[no-redef]
        """Stand-in decorator: return the function unchanged."""
        return f


def _codegen(symbol: str, nargs: int) -> Callable:
    """LLVM code calling a Fortran BLAS routine whose arguments are all pointers (given as ints)."""

    def codegen(context: Any, builder: Any, signature: Any, args: list) -> None:
        ptr = _ir.IntType(8).as_pointer()
        fn = cgutils.get_or_insert_function(builder.module, _ir.FunctionType(_ir.VoidType(), [ptr] * nargs),
                                            symbol)
        builder.call(fn, [builder.inttoptr(a, ptr) for a in args])

    return codegen


@intrinsic
def _blas_dgemv(typingctx, a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10):  # noqa: ANN001, ANN202
    """Typed call of Fortran ``dgemv`` (all 11 arguments are addresses)."""
    return types.void(a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10), _codegen("inferctl_dgemv", 11)


@intrinsic
def _blas_dger(typingctx, a0, a1, a2, a3, a4, a5, a6, a7, a8):  # noqa: ANN001, ANN202
    """Typed call of Fortran ``dger`` (all 9 arguments are addresses)."""
    return types.void(a0, a1, a2, a3, a4, a5, a6, a7, a8), _codegen("inferctl_dger", 9)


@intrinsic
def _lapack_dhseqr(typingctx, a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13):  # noqa: ANN001, ANN202
    """Typed call of Fortran ``dhseqr`` (all 14 arguments are addresses)."""
    return (types.void(a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13),
            _codegen("inferctl_dhseqr", 14))


@njit(cache=True)
def hessenberg_eigvals(Mt: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Eigenvalues of an upper Hessenberg ``M`` by LAPACK ``dhseqr`` (no balancing, no reduction).

    Parameters
    ----------
    Mt : ndarray, shape (n, n), C-contiguous
        ``M^T`` (row-major ``M^T`` is column-major ``M``); overwritten.

    Returns
    -------
    tuple
        ``(real parts, imaginary parts, info)``; ``info != 0``: the QR iteration failed.
    """
    n = Mt.shape[0]
    ib = np.zeros(8, dtype=np.int32)
    ib[0] = n
    ib[1] = 1
    ib[2] = n
    ib[3] = n  # ldh
    ib[4] = 1  # ldz
    ib[5] = -1  # lwork: query
    ch = np.zeros(2, dtype=np.uint8)
    ch[0] = 69  # "E": eigenvalues only
    ch[1] = 78  # "N": no Schur vectors
    wr = np.zeros(n)
    wi = np.zeros(n)
    z = np.zeros(1)
    work = np.zeros(max(1, 11 * n))
    p = ib.ctypes.data
    c = ch.ctypes.data
    _lapack_dhseqr(c, c + 1, p, p + 4, p + 8, Mt.ctypes.data, p + 12, wr.ctypes.data,  # type: ignore[call-arg]
                   wi.ctypes.data, z.ctypes.data, p + 16, work.ctypes.data, p + 20, p + 24)
    need = int(work[0])
    if need > work.shape[0]:
        work = np.zeros(need)
    ib[5] = work.shape[0]
    _lapack_dhseqr(c, c + 1, p, p + 4, p + 8, Mt.ctypes.data, p + 12, wr.ctypes.data,
                   wi.ctypes.data, z.ctypes.data, p + 16, work.ctypes.data, p + 20, p + 24)
    return wr, wi, int(ib[6])


@njit(cache=True)
def _gemv(trans: int, m: int, n: int, alpha: float, a: int, lda: int, x: NDArray[np.float64],
          y: NDArray[np.float64], ib: NDArray[np.int32], db: NDArray[np.float64]) -> None:
    """Compute ``y = alpha op(A) x``, ``A`` column-major ``m x n`` at address ``a``, leading dim ``lda``."""
    ib[0] = m
    ib[1] = n
    ib[2] = lda
    ib[3] = 1
    ib[4] = trans
    db[0] = alpha
    db[1] = 0.0
    p = ib.ctypes.data
    d = db.ctypes.data
    _blas_dgemv(p + 16, p, p + 4, d, a, p + 8, x.ctypes.data, p + 12, d + 8,  # type: ignore[call-arg]
                y.ctypes.data, p + 12)


@njit(cache=True)
def _ger(m: int, n: int, alpha: float, x: NDArray[np.float64], y: NDArray[np.float64], a: int, lda: int,
         ib: NDArray[np.int32], db: NDArray[np.float64]) -> None:
    """Update ``A += alpha x y^T`` for the column-major ``m x n`` matrix at address ``a``."""
    ib[0] = m
    ib[1] = n
    ib[2] = lda
    ib[3] = 1
    db[0] = alpha
    p = ib.ctypes.data
    _blas_dger(p, p + 4, db.ctypes.data, x.ctypes.data, p + 12,  # type: ignore[call-arg]
               y.ctypes.data, p + 12, a, p + 8)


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


_N_CHAR = 78  # ord("N")
_T_CHAR = 84  # ord("T")


@njit(cache=True)
def _reflect_general(X: NDArray[np.float64], lo: int, v: NDArray[np.float64], tau: float, c0: int,
                     w: NDArray[np.float64], ib: NDArray[np.int32], db: NDArray[np.float64]) -> None:
    """``X <- P X P`` for a general ``X``; ``P`` acts on indices ``lo..``; rows ``lo..`` from column ``c0``.

    Row-major ``X[i, j]`` is the column-major matrix ``X^T``: the left product is a ``gemv`` with
    ``"N"`` on ``X^T``, the right one with ``"T"``.
    """
    L = v.shape[0]
    N = X.shape[1]
    base = X.ctypes.data
    a = base + 8 * (lo * N + c0)  # X[lo:, c0:]
    _gemv(_N_CHAR, N - c0, L, 1.0, a, N, v, w, ib, db)  # w = v^T X[lo:, c0:]
    _ger(N - c0, L, -tau, w, v, a, N, ib, db)  # X[lo:, c0:] -= tau v w^T
    a = base + 8 * lo  # X[0:, lo:]
    _gemv(_T_CHAR, L, X.shape[0], 1.0, a, N, v, w, ib, db)  # w = X[:, lo:] v
    _ger(L, X.shape[0], -tau, v, w, a, N, ib, db)  # X[:, lo:] -= tau w v^T


@njit(cache=True)
def _reflect_skew(X: NDArray[np.float64], lo: int, v: NDArray[np.float64], tau: float, r0: int,
                  u: NDArray[np.float64], ib: NDArray[np.int32], db: NDArray[np.float64]) -> None:
    """``X <- P X P = X + v u^T - u v^T``, ``u = tau X v``, for a skew ``X`` supported on ``[r0:, r0:]``."""
    L = v.shape[0]
    N = X.shape[0]
    base = X.ctypes.data
    a = base + 8 * (r0 * N + lo)  # X[r0:, lo:]
    _gemv(_T_CHAR, L, N - r0, tau, a, N, v, u, ib, db)  # u = tau X[r0:, lo:] v
    _ger(N - r0, L, 1.0, u, v, base + 8 * (lo * N + r0), N, ib, db)  # X[lo:, r0:] += v u^T
    _ger(L, N - r0, -1.0, v, u, a, N, ib, db)  # X[r0:, lo:] -= u v^T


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
    w = np.zeros(n)
    ib = np.zeros(8, dtype=np.int32)
    db = np.zeros(4)
    for k in range(n - 1):
        lo = k + 1
        if n - lo > 1:  # 1. zero Q[k+2:, k] with diag(P, P)
            v, tau = _householder(Q[lo:, k].copy())
            if tau != 0.0:
                _reflect_general(M, lo, v, tau, k, w, ib, db)
                _reflect_skew(G, lo, v, tau, 0, w, ib, db)
                _reflect_skew(Q, lo, v, tau, k, w, ib, db)
        a = M[lo, k]  # 2. zero Q[k+1, k] against M[k+1, k] (symplectic Givens)
        b = Q[lo, k]
        if b != 0.0:
            h = np.hypot(a, b)
            _symplectic_givens(M, G, Q, lo, a / h, -b / h)
        if n - lo > 1:  # 3. zero M[k+2:, k] with diag(P, P)
            v, tau = _householder(M[lo:, k].copy())
            if tau != 0.0:
                _reflect_general(M, lo, v, tau, k, w, ib, db)
                _reflect_skew(G, lo, v, tau, 0, w, ib, db)
                _reflect_skew(Q, lo, v, tau, k, w, ib, db)
