"""Weighted least-squares steps of the fit: Sanathanan-Koerner and Levenberg-Marquardt (eq. (4.10)).

For fixed Lawson weights ``w`` the criterion (4.10), ``J_w = sum_k w_k sigma_k^2``, is
minimized in two steps (derivations: ``docs/identification.md``, Sec. "Weighted least
squares"):

* :func:`sk_iterations`: Sanathanan-Koerner iterations on the linearized problem
  ``sum_k w_k ||W (F_k L_k P_k - P_k)||^2 / |d_k^{prev}|^2`` (the start, Lawson iteration 1);
* :func:`lm_refine`: Levenberg-Marquardt (Gauss-Newton with damping) on the true nonlinear
  ``J_w``, steps accepted only when ``J_w`` decreases (and the guard holds).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.identify.basis import OrthonormalBasis, arnoldi_basis
from inferctl.identify.qr import cholqr, scaled_lstsq
from inferctl.identify.rational import (
    RationalProblem,
    column_block,
    model_error,
    polynomial_values,
    real_stack,
    split_coefficients,
)

__all__ = [
    "LM_LAMBDA0",
    "LM_MAX_TRIES",
    "SKStart",
    "lm_refine",
    "project_coefficients",
    "regressor_size",
    "sk_iterations",
    "sk_solve",
    "weighted_basis",
]

#: Initial Levenberg-Marquardt damping (relative to the largest squared singular value).
LM_LAMBDA0 = 1e-6
#: Damping increases tried per LM iteration before giving up.
LM_MAX_TRIES = 8


@dataclass(frozen=True, eq=False)
class SKStart:
    """Result of :func:`sk_iterations`.

    Attributes
    ----------
    basis : OrthonormalBasis
        Basis of the last SK step.
    coefs : list of ndarray
        Its coefficients.
    condition_number : float
        Condition number of the last (column-scaled) SK regression matrix.
    n_iter : int
        SK iterations run.
    """

    basis: OrthonormalBasis
    coefs: list[NDArray]
    condition_number: float
    n_iter: int


def regressor_size(prob: RationalProblem) -> NDArray:
    """Size ``g_k`` of the linearized (SK) regressor at each grid point.

    Parameters
    ----------
    prob : RationalProblem
        The problem.

    Returns
    -------
    ndarray, shape (N,)
        ``||W (F_k L_k - I)||_F^2 / R``.
    """
    R = prob.F.shape[1]
    return np.sum(
        np.abs(prob.W @ (prob.F[:, :, None] * prob.L[:, None, :] - np.eye(R)[None])) ** 2,
        axis=(1, 2),
    ) / R


def project_coefficients(basis: OrthonormalBasis, P: NDArray, degrees: Sequence[int]) -> list[NDArray]:
    """Coefficients of polynomial values in ``basis``, rescaled to the normalization.

    Parameters
    ----------
    basis : OrthonormalBasis
        Target basis (orthonormal for its weights).
    P : ndarray, shape (N, R)
        Polynomial values on the grid of ``basis``.
    degrees : sequence of int
        Degree of each polynomial.

    Returns
    -------
    list of ndarray
        Coefficients with a unit top coefficient of the denominator.
    """
    Phi, om = basis.values, basis.weights
    c = np.real(Phi.conj().T @ (om[:, None] * P))  # (n+1, R)
    coefs = [c[: d + 1, r] for r, d in enumerate(degrees)]
    lead = coefs[-1][-1]
    if lead == 0:
        lead = 1.0
    return [cf / lead for cf in coefs]


def weighted_basis(
    prob: RationalProblem, w: NDArray, gk: NDArray, d_ref: NDArray, basis_floor: float
) -> OrthonormalBasis:
    """Basis orthonormal for ``(w + floor) g / |d_ref|^2``: near-orthogonal SK/LM columns.

    Parameters
    ----------
    prob : RationalProblem
        The problem (grid and order).
    w : ndarray, shape (N,)
        Lawson weights.
    gk : ndarray, shape (N,)
        Regressor size (:func:`regressor_size`).
    d_ref : ndarray, shape (N,)
        Reference denominator values.
    basis_floor : float
        Relative floor on the weights.

    Returns
    -------
    OrthonormalBasis

    Raises
    ------
    DataError
        If the weighted grid cannot carry the basis.
    """
    om = (w + basis_floor * np.max(w)) * gk / np.abs(d_ref) ** 2
    return arnoldi_basis(prob.points, om / np.max(om), prob.n)


def sk_solve(
    prob: RationalProblem, Phi: NDArray, sqrt_w: NDArray, d_prev: NDArray
) -> tuple[list[NDArray], float]:
    """One Sanathanan-Koerner step: the linearized weighted problem, monic normalization.

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    sqrt_w : ndarray, shape (N,)
        Square roots of the Lawson weights.
    d_prev : ndarray, shape (N,)
        Denominator values of the previous step.

    Returns
    -------
    coefs : list of ndarray
        Basis coefficients (top denominator coefficient one).
    cond : float
        Condition number of the column-scaled regression matrix.
    """
    R = prob.F.shape[1]
    s = sqrt_w / np.abs(d_prev)
    G = s[:, None, None] * (
        prob.W @ (prob.F[:, :, None] * prob.L[:, None, :] - np.eye(R)[None])
    )
    cols = column_block(Phi, G, prob.degrees)
    N = cols.shape[0]
    M = real_stack(cols.reshape(N * R, -1))
    rhs = -M[:, -1]
    x, cond = scaled_lstsq(M[:, :-1], rhs)
    return split_coefficients(np.append(x, 1.0), prob.degrees), cond


def sk_iterations(
    prob: RationalProblem, w: NDArray, gk: NDArray, *, max_sk: int, sk_tol: float, basis_floor: float
) -> SKStart:
    """SK iterations until the denominator values stop changing (bounded by ``max_sk``).

    Each step re-builds the basis orthonormal for ``(w + floor) g / |d^{prev}|^2``
    (:func:`weighted_basis`) and solves :func:`sk_solve`.

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    w : ndarray, shape (N,)
        Lawson weights (uniform in Lawson iteration 1).
    gk : ndarray, shape (N,)
        Regressor size (:func:`regressor_size`).
    max_sk : int
        Maximum number of SK steps (at least one is run).
    sk_tol : float
        Relative change of the denominator values below which SK stops.
    basis_floor : float
        Relative floor on the basis weights.

    Returns
    -------
    SKStart
    """
    sqrt_w = np.sqrt(w)
    d_prev = np.ones(w.size, dtype=complex)
    basis = weighted_basis(prob, w, gk, d_prev, basis_floor)
    coefs: list[NDArray] = []
    cond = np.inf
    k_sk = 0
    for k_sk in range(1, max(1, max_sk) + 1):  # noqa: B007
        basis = weighted_basis(prob, w, gk, d_prev, basis_floor)
        coefs, cond = sk_solve(prob, basis.values, sqrt_w, d_prev)
        d_new = np.sum(prob.L * polynomial_values(basis.values, coefs), axis=1)
        change = np.max(np.abs(d_new - d_prev)) / max(np.max(np.abs(d_new)), 1e-300)
        d_prev = d_new
        if not np.all(np.isfinite(d_new)) or change < sk_tol:
            break
    return SKStart(basis, coefs, float(cond), k_sk)


def _lm_residual(
    prob: RationalProblem, Phi: NDArray, sqrt_w: NDArray, th: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Stacked real residual ``sqrt(w) eps``, the model values and denominators at ``th``."""
    cf = split_coefficients(np.append(th, 1.0), prob.degrees)
    P = polynomial_values(Phi, cf)
    eps, mod, d = model_error(prob, P)
    r = real_stack((sqrt_w[:, None] * eps).reshape(-1))
    return r, mod, d


