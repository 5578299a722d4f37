"""The weighted rational fit problem ``F ~ P / (L P)`` and its linear-algebra kernels (Sec. 4.4).

On grid points ``xi_k`` with data rows ``F_k`` (``R`` entries) and known denominator rows
``L_k``, real-coefficient polynomials ``P = [P_1, ..., P_R]`` are fitted so that the model
``P(xi_k) / (L_k P(xi_k))`` matches ``F_k`` in the weighted error
``eps_k = W (F_k - P(xi_k) / (L_k P(xi_k)))`` (the error of eq. (4.9)).  For the
control-relevant RMFD ``P = [C; B; A]`` and ``L_k = [0, Ne2_k V2^{-1}, De_k]``; for a scalar
rational approximation ``P = [p; q]``, ``L = [0, 1]``, ``F = [f; 1]``.  The last polynomial
is the denominator, normalized by a unit coefficient on the top basis polynomial.
Derivations: ``docs/identification.md``, Sec. "Problem".

The helpers here (regressor columns, least squares by Cholesky-QR, coefficient projection,
the evaluated iterate) are shared by the SK/Levenberg-Marquardt steps
(:mod:`inferctl.identify.least_squares`), Lawson's iteration (:mod:`inferctl.identify.lawson`)
and the minimax polish (:mod:`inferctl.identify.polish`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis

__all__ = [
    "Admissible",
    "Iterate",
    "RationalProblem",
    "bind_admissible",
    "check_problem_size",
    "column_block",
    "data_scale",
    "error_norms",
    "evaluate_iterate",
    "model_error",
    "polynomial_values",
    "real_stack",
    "split_coefficients",
    "weighted_cost",
]

#: ``admissible(basis, coefs) -> bool``: the guard on iterates (e.g. stability under ``K_exp``).
Admissible = Callable[[OrthonormalBasis, list[NDArray]], bool]


@dataclass(frozen=True, eq=False)
class RationalProblem:
    """Data of the weighted rational fit ``F ~ P / (L P)`` on a grid.

    Attributes
    ----------
    points : ndarray, shape (N,)
        Grid points ``xi_k``.
    F : ndarray, shape (N, R)
        Data rows.
    L : ndarray, shape (N, R)
        Denominator rows: model denominator ``d_k = L_k P(xi_k)``.
    W : ndarray, shape (R, R) or (N, R, R)
        Error weight, constant or per frequency (complex allowed); stored as (N, R, R).
    degrees : tuple of int
        Degree of each polynomial; the last one is the normalized denominator and must
        have the largest degree.
    """

    points: NDArray[np.complex128]
    F: NDArray[np.complex128]
    L: NDArray[np.complex128]
    W: NDArray[np.complex128]
    degrees: tuple[int, ...]

    def __post_init__(self) -> None:
        n, r = np.shape(self.F)
        W = np.asarray(self.W)
        if W.shape == (r, r):
            W = np.broadcast_to(W, (n, r, r))
        if W.shape != (n, r, r):
            raise DataError(f"W must have shape ({r}, {r}) or ({n}, {r}, {r}), got {W.shape}")
        object.__setattr__(self, "W", np.ascontiguousarray(W))

    @property
    def n(self) -> int:
        """Denominator degree (the order)."""
        return int(self.degrees[-1])

    @property
    def n_par(self) -> int:
        """Number of free real parameters ``sum (deg_r + 1) - 1``."""
        return int(sum(d + 1 for d in self.degrees) - 1)


@dataclass(frozen=True, eq=False)
class Iterate:
    """One candidate fit evaluated on the grid.

    Attributes
    ----------
    basis : OrthonormalBasis
        Basis of the coefficients.
    coefs : list of ndarray
        Basis coefficients of each polynomial (denominator last).
    P : ndarray, shape (N, R)
        Polynomial values on the grid.
    eps : ndarray, shape (N, R)
        Weighted errors ``eps_k``.
    d : ndarray, shape (N,)
        Model denominators ``d_k = L_k P_k``.
    sigma : ndarray, shape (N,)
        ``||eps_k||_2``.
    hinf : float
        ``max_k sigma_k`` (``inf`` if not finite).
    """

    basis: OrthonormalBasis
    coefs: list[NDArray]
    P: NDArray
    eps: NDArray
    d: NDArray
    sigma: NDArray
    hinf: float


def check_problem_size(prob: RationalProblem) -> None:
    """Raise if the grid has fewer real equations than the problem has parameters.

    Parameters
    ----------
    prob : RationalProblem
        The problem.

    Raises
    ------
    DataError
        If ``n_par >= 2 N`` (the message prints both).
    """
    N = prob.F.shape[0]
    if prob.n_par >= 2 * N:
        raise DataError(
            f"order {prob.n} needs n_par = {prob.n_par} real parameters but the grid of {N} "
            f"frequencies gives only 2*n_freq = {2 * N} real equations per output; "
            "lower the order or use more frequencies"
        )


def column_block(Phi: NDArray, G: NDArray, degrees: Sequence[int]) -> NDArray:
    """Columns ``G[:, :, r] phi_j`` for every row ``r`` and ``j <= deg_r``.

    Parameters
    ----------
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    G : ndarray, shape (N, R, R)
        Per-frequency matrix multiplying the polynomial values.
    degrees : sequence of int
        Degree of each polynomial.

    Returns
    -------
    ndarray, shape (N, R, n_coef)
    """
    return np.concatenate(
        [G[:, :, r, None] * Phi[:, None, : d + 1] for r, d in enumerate(degrees)], axis=2
    )


def split_coefficients(theta: NDArray, degrees: Sequence[int]) -> list[NDArray]:
    """Split a stacked coefficient vector into one array per polynomial.

    Parameters
    ----------
    theta : ndarray
        All coefficients, polynomial after polynomial.
    degrees : sequence of int
        Degree of each polynomial.

    Returns
    -------
    list of ndarray
        ``deg_r + 1`` coefficients each.
    """
    out, i = [], 0
    for d in degrees:
        out.append(theta[i : i + d + 1])
        i += d + 1
    return out


def polynomial_values(Phi: NDArray, coefs: list[NDArray]) -> NDArray:
    """Evaluate the polynomials on the grid.

    Parameters
    ----------
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    coefs : list of ndarray
        Basis coefficients per polynomial.

    Returns
    -------
    ndarray, shape (N, R)
    """
    return np.stack([Phi[:, : c.size] @ c for c in coefs], axis=1)


def real_stack(M: NDArray) -> NDArray:
    """Stack real over imaginary part along the first axis (real equations of a complex system).

    Parameters
    ----------
    M : ndarray
        Complex array.

    Returns
    -------
    ndarray
        ``[Re M; Im M]``.
    """
    return np.concatenate([M.real, M.imag], axis=0)


def model_error(prob: RationalProblem, P: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Weighted error of the model ``P / (L P)`` (the error of eq. (4.9)).

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    P : ndarray, shape (N, R)
        Polynomial values.

    Returns
    -------
    eps : ndarray, shape (N, R)
        ``W (F - P / d)``.
    model : ndarray, shape (N, R)
        ``P / d``.
    d : ndarray, shape (N,)
        ``L P``.
    """
    d = np.sum(prob.L * P, axis=1)
    mod = P / d[:, None]
    eps = np.einsum("nrs,ns->nr", prob.W, prob.F - mod)
    return eps, mod, d


