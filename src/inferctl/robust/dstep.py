"""D-step of D-K iteration: D-scale fits judged by the peak they give (thesis eq. (7.4), (7.6)).

The K-step after a D-step minimizes ``||D_fit M U D_fit^{-1}||_inf`` (eq. (7.4); ``U`` the
skewing of eq. (7.6)), and the controller of the current iteration is feasible for it at
``beta = sup_omega sigma_max(D_fit M U D_fit^{-1})``.  So the next K-step can only improve on
the current peak ``mu_peak = max_omega mu(M U)`` if ``beta`` is close to ``mu_peak``: the fit
loss ``beta / mu_peak - 1`` is the amount by which a poor fit spoils the iteration.  Only
``|d|`` matters (a diagonal unitary factor of ``D`` leaves the singular values alone), and the
fit needs to be accurate only where ``mu`` is close to its peak: at a frequency where
``mu(omega) = (1 - r) mu_peak`` the fitted ``sigma_max`` may exceed the optimal one by a factor
``1/(1 - r)`` without raising ``beta``.

:func:`d_step` therefore

* weights the least-squares fit of ``log |d|`` by ``(mu / mu_peak)^p`` (large ``p``: the peak
  region), plus a small floor so the fit stays bounded elsewhere;
* raises the order (all scaled blocks together, warm started, bounded by ``max_order``) until
  the fit loss on the grid is below ``loss_tol``, i.e. the order is chosen by the error that
  matters, the fitted D's ``mu`` against the optimal D's ``mu`` at the peak; when no order
  reaches it the order with the smallest loss is kept (ties to the lower order: the decision
  compares losses with a relative margin, so it does not flip with rounding).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

from inferctl.lti.timebase import TimeBase
from inferctl.robust.blocks import BlockStructure
from inferctl.robust.dscale_fit import (
    DScaleFit,
    dscale_fits_by_order,
    dscale_from_params,
    dscale_log_magnitude,
    dscale_log_magnitude_jac,
    dscale_magnitude,
    dscale_param_bounds,
    dscale_params,
)

__all__ = ["DStep", "d_step", "scaled_sigma", "scaled_sigma_grad"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True, eq=False)
class DStep:
    """Outcome of one D-step.

    Attributes
    ----------
    fits : dict of int to DScaleFit
        The fitted D-scale of every scaled block (the normalized block is absent: ``d = 1``).
    order : int
        Their order.
    peak_optimal : float
        ``max_omega mu(M U)`` with the optimal D per frequency.
    peak_fitted : float
        ``max_omega sigma_max(D_fit M U D_fit^{-1})`` on the grid.
    peak_region_error_log10 : tuple of float
        Per fitted block: largest ``|log10 |d_fit| - log10 |d_opt||`` where ``mu >= 0.9 mu_peak``.
    tried : tuple of (int, float)
        ``(order, fit loss)`` of every order tried; ``(-n - 1, loss)`` for the polish of order ``n``.
    fitted_curve : ndarray
        ``sigma_max(D_fit M U D_fit^{-1})`` per frequency.
    """

    fits: dict[int, DScaleFit]
    order: int
    peak_optimal: float
    peak_fitted: float
    peak_region_error_log10: tuple[float, ...]
    tried: tuple[tuple[int, float], ...]
    fitted_curve: Array = field(repr=False)

    @property
    def loss(self) -> float:
        """Fit loss ``peak_fitted / peak_optimal - 1`` (what the fit costs the next K-step)."""
        return self.peak_fitted / self.peak_optimal - 1.0 if self.peak_optimal > 0 else 0.0


def scaled_sigma(M: CArray, structure: BlockStructure, mags: dict[int, Array]) -> Array:
    """``sigma_max(D M D^{-1})`` per frequency, ``D = diag(d_j I)`` with magnitudes ``d_j >= 0``.

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Full-block structure.
    mags : dict of int to ndarray
        ``|d_j|`` per frequency for the scaled blocks (others 1).

    Returns
    -------
    ndarray, shape (n_freq,)
    """
    B = _scaled(M, structure, mags)
    return np.asarray(np.linalg.svd(B, compute_uv=False)[:, 0], dtype=float)


def _scaled(M: CArray, structure: BlockStructure, mags: dict[int, Array]) -> CArray:
    """``D M D^{-1}`` per frequency, ``D = diag(d_j I)`` (``|d_j|`` for the keys of ``mags``)."""
    nf = M.shape[0]
    dl, dr = np.ones((nf, structure.n_z)), np.ones((nf, structure.n_w))
    for j, (rs, cs) in enumerate(zip(structure.row_slices(), structure.col_slices(), strict=True)):
        if j in mags:
            dl[:, rs] = mags[j][:, None]
            dr[:, cs] = mags[j][:, None]
    return np.asarray(dl[:, :, None] * M / dr[:, None, :])


def scaled_sigma_grad(M: CArray, structure: BlockStructure,
                      mags: dict[int, Array]) -> tuple[Array, dict[int, Array]]:
    """``sigma_max(D M D^{-1})`` and its derivative in ``log d_j`` per frequency.

    With ``B = D M D^{-1}`` and its top singular pair ``(u, v)`` (``B v = sigma u``), scaling
    block ``j`` by ``e^t`` multiplies its rows of ``B`` by ``e^t`` and its columns by ``e^-t``,
    so ``d sigma / d t = Re(u^H (P_j B - B Q_j) v) = sigma (|u_j|^2 - |v_j|^2)`` (``P_j``,
    ``Q_j``: the block's row and column selectors): ``d log sigma / d log d_j = |u_j|^2 -
    |v_j|^2``.  Exact where ``sigma_max`` is simple; a subgradient where it is repeated.

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Full-block structure.
    mags : dict of int to ndarray
        ``|d_j|`` per frequency for the scaled blocks (others 1).

    Returns
    -------
    sigma : ndarray, shape (n_freq,)
        As :func:`scaled_sigma`.
    grads : dict of int to ndarray, shape (n_freq,)
        ``d log sigma / d log d_j`` for each key of ``mags``.
    """
    rows, cols = list(structure.row_slices()), list(structure.col_slices())
    U, S, Vh = np.linalg.svd(_scaled(M, structure, mags), full_matrices=False)
    u, v = np.abs(U[:, :, 0]) ** 2, np.abs(Vh[:, 0, :]) ** 2
    grads = {j: np.sum(u[:, rows[j]], axis=1) - np.sum(v[:, cols[j]], axis=1) for j in mags}
    return np.asarray(S[:, 0], dtype=float), grads


def d_step(
    omega_rad_s: Array,
    M: CArray,
    mu: Array,
    d_opt: dict[int, Array],
    structure: BlockStructure,
    timebase: TimeBase,
    *,
    max_order: int = 8,
    loss_tol: float = 1e-3,
    peak_power: float = 8.0,
    polish_nfev: int = 200,
    polish_from: int = 2,
    warm: dict[int, DScaleFit] | None = None,
) -> DStep:
    """Fit the D-scales where ``mu`` peaks, with the order the peak needs (eq. (7.4)).

    Parameters
    ----------
    omega_rad_s : ndarray, shape (n_freq,)
        Grid (rad/s), positive.
    M : ndarray, shape (n_freq, n_z, n_w)
        ``M U``: the (skewed) closed loop whose ``mu`` the scales bound.
    mu : ndarray, shape (n_freq,)
        ``mu`` upper bound of ``M`` with the optimal scalings ``d_opt``.
    d_opt : dict of int to ndarray
        ``|d_j|`` of the optimal scalings per scaled block.
    structure : BlockStructure
        Full-block structure (the normalized block is not in ``d_opt``).
    timebase : TimeBase
        Time base of the plant the scales are absorbed in.
    max_order : int
        Bound on the order.
    loss_tol : float
        Accept the lowest order whose fit loss ``peak_fitted / peak_optimal - 1`` is below this.
    peak_power : float
        Exponent ``p`` of the weight ``(mu / mu_peak)^p``.
    polish_nfev : int
        Bound on the residual evaluations of the polish (the direct minimization of the grid
        peak of the fitted-D matrix, run when the log fit of an order misses ``loss_tol``).
    polish_from : int
        Lowest order that is polished.
    warm : dict of int to DScaleFit, optional
        Fits of the previous D-step (same blocks): polished first, and kept if they reach
        ``loss_tol`` (warm start; the order search runs only if they do not).

    Returns
    -------
    DStep
    """
    om = np.asarray(omega_rad_s, dtype=float)
    peak = float(np.max(mu))
    wt = (np.clip(mu, 0.0, None) / max(peak, 1e-300)) ** peak_power + 1e-4
    region = mu >= 0.9 * peak
    gens = {j: dscale_fits_by_order(om, np.clip(d, 1e-8, 1e8), timebase, weight=wt,
                                    max_order=max_order) for j, d in d_opt.items()}
    tried: list[tuple[int, float]] = []
    best: tuple[float, int, dict[int, DScaleFit], Array] | None = None
    if warm and set(warm) == set(d_opt) and len({f.order for f in warm.values()}) == 1:
        n_w = next(iter(warm.values())).order
        pf = _polish(om, M, structure, timebase, warm, d_opt, wt, peak, loss_tol, polish_nfev)
        pc = scaled_sigma(M, structure, {j: dscale_magnitude(f, om, timebase) for j, f in pf.items()})
        pl = float(np.max(pc)) / peak - 1.0 if peak > 0 else 0.0
        tried.append((-n_w - 1, pl))
        if pl <= loss_tol:
            return _result(pf, n_w, peak, pc, d_opt, om, timebase, region, tried)
    for n in range(max_order + 1):
        fits = {j: next(g) for j, g in gens.items()}
        mags = {j: dscale_magnitude(f, om, timebase) for j, f in fits.items()}
        curve = scaled_sigma(M, structure, mags)
        loss = float(np.max(curve)) / peak - 1.0 if peak > 0 else 0.0
        tried.append((n, loss))
        if loss > loss_tol and fits and n >= polish_from:
            # the log fit misses the tolerance: polish it on the peak itself
            pf = _polish(om, M, structure, timebase, fits, d_opt, wt, peak, loss_tol, polish_nfev)
            pc = scaled_sigma(M, structure, {j: dscale_magnitude(f, om, timebase) for j, f in pf.items()})
            pl = float(np.max(pc)) / peak - 1.0
            tried.append((-n - 1, pl))
            if pl < loss:
                fits, curve, loss = pf, pc, pl
        # a higher order replaces the kept one only if clearly better (no flip with rounding)
        if best is None or loss < best[0] * (1 - 1e-3) - 1e-9:
            best = (loss, n, fits, curve)
        if loss <= loss_tol:
            break
    assert best is not None
    _, n, fits, curve = best
    return _result(fits, n, peak, curve, d_opt, om, timebase, region, tried)


def _result(fits: dict[int, DScaleFit], n: int, peak: float, curve: Array, d_opt: dict[int, Array],
            om: Array, timebase: TimeBase, region: NDArray[np.bool_], tried: list[tuple[int, float]]
            ) -> DStep:
    errs = tuple(float(np.max(np.abs(np.log10(dscale_magnitude(f, om, timebase))
                                     - np.log10(np.clip(d_opt[j], 1e-8, 1e8)))[region]))
                 for j, f in fits.items())
    return DStep(fits, n, peak, float(np.max(curve)), errs, tuple(tried), curve)


def _polish(om: Array, M: CArray, structure: BlockStructure, timebase: TimeBase,
            fits: dict[int, DScaleFit], d_opt: dict[int, Array], wt: Array, peak: float,
            loss_tol: float, max_nfev: int) -> dict[int, DScaleFit]:
    """Move the fits' parameters to bring ``sigma_max(D_fit M D_fit^{-1})`` under the peak.

    Least squares of the excess ``max(0, log sigma_fit - log (peak (1 + loss_tol / 2)))`` per
    frequency (what raises ``beta``), plus a small multiple of the weighted ``log |d|`` fit
    residual (keeps the fit near the optimal D where the excess is zero).
    """
    keys = list(fits)
    n = fits[keys[0]].order
    npar = 1 + 2 * n
    th0 = np.concatenate([dscale_params(fits[j]) for j in keys])
    lo1, hi1 = dscale_param_bounds(om, n, timebase)
    lo, hi = np.tile(lo1, len(keys)), np.tile(hi1, len(keys))
    th0 = np.clip(th0, lo + 1e-9, hi - 1e-9)
    y = {j: np.log(np.clip(d_opt[j], 1e-8, 1e8)) for j in keys}
    sw = np.sqrt(wt / float(np.sum(wt)))
    log_target = math.log(peak * (1 + 0.5 * loss_tol))

    cache: dict[bytes, tuple[Array, Array]] = {}

    def both(th: Array) -> tuple[Array, Array]:
        # residual and its Jacobian from one SVD: d log sigma / d log d_j = |u_j|^2 - |v_j|^2
        key = th.tobytes()
        if key not in cache:
            cache.clear()
            parts = [th[i * npar:(i + 1) * npar] for i in range(len(keys))]
            logs = {j: dscale_log_magnitude(t, n, om, timebase) for j, t in zip(keys, parts, strict=True)}
            sig, grads = scaled_sigma_grad(M, structure, {j: np.exp(v) for j, v in logs.items()})
            excess = np.log(np.maximum(sig, 1e-300)) - log_target
            active = (excess > 0.0).astype(float)
            r = np.concatenate([10.0 * np.maximum(excess, 0.0),
                                *[0.1 * sw * (logs[j] - y[j]) for j in keys]])
            jac = np.zeros((r.size, th.size))
            nf = om.size
            for i, (j, t) in enumerate(zip(keys, parts, strict=True)):
                dl = dscale_log_magnitude_jac(t, n, om, timebase)
                cols = slice(i * npar, (i + 1) * npar)
                jac[:nf, cols] = (10.0 * active * grads[j])[:, None] * dl
                jac[nf * (1 + i):nf * (2 + i), cols] = (0.1 * sw)[:, None] * dl
            cache[key] = (r, jac)
        return cache[key]

    try:
        sol = scipy.optimize.least_squares(lambda t: both(t)[0], th0, jac=lambda t: both(t)[1],
                                           method="trf", bounds=(lo, hi), max_nfev=max_nfev,
                                           x_scale=1.0)
    except (ValueError, np.linalg.LinAlgError):
        return fits
    return {j: dscale_from_params(sol.x[i * npar:(i + 1) * npar], n, om, d_opt[j], timebase, wt)
            for i, j in enumerate(keys)}
