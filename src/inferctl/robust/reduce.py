"""Controller order reduction by balanced truncation of a normalized coprime factorization.

D-K controllers have the order of plant, weights and D-scales.  The controller
``K = M~^{-1} N~`` (normalized left coprime factors, :func:`inferctl.lti.coprime.normalized_lcf`)
is reduced by balanced truncation of the stable ``[N~ M~]`` (square-root method; Hankel singular
values below 1), and ``K_r = M~_r^{-1} N~_r``; unstable controllers (integrators) are handled
because the factors are stable (McFarlane & Glover 1990, Sec. 5; Zhou-Doyle-Glover Sec. 19.?).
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
from inferctl.lti.ssops import gramians

__all__ = ["ReducedController", "ReductionResult", "coprime_balanced_truncation",
           "reduce_controller"]

Array = NDArray[np.float64]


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


def _psd_factor(X: Array) -> Array:
    lam, V = np.linalg.eigh(0.5 * (X + X.T))
    return np.asarray(V * np.sqrt(np.clip(lam, 0.0, None)))


def _balanced_truncation(A: Array, B: Array, C: Array, D: Array, dt: float | None, order: int
                         ) -> tuple[tuple[Array, Array, Array, Array], Array]:
    sysf = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    P, Q = gramians(sysf)
    # square-root balancing: P = R R^T, Q = S S^T (symmetric square roots, which exist for
    # semidefinite Gramians of non-minimal realizations), svd(S^T R) = U Sigma V^T
    R = _psd_factor(P)
    S = _psd_factor(Q)
    U, sig, Vt = np.linalg.svd(S.T @ R)
    r = min(order, int(np.sum(sig > 1e-14 * max(float(sig[0]) if sig.size else 0.0, 1e-300))))
    s = sig[:r]
    Tl = (U[:, :r] / np.sqrt(s)).T @ S.T  # W^T
    Tr = R @ (Vt[:r].T / np.sqrt(s))  # V
    return (Tl @ A @ Tr, Tl @ B, C @ Tr, D), sig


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
    lcf = normalized_lcf(K)
    N, M = lcf.N, lcf.M
    A = np.asarray(N.A)
    if not (np.allclose(A, np.asarray(M.A)) and np.allclose(np.asarray(N.C), np.asarray(M.C))):
        raise DataError("normalized LCF factors do not share their realization (unexpected)")
    m = N.ninputs
    B = np.hstack([np.asarray(N.B), np.asarray(M.B)])
    C = np.asarray(N.C)
    D = np.hstack([np.asarray(N.D), np.asarray(M.D)])
    dt = None if K.dt in (0, None) else float(K.dt)
    if order == n:
        (Ar, Br, Cr, Dr), sig = (A, B, C, D), np.zeros(0)
        if n:
            sig = _balanced_truncation(A, B, C, D, dt, n)[1]
    else:
        (Ar, Br, Cr, Dr), sig = _balanced_truncation(A, B, C, D, dt, order)
    BN, BM = Br[:, :m], Br[:, m:]
    DN, DM = Dr[:, :m], Dr[:, m:]
    DMi = np.linalg.inv(DM)
    # K_r = M_r^{-1} N_r
    Ak = Ar - BM @ DMi @ Cr
    Bk = BN - BM @ DMi @ DN
    Ck = DMi @ Cr
    Dk = DMi @ DN
    Kr = control.ss(Ak, Bk, Ck, Dk) if dt is None else control.ss(Ak, Bk, Ck, Dk, dt)
    bound = 2.0 * float(np.sum(sig[order:])) if sig.size else 0.0
    return ReducedController(Kr, int(Kr.nstates), sig, bound)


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
                      rel_tol: float = 0.02, min_order: int = 1) -> ReductionResult:
    """Lowest-order coprime balanced truncation with ``J_WC(K_r) <= (1 + rel_tol) J_WC(K)``.

    Bisection on the order in ``[min_order, n]`` (about ``log2 n`` evaluations of ``J_WC``):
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

    Returns
    -------
    ReductionResult

    Raises
    ------
    DataError
        ``J_WC`` of the full controller is not finite.
    """
    full = float(j_wc(K))
    if not math.isfinite(full):
        raise DataError("the full controller has J_WC = inf (not robustly stable): nothing to "
                        "preserve by reduction")
    n = int(K.nstates)
    tried: dict[int, tuple[float, ReducedController]] = {n: (full, coprime_balanced_truncation(K, n))}

    def ok(r: int) -> bool:
        if r not in tried:
            red = coprime_balanced_truncation(K, r)
            try:
                v = float(j_wc(red.controller))
            except (DataError, np.linalg.LinAlgError, ValueError):
                v = math.inf
            tried[r] = (v, red)
        return tried[r][0] <= (1.0 + rel_tol) * full

    lo, hi = max(0, min(min_order, n)), n
    while lo < hi:  # invariant: hi is within tolerance
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid + 1
    v, red = tried[hi]
    return ReductionResult(red, full, v, tuple((r, tried[r][0]) for r in sorted(tried)))
