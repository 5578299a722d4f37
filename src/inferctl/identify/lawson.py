"""Lawson's iteration around SK + Levenberg-Marquardt (thesis Sec. 4.4, eq. (4.10)).

Lawson's weights ``w_k`` turn the weighted least-squares criterion (4.10) into the minimax
criterion (4.9): each iteration solves the weighted problem
(:mod:`inferctl.identify.least_squares`), then moves the weights towards the points of
largest error (the update under eq. (4.10)), with damping, backtracking and an
admissibility guard so that the max error cannot run away.  The steps here:

* :func:`~inferctl.identify.lawson_update.lawson_weights`: the damped weight update with a
  relative floor;
* :func:`~inferctl.identify.lawson_update.lawson_step`: one Lawson iteration with exponent
  backtracking;
* :func:`lawson_fit`: iteration 1 (SK + LM), the bounded loop, the snapshots of
  Fig. 4.15/4.16, and the best iterate.

The full derivation, the role of every option and what is guaranteed are in
``docs/identification.md``, Sec. "Lawson's iteration".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.identify.basis import OrthonormalBasis
from inferctl.identify.lawson_update import (
    LawsonOptions,
    lawson_step,
    lawson_stop,
    lawson_weights,
    stall_accept,
)
from inferctl.identify.least_squares import lm_refine, regressor_size, sk_iterations
from inferctl.identify.rational import (
    Admissible,
    Iterate,
    RationalProblem,
    bind_admissible,
    check_problem_size,
    data_scale,
    evaluate_iterate,
)

__all__ = ["LawsonOptions", "LawsonResult", "lawson_fit"]


@dataclass(frozen=True, eq=False)
class LawsonResult:
    """Outcome of :func:`lawson_fit`: the best iterate and the iteration history.

    Attributes
    ----------
    basis : OrthonormalBasis
        Basis of the best iterate.
    theta : list of ndarray
        Its basis coefficients (denominator last).
    values : ndarray, shape (N, R)
        Polynomial values ``P_k``.
    eps : ndarray, shape (N, R)
        Weighted errors.
    sigma : ndarray, shape (N,)
        ``||eps_k||_2``.
    criterion : ndarray
        Criterion (4.10) per Lawson iteration.
    hinf : ndarray
        Max error per Lawson iteration (of the current iterate).
    weights_snapshots, sigma_snapshots : dict[int, ndarray]
        Lawson weights and errors at the snapshot iterations and at the last one.
    final_weights : ndarray, shape (N,)
        Lawson weights at the end.
    condition_number : float
        Condition number of the last SK regression matrix.
    best_iteration : int
        Iteration of the best iterate.
    n_iter : int
        Lawson iterations run.
    converged : bool
        The weights stopped changing, the max error stopped improving (``hinf_rtol`` over
        ``patience`` iterations) or the data are reproduced.
    stop_reason : str
        ``"exact"``, ``"weights"`` (weights converged), ``"hinf"`` (max error converged),
        ``"stalled"`` (no exponent lowers the max error), ``"diverged"`` or ``"cap"``
        (``n_lawson`` reached while the max error still improved).
    sk_iterations : list of int
        SK steps per Lawson iteration.
    hinf_polish : ndarray
        Max error per minimax-polish iteration (empty before the polish).
    """

    basis: OrthonormalBasis
    theta: list[NDArray[np.float64]]
    values: NDArray[np.complex128]
    eps: NDArray[np.complex128]
    sigma: NDArray[np.float64]
    criterion: NDArray[np.float64]
    hinf: NDArray[np.float64]
    weights_snapshots: dict[int, NDArray[np.float64]]
    sigma_snapshots: dict[int, NDArray[np.float64]]
    final_weights: NDArray[np.float64]
    condition_number: float
    best_iteration: int
    n_iter: int
    converged: bool
    stop_reason: str = "cap"
    sk_iterations: list[int] = field(default_factory=list)
    hinf_polish: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


@dataclass(eq=False)
class _Trace:
    """History of the Lawson loop (local to one :func:`lawson_fit` call)."""

    opts: LawsonOptions
    criterion: list[float] = field(default_factory=list)
    hinf: list[float] = field(default_factory=list)
    sk: list[int] = field(default_factory=list)
    w_snap: dict[int, NDArray] = field(default_factory=dict)
    s_snap: dict[int, NDArray] = field(default_factory=dict)

    def record(self, it: int, w: NDArray, cur: Iterate, n_sk: int) -> None:
        self.sk.append(n_sk)
        self.criterion.append(float(np.sum(w * cur.sigma**2)))
        self.hinf.append(cur.hinf)
        if it in self.opts.snapshots:
            self.w_snap[it] = lawson_weights(w, cur.sigma, self.opts.exponent, self.opts.weight_floor)
            self.s_snap[it] = cur.sigma.copy()

    def close(self, it: int, w: NDArray, cur: Iterate) -> None:
        """Store the final state for the snapshots not reached and for the last iteration."""
        o = self.opts
        w_end = lawson_weights(w, cur.sigma, o.exponent, o.weight_floor) if cur.hinf > 0 else w.copy()
        for k in [*(k for k in o.snapshots if k > it), it]:
            self.w_snap[k] = w_end.copy()
            self.s_snap[k] = cur.sigma.copy()


def lawson_fit(
    prob: RationalProblem,
    options: LawsonOptions | None = None,
    *,
    admissible: Admissible | None = None,
) -> LawsonResult:
    """Lawson iteration around SK + Levenberg-Marquardt (eq. (4.10) and the update below it).

    Iteration 1 (uniform weights): SK to convergence, then LM on the true criterion.  Each
    later iteration updates the weights (:func:`~inferctl.identify.lawson_update.lawson_weights`)
    and re-solves the weighted problem warm-started at the previous iterate
    (:func:`~inferctl.identify.lawson_update.lawson_step`); the iterate with
    the smallest max error that passes the guard is returned.  Derivation, options and
    guarantees: ``docs/identification.md``, Sec. "Lawson's iteration".

    Parameters
    ----------
    prob : RationalProblem
        The data.
    options : LawsonOptions, optional
        Iteration bounds and tolerances (default :class:`LawsonOptions`).
    admissible : callable, optional
        ``admissible(basis, coefs) -> bool``; iterates for which it is false are rejected
        (iteration 1 is kept regardless, flagged by the caller's own check).

    Returns
    -------
    LawsonResult

    Raises
    ------
    DataError
        If the grid has too few frequencies for the order (``n_par >= 2 n_freq``).
    """
    o = LawsonOptions() if options is None else options
    check_problem_size(prob)
    N = prob.F.shape[0]
    gk = regressor_size(prob)
    scale = data_scale(prob)

    w = np.full(N, 1.0 / N)
    start = sk_iterations(prob, w, gk, max_sk=o.max_sk, sk_tol=o.sk_tol, basis_floor=o.basis_floor)
    coefs = lm_refine(prob, start.basis.values, np.sqrt(w), start.coefs, max_iter=2 * o.max_gn,
                      tol=o.gn_tol, accept=bind_admissible(admissible, start.basis))
    cond = start.condition_number
    cur = evaluate_iterate(prob, start.basis, coefs)
    trace = _Trace(o)
    trace.record(1, w, cur, start.n_iter)
    cur_adm = admissible is None or admissible(cur.basis, cur.coefs)
    best, it_best, best_adm = cur, 1, cur_adm
    converged = cur.hinf <= o.exact_tol * scale
    reason = "exact" if converged else "cap"
    best_hist = [best.hinf]
    it = 1
    n_rejected = 0
    n_max = max(1, int(o.n_lawson))
    while not converged and it < n_max and np.isfinite(cur.hinf):
        it += 1
        step = lawson_step(prob, w, cur, cur_adm, gk, o, admissible=admissible, condition_number=cond)
        cond = step.condition_number
        ok = step.accepted or stall_accept(step, it, best, o, admissible)
        n_rejected = 0 if ok else n_rejected + 1
        change_w = float(np.sum(np.abs(step.weights - w)))
        w = step.weights  # the weights move (smallest exponent if rejected) ...
        if ok and step.candidate is not None:  # ... the iterate only if it passed the test
            cur, cur_adm = step.candidate, True
        trace.record(it, w, cur, step.n_sk)
        if cur_adm and (cur.hinf < best.hinf or not best_adm):
            best, it_best, best_adm = cur, it, True
        best_hist.append(best.hinf)
        stop = lawson_stop(cur.hinf, ok, change_w, best_hist, n_rejected, scale, o)
        if stop is not None:
            converged, reason = stop != "stalled", stop
            break
    if not np.isfinite(cur.hinf):
        reason = "diverged"
    trace.close(it, w, cur)
    return LawsonResult(
        basis=best.basis,
        theta=best.coefs,
        values=best.P,
        eps=best.eps,
        sigma=best.sigma,
        criterion=np.array(trace.criterion),
        hinf=np.array(trace.hinf),
        weights_snapshots=trace.w_snap,
        sigma_snapshots=trace.s_snap,
        final_weights=w,
        condition_number=float(cond),
        best_iteration=it_best,
        n_iter=it,
        converged=converged,
        stop_reason=reason,
        sk_iterations=trace.sk,
    )
