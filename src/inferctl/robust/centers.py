"""Optimal D-scaling by the method of centers (generalized-eigenvalue form), vectorized.

The D-scaled upper bound of ``mu`` is a generalized eigenvalue problem (Doyle 1982; Fan, Tits &
Doyle 1991; Boyd & El Ghaoui 1993)::

    mu_ub(M)^2 = min t   s.t.   M^H X_L M <= t X_R,   X = D^H D > 0 commuting with Delta.

For skewed ``mu`` (thesis Def. 7.1, eq. (7.5)) only the free (performance) columns carry ``t``::

    mu_s_ub(M)^2 = min t   s.t.   M^H X_L M <= diag(t X_R,free, X_R,fixed).

Both are quasi-convex in ``X``.  The method of centers (Boyd & El Ghaoui 1993) solves them: at a
level ``t_k`` above the optimum, Newton's method (damped, so it stays feasible; the log-det
barrier is self-concordant) finds the analytic center ``X_k`` of the feasible set; the smallest
``t`` feasible at ``X_k`` (a generalized eigenvalue, or a Schur complement of the fixed columns
for skewed ``mu``) is an upper bound attained by ``D_k``; the next level is
``t_{k+1} = t(X_k) + theta (t_k - t(X_k))``.  Every frequency is one problem; all frequencies are
advanced together in one batch (numpy), converged ones are frozen.  Derivation: docs/robust.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from inferctl.robust.blocks import BlockStructure
from inferctl.robust.scalings import ScalingBasis

__all__ = ["CentersOptions", "CentersResult", "level_of", "solve_centers"]

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]


@dataclass(frozen=True)
class CentersOptions:
    """Options of the method of centers.

    Attributes
    ----------
    rtol : float
        Stop when ``t_k - t(X_k) <= rtol * t(X_k)`` (the level gap, relative).
    max_outer : int
        Bound on level updates.
    max_newton : int
        Bound on Newton steps per level.
    theta : float
        Level update ``t_{k+1} = t(X_k) + theta (t_k - t(X_k))``, in ``(0, 1)``.
    weight : float
        Weight of the level constraint's barrier relative to the positivity barriers (a larger
        weight pushes the center away from the level constraint: faster decrease).
    newton_tol : float
        Newton decrement at which a center counts as found (an approximate center only slows
        the level decrease; every returned level is attained by its scalings).
    kappa : float
        Box ``X <= kappa`` on the scalings (relative to the normalized one) that keeps the
        feasible set bounded, so the analytic center exists.
    """

    rtol: float = 1e-6
    max_outer: int = 400
    max_newton: int = 40
    theta: float = 0.2
    weight: float = 30.0
    kappa: float = 1e8
    newton_tol: float = 0.1


@dataclass(frozen=True)
class CentersResult:
    """Result of :func:`solve_centers` (per frequency).

    Attributes
    ----------
    t : ndarray, shape (n_freq,)
        Level ``t(X)`` attained by the returned scalings (``inf`` if none is feasible).
    p : ndarray, shape (n_freq, q)
        Scaling parameters (``X = sum p_i E_i``).
    outer : ndarray of int, shape (n_freq,)
        Level updates used.
    converged : ndarray of bool, shape (n_freq,)
        Gap below ``rtol`` within the bounds.
    """

    t: Array
    p: Array
    outer: NDArray[np.intp]
    converged: NDArray[np.bool_]


def _isqrt_h(X: CArray) -> tuple[CArray, Array]:
    """``X^{-1/2}`` of Hermitian matrices and their smallest eigenvalues (nan-safe)."""
    lam, V = np.linalg.eigh(X)
    ok = lam > 0
    lp = np.where(ok, lam, 1.0)
    Xi = (V * (1.0 / np.sqrt(lp))[..., None, :]) @ np.conj(np.swapaxes(V, -1, -2))
    return Xi, lam[..., 0]


def _split(structure: BlockStructure) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    free = structure.indices(False)
    fixed = structure.indices(True)
    pc = structure.col_index(free) if free else np.zeros(0, np.intp)
    fc = structure.col_index(fixed) if fixed else np.zeros(0, np.intp)
    return pc, fc


def level_of(M: CArray, p: Array, structure: BlockStructure, basis: ScalingBasis) -> Array:
    """Smallest level ``t`` feasible at the scalings ``p`` (``inf`` where none is).

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    p : ndarray, shape (n_freq, q)
        Scaling parameters.
    structure : BlockStructure
        Structure (fixed blocks make it the skewed problem).
    basis : ScalingBasis
        Its basis.

    Returns
    -------
    ndarray, shape (n_freq,)
    """
    XL = np.einsum("fi,iab->fab", p, basis.E_L)
    XR = np.einsum("fi,iab->fab", p, basis.E_R)
    C = np.conj(np.swapaxes(M, 1, 2)) @ XL @ M
    pc, fc = _split(structure)
    if fc.size == 0:
        Ri, _ = _isqrt_h(XR)
        return np.asarray(np.linalg.eigvalsh(Ri @ C @ Ri)[:, -1])
    Bf = XR[:, fc][:, :, fc] - C[:, fc][:, :, fc]
    lamB, VB = np.linalg.eigh(Bf)
    ok = lamB[:, 0] > 1e-14 * np.maximum(1.0, np.abs(lamB[:, -1]))
    lb = np.where(ok[:, None], lamB, 1.0)
    Binv = (VB * (1.0 / lb)[:, None, :]) @ np.conj(np.swapaxes(VB, 1, 2))
    Cpf = C[:, pc][:, :, fc]
    Sch = C[:, pc][:, :, pc] + Cpf @ Binv @ np.conj(np.swapaxes(Cpf, 1, 2))
    Ri, _ = _isqrt_h(XR[:, pc][:, :, pc])
    t = np.linalg.eigvalsh(Ri @ Sch @ Ri)[:, -1]
    return np.asarray(np.where(ok, np.maximum(t, 0.0), np.inf))


def _chol_inv(X: CArray) -> tuple[CArray, NDArray[np.bool_]]:
    """``L^{-1}`` with ``X = L L^H`` per matrix; ``ok`` False where ``X`` is not positive definite."""
    try:
        L = np.linalg.cholesky(X)
        ok = np.ones(X.shape[0], dtype=bool)
    except np.linalg.LinAlgError:
        lam = np.linalg.eigvalsh(X)[:, 0]
        ok = np.asarray(lam > 0)
        L = np.asarray(np.linalg.cholesky(np.where(ok[:, None, None], X, np.eye(X.shape[-1]))),
                       dtype=complex)
    n = X.shape[-1]
    Li = np.linalg.solve(L, np.broadcast_to(np.eye(n, dtype=complex), L.shape))
    return np.asarray(Li, dtype=complex), ok


def _matrices(G: CArray, p: Array, t: Array, basis: ScalingBasis, kap: Array
              ) -> tuple[CArray, CArray, CArray, CArray]:
    """Level constraint pieces ``F1_i``, ``F1 = sum p_i F1_i``, ``X`` and ``kappa I - X``."""
    c = np.where(basis.fixed_param[None, :], 1.0, t[:, None])  # (f, q)
    F1i = c[:, :, None, None] * basis.E_R[None] - G  # (f, q, n, n)
    F1 = np.einsum("fi,fiab->fab", p, F1i)
    Xp = np.einsum("fi,iab->fab", p, basis.E_par)
    S = Xp.shape[-1]
    return F1i, F1, Xp, kap[:, None, None] * np.eye(S) - Xp


def _diagonal(basis: ScalingBasis) -> bool:
    """Return True when every block is full: ``X = diag(p)``, separable positivity barriers."""
    return bool(basis.E_par.shape[0] == basis.E_par.shape[1])


def _phi(G: CArray, p: Array, t: Array, basis: ScalingBasis, opt: CentersOptions, kap: Array
         ) -> tuple[Array, NDArray[np.bool_]]:
    """Barrier value ``-w log det F1 - log det X - log det(kappa - X)`` and feasibility."""
    c = np.where(basis.fixed_param[None, :], 1.0, t[:, None])
    F1 = np.einsum("fi,iab->fab", p * c, basis.E_R) - np.einsum("fi,fiab->fab", p, G)
    lam1 = np.linalg.eigvalsh(F1)
    if _diagonal(basis):
        lam2, lam3 = p, kap[:, None] - p
    else:
        Xp = np.einsum("fi,iab->fab", p, basis.E_par)
        lam2 = np.linalg.eigvalsh(Xp)
        lam3 = np.linalg.eigvalsh(kap[:, None, None] * np.eye(Xp.shape[-1]) - Xp)
    ok = (lam1[:, 0] > 0) & np.all(lam2 > 0, axis=1) & np.all(lam3 > 0, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        val = -(opt.weight * np.sum(np.log(np.where(lam1 > 0, lam1, 1.0)), axis=1)
                + np.sum(np.log(np.where(lam2 > 0, lam2, 1.0)), axis=1)
                + np.sum(np.log(np.where(lam3 > 0, lam3, 1.0)), axis=1))
    return np.where(ok, val, np.inf), ok


def _barrier_derivatives(G: CArray, p: Array, t: Array, basis: ScalingBasis, opt: CentersOptions,
                         kap: Array) -> tuple[Array, Array]:
    """Gradient and Hessian (free parameters) of the weighted log-det barrier.

    With ``F = L L^H`` and ``A_i = L^{-1} F_i L^{-H}``: ``d(-log det F)/dp_i = -tr A_i`` and
    ``d^2/dp_i dp_k = tr(A_i A_k)``, summed over the three barriers (level constraint weighted).
    """
    fr = basis.free
    w = opt.weight
    if _diagonal(basis):
        c = np.where(basis.fixed_param[None, :], 1.0, t[:, None])
        F1i = c[:, :, None, None] * basis.E_R[None] - G
        F1 = np.einsum("fi,fiab->fab", p, F1i)
        L1, _ = _chol_inv(F1)
        A = L1[:, None] @ F1i[:, fr] @ np.conj(np.swapaxes(L1, 1, 2))[:, None]
        x = p[:, fr]
        y = kap[:, None] - x
        g = -w * np.einsum("fiaa->fi", A).real - 1.0 / x + 1.0 / y
        H = w * np.einsum("fiab,fkba->fik", A, A).real
        H[:, np.arange(fr.size), np.arange(fr.size)] += 1.0 / x**2 + 1.0 / y**2
        return g, H
    F1i, F1, Xp, Y = _matrices(G, p, t, basis, kap)
    L1, _ = _chol_inv(F1)
    L2, _ = _chol_inv(Xp)
    L3, _ = _chol_inv(Y)
    L1H = np.conj(np.swapaxes(L1, 1, 2))[:, None]
    A = L1[:, None] @ F1i[:, fr] @ L1H
    E = basis.E_par[None, fr]
    B = L2[:, None] @ E @ np.conj(np.swapaxes(L2, 1, 2))[:, None]
    Cm = -(L3[:, None] @ E @ np.conj(np.swapaxes(L3, 1, 2))[:, None])
    g = -(w * np.einsum("fiaa->fi", A) + np.einsum("fiaa->fi", B) + np.einsum("fiaa->fi", Cm)).real
    H = (w * np.einsum("fiab,fkba->fik", A, A) + np.einsum("fiab,fkba->fik", B, B)
         + np.einsum("fiab,fkba->fik", Cm, Cm)).real
    return g, H


def _newton_center(G: CArray, p: Array, t: Array, basis: ScalingBasis, opt: CentersOptions,
                   kap: Array) -> Array:
    """Damped Newton steps to the analytic center at level ``t`` (feasibility kept)."""
    fr = basis.free
    act = np.ones(p.shape[0], dtype=bool)
    for _ in range(opt.max_newton):
        idx = np.nonzero(act)[0]
        if idx.size == 0:
            break
        g, H = _barrier_derivatives(G[idx], p[idx], t[idx], basis, opt, kap[idx])
        H = H + 1e-14 * np.trace(H, axis1=1, axis2=2)[:, None, None] * np.eye(fr.size)
        try:
            dp = -np.linalg.solve(H, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            dp = -g / np.maximum(np.einsum("fii->fi", H), 1e-300)
        slope = np.einsum("fi,fi->f", g, dp)
        dec = np.sqrt(np.maximum(-slope, 0.0))
        # backtracking (Armijo) line search on the barrier, from the full Newton step; it
        # never leaves the domain (the barrier is +inf outside)
        phi0, _ = _phi(G[idx], p[idx], t[idx], basis, opt, kap[idx])
        step = np.ones(idx.size)
        ok = np.zeros(idx.size, dtype=bool)
        for _h in range(40):
            pn = p[idx].copy()
            pn[:, fr] += step[:, None] * dp
            phi, feas = _phi(G[idx], pn, t[idx], basis, opt, kap[idx])
            ok = feas & (phi <= phi0 + 0.25 * step * slope)
            if ok.all():
                break
            step = np.where(ok, step, 0.5 * step)
        pn = p[idx].copy()
        pn[:, fr] += np.where(ok, step, 0.0)[:, None] * dp
        p[idx] = pn
        act[idx[dec < opt.newton_tol]] = False
    return p


def solve_centers(M: CArray, structure: BlockStructure, basis: ScalingBasis, p0: Array,
                  opt: CentersOptions) -> CentersResult:
    """Minimize the level ``t`` over the commuting scalings from a feasible start ``p0``.

    Parameters
    ----------
    M : ndarray, shape (n_freq, n_z, n_w)
        Matrices.
    structure : BlockStructure
        Structure (fixed blocks: skewed problem).
    basis : ScalingBasis
        Its basis.
    p0 : ndarray, shape (n_freq, q)
        Start with ``p0[:, i0] = 1`` and ``level_of(p0) < inf``.
    opt : CentersOptions
        Options.

    Returns
    -------
    CentersResult
    """
    nf = M.shape[0]
    p = p0.copy()
    t_at = level_of(M, p, structure, basis)
    best_t, best_p = t_at.copy(), p.copy()
    outer = np.zeros(nf, dtype=np.intp)
    conv = np.zeros(nf, dtype=bool)
    scale = np.max(np.abs(M), axis=(1, 2)) ** 2
    conv |= ~np.isfinite(t_at) | (t_at <= 1e-28 * np.maximum(scale, 1e-300))
    if basis.free.size == 0:
        return CentersResult(t_at, p, outer, np.ones(nf, dtype=bool))
    Xd = np.einsum("fi,iaa->fa", p, basis.E_par).real
    kap = np.maximum(opt.kappa, 10.0 * np.max(Xd, axis=1))
    t = t_at * (1.0 + 1e-2) + 1e-300
    G = np.einsum("fab,iac,fcd->fibd", np.conj(M), basis.E_L, M)  # M^H E_i M
    for _ in range(opt.max_outer):
        idx = np.nonzero(~conv)[0]
        if idx.size == 0:
            break
        pi = _newton_center(G[idx], p[idx], t[idx], basis, opt, kap[idx])
        ti = level_of(M[idx], pi, structure, basis)
        p[idx] = pi
        outer[idx] += 1
        better = ti < best_t[idx]
        best_t[idx[better]] = ti[better]
        best_p[idx[better]] = pi[better]
        gap = t[idx] - ti
        done = gap <= opt.rtol * ti
        conv[idx[done]] = True
        t[idx] = ti + opt.theta * np.maximum(gap, 0.0)
    return CentersResult(best_t, best_p, outer, conv)
