r"""Weighted one-centre problem ``min_x max_i wt_i |x - p_i|`` over complex ``x``, exactly.

Used by the GSSV (:mod:`inferctl.validate.ssv`): when the feasible perturbations of the
validation test form a complex line, ``1 / mu`` is a weighted one-centre problem of the points
where each block's cost vanishes.  The optimum has one, two or three active terms, so it is one
of finitely many candidates (vectorized over frequencies).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["min_weighted_max"]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]


def _triple_points(p: CArray, wt: FArray, i: int, j: int, k: int) -> list[CArray]:
    """Points where ``wt_i |x - p_i| = wt_j |x - p_j| = wt_k |x - p_k|`` (two, NaN where none)."""
    def coeffs(a: int, b: int) -> tuple[FArray, CArray, FArray]:
        # wa^2 |x - pa|^2 - wb^2 |x - pb|^2 = A |x|^2 - 2 Re(conj(B) x) + C
        A = wt[:, a] ** 2 - wt[:, b] ** 2
        B = wt[:, a] ** 2 * p[:, a] - wt[:, b] ** 2 * p[:, b]
        C = wt[:, a] ** 2 * np.abs(p[:, a]) ** 2 - wt[:, b] ** 2 * np.abs(p[:, b]) ** 2
        return A, B, C

    A1, B1, C1 = coeffs(i, j)
    A2, B2, C2 = coeffs(i, k)
    # eliminate |x|^2: A2 (eq1) - A1 (eq2) is a line  -2 Re(conj(L) x) + c = 0
    L = A2 * B1 - A1 * B2
    c = A2 * C1 - A1 * C2
    nl = np.abs(L)
    ok = nl > 1e-300
    Ls = np.where(ok, L, 1.0)
    x0 = Ls * c / (2 * np.where(ok, nl, 1.0) ** 2)  # a point of the line
    d = 1j * Ls / np.where(ok, nl, 1.0)  # its direction
    # on x = x0 + s d, eq1 (or eq2 if A1 ~ 0) is quadratic in s
    use2 = np.abs(A1) < np.abs(A2)
    A = np.where(use2, A2, A1)
    B = np.where(use2, B2, B1)
    C = np.where(use2, C2, C1)
    qa = A
    qb = 2 * A * np.real(np.conj(x0) * d) - 2 * np.real(np.conj(B) * d)
    qc = A * np.abs(x0) ** 2 - 2 * np.real(np.conj(B) * x0) + C
    out = []
    lin = np.abs(qa) <= 1e-14 * (np.abs(qb) + np.abs(qc) + 1e-300)
    disc = qb**2 - 4 * qa * qc
    for sgn in (1.0, -1.0):
        with np.errstate(divide="ignore", invalid="ignore"):
            s_quad = (-qb + sgn * np.sqrt(np.maximum(disc, 0.0))) / (2 * np.where(lin, 1.0, qa))
            s_lin = -qc / np.where(np.abs(qb) > 0, qb, np.nan)
        s = np.where(lin, s_lin, np.where(disc >= 0, s_quad, np.nan))
        out.append(np.where(ok, x0 + s * d, np.nan + 0j))
    return out


def min_weighted_max(p: CArray, wt: FArray) -> tuple[FArray, CArray]:
    """``min_x max_i wt_i |x - p_i|`` over complex ``x`` (weighted one-centre), exactly.

    The optimum has one, two or three active terms: it is a point ``p_i``, the weighted point
    ``p_i + wt_j / (wt_i + wt_j) (p_j - p_i)`` of a pair, or an equal-distance point of a
    triple; all candidates are evaluated and the best is returned.

    Parameters
    ----------
    p : ndarray, shape (F, k)
        Points.
    wt : ndarray, shape (F, k)
        Non-negative weights (zero weight: the term is ignored).

    Returns
    -------
    value : ndarray, shape (F,)
    argmin : ndarray, shape (F,)
    """
    F, k = p.shape
    cands = [p[:, i] for i in range(k)]
    for i in range(k):
        for j in range(i + 1, k):
            s = wt[:, i] + wt[:, j]
            cands.append(np.where(s > 0, p[:, i] + wt[:, j] / np.where(s > 0, s, 1.0)
                                  * (p[:, j] - p[:, i]), p[:, i]))
            for m in range(j + 1, k):
                cands.extend(_triple_points(p, wt, i, j, m))
    X = np.stack(cands, axis=1)  # (F, n_cand)
    val = np.max(wt[:, None, :] * np.abs(X[:, :, None] - p[:, None, :]), axis=2)
    val = np.where(np.isfinite(val), val, np.inf)
    best = np.argmin(val, axis=1)
    rows = np.arange(F)
    return val[rows, best], X[rows, best]