def lm_refine(
    prob: RationalProblem,
    Phi: NDArray,
    sqrt_w: NDArray,
    coefs: list[NDArray],
    *,
    max_iter: int,
    tol: float,
    accept: Callable[[list[NDArray]], bool] | None = None,
) -> list[NDArray]:
    """Levenberg-Marquardt on ``sum w ||eps||^2`` (true criterion (4.10)), bounded by ``max_iter``.

    Steps ``delta = -(J^T J + lam s_1^2 I)^{-1} J^T r`` in column-scaled coordinates; a
    trial step is taken only if it lowers the cost and, when ``accept`` is given and the
    start passes it, the new coefficients pass it too (stays in the admissible set).
    Details: ``docs/identification.md``, Sec. "Weighted least squares".

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    sqrt_w : ndarray, shape (N,)
        Square roots of the Lawson weights.
    coefs : list of ndarray
        Start (basis coefficients, top denominator coefficient one).
    max_iter : int
        Maximum LM iterations.
    tol : float
        Stop when the relative decrease of the cost is below ``tol``.
    accept : callable, optional
        ``accept(coefs) -> bool``, the admissibility guard.

    Returns
    -------
    list of ndarray
        Coefficients whose cost is at most that of the start.
    """
    R = prob.F.shape[1]
    theta = np.concatenate(coefs)[:-1]
    eye = np.eye(R)[None]
    r, mod, d = _lm_residual(prob, Phi, sqrt_w, theta)
    cost = float(r @ r)
    lam = LM_LAMBDA0
    if accept is not None and not accept(coefs):
        accept = None
    for _ in range(max_iter):
        G = -(sqrt_w / d)[:, None, None] * (prob.W @ (eye - mod[:, :, None] * prob.L[:, None, :]))
        J = real_stack(column_block(Phi, G, prob.degrees).reshape(r.size // 2, -1))[:, :-1]
        cn = np.linalg.norm(J, axis=0)
        cn[cn == 0] = 1.0
        # One factorization per LM iteration: J/cn = Q R, R = U S V^T; damped steps
        # delta(lam) = -V S/(S^2 + lam) U^T Q^T r cost only a residual evaluation each.
        try:
            Q, Rf = cholqr(J / cn)
            U, S, Vt = np.linalg.svd(Rf)
        except np.linalg.LinAlgError:
            break
        g = U.T @ (Q.T @ r)
        improved = False
        rel = 0.0
        for _try in range(LM_MAX_TRIES):
            step = -(Vt.T @ (S / (S**2 + lam * S[0] ** 2) * g)) / cn
            th_new = theta + step
            r_new, mod_new, d_new = _lm_residual(prob, Phi, sqrt_w, th_new)
            c_new = float(r_new @ r_new)
            if np.isfinite(c_new) and c_new < cost and (
                accept is None or accept(split_coefficients(np.append(th_new, 1.0), prob.degrees))
            ):
                improved = True
                rel = (cost - c_new) / max(cost, 1e-300)
                theta, r, mod, d, cost = th_new, r_new, mod_new, d_new, c_new
                lam = max(lam / 5.0, 1e-16)
                break
            lam *= 10.0
        if not improved or rel < tol:
            break
    return split_coefficients(np.append(theta, 1.0), prob.degrees)
