"""Least squares by Cholesky-QR, for the tall-skinny regressions of the fit (Sec. 4.4).

Only matrix products and small factorizations: tall-skinny LAPACK QR/SVD is very slow under
multithreaded OpenBLAS on small machines, matrix products are not.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["cholqr", "scaled_lstsq"]


def cholqr(A: NDArray) -> tuple[NDArray, NDArray]:
    """Thin QR by (shifted) Cholesky-QR, repeated until orthogonal (CholQR2/3).

    Only matrix products and small factorizations: tall-skinny LAPACK QR/SVD is very slow
    under multithreaded OpenBLAS on small machines, matrix products are not.  Shifted
    CholQR3 (Fukaya et al., 2020) is as accurate as Householder QR for condition numbers up
    to about ``1/eps``.

    Parameters
    ----------
    A : ndarray, shape (m, p)
        Tall matrix.

    Returns
    -------
    Q : ndarray, shape (m, p)
        Orthonormal columns.
    R : ndarray, shape (p, p)
        Upper triangular, ``A = Q R``.

    Raises
    ------
    numpy.linalg.LinAlgError
        If even the shifted factorization fails (rank deficient beyond repair).
    """
    m, p = A.shape
    Q = A
    R = np.eye(p)
    n_pass = 2
    k = 0
    while k < n_pass:
        G = Q.T @ Q
        try:
            Lc = np.linalg.cholesky(G)
        except np.linalg.LinAlgError:
            if k >= 3:
                raise
            shift = 11.0 * (m * p + p * (p + 1)) * np.finfo(float).eps * np.trace(G)
            Lc = np.linalg.cholesky(G + shift * np.eye(p))
            n_pass = 3 + k
        Q = Q @ np.linalg.inv(Lc.T)
        R = Lc.T @ R
        k += 1
    return Q, R


def scaled_lstsq(A: NDArray, b: NDArray) -> tuple[NDArray, float]:
    """Least squares with column scaling via Cholesky-QR.

    Parameters
    ----------
    A : ndarray, shape (m, p)
        Regression matrix.
    b : ndarray, shape (m,)
        Right-hand side.

    Returns
    -------
    x : ndarray, shape (p,)
        Solution (minimum norm if rank deficient beyond repair).
    cond : float
        Condition number of the column-scaled ``A``.
    """
    cn = np.linalg.norm(A, axis=0)
    cn[cn == 0] = 1.0
    try:
        Q, R = cholqr(A / cn)
        x = np.linalg.solve(R, Q.T @ b)
        sv = np.linalg.svd(R, compute_uv=False)
    except np.linalg.LinAlgError:  # rank deficient beyond repair: minimum-norm solution
        x, *_, sv = np.linalg.lstsq(A / cn, b, rcond=None)
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    return x / cn, cond
