r"""Automatic parametric overbounds of the perturbation bounds (thesis Sec. 6.3, 8.2).

The thesis shaped the 8th- and 15th-order overbounds of Fig. 6.9 by hand and asks for an
algorithm (Sec. 8.2).  Method (reasoning and measurements in ``docs/overbound.md``):

* ``W(z)`` is a discrete-time filter at the data's sampling time (the time base of the
  identified model, of the dual-Youla interconnection and of the synthesis).  On the unit circle
  ``|W|^2 = R(x) / Q(x)`` with ``R, Q`` polynomials of degree ``n`` (the order) in
  ``x = cos(omega ts)``, in the Chebyshev basis ``T_k(x) = cos(k omega ts)`` (on the uniform
  grid of validation lines, nearly orthogonal).
* Per order, the log-Chebyshev problem ``min t`` s.t. ``gamma_i^2 Q_i <= R_i <= t gamma_i^2
  Q_i`` (:func:`inferctl.validate.logcheb.minimax_ratio`): LP feasibility (HiGHS) and bisection
  on ``log t``, a unique optimal value ``t^*(n)``, non-increasing in ``n`` by construction (the
  parametrizations nest, the bisection of order ``n + 1`` starts from order ``n``'s point).
* The fit used is not an LP vertex but the unique point of a strictly convex problem on the
  relaxed set ``t <= cap_relax * t^*(n)`` (:func:`inferctl.validate.logcheb.central_fit`):
  barrier (central-path) minimizer of the mean log-ratio majorizer, a smooth function of the
  data, strictly inside the cover constraint.
* A stable, minimum-phase ``W`` follows by spectral factorization of ``R`` and ``Q``
  (:func:`spectral_factor`); ``|W|^2 = R / Q`` is checked to :data:`FACTOR_RTOL` and the gain
  is raised, if needed, so that ``|W_i| >= gamma_i`` holds at every data point in floating point.
* Order: the cap ``max_order`` (or the highest order below it that gives a factorizable fit).
  It is not chosen from the data: ``sqrt(t^*(n))`` is non-increasing in ``n``, so the cap's fit
  is the tightest in its worst line, and a data-driven choice of a lower order compares LP
  values with a threshold, which flipped between two BLAS kernels on the same records
  (issue 16).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import ConvergenceError, DataError
from inferctl.validate.logcheb import (
    FitProblem,
    OrderFit,
    central_fit,
    embed,
    minimax_ratio,
    split,
)

__all__ = ["FACTOR_RTOL", "SUGGESTED_WARP", "OrderRow", "Overbound", "OverboundOptions",
           "fit_overbound", "spectral_factor", "unwarp_angle", "unwarp_factor", "warp_angle"]

FArray = NDArray[np.float64]

#: Largest relative error of ``|W|^2`` against ``R / Q`` on the dense check grid that is accepted.
#: The colleague-matrix roots are backward stable (error ~ eps times the coefficient norm);
#: near a root at distance ``d`` from the circle the relative error of ``|B|^2`` grows like
#: ``eps |c| / (|B|^2 d)``, which at the floors of ``R``/``Q`` (1e-10, 1e-8 of the mean) and
#: ``d`` down to 1e-3 is ~1e-5.  The cover itself does not rest on it: it is checked on the
#: final ``W``.
FACTOR_RTOL = 1e-4

#: Warp parameter ``a`` of :func:`warp_angle` measured on the default data (opt-in,
#: ``[validation] overbound_warp``; why not the default: docs/overbound.md).  The light
#: resonances of the default ``W_z`` data (9.3 and 181.5 Hz at ``ts = 1 ms``) sit at
#: ``1 - |p| = 0.0038`` and ``0.0115`` from the circle; the warp stretches distances near ``theta`` by
#: ``(1 - a^2) / (1 - 2 a cos(theta) + a^2)``, 3 near 0 Hz and 0.9 at 181.5 Hz for ``a = 0.5``,
#: which makes the two about equally far (docs/overbound.md, "The warped variable").
SUGGESTED_WARP = 0.5


def warp_angle(theta: ArrayLike, a: float) -> FArray:
    r"""Warped angle ``theta' = arg((z - a) / (1 - a z))`` of ``z = e^{j theta}``, in ``[0, pi]``.

    The Moebius map ``m(z) = (z - a) / (1 - a z)`` (``|a| < 1``) maps the unit circle onto
    itself and the unit disc onto itself, so ``W(z) = W'(m(z))`` has the order of ``W'``, and
    is stable and minimum phase when ``W'`` is.  On the circle
    ``tan(theta' / 2) = (1 + a) / (1 - a) tan(theta / 2)``: for ``a > 0`` the low frequencies
    are stretched (by ``(1 + a) / (1 - a)`` at 0) and the high ones compressed.

    Parameters
    ----------
    theta : array_like
        Angles ``omega ts`` in ``[0, pi]`` (rad per sample).
    a : float
        Warp parameter in ``[0, 1)``.

    Returns
    -------
    ndarray
        ``theta'`` in ``[0, pi]`` (rad per sample), monotone in ``theta``.

    Examples
    --------
    A quarter of the sampling rate with ``a = 0.5``: ``tan(theta' / 2) = 3``.

    >>> round(float(warp_angle(np.pi / 2, 0.5)), 12), round(2 * float(np.arctan(3.0)), 12)
    (2.498091544797, 2.498091544797)
    """
    th = np.asarray(theta, dtype=float)
    if a == 0.0:  # the identity, exactly (the unwarped fit is bit for bit the one before the warp)
        return th.copy()
    return np.asarray(2.0 * np.arctan((1.0 + a) / (1.0 - a) * np.tan(th / 2.0)), dtype=float)


def unwarp_angle(theta_w: ArrayLike, a: float) -> FArray:
    """Inverse of :func:`warp_angle` (the warp with ``-a``), rad per sample."""
    return warp_angle(theta_w, -a)


def unwarp_factor(b_w: FArray, a: float) -> FArray:
    r"""Coefficients in ``z`` of ``B(z) = B'(m(z)) (1 - a z)^n`` for ``B'`` of degree ``n`` in ``z'``.

    With ``z' - r' = (1 + a r') (z - r) / (1 - a z)`` and ``r = (r' + a) / (1 + a r')``, each
    root ``r'`` of ``B'`` maps to the root ``r`` of ``B`` and the gain to
    ``b'_0 prod(1 + a r')``.  A ratio ``N / D`` of two such factors of the same degree is then
    ``N'(m(z)) / D'(m(z))`` exactly (the ``(1 - a z)^n`` cancel); roots inside the circle stay
    inside.

    Parameters
    ----------
    b_w : ndarray, shape (n + 1,)
        Coefficients of ``B'`` in ``z'`` (highest power first, ``b_w[0] != 0``).
    a : float
        Warp parameter.

    Returns
    -------
    ndarray
        Real coefficients of ``B`` in ``z`` (highest power first).
    """
    if a == 0.0:
        return np.asarray(b_w, dtype=float)
    r_w = np.roots(b_w).astype(complex)
    r = (r_w + a) / (1.0 + a * r_w)
    return np.asarray(np.real(b_w[0] * np.prod(1.0 + a * r_w) * np.poly(r)), dtype=float)


@dataclass(frozen=True)
class OverboundOptions:
    """Options of :func:`fit_overbound`.

    Attributes
    ----------
    max_order : int
        Order of the fit (thesis: 8 for ``gamma_u``, 15 for ``gamma_z``); a lower order only
        if this one gives no factorizable fit.
    tightness_target : float
        Median of ``|W| / gamma`` reported as met when at most this.
    cap_relax : float
        The fit lives on ``R / (gamma^2 Q) <= cap_relax * t^*`` (in squared magnitude: 1.5
        allows the largest ratio 22 % above the optimum, in exchange for a lower mean).
    n_dense : int
        Points of the dense positivity grid on ``[0, pi]``.
    gamma_floor : float
        ``gamma`` is floored at this fraction of its maximum in the fit (bounds the dynamic
        range of ``R``); the reported ratios use the unfloored ``gamma``.
    bisection_rtol : float
        Relative width of the final ``t`` bracket.
    warp : float
        Parameter ``a`` in ``[0, 1)`` of the frequency warp :func:`warp_angle`: the problem is
        posed in ``x = cos(theta')``, ``theta' = arg((z - a) / (1 - a z))`` (0: no warp).
        The same order-``n`` weights in exact arithmetic; a better conditioned LP at
        low-frequency resonances (see :data:`SUGGESTED_WARP`, the value measured; off by default).
    slack_margin : float
        Feasibility margin of the bisection's LPs (:attr:`~inferctl.validate.logcheb.FitProblem.slack_margin`;
        :data:`~inferctl.validate.logcheb.SLACK_MARGIN` with the warp; 0 by default).
    peak_weight : float
        Exponent ``p`` of the weights ``max(1, gamma_i / median(gamma))^p`` of the mean
        log-ratio: lines where the bound stands above its typical level (the resonances, where
        robust stability is decided) weigh in proportion (``p = 1``); 0 gives the plain mean.
    """

    max_order: int = 8
    tightness_target: float = 1.5
    cap_relax: float = 1.5
    n_dense: int = 600
    gamma_floor: float = 1e-4
    bisection_rtol: float = 2e-3
    peak_weight: float = 1.0
    warp: float = 0.0
    slack_margin: float = 0.0


@dataclass(frozen=True)
class OrderRow:
    """One order of the scan (magnitudes, not squares).

    Attributes
    ----------
    order : int
        ``n``.
    minimax : float
        ``sqrt(t^*(n))``: the smallest achievable largest ``|W| / gamma`` (non-increasing).
    median, p90, max, geo_mean : float
        Of ``|W| / gamma`` of the fit of this order on the envelope points (``geo_mean``: the
        geometric mean, the fit's own objective).
    n_lp : int
        LPs of the bisection.
    """

    order: int
    minimax: float
    median: float
    p90: float
    max: float
    geo_mean: float
    n_lp: int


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
    per_order : tuple of OrderRow
        The scan: minimax value, median, p90, max per order.
    lift : float
        Gain factor applied after the factorization to restore ``|W| >= gamma`` exactly (1
        when the fit's margin sufficed).
    factor_error : float
        Largest relative error of ``|W|^2`` against ``R / Q`` on the dense grid.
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
    per_order: tuple[OrderRow, ...] = field(default=())
    lift: float = 1.0
    factor_error: float = 0.0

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
        Roots at ``z = 0`` (a lower effective degree) are listed with ``-inf`` real part as None.
        """
        ts = float(self.weight.dt)
        zs, ps = np.roots(self.numerator), np.roots(self.denominator)

        def conv(r: NDArray[np.generic]) -> list[list[float | None]]:
            out: list[list[float | None]] = []
            for v in r.astype(complex):
                if v == 0:
                    out.append([None, 0.0])
                    continue
                s_hz = np.log(v) / (2 * np.pi * ts)
                out.append([float(s_hz.real), float(s_hz.imag)])
            return out

        return {"zeros_hz": conv(zs), "poles_hz": conv(ps),
                "gain": float(self.numerator[0] / self.denominator[0]), "ts_s": ts}


def spectral_factor(c: FArray) -> FArray:
    """Minimum-phase ``B(z)`` (degree n, real) with ``|B(e^{j t})|^2 = sum_k c_k cos(k t)``.

    The roots ``x_k`` of the polynomial in ``x = cos t`` (colleague matrix, well conditioned in
    the Chebyshev basis) map to ``z_k + 1/z_k = 2 x_k``; the root inside the unit circle of each
    pair gives ``B = b_0 prod (z - z_k)`` because ``x - x_k = -(z - z_k)(1/z - z_k) / (2 z_k)``
    and, for a conjugate-closed set, ``prod (1/z - z_k) = conj(prod (z - z_k))`` on ``|z| = 1``.
    Top coefficients below ``1e-14`` of the sum of magnitudes lower the degree ``d``; the factor
    is then padded with ``n - d`` roots at ``z = 0``.  The gain ``b_0`` matches the mean of
    ``log |B|^2`` and of the polynomial on a grid of ``4 n + 8`` points in ``t``.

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
    c = np.asarray(c, dtype=float)
    n = c.size - 1
    t_grid = np.linspace(0.0, np.pi, 4 * n + 8)
    vals = cheb.chebval(np.cos(t_grid), c)
    if np.any(vals <= 0):
        raise DataError("spectral factorization: the polynomial is not positive on the unit circle")
    d = n
    while d > 0 and abs(c[d]) <= 1e-14 * float(np.sum(np.abs(c))):
        d -= 1
    if d == 0:
        b = np.concatenate([[1.0], np.zeros(n)])
    else:
        xr = cheb.chebroots(c[: d + 1]).astype(complex)
        sq = np.sqrt(xr * xr - 1.0)
        z1, z2 = xr + sq, xr - sq
        zk = np.where(np.abs(z1) < np.abs(z2), z1, z2)
        if np.any(np.abs(zk) >= 1.0 - 1e-13):
            raise DataError("spectral factorization: a root on the unit circle; the polynomial is "
                            "not positive on it")
        b = np.concatenate([np.real(np.poly(zk)), np.zeros(n - d)])
    mag2 = np.abs(np.polyval(b, np.exp(1j * t_grid))) ** 2
    b = b * np.exp(0.5 * float(np.mean(np.log(vals) - np.log(mag2))))
    return np.asarray(b, dtype=float)


def _factor_order(y: FArray, n: int, theta_w_check: FArray, a: float
                  ) -> tuple[FArray, FArray, float]:
    """Numerator and denominator of ``W`` in ``z`` from the fit ``y``, and the factorization error.

    The factors are found in the warped variable ``z'`` and mapped to ``z``
    (:func:`unwarp_factor`); the error compares ``|W(e^{j theta})|^2`` with ``R / Q`` at
    ``cos(theta')`` on the check grid ``theta_w_check`` (warped angles).
    """
    r, q = split(y, n)
    num, den = unwarp_factor(spectral_factor(r), a), unwarp_factor(spectral_factor(q), a)
    x_check = np.cos(theta_w_check)
    # unwarped: the angles as the fit before the warp took them (arccos of the cosines), so the
    # default fit stays bit for bit the same
    zc = np.exp(1j * (np.arccos(np.clip(x_check, -1, 1)) if a == 0.0
                      else unwarp_angle(theta_w_check, a)))
    w2 = np.abs(np.polyval(num, zc) / np.polyval(den, zc)) ** 2
    err = float(np.max(np.abs(w2 / (cheb.chebval(x_check, r) / cheb.chebval(x_check, q)) - 1)))
    return num, den, err


def _ratios(num: FArray, den: FArray, w: FArray, g: FArray, ts: float) -> FArray:
    z = np.exp(1j * w * ts)
    return np.asarray(np.abs(np.polyval(num, z) / np.polyval(den, z)) / g, dtype=float)


def fit_overbound(omega_rad_s: ArrayLike, gamma: ArrayLike, ts_s: float, *,
                  envelope_omega_rad_s: ArrayLike | None = None,
                  envelope_gamma: ArrayLike | None = None,
                  options: OverboundOptions | None = None) -> Overbound:
    """Log-Chebyshev-optimal stable minimum-phase ``W(z)`` with ``|W| >= gamma`` at every point.

    Parameters
    ----------
    omega_rad_s, gamma : array_like, shape (P,)
        All data points (every data set, possibly repeated frequencies) in rad/s, and the
        bound to be covered there (``gamma >= 0``).
    ts_s : float
        Sampling time of ``W``.
    envelope_omega_rad_s, envelope_gamma : array_like, optional
        The envelope (maximum over the data sets per frequency): the points the LP constrains
        and where tightness is measured; default: the data points.
    options : OverboundOptions, optional
        Orders, order rule, target.

    Returns
    -------
    Overbound

    Raises
    ------
    DataError
        NaN, negative ``gamma``, frequencies beyond Nyquist, or no positive ``gamma``.
    ConvergenceError
        If no order gives a fit.
    """
    opt = options or OverboundOptions()
    w = as_array(omega_rad_s, "omega_rad_s", ndim=1)
    g = as_array(gamma, "gamma", shape=(w.size,))
    if np.any(g < 0) or not np.any(g > 0):
        raise DataError("gamma must be non-negative with at least one positive value")
    if np.any(w * ts_s > np.pi * (1 + 1e-12)) or np.any(w < 0):
        raise DataError("frequencies must lie in [0, Nyquist]")
    if opt.max_order < 1 or opt.cap_relax <= 1 or not 0.0 <= opt.warp < 1.0 or opt.slack_margin < 0:
        raise DataError("overbound options: max_order >= 1, cap_relax > 1, 0 <= warp < 1 and "
                        "slack_margin >= 0 are needed")
    we = w if envelope_omega_rad_s is None else as_array(envelope_omega_rad_s, "envelope_omega_rad_s")
    ge = g if envelope_gamma is None else as_array(envelope_gamma, "envelope_gamma", shape=(we.size,))
    # the envelope must cover every data point (it is the maximum over the data sets)
    pos = ge > 0
    gmax = float(np.max(ge))
    g2 = np.maximum((ge[pos] / gmax) ** 2, opt.gamma_floor ** 2)
    # R >= 1e-4 of the smallest gamma^2 everywhere (R = |W|^2 Q with Q down to ~1e-3 of its
    # mean at the data's notches): no zero of W much closer to the circle than the data ask
    # for (between lines and at Nyquist the mean log-ratio would otherwise push R to 0)
    # the problem in the warped variable (x = cos(theta'); dense and check grids uniform in theta')
    prob = FitProblem(np.cos(warp_angle(we[pos] * ts_s, opt.warp)), g2,
                      np.cos(np.linspace(0.0, np.pi, opt.n_dense)), r_min=1e-4 * float(np.min(g2)),
                      slack_margin=opt.slack_margin)
    theta_w_check = np.linspace(0.0, np.pi, 4 * opt.n_dense + 1)
    # weights of the mean log-ratio: lines above the median bound weigh (g / median)^p
    wts = np.maximum(1.0, ge[pos] / float(np.median(ge[pos]))) ** opt.peak_weight
    rows: list[OrderRow] = []
    fits: dict[int, tuple[FArray, FArray, float]] = {}
    prev: OrderFit | None = None
    for n in range(1, int(opt.max_order) + 1):
        warm = {}
        if prev is not None:
            y_up = prev.y_vertex
            for k in range(prev.order, n):
                y_up = embed(y_up, k)
            warm = {"t_hi": prev.t_opt, "y_hi": y_up}
        try:
            of = minimax_ratio(prob, n, rtol=opt.bisection_rtol, **warm)  # type: ignore[arg-type]
        except ConvergenceError:
            continue
        prev = of
        y = central_fit(prob, n, opt.cap_relax * of.t_opt, weights=wts)
        if y is None:
            continue
        try:
            num, den, err = _factor_order(y, n, theta_w_check, opt.warp)
        except DataError:
            continue
        if err > FACTOR_RTOL:
            continue
        rat = _ratios(num * gmax, den, we[pos], ge[pos], ts_s)
        rows.append(OrderRow(n, float(np.sqrt(of.t_opt)), float(np.median(rat)),
                             float(np.percentile(rat, 90)), float(np.max(rat)),
                             float(np.exp(np.mean(np.log(rat)))), of.n_lp))
        fits[n] = (num * gmax, den, err)
    if not rows:
        raise ConvergenceError(f"no feasible, factorizable overbound up to order {opt.max_order}")
    # order: the highest that gives a fit (the cap, normally); no choice is made from the data.
    # The smallest achievable largest ratio sqrt(t*) is non-increasing in the order (nested
    # parametrizations), so the cap's fit is the tightest in its worst line.  A rule that picks
    # a lower order "within 5 % of the best" compares LP bisection values with a threshold: on
    # the same records under two OpenBLAS kernels it chose W_z of order 14 and 11 (issue 16),
    # because the high-order log-Chebyshev LPs are ill conditioned (their minimax values moved
    # by up to 5 % between the kernels at orders 11-12).
    chosen = rows[-1]
    num, den, err = fits[chosen.order]
    pos_d = g > 0
    need = float(np.max(g[pos_d] / _ratios(num, den, w[pos_d], np.ones(int(pos_d.sum())), ts_s)))
    lift = max(1.0, need * (1 + 1e-12))  # exact cover in floating point (normally 1)
    num = num * lift
    rat_e = _ratios(num, den, we[pos], ge[pos], ts_s)
    min_ratio = float(np.min(_ratios(num, den, w[pos_d], g[pos_d], ts_s)))
    W = control.ss(control.tf(num, den, ts_s))
    med = float(np.median(rat_e))
    return Overbound(
        W, chosen.order, num, den, med, float(np.percentile(rat_e, 90)), min_ratio,
        bool(med <= opt.tightness_target), np.asarray([r.order for r in rows]),
        np.asarray([r.median for r in rows]),
        "log-Chebyshev LP bisection (HiGHS) on |W|^2 = R/Q in the Chebyshev basis of "
        + ("cos(omega ts)" if opt.warp == 0 else f"cos(theta'), theta' warped with a = {opt.warp:g}")
        + ", central-path fit on the relaxed optimal set, spectral factorization; "
        "the highest order that factorizes (the cap)",
        tuple(rows), lift, err)
