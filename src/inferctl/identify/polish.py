"""Minimax polish: trust-region sequential linear programming on the max error (eq. (4.9)).

After Lawson's iteration (:mod:`inferctl.identify.lawson`) the grid H-infinity criterion
``F(theta) = max_k sigma_k(theta)`` is lowered further by Madsen's (1975) trust-region LP
method; derivation and guarantees: ``docs/identification.md``, Sec. "Minimax polish".
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.lawson import LawsonResult
from inferctl.identify.rational import (
    Admissible,
    RationalProblem,
    column_block,
    data_scale,
    error_norms,
    evaluate_iterate,
    model_error,
    polynomial_values,
    split_coefficients,
)

__all__ = ["PolishOptions", "error_jacobian", "minimax_polish", "polish_result"]

#: Initial trust-region radius (column-scaled coordinates).
_DELTA0 = 0.1
#: Largest trust-region radius.
_DELTA_MAX = 10.0
#: Radius below which the polish stops.
_DELTA_MIN = 1e-8


@dataclass(frozen=True)
class PolishOptions:
    """Options of :func:`minimax_polish`.

    Attributes
    ----------
    max_iter : int
        Trust-region LP iterations (0 switches the polish off).
    tol : float
        Stop when the predicted decrease is below ``tol`` times the max error.
    """

    max_iter: int = 30
    tol: float = 1e-6

    def __post_init__(self) -> None:
        if self.max_iter < 0 or not self.tol > 0:
            raise DataError(f"PolishOptions: need max_iter >= 0 and tol > 0, got {self.max_iter}, "
                            f"{self.tol}")


def error_jacobian(prob: RationalProblem, Phi: NDArray, coefs: list[NDArray]) -> tuple[NDArray, NDArray]:
    """Errors ``eps`` and their Jacobian with respect to the free coefficients.

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    coefs : list of ndarray
        Basis coefficients (top denominator coefficient fixed).

    Returns
    -------
    eps : ndarray, shape (N, R)
        Weighted errors.
    J : ndarray, shape (N, R, n_par)
        ``d eps / d theta``.
    """
    R = prob.F.shape[1]
    P = polynomial_values(Phi, coefs)
    eps, mod, d = model_error(prob, P)
    G = -(1.0 / d)[:, None, None] * (prob.W @ (np.eye(R)[None] - mod[:, :, None] * prob.L[:, None, :]))
    return eps, column_block(Phi, G, prob.degrees)[:, :, :-1]


def _lp_step(
    eps: NDArray, J: NDArray, sig: NDArray, delta_tr: float
) -> tuple[NDArray, float] | None:
    """Solve the LP subproblem; return the step (unscaled) and the LP's max-error level ``t``."""
    N, p = sig.size, J.shape[2]
    cn = np.sqrt(np.sum(np.abs(J) ** 2, axis=(0, 1)))
    cn[cn == 0] = 1.0
    g = np.real(np.einsum("nr,nrp->np", eps.conj(), J)) / np.maximum(sig, 1e-300)[:, None] / cn
    A_ub = np.hstack([g, -np.ones((N, 1))])
    b_ub = -sig
    bounds = [(-delta_tr, delta_tr)] * p + [(None, None)]
    c = np.zeros(p + 1)
    c[-1] = 1.0
    lp = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    if lp.status != 0:
        return None
    return lp.x[:p] / cn, float(lp.x[-1])


def _update_radius(delta_tr: float, rho: float, accepted: bool) -> float:
    """Madsen's radius rule: x2 for ``rho > 0.75``, /4 for ``rho < 0.25`` or a rejected step."""
    if not accepted:
        return delta_tr / 4.0
    if rho > 0.75:
        return min(2.0 * delta_tr, _DELTA_MAX)
    if rho < 0.25:
        return delta_tr / 4.0
    return delta_tr


