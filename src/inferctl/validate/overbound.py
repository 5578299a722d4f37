r"""Automatic parametric overbounds of the perturbation bounds (thesis Sec. 6.3, 8.2).

The thesis shaped the 8th- and 15th-order overbounds of Fig. 6.9 by hand and asks for an
algorithm (Sec. 8.2).  Method (see ``docs/validation.md`` for the reasoning):

* The weight is a discrete-time filter ``W(z)`` at the data's sampling time (the time base of
  the identified model and of the synthesis).  Its squared magnitude on the unit circle is a
  ratio of two polynomials in ``x = cos(omega ts)`` of degree ``n`` (the order):
  ``|W|^2 = R(x) / Q(x)``, written in the Chebyshev basis ``T_k(x) = cos(k omega ts)`` -- an
  orthogonal, perfectly conditioned basis on the whole band (no powers of ``omega``).
* ``R(x_i) >= gamma_i^2 Q(x_i)`` at every data point is *linear* in the coefficients, so the
  overbound is a linear program (HiGHS via ``scipy.optimize.linprog``).  Positivity of ``Q``
  (``>= q_min``) and of ``R`` (``>= r_min > 0``) on a dense grid keeps poles and zeros off the
  unit circle.  The objective is the mean relative excess ``sum (R_i / gamma_i^2 - Q_i) /
  Q_i^{prev}`` over the envelope points, re-weighted with the previous denominator
  (Sanathanan-Koerner style, a few iterations), i.e. the mean of ``|W_i|^2 / gamma_i^2 - 1``.
* A stable, minimum-phase ``W`` follows by spectral factorization of ``R`` and ``Q`` (roots of
  the palindromic Laurent polynomials, those inside the unit circle); the gain is finally raised
  so that ``min |W_i| / gamma_i >= 1`` holds exactly at every data point.
* Orders ``1 .. max_order`` are tried; the lowest whose median ratio is within the target wins
  (else the tightest).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import ConvergenceError, DataError

__all__ = ["Overbound", "OverboundOptions", "fit_overbound", "spectral_factor"]

FArray = NDArray[np.float64]


@dataclass(frozen=True)
class OverboundOptions:
    """Options of :func:`fit_overbound`.

    Attributes
    ----------
    max_order : int
        Highest order tried (thesis: 8 for ``gamma_u``, 15 for ``gamma_z``).
    tightness_target : float
        Accept the lowest order whose median of ``|W| / gamma`` is at most this.
    n_reweight : int
        LP re-weighting iterations per order.
    n_dense : int
        Points of the dense positivity grid on ``[0, pi]``.
    """

    max_order: int = 8
    tightness_target: float = 1.5
    n_reweight: int = 6
    n_dense: int = 600


@dataclass(frozen=True, eq=False)
class Overbound:
    """A stable, minimum-phase discrete-time weight with ``|W| >= gamma`` at every data point.

    Attributes
    ----------
    weight : control.StateSpace
        ``W(z)`` (SISO, time base ``ts_s``).
    order : int
        Its order.
    numerator, denominator : ndarray
        Coefficients in ``z`` (highest power first).
    tightness_median, tightness_p90 : float
        Median and 90th percentile of ``|W| / gamma`` over the envelope points with ``gamma > 0``.
    min_ratio : float
        Minimum of ``|W| / gamma`` over all data points with ``gamma > 0`` (``>= 1``).
    met_target : bool
        Whether the median is within the target.
    orders_tried, medians : ndarray
        The order scan and the median ratio of each order.
    method : str
        Short description of the method.
    """

    weight: control.StateSpace
    order: int
    numerator: FArray
    denominator: FArray
    tightness_median: float
    tightness_p90: float
    min_ratio: float
    met_target: bool
    orders_tried: NDArray[np.int_]
    medians: FArray
    method: str

    def magnitude(self, omega_rad_s: ArrayLike) -> FArray:
        """``|W(exp(j omega ts))|`` on a grid.

        Parameters
        ----------
        omega_rad_s : array_like
            Grid in rad/s.

        Returns
        -------
        ndarray
        """
        w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
        z = np.exp(1j * w * float(self.weight.dt))
        return np.abs(np.polyval(self.numerator, z) / np.polyval(self.denominator, z))

    def zpk_hz(self) -> dict[str, object]:
        """Zeros and poles as s-plane equivalents ``ln(z) / (2 pi ts)`` in Hz (complex), and the gain.

        ``gain`` is the leading coefficient ``k`` of ``W(z) = k prod(z - z_i) / prod(z - p_i)``.
        """
        ts = float(self.weight.dt)
        zs, ps = np.roots(self.numerator), np.roots(self.denominator)
        def conv(r: NDArray[np.generic]) -> list[list[float]]:
            s_hz = np.log(r.astype(complex)) / (2 * np.pi * ts)
            return [[float(v.real), float(v.imag)] for v in s_hz]

        return {"zeros_hz": conv(zs), "poles_hz": conv(ps),
                "gain": float(self.numerator[0] / self.denominator[0]), "ts_s": ts}


def spectral_factor(c: FArray) -> FArray:
    """Minimum-phase ``B(z)`` (degree n, real) with ``|B(e^{j t})|^2 = sum_k c_k cos(k t)``.

    Parameters
    ----------
    c : ndarray, shape (n + 1,)
        Chebyshev coefficients of a polynomial in ``x = cos t`` that is positive on ``[-1, 1]``.

    Returns
    -------
    ndarray
        Coefficients of ``B`` in ``z`` (highest power first), roots inside the unit circle.

    Raises
    ------
    DataError
        If the polynomial is not positive on the unit circle (roots on it).
    """
    n = c.size - 1
    if n == 0:
        return np.array([np.sqrt(c[0])])
    lau = np.concatenate([c[:0:-1] / 2, [c[0]], c[1:] / 2])  # z^n P(z), degree 2n
    roots = np.roots(lau[::-1])
    inside = roots[np.abs(roots) < 1.0]
    if inside.size != n:
        raise DataError(f"spectral factorization: {inside.size} of {n} root pairs inside the "
                        "unit circle; the polynomial is not positive on it")
    b = np.real(np.poly(inside))
    val = cheb.chebval(1.0, c)  # |B(1)|^2
    b *= np.sqrt(val) / abs(np.polyval(b, 1.0))
    return np.asarray(b, dtype=float)


def _lp(Vd: FArray, g2: FArray, Vobj: FArray, w_r: FArray, w_q: FArray, Vg: FArray,
        r_min: float, q_min: float) -> FArray | None:
    """Solve one LP in ``[r; q]``: minimize ``sum w_r R_i - w_q Q_i`` (None: infeasible)."""
    n1 = Vd.shape[1]
    cost = np.concatenate([w_r @ Vobj, -(w_q @ Vobj)])
    A_ub = np.vstack([
        np.hstack([-Vd / g2[:, None], Vd]),  # R / g^2 - Q >= 0 at the data points (rows O(1))
        np.hstack([-Vg, np.zeros_like(Vg)]),  # R >= r_min on the dense grid
        np.hstack([np.zeros_like(Vg), -Vg]),  # Q >= q_min on the dense grid
    ])
    b_ub = np.concatenate([np.zeros(Vd.shape[0]), -r_min * np.ones(Vg.shape[0]),
                           -q_min * np.ones(Vg.shape[0])])
    A_eq = np.zeros((1, 2 * n1))
    A_eq[0, n1] = 1.0  # q_0 = 1: the mean of Q over the circle
    res = scipy.optimize.linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=[1.0],
                                 bounds=[(None, None)] * (2 * n1), method="highs")
    return np.asarray(res.x) if res.status == 0 else None


def _order_fit(n: int, xd: FArray, g2d: FArray, xo: FArray, g2o: FArray, xg: FArray,
               opt: OverboundOptions, r_min: float, q_min: float
               ) -> tuple[float, FArray, FArray] | None:
    """Best ``(median ratio, num, den)`` of order ``n`` over the re-weighting iterations."""
    Vd, Vo, Vg = (np.asarray(cheb.chebvander(x, n), dtype=np.float64) for x in (xd, xo, xg))
    w_r, w_q = 1.0 / g2o, np.ones(xo.size)  # first pass: mean of |W|^2 / gamma^2 - 1
    best = None
    for _ in range(opt.n_reweight):
        sol = _lp(Vd, g2d, Vo, w_r, w_q, Vg, r_min, q_min)
        if sol is None:
            break
        r, q = sol[: n + 1], sol[n + 1:]
        Rp, Qp = np.maximum(Vo @ r, r_min), np.maximum(Vo @ q, q_min)
        # next pass: linearized mean log-ratio  sum R_i / Rp_i - Q_i / Qp_i
        w_r, w_q = 1.0 / Rp, 1.0 / Qp
        try:
            num, den = spectral_factor(r), spectral_factor(q)
        except DataError:
            continue
        zo = np.exp(1j * np.arccos(np.clip(xo, -1, 1)))
        ratio = np.abs(np.polyval(num, zo) / np.polyval(den, zo)) / np.sqrt(g2o)
        med = float(np.median(ratio))
        if best is None or med < best[0]:
            best = (med, num, den)
    return best


def fit_overbound(omega_rad_s: ArrayLike, gamma: ArrayLike, ts_s: float, *,
                  envelope_omega_rad_s: ArrayLike | None = None,
                  envelope_gamma: ArrayLike | None = None,
                  options: OverboundOptions | None = None) -> Overbound:
    """Lowest-order stable minimum-phase ``W(z)`` with ``|W| >= gamma`` at every point (LP).

    Parameters
    ----------
    omega_rad_s, gamma : array_like, shape (P,)
        All data points (every data set, possibly repeated frequencies) in rad/s, and the
        bound to be covered there (``gamma >= 0``).
    ts_s : float
        Sampling time of ``W``.
    envelope_omega_rad_s, envelope_gamma : array_like, optional
        The envelope (maximum over the data sets per frequency) on which tightness is
        measured and optimized, and which the LP covers; default: the data points.
    options : OverboundOptions, optional
        Orders and target.

    Returns
    -------
    Overbound

    Raises
    ------
    DataError
        NaN, negative ``gamma``, frequencies beyond Nyquist, or no positive ``gamma``.
    ConvergenceError
        If no order gives a feasible, factorizable LP solution.
    """
    opt = options or OverboundOptions()
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    g = as_array(gamma, "gamma", shape=(w.size,))
    if np.any(g < 0) or not np.any(g > 0):
        raise DataError("gamma must be non-negative with at least one positive value")
    if np.any(w * ts_s > np.pi * (1 + 1e-12)) or np.any(w < 0):
        raise DataError("frequencies must lie in [0, Nyquist]")
    we = w if envelope_omega_rad_s is None else as_array(envelope_omega_rad_s, "envelope_omega_rad_s")
    ge = g if envelope_gamma is None else as_array(envelope_gamma, "envelope_gamma", shape=(we.size,))
    pos = ge > 0
    gmax = float(np.max(ge))
    # normalized bound, floored at 1e-3 of its maximum: |W| spans at most three decades, which
    # keeps the spectral factors accurate (tiny gamma are covered with room to spare)
    gn2 = np.maximum((ge / gmax) ** 2, 1e-6)
    xo, g2o = np.cos(we[pos] * ts_s), gn2[pos]
    xg = np.cos(np.linspace(0.0, np.pi, opt.n_dense))
    q_min, r_min = 1e-3, 1e-7
    orders, medians = [], []
    best = chosen = None
    for n in range(1, int(opt.max_order) + 1):
        fit = _order_fit(n, np.cos(we * ts_s), gn2, xo, g2o, xg, opt, r_min, q_min)
        if fit is None:
            continue
        orders.append(n)
        medians.append(fit[0])
        if best is None or fit[0] < best[1][0]:
            best = (n, fit)
        if fit[0] <= opt.tightness_target:
            chosen = (n, fit)
            break
    if best is None:
        raise ConvergenceError(f"no feasible overbound up to order {opt.max_order}")
    n, (_, num, den) = chosen or best
    num = num * gmax
    z_d, z_e = np.exp(1j * w * ts_s), np.exp(1j * we * ts_s)
    mag_d = np.abs(np.polyval(num, z_d) / np.polyval(den, z_d))
    need = np.max(np.where(g > 0, g / np.maximum(mag_d, 1e-300), 0.0))
    lift = max(1.0, float(need)) * (1 + 1e-12)  # exact cover despite LP / root rounding
    num = num * lift
    mag_d = mag_d * lift
    mag_e = np.abs(np.polyval(num, z_e) / np.polyval(den, z_e))
    ratio_e = mag_e[pos] / ge[pos]
    W = control.ss(control.tf(num, den, ts_s))
    return Overbound(
        W, n, num, den, float(np.median(ratio_e)), float(np.percentile(ratio_e, 90)),
        float(np.min(mag_d[g > 0] / g[g > 0])), bool(np.median(ratio_e) <= opt.tightness_target),
        np.asarray(orders), np.asarray(medians),
        "LP (HiGHS) on |W|^2 = R/Q in the Chebyshev basis of cos(omega ts), re-weighted to the "
        "mean log-ratio, spectral factorization; lowest order meeting the median target")
