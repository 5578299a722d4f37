"""Rational fits of D-scales for D-K iteration (thesis Sec. 7.1, eq. (7.4)).

A scalar D-scale magnitude ``d(omega) > 0`` from the upper bound is fitted by a stable,
minimum-phase, biproper transfer function of low order::

    d(s) = k prod_i (s + z_i) / (s + p_i),   k, z_i, p_i > 0,

parametrized by ``log k``, ``log z_i``, ``log p_i``, so stability, minimum phase and a stable
inverse ``1/d(s)`` hold by construction.  Only ``|d(j omega)|`` matters for the scaled upper
bound, so the fit is a weighted nonlinear least-squares fit of ``log |d|`` (scipy
``least_squares``), with poles and zeros within a decade of the grid; the weights
emphasize the frequencies where ``mu`` is near its peak.
The order is chosen automatically: the lowest order (up to ``max_order``) whose weighted
root-mean-square error in ``log10 |d|`` is below ``tol_log10``, else the most accurate one.
For a discrete-time plant the fit is done on the bilinear prewarped frequencies
``omega_c = (2/ts) tan(omega ts / 2)`` and mapped by Tustin, which is exact on the grid.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.lti.timebase import Discrete, TimeBase

__all__ = ["DScaleFit", "dscale_fits_by_order", "dscale_from_params", "dscale_log_magnitude",
           "dscale_log_magnitude_jac", "dscale_magnitude", "dscale_param_bounds", "dscale_params",
           "first_order_cascade", "fit_dscale"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class DScaleFit:
    """A fitted D-scale.

    Attributes
    ----------
    sys : control.StateSpace
        ``d(s)`` (or ``d(z)``), stable and minimum phase, in the plant's time base.
    inv : control.StateSpace
        ``1/d``, built from the factors (no numerical inversion).
    order : int
        Number of pole/zero pairs.
    error_log10 : float
        Weighted RMS error of ``log10 |d|`` on the grid (decades).
    max_error_log10 : float
        Largest error of ``log10 |d|`` where the weight exceeds 0.5 of its maximum.
    gain : float
        ``k``.
    zeros : ndarray
        ``z_i`` (rad/s, continuous-time equivalent).
    poles : ndarray
        ``p_i`` (rad/s, continuous-time equivalent).
    """

    sys: control.StateSpace
    inv: control.StateSpace
    order: int
    error_log10: float
    max_error_log10: float
    gain: float
    zeros: Array
    poles: Array


def first_order_cascade(k: float, zeros: Array, poles: Array, dt: float | None = None
                        ) -> control.StateSpace:
    """State space of ``k prod (s + z_i)/(s + p_i)`` (Tustin-mapped when ``dt`` is given).

    Parameters
    ----------
    k : float
        Gain.
    zeros, poles : ndarray
        Positive rates ``z_i``, ``p_i`` (rad/s).
    dt : float, optional
        Sampling time; the continuous factors are mapped by the bilinear (Tustin) transform.

    Returns
    -------
    control.StateSpace
    """
    n = len(poles)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    # cascade of (s+z)/(s+p) = 1 + (z-p)/(s+p): x_i' = -p_i x_i + u_i, u_{i+1} = (z_i-p_i) x_i + u_i
    for i in range(n):
        A[i, i] = -poles[i]
        for j in range(i):
            A[i, j] = zeros[j] - poles[j]
        B[i, 0] = 1.0
    for j in range(n):
        C[0, j] = zeros[j] - poles[j]
    sysc = control.ss(A, k * B, C, np.array([[k]])) if n else control.ss([], [], [], [[k]])
    if dt is None:
        return sysc
    if n == 0:
        return control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[k]], dt)
    return control.c2d(sysc, dt, method="tustin")


def _model(theta: Array, w: Array, n: int) -> Array:
    lk, lz, lp = theta[0], theta[1 : 1 + n], theta[1 + n :]
    z, p = np.exp(lz), np.exp(lp)
    w2 = w[:, None] ** 2
    return np.asarray(lk + 0.5 * np.sum(np.log(w2 + z**2) - np.log(w2 + p**2), axis=1))


def _model_jac(theta: Array, w: Array, n: int) -> Array:
    """Return the derivative of :func:`_model` in ``(log k, log z_i, log p_i)`` (closed form)."""
    z2, p2 = np.exp(2 * theta[1 : 1 + n]), np.exp(2 * theta[1 + n :])
    w2 = w[:, None] ** 2
    return np.concatenate([np.ones((w.size, 1)), z2 / (w2 + z2), -p2 / (w2 + p2)], axis=1)


def _fit_order(w: Array, y: Array, sw: Array, n: int, starts: list[Array]) -> tuple[Array, float]:
    # poles and zeros within a decade of the grid: a fitted pole far below the grid (an almost
    # marginal D-scale state) would make the scaled plant numerically undetectable for hinfsyn
    lo_b = np.concatenate([[-60.0], np.full(2 * n, math.log(w[0] / 10.0))])
    hi_b = np.concatenate([[60.0], np.full(2 * n, math.log(w[-1] * 10.0))])
    best, best_cost = np.clip(starts[0], lo_b, hi_b), math.inf
    for th_start in starts:
        th0 = np.clip(th_start, lo_b + 1e-9, hi_b - 1e-9)
        def res(th: Array) -> Array:
            return sw * (_model(th, w, n) - y)

        def jac(th: Array) -> Array:
            return sw[:, None] * _model_jac(th, w, n)

        try:
            sol = scipy.optimize.least_squares(res, th0, jac=jac, method="trf",
                                               max_nfev=50 * (n + 1), bounds=(lo_b, hi_b))
        except (ValueError, np.linalg.LinAlgError):
            continue
        if sol.cost < best_cost:
            best, best_cost = sol.x, float(sol.cost)
    return best, best_cost


def _prepare(omega_rad_s: Array, d: Array, timebase: TimeBase, weight: Array | None
             ) -> tuple[Array, Array, Array, Array, float | None]:
    w = np.asarray(omega_rad_s, dtype=float)
    dd = np.asarray(d, dtype=float)
    if w.shape != dd.shape or w.ndim != 1 or w.size < 2:
        raise DataError(f"omega_rad_s and d must be 1-D of equal length >= 2, got {w.shape}, {dd.shape}")
    if not (np.all(np.isfinite(dd)) and np.all(dd > 0)):
        raise DataError("D-scale magnitudes must be finite and > 0")
    if not np.all(w > 0):
        raise DataError("D-scale fit needs positive frequencies (drop 0 rad/s)")
    wt = np.ones_like(w) if weight is None else np.clip(np.asarray(weight, dtype=float), 0, None)
    dt = None
    wc = w
    if isinstance(timebase, Discrete):
        dt = timebase.ts_s
        wc = (2.0 / dt) * np.tan(np.clip(w * dt / 2.0, 0, np.pi / 2 * (1 - 1e-9)))
    return wc, np.log(dd), wt, np.sqrt(wt / max(float(np.sum(wt)), 1e-300)), dt


def _orders(wc: Array, y: Array, wt: Array, sw: Array, max_order: int) -> Iterator[tuple[int, Array, float]]:
    """Yield ``(order, parameters, weighted RMS error in decades)`` for orders 0, 1, ... (warm started)."""
    lo, hi = math.log(wc[0]), math.log(wc[-1])
    prev: Array | None = None
    slope = np.gradient(y, np.log(wc))
    for n in range(max_order + 1):
        starts = []
        if prev is not None:
            # previous order plus a pole/zero pair at the largest residual
            r = np.abs(_model(prev, wc, n - 1) - y) * sw
            lw = math.log(wc[int(np.argmax(r))])
            sgn = float(np.sign(slope[int(np.argmax(r))]) or 1.0)
            starts.append(np.concatenate([prev[:1], prev[1:n], [lw - 0.5 * sgn],
                                          prev[n:], [lw + 0.5 * sgn]]))
        grid = np.linspace(lo, hi, n + 2)[1:-1] if n else np.zeros(0)
        for shift in (0.3, -0.3):
            sg = np.sign(np.interp(grid, np.log(wc), slope) + 1e-12)
            starts.append(np.concatenate([[float(np.average(y, weights=wt + 1e-300))],
                                          grid + shift * sg, grid - shift * sg]))
        th, _ = _fit_order(wc, y, sw, n, starts)
        err = float(np.sqrt(np.sum((sw * (_model(th, wc, n) - y)) ** 2))) / math.log(10)
        prev = th
        yield n, th, err


def _build(th: Array, n: int, err: float, wc: Array, y: Array, wt: Array, dt: float | None) -> DScaleFit:
    k, z, p = math.exp(th[0]), np.exp(th[1 : 1 + n]), np.exp(th[1 + n :])
    big = wt >= 0.5 * np.max(wt)
    emax = float(np.max(np.abs(_model(th, wc, n) - y)[big])) / math.log(10)
    return DScaleFit(first_order_cascade(k, z, p, dt), first_order_cascade(1.0 / k, p, z, dt), n,
                     err, emax, k, z, p)


def dscale_fits_by_order(
    omega_rad_s: Array,
    d: Array,
    timebase: TimeBase,
    *,
    weight: Array | None = None,
    max_order: int = 4,
) -> Iterator[DScaleFit]:
    """Yield the fits of orders ``0, 1, ..., max_order``, each warm started from the one below.

    Lazy: a caller that stops at the order it needs (:mod:`inferctl.robust.dstep`) pays for no
    higher order.

    Parameters
    ----------
    omega_rad_s, d, timebase, weight, max_order
        As for :func:`fit_dscale`.

    Yields
    ------
    DScaleFit
        The fit of each order in turn.

    Raises
    ------
    DataError
        Non-positive, non-finite data or a bad grid.
    """
    wc, y, wt, sw, dt = _prepare(omega_rad_s, d, timebase, weight)
    for n, th, err in _orders(wc, y, wt, sw, max_order):
        yield _build(th, n, err, wc, y, wt, dt)


def dscale_params(fit: DScaleFit) -> Array:
    """Parameters ``(log k, log z_i, log p_i)`` of a fit (inverse of :func:`dscale_from_params`)."""
    return np.concatenate([[math.log(fit.gain)], np.log(fit.zeros), np.log(fit.poles)])


def dscale_param_bounds(omega_rad_s: Array, order: int, timebase: TimeBase) -> tuple[Array, Array]:
    """Bounds of the parameters: poles and zeros within a decade of the (prewarped) grid."""
    wc = _prewarp(np.asarray(omega_rad_s, dtype=float), timebase)
    return (np.concatenate([[-60.0], np.full(2 * order, math.log(wc[0] / 10.0))]),
            np.concatenate([[60.0], np.full(2 * order, math.log(wc[-1] * 10.0))]))


def dscale_log_magnitude(theta: Array, order: int, omega_rad_s: Array, timebase: TimeBase) -> Array:
    """``log |d(j omega)|`` of the parameters (Tustin: at the prewarped frequencies, exact)."""
    return _model(theta, _prewarp(np.asarray(omega_rad_s, dtype=float), timebase), order)


def dscale_log_magnitude_jac(theta: Array, order: int, omega_rad_s: Array,
                             timebase: TimeBase) -> Array:
    """Return the derivative of :func:`dscale_log_magnitude` in ``(log k, log z_i, log p_i)`` (closed form).

    Parameters
    ----------
    theta : ndarray, shape (1 + 2 order,)
        ``(log k, log z_i, log p_i)``.
    order : int
        Number of pole/zero pairs.
    omega_rad_s : ndarray, shape (n_freq,)
        Frequencies (rad/s; prewarped for a discrete time base, as the magnitude).
    timebase : TimeBase
        Time base.

    Returns
    -------
    ndarray, shape (n_freq, 1 + 2 order)
        ``d log|d(j omega)| / d theta``.
    """
    return _model_jac(theta, _prewarp(np.asarray(omega_rad_s, dtype=float), timebase), order)


def dscale_from_params(theta: Array, order: int, omega_rad_s: Array, d: Array, timebase: TimeBase,
                       weight: Array | None = None) -> DScaleFit:
    """Return the fit of given parameters, with its errors against ``d`` on the grid.

    Parameters
    ----------
    theta : ndarray
        ``(log k, log z_i, log p_i)``.
    order : int
        Number of pole/zero pairs.
    omega_rad_s, d, timebase, weight
        As for :func:`fit_dscale`.

    Returns
    -------
    DScaleFit
    """
    wc, y, wt, sw, dt = _prepare(omega_rad_s, d, timebase, weight)
    err = float(np.sqrt(np.sum((sw * (_model(theta, wc, order) - y)) ** 2))) / math.log(10)
    return _build(theta, order, err, wc, y, wt, dt)


def _prewarp(w: Array, timebase: TimeBase) -> Array:
    if isinstance(timebase, Discrete):
        dt = timebase.ts_s
        return np.asarray((2.0 / dt) * np.tan(np.clip(w * dt / 2.0, 0, np.pi / 2 * (1 - 1e-9))))
    return w


def dscale_magnitude(fit: DScaleFit, omega_rad_s: Array, timebase: TimeBase) -> Array:
    """``|d(j omega)|`` of a fit from its factors (Tustin: at the prewarped frequencies, exact).

    Parameters
    ----------
    fit : DScaleFit
        The fit.
    omega_rad_s : ndarray
        Frequencies (rad/s).
    timebase : TimeBase
        Its time base.

    Returns
    -------
    ndarray
    """
    w = np.asarray(omega_rad_s, dtype=float)
    if isinstance(timebase, Discrete):
        dt = timebase.ts_s
        w = (2.0 / dt) * np.tan(np.clip(w * dt / 2.0, 0, np.pi / 2 * (1 - 1e-9)))
    th = np.concatenate([[math.log(fit.gain)], np.log(fit.zeros), np.log(fit.poles)])
    return np.exp(_model(th, w, fit.order))


def fit_dscale(
    omega_rad_s: Array,
    d: Array,
    timebase: TimeBase,
    *,
    weight: Array | None = None,
    max_order: int = 4,
    tol_log10: float = 0.02,
) -> DScaleFit:
    """Fit a D-scale magnitude by a stable minimum-phase rational function of automatic order.

    Parameters
    ----------
    omega_rad_s : ndarray, shape (n_freq,)
        Frequencies (rad/s), positive (below Nyquist for a discrete time base).
    d : ndarray, shape (n_freq,)
        Positive magnitudes.
    timebase : TimeBase
        Time base of the plant the scale is absorbed in.
    weight : ndarray, optional
        Non-negative weights (default 1).
    max_order : int
        Largest order tried.
    tol_log10 : float
        Accept the lowest order with weighted RMS ``log10`` error below this (decades).

    Returns
    -------
    DScaleFit

    Raises
    ------
    DataError
        Non-positive, non-finite data or a bad grid.
    """
    fits = []
    for f in dscale_fits_by_order(omega_rad_s, d, timebase, weight=weight, max_order=max_order):
        fits.append(f)
        if f.error_log10 <= tol_log10:
            return f
    return min(fits, key=lambda f: f.error_log10)
