"""One Lawson iteration: the damped weight update and exponent backtracking (Sec. 4.4, eq. (4.10)).

Lawson's update ``w_k <- w_k sigma_k^beta / sum_j w_j sigma_j^beta`` (under eq. (4.10)) moves
the least-squares weights towards the points of largest error; :func:`lawson_step` halves
``beta`` until the new weighted least-squares iterate does not raise the max error by more
than a tolerance and passes the guard (``docs/identification.md``, Sec. "Lawson's iteration").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.least_squares import lm_refine, project_coefficients, sk_solve, weighted_basis
from inferctl.identify.rational import (
    Admissible,
    Iterate,
    RationalProblem,
    bind_admissible,
    evaluate_iterate,
    polynomial_values,
    weighted_cost,
)

__all__ = ["LawsonOptions", "LawsonStep", "lawson_step", "lawson_stop", "lawson_weights", "stall_accept"]


@dataclass(frozen=True)
class LawsonOptions:
    """Options of :func:`~inferctl.identify.lawson.lawson_fit` (``docs/identification.md``).

    Attributes
    ----------
    n_lawson : int
        Maximum number of Lawson iterations (thesis: 50); ``1`` gives the plain weighted
        least-squares (H2 on the grid) fit.
    max_sk : int
        SK iterations in the first Lawson iteration.
    max_sk_inner : int
        Extra SK candidates in later (warm-started) iterations (0: warm start only).
    max_gn : int
        Levenberg-Marquardt iterations per Lawson iteration (the first one gets twice).
    sk_tol, gn_tol : float
        Relative change tolerances of SK (denominator values) and LM (cost).
    exact_tol : float
        Stop when the max error is below ``exact_tol`` times the largest weighted data.
    lawson_tol : float
        Stop when the Lawson weights change by less than this (1-norm; they sum to one).
    exponent : float
        Lawson exponent ``beta`` in ``w <- w sigma^beta`` (thesis: 1).
    max_backtrack : int
        Halvings of the exponent tried when a Lawson step raises the max error.
    monotone_tol : float
        Relative increase of the max error still accepted without backtracking.
    stall_tol : float
        In the first ``n_free`` iterations, a rejected smallest-exponent step is still
        taken if its max error is within ``1 + stall_tol`` of the best so far.
    max_rejected : int
        Consecutive rejected iterations after which the iteration stops.
    n_free : int
        Number of iterations in which the ``stall_tol`` rule applies.
    basis_floor : float
        Relative floor on the basis weights.
    weight_floor : float
        Relative floor ``w_k >= weight_floor max_j w_j`` on the Lawson weights.
    snapshots : tuple of int
        Iteration counts at which weights and errors are stored (Fig. 4.15, 4.16).
    hinf_rtol : float
        Convergence of the max error: stop when the best max error has improved by less
        than this fraction over the last ``patience`` iterations (``n_lawson`` is then only
        a safety cap; reaching it while still improving is reported as ``stop_reason="cap"``).
    patience : int
        Iterations over which ``hinf_rtol`` is judged.
    """

    n_lawson: int = 50
    max_sk: int = 20
    max_sk_inner: int = 0
    max_gn: int = 20
    sk_tol: float = 1e-10
    gn_tol: float = 1e-9
    exact_tol: float = 1e-11
    lawson_tol: float = 1e-6
    exponent: float = 1.0
    max_backtrack: int = 3
    monotone_tol: float = 1e-3
    stall_tol: float = 0.02
    max_rejected: int = 3
    n_free: int = 10
    basis_floor: float = 1e-8
    weight_floor: float = 1e-3
    snapshots: tuple[int, ...] = (4, 5, 15, 50)
    hinf_rtol: float = 1e-3
    patience: int = 8

    def __post_init__(self) -> None:
        object.__setattr__(self, "snapshots", tuple(int(k) for k in self.snapshots))


@dataclass(frozen=True, eq=False)
class LawsonStep:
    """Outcome of one :func:`lawson_step`.

    Attributes
    ----------
    weights : ndarray, shape (N,)
        The new Lawson weights (of the last exponent tried).
    candidate : Iterate or None
        The weighted least-squares iterate of those weights (``None`` if no basis could be built).
    accepted : bool
        The candidate passed the monotonicity and admissibility tests.
    n_sk : int
        SK steps used.
    condition_number : float
        Condition number of the last SK matrix (unchanged without inner SK steps).
    """

    weights: NDArray[np.float64]
    candidate: Iterate | None
    accepted: bool
    n_sk: int
    condition_number: float


def lawson_weights(w: NDArray, sigma: NDArray, beta: float, weight_floor: float) -> NDArray:
    """Damped Lawson update ``w_k sigma_k^beta / sum`` with a relative floor (under eq. (4.10)).

    Parameters
    ----------
    w : ndarray, shape (N,)
        Current weights.
    sigma : ndarray, shape (N,)
        Current errors ``sigma_k``.
    beta : float
        Exponent.
    weight_floor : float
        Relative floor on the new weights.

    Returns
    -------
    ndarray, shape (N,)
        New weights, summing to one.
    """
    ws = w * (sigma / np.max(sigma)) ** beta
    ws = np.maximum(ws, weight_floor * np.max(ws))
    return ws / np.sum(ws)


def _warm_started_lm(
    prob: RationalProblem, b_t: OrthonormalBasis, w: NDArray, cur: Iterate, opts: LawsonOptions,
    admissible: Admissible | None, cond: float,
) -> tuple[list[NDArray], int, float]:
    """Weighted LS for weights ``w``: LM from the previous iterate (plus optional SK candidates)."""
    sqrt_t = np.sqrt(w)
    c_t = lm_refine(prob, b_t.values, sqrt_t, project_coefficients(b_t, cur.P, prob.degrees),
                    max_iter=opts.max_gn, tol=opts.gn_tol, accept=bind_admissible(admissible, b_t))
    c_best, j_best = c_t, weighted_cost(prob, b_t.values, w, c_t)
    d_sk = cur.d
    c_sk = c_t
    n_sk = 0
    for _ in range(max(0, opts.max_sk_inner)):
        c_sk, cond = sk_solve(prob, b_t.values, sqrt_t, d_sk)
        d_sk = np.sum(prob.L * polynomial_values(b_t.values, c_sk), axis=1)
        n_sk += 1
    if opts.max_sk_inner > 0:
        c_sk = lm_refine(prob, b_t.values, sqrt_t, c_sk, max_iter=opts.max_gn, tol=opts.gn_tol,
                         accept=bind_admissible(admissible, b_t))
        j_sk = weighted_cost(prob, b_t.values, w, c_sk)
        if j_sk < j_best:
            c_best, j_best = c_sk, j_sk
    return c_best, n_sk, cond


def lawson_step(
    prob: RationalProblem,
    w: NDArray,
    cur: Iterate,
    cur_admissible: bool,
    gk: NDArray,
    opts: LawsonOptions,
    *,
    admissible: Admissible | None = None,
    condition_number: float = np.inf,
) -> LawsonStep:
    """One Lawson iteration with exponent backtracking (``beta = exponent / 2^m``).

    The smallest ``m <= max_backtrack`` is taken for which the weighted least-squares
    iterate raises the max error by at most ``monotone_tol`` (any rise if the current
    iterate is not admissible) and is admissible.

    Parameters
    ----------
    prob : RationalProblem
        The problem.
    w : ndarray, shape (N,)
        Current Lawson weights.
    cur : Iterate
        Current iterate.
    cur_admissible : bool
        Whether ``cur`` passes the guard.
    gk : ndarray, shape (N,)
        Regressor size (:func:`~inferctl.identify.least_squares.regressor_size`).
    opts : LawsonOptions
        Options.
    admissible : callable, optional
        The guard ``admissible(basis, coefs) -> bool``.
    condition_number : float
        Condition number carried from the previous SK step.

    Returns
    -------
    LawsonStep
    """
    w_try = w
    ok = False
    n_sk = 0
    cand = None
    cond = condition_number
    for m in range(max(0, opts.max_backtrack) + 1):
        w_try = lawson_weights(w, cur.sigma, opts.exponent / 2.0**m, opts.weight_floor)
        try:
            b_t = weighted_basis(prob, w_try, gk, cur.d, opts.basis_floor)
        except DataError:
            continue
        c_best, n_used, cond = _warm_started_lm(prob, b_t, w_try, cur, opts, admissible, cond)
        n_sk += n_used
        cand = evaluate_iterate(prob, b_t, c_best)
        if (
            np.isfinite(cand.hinf)
            and (cand.hinf <= (1.0 + opts.monotone_tol) * cur.hinf or not cur_admissible)
            and (admissible is None or admissible(b_t, c_best))
        ):
            ok = True
            break
    return LawsonStep(w_try, cand, ok, n_sk, cond)


def stall_accept(
    step: LawsonStep, it: int, best: Iterate, opts: LawsonOptions, admissible: Admissible | None
) -> bool:
    """Decide whether a rejected smallest-exponent step is taken anyway (Lawson must move).

    Parameters
    ----------
    step : LawsonStep
        The rejected step.
    it : int
        Its iteration number (the rule applies for ``it <= n_free``).
    best : Iterate
        Best iterate so far.
    opts : LawsonOptions
        Options (``n_free``, ``stall_tol``).
    admissible : callable, optional
        The guard.

    Returns
    -------
    bool
        The candidate is finite, admissible and within ``1 + stall_tol`` of the best max error.
    """
    cand = step.candidate
    return bool(
        it <= opts.n_free and cand is not None and np.isfinite(cand.hinf)
        and cand.hinf <= (1.0 + opts.stall_tol) * best.hinf
        and (admissible is None or admissible(cand.basis, cand.coefs))
    )


def lawson_stop(hinf: float, accepted: bool, change_w: float, best_hist: list[float],
                n_rejected: int, scale: float, opts: LawsonOptions) -> str | None:
    """Decide whether the Lawson loop stops after an iteration (shared by the SISO and MIMO loops).

    Parameters
    ----------
    hinf : float
        Max error of the current iterate.
    accepted : bool
        The iteration's step was taken.
    change_w : float
        ``sum_k |w_k^new - w_k|`` of the iteration.
    best_hist : list of float
        Best admissible max error after each iteration so far (this one last).
    n_rejected : int
        Consecutive rejected iterations.
    scale : float
        Size of the data (``exact_tol`` is relative to it).
    opts : LawsonOptions
        ``exact_tol``, ``lawson_tol``, ``patience``, ``hinf_rtol``, ``max_rejected``.

    Returns
    -------
    str or None
        ``"exact"`` (max error at the data's rounding), ``"weights"`` (the weights no longer
        move), ``"hinf"`` (the best max error did not improve by ``hinf_rtol`` over
        ``patience`` iterations): converged; ``"stalled"`` (``max_rejected`` rejections in a
        row, not converged); ``None``: go on.
    """
    p = max(1, int(opts.patience))
    if hinf <= opts.exact_tol * scale or (accepted and change_w < opts.lawson_tol):
        return "exact" if hinf <= opts.exact_tol * scale else "weights"
    if len(best_hist) > p and best_hist[-p - 1] - best_hist[-1] <= opts.hinf_rtol * best_hist[-1]:
        return "hinf"  # the best max error no longer improves
    if n_rejected >= opts.max_rejected:
        return "stalled"  # no exponent lowers the max error; the polish (SISO) takes over
    return None
