"""Weighted rational least squares and Lawson's minimax iteration (thesis Sec. 4.4, eq. (4.10)).

The generic problem solved here: on grid points ``xi_k`` with data rows ``F_k`` (``R``
entries) and known denominator rows ``L_k`` (``R`` entries), fit real-coefficient
polynomials ``P = [P_1, ..., P_R]`` so that the model ``P(xi_k) / (L_k P(xi_k))`` matches
``F_k`` in the weighted error ``eps_k = W (F_k - P(xi_k) / (L_k P(xi_k)))``.

For the control-relevant RMFD (Sec. 4.4) ``P = [C; B; A]``, ``L_k = [0, Ne2_k V2^{-1},
De_k]`` and ``F_k = [Nz; Ny; D](xi_k)``.  For classical rational approximation of a
scalar ``f``: ``P = [p; q]``, ``L = [0, 1]``, ``F = [f; 1]``.

Normalization ("canonical" RMFD): the last polynomial (the denominator ``A``) has exact
degree ``n`` and its coefficient on the highest orthonormal basis polynomial is fixed to
one, which is the same as fixing its leading monomial coefficient (``A`` monic up to a known
constant).  The number of free real parameters is ``n_par = sum_r (deg_r + 1) - 1``.

Algorithm (thesis Sec. 4.4 and its ref. [34]), each step bounded (details and equations
in :func:`lawson_fit` and :func:`minimax_polish`):

1. Sanathanan-Koerner (SK) iterations on the linearized problem (first Lawson iteration).
2. Levenberg-Marquardt on the true nonlinear ``sum_k w_k ||eps_k||^2`` (eq. (4.10)),
   warm-started at the previous iterate, steps accepted only when the cost decreases.
3. Lawson's update ``w_k <- w_k sigma_k^beta / sum`` (the equation below (4.10)), damped by
   halving ``beta`` when the max error would rise, with a relative floor on the weights.
4. A trust-region LP (Madsen, 1975) on ``max_k sigma_k`` from the best Lawson iterate.

What is guaranteed: LM never raises the weighted cost of its start; after the first
``n_free`` iterations an accepted Lawson iterate raises the max error by at most
``monotone_tol``; polish steps strictly lower it; an ``admissible`` guard (stability under
the experimental controller) is kept by every accepted LM, Lawson and polish step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from inferctl.errors import DataError
from inferctl.identify.basis import OrthonormalBasis, arnoldi_basis


@dataclass(frozen=True, eq=False)
class RationalProblem:
    """Data of the weighted rational fit ``F ~ P / (L P)`` on a grid.

    Attributes
    ----------
    points : ndarray, shape (N,)
        Grid points ``xi_k``.
    F : ndarray, shape (N, R)
        Data rows.
    L : ndarray, shape (N, R)
        Denominator rows: model denominator ``d_k = L_k P(xi_k)``.
    W : ndarray, shape (R, R) or (N, R, R)
        Error weight, constant or per frequency (complex allowed); stored as (N, R, R).
    degrees : tuple of int
        Degree of each polynomial; the last one is the normalized denominator and must
        have the largest degree.
    """

    points: NDArray[np.complex128]
    F: NDArray[np.complex128]
    L: NDArray[np.complex128]
    W: NDArray[np.complex128]
    degrees: tuple[int, ...]

    def __post_init__(self) -> None:
        n, r = np.shape(self.F)
        W = np.asarray(self.W)
        if W.shape == (r, r):
            W = np.broadcast_to(W, (n, r, r))
        if W.shape != (n, r, r):
            raise DataError(f"W must have shape ({r}, {r}) or ({n}, {r}, {r}), got {W.shape}")
        object.__setattr__(self, "W", np.ascontiguousarray(W))

    @property
    def n(self) -> int:
        """Denominator degree (the order)."""
        return int(self.degrees[-1])

    @property
    def n_par(self) -> int:
        """Number of free real parameters ``sum (deg_r + 1) - 1``."""
        return int(sum(d + 1 for d in self.degrees) - 1)


@dataclass(frozen=True, eq=False)
class LawsonResult:
    """Outcome of :func:`lawson_fit` (best iterate and the iteration history)."""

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
    sk_iterations: list[int] = field(default_factory=list)
    hinf_polish: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))


def _column_block(Phi: NDArray, G: NDArray, degrees: Sequence[int]) -> NDArray:
    """Columns ``G[:, :, r] phi_j`` for every row ``r`` and ``j <= deg_r``: (N, R, n_coef)."""
    return np.concatenate(
        [G[:, :, r, None] * Phi[:, None, : d + 1] for r, d in enumerate(degrees)], axis=2
    )


def _split(theta: NDArray, degrees: Sequence[int]) -> list[NDArray]:
    out, i = [], 0
    for d in degrees:
        out.append(theta[i : i + d + 1])
        i += d + 1
    return out


def _values(Phi: NDArray, coefs: list[NDArray]) -> NDArray:
    return np.stack([Phi[:, : c.size] @ c for c in coefs], axis=1)


def _real_stack(M: NDArray) -> NDArray:
    return np.concatenate([M.real, M.imag], axis=0)


def _model_error(prob: RationalProblem, P: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    d = np.sum(prob.L * P, axis=1)
    mod = P / d[:, None]
    eps = np.einsum("nrs,ns->nr", prob.W, prob.F - mod)
    return eps, mod, d


def _sigma(eps: NDArray) -> NDArray:
    return np.sqrt(np.sum(np.abs(eps) ** 2, axis=1))


def _cholqr(A: NDArray) -> tuple[NDArray, NDArray]:
    """Thin QR by (shifted) Cholesky-QR, repeated until orthogonal (CholQR2/3).

    Only matrix products and small factorizations: tall-skinny LAPACK QR/SVD is very slow
    under multithreaded OpenBLAS on small machines, matrix products are not.  Shifted
    CholQR3 (Fukaya et al., 2020) is as accurate as Householder QR for condition numbers up
    to about ``1/eps``.
    """
    m, p = A.shape
    Q = A
    R = np.eye(p)
    n_pass = 2
    k = 0
    while k < n_pass:
        G = Q.T @ Q
        try:
            Lc = np.linalg.cholesky(G)
        except np.linalg.LinAlgError:
            if k >= 3:
                raise
            shift = 11.0 * (m * p + p * (p + 1)) * np.finfo(float).eps * np.trace(G)
            Lc = np.linalg.cholesky(G + shift * np.eye(p))
            n_pass = 3 + k
        Q = Q @ np.linalg.inv(Lc.T)
        R = Lc.T @ R
        k += 1
    return Q, R


def _scaled_lstsq(A: NDArray, b: NDArray) -> tuple[NDArray, float]:
    """Least squares with column scaling via CholQR; returns the solution and cond(A scaled)."""
    cn = np.linalg.norm(A, axis=0)
    cn[cn == 0] = 1.0
    try:
        Q, R = _cholqr(A / cn)
        x = np.linalg.solve(R, Q.T @ b)
        sv = np.linalg.svd(R, compute_uv=False)
    except np.linalg.LinAlgError:  # rank deficient beyond repair: minimum-norm solution
        x, *_, sv = np.linalg.lstsq(A / cn, b, rcond=None)
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    return x / cn, cond


def _sk_solve(
    prob: RationalProblem, Phi: NDArray, sqrt_w: NDArray, d_prev: NDArray
) -> tuple[list[NDArray], float]:
    """One SK step: the linearized weighted problem, monic normalization. Returns coefs, cond."""
    R = prob.F.shape[1]
    s = sqrt_w / np.abs(d_prev)
    G = s[:, None, None] * (
        prob.W @ (prob.F[:, :, None] * prob.L[:, None, :] - np.eye(R)[None])
    )
    cols = _column_block(Phi, G, prob.degrees)
    N = cols.shape[0]
    M = _real_stack(cols.reshape(N * R, -1))
    rhs = -M[:, -1]
    x, cond = _scaled_lstsq(M[:, :-1], rhs)
    return _split(np.append(x, 1.0), prob.degrees), cond


def _lm_refine(
    prob: RationalProblem,
    Phi: NDArray,
    sqrt_w: NDArray,
    coefs: list[NDArray],
    *,
    max_iter: int,
    tol: float,
    accept: Callable[[list[NDArray]], bool] | None = None,
) -> list[NDArray]:
    """Levenberg-Marquardt on ``sum w ||eps||^2`` (true criterion), bounded by ``max_iter``.

    A trial step is taken only if it lowers the cost and, when ``accept`` is given and the
    start passes it, the new coefficients pass it too (stays in the admissible set).
    """
    R = prob.F.shape[1]
    theta = np.concatenate(coefs)[:-1]
    eye = np.eye(R)[None]

    def resid(th: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        cf = _split(np.append(th, 1.0), prob.degrees)
        P = _values(Phi, cf)
        eps, mod, d = _model_error(prob, P)
        r = _real_stack((sqrt_w[:, None] * eps).reshape(-1))
        return r, mod, d, P

    r, mod, d, _ = resid(theta)
    cost = float(r @ r)
    lam = 1e-6
    if accept is not None and not accept(coefs):
        accept = None
    for _ in range(max_iter):
        G = -(sqrt_w / d)[:, None, None] * (prob.W @ (eye - mod[:, :, None] * prob.L[:, None, :]))
        J = _real_stack(_column_block(Phi, G, prob.degrees).reshape(r.size // 2, -1))[:, :-1]
        cn = np.linalg.norm(J, axis=0)
        cn[cn == 0] = 1.0
        # One factorization per LM iteration: J/cn = Q R, R = U S V^T; damped steps
        # delta(lam) = -V S/(S^2 + lam) U^T Q^T r cost only a residual evaluation each.
        try:
            Q, Rf = _cholqr(J / cn)
            U, S, Vt = np.linalg.svd(Rf)
        except np.linalg.LinAlgError:
            break
        g = U.T @ (Q.T @ r)
        improved = False
        rel = 0.0
        for _try in range(8):
            step = -(Vt.T @ (S / (S**2 + lam * S[0] ** 2) * g)) / cn
            th_new = theta + step
            r_new, mod_new, d_new, _ = resid(th_new)
            c_new = float(r_new @ r_new)
            if np.isfinite(c_new) and c_new < cost and (
                accept is None or accept(_split(np.append(th_new, 1.0), prob.degrees))
            ):
                improved = True
                rel = (cost - c_new) / max(cost, 1e-300)
                theta, r, mod, d, cost = th_new, r_new, mod_new, d_new, c_new
                lam = max(lam / 5.0, 1e-16)
                break
            lam *= 10.0
        if not improved or rel < tol:
            break
    return _split(np.append(theta, 1.0), prob.degrees)


def _project(basis: OrthonormalBasis, P: NDArray, degrees: Sequence[int]) -> list[NDArray]:
    """Coefficients of polynomial values ``P`` (N, R) in ``basis``, rescaled to the normalization."""
    Phi, om = basis.values, basis.weights
    c = np.real(Phi.conj().T @ (om[:, None] * P))  # (n+1, R)
    coefs = [c[: d + 1, r] for r, d in enumerate(degrees)]
    lead = coefs[-1][-1]
    if lead == 0:
        lead = 1.0
    return [cf / lead for cf in coefs]


def _weighted_cost(prob: RationalProblem, Phi: NDArray, w: NDArray, coefs: list[NDArray]) -> float:
    eps, _, _ = _model_error(prob, _values(Phi, coefs))
    c = float(np.sum(w * _sigma(eps) ** 2))
    return c if np.isfinite(c) else np.inf


def local_maxima(sigma: NDArray) -> NDArray[np.intp]:
    """Return the indices of the local maxima of a sequence (end points included)."""
    s = np.asarray(sigma, dtype=float)
    if s.size < 2:
        return np.arange(s.size)
    left = np.concatenate([[True], s[1:] >= s[:-1]])
    right = np.concatenate([s[:-1] > s[1:], [True]])
    return np.flatnonzero(left & right)


def _weighted_basis(
    prob: RationalProblem, w: NDArray, gk: NDArray, d_ref: NDArray, basis_floor: float
) -> OrthonormalBasis:
    """Basis orthonormal for ``(w + floor) g / |d_ref|^2``: near-orthogonal SK/LM columns."""
    om = (w + basis_floor * np.max(w)) * gk / np.abs(d_ref) ** 2
    return arnoldi_basis(prob.points, om / np.max(om), prob.n)


def _bind(
    admissible: Callable[[OrthonormalBasis, list[NDArray]], bool] | None, basis: OrthonormalBasis
) -> Callable[[list[NDArray]], bool] | None:
    if admissible is None:
        return None
    return lambda coefs: admissible(basis, coefs)


@dataclass(frozen=True, eq=False)
class _Iterate:
    basis: OrthonormalBasis
    coefs: list[NDArray]
    P: NDArray
    eps: NDArray
    d: NDArray
    sigma: NDArray
    hinf: float


def _iterate(prob: RationalProblem, basis: OrthonormalBasis, coefs: list[NDArray]) -> _Iterate:
    P = _values(basis.values, coefs)
    eps, _, d = _model_error(prob, P)
    sig = _sigma(eps)
    h = float(np.max(sig))
    return _Iterate(basis, coefs, P, eps, d, sig, h if np.isfinite(h) else np.inf)


def lawson_fit(
    prob: RationalProblem,
    *,
    n_lawson: int = 50,
    max_sk: int = 20,
    max_sk_inner: int = 0,
    max_gn: int = 20,
    sk_tol: float = 1e-10,
    gn_tol: float = 1e-9,
    exact_tol: float = 1e-11,
    lawson_tol: float = 1e-6,
    exponent: float = 1.0,
    max_backtrack: int = 3,
    monotone_tol: float = 1e-3,
    stall_tol: float = 0.02,
    max_rejected: int = 3,
    n_free: int = 10,
    basis_floor: float = 1e-8,
    weight_floor: float = 1e-3,
    max_polish: int = 0,
    admissible: Callable[[OrthonormalBasis, list[NDArray]], bool] | None = None,
    snapshots: Sequence[int] = (4, 5, 15, 50),
) -> LawsonResult:
    r"""Lawson iteration around SK + Levenberg-Marquardt (eq. (4.10) and the update below it).

    Notation: ``theta`` the free real parameters, ``eps_k(theta)`` the weighted error at grid
    point ``k``, ``sigma_k = ||eps_k||_2`` (``sigma_max`` of the error column, eq. (4.9)),
    ``w_k >= 0`` with ``sum_k w_k = 1`` the Lawson weights.

    **Weighted least-squares step** (eq. (4.10)) with weights ``w``::

        theta(w) = argmin_theta  J_w(theta),   J_w(theta) = sum_k w_k sigma_k(theta)^2.

    * Iteration 1 (``w_k = 1/N``): Sanathanan-Koerner (Sanathanan & Koerner, 1963),
      ``min sum_k w_k ||W (F_k L_k P_k - P_k)||^2 / |d_k^{prev}|^2`` (linear), repeated up
      to ``max_sk`` times or until the denominator values ``d = L P`` stop changing; then
    * Levenberg-Marquardt (Levenberg 1944, Marquardt 1963; Nocedal & Wright, Ch. 10) on the
      *true* nonlinear ``J_w``: steps ``delta = -(J^T J + lam s_1^2 I)^{-1} J^T r`` in
      column-scaled coordinates, accepted only if ``J_w`` decreases (otherwise ``lam`` is
      raised tenfold), until the relative decrease is below ``gn_tol`` or ``max_gn`` steps.
    * Later iterations start LM at the previous accepted iterate (warm start, the same
      polynomials re-expressed in the new basis), so ``J_w(theta(w)) <= J_w(theta_prev)``
      holds by construction.  ``max_sk_inner > 0`` additionally tries that many SK steps
      from ``d^{prev}`` and keeps whichever LM result has the smaller ``J_w``.

    **Damped Lawson update** (Lawson 1961; the update under eq. (4.10); the exponent variant
    of Rice & Usow, 1968)::

        w_k^+ = w_k sigma_k^beta / sum_j w_j sigma_j^beta,     beta = exponent / 2^m,

    where ``m = 0, 1, ..., max_backtrack`` is the smallest backtracking count for which the
    new weighted least-squares iterate satisfies

        max_k sigma_k(theta(w^+)) <= (1 + monotone_tol) max_k sigma_k(theta_prev)

    and (if given) ``admissible(basis, coefs)`` holds (e.g. the model is stabilized by the
    experimental controller: a guard against denominators with zeros near or outside the
    unit circle that the grid does not see).  As ``beta -> 0`` the weights, and with them
    the LS solution, move continuously, so small exponents trade speed for a (nearly)
    monotone max error.  If no exponent passes, the smallest-exponent step is still taken
    when it is finite and admissible (Lawson's weights must move to approach the minimax
    solution), otherwise the iteration stops.  The basis of every step is orthonormal for
    the weights ``(w_k + floor) g_k / |d_k|^2`` (``g_k`` the size of the linearized
    regressor at ``k``), which keeps the LM/SK matrices near orthogonal.

    What is guaranteed: for linear Chebyshev problems Lawson's ``J_w`` increases to the
    squared minimax error (Cline, 1972) and the weights concentrate on the extremal points;
    for the rational problem only the per-step decrease of ``J_w`` (LM acceptance) and the
    bounded increase of the max error between accepted iterates (backtracking) hold.  The
    iterate with the smallest max error is returned.

    Parameters
    ----------
    prob : RationalProblem
        The data.
    n_lawson : int
        Maximum number of Lawson iterations (thesis: 50); ``1`` gives the plain weighted
        least-squares (H2 on the grid) fit.
    max_sk, max_sk_inner : int
        SK iterations in the first Lawson iteration, and extra SK candidates in later
        (warm-started) ones (0: warm start only).
    max_gn : int
        Levenberg-Marquardt iterations per Lawson iteration (the first one gets twice).
    sk_tol, gn_tol : float
        Relative change tolerances of SK (denominator values) and LM (cost).
    exact_tol : float
        Stop when the maximum error is below ``exact_tol`` times the maximum weighted data
        (the data are reproduced: nothing left to equalize).
    lawson_tol : float
        Stop when the Lawson weights change by less than this (1-norm; weights sum to one).
    exponent : float
        Lawson exponent ``beta`` in ``w <- w sigma^beta`` (thesis: 1).
    max_backtrack : int
        Halvings of the exponent tried when a Lawson step raises the max error.
    monotone_tol : float
        Relative increase of the max error still accepted without backtracking.
    basis_floor : float
        Relative floor on the basis weights, so that the basis stays defined where the
        Lawson weights vanish.
    admissible : callable, optional
        ``admissible(basis, coefs) -> bool``; iterates for which it is false are rejected
        (iteration 1 is kept regardless, flagged by the caller's own check).
    weight_floor : float
        Relative floor ``w_k >= weight_floor max_j w_j`` on the Lawson weights.  Without it
        the weights of non-extremal points decay geometrically, the least-squares problem
        becomes underdetermined once fewer than ``n_par / (2 R)`` points carry weight, and
        LM drifts in its null space (measured on the twin data: max error 0.18 -> 0.7 within
        two iterations).  The floor biases the Lawson fixed point slightly away from the
        minimax solution; the polish removes that bias.
    max_polish : int
        Iterations of :func:`minimax_polish` started from the best Lawson iterate (0: none).
    snapshots : sequence of int
        Iteration counts at which weights and errors are stored (Fig. 4.15, 4.16).

    Returns
    -------
    LawsonResult
        ``hinf_polish`` holds the max error per polish iteration (non-increasing).
    """
    N, R = prob.F.shape
    n = prob.n
    if prob.n_par >= 2 * N:
        raise DataError(
            f"order {n} needs n_par = {prob.n_par} real parameters but the grid of {N} "
            f"frequencies gives only 2*n_freq = {2 * N} real equations per output; "
            "lower the order or use more frequencies"
        )
    gk = np.sum(
        np.abs(prob.W @ (prob.F[:, :, None] * prob.L[:, None, :] - np.eye(R)[None])) ** 2,
        axis=(1, 2),
    ) / R
    scale = float(np.max(_sigma(np.einsum("nrs,ns->nr", prob.W, prob.F)))) or 1.0

    # --- iteration 1: SK to convergence, then LM on the true criterion (uniform weights)
    w = np.full(N, 1.0 / N)
    sqrt_w = np.sqrt(w)
    d_prev = np.ones(N, dtype=complex)
    basis = _weighted_basis(prob, w, gk, d_prev, basis_floor)
    coefs: list[NDArray] = []
    cond = np.inf
    k_sk = 0
    for k_sk in range(1, max(1, max_sk) + 1):  # noqa: B007
        basis = _weighted_basis(prob, w, gk, d_prev, basis_floor)
        coefs, cond = _sk_solve(prob, basis.values, sqrt_w, d_prev)
        d_new = np.sum(prob.L * _values(basis.values, coefs), axis=1)
        change = np.max(np.abs(d_new - d_prev)) / max(np.max(np.abs(d_new)), 1e-300)
        d_prev = d_new
        if not np.all(np.isfinite(d_new)) or change < sk_tol:
            break
    coefs = _lm_refine(prob, basis.values, sqrt_w, coefs, max_iter=2 * max_gn, tol=gn_tol,
                       accept=_bind(admissible, basis))
    cur = _iterate(prob, basis, coefs)
    sk_counts = [k_sk]
    crit = [float(np.sum(w * cur.sigma**2))]
    hinf = [cur.hinf]
    cur_adm = admissible is None or admissible(cur.basis, cur.coefs)
    best, it_best, best_adm = cur, 1, cur_adm
    w_snap: dict[int, NDArray] = {}
    s_snap: dict[int, NDArray] = {}
    converged = cur.hinf <= exact_tol * scale
    it = 1
    n_rejected = 0

    def next_weights(w0: NDArray, sig: NDArray, beta: float) -> NDArray:
        ws = w0 * (sig / np.max(sig)) ** beta
        ws = np.maximum(ws, weight_floor * np.max(ws))
        return ws / np.sum(ws)

    def snap(k: int) -> None:
        if k in snapshots:
            w_snap[k] = next_weights(w, cur.sigma, exponent)
            s_snap[k] = cur.sigma.copy()

    snap(1)
    n_max = max(1, int(n_lawson))
    while not converged and it < n_max and np.isfinite(cur.hinf):
        it += 1
        w_try = w
        ok = False
        n_sk_used = 0
        cand = None
        for m in range(max(0, max_backtrack) + 1):
            w_try = next_weights(w, cur.sigma, exponent / 2.0**m)
            sqrt_t = np.sqrt(w_try)
            try:
                b_t = _weighted_basis(prob, w_try, gk, cur.d, basis_floor)
            except DataError:
                continue
            c_t = _lm_refine(prob, b_t.values, sqrt_t, _project(b_t, cur.P, prob.degrees),
                             max_iter=max_gn, tol=gn_tol, accept=_bind(admissible, b_t))
            c_best, j_best = c_t, _weighted_cost(prob, b_t.values, w_try, c_t)
            d_sk = cur.d
            c_sk = c_t
            for _ in range(max(0, max_sk_inner)):
                c_sk, cond = _sk_solve(prob, b_t.values, sqrt_t, d_sk)
                d_sk = np.sum(prob.L * _values(b_t.values, c_sk), axis=1)
                n_sk_used += 1
            if max_sk_inner > 0:
                c_sk = _lm_refine(prob, b_t.values, sqrt_t, c_sk, max_iter=max_gn, tol=gn_tol,
                                  accept=_bind(admissible, b_t))
                j_sk = _weighted_cost(prob, b_t.values, w_try, c_sk)
                if j_sk < j_best:
                    c_best, j_best = c_sk, j_sk
            cand = _iterate(prob, b_t, c_best)
            if (
                np.isfinite(cand.hinf)
                and (cand.hinf <= (1.0 + monotone_tol) * cur.hinf or not cur_adm)
                and (admissible is None or admissible(b_t, c_best))
            ):
                ok = True
                break
        sk_counts.append(n_sk_used)
        if (not ok and it <= n_free and cand is not None and np.isfinite(cand.hinf)
                and cand.hinf <= (1.0 + stall_tol) * best.hinf
                and (admissible is None or admissible(cand.basis, cand.coefs))):
            ok = True  # smallest-exponent step with a bounded rise: Lawson must move on
        n_rejected = 0 if ok else n_rejected + 1
        change_w = float(np.sum(np.abs(w_try - w)))
        w = w_try  # the weights move (smallest exponent if rejected) ...
        if ok and cand is not None:  # ... the iterate only if it passed the test
            cur, cur_adm = cand, True
        crit.append(float(np.sum(w * cur.sigma**2)))
        hinf.append(cur.hinf)
        if cur_adm and (cur.hinf < best.hinf or not best_adm):
            best, it_best, best_adm = cur, it, True
        snap(it)
        if cur.hinf <= exact_tol * scale or (ok and change_w < lawson_tol):
            converged = True
        elif n_rejected >= max_rejected:
            break  # stalled: no exponent lowers the max error; the polish takes over
    w_end = next_weights(w, cur.sigma, exponent) if cur.hinf > 0 else w.copy()
    for k in [*(k for k in snapshots if k > it), it]:  # stopped early: the state stays
        w_snap[k] = w_end.copy()
        s_snap[k] = cur.sigma.copy()
    polish = np.zeros(0)
    if max_polish > 0 and best.hinf > exact_tol * scale and np.isfinite(best.hinf):
        c_pol, polish = minimax_polish(prob, best.basis, best.coefs, max_iter=max_polish,
                                       admissible=admissible)
        best = _iterate(prob, best.basis, c_pol)
    return LawsonResult(
        basis=best.basis,
        theta=best.coefs,
        values=best.P,
        eps=best.eps,
        sigma=best.sigma,
        criterion=np.array(crit),
        hinf=np.array(hinf),
        weights_snapshots=w_snap,
        sigma_snapshots=s_snap,
        final_weights=w,
        condition_number=float(cond),
        best_iteration=it_best,
        n_iter=it,
        converged=converged,
        sk_iterations=sk_counts,
        hinf_polish=polish,
    )


def _jacobian(prob: RationalProblem, Phi: NDArray, coefs: list[NDArray]) -> tuple[NDArray, NDArray]:
    """Errors ``eps`` (N, R) and their Jacobian (N, R, n_par) w.r.t. the free coefficients."""
    R = prob.F.shape[1]
    P = _values(Phi, coefs)
    eps, mod, d = _model_error(prob, P)
    G = -(1.0 / d)[:, None, None] * (prob.W @ (np.eye(R)[None] - mod[:, :, None] * prob.L[:, None, :]))
    return eps, _column_block(Phi, G, prob.degrees)[:, :, :-1]


def minimax_polish(
    prob: RationalProblem,
    basis: OrthonormalBasis,
    coefs: list[NDArray],
    *,
    max_iter: int = 40,
    tol: float = 1e-6,
    admissible: Callable[[OrthonormalBasis, list[NDArray]], bool] | None = None,
) -> tuple[list[NDArray], NDArray[np.float64]]:
    r"""Trust-region sequential linear programming on the max error (Madsen, 1975).

    Solves ``min_theta F(theta)``, ``F = max_k sigma_k(theta)`` (the grid H-infinity
    criterion, eq. (4.9)) from a Lawson start by the LP subproblem

        min_{delta, t} t   s.t.   sigma_k + g_k^T delta <= t  (all k),   |delta_i| <= Delta,

    with ``g_k = Re(eps_k^H d eps_k / d theta) / sigma_k`` and ``delta`` in column-scaled
    coordinates.  A step is accepted only if ``F`` decreases (ratio of actual to predicted
    decrease ``rho > 0.01``) and, if given, ``admissible`` holds; ``Delta`` grows (x2) for
    ``rho > 0.75`` and shrinks (/4) for ``rho < 0.25`` or a rejected step (Madsen; Hald &
    Madsen, 1981).  ``F`` is therefore strictly decreasing over the accepted iterates, and
    the limit points are stationary for the minimax problem (``0`` in the convex hull of the
    active ``g_k``), which is what Lawson approaches only slowly when few points are active.

    Returns the coefficients and ``F`` after each iteration (accepted or not).
    """
    from scipy.optimize import linprog  # local: only this phase needs scipy

    Phi = basis.values
    theta = np.concatenate(coefs)[:-1]

    def unpack(th: NDArray) -> list[NDArray]:
        return _split(np.append(th, 1.0), prob.degrees)

    eps, J = _jacobian(prob, Phi, unpack(theta))
    sig = _sigma(eps)
    F = float(np.max(sig))
    hist = []
    delta_tr = 0.1
    N, p = sig.size, theta.size
    for _ in range(max(0, int(max_iter))):
        cn = np.sqrt(np.sum(np.abs(J) ** 2, axis=(0, 1)))
        cn[cn == 0] = 1.0
        g = np.real(np.einsum("nr,nrp->np", eps.conj(), J)) / np.maximum(sig, 1e-300)[:, None] / cn
        A_ub = np.hstack([g, -np.ones((N, 1))])
        b_ub = -sig
        bounds = [(-delta_tr, delta_tr)] * p + [(None, None)]
        c = np.zeros(p + 1)
        c[-1] = 1.0
        lp = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
        if lp.status != 0:
            break
        step = lp.x[:p] / cn
        pred = F - float(lp.x[-1])
        if pred <= tol * F:
            hist.append(F)
            break
        th_new = theta + step
        eps_new, J_new = _jacobian(prob, Phi, unpack(th_new))
        sig_new = _sigma(eps_new)
        F_new = float(np.max(sig_new))
        rho = (F - F_new) / pred if np.isfinite(F_new) else -np.inf
        if rho > 0.01 and (admissible is None or admissible(basis, unpack(th_new))):
            theta, eps, J, sig, F = th_new, eps_new, J_new, sig_new, F_new
            if rho > 0.75:
                delta_tr = min(2.0 * delta_tr, 10.0)
            elif rho < 0.25:
                delta_tr /= 4.0
        else:
            delta_tr /= 4.0
        hist.append(F)
        if delta_tr < 1e-8:
            break
    return unpack(theta), np.array(hist)
