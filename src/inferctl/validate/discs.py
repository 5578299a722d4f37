r"""Intersections of discs in the complex plane, vectorized over frequencies (``docs/validation.md``).

At every frequency the perturbations consistent with the data and the disturbance model form
the intersection of ``n`` closed discs ``|Delta - p_q| <= rho_q`` (SPEC stage 7).  Arrays have
shape ``(F, n)``; an inactive disc has ``rho = inf`` (it constrains nothing).

* :func:`intersection_nonempty` -- a nonempty intersection of discs contains one of the
  candidate points ``{p_q} U {pairwise circle intersections}`` (if the region has a corner it is
  a pairwise intersection; if not, it is a whole disc, whose centre is inside every disc).
* :func:`inflation` -- the smallest factor ``kappa >= 1`` by which all radii must grow for the
  intersection to be nonempty (bisection on ``log kappa``, bounded).
* :func:`nearest_modulus`, :func:`farthest_modulus` -- ``min |Delta|`` and ``max |Delta|`` over
  the intersection: on the boundary, at a circle's nearest/farthest point from the origin or at
  a corner (pairwise intersection), whichever is feasible.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "circle_intersections",
    "farthest_modulus",
    "inflation",
    "intersection_nonempty",
    "nearest_modulus",
]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]

#: Relative tolerance of the point-in-disc test.
_RTOL = 1e-9


def circle_intersections(p: CArray, rho: FArray) -> CArray:
    """Pairwise intersection points of the circles; NaN where two circles do not meet.

    Parameters
    ----------
    p : ndarray, shape (F, n)
        Centres.
    rho : ndarray, shape (F, n)
        Radii (``inf`` for inactive discs, which have no circle).

    Returns
    -------
    ndarray, shape (F, n (n - 1))
        Two points per pair.
    """
    F, n = p.shape
    pts: list[CArray] = []
    for i in range(n):
        for j in range(i + 1, n):
            d = np.abs(p[:, j] - p[:, i])
            r1, r2 = rho[:, i], rho[:, j]
            ok = np.isfinite(r1) & np.isfinite(r2) & (d > 0) & (d <= r1 + r2) & (d >= np.abs(r1 - r2))
            ds = np.where(ok, d, 1.0)
            a = np.where(ok, (r1**2 - r2**2 + ds**2) / (2 * ds), 0.0)
            h = np.sqrt(np.maximum(np.where(ok, r1**2 - a**2, 0.0), 0.0))
            e = np.where(ok, (p[:, j] - p[:, i]) / ds, 0.0)
            base = p[:, i] + a * e
            pts.extend(np.where(ok, base + sgn * 1j * h * e, np.nan + 0j) for sgn in (1.0, -1.0))
    if not pts:
        return np.zeros((F, 0), dtype=complex)
    return np.stack(pts, axis=1)


def _inside_all(x: CArray, p: CArray, rho: FArray) -> NDArray[np.bool_]:
    """``x`` (F, m) inside every disc (F, n), with a relative tolerance; NaN points are outside."""
    scale = np.max(np.where(np.isfinite(rho), np.abs(p) + rho, 0.0), axis=1, initial=0.0)
    tol = _RTOL * rho + 1e-12 * scale[:, None]
    dist = np.abs(x[:, :, None] - p[:, None, :])
    inside = (dist <= (rho + np.where(np.isfinite(rho), tol, 0.0))[:, None, :]) | ~np.isfinite(
        rho)[:, None, :]
    return np.asarray(np.all(inside, axis=2) & np.isfinite(x))


def _candidates(p: CArray, rho: FArray) -> CArray:
    act = np.isfinite(rho)
    centres = np.where(act, p, np.nan + 0j)
    return np.concatenate([centres, circle_intersections(p, rho)], axis=1)


def intersection_nonempty(p: CArray, rho: FArray) -> NDArray[np.bool_]:
    """Whether the discs have a common point, per frequency.

    Parameters
    ----------
    p, rho : ndarray, shape (F, n)
        Centres and radii (``inf``: inactive).

    Returns
    -------
    ndarray of bool, shape (F,)
    """
    return np.asarray(np.any(_inside_all(_candidates(p, rho), p, rho), axis=1))


def inflation(p: CArray, rho: FArray, *, n_iter: int = 200, rtol: float = 1e-12) -> FArray:
    """Smallest ``kappa >= 1`` with a nonempty intersection of the discs ``(p, kappa rho)``.

    Parameters
    ----------
    p, rho : ndarray, shape (F, n)
        Centres and positive radii (zero radii are given a floor by the caller).
    n_iter : int
        Bisection steps on ``log kappa`` at most.
    rtol : float
        Relative width of the final bracket (the feasible end is returned).

    Returns
    -------
    ndarray, shape (F,)
        ``kappa`` (1 where the discs already intersect).
    """
    F = p.shape[0]
    kappa = np.ones(F)
    bad = ~intersection_nonempty(p, rho)
    if not np.any(bad):
        return kappa
    pb, rb = p[bad], rho[bad]
    act = np.isfinite(rb)
    k0 = np.argmax(np.where(act, rb, -1.0), axis=1)
    c0 = pb[np.arange(pb.shape[0]), k0]
    hi = np.max(np.where(act, np.abs(pb - c0[:, None]) / np.where(act, rb, 1.0), 0.0), axis=1)
    hi = np.maximum(hi * (1 + 1e-9), 1.0) + 1e-300
    lo = np.ones_like(hi)
    for _ in range(n_iter):
        if np.all(np.log(hi / lo) <= rtol):
            break
        mid = np.sqrt(lo * hi)
        ok = intersection_nonempty(pb, rb * mid[:, None])
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    kappa[bad] = hi
    return kappa


def _radial_points(p: CArray, rho: FArray, sign: float) -> CArray:
    """Nearest (``sign = -1``) or farthest (``+1``) point of each circle from the origin."""
    mag = np.abs(p)
    unit = np.where(mag > 0, p / np.where(mag > 0, mag, 1.0), 1.0 + 0j)
    fin = np.isfinite(rho)
    # also right when the origin is inside (mag < rho); inactive discs (rho = inf) give NaN
    return np.where(fin, unit * (mag + sign * np.where(fin, rho, 0.0)), np.nan + 0j)


def nearest_modulus(p: CArray, rho: FArray) -> FArray:
    """``min |Delta|`` over the intersection of the discs.

    Parameters
    ----------
    p, rho : ndarray, shape (F, n)
        Centres and radii (``inf``: inactive).

    Returns
    -------
    ndarray, shape (F,)
        ``inf`` where the intersection is empty.
    """
    cand = np.concatenate([_radial_points(p, rho, -1.0), circle_intersections(p, rho)], axis=1)
    ok = _inside_all(cand, p, rho)
    val = np.min(np.where(ok, np.abs(cand), np.inf), axis=1, initial=np.inf)
    origin = _inside_all(np.zeros((p.shape[0], 1), dtype=complex), p, rho)[:, 0]
    return np.asarray(np.where(origin, 0.0, val))


def farthest_modulus(p: CArray, rho: FArray) -> FArray:
    """``max |Delta|`` over the intersection of the discs.

    Parameters
    ----------
    p, rho : ndarray, shape (F, n)
        Centres and radii (``inf``: inactive).

    Returns
    -------
    ndarray, shape (F,)
        ``-inf`` where the intersection is empty, ``inf`` where no disc is active.
    """
    cand = np.concatenate([_radial_points(p, rho, 1.0), circle_intersections(p, rho)], axis=1)
    ok = _inside_all(cand, p, rho)
    val = np.max(np.where(ok, np.abs(cand), -np.inf), axis=1, initial=-np.inf)
    unbounded = ~np.any(np.isfinite(rho), axis=1)
    return np.asarray(np.where(unbounded, np.inf, val))
