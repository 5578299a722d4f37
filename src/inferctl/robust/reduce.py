"""Controller order reduction by balanced truncation of a normalized coprime factorization.

D-K controllers have the order of plant, weights and D-scales.  The controller
``K = M~^{-1} N~`` (normalized left coprime factors, :func:`inferctl.lti.coprime.normalized_lcf`)
is reduced by balanced truncation of the stable ``[N~ M~]`` (square-root method on Gramian
factors computed as factors, :mod:`inferctl.lti.smith`, in the controller's own time
base; Hankel singular values below 1), and ``K_r = M~_r^{-1} N~_r``; unstable controllers
(integrators) are handled because the factors are stable (McFarlane & Glover 1990, Sec. 5).
:func:`reduce_controller` picks the lowest order whose worst-case performance ``J_WC`` stays
within a relative tolerance (issue: 2 %) of the full controller's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.lti.coprime import normalized_lcf
from inferctl.lti.realization import balance_states
from inferctl.lti.smith import gramian_factors
from inferctl.lti.ssops import make_ss
from inferctl.lti.timebase import Discrete, timebase_of

__all__ = ["HSV_RTOL", "ReducedController", "ReductionResult", "coprime_balanced_truncation",
           "reduce_controller"]

Array = NDArray[np.float64]

#: Hankel singular values below this fraction of the largest are numerically zero: the square-root
#: method's small values carry an absolute error of order ``eps sigma_1 cond`` and their balanced
#: states are arbitrary, so truncating only them can create spurious unstable poles (measured on
#: a 128-state K9_RP: order 127 and 96 gave closed-loop poles at |z| = 1.17-1.28). Above this
#: level the truncation error bound ``2 sum sigma_tail`` is below ~1e-6 for the D-K controllers.
HSV_RTOL = 1e-8


@dataclass(frozen=True, eq=False)
class ReducedController:
    """A controller reduced to ``order`` states.

    Attributes
    ----------
    controller : control.StateSpace
        ``K_r``.
    order : int
        Its number of states.
    hankel_singular_values : ndarray
        Of the full ``[N~ M~]`` (decreasing, all below 1).
    error_bound : float
        ``2 sum_{i > order} sigma_i``: bound on ``||[N~ M~] - [N~_r M~_r]||_inf``.
    """

    controller: control.StateSpace
    order: int
    hankel_singular_values: Array
    error_bound: float


@dataclass(frozen=True, eq=False)
class _BalancedFactors:
    """The normalized LCF ``[N~ M~]`` of a controller with its square-root balancing data.

    Computed once per controller (:func:`_balanced_factors`); every truncation order then costs
    one slice (:func:`_truncate`).  ``U, sig, Vt``: ``svd(Lo^T Lc)`` with the Gramian factors of
    :func:`inferctl.lti.smith.gramian_factors`; ``sig`` padded with zeros to the state count.
    """

    A: Array
    B: Array
    C: Array
    D: Array
    dt: float | None
    m: int
    Lc: Array
    Lo: Array
    U: Array
    sig: Array
    Vt: Array


def _balanced_factors(K: control.StateSpace) -> _BalancedFactors:
    """Return the normalized LCF of ``K`` (states balanced first) and its Gramian factors' SVD."""
    n = int(K.nstates)
    tb = timebase_of(K)
    dt = tb.ts_s if isinstance(tb, Discrete) else None
    t = balance_states(np.asarray(K.A), np.asarray(K.B), np.asarray(K.C)) if n else np.ones(0)
    K = make_ss(np.asarray(K.A) * (1 / t)[:, None] * t[None, :], np.asarray(K.B) / t[:, None],
                np.asarray(K.C) * t[None, :], np.asarray(K.D), tb)
    lcf = normalized_lcf(K)
    N, M = lcf.N, lcf.M
    A = np.asarray(N.A)
    if not (np.allclose(A, np.asarray(M.A)) and np.allclose(np.asarray(N.C), np.asarray(M.C))):
        raise DataError("normalized LCF factors do not share their realization (unexpected)")
    B = np.hstack([np.asarray(N.B), np.asarray(M.B)])
    C = np.asarray(N.C)
    D = np.hstack([np.asarray(N.D), np.asarray(M.D)])
    if n == 0:
        e = np.zeros((0, 0))
        return _BalancedFactors(A, B, C, D, dt, N.ninputs, e, e, e, np.zeros(0), e)
    sysf = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    Lc, Lo = gramian_factors(sysf)
    U, sig, Vt = np.linalg.svd(Lo.T @ Lc, full_matrices=False)
    sig = np.concatenate([sig, np.zeros(A.shape[0] - sig.size)])
    return _BalancedFactors(A, B, C, D, dt, N.ninputs, Lc, Lo, U, sig, Vt)


