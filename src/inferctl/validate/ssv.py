r"""Generalized structured singular value and the validation test (Def. 6.3, Prop. 6.1, eq. 6.46-6.51).

Def. 6.3: ``mu(M, N) = 1 / min{ sigma_max(Delta) : Delta structured, ker [I - Delta M; N] != 0 }``.
A kernel vector ``w`` satisfies ``N w = 0`` and ``w = Delta M w``.  For a single experiment the
matrix of Prop. 6.1, ``M = M11 - M12 X22 M21``, has rank one (the data enter through one
column), ``M = u v^*``.  With ``v^* w = 1`` the kernel condition becomes ``w_i = Delta_i u_i`` per
block, so the minimal structured ``Delta`` is the solution of a convex problem:

* a (repeated) scalar block ``delta I``: ``w_i = delta u_i``, cost ``|delta|``;
* a full complex block: any ``w_i`` with ``sigma_max(Delta_i) = ||w_i|| / ||u_i||`` (rank-one
  ``Delta_i = w_i u_i^* / ||u_i||^2`` is the smallest map sending ``u_i`` to ``w_i``),

minimize the largest cost subject to ``N w = 0``, ``v^* w = 1``.  :func:`gssv` solves it exactly
for one frequency (a weighted one-centre problem when the feasible set is a complex line and all
blocks are scalar, else SLSQP on the convex epigraph form); :func:`validation_mu` evaluates the
validation interconnection ``M_bar`` of Sec. 6.2.3 vectorized over frequencies, and
:func:`bisection_gamma` finds the smallest ``gamma(w_i)`` with ``mu >= 1`` (Prop. 6.1: the
model is not invalidated iff ``mu(M, N) >= 1``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from inferctl._checks import as_array
from inferctl.errors import ConvergenceError, ShapeError
from inferctl.validate.onecentre import min_weighted_max
from inferctl.validate.perturbation import BlockProblem, DiscSet

__all__ = ["GssvBlock", "bisection_gamma", "gssv", "validation_matrices", "validation_mu"]

CArray = NDArray[np.complex128]
FArray = NDArray[np.float64]


@dataclass(frozen=True)
class GssvBlock:
    """One block of the structure of Def. 6.3.

    Attributes
    ----------
    kind : {"scalar", "full"}
        Repeated scalar ``delta I_rows`` (``rows == cols``) or a full complex ``rows x cols`` block.
    rows, cols : int
        Outputs and inputs of the block.
    """

    kind: Literal["scalar", "full"]
    rows: int
    cols: int

    @classmethod
    def scalar(cls, size: int = 1) -> GssvBlock:
        """Repeated scalar block ``delta I_size``."""
        return cls("scalar", size, size)

    @classmethod
    def full(cls, rows: int, cols: int) -> GssvBlock:
        """Full complex block ``rows x cols``."""
        return cls("full", rows, cols)


# ---------------------------------------------------------------------------- GSSV, one frequency
def _affine_solutions(A: CArray, b: CArray, tol: float) -> tuple[CArray, CArray] | None:
    """Particular solution and null-space basis of ``A x = b``; None if inconsistent."""
    U, s, Vh = np.linalg.svd(A)
    smax = float(s.max(initial=0.0))
    r = int(np.sum(s > tol * (smax if smax > 1e-300 else 1e-300)))
    x0 = Vh[:r].conj().T @ ((U[:, :r].conj().T @ b) / s[:r])
    if np.linalg.norm(A @ x0 - b) > 1e-8 * max(float(np.linalg.norm(b)), 1e-300):
        return None
    return x0, Vh[r:].conj().T


def gssv(M: ArrayLike, N: ArrayLike, blocks: list[GssvBlock], *, rank_tol: float = 1e-10) -> float:
    """Generalized structured singular value ``mu(M, N)`` of Def. 6.3 for a rank-one ``M``.

    Parameters
    ----------
    M : array_like, shape (sum of block cols, sum of block rows)
        Maps the perturbation's outputs ``w`` to its inputs.
    N : array_like, shape (m, sum of block rows)
        Constraint matrix (``N w = 0``).
    blocks : list of GssvBlock
        Structure of ``Delta = diag(blocks)``; ``rows`` of a block are its outputs (rows of
        ``w``), ``cols`` its inputs; ``M`` is ``sum cols x sum rows``.
    rank_tol : float
        Relative threshold of the rank test of ``M``.

    Returns
    -------
    float
        ``mu``; 0 if no structured ``Delta`` makes the kernel nontrivial, ``inf`` if
        ``Delta = 0`` does.

    Raises
    ------
    ShapeError
        Shapes that do not fit the blocks, or ``rank(M) > 1`` (several experiments at one
        frequency: not implemented).
    """
    Mm = as_array(M, "M", ndim=2, dtype=complex)
    Nm = as_array(N, "N", ndim=2, dtype=complex)
    nr = sum(b.rows for b in blocks)
    nc = sum(b.cols for b in blocks)
    if Mm.shape != (nc, nr) or Nm.shape[1] != nr:
        raise ShapeError(f"M must be {nc}x{nr} and N m x {nr} for the blocks; got M {Mm.shape}, "
                         f"N {Nm.shape}")
    U, s, Vh = np.linalg.svd(Mm)
    if s[0] == 0:
        return 0.0
    if s.size > 1 and s[1] > rank_tol * s[0]:
        raise ShapeError(f"gssv is exact for rank-one M (one experiment); M has singular values "
                         f"{s[:3]}")
    u, vh = U[:, 0] * s[0], Vh[0]  # M = u vh
    # unknowns x: per scalar block its delta, per full block its w_i
    cols: list[int] = []
    costs: list[tuple[str, int, float]] = []
    E_cols: list[CArray] = []
    r0 = c0 = 0
    for b in blocks:
        ui = u[c0:c0 + b.cols]
        if b.kind == "scalar":
            col = np.zeros(nr, complex)
            col[r0:r0 + b.rows] = ui
            E_cols.append(col[:, None])
            costs.append(("s", len(cols), 1.0))
            cols.append(1)
        else:
            nu = float(np.linalg.norm(ui))
            E = np.zeros((nr, b.rows), complex)
            E[r0:r0 + b.rows] = np.eye(b.rows)
            E_cols.append(E)
            costs.append(("f", len(cols), nu))
            cols.append(b.rows)
        r0 += b.rows
        c0 += b.cols
    E = np.hstack(E_cols)  # w = E x
    A = np.vstack([Nm @ E, vh[None, :] @ E])
    rhs = np.zeros(A.shape[0], complex)
    rhs[-1] = 1.0
    sol = _affine_solutions(A, rhs, 1e-12)
    if sol is None:
        return 0.0
    x0, Phi = sol
    offs = np.cumsum([0, *cols])

    def cost_terms(x: CArray) -> list[float]:
        out = []
        for kind, i, nu in costs:
            xi = x[offs[i]:offs[i + 1]]
            if kind == "s":
                out.append(float(np.abs(xi[0])))
            else:
                out.append(float(np.linalg.norm(xi) / nu) if nu > 0 else
                           (0.0 if np.linalg.norm(xi) == 0 else np.inf))
        return out

    if Phi.shape[1] == 0:
        t = max(cost_terms(x0))
    elif Phi.shape[1] == 1 and all(kind == "s" for kind, _, _ in costs):
        phi = Phi[:, 0]
        nz = np.abs(phi) > 1e-14 * np.abs(phi).max()
        floor = float(np.max(np.abs(x0[~nz]), initial=0.0))
        if np.any(nz):
            val, _ = min_weighted_max((-x0[nz] / phi[nz])[None], np.abs(phi[nz])[None])
            t = max(floor, float(val[0]))
        else:
            t = floor
    else:
        t = _epigraph_slsqp(x0, Phi, cost_terms)
    return float("inf") if t == 0 else 1.0 / t


def _epigraph_slsqp(x0: CArray, Phi: CArray, cost_terms: Callable[[CArray], list[float]]) -> float:
    """``min_eta max cost(x0 + Phi eta)`` by SLSQP on the convex epigraph (real variables)."""
    k = Phi.shape[1]

    def x_of(z: FArray) -> CArray:
        return np.asarray(x0 + Phi @ (z[:k] + 1j * z[k:2 * k]))

    def f_terms(z: FArray) -> FArray:
        return np.array(cost_terms(x_of(z)), dtype=np.float64)

    z0 = np.zeros(2 * k)
    t0 = float(np.max(f_terms(z0)))
    res = scipy.optimize.minimize(
        lambda z: z[-1], np.r_[z0, t0], method="SLSQP",
        constraints=[{"type": "ineq", "fun": lambda z: z[-1] ** 2 - f_terms(z[:-1]) ** 2}],
        options={"maxiter": 500, "ftol": 1e-14})
    t = float(np.max(f_terms(res.x[:-1])))
    if not res.success and t > t0:
        raise ConvergenceError(f"GSSV epigraph problem did not converge: {res.message}")
    return min(t, t0)


# ---------------------------------------------------------------------------- validation test
def validation_matrices(c: CArray, a_over_dk: CArray, dk: complex, Tv: CArray, vbar: FArray,
                        gamma: float) -> CArray:
    """Return ``M_bar`` of Sec. 6.2.3 at one frequency (thesis form, unrotated).

    Inputs ``[w_v (n), w_Delta, 1]``, outputs ``[z_v (n), z_Delta, e (n)]``;
    ``M_bar = [[0, 0, 1_n], [0, 0, Dk], [-T_v diag(vbar), -gamma a / Dk, c]]``.

    Parameters
    ----------
    c : ndarray, shape (n,)
        Residual of the nominal model in the block's rows.
    a_over_dk : ndarray, shape (n,)
        Direction of ``Delta`` divided by the signal into it (``[Dk; -Nk]`` or ``1``).
    dk : complex
        Signal into the perturbation for a unit ``r_u`` (top rows of eq. 6.26).
    Tv : ndarray, shape (n, n)
        Eigenvectors of the disturbance covariance.
    vbar : ndarray, shape (n,)
        Disturbance radii.
    gamma : float
        Perturbation bound absorbed into ``M_bar`` (then ``||Delta|| <= 1``).

    Returns
    -------
    ndarray, shape (2 n + 1, n + 2)
    """
    n = c.size
    Mb = np.zeros((2 * n + 1, n + 2), dtype=complex)
    Mb[:n, n + 1] = 1.0
    Mb[n, n + 1] = dk
    Mb[n + 1:, :n] = -Tv * vbar[None, :]
    Mb[n + 1:, n] = -gamma * a_over_dk
    Mb[n + 1:, n + 1] = c
    return Mb


def validation_mu(c: CArray, a: CArray, vbar: FArray, gamma: FArray) -> FArray:
    """``mu(M, N)`` of Prop. 6.1 for the rotated 1x1 validation problem, vectorized (F,).

    Inputs are in the rotated coordinates (``T_v`` unitary drops out): ``c, a`` shape (F, n),
    ``vbar`` (F, n) positive, ``gamma`` (F,).  Per frequency ``M_bar12 = [1_n; 1]``,
    ``M_bar21 = [-diag(vbar), -gamma a]``, ``M_bar22 = c``; ``X22 = c^* / |c|^2``; then
    ``M = -M12 X22 M21 = u v^*`` (rank one), ``N = (I - c X22) M21``; all blocks are scalar, so
    ``w = diag(u) delta`` and ``1/mu = min max|delta|`` over ``N w = 0, v^* w = 1``.

    Parameters
    ----------
    c, a : ndarray, shape (F, n)
        Rotated residual and direction.
    vbar : ndarray, shape (F, n)
        Positive disturbance radii.
    gamma : ndarray, shape (F,)
        Perturbation bounds.

    Returns
    -------
    ndarray, shape (F,)
        ``mu`` (``inf`` where the nominal model fits exactly).
    """
    F, n = c.shape
    m21 = np.concatenate([-vbar[:, :, None] * np.eye(n)[None], -(gamma[:, None] * a)[:, :, None]],
                         axis=2)  # (F, n, n+1)
    cn2 = np.sum(np.abs(c) ** 2, axis=1)
    fit = cn2 == 0  # the nominal model reproduces the data: Delta = 0, delta = 0
    X22 = np.conj(c) / np.where(fit, 1.0, cn2)[:, None]  # (F, n)
    vh = -np.einsum("fi,fij->fj", X22, m21)  # u = ones (M12), M = u vh
    Nmat = m21 - np.einsum("fi,fj,fjk->fik", c, X22, m21)  # (I - c X22) M21
    A = np.concatenate([Nmat, vh[:, None, :]], axis=1)  # (F, n+1, n+1), w = delta (u = 1)
    b = np.zeros((F, n + 1), complex)
    b[:, -1] = 1.0
    U, s, Vh = np.linalg.svd(A)
    r = n  # rank of [N; v^*]: N has rank n - 1 (projection), v^* adds one
    x0 = np.einsum("fji,fj->fi", np.conj(Vh[:, :r]),
                   np.einsum("fji,fj->fi", np.conj(U[:, :, :r]), b) / s[:, :r])
    phi = np.conj(Vh[:, r])  # null direction, (F, n+1)
    nz = np.abs(phi) > 1e-14 * np.max(np.abs(phi), axis=1, keepdims=True)
    floor = np.max(np.where(nz, 0.0, np.abs(x0)), axis=1)
    p = np.where(nz, -x0 / np.where(nz, phi, 1.0), 0.0)
    wt = np.where(nz, np.abs(phi), 0.0)
    val, _ = min_weighted_max(p, wt)
    t = np.maximum(floor, val)
    with np.errstate(divide="ignore"):
        mu = np.where(fit, np.inf, 1.0 / t)
    return np.asarray(mu)


def bisection_gamma(problem: BlockProblem, discs: DiscSet, *, rtol: float = 1e-9,
                    mu_tol: float = 1e-9, max_iter: int = 200) -> FArray:
    """Smallest ``gamma(w_i)`` with ``mu >= 1`` (not invalidated), by bisection (Sec. 6.2.3).

    Uses the same disturbance model as the exact method (components that do not involve
    ``Delta`` dropped, radii floored and inflated by ``kappa`` where the data are
    inconsistent), so the two can be compared frequency by frequency.

    Parameters
    ----------
    problem : BlockProblem
        The validation equation.
    discs : DiscSet
        Its discs (from :func:`~inferctl.validate.perturbation.disc_set`).
    rtol : float
        Relative width of the final bracket.
    mu_tol : float
        The test passes when ``mu >= 1 - mu_tol`` (rounding of the rank-one reduction).
    max_iter : int
        Bisection steps at most (after at most 60 doublings of the upper end).

    Returns
    -------
    ndarray, shape (F,)
        ``gamma``; ``inf`` where no ``gamma`` up to ``2^60`` times the initial bracket passes
        (only with near-zero disturbance radii, where the test is ill-conditioned).
    """
    ct, at, _ = problem.rotated()
    act = np.isfinite(discs.radii)
    vbar_eff = np.where(act, discs.radii * np.abs(at), 0.0)
    F = ct.shape[0]
    out = np.empty(F)
    thr = 1.0 - mu_tol
    for pat in {tuple(row) for row in act}:
        sel = np.all(act == np.array(pat), axis=1)
        cols = np.flatnonzero(pat)
        c, a, vb = ct[sel][:, cols], at[sel][:, cols], vbar_eff[sel][:, cols]
        lo = np.zeros(c.shape[0])
        hi = np.maximum(np.max(np.abs(c) + vb, axis=1) / np.min(np.abs(a), axis=1), 1e-300)
        ok = validation_mu(c, a, vb, hi) >= thr
        for _ in range(60):
            if np.all(ok):
                break
            hi = np.where(ok, hi, 2 * hi)
            ok = validation_mu(c, a, vb, hi) >= thr
        never = ~ok
        ok0 = validation_mu(c, a, vb, lo) >= thr  # gamma = 0 already passes
        run = ~never & ~ok0
        for _ in range(max_iter):
            run &= hi - lo > rtol * hi
            if not np.any(run):
                break
            mid = 0.5 * (lo[run] + hi[run])
            ok = validation_mu(c[run], a[run], vb[run], mid) >= thr
            hi[run] = np.where(ok, mid, hi[run])
            lo[run] = np.where(ok, lo[run], mid)
        out[sel] = np.where(never, np.inf, np.where(ok0, 0.0, hi))
    return out
