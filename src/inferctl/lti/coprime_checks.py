"""Frequency-grid checks of coprime factorizations: inner/co-inner, Bezout, factorization.

Definitions in thesis Sec. 4.1 (Def. 4.1-4.3); the factorizations are in
:mod:`inferctl.lti.coprime`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import ShapeError
from inferctl.lti.coprime import LeftCoprime, RightCoprime
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.ssops import as_statespace

__all__ = ["GridCheck", "bezout_residual", "factorization_residual", "is_coinner", "is_inner"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class GridCheck:
    """Maximum deviation of an identity over a frequency grid.

    Attributes
    ----------
    max_deviation : float
        ``max_k ||E(omega_k)||_2`` of the residual ``E``.
    at_freq_hz : float
        Frequency (Hz) where it occurs.
    tol : float
        Tolerance used for :attr:`ok`.
    ok : bool
        ``max_deviation <= tol``.
    """

    max_deviation: float
    at_freq_hz: float
    tol: float
    ok: bool

    def __bool__(self) -> bool:
        return self.ok


def _as_frd(X: object, omega_rad_s: ArrayLike | None) -> FrequencyResponse:
    if isinstance(X, FrequencyResponse):
        return X
    if omega_rad_s is None:
        raise ShapeError("give omega_rad_s to evaluate a state-space system")
    return FrequencyResponse.from_system(as_statespace(X, "X"), omega_rad_s)


def _grid_check(E: NDArray[np.complex128], omega: Array, tol: float) -> GridCheck:
    s = np.linalg.svd(E, compute_uv=False)[:, 0] if E.size else np.zeros(len(omega))
    k = int(np.argmax(s)) if s.size else 0
    dev = float(s[k]) if s.size else 0.0
    return GridCheck(dev, float(omega[k] / (2 * np.pi)) if s.size else 0.0, tol, dev <= tol)


def is_inner(X: object, omega_rad_s: ArrayLike | None = None, *, tol: float = 1e-8) -> GridCheck:
    """Check ``X~ X = I`` on a grid (``X`` tall or square; ``X`` a system or a response).

    Parameters
    ----------
    X : control.StateSpace or FrequencyResponse
        System (evaluated on ``omega_rad_s``) or response.
    omega_rad_s : array_like, optional
        Grid in rad/s (needed for a system).
    tol : float
        Tolerance on ``max ||X~ X - I||``.

    Returns
    -------
    GridCheck
        Largest deviation and where it occurs.
    """
    F = _as_frd(X, omega_rad_s)
    d = F.data
    E = np.conj(np.swapaxes(d, 1, 2)) @ d - np.eye(d.shape[2])
    return _grid_check(E, F.omega_rad_s, tol)


def is_coinner(X: object, omega_rad_s: ArrayLike | None = None, *, tol: float = 1e-8) -> GridCheck:
    """Check ``X X~ = I`` on a grid (thesis Def. 4.3; ``X`` wide or square).

    Parameters
    ----------
    X : control.StateSpace or FrequencyResponse
        System (evaluated on ``omega_rad_s``) or response.
    omega_rad_s : array_like, optional
        Grid in rad/s (needed for a system).
    tol : float
        Tolerance on ``max ||X X~ - I||``.

    Returns
    -------
    GridCheck
        Largest deviation and where it occurs.
    """
    F = _as_frd(X, omega_rad_s)
    d = F.data
    E = d @ np.conj(np.swapaxes(d, 1, 2)) - np.eye(d.shape[1])
    return _grid_check(E, F.omega_rad_s, tol)


def bezout_residual(
    fact: LeftCoprime | RightCoprime, omega_rad_s: ArrayLike, *, tol: float = 1e-8
) -> GridCheck:
    """Residual of the Bezout identity on a grid (thesis Def. 4.1, eq. (4.1)).

    Left: ``M V + N U - I``; right: ``V M + U N - I``.

    Parameters
    ----------
    fact : LeftCoprime or RightCoprime
        Factorization computed with ``bezout=True``.
    omega_rad_s : array_like
        Grid in rad/s.
    tol : float
        Tolerance.

    Returns
    -------
    GridCheck
        Largest deviation and where it occurs.

    Raises
    ------
    ShapeError
        If the factorization was computed without ``bezout=True``.
    """
    if fact.U is None or fact.V is None:
        raise ShapeError("factorization has no Bezout partners; compute it with bezout=True")
    r = fact.response(omega_rad_s)
    U, V = cast(FrequencyResponse, r.U).data, cast(FrequencyResponse, r.V).data
    E = (
        r.M.data @ V + r.N.data @ U
        if isinstance(fact, LeftCoprime)
        else V @ r.M.data + U @ r.N.data
    )
    E = E - np.eye(E.shape[1])
    return _grid_check(E, r.N.omega_rad_s, tol)


def factorization_residual(
    fact: LeftCoprime | RightCoprime,
    G: object,
    omega_rad_s: ArrayLike,
    *,
    tol: float = 1e-8,
    relative: bool = True,
) -> GridCheck:
    """Residual ``M^{-1} N - G`` (left) or ``N M^{-1} - G`` (right) on a grid (Def. 4.2 item 2).

    With ``relative`` the residual at each frequency is divided by ``max(1, sigma_max(G))``
    (large gains near an integrator otherwise dominate).  The grid must avoid the poles of
    ``G`` (e.g. 0 rad/s for an integrator).

    Parameters
    ----------
    fact : LeftCoprime or RightCoprime
        Factorization of ``G``.
    G : control.StateSpace or FrequencyResponse
        The factorized system.
    omega_rad_s : array_like
        Grid in rad/s.
    tol : float
        Tolerance.
    relative : bool
        Divide by ``max(1, sigma_max(G))`` per frequency.

    Returns
    -------
    GridCheck
        Largest deviation and where it occurs.
    """
    r = fact.response(omega_rad_s)
    g = _as_frd(G, omega_rad_s).data
    if isinstance(fact, LeftCoprime):
        E = np.linalg.solve(r.M.data, r.N.data) - g
    else:
        Mt, Nt = np.swapaxes(r.M.data, 1, 2), np.swapaxes(r.N.data, 1, 2)
        E = np.swapaxes(np.linalg.solve(Mt, Nt), 1, 2) - g
    if relative and g.size:
        scale = np.maximum(1.0, np.linalg.svd(g, compute_uv=False)[:, 0])
        E = E / scale[:, None, None]
    return _grid_check(E, r.N.omega_rad_s, tol)