def _truncate(bf: _BalancedFactors, order: int) -> ReducedController:
    """Square-root balanced truncation of ``[N~ M~]`` to ``order`` states, back to ``M_r^{-1} N_r``.

    ``W^T = Sigma_r^{-1/2} U_r^T Lo^T``, ``V = Lc V_r Sigma_r^{-1/2}`` (the square-root method;
    Zhou, Doyle & Glover 1996, Ch. 7).  The factors come from
    :func:`inferctl.lti.smith.gramian_factors`, so every Hankel singular value is accurate to
    about ``eps ||Lc|| ||Lo||`` (not ``sqrt(eps ||P|| ||Q||)``).
    """
    n, sig = bf.A.shape[0], bf.sig
    if order == n:
        Ar, Br, Cr, Dr = bf.A, bf.B, bf.C, bf.D
    else:
        r = min(order, int(np.sum(sig > 1e-14 * max(float(sig[0]) if sig.size else 0.0, 1e-300))))
        s = sig[:r]
        Tl = (bf.U[:, :r] / np.sqrt(s)).T @ bf.Lo.T  # W^T
        Tr = bf.Lc @ (bf.Vt[:r].T / np.sqrt(s))  # V
        Ar, Br, Cr, Dr = Tl @ bf.A @ Tr, Tl @ bf.B, bf.C @ Tr, bf.D
    m = bf.m
    BN, BM = Br[:, :m], Br[:, m:]
    DN, DM = Dr[:, :m], Dr[:, m:]
    DMi = np.linalg.inv(DM)
    # K_r = M_r^{-1} N_r
    Ak = Ar - BM @ DMi @ Cr
    Bk = BN - BM @ DMi @ DN
    Ck = DMi @ Cr
    Dk = DMi @ DN
    dt = bf.dt
    Kr = control.ss(Ak, Bk, Ck, Dk) if dt is None else control.ss(Ak, Bk, Ck, Dk, dt)
    bound = 2.0 * float(np.sum(sig[order:])) if sig.size else 0.0
    return ReducedController(Kr, int(Kr.nstates), sig, bound)


def coprime_balanced_truncation(K: control.StateSpace, order: int) -> ReducedController:
    """Reduce ``K`` to ``order`` states via balanced truncation of its normalized LCF.

    Parameters
    ----------
    K : control.StateSpace
        Controller (may be unstable), continuous or discrete.
    order : int
        Number of states kept, ``0 <= order <= K.nstates``.

    Returns
    -------
    ReducedController

    Raises
    ------
    DataError
        ``order`` out of range.
    """
    n = int(K.nstates)
    if not (0 <= order <= n):
        raise DataError(f"order must lie in [0, {n}] (the controller's states), got {order}")
    return _truncate(_balanced_factors(K), order)


@dataclass(frozen=True, eq=False)
class ReductionResult:
    """Outcome of :func:`reduce_controller`.

    Attributes
    ----------
    reduced : ReducedController
        The lowest-order controller within tolerance (the full one if none is).
    full_value : float
        ``J_WC`` of the full controller.
    value : float
        ``J_WC`` of the reduced controller.
    tried : tuple of (int, float)
        Every tested ``(order, J_WC)``.
    """

    reduced: ReducedController
    full_value: float
    value: float
    tried: tuple[tuple[int, float], ...]


def reduce_controller(K: control.StateSpace, j_wc: Callable[[control.StateSpace], float], *,
                      rel_tol: float = 0.02, min_order: int = 1,
                      full_value: float | None = None) -> ReductionResult:
    """Lowest-order coprime balanced truncation with ``J_WC(K_r) <= (1 + rel_tol) J_WC(K)``.

    Bisection on the order in ``[min_order, n_num]`` (about ``log2 n_num`` evaluations of
    ``J_WC``), where ``n_num`` counts the Hankel singular values above :data:`HSV_RTOL` times
    the largest (the numerical order of ``[N~ M~]``; the orders above it only truncate states
    whose balanced coordinates rounding decides, and are never tried). If ``K_{n_num}`` is not
    within tolerance the full controller is returned.
    it assumes that an order within tolerance stays within tolerance when states are added,
    which holds for balanced truncation up to the non-monotone cases near the error bound; every
    tested ``(order, J_WC)`` is reported, and the returned order ``r`` has ``r - 1`` tested and
    out of tolerance (or ``r = min_order``).  The Hankel singular values of the full
    factorization come with the result.

    Parameters
    ----------
    K : control.StateSpace
        Full controller.
    j_wc : callable
        Worst-case performance of a controller (e.g. a closure over
        :func:`inferctl.robust.worst_case.worst_case_performance`), ``inf`` if not robustly stable.
    rel_tol : float
        Allowed relative increase (issue 9: 2 %).
    min_order : int
        Smallest order tried.
    full_value : float, optional
        ``j_wc(K)`` if the caller has it already (it is not evaluated again).

    Returns
    -------
    ReductionResult

    Raises
    ------
    DataError
        ``J_WC`` of the full controller is not finite.
    """
    full = float(j_wc(K) if full_value is None else full_value)
    if not math.isfinite(full):
        raise DataError("the full controller has J_WC = inf (not robustly stable): nothing to "
                        "preserve by reduction")
    n = int(K.nstates)
    bf = _balanced_factors(K)  # once: every order below is a slice of the same balancing
    whole = _truncate(bf, n)
    tried: dict[int, tuple[float, ReducedController]] = {n: (full, whole)}
    hsv = whole.hankel_singular_values
    n_num = int(np.sum(hsv > HSV_RTOL * hsv[0])) if hsv.size and hsv[0] > 0 else n

    def ok(r: int) -> bool:
        if r not in tried:
            red = _truncate(bf, r)
            try:
                v = float(j_wc(red.controller))
            except (DataError, np.linalg.LinAlgError, ValueError):
                v = math.inf
            tried[r] = (v, red)
        return tried[r][0] <= (1.0 + rel_tol) * full

    lo, hi = max(0, min(min_order, n_num)), n_num
    if hi < n and not ok(hi):
        hi = lo = n  # even the numerically full truncation is out of tolerance: keep K
    while lo < hi:  # invariant: hi is within tolerance
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid + 1
    v, red = tried[hi]
    return ReductionResult(red, full, v, tuple((r, tried[r][0]) for r in sorted(tried)))
