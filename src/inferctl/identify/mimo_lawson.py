"""SK, Levenberg-Marquardt and Lawson's iteration for the MIMO RMFD fit (Sec. 4.4, eq. (4.10)).

The MIMO counterparts of :mod:`inferctl.identify.least_squares` and
:mod:`inferctl.identify.lawson` on a :class:`~inferctl.identify.mimo_rational.MimoRationalProblem`
(``docs/mimo.md``).  Shared with the SISO fit: the orthonormal basis
(:func:`~inferctl.identify.basis.arnoldi_basis`), Cholesky-QR least squares
(:func:`~inferctl.identify.qr.scaled_lstsq`, :func:`~inferctl.identify.qr.cholqr`), the damped
Lawson update (:func:`~inferctl.identify.lawson_update.lawson_weights`) and the options
(:class:`~inferctl.identify.lawson_update.LawsonOptions`).  The steps are those of
``docs/identification.md`` with ``1 / d_k`` replaced by ``Y_k = X_k^{-1}``:

* SK: ``min sum_k w_k ||S o (W (F_k L_k - I) P_k Y_k^{prev})||_F^2`` (linear), repeated;
* LM on the true ``J_w = sum_k w_k ||E_k||_F^2`` (4.10), steps accepted only if ``J_w`` drops;
* Lawson: ``w_k <- w_k sigma_max(E_k)^beta / sum`` (the update under (4.10)) with exponent
  backtracking, a weight floor, the admissibility guard and the best iterate kept.

The minimax polish of the SISO fit is not applied (``sigma_max`` of a matrix is not smooth
where singular values cross; ``docs/mimo.md``, "What is left").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis, arnoldi_basis
from inferctl.identify.lawson_update import LawsonOptions, lawson_stop, lawson_weights
from inferctl.identify.least_squares import LM_LAMBDA0, LM_MAX_TRIES
from inferctl.identify.mimo_rational import MimoIterate, MimoRationalProblem, evaluate_mimo, mimo_columns
from inferctl.identify.qr import cholqr, scaled_lstsq

__all__ = ["MimoAdmissible", "MimoLawsonResult", "mimo_lawson_fit", "mimo_lm_refine", "mimo_sk",
           "sigma_of_data"]

#: ``admissible(basis, theta) -> bool``: the guard on iterates (stability under ``K_exp``).
MimoAdmissible = Callable[[OrthonormalBasis, NDArray], bool]


@dataclass(frozen=True, eq=False)
class MimoLawsonResult:
    """Outcome of :func:`mimo_lawson_fit`.

    Attributes
    ----------
    best : MimoIterate
        The iterate with the smallest max error that passed the guard.
    criterion : ndarray
        ``J_w`` (4.10) per Lawson iteration.
    hinf : ndarray
        Max error per Lawson iteration (of the current iterate).
    final_weights : ndarray, shape (N,)
        Lawson weights at the end.
    condition_number : float
        Condition number of the last SK regression (column scaled).
    best_iteration, n_iter : int
        Iteration of ``best`` and iterations run.
    converged : bool
        Weights or max error converged, or the data are reproduced.
    stop_reason : str
        ``"exact"``, ``"weights"``, ``"hinf"``, ``"stalled"``, ``"diverged"`` or ``"cap"``.
    sk_steps : list of int
        SK steps per Lawson iteration (only the first runs SK).
    """

    best: MimoIterate
    criterion: NDArray[np.float64]
    hinf: NDArray[np.float64]
    final_weights: NDArray[np.float64]
    condition_number: float
    best_iteration: int
    n_iter: int
    converged: bool
    stop_reason: str
    sk_steps: list[int] = field(default_factory=list)


def _regressor_size(prob: MimoRationalProblem) -> NDArray:
    """``g_k = ||W (F_k L_k - I)||_F^2 / R`` times the mean square entrywise weight."""
    R = prob.R
    G = prob.W @ (prob.F @ prob.L - np.eye(R)[None])
    return np.sum(np.abs(G) ** 2, axis=(1, 2)) / R * np.mean(prob.S**2, axis=(1, 2))


def _basis(prob: MimoRationalProblem, w: NDArray, gk: NDArray, Y: NDArray, floor: float
           ) -> OrthonormalBasis:
    """Basis orthonormal for ``(w + floor) g ||Y||_F^2 / m`` (near-orthogonal columns)."""
    om = (w + floor * np.max(w)) * gk * np.sum(np.abs(Y) ** 2, axis=(1, 2)) / prob.m
    if not np.all(np.isfinite(om)) or np.max(om) <= 0:
        raise DataError("the basis weights are not finite (a singular model denominator)")
    return arnoldi_basis(prob.points, om / np.max(om), int(prob.nu))


def _project(prob: MimoRationalProblem, basis: OrthonormalBasis, P: NDArray) -> NDArray:
    """Coefficients of the values ``P`` in ``basis``, right-normalized to ``A_nu = I``."""
    T = np.real(np.einsum("kj,k,krc->jrc", np.conj(basis.values), basis.weights, P))
    lead = T[int(prob.nu), prob.n_num :, :]
    T = T @ np.linalg.inv(lead)
    T[~prob.free] = 0.0
    T[int(prob.nu), prob.n_num :, :] = np.eye(prob.m)
    return T


def _sk_solve(prob: MimoRationalProblem, basis: OrthonormalBasis, sqrt_w: NDArray, Y: NDArray
              ) -> tuple[NDArray, float]:
    G = prob.W @ (prob.F @ prob.L - np.eye(prob.R)[None])
    cols, fixed = mimo_columns(prob, basis.values, G, Y, sqrt_w)
    x, cond = scaled_lstsq(cols, -fixed)
    return prob.theta_matrix(x), cond


def mimo_sk(prob: MimoRationalProblem, w: NDArray, *, max_sk: int, sk_tol: float,
            basis_floor: float) -> tuple[MimoIterate, float, int]:
    """Sanathanan-Koerner iterations from ``Y = I`` until ``X_k`` stops changing (``max_sk``).

    Parameters
    ----------
    prob : MimoRationalProblem
        The problem.
    w : ndarray, shape (N,)
        Lawson weights.
    max_sk : int
        Maximum SK steps (at least one).
    sk_tol : float
        Relative change of the denominators ``X_k`` below which SK stops.
    basis_floor : float
        Relative floor on the basis weights.

    Returns
    -------
    iterate : MimoIterate
        The last SK iterate.
    cond : float
        Condition number of its regression.
    n_sk : int
        Steps run.
    """
    gk = _regressor_size(prob)
    sqrt_w = np.sqrt(w)
    Y = np.broadcast_to(np.eye(prob.m, dtype=complex), (prob.F.shape[0], prob.m, prob.m))
    X_prev = np.asarray(Y)
    cur: MimoIterate | None = None
    cond = np.inf
    k = 0
    for k in range(1, max(1, int(max_sk)) + 1):  # noqa: B007
        basis = _basis(prob, w, gk, Y, basis_floor)
        theta, cond = _sk_solve(prob, basis, sqrt_w, Y)
        cur = evaluate_mimo(prob, basis, theta)
        X = prob.L @ cur.P
        change = np.max(np.abs(X - X_prev)) / max(float(np.max(np.abs(X))), 1e-300)
        X_prev, Y = X, cur.Y
        if not np.all(np.isfinite(cur.Y)) or change < sk_tol:
            break
    assert cur is not None
    return cur, float(cond), k


def _residual(prob: MimoRationalProblem, it: MimoIterate, sqrt_w: NDArray) -> NDArray:
    r = (sqrt_w[:, None, None] * it.E).reshape(-1)
    return np.concatenate([r.real, r.imag])


def mimo_lm_refine(prob: MimoRationalProblem, start: MimoIterate, w: NDArray, *, max_iter: int,
                   tol: float, accept: Callable[[NDArray], bool] | None = None) -> MimoIterate:
    """Levenberg-Marquardt on ``J_w = sum_k w_k ||E_k||_F^2`` (4.10), bounded by ``max_iter``.

    Steps ``-(J^T J + lam s_1^2 I)^{-1} J^T r`` in column-scaled coordinates from one
    Cholesky-QR + SVD per iteration; a step is taken only if it lowers ``J_w`` and (when the
    start passes it) the guard ``accept(theta)`` holds.

    Parameters
    ----------
    prob : MimoRationalProblem
        The problem.
    start : MimoIterate
        The start (its basis is kept).
    w : ndarray, shape (N,)
        Lawson weights.
    max_iter : int
        Maximum iterations.
    tol : float
        Stop when the relative decrease of ``J_w`` is below ``tol``.
    accept : callable, optional
        ``accept(theta) -> bool``.

    Returns
    -------
    MimoIterate
        ``J_w`` at most that of ``start``.
    """
    basis = start.basis
    sqrt_w = np.sqrt(w)
    cur = start
    r = _residual(prob, cur, sqrt_w)
    cost = float(r @ r)
    if not np.isfinite(cost):
        return start
    lam = LM_LAMBDA0
    if accept is not None and not accept(cur.theta):
        accept = None
    eye = np.eye(prob.R)[None]
    for _ in range(int(max_iter)):
        G = -(prob.W @ (eye - cur.model @ prob.L))
        J, _fx = mimo_columns(prob, basis.values, G, cur.Y, sqrt_w)
        cn = np.linalg.norm(J, axis=0)
        cn[cn == 0] = 1.0
        try:
            Q, Rf = cholqr(J / cn)
            U, S, Vt = np.linalg.svd(Rf)
        except np.linalg.LinAlgError:
            break
        g = U.T @ (Q.T @ r)
        theta0 = cur.theta[prob.free]
        improved, rel = False, 0.0
        for _try in range(LM_MAX_TRIES):
            step = -(Vt.T @ (S / (S**2 + lam * S[0] ** 2) * g)) / cn
            cand = evaluate_mimo(prob, basis, prob.theta_matrix(theta0 + step))
            r_new = _residual(prob, cand, sqrt_w)
            c_new = float(r_new @ r_new)
            if np.isfinite(c_new) and c_new < cost and (accept is None or accept(cand.theta)):
                improved, rel = True, (cost - c_new) / max(cost, 1e-300)
                cur, r, cost = cand, r_new, c_new
                lam = max(lam / 5.0, 1e-16)
                break
            lam *= 10.0
        if not improved or rel < tol:
            break
    return cur


def _bind(admissible: MimoAdmissible | None, basis: OrthonormalBasis
          ) -> Callable[[NDArray], bool] | None:
    return None if admissible is None else (lambda th: admissible(basis, th))


def _step(prob: MimoRationalProblem, w: NDArray, cur: MimoIterate, cur_adm: bool, gk: NDArray,
          o: LawsonOptions, admissible: MimoAdmissible | None
          ) -> tuple[NDArray, MimoIterate | None, bool]:
    """One Lawson iteration with exponent backtracking (as ``lawson_update.lawson_step``)."""
    w_try, cand = w, None
    for k in range(max(0, o.max_backtrack) + 1):
        w_try = lawson_weights(w, cur.sigma, o.exponent / 2.0**k, o.weight_floor)
        try:
            basis = _basis(prob, w_try, gk, cur.Y, o.basis_floor)
            start = evaluate_mimo(prob, basis, _project(prob, basis, cur.P))
        except (DataError, np.linalg.LinAlgError):
            continue
        cand = mimo_lm_refine(prob, start, w_try, max_iter=o.max_gn, tol=o.gn_tol,
                              accept=_bind(admissible, basis))
        if (np.isfinite(cand.hinf)
                and (cand.hinf <= (1.0 + o.monotone_tol) * cur.hinf or not cur_adm)
                and (admissible is None or admissible(cand.basis, cand.theta))):
            return w_try, cand, True
    return w_try, cand, False


def mimo_lawson_fit(prob: MimoRationalProblem, options: LawsonOptions | None = None, *,
                    admissible: MimoAdmissible | None = None) -> MimoLawsonResult:
    """Lawson's iteration around SK + LM for the MIMO RMFD (eq. (4.9), (4.10)).

    Iteration 1 (uniform weights): SK to convergence, then LM.  Later iterations: the damped
    Lawson update with ``sigma_max(E_k)``, the weighted problem warm-started at the previous
    iterate re-expressed in the new basis, accepted if the max error rises by at most
    ``monotone_tol`` (exponent halved otherwise) and the guard holds; in the first ``n_free``
    iterations a rejected finite admissible candidate within ``1 + stall_tol`` of the best is
    taken.  Stopping rules as :func:`~inferctl.identify.lawson.lawson_fit`.

    Parameters
    ----------
    prob : MimoRationalProblem
        The data.
    options : LawsonOptions, optional
        Bounds and tolerances.
    admissible : callable, optional
        ``admissible(basis, theta) -> bool`` (iteration 1 is kept regardless).

    Returns
    -------
    MimoLawsonResult

    Raises
    ------
    DataError
        If the grid gives fewer real equations than parameters.
    """
    o = LawsonOptions() if options is None else options
    N = prob.F.shape[0]
    if prob.n_par >= 2 * N * prob.R * prob.m:
        raise DataError(f"order {prob.order} needs n_par = {prob.n_par} real parameters but the "
                        f"grid gives only {2 * N * prob.R * prob.m} real equations; lower the order")
    gk = _regressor_size(prob)
    scale = float(np.max(sigma_of_data(prob))) or 1.0
    w = np.full(N, 1.0 / N)
    sk_it, cond, n_sk = mimo_sk(prob, w, max_sk=o.max_sk, sk_tol=o.sk_tol, basis_floor=o.basis_floor)
    cur = mimo_lm_refine(prob, sk_it, w, max_iter=2 * o.max_gn, tol=o.gn_tol,
                         accept=_bind(admissible, sk_it.basis))
    crit, hinf, sks = [float(np.sum(w * np.sum(np.abs(cur.E) ** 2, axis=(1, 2))))], [cur.hinf], [n_sk]
    cur_adm = admissible is None or admissible(cur.basis, cur.theta)
    best, it_best, best_adm = cur, 1, cur_adm
    converged = cur.hinf <= o.exact_tol * scale
    reason = "exact" if converged else "cap"
    best_hist = [best.hinf]
    it, n_rej = 1, 0
    while not converged and it < max(1, int(o.n_lawson)) and np.isfinite(cur.hinf):
        it += 1
        w_new, cand, ok = _step(prob, w, cur, cur_adm, gk, o, admissible)
        if not ok and cand is not None and it <= o.n_free and np.isfinite(cand.hinf) \
                and cand.hinf <= (1.0 + o.stall_tol) * best.hinf \
                and (admissible is None or admissible(cand.basis, cand.theta)):
            ok = True
        n_rej = 0 if ok else n_rej + 1
        change_w = float(np.sum(np.abs(w_new - w)))
        w = w_new
        if ok and cand is not None:
            cur, cur_adm = cand, True
        crit.append(float(np.sum(w * np.sum(np.abs(cur.E) ** 2, axis=(1, 2)))))
        hinf.append(cur.hinf)
        sks.append(0)
        if cur_adm and (cur.hinf < best.hinf or not best_adm):
            best, it_best, best_adm = cur, it, True
        best_hist.append(best.hinf)
        stop = lawson_stop(cur.hinf, ok, change_w, best_hist, n_rej, scale, o)
        if stop is not None:
            converged, reason = stop != "stalled", stop
            break
    if not np.isfinite(cur.hinf):
        reason = "diverged"
    return MimoLawsonResult(best, np.array(crit), np.array(hinf), w, float(cond), it_best, it,
                            converged, reason, sks)


def sigma_of_data(prob: MimoRationalProblem) -> NDArray[np.float64]:
    """``sigma_max(S o (W F_k))`` per grid point (the scale of the ``exact_tol`` test).

    Parameters
    ----------
    prob : MimoRationalProblem
        The problem.

    Returns
    -------
    ndarray, shape (N,)
    """
    return np.asarray(np.linalg.svd(prob.S * (prob.W @ prob.F), compute_uv=False)[:, 0],
                      dtype=np.float64)
