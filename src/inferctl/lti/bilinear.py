"""Norm-preserving bilinear (Tustin) maps between discrete- and continuous-time state space.

With ``a > 0`` the change of variable

    z = (a + s) / (a - s),      s = a (z - 1) / (z + 1)

maps the open left half plane onto the open unit disc and the imaginary axis onto the unit circle
(``s = j a tan(theta / 2)`` at ``z = exp(j theta)``).  A transfer function and its image take the
same set of values on the boundary, so H-infinity norms, stability, LFTs and the Hankel singular
values are preserved exactly (Zhou, Doyle & Glover 1996, Sec. 21.3; Safonov, Limebeer &
Chiang 1989, Sec. 5).  inferctl
uses it to do discrete-time H-infinity synthesis (thesis App. A) with the continuous engine:
``P_d -> P_c``, synthesize, ``K_c -> K_d``, and ``F_l(P_d, K_d)`` is the image of ``F_l(P_c, K_c)``.

The default ``a = 2 / ts_s`` makes the continuous frequency ``omega_c = a tan(omega ts_s / 2)``
equal to the physical frequency ``omega`` well below Nyquist (Tustin), so the continuous
equivalent is as well scaled as the physical plant.
"""

from __future__ import annotations

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.lti.ssops import ss_data
from inferctl.lti.timebase import Continuous, Discrete, timebase_of

__all__ = ["c2d", "c2d_matrices", "d2c", "d2c_matrices", "default_scale", "omega_c_from_d", "omega_d_from_c"]


