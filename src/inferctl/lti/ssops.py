"""Small state-space helpers: accessors, grid kernels, Gramians.

Everything here is plain numpy/scipy linear algebra on ``(A, B, C, D)``; python-control
objects are accepted at the boundary and the time base is read once with
:func:`inferctl.lti.timebase.timebase_of`.  This module sits below
:mod:`inferctl.lti.frd` (it does not know :class:`~inferctl.lti.frd.FrequencyResponse`); the
stability test is :mod:`inferctl.lti.stability`.

The grid kernel :func:`freqresp_matrices` evaluates ``G(p_k) = C (p_k I - A)^{-1} B + D`` at
``p_k = j*omega_k`` (continuous) or ``p_k = exp(j*omega_k*ts_s)`` (discrete) with one batched
LU solve over the whole grid (no Python loop over frequencies); the user-facing evaluator is
:meth:`inferctl.lti.frd.FrequencyResponse.from_system`.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from inferctl.errors import AssumptionError, DataError, ShapeError
from inferctl.lti.stability import StabilityResult, stability_of_matrix
from inferctl.lti.timebase import Continuous, Discrete, TimeBase, same_timebase, timebase_of

__all__ = [
    "Matrices",
    "as_statespace",
    "eval_points",
    "freqresp_matrices",
    "gramians",
    "is_stable",
    "make_ss",
    "require_same_timebase",
    "ss_data",
    "stable_data",
    "sym_sqrt",
    "system_stability",
]

Matrices = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]

#: Largest number of complex entries of ``p I - A`` formed at once during grid evaluation.
_CHUNK_ENTRIES = 4_000_000


def as_statespace(sys: object, name: str = "sys") -> control.StateSpace:
    """Return ``sys`` as a ``control.StateSpace`` (TransferFunction/arrays converted).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or array_like
        System or static gain.
    name : str
        Argument name used in error messages.

    Returns
    -------
    control.StateSpace
        The system (``sys`` itself if it already is one).

    Raises
    ------
    ShapeError
        If ``sys`` cannot be converted to state space.
    """
    if isinstance(sys, control.StateSpace):
        timebase_of(sys)  # rejects dt=True
        return sys
    try:
        out = control.ss(sys)
    except (TypeError, ValueError) as exc:
        raise ShapeError(
            f"{name} must be a state-space system or convertible to one, got {type(sys)}"
        ) from exc
    timebase_of(out)
    return out


def ss_data(sys: control.StateSpace) -> Matrices:
    """Return ``(A, B, C, D)`` of a state-space system as float arrays (2-D, possibly empty).

    Parameters
    ----------
    sys : control.StateSpace
        System.

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` with shapes ``(n, n), (n, m), (p, n), (p, m)``.
    """
    A = np.asarray(sys.A, dtype=float).reshape(sys.nstates, sys.nstates)
    B = np.asarray(sys.B, dtype=float).reshape(sys.nstates, sys.ninputs)
    C = np.asarray(sys.C, dtype=float).reshape(sys.noutputs, sys.nstates)
    D = np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs)
    return A, B, C, D


def make_ss(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike, timebase: TimeBase
) -> control.StateSpace:
    """Build a ``control.StateSpace`` from matrices and a time base (handles zero states).

    Parameters
    ----------
    A, B, C, D : array_like
        Realization; ``A`` may be empty.
    timebase : Continuous or Discrete
        Time base of the result.

    Returns
    -------
    control.StateSpace
        The system.
    """
    D = np.atleast_2d(np.asarray(D, dtype=float))
    p, m = D.shape
    A = np.asarray(A, dtype=float)
    A = np.zeros((0, 0)) if A.size == 0 else np.atleast_2d(A)
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, m)
    C = np.asarray(C, dtype=float).reshape(p, n)
    return control.StateSpace(A, B, C, D, timebase.to_control_dt())


def _timebase_of_any(x: object) -> TimeBase:
    tb = getattr(x, "timebase", None)  # FrequencyResponse, GeneralizedPlant
    return tb if isinstance(tb, (Continuous, Discrete)) else timebase_of(x)


def require_same_timebase(a: object, b: object, what: str) -> TimeBase:
    """Return the common time base of two systems or raise :class:`DataError`.

    Parameters
    ----------
    a, b : control.LTI, FrequencyResponse or GeneralizedPlant
        Anything with a python-control ``dt`` or a ``timebase`` attribute.
    what : str
        Operation named in the error message.

    Returns
    -------
    Continuous or Discrete
        The time base of ``a``.

    Raises
    ------
    DataError
        If the time bases differ.
    """
    ta = _timebase_of_any(a)
    tb = _timebase_of_any(b)
    if not same_timebase(ta, tb):
        raise DataError(
            f"{what}: time bases differ ({ta} vs {tb}); discretize or convert one of them first"
        )
    return ta


# ---------------------------------------------------------------------------- grid evaluation
def eval_points(timebase: TimeBase, omega_rad_s: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Return the Laplace/z points ``j*omega`` or ``exp(j*omega*ts_s)`` for a grid in rad/s.

    Parameters
    ----------
    timebase : Continuous or Discrete
        Time base.
    omega_rad_s : ndarray
        Frequencies in rad/s.

    Returns
    -------
    ndarray of complex
        Evaluation points, same shape as ``omega_rad_s``.
    """
    if isinstance(timebase, Discrete):
        return np.exp(1j * omega_rad_s * timebase.ts_s)
    return np.asarray(1j * omega_rad_s, dtype=complex)


def freqresp_matrices(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    C: NDArray[np.float64],
    D: NDArray[np.float64],
    points: NDArray[np.complex128],
) -> NDArray[np.complex128]:
    """Evaluate ``C (p I - A)^{-1} B + D`` at every point ``p``; returns ``(n_pts, n_out, n_in)``.

    One batched LU solve over the grid (chunked only to bound memory).

    Parameters
    ----------
    A, B, C, D : ndarray
        Realization.
    points : ndarray of complex
        Laplace or z points (:func:`eval_points`).

    Returns
    -------
    ndarray of complex, shape (n_pts, n_out, n_in)
        The response, frequency first.

    Raises
    ------
    DataError
        If a point coincides with an eigenvalue of ``A`` (a pole on the grid, e.g. an
        integrator evaluated at 0 rad/s).
    """
    pts = np.asarray(points, dtype=complex).reshape(-1)
    n = A.shape[0]
    out = np.broadcast_to(D.astype(complex), (pts.size, *D.shape)).copy()
    if n == 0 or pts.size == 0 or B.shape[1] == 0 or C.shape[0] == 0:
        return out
    step = max(1, _CHUNK_ENTRIES // max(1, n * n))
    eye = np.eye(n)
    for k0 in range(0, pts.size, step):  # chunks of the grid, not frequencies
        p = pts[k0 : k0 + step]
        lhs = p[:, None, None] * eye - A
        try:
            x = np.linalg.solve(lhs, np.broadcast_to(B, (p.size, *B.shape)))
        except np.linalg.LinAlgError as exc:
            raise DataError(
                "a frequency of the grid coincides with a pole of the system (p I - A singular); "
                "remove that frequency (e.g. 0 rad/s for an integrator) from the grid"
            ) from exc
        out[k0 : k0 + step] += C @ x
    if not np.all(np.isfinite(out)):
        raise DataError(
            "grid evaluation produced inf/NaN: a grid point lies on a pole of the system"
        )
    return out


# ---------------------------------------------------------------------------- stability of a system
def system_stability(sys: object, *, margin: float = 1e-9) -> StabilityResult:
    """Pole-based stability test of a state-space system (continuous or discrete).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        System.
    margin : float
        Required stability margin (see :func:`inferctl.lti.stability.stability_of_matrix`).

    Returns
    -------
    StabilityResult
        The test of the system's state matrix.
    """
    ss = as_statespace(sys)
    return stability_of_matrix(ss_data(ss)[0], timebase_of(ss), margin=margin)


def is_stable(sys: object, *, margin: float = 1e-9) -> bool:
    """Return True if all poles lie in the open left half-plane / open unit disc (by ``margin``).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        System.
    margin : float
        Required stability margin.

    Returns
    -------
    bool
        ``system_stability(sys, margin=margin).stable``.
    """
    return system_stability(sys, margin=margin).stable


# ---------------------------------------------------------------------------- Gramians
def stable_data(sys: object, what: str) -> tuple[Matrices, StabilityResult]:
    """Return the matrices and stability of a system that must be stable for ``what``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        The system.
    what : str
        What needs stability, for the message (e.g. ``"Gramians"``).

    Returns
    -------
    tuple
        ``((A, B, C, D), stability)``.

    Raises
    ------
    AssumptionError
        ``"stable"`` if the system is not stable.
    """
    ss = as_statespace(sys)
    data = ss_data(ss)
    st = stability_of_matrix(data[0], timebase_of(ss))
    if not st.stable:
        raise AssumptionError(
            "stable",
            f"{what} need a stable system; max real part {st.max_real_part:.3g}, "
            f"spectral radius {st.spectral_radius:.3g} ({st.timebase})",
        )
    return data, st


def gramians(sys: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the controllability and observability Gramians ``(P, Q)`` of a stable system.

    Continuous: ``A P + P A^T + B B^T = 0``, ``A^T Q + Q A + C^T C = 0``; discrete:
    ``A P A^T - P + B B^T = 0``, ``A^T Q A - Q + C^T C = 0``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable system.

    Returns
    -------
    tuple of ndarray
        Symmetric ``(P, Q)``.

    Raises
    ------
    AssumptionError
        ``"stable"`` if the system is not stable (the Gramians do not exist).
    """
    (A, B, C, _), st = stable_data(sys, "Gramians")
    if isinstance(st.timebase, Continuous):
        P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
        Q = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    else:
        P = scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)
        Q = scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)
    return 0.5 * (P + P.T), 0.5 * (Q + Q.T)


def sym_sqrt(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(X^{1/2}, X^{-1/2})`` of a symmetric positive definite matrix via ``eigh``.

    Parameters
    ----------
    X : ndarray, shape (n, n)
        Symmetric positive definite matrix.

    Returns
    -------
    tuple of ndarray
        The symmetric square root and its inverse.

    Raises
    ------
    AssumptionError
        ``"positive definite"`` if ``X`` has a non-positive eigenvalue.
    """
    lam, U = np.linalg.eigh(0.5 * (X + X.T))
    if lam.size and lam[0] <= 1e-14 * max(1.0, lam[-1]):
        raise AssumptionError(
            "positive definite", f"matrix is not positive definite (eigenvalues {lam})"
        )
    return (U * np.sqrt(lam)) @ U.T, (U / np.sqrt(lam)) @ U.T