def error_norms(eps: NDArray) -> NDArray:
    """Return ``sigma_k = ||eps_k||_2`` per grid point.

    Parameters
    ----------
    eps : ndarray, shape (N, R)
        Errors.

    Returns
    -------
    ndarray, shape (N,)
    """
    return np.sqrt(np.sum(np.abs(eps) ** 2, axis=1))


def weighted_cost(prob: RationalProblem, Phi: NDArray, w: NDArray, coefs: list[NDArray]) -> float:
    """Criterion (4.10) ``sum_k w_k sigma_k^2`` (``inf`` if not finite).

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    Phi : ndarray, shape (N, n + 1)
        Basis values.
    w : ndarray, shape (N,)
        Lawson weights.
    coefs : list of ndarray
        Basis coefficients.

    Returns
    -------
    float
    """
    eps, _, _ = model_error(prob, polynomial_values(Phi, coefs))
    c = float(np.sum(w * error_norms(eps) ** 2))
    return c if np.isfinite(c) else np.inf


def data_scale(prob: RationalProblem) -> float:
    """Largest weighted data norm ``max_k ||W F_k||`` (1 if the data are zero).

    Parameters
    ----------
    prob : RationalProblem
        The problem.

    Returns
    -------
    float
    """
    return float(np.max(error_norms(np.einsum("nrs,ns->nr", prob.W, prob.F)))) or 1.0


def bind_admissible(
    admissible: Admissible | None, basis: OrthonormalBasis
) -> Callable[[list[NDArray]], bool] | None:
    """Fix the basis argument of an admissibility guard.

    Parameters
    ----------
    admissible : callable or None
        ``admissible(basis, coefs) -> bool``.
    basis : OrthonormalBasis
        The basis of the coefficients to be tested.

    Returns
    -------
    callable or None
        ``accept(coefs) -> bool``, or ``None`` without a guard.
    """
    if admissible is None:
        return None
    return lambda coefs: admissible(basis, coefs)


def evaluate_iterate(prob: RationalProblem, basis: OrthonormalBasis, coefs: list[NDArray]) -> Iterate:
    """Evaluate coefficients on the grid: values, errors, denominators, max error.

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    basis : OrthonormalBasis
        Basis of ``coefs``.
    coefs : list of ndarray
        Basis coefficients.

    Returns
    -------
    Iterate
    """
    P = polynomial_values(basis.values, coefs)
    eps, _, d = model_error(prob, P)
    sig = error_norms(eps)
    h = float(np.max(sig))
    return Iterate(basis, coefs, P, eps, d, sig, h if np.isfinite(h) else np.inf)