def d2c_matrices(
    A: NDArray, B: NDArray, C: NDArray, D: NDArray, a: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Continuous equivalent ``H_c(s) = H_d((a + s)/(a - s))`` of ``(A, B, C, D)``.

    ``Ac = a (A + I)^{-1} (A - I)``, ``Bc = sqrt(2a) (A + I)^{-1} B``,
    ``Cc = sqrt(2a) C (A + I)^{-1}``, ``Dc = D - C (A + I)^{-1} B``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Discrete-time realization.
    a : float
        Scaling in rad/s.

    Returns
    -------
    tuple of ndarray
        ``(Ac, Bc, Cc, Dc)``.

    Raises
    ------
    DataError
        If ``A`` has an eigenvalue at ``z = -1`` (it would map to ``s = infinity``).
    """
    n = A.shape[0]
    M = A + np.eye(n)
    if n and np.min(np.abs(np.linalg.eigvals(A) + 1.0)) <= 1e-12:
        raise DataError(
            "discrete system has a pole at (or numerically at) z = -1 (the Nyquist frequency); "
            "the bilinear map z = (a+s)/(a-s) sends it to s = infinity. Remove or move that pole."
        )
    MiB = np.linalg.solve(M, B)
    CMi = np.linalg.solve(M.T, C.T).T
    Ac = a * np.linalg.solve(M, A - np.eye(n))
    r = np.sqrt(2.0 * a)
    return Ac, r * MiB, r * CMi, D - C @ MiB


def c2d_matrices(
    A: NDArray, B: NDArray, C: NDArray, D: NDArray, a: float
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Discrete equivalent ``H_d(z) = H_c(a (z - 1)/(z + 1))`` of ``(A, B, C, D)`` (inverse of d2c).

    ``Ad = (aI - A)^{-1} (aI + A)``, ``Bd = sqrt(2a) (aI - A)^{-1} B``,
    ``Cd = sqrt(2a) C (aI - A)^{-1}``, ``Dd = D + C (aI - A)^{-1} B``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Continuous-time realization.
    a : float
        Scaling in rad/s.

    Returns
    -------
    tuple of ndarray
        ``(Ad, Bd, Cd, Dd)``.

    Raises
    ------
    DataError
        If ``A`` has an eigenvalue at ``s = a`` (it would map to ``z = infinity``).
    """
    n = A.shape[0]
    M = a * np.eye(n) - A
    if n and np.min(np.abs(np.linalg.eigvals(A) - a)) <= 1e-12 * a:
        raise DataError(
            f"continuous system has a pole at (or numerically at) s = a = {a:.6g} rad/s; the "
            "bilinear map sends it to z = infinity. Use another scaling a."
        )
    MiB = np.linalg.solve(M, B)
    CMi = np.linalg.solve(M.T, C.T).T
    Ad = np.linalg.solve(M, a * np.eye(n) + A)
    r = np.sqrt(2.0 * a)
    return Ad, r * MiB, r * CMi, D + C @ MiB


def default_scale(ts_s: float) -> float:
    """Return the Tustin scaling ``a = 2 / ts_s`` in rad/s.

    Parameters
    ----------
    ts_s : float
        Sampling time in s.

    Returns
    -------
    float
        ``2 / ts_s``.
    """
    return 2.0 / ts_s


def d2c(sys: control.StateSpace, *, a: float | None = None) -> control.StateSpace:
    """Continuous-time equivalent of a discrete-time system by ``z = (a + s)/(a - s)``.

    Parameters
    ----------
    sys : control.StateSpace
        Discrete-time system with an explicit sampling time ``ts_s``.
    a : float, optional
        Scaling in rad/s; default ``2 / ts_s`` (Tustin).

    Returns
    -------
    control.StateSpace
        Continuous system with the same H-infinity norm, Hankel singular values and stability.
    """
    tb = timebase_of(sys)
    if not isinstance(tb, Discrete):
        raise DataError("d2c needs a discrete-time system; got a continuous-time one")
    a = default_scale(tb.ts_s) if a is None else float(a)
    return control.ss(*d2c_matrices(*ss_data(sys), a), 0)


def c2d(sys: control.StateSpace, ts_s: float, *, a: float | None = None) -> control.StateSpace:
    """Discrete-time equivalent (sampling time ``ts_s``) by ``s = a (z - 1)/(z + 1)``.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    ts_s : float
        Sampling time of the result in seconds.
    a : float, optional
        Scaling in rad/s; default ``2 / ts_s`` (Tustin). Must match the one used by :func:`d2c`
        for an exact round trip.

    Returns
    -------
    control.StateSpace
        Discrete system with the same H-infinity norm, Hankel singular values and stability.

    Raises
    ------
    DataError
        If ``sys`` is not continuous or has a pole at ``s = a``.
    """
    if not isinstance(timebase_of(sys), Continuous):
        raise DataError("c2d needs a continuous-time system; got a discrete-time one")
    a = default_scale(ts_s) if a is None else float(a)
    return control.ss(*c2d_matrices(*ss_data(sys), a), ts_s)


def omega_c_from_d(omega_rad_s: NDArray | float, ts_s: float, a: float) -> NDArray | float:
    """Return the continuous frequency ``a tan(omega ts_s / 2)`` matching a discrete one.

    Parameters
    ----------
    omega_rad_s : ndarray or float
        Discrete-time frequency in rad/s.
    ts_s : float
        Sampling time in s.
    a : float
        Bilinear scaling in rad/s.

    Returns
    -------
    ndarray or float
        Continuous-time frequency in rad/s.
    """
    return a * np.tan(np.asarray(omega_rad_s) * ts_s / 2.0)


def omega_d_from_c(omega_c_rad_s: NDArray | float, ts_s: float, a: float) -> NDArray | float:
    """Return the discrete frequency ``(2 / ts_s) atan(omega_c / a)`` (``pi/ts_s`` at infinity).

    Parameters
    ----------
    omega_c_rad_s : ndarray or float
        Continuous-time frequency in rad/s.
    ts_s : float
        Sampling time in s.
    a : float
        Bilinear scaling in rad/s.

    Returns
    -------
    ndarray or float
        Discrete-time frequency in rad/s.
    """
    return 2.0 / ts_s * np.arctan(np.asarray(omega_c_rad_s) / a)
