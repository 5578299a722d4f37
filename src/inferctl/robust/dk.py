"""D-K iteration for mu-synthesis (thesis eq. (7.4)) and skewed-mu synthesis (eq. (7.5), (7.6)).

Each iteration (a) K-step: H-infinity synthesis (:func:`inferctl.design.hinfsyn.hinfsyn`) on the
scaled plant ``diag(D_L, I) P diag(D_R^{-1} U, I)``; (b) analysis: the closed loop
``M = F_l(P, K)`` on a frequency grid, its ``mu`` upper bound (or skewed ``mu`` when the structure
has fixed blocks, Def. 7.1); (c) D-step: the optimal scalings of ``M U`` per frequency
(:mod:`inferctl.robust.mu_upper`) fitted by stable minimum-phase rational functions of
automatically chosen order (:mod:`inferctl.robust.dscale_fit`).  For skewed ``mu`` the skewing
``U = diag(I_P, alpha I_Delta)`` takes ``alpha`` = the current skewed-``mu`` peak, updated every
iteration (eq. (7.6); see :mod:`inferctl.robust.skewed` for why ``alpha`` and not ``1/alpha``).
The best controller seen is kept and returned (lowest peak; among controllers that are not
robustly stable, the best robust-stability margin), so the returned peak never increases with
the iteration count.  Every loop is bounded and the stop reason is reported.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design import hinfsyn as _hinf
from inferctl.errors import AssumptionError, ConvergenceError, DataError, ShapeError
from inferctl.lti import lft as _lft
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.ssops import is_stable
from inferctl.lti.timebase import Discrete
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.centers import CentersOptions
from inferctl.robust.dscale_fit import DScaleFit, fit_dscale
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skew_columns, skewed_mu

__all__ = [
    "DKInfo",
    "DKIteration",
    "DKOptions",
    "DKResult",
    "closed_loop_response",
    "default_grid",
    "dk_iteration",
    "scaled_plant",
]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class DKOptions:
    """Options of :func:`dk_iteration`.

    Attributes
    ----------
    omega_rad_s : tuple of float, optional
        Analysis grid (rad/s); default :func:`default_grid`.
    n_freq : int
        Points of the default grid.
    max_iter : int
        Bound on D-K iterations.
    max_order : int
        Largest D-scale fit order.
    fit_tol_log10 : float
        D-scale fit tolerance (weighted RMS, decades).
    rel_tol : float
        Stop when the best peak improved by less than this (relative) in an iteration.
    max_stall : int
        Stop after this many iterations without improving the best peak.
    gamma_rel_tol : float
        Bisection tolerance of the K-step.
    centers : CentersOptions
        Options of the mu upper bound.
    rs_boost : float
        Skewed synthesis: factor on ``alpha`` (the weight of the uncertainty channels) after an
        iteration whose controller is not robustly stable for the fixed bound.
    """

    omega_rad_s: tuple[float, ...] | None = None
    n_freq: int = 120
    max_iter: int = 8
    max_order: int = 4
    fit_tol_log10: float = 0.02
    rel_tol: float = 2e-3
    max_stall: int = 2
    gamma_rel_tol: float = 1e-3
    centers: CentersOptions = field(default_factory=lambda: CentersOptions(rtol=1e-6))
    rs_boost: float = 10.0


@dataclass(frozen=True, eq=False)
class DKIteration:
    """One D-K iteration.

    Attributes
    ----------
    index : int
        Iteration number (0 = unscaled H-infinity design).
    gamma : float
        H-infinity level of the scaled problem.
    mu_peak : float
        Peak over the grid of the mu (or skewed-mu) upper bound of ``F_l(P, K)``.
    rs_peak : float
        Peak mu upper bound of the fixed blocks alone (``nan`` without fixed blocks).
    alpha : float
        Skewing used for the scaled plant (1 for standard mu).
    controller_order : int
        States of the controller.
    d_orders : tuple of int
        Orders of the D-scale fits computed after this iteration.
    fit_errors_log10 : tuple of float
        Their weighted RMS errors (decades).
    mu_curve : ndarray
        The upper bound per frequency.
    stable : bool
        Closed loop ``F_l(P, K)`` internally stable.
    """

    index: int
    gamma: float
    mu_peak: float
    rs_peak: float
    alpha: float
    controller_order: int
    d_orders: tuple[int, ...]
    fit_errors_log10: tuple[float, ...]
    mu_curve: Array = field(repr=False)
    stable: bool = True


@dataclass(frozen=True, eq=False)
class DKInfo:
    """Diagnostics of :func:`dk_iteration`.

    Attributes
    ----------
    iterations : tuple of DKIteration
        All iterations in order.
    best_iteration : int
        Index of the returned controller.
    best_peaks : tuple of float
        Best peak after each iteration (non-increasing).
    stop_reason : str
        Why the iteration stopped.
    omega_rad_s : ndarray
        Analysis grid (rad/s).
    skewed : bool
        Skewed-mu synthesis (structure with fixed blocks).
    time_s : float
        Wall time.
    """

    iterations: tuple[DKIteration, ...]
    best_iteration: int
    best_peaks: tuple[float, ...]
    stop_reason: str
    omega_rad_s: Array = field(repr=False)
    skewed: bool = False
    time_s: float = 0.0


@dataclass(frozen=True, eq=False)
class DKResult:
    """Result of :func:`dk_iteration`; unpacks as ``K, mu_peak, info``.

    Attributes
    ----------
    controller : control.StateSpace
        Best controller (``u = K y``), plant time base.
    mu_peak : float
        Its peak (skewed) mu upper bound over the grid.
    info : DKInfo
        Iterations and stop reason.
    """

    controller: control.StateSpace
    mu_peak: float
    info: DKInfo

    def __iter__(self) -> Iterator[object]:
        """Iterate ``(controller, mu_peak, info)``."""
        return iter((self.controller, self.mu_peak, self.info))


def default_grid(P: GeneralizedPlant, n_freq: int) -> Array:
    """Log-spaced grid (rad/s) around the plant's poles; up to just below Nyquist if discrete.

    Parameters
    ----------
    P : GeneralizedPlant
        Plant.
    n_freq : int
        Number of points.

    Returns
    -------
    ndarray
    """
    tb = P.timebase
    lam = np.linalg.eigvals(P.A) if P.n_states else np.zeros(0)
    if isinstance(tb, Discrete):
        lam = np.log(lam[np.abs(lam) > 0].astype(complex)) / tb.ts_s
        top = 0.999 * tb.nyquist_rad_s
    else:
        top = math.inf
    mags = np.abs(lam[np.abs(lam) > 1e-9]) if lam.size else np.zeros(0)
    lo = 0.1 * float(np.min(mags)) if mags.size else 1e-2
    hi = min(10.0 * float(np.max(mags)) if mags.size else 1e2, top)
    lo = min(lo, hi / 1e3)
    return np.logspace(math.log10(lo), math.log10(hi), n_freq)


def closed_loop_response(P: GeneralizedPlant, K: control.StateSpace, omega_rad_s: Array) -> CArray:
    """``F_l(P, K)`` on the grid, ``(n_freq, n_z, n_w)`` (eq. (3.5)).

    Parameters
    ----------
    P : GeneralizedPlant
        Plant.
    K : control.StateSpace
        Controller ``u = K y``.
    omega_rad_s : ndarray
        Grid (rad/s).

    Returns
    -------
    ndarray
    """
    Pf = FrequencyResponse.from_system(P.sys, omega_rad_s)
    Kf = FrequencyResponse.from_system(K, omega_rad_s)
    cl = _lft.lft_lower(Pf, Kf, n_u=P.n_u, n_y=P.n_y)
    return np.asarray(cl.data)


def _static(n: int, dt: object, gains: Array | None = None) -> control.StateSpace:
    g = np.eye(n) if gains is None else np.diag(gains)
    return control.ss(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)), g, dt)


def scaled_plant(P: GeneralizedPlant, structure: BlockStructure,
                 fits: dict[int, DScaleFit], alpha: float) -> GeneralizedPlant:
    """``diag(D_L, I_y) P diag(D_R^{-1} U_alpha, I_u)`` with the fitted D-scales (eq. (7.4), (7.6)).

    Parameters
    ----------
    P : GeneralizedPlant
        Plant with ``w`` = the structure's columns, ``z`` = its rows.
    structure : BlockStructure
        Structure (fixed blocks' inputs are multiplied by ``alpha``).
    fits : dict of int to DScaleFit
        D-scale of each scaled block (blocks not in the dict have ``d = 1``).
    alpha : float
        Skewing.

    Returns
    -------
    GeneralizedPlant
    """
    dt = P.sys.dt
    left, right = [], []
    for j, b in enumerate(structure.blocks):
        f = fits.get(j)
        d = f.sys if f is not None else _static(1, dt)
        r = f.inv if f is not None else _static(1, dt)
        left.extend([d] * b.n_z)
        right.extend([r * alpha if b.fixed else r] * b.n_w)
    left.append(_static(P.n_y, dt))
    right.append(_static(P.n_u, dt))
    L = control.append(*left)
    R = control.append(*right)
    sys = L * P.sys * R
    return GeneralizedPlant(control.ss(sys), P.n_u, P.n_y)


def _fit_scales(omega: Array, ub_val: Array, d_blocks: tuple[CArray, ...], structure: BlockStructure,
                P: GeneralizedPlant, opt: DKOptions) -> dict[int, DScaleFit]:
    fits: dict[int, DScaleFit] = {}
    wt = (ub_val / max(float(np.max(ub_val)), 1e-300)) ** 4 + 1e-3
    for j in range(structure.n_blocks):
        d = np.abs(d_blocks[j][:, 0, 0])
        if np.allclose(d, 1.0, rtol=1e-9):
            continue  # the normalized block
        fits[j] = fit_dscale(omega, np.clip(d, 1e-8, 1e8), P.timebase, weight=wt,
                             max_order=opt.max_order, tol_log10=opt.fit_tol_log10)
    return fits


def _key(it: DKIteration) -> tuple[float, float]:
    rs = it.rs_peak if math.isfinite(it.rs_peak) else 0.0
    return (it.mu_peak, rs) if math.isfinite(it.mu_peak) else (math.inf, rs if it.stable else math.inf)


def dk_iteration(P: GeneralizedPlant, structure: BlockStructure,
                 options: DKOptions | None = None) -> DKResult:
    """mu-synthesis by D-K iteration; skewed-mu synthesis when ``structure`` has fixed blocks.

    Parameters
    ----------
    P : GeneralizedPlant
        Generalized plant ``[w; u] -> [z; y]`` whose ``w``/``z`` channels are those of
        ``structure`` (uncertainty channels and performance channels).
    structure : BlockStructure
        Full blocks (and scalar repeated blocks of size 1); ``fixed=True`` marks the
        unit-bounded uncertainty of skewed mu (Def. 7.1).
    options : DKOptions, optional
        Grid, bounds and tolerances.

    Returns
    -------
    DKResult
        ``K, mu_peak, info`` of the best iteration.

    Raises
    ------
    ShapeError
        Structure does not match the plant, or repeated blocks of size > 1.
    ConvergenceError
        Skewed synthesis found no controller that is robustly stable for the fixed uncertainty
        bound (the message gives the best robust-stability margin found), or the first K-step
        failed.
    """
    opt = options or DKOptions()
    if (structure.n_z, structure.n_w) != (P.n_z, P.n_w):
        raise ShapeError(f"the structure {structure.describe()} needs n_z={structure.n_z}, "
                         f"n_w={structure.n_w} but the plant has n_z={P.n_z}, n_w={P.n_w}")
    if any(b.kind == "repeated" and b.n_z > 1 for b in structure.blocks):
        raise ShapeError("D-K iteration supports full blocks (and 1x1 scalars) only: repeated "
                         "scalar blocks of size > 1 need matrix D-scales")
    if opt.max_iter < 1:
        raise DataError(f"max_iter must be >= 1, got {opt.max_iter}")
    t0 = time.perf_counter()
    omega = np.asarray(opt.omega_rad_s if opt.omega_rad_s is not None else default_grid(P, opt.n_freq),
                       dtype=float)
    skewed = structure.has_fixed
    plain = structure.sub(range(structure.n_blocks), unfix=True)
    fits: dict[int, DScaleFit] = {}
    alpha = 1.0
    its: list[DKIteration] = []
    ctrls: list[control.StateSpace] = []
    best_peaks: list[float] = []
    best = -1
    reason = f"max_iter = {opt.max_iter} iterations done"
    stall = 0
    for k in range(opt.max_iter):
        try:
            res = _hinf.hinfsyn(scaled_plant(P, structure, fits, alpha), gamma_rel_tol=opt.gamma_rel_tol)
        except (ConvergenceError, AssumptionError, DataError, np.linalg.LinAlgError) as exc:
            if best < 0:
                raise ConvergenceError(f"D-K iteration: the first H-infinity step failed: {exc}") from exc
            reason = f"K-step failed at iteration {k} ({type(exc).__name__}: {exc}); best kept"
            break
        K = res.controller
        stable = is_stable(_lft.lft_lower(P, K))
        M = closed_loop_response(P, K, omega)
        if skewed:
            sk = skewed_mu(M, structure, opt.centers, n_iter=20)
            curve, rs_peak = sk.upper, float(np.max(sk.rs_upper))
        else:
            curve, rs_peak = mu_upper_bound(M, plain, opt.centers).value, math.nan
        peak = float(np.max(curve)) if stable else math.inf
        # D-step at the skewing of this controller's peak (eq. (7.6)); while the controller is
        # not robustly stable for the fixed bound, weight the uncertainty channels up instead
        if skewed and math.isfinite(peak):
            alpha = peak
        elif skewed:
            alpha = min(alpha * opt.rs_boost, 1e6)
        Mu = skew_columns(M, structure, alpha) if skewed else M
        ub = mu_upper_bound(Mu, plain, opt.centers)
        try:
            new_fits = _fit_scales(omega, ub.value, ub.d_blocks, plain, P, opt)
        except DataError as exc:
            new_fits, reason = fits, f"D-scale fit failed at iteration {k}: {exc}"
        it = DKIteration(k, float(res.gamma), peak, rs_peak, alpha, int(K.nstates),
                         tuple(f.order for f in new_fits.values()),
                         tuple(f.error_log10 for f in new_fits.values()), curve, stable)
        its.append(it)
        ctrls.append(K)
        prev_best = _key(its[best])[0] if best >= 0 else math.inf
        if best < 0 or _key(it) < _key(its[best]):
            best = k
        best_peaks.append(its[best].mu_peak)
        fits = new_fits
        if reason.startswith("D-scale fit failed"):
            break
        gain = (prev_best - its[best].mu_peak) / its[best].mu_peak if math.isfinite(prev_best) else 1.0
        if best != k:
            stall += 1
            if stall >= opt.max_stall:
                reason = f"stalled: no improvement in {stall} iterations; best is iteration {best}"
                break
        else:
            stall = 0
            if k > 0 and 0 <= gain < opt.rel_tol:
                reason = f"converged: peak improved by {gain:.2e} < rel_tol = {opt.rel_tol:g}"
                break
    info = DKInfo(tuple(its), best, tuple(best_peaks), reason, omega, skewed,
                  time.perf_counter() - t0)
    b = its[best]
    if skewed and not math.isfinite(b.mu_peak):
        margins = [1.0 / i.rs_peak for i in its if i.stable and i.rs_peak > 0]
        m = max(margins) if margins else 0.0
        raise ConvergenceError(
            f"skewed-mu synthesis: no controller found that is robustly stable for the fixed "
            f"uncertainty bound (best robust-stability margin {m:.4g}, needs > 1: the validated "
            f"uncertainty is {1 / m if m > 0 else math.inf:.4g} times too large for the achieved "
            f"robustness); stop reason: {reason}")
    return DKResult(ctrls[best], b.mu_peak, info)
