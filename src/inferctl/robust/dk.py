"""D-K iteration for mu-synthesis (thesis eq. (7.4)) and skewed-mu synthesis (eq. (7.5), (7.6)).

Each iteration (a) K-step: H-infinity synthesis (:func:`inferctl.design.hinfsyn.hinfsyn`) on the
scaled plant ``diag(D_L, I) P diag(D_R^{-1} U, I)``; (b) analysis: the closed loop
``M = F_l(P, K)`` on a frequency grid, its ``mu`` upper bound (or skewed ``mu`` when the structure
has fixed blocks, Def. 7.1); (c) D-step: the optimal scalings of ``M U`` per frequency
(:mod:`inferctl.robust.mu_upper`) fitted by stable minimum-phase rational functions where
``mu`` peaks, of the order the peak needs (:mod:`inferctl.robust.dstep`: the fit loss
``beta / mu_peak - 1`` of the fitted-D peak against the optimal one decides); (d) probes: where
the scaled loop's H-infinity norm (all frequencies) exceeds its grid peak, that frequency is
added to the grid and (b)-(c) are redone (bounded).  The skewed K-step lowers the skewing by
fixed-point steps ``a <- min_K ||D F_l(P, K) U_a D^{-1}||_inf`` (:func:`_k_step`).  For
skewed ``mu`` the skewing ``U = diag(I_P, alpha I_Delta)`` takes ``alpha`` = the current
skewed-``mu`` peak, updated every iteration (eq. (7.6); see :mod:`inferctl.robust.skewed` for
why ``alpha`` and not ``1/alpha``).
The best controller seen is kept and returned (lowest peak; among controllers that are not
robustly stable, the best robust-stability margin), so the returned peak never increases with
the iteration count.  A later iteration replaces the kept one only if its peak is lower by
more than :data:`BEST_MARGIN` (relative): two iterations whose peaks tie to rounding are not
told apart by it, so the kept controller (and its order) is the same under another BLAS kernel.
Every loop is bounded and the stop reason is reported.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import cast

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.design import hinfsyn as _hinf
from inferctl.errors import AssumptionError, ConvergenceError, DataError, ShapeError
from inferctl.lti import lft as _lft
from inferctl.lti.frd import FrequencyResponse
from inferctl.lti.genplant import GeneralizedPlant
from inferctl.lti.norms import hinf_norm
from inferctl.lti.ssops import is_stable
from inferctl.lti.timebase import Discrete
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.centers import CentersOptions
from inferctl.robust.dscale_fit import DScaleFit
from inferctl.robust.dstep import DStep, d_step
from inferctl.robust.mu_upper import mu_upper_bound
from inferctl.robust.skewed import skew_columns, skewed_mu

__all__ = [
    "BEST_MARGIN",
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
    fit_loss_tol : float
        D-step: accept the lowest D-scale order whose fit loss (the grid peak of
        ``sigma_max(D_fit M U D_fit^{-1})`` over that with the optimal D, minus 1) is below this
        (:func:`inferctl.robust.dstep.d_step`).
    peak_power : float
        D-step: weight ``(mu / mu_peak)^peak_power`` of the least-squares fit of ``log |d|``.
    rel_tol : float
        Stop ("converged") when the best peak improved by less than this (relative) in an
        iteration.
    max_stall : int
        Stop after this many iterations without improving the best peak.
    gamma_rel_tol : float
        Bisection tolerance of the K-step.
    centers : CentersOptions
        Options of the mu upper bound.
    rs_boost : float
        Skewed synthesis: factor on ``alpha`` (the weight of the uncertainty channels) after an
        iteration whose controller is not robustly stable for the fixed bound.
    max_probe : int
        Bound per iteration on the frequencies added where the scaled loop's continuous peak
        (H-infinity norm) exceeds its grid peak; they stay on the grid for later iterations.
    kstep_inner : int
        Skewed synthesis: bound on the H-infinity syntheses of one K-step (the first at the
        current peak, the others at the level reached, see :func:`_k_step`).
    kstep_suboptimal : float
        ``>= 1``; each K-step's central controller is computed at this factor times the upper
        end of its gamma bracket (:func:`inferctl.design.hinfsyn.hinfsyn`, ``suboptimal``).
        At the bracket's edge ``I - Y X / gamma^2`` (eq. (A.22)) is nearly singular and the
        controller amplifies a relative change of the scaled plant by up to about 40 times
        (measured: docs/robust.md, "The K-step's level"); 1.01 (the default) brings that to
        about 2, at about 1 % on the kept peak.  1 is the edge.
    """

    omega_rad_s: tuple[float, ...] | None = None
    n_freq: int = 120
    max_iter: int = 10
    max_order: int = 8
    fit_loss_tol: float = 1e-3
    peak_power: float = 8.0
    rel_tol: float = 5e-3
    max_stall: int = 2
    gamma_rel_tol: float = 1e-3
    centers: CentersOptions = field(default_factory=lambda: CentersOptions(rtol=1e-6))
    rs_boost: float = 10.0
    max_probe: int = 3
    kstep_inner: int = 3
    kstep_suboptimal: float = 1.01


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
    fit_loss : float
        D-step after this iteration: ``beta / mu_peak(M U) - 1`` with ``beta`` the grid peak of
        the fitted-D scaled matrix (``nan`` without a D-step): what the fit costs the next K-step.
    peak_region_errors_log10 : tuple of float
        Per fitted block: largest ``log10`` error of ``|d|`` where ``mu >= 0.9`` of its peak.
    time_s : float
        Wall time of this iteration (K-step, analysis, D-step).
    probe_omega_rad_s, probe_mu : ndarray
        Frequencies added to the grid (continuous peaks of the scaled loop between grid
        points, at DC or Nyquist) and the upper bound there; ``mu_peak`` covers them.
    n_kstep : int
        H-infinity syntheses of this iteration's K-step (:func:`_k_step`).
    kstep_level, kstep_norm : float
        Skewing ``a`` of the scaled plant of the returned synthesis and the re-checked norm
        ``||D F_l(P, K) U_a D^{-1}||_inf`` (all frequencies): ``kstep_norm <= kstep_level``
        certifies ``mu_s <= kstep_level`` at every frequency (:mod:`inferctl.robust.certify`).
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
    fit_loss: float = math.nan
    peak_region_errors_log10: tuple[float, ...] = ()
    time_s: float = 0.0
    probe_omega_rad_s: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    probe_mu: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    n_kstep: int = 1
    kstep_level: float = math.nan
    kstep_norm: float = math.nan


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
    best_fits : dict of int to DScaleFit
        The D-scales of the D-step after the kept iteration (fitted at its peak): a warm start
        for the certificate of its worst case (:mod:`inferctl.robust.certify`).
    probe_omega_rad_s : ndarray
        All frequencies added by the probes.
    best_kstep_fits : dict of int to DScaleFit
        The D-scales the kept iteration's K-step was synthesized with (its ``kstep_norm`` is
        that of the loop scaled by them).
    """

    iterations: tuple[DKIteration, ...]
    best_iteration: int
    best_peaks: tuple[float, ...]
    stop_reason: str
    omega_rad_s: Array = field(repr=False)
    skewed: bool = False
    time_s: float = 0.0
    best_fits: dict[int, DScaleFit] = field(repr=False, default_factory=dict)
    probe_omega_rad_s: Array = field(repr=False, default_factory=lambda: np.zeros(0))
    best_kstep_fits: dict[int, DScaleFit] = field(repr=False, default_factory=dict)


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


def _d_step(omega: Array, Mu: CArray, ub_val: Array, d_blocks: tuple[CArray, ...],
            structure: BlockStructure, P: GeneralizedPlant, opt: DKOptions,
            warm: dict[int, DScaleFit] | None = None) -> DStep:
    d_opt = {j: np.abs(d_blocks[j][:, 0, 0]) for j in range(structure.n_blocks)
             if not np.allclose(np.abs(d_blocks[j][:, 0, 0]), 1.0, rtol=1e-9)}  # not the normalized block
    return d_step(omega, Mu, ub_val, d_opt, structure, P.timebase, max_order=opt.max_order,
                  loss_tol=opt.fit_loss_tol, peak_power=opt.peak_power, warm=warm)


@dataclass(frozen=True, eq=False)
class _Analysis:
    alpha: float
    curve: Array
    rs_peak: float
    peak: float
    Mu: CArray
    ub_value: Array
    d_blocks: tuple[CArray, ...]


def _analyse(P: GeneralizedPlant, K: control.StateSpace, structure: BlockStructure,
             plain: BlockStructure, omega: Array, stable: bool, alpha: float, opt: DKOptions) -> _Analysis:
    """Analysis of ``F_l(P, K)`` on the grid and the (skewed) matrix of the next D-step."""
    M = closed_loop_response(P, K, omega)
    if structure.has_fixed:
        sk = skewed_mu(M, structure, opt.centers, n_iter=20)
        curve, rs_peak = sk.upper, float(np.max(sk.rs_upper))
    else:
        curve, rs_peak = mu_upper_bound(M, plain, opt.centers).value, math.nan
    peak = float(np.max(curve)) if stable else math.inf
    # D-step at the skewing of this controller's peak (eq. (7.6)); while the controller is
    # not robustly stable for the fixed bound, weight the uncertainty channels up instead
    if structure.has_fixed and math.isfinite(peak):
        alpha = peak
    elif structure.has_fixed:
        alpha = min(alpha * opt.rs_boost, 1e6)
    Mu = skew_columns(M, structure, alpha) if structure.has_fixed else M
    ub = mu_upper_bound(Mu, plain, opt.centers)
    return _Analysis(alpha, curve, rs_peak, peak, Mu, ub.value, ub.d_blocks)


def _k_step(P: GeneralizedPlant, structure: BlockStructure, fits: dict[int, DScaleFit],
            alpha: float, skewed_inner: bool, opt: DKOptions
            ) -> tuple[_hinf.HinfSynthesisResult, int, float]:
    """K-step: H-infinity synthesis on the scaled plant; skewed: also lower the skewing.

    With the D-scales fixed, ``g(a) = min_K ||D F_l(P, K) U_a D^{-1}||_inf`` is nondecreasing in
    ``a`` (``U_a`` scales the uncertainty inputs by ``a``) and the skewed-mu value of a controller
    with ``||D F_l(P, K) U_a D^{-1}||_inf <= a`` is at most ``a`` (eq. (7.5), the scaled bound
    at every frequency).  So the fixed-point steps ``a_{j+1} = g(a_j)``, started at the current
    peak, decrease ``a`` monotonically towards the skewed optimum for these D-scales (eq. (7.6));
    at most ``opt.kstep_inner`` steps, stopped when ``a`` decreases by less than ``opt.rel_tol / 4``.
    """
    res = _hinf.hinfsyn(scaled_plant(P, structure, fits, alpha), gamma_rel_tol=opt.gamma_rel_tol,
                        suboptimal=opt.kstep_suboptimal)
    n = 1
    a = level = alpha
    while skewed_inner and n < opt.kstep_inner and res.gamma < a * (1 - 0.25 * opt.rel_tol):
        a = float(res.gamma)
        try:
            nxt = _hinf.hinfsyn(scaled_plant(P, structure, fits, a), gamma_rel_tol=opt.gamma_rel_tol,
                                suboptimal=opt.kstep_suboptimal)
        except (ConvergenceError, AssumptionError, DataError, np.linalg.LinAlgError):
            break
        n += 1
        if nxt.gamma > a * (1 + opt.gamma_rel_tol):
            break  # not better than the level it was asked for (tolerance): keep the last
        res, level = nxt, a
    return res, n, level


def _continuous_peak(P: GeneralizedPlant, structure: BlockStructure, fits: dict[int, DScaleFit],
                     alpha: float, K: control.StateSpace) -> tuple[float, float] | None:
    """H-infinity norm and peak frequency (rad/s) of the scaled loop the next K-step starts from."""
    try:
        h = hinf_norm(_lft.lft_lower(scaled_plant(P, structure, fits, alpha), K))
    except (ConvergenceError, AssumptionError, np.linalg.LinAlgError):
        return None
    if not (h.stable and math.isfinite(h.value)):
        return None
    return float(h.value), float(h.peak_omega_rad_s)


#: Relative margin of the re-checked K-step certificate above ``max(level, norm)``.
RECERTIFY_MARGIN = 1e-6

#: A later D-K iteration replaces the kept one only if its peak is lower by more than this
#: (relative).  The same iteration's certified peak differs by up to 1.2e-6 between two OpenBLAS
#: kernels on the same records (README, "Same records"); 1e-4 is 80 times that and a fiftieth of the
#: default stop tolerance ``rel_tol = 5e-3``, so it decides only ties.  Without it, a third
#: iteration 1.3e-7 below the second was kept under one kernel (a 127-state controller) and not
#: under the other (111 states), and the reduced controller's order followed (35 against 24).
BEST_MARGIN = 1e-4


def _recertify(P: GeneralizedPlant, structure: BlockStructure, fits: dict[int, DScaleFit],
               it: DKIteration, K: control.StateSpace) -> DKIteration:
    """Return the iteration with its K-step certificate at the level of its achieved norm.

    The synthesis returns a controller whose scaled closed-loop norm ``h`` lies within its
    bisection tolerance of the level ``a`` it was asked for, on either side, and ``h <= a``
    certifies ``J_WC <= a`` (:mod:`inferctl.robust.certify`).  The certificate then depended on
    the level asked for, not on the controller: on the same records one OpenBLAS kernel gave
    ``h = a (1 + 2e-7)`` (not certified, the refitted certificate had a 0.2 % gap) and,
    after a near-tie of two iterations' peaks, another kept an iteration with ``h = a / 1.001``
    (certified at ``a``, 1e-3 above its norm), issue 16.  So the loop is scaled again at
    ``b = h (1 + RECERTIFY_MARGIN)`` with the same D-scales and controller; if its norm is at
    most ``b``, ``b`` is the certificate (otherwise ``a`` stays, when ``h <= a``).
    """
    a, h = it.kstep_level, it.kstep_norm
    if not (math.isfinite(a) and math.isfinite(h)):
        return it
    b = h * (1.0 + RECERTIFY_MARGIN)
    if h <= a <= b:
        return it  # already certified within the margin of the norm
    peak = _continuous_peak(P, structure, fits, b, K)
    if peak is None or peak[0] > b:
        return it
    return dataclasses.replace(it, kstep_level=b, kstep_norm=peak[0])


def _inside(w: float, omega: Array) -> float:
    """Return a probe frequency inside the D-scale fit's range: (0, Nyquist) open, near the grid's ends."""
    lo, hi = float(omega[0]), float(omega[-1])
    if not math.isfinite(w) or w < 0.5 * lo:
        # a peak at (numerically) DC: the loop with integral action is singular at 0 rad/s
        # (a probe at 2.7e-13 rad/s stopped a run), and half the lowest grid line sees it
        return 0.5 * lo
    return float(min(w, hi + 0.99 * (w - hi)) if w > hi else w)


def _key(it: DKIteration) -> tuple[float, float]:
    rs = it.rs_peak if math.isfinite(it.rs_peak) else 0.0
    return (it.mu_peak, rs) if math.isfinite(it.mu_peak) else (math.inf, rs if it.stable else math.inf)


def _better(new: tuple[float, float], kept: tuple[float, float]) -> bool:
    """Return whether an iteration's key beats the kept one (finite peaks: by :data:`BEST_MARGIN`)."""
    if math.isfinite(new[0]) and math.isfinite(kept[0]):
        return new[0] < kept[0] * (1.0 - BEST_MARGIN)
    return new < kept


