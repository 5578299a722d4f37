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

Algorithm (thesis Sec. 4.4 and its ref. [34]), each step bounded:

1. Sanathanan-Koerner (SK) iterations: minimize the linearized
   ``sum_k w_k ||W (F_k L_k P_k - P_k)||^2 / |d_k^{prev}|^2`` (linear least squares),
   ``d^{prev}`` the previous denominator ``L_k P_k``.
2. Levenberg-Marquardt (damped Gauss-Newton) on the true nonlinear
   ``sum_k w_k ||eps_k||^2`` (eq. (4.10)).
3. Lawson's update ``w_k <- sigma_max(eps_k) w_k / sum_k sigma_max(eps_k) w_k`` (the
   equation below (4.10)), driving the weighted 2-norm fit to the minimax (grid
   H-infinity) fit.

What Lawson guarantees: for *linear* Chebyshev problems the weighted least-squares
criterion ``sum w_k |e_k|^2`` is non-decreasing and converges to the squared minimax
error, while the maximum error is not monotone.  For the rational (nonlinear) problem no
monotonicity is guaranteed; the iterate with the smallest maximum error is returned.
"""

from __future__ import annotations

from collections.abc import Sequence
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
) -> list[NDArray]:
    """Levenberg-Marquardt on ``sum w ||eps||^2`` (true criterion), bounded by ``max_iter``."""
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
            if np.isfinite(c_new) and c_new < cost:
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


def lawson_fit(
    prob: RationalProblem,
    *,
    n_lawson: int = 50,
    max_sk: int = 20,
    max_sk_inner: int = 1,
    max_gn: int = 6,
    sk_tol: float = 1e-10,
    gn_tol: float = 1e-8,
    exact_tol: float = 1e-11,
    lawson_tol: float = 1e-6,
    exponent: float = 1.0,
    basis_floor: float = 1e-8,
    snapshots: Sequence[int] = (4, 5, 15, 50),
) -> LawsonResult:
    """Lawson iteration around SK + Levenberg-Marquardt (eq. (4.10) and the update below it).

    Parameters
    ----------
    prob : RationalProblem
        The data.
    n_lawson : int
        Maximum number of Lawson iterations (thesis: 50); ``1`` gives the plain weighted
        least-squares (H2 on the grid) fit.
    max_sk, max_sk_inner : int
        SK iterations in the first Lawson iteration and in later (warm-started) ones.
    max_gn : int
        Levenberg-Marquardt iterations per Lawson iteration.
    sk_tol, gn_tol : float
        Relative change tolerances of SK (denominator values) and LM (cost).
    lawson_tol : float
        Stop when the Lawson weights change by less than this (1-norm; weights sum to one).
    exact_tol : float
        Stop when the maximum error is below ``exact_tol`` times the maximum weighted data
        (the data are reproduced: nothing left to equalize).
    exponent : float
        Lawson exponent ``beta`` in ``w <- w sigma^beta`` (thesis: 1).
    basis_floor : float
        Relative floor on the basis weights, so that the basis stays defined where the
        Lawson weights vanish.
    snapshots : sequence of int
        Iteration counts at which weights and errors are stored (Fig. 4.15, 4.16).

    Returns
    -------
    LawsonResult
    """
    N, _ = prob.F.shape
    n = prob.n
    if prob.n_par >= 2 * N:
        raise DataError(
            f"order {n} needs n_par = {prob.n_par} real parameters but the grid of {N} "
            f"frequencies gives only 2*n_freq = {2 * N} real equations per output; "
            "lower the order or use more frequencies"
        )
    R = prob.F.shape[1]
    gk = np.sum(
        np.abs(prob.W @ (prob.F[:, :, None] * prob.L[:, None, :] - np.eye(R)[None])) ** 2,
        axis=(1, 2),
    ) / R
    w = np.full(N, 1.0 / N)
    d_prev = np.ones(N, dtype=complex)
    P_prev: NDArray | None = None
    crit, hinf, sk_counts = [], [], []
    w_snap: dict[int, NDArray] = {}
    s_snap: dict[int, NDArray] = {}
    best: tuple[float, int, OrthonormalBasis, list[NDArray], NDArray, NDArray] | None = None
    cond = np.inf
    converged = False
    it = 0
    scale = float(np.max(_sigma(np.einsum("nrs,ns->nr", prob.W, prob.F)))) or 1.0
    for it in range(1, max(1, int(n_lawson)) + 1):
        sqrt_w = np.sqrt(w)
        om = (w + basis_floor * np.max(w)) * gk / np.abs(d_prev) ** 2
        basis = arnoldi_basis(prob.points, om / np.max(om), n)
        Phi = basis.values
        n_sk = max_sk if P_prev is None else max_sk_inner
        coefs = None
        k_sk = 0
        for k_sk in range(1, n_sk + 1):  # noqa: B007
            coefs, cond = _sk_solve(prob, Phi, sqrt_w, d_prev)
            d_new = np.sum(prob.L * _values(Phi, coefs), axis=1)
            change = np.max(np.abs(d_new - d_prev)) / max(np.max(np.abs(d_new)), 1e-300)
            d_prev = d_new
            if change < sk_tol:
                break
        sk_counts.append(k_sk)
        if P_prev is not None:
            warm = _project(basis, P_prev, prob.degrees)
            if _weighted_cost(prob, Phi, w, warm) < _weighted_cost(prob, Phi, w, coefs):
                coefs = warm
        coefs = _lm_refine(prob, Phi, sqrt_w, coefs, max_iter=max_gn, tol=gn_tol)
        P = _values(Phi, coefs)
        eps, _, d = _model_error(prob, P)
        sig = _sigma(eps)
        crit.append(float(np.sum(w * sig**2)))
        hinf.append(float(np.max(sig)))
        if best is None or hinf[-1] < best[0]:
            best = (hinf[-1], it, basis, coefs, P, eps)
        P_prev, d_prev = P, d
        ws = w * sig**exponent
        tot = float(np.sum(ws))
        if not np.isfinite(tot):
            break
        if hinf[-1] <= exact_tol * scale:
            w_new = w  # exact fit: nothing left to equalize
            converged = True
        else:
            w_new = ws / tot
        if it in snapshots:
            w_snap[it] = w_new.copy()
            s_snap[it] = sig.copy()
        change_w = float(np.sum(np.abs(w_new - w)))
        w = w_new
        if converged or change_w < lawson_tol:
            converged = True
            break
    w_snap[it] = w.copy()
    s_snap[it] = sig.copy()
    assert best is not None
    _h_best, it_best, basis_b, coefs_b, P_b, eps_b = best
    return LawsonResult(
        basis=basis_b,
        theta=coefs_b,
        values=P_b,
        eps=eps_b,
        sigma=_sigma(eps_b),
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
    )