def minimax_polish(
    prob: RationalProblem,
    basis: OrthonormalBasis,
    coefs: list[NDArray],
    options: PolishOptions | None = None,
    *,
    admissible: Admissible | None = None,
) -> tuple[list[NDArray], NDArray[np.float64]]:
    r"""Trust-region sequential linear programming on the max error (Madsen, 1975).

    Minimizes ``F(theta) = max_k sigma_k(theta)`` (the grid H-infinity criterion of
    eq. (4.9)) from a Lawson start by LP subproblems in a box trust region; a step is
    accepted only if ``F`` decreases (actual over predicted decrease ``rho > 0.01``) and
    ``admissible`` holds, so ``F`` is strictly decreasing over accepted iterates.  The LP and
    the radius rule are in ``docs/identification.md``, Sec. "Minimax polish".

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    basis : OrthonormalBasis
        Basis of ``coefs`` (kept fixed).
    coefs : list of ndarray
        Start.
    options : PolishOptions, optional
        Iteration bound and tolerance (default :class:`PolishOptions`).
    admissible : callable, optional
        ``admissible(basis, coefs) -> bool``; steps failing it are rejected.

    Returns
    -------
    coefs : list of ndarray
        Polished coefficients.
    history : ndarray
        ``F`` after each iteration (accepted or not), non-increasing.
    """
    opts = PolishOptions() if options is None else options
    Phi = basis.values
    theta = np.concatenate(coefs)[:-1]

    def unpack(th: NDArray) -> list[NDArray]:
        return split_coefficients(np.append(th, 1.0), prob.degrees)

    eps, J = error_jacobian(prob, Phi, unpack(theta))
    sig = error_norms(eps)
    F = float(np.max(sig))
    hist = []
    delta_tr = _DELTA0
    for _ in range(max(0, int(opts.max_iter))):
        sol = _lp_step(eps, J, sig, delta_tr)
        if sol is None:
            break
        step, t = sol
        pred = F - t
        if pred <= opts.tol * F:
            hist.append(F)
            break
        th_new = theta + step
        eps_new, J_new = error_jacobian(prob, Phi, unpack(th_new))
        sig_new = error_norms(eps_new)
        F_new = float(np.max(sig_new))
        rho = (F - F_new) / pred if np.isfinite(F_new) else -np.inf
        accepted = bool(rho > 0.01 and (admissible is None or admissible(basis, unpack(th_new))))
        if accepted:
            theta, eps, J, sig, F = th_new, eps_new, J_new, sig_new, F_new
        delta_tr = _update_radius(delta_tr, rho, accepted)
        hist.append(F)
        if delta_tr < _DELTA_MIN:
            break
    return unpack(theta), np.array(hist)


def polish_result(
    prob: RationalProblem,
    res: LawsonResult,
    options: PolishOptions | None = None,
    *,
    exact_tol: float = 1e-11,
    admissible: Admissible | None = None,
) -> LawsonResult:
    """Polish the best Lawson iterate with :func:`minimax_polish` (unless it is exact already).

    Parameters
    ----------
    prob : RationalProblem
        The problem of ``res``.
    res : LawsonResult
        Result of :func:`~inferctl.identify.lawson.lawson_fit`.
    options : PolishOptions, optional
        Polish options (``max_iter=0``: ``res`` is returned unchanged).
    exact_tol : float
        No polish when the max error is below ``exact_tol`` times the largest weighted data.
    admissible : callable, optional
        The guard ``admissible(basis, coefs) -> bool``.

    Returns
    -------
    LawsonResult
        ``res`` with the polished coefficients, values, errors and ``hinf_polish``.
    """
    opts = PolishOptions() if options is None else options
    h = float(np.max(res.sigma))
    hinf = h if np.isfinite(h) else np.inf
    if opts.max_iter <= 0 or not (hinf > exact_tol * data_scale(prob) and np.isfinite(hinf)):
        return res
    c_pol, hist = minimax_polish(prob, res.basis, res.theta, opts, admissible=admissible)
    it = evaluate_iterate(prob, res.basis, c_pol)
    return replace(res, theta=it.coefs, values=it.P, eps=it.eps, sigma=it.sigma, hinf_polish=hist)
