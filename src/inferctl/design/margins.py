"""Classical stability margins of a SISO loop ``L = Gy K`` (thesis Table 4.1, Fig. 4.6).

* gain margin ``1/|L(j w_pc)|`` at a phase crossover (``arg L = -180 deg``), in dB;
* phase margin ``arg L(j w_c) + 180 deg`` at a gain crossover (``|L| = 1``);
* modulus margin: the peak of the sensitivity ``|S| = 1/|1 + L|``, reported in dB as in
  Table 4.1 ("8.64 dB at 38 Hz" means ``max |S| = 8.64 dB``, i.e. the Nyquist curve keeps
  a distance ``10^(-8.64/20)`` from -1).

Where several crossings exist, the reported gain margin is the one closest to 0 dB and the
phase margin the one smallest in magnitude (the conventions of python-control's
``stability_margins``); all crossings are kept in the result.  Phase margins are given in
``[-180, 180)`` deg.

Two entry points: :func:`margins_from_frd` works on sampled data (a measured FRF) and
locates each crossing between grid points by linear interpolation in ``log omega`` of
``log|L|`` (gain crossing) or of ``arg(-L)`` (phase crossing), and the peak of ``|S|`` by a
parabola in ``log omega`` through the three points around the grid maximum.
:func:`margins_from_model` evaluates a model (python-control system or a callable
``L(omega_rad_s)``) on a dense logarithmic grid and refines every crossing with Brent's
root finder and every peak of ``|S|`` with bounded golden-section/Brent minimization.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray
from scipy import optimize

from inferctl._checks import as_array
from inferctl.errors import DataError, ShapeError
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["Margins", "loop_frd", "margins", "margins_from_frd", "margins_from_model"]

_TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Margins:
    """Stability margins of a loop (Table 4.1).  Frequencies in Hz.

    Attributes
    ----------
    gain_margin_db : float
        ``-20 log10 |L|`` at the phase crossover closest to 0 dB (``inf`` if none).
    gain_margin_hz : float
        Its frequency (``nan`` if none).
    phase_margin_deg : float
        ``arg L + 180`` in ``[-180, 180)`` at the gain crossover with the smallest |margin|
        (``inf`` if no gain crossover).
    phase_margin_hz : float
        Its frequency (``nan`` if none).
    modulus_margin_db : float
        ``max |S|`` in dB, ``S = 1/(1 + L)``.
    modulus_margin_hz : float
        Frequency of the peak of ``|S|``.
    crossover_hz : float
        The first (lowest) gain crossover ``|L| = 1`` (``nan`` if none).
    gain_crossovers_hz, phase_crossovers_hz : tuple of float
        All gain and phase crossovers found.
    """

    gain_margin_db: float
    gain_margin_hz: float
    phase_margin_deg: float
    phase_margin_hz: float
    modulus_margin_db: float
    modulus_margin_hz: float
    crossover_hz: float
    gain_crossovers_hz: tuple[float, ...] = ()
    phase_crossovers_hz: tuple[float, ...] = ()

    @property
    def sensitivity_peak(self) -> float:
        """``max |S|`` as a ratio."""
        return float(10 ** (self.modulus_margin_db / 20))


def loop_frd(gy: FrequencyResponse, K: control.LTI | FrequencyResponse) -> FrequencyResponse:
    """Loop ``L = Gy K`` on the grid of ``gy`` (SISO; ``K`` evaluated in ``gy``'s time base).

    Parameters
    ----------
    gy : FrequencyResponse
        SISO plant FRF.
    K : control.LTI or FrequencyResponse
        SISO controller (a model, or data on the same grid).

    Returns
    -------
    FrequencyResponse
        The loop on ``gy``'s grid.
    """
    if gy.shape != (1, 1):
        raise ShapeError(f"loop_frd needs a SISO Gy, got shape {gy.shape}; select it with gy['y', 'u']")
    if isinstance(K, FrequencyResponse):
        gy.at_grid_of(K)
        kd = K.data
    else:
        pts = np.array([gy.timebase.point(w) for w in gy.omega_rad_s])
        kd = np.moveaxis(np.asarray(K(pts, squeeze=False)), -1, 0)
    if kd.shape[1:] != (1, 1):
        raise ShapeError(f"K must be SISO, got {kd.shape[1:]}")
    return gy.with_data(gy.data * kd, outputs=("L",), inputs=("e",))


# ---------------------------------------------------------------------- core
def _wrap180(deg: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
    return np.remainder(deg, 360.0) - 180.0


def _select(
    w_pc: list[float], gm: list[float], w_c: list[float], pm: list[float],
    w_ms: float, s_peak: float,
) -> Margins:
    if gm:
        with np.errstate(divide="ignore"):
            gdb = -20.0 * np.log10(np.asarray(gm))  # gm holds |L| at the crossing
        k = int(np.argmin(np.abs(gdb)))
        gain_db, gain_hz = float(gdb[k]), w_pc[k] / _TWO_PI
    else:
        gain_db, gain_hz = float("inf"), float("nan")
    if pm:
        k = int(np.argmin(np.abs(pm)))
        pm_deg, pm_hz = float(pm[k]), w_c[k] / _TWO_PI
    else:
        pm_deg, pm_hz = float("inf"), float("nan")
    return Margins(
        gain_margin_db=gain_db,
        gain_margin_hz=gain_hz,
        phase_margin_deg=pm_deg,
        phase_margin_hz=pm_hz,
        modulus_margin_db=float(20.0 * np.log10(s_peak)),
        modulus_margin_hz=w_ms / _TWO_PI,
        crossover_hz=(min(w_c) / _TWO_PI) if w_c else float("nan"),
        gain_crossovers_hz=tuple(float(w) / _TWO_PI for w in sorted(w_c)),
        phase_crossovers_hz=tuple(float(w) / _TWO_PI for w in sorted(w_pc)),
    )


def _validate(omega: NDArray, L: NDArray) -> tuple[NDArray, NDArray]:
    w = as_array(omega, "omega_rad_s", ndim=1)
    lv = as_array(L, "L", ndim=1, dtype=complex)
    if w.shape != lv.shape:
        raise ShapeError(f"omega_rad_s {w.shape} and L {lv.shape} must have equal lengths")
    if w.size < 3:
        raise DataError(f"need at least 3 frequencies to compute margins, got {w.size}")
    if np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise DataError("omega_rad_s must be positive and strictly increasing (log-frequency interpolation)")
    if np.any(lv == 0):
        raise DataError("L is exactly zero at some frequency; margins are undefined there")
    return w, lv


def _crossings_sampled(
    w: NDArray, lv: NDArray, refine: Callable[[float], complex] | None
) -> tuple[list[float], list[float], list[float], list[float], float, float]:
    """Return (w_pc, |L| at pc, w_c, PM, w_ms, max|S|) from samples, refined if possible."""
    k: int | np.integer[Any]  # crossing indices from np.nonzero, then the argmin of |1+L|
    lw = np.log(w)
    g = np.log(np.abs(lv))
    # --- gain crossovers: log|L| changes sign
    w_c: list[float] = []
    pm: list[float] = []
    for k in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
        if refine is not None:
            wk = optimize.brentq(lambda x: np.log(abs(refine(x))), w[k], w[k + 1], xtol=1e-14 * w[k])
            ph = np.degrees(np.angle(refine(wk)))
        else:
            t = g[k] / (g[k] - g[k + 1])
            wk = float(np.exp(lw[k] + t * (lw[k + 1] - lw[k])))
            dph = np.angle(lv[k + 1] / lv[k])  # shortest increment between the samples
            ph = np.degrees(np.angle(lv[k]) + t * dph)
        w_c.append(float(wk))
        pm.append(float(_wrap180(ph)))
    # --- phase crossovers: arg(-L) changes sign where Re L < 0
    a = np.angle(-lv)
    w_pc: list[float] = []
    mag_pc: list[float] = []
    for k in np.nonzero(np.sign(a[:-1]) != np.sign(a[1:]))[0]:
        if abs(a[k] - a[k + 1]) > np.pi:  # wrap of arg(-L) (L crossing the positive real axis)
            continue
        if refine is not None:
            wk = optimize.brentq(lambda x: np.angle(-refine(x)), w[k], w[k + 1], xtol=1e-14 * w[k])
            mk = abs(refine(wk))
        else:
            t = a[k] / (a[k] - a[k + 1]) if a[k] != a[k + 1] else 0.0
            wk = float(np.exp(lw[k] + t * (lw[k + 1] - lw[k])))
            mk = float(np.exp(g[k] + t * (g[k + 1] - g[k])))
        w_pc.append(float(wk))
        mag_pc.append(float(mk))
    # --- modulus margin: peak of |S| = 1/|1+L|
    d = np.log(np.abs(1.0 + lv))
    k = int(np.argmin(d))
    w_ms, d_min = float(w[k]), float(d[k])
    if 0 < k < w.size - 1:
        if refine is not None:
            res = optimize.minimize_scalar(
                lambda x: abs(1.0 + refine(np.exp(x))),
                bounds=(lw[k - 1], lw[k + 1]),
                method="bounded",
                options={"xatol": 1e-12, "maxiter": 500},
            )
            if res.fun < np.exp(d_min):
                w_ms, d_min = float(np.exp(res.x)), float(np.log(res.fun))
        else:
            x0, x1, x2 = lw[k - 1 : k + 2]
            y0, y1, y2 = d[k - 1 : k + 2]
            den = (x0 - x1) * (x0 - x2) * (x1 - x2)
            A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
            B = (x2**2 * (y0 - y1) + x1**2 * (y2 - y0) + x0**2 * (y1 - y2)) / den
            if A > 0:
                xv = -B / (2 * A)
                if x0 <= xv <= x2:
                    C = y1 - A * x1**2 - B * x1
                    w_ms, d_min = float(np.exp(xv)), float(min(A * xv**2 + B * xv + C, d_min))
    return w_pc, mag_pc, w_c, pm, w_ms, float(np.exp(-d_min))


def margins_from_frd(L: FrequencyResponse | tuple[NDArray, NDArray]) -> Margins:
    """Margins of a sampled loop FRF (Table 4.1 from the measured FRF, Fig. 4.6).

    Parameters
    ----------
    L : FrequencyResponse or (omega_rad_s, values)
        The loop ``L = Gy K`` (SISO) on a grid of positive, increasing frequencies.
        Build it with :func:`loop_frd`.

    Notes
    -----
    Crossings between grid points are interpolated linearly in ``log omega`` (of
    ``log|L|`` and of the phase); the accuracy is that of the grid (second order in the
    spacing).  The grid must resolve resonances near the crossings.

    Returns
    -------
    Margins
        Gain, phase and modulus margins at the grid's resolution.
    """
    if isinstance(L, FrequencyResponse):
        if L.shape != (1, 1):
            raise ShapeError(f"margins need a SISO loop, got shape {L.shape}")
        w, lv = L.omega_rad_s, L.data[:, 0, 0]
        keep = w > 0
        w, lv = w[keep], lv[keep]
    else:
        w, lv = L
    w, lv = _validate(np.asarray(w), np.asarray(lv))
    return _select(*_crossings_sampled(w, lv, None))


def _default_grid(sys: control.LTI, n_grid: int) -> NDArray[np.float64]:
    tb = timebase_of(sys)
    pz = np.concatenate([np.atleast_1d(control.poles(sys)), np.atleast_1d(control.zeros(sys))])
    if isinstance(tb, Discrete):
        pz = pz[np.abs(pz) > 0]
        pz = np.abs(np.log(pz.astype(complex))) / tb.ts_s
    mags = np.abs(pz)
    mags = mags[np.isfinite(mags) & (mags > 1e-8)]
    lo = (mags.min() / 100.0) if mags.size else 1e-2
    hi = (mags.max() * 100.0) if mags.size else 1e4
    if isinstance(tb, Discrete):
        hi = tb.nyquist_rad_s * (1 - 1e-9)
        lo = min(lo, hi / 1e4)
    return np.geomspace(lo, hi, n_grid)


def margins_from_model(
    L: control.LTI | Callable[[NDArray[np.float64]], NDArray[np.complex128]],
    *,
    f_min_hz: float | None = None,
    f_max_hz: float | None = None,
    n_grid: int = 4000,
) -> Margins:
    """Margins of a loop model, refined between grid points (Brent root finding / minimization).

    Parameters
    ----------
    L : control.LTI or callable
        SISO loop ``Gy K`` (continuous or discrete), or a function returning
        ``L(j omega)`` for an array of ``omega_rad_s`` (e.g. a loop with a time delay).
    f_min_hz, f_max_hz : float, optional
        Grid limits in Hz (required for a callable).  For a system the default spans two
        decades beyond its poles and zeros (up to the Nyquist frequency in discrete time).
    n_grid : int
        Number of log-spaced grid points before refinement.

    Returns
    -------
    Margins
        Gain, phase and modulus margins, refined between grid points.
    """
    fun: Callable[[NDArray[np.float64]], NDArray[np.complex128]]  # the loop L(j omega) on a grid
    if isinstance(L, control.LTI):
        if (L.noutputs, L.ninputs) != (1, 1):
            raise ShapeError(f"margins need a SISO loop, got {L.noutputs}x{L.ninputs}")
        tb = timebase_of(L)
        sys = L

        def fun(omega: NDArray[np.float64]) -> NDArray[np.complex128]:
            om = np.atleast_1d(np.asarray(omega, dtype=float))
            pts = np.exp(1j * om * tb.ts_s) if isinstance(tb, Discrete) else 1j * om
            return np.asarray(sys(pts)).reshape(-1)

        grid = _default_grid(L, n_grid)
        if f_min_hz is not None or f_max_hz is not None:
            lo = _TWO_PI * f_min_hz if f_min_hz is not None else grid[0]
            hi = _TWO_PI * f_max_hz if f_max_hz is not None else grid[-1]
            grid = np.geomspace(lo, hi, n_grid)
    else:
        if f_min_hz is None or f_max_hz is None:
            raise DataError("give f_min_hz and f_max_hz for a callable loop")
        fun = L
        grid = np.geomspace(_TWO_PI * f_min_hz, _TWO_PI * f_max_hz, n_grid)
    w, lv = _validate(grid, np.asarray(fun(grid)).reshape(-1))

    def refine(x: float) -> complex:
        return complex(np.asarray(fun(np.array([x]))).reshape(-1)[0])

    return _select(*_crossings_sampled(w, lv, refine))


def margins(L: FrequencyResponse | control.LTI, **kwargs: object) -> Margins:
    """Stability margins of a loop (Table 4.1): from data or from a model.

    Dispatches to :func:`margins_from_frd` for data and :func:`margins_from_model` for a model.

    Parameters
    ----------
    L : FrequencyResponse or control.LTI
        SISO loop ``Gy K``.
    **kwargs
        Passed to :func:`margins_from_model`.

    Returns
    -------
    Margins
        Gain, phase and modulus margins.

    Examples
    --------
    >>> import control
    >>> m = margins(control.tf([4.0], [1.0, 2.0, 0.0]))   # L = 4/(s(s+2)), closed form
    >>> round(m.crossover_hz * 2 * 3.141592653589793, 4)   # sqrt(2 sqrt(5) - 2) rad/s
    1.5723
    """
    if isinstance(L, FrequencyResponse):
        return margins_from_frd(L)
    return margins_from_model(L, **kwargs)  # type: ignore[arg-type]