def dk_iteration(P: GeneralizedPlant, structure: BlockStructure,
                 options: DKOptions | None = None, *,
                 progress: Callable[[float, float], None] | None = None) -> DKResult:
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
    progress : callable, optional
        ``progress(done, total)`` after each iteration (``total = max_iter``; a stop before
        ``max_iter`` reports ``(max_iter, max_iter)``).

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

    Examples
    --------
    ``z1 = 4/(s+1) w2``, ``z2 = [w1; u]``, ``y = w1 + w2``, one scalar block ``w1 <- z1`` and one
    full ``1x2`` block ``w2 <- z2``.  The control only adds to ``z2``, so ``K = 0`` is optimal;
    the unscaled H-infinity level (iteration 0) is ``sigma_max`` at DC, ``4``, and ``mu`` of the
    closed loop is ``2 / sqrt|j omega + 1|`` (as in :func:`~inferctl.robust.mu_bounds`), which
    the D-scaling finds: peak ``2`` at the lowest grid point.  The K-step's controller is at
    ``kstep_suboptimal = 1.01`` times the bracket (the default), so iteration 0's level is
    ``1.01 * 4``:

    >>> import control
    >>> import numpy as np
    >>> from inferctl.lti.genplant import GeneralizedPlant
    >>> from inferctl.robust import BlockStructure, DKOptions, dk_iteration, full_block
    >>> D = [[0, 0, 0], [1, 0, 0], [0, 0, 1], [1, 1, 0]]     # [w1, w2, u] -> [z1, z2, y]
    >>> sys = control.ss([[-1.0]], [[0.0, 4.0, 0.0]], [[1.0], [0.0], [0.0], [0.0]], D)
    >>> P = GeneralizedPlant(sys, n_u=1, n_y=1)
    >>> st = BlockStructure((full_block(1), full_block(2, 1)))
    >>> res = dk_iteration(P, st, DKOptions(omega_rad_s=tuple(np.logspace(-2, 2, 21)), max_iter=3))
    >>> round(res.info.iterations[0].gamma, 2), round(res.mu_peak, 3)
    (4.04, 2.0)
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
    if not (1.0 <= opt.kstep_suboptimal <= 2.0):
        raise DataError(f"kstep_suboptimal must be in [1, 2], got {opt.kstep_suboptimal!r}")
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
    extra = np.zeros(0)
    best_fits: dict[int, DScaleFit] = {}
    best_kstep_fits: dict[int, DScaleFit] = {}
    for k in range(opt.max_iter):
        t_it = time.perf_counter()
        try:
            res, n_inner, k_level = _k_step(P, structure, fits, alpha, skewed and best >= 0
                                   and math.isfinite(its[best].mu_peak), opt)
        except (ConvergenceError, AssumptionError, DataError, np.linalg.LinAlgError) as exc:
            if best < 0:
                raise ConvergenceError(f"D-K iteration: the first H-infinity step failed: {exc}") from exc
            reason = f"K-step failed at iteration {k} ({type(exc).__name__}: {exc}); best kept"
            break
        K = res.controller
        kstep_fits = fits
        stable = is_stable(_lft.lft_lower(P, K))
        alpha_in = alpha
        warm = fits or None
        for _ in range(opt.max_probe + 1):
            om_all = np.union1d(omega, extra)
            on_grid = np.isin(om_all, omega)
            an = _analyse(P, K, structure, plain, om_all, stable, alpha_in, opt)
            alpha, curve_all, rs_peak, peak = an.alpha, an.curve, an.rs_peak, an.peak
            loss, region_err = math.nan, cast("tuple[float, ...]", ())
            try:
                ds = _d_step(om_all, an.Mu, an.ub_value, an.d_blocks, plain, P, opt,
                             warm=warm)
                new_fits, loss, region_err = ds.fits, ds.loss, ds.peak_region_error_log10
            except DataError as exc:
                new_fits, reason = fits, f"D-scale fit failed at iteration {k}: {exc}"
                break
            # the next K-step sees the scaled loop at every frequency, not only on the grid:
            # where its continuous peak exceeds the grid's (between lines, at DC or Nyquist),
            # add that frequency and do the analysis and the D-step again (bounded)
            probe = _continuous_peak(P, structure, new_fits, alpha, K)
            if probe is None or probe[0] <= ds.peak_fitted * (1 + opt.fit_loss_tol):
                break
            extra = np.union1d(extra, [_inside(probe[1], omega)])
            warm = new_fits
        curve = curve_all[on_grid]
        it = DKIteration(k, float(res.gamma), peak, rs_peak, alpha, int(K.nstates),
                         tuple(f.order for f in new_fits.values()),
                         tuple(f.error_log10 for f in new_fits.values()), curve, stable,
                         loss, region_err, time.perf_counter() - t_it,
                         om_all[~on_grid], curve_all[~on_grid], n_inner, k_level,
                         float(res.closed_loop_norm))
        its.append(it)
        ctrls.append(K)
        if progress is not None:
            progress(float(k + 1), float(opt.max_iter))
        prev_best = _key(its[best])[0] if best >= 0 else math.inf
        if best < 0 or _better(_key(it), _key(its[best])):
            best = k
            best_fits = new_fits
            best_kstep_fits = dict(kstep_fits)
        best_peaks.append(its[best].mu_peak)
        fits = new_fits
        if reason.startswith("D-scale fit failed"):
            break
        if not (math.isfinite(prev_best) and math.isfinite(it.mu_peak)):
            continue  # not robustly stable yet (or the first finite peak): go on
        # relative change of this iteration's peak against the best before it
        gain = (prev_best - it.mu_peak) / prev_best
        if abs(gain) < opt.rel_tol:
            reason = (f"converged: the peak changed by {-gain:+.2e} (relative), less than "
                      f"rel_tol = {opt.rel_tol:g}; best is iteration {best}")
            break
        if gain < 0:
            stall += 1
            if stall >= opt.max_stall:
                reason = f"stalled: no improvement in {stall} iterations; best is iteration {best}"
                break
        else:
            stall = 0
    if progress is not None:
        progress(float(opt.max_iter), float(opt.max_iter))
    if best >= 0 and skewed:
        its[best] = _recertify(P, structure, best_kstep_fits, its[best], ctrls[best])
    info = DKInfo(tuple(its), best, tuple(best_peaks), reason, omega, skewed,
                  time.perf_counter() - t0, best_fits, extra, best_kstep_fits)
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
